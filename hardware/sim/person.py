"""A drawn person for the simulator: a shaded mannequin posed by joint angles and drawn into the car's camera.

The person is a 3-D skeleton whose segment lengths are fractions of the height (after Drillis and Contini's
anthropometric table), posed by :class:`JointAngles` (named presets in :data:`POSES`) and placed on the floor at
a world position and heading. Its body is a set of solids: the limbs, neck, torso, hands and feet are tapered
capsules (a torso's and a foot's cross-section is an ellipse), the head, nose and ears are ellipsoids. They are
drawn per pixel: a capsule as an image-space impostor over its projected outline (its projected axis and radii,
a normal from the distance to the axis, a depth from that normal), an ellipsoid by casting the pixels' rays; a
depth buffer per person orders its parts (the renderer orders people and upright props far to near).
Everything is shaded by one light fixed to the camera (upper left, in front), and the head carries a face
(eyes, brows, nose, mouth) and hair painted in its own surface coordinates, so the face turns with the head and
shows only when it looks towards the camera. A sitting person gets a stool.

Frames: the person's body frame has x forward (where the chest faces), y to the person's left, z up; the world
frame is the course's (x, y on the floor, z up), a heading is the body's x direction in the world, counter-
clockwise from the world's x axis.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import cv2
import numpy as np

from roverbt.common.camera_model import CameraModel

NEAR_M = 0.05  # parts closer to the camera than this are not drawn
MIN_FINGER_PX = 6.0  # a hand shorter than this in the image is drawn as a mitt (palm only)

# Landmark names and their MediaPipe Pose indices (left / right are the person's own).
LANDMARKS: dict[str, int] = {
    "nose": 0, "left_shoulder": 11, "right_shoulder": 12, "left_elbow": 13, "right_elbow": 14, "left_wrist": 15,
    "right_wrist": 16, "left_hip": 23, "right_hip": 24, "left_knee": 25, "right_knee": 26, "left_ankle": 27,
    "right_ankle": 28, "left_heel": 29, "right_heel": 30, "left_foot_index": 31, "right_foot_index": 32,
}


@dataclass(frozen=True)
class JointAngles:
    """A body posture as joint angles in degrees. All zero: standing straight, arms hanging, palms forward.

    Whole body (about the hips, before it is set down on the floor):
        root_pitch: tipped forward (+; 90 lies face down) or backward (-; -90 lies on the back, feet towards the
            heading).
        root_roll: tipped to the person's right (+; 90 lies on the right side) or left (-).
    Trunk (about a lumbar point above the hips): ``spine_flex`` bends forward, ``spine_side`` to the left,
    ``spine_twist`` turns the shoulders to the left. Head: ``neck_flex`` nods down, ``neck_turn`` turns to the
    left, ``neck_tilt`` tilts to the left.
    Arms, per side (``l_`` / ``r_``): ``shoulder_flex`` raises the arm forward (90: pointing ahead, 180: up),
    ``shoulder_abd`` raises it sideways (90: horizontal, 180: up), ``shoulder_rot`` turns the upper arm inwards,
    ``elbow`` bends the forearm (0: straight), ``forearm_rot`` turns the hand palm-backwards (pronation; 90 has
    the palms facing the thighs), ``wrist`` bends the hand towards the palm.
    Legs, per side: ``hip_flex`` raises the thigh forward, ``hip_abd`` sideways, ``hip_rot`` turns it inwards,
    ``knee`` bends the shank backwards, ``ankle`` points the foot down (+) or up (-).
    """

    root_pitch: float = 0.0
    root_roll: float = 0.0
    spine_flex: float = 0.0
    spine_side: float = 0.0
    spine_twist: float = 0.0
    neck_flex: float = 0.0
    neck_turn: float = 0.0
    neck_tilt: float = 0.0
    l_shoulder_flex: float = 0.0
    l_shoulder_abd: float = 0.0
    l_shoulder_rot: float = 0.0
    l_elbow: float = 0.0
    l_forearm_rot: float = 0.0
    l_wrist: float = 0.0
    r_shoulder_flex: float = 0.0
    r_shoulder_abd: float = 0.0
    r_shoulder_rot: float = 0.0
    r_elbow: float = 0.0
    r_forearm_rot: float = 0.0
    r_wrist: float = 0.0
    l_hip_flex: float = 0.0
    l_hip_abd: float = 0.0
    l_hip_rot: float = 0.0
    l_knee: float = 0.0
    l_ankle: float = 0.0
    r_hip_flex: float = 0.0
    r_hip_abd: float = 0.0
    r_hip_rot: float = 0.0
    r_knee: float = 0.0
    r_ankle: float = 0.0

    def with_(self, **angles: float) -> JointAngles:
        """A copy with some angles changed (unknown names raise TypeError)."""
        return replace(self, **{k: float(v) for k, v in angles.items()})

    def blend(self, other: JointAngles, w: float) -> JointAngles:
        """The posture a share ``w`` (0..1) of the way from this one to ``other`` (each angle linearly)."""
        w = min(1.0, max(0.0, float(w)))
        return JointAngles(*(getattr(self, f.name) * (1 - w) + getattr(other, f.name) * w for f in fields(self)))

    def mirrored(self) -> JointAngles:
        """The same posture with left and right swapped (sideways angles change sign)."""
        values = {}
        for f in fields(self):
            name = f.name
            if name.startswith(("l_", "r_")):
                values[name] = getattr(self, ("r_" if name[0] == "l" else "l_") + name[2:])
            else:
                sign = -1.0 if name in ("root_roll", "spine_side", "spine_twist", "neck_turn", "neck_tilt") else 1.0
                values[name] = sign * getattr(self, name)
        return JointAngles(**values)


def _both(**angles: float) -> dict[str, float]:
    """The same angles for both sides: ``elbow=10`` -> ``l_elbow=10, r_elbow=10``."""
    return {f"{side}_{k}": v for k, v in angles.items() for side in ("l", "r")}


_RELAXED_ARMS = _both(shoulder_abd=7.0, elbow=12.0, forearm_rot=80.0)

POSES: dict[str, JointAngles] = {
    # Arms hanging by the sides, palms towards the thighs.
    "standing": JointAngles(**_RELAXED_ARMS),
    # Both arms up in a V, elbows nearly straight, open palms to the front.
    "arms_raised": JointAngles(**_both(shoulder_abd=155.0, shoulder_flex=8.0, elbow=8.0)),
    # The left knee lifted forward and a little out, arms out for balance.
    "one_leg_raised": JointAngles(l_hip_flex=75.0, l_hip_abd=18.0, l_knee=85.0, l_ankle=20.0,
                                  **_both(shoulder_abd=35.0, elbow=15.0, forearm_rot=60.0)),
    # Elbows out, hands on the hips (fingers forward, thumbs back).
    "hands_on_hips": JointAngles(**_both(shoulder_abd=42.0, shoulder_flex=-12.0, shoulder_rot=90.0, elbow=95.0,
                                         forearm_rot=-15.0, wrist=10.0)),
    # Sitting on a stool: thighs level, shanks upright, hands on the thighs.
    "sitting": JointAngles(**_both(hip_flex=90.0, knee=90.0, hip_abd=8.0, shoulder_flex=20.0, elbow=45.0,
                                   forearm_rot=85.0)),
    # Lying on the back on the floor, feet towards the heading, the head turned to the left, arms a little out.
    "lying": JointAngles(root_pitch=-90.0, neck_flex=-5.0, neck_turn=60.0,
                         **_both(shoulder_abd=18.0, elbow=10.0, forearm_rot=70.0, hip_abd=5.0, ankle=25.0)),
    # Lying on the right side facing the heading, the top leg a little forward.
    "lying_side": JointAngles(root_roll=90.0, neck_tilt=0.0, l_hip_flex=25.0, l_knee=30.0, r_hip_flex=10.0,
                              r_knee=15.0, l_shoulder_flex=40.0, l_elbow=40.0, r_shoulder_flex=70.0, r_elbow=60.0,
                              l_forearm_rot=60.0, r_forearm_rot=60.0),
}


def pose_angles(spec: str | Mapping[str, Any] | JointAngles) -> JointAngles:
    """A posture from a preset name, a :class:`JointAngles`, or a mapping of free joint angles.

    A mapping may name a ``preset`` (default ``standing``) that its other entries change, e.g.
    ``{"preset": "arms_raised", "l_elbow": 90}``.

    Raises:
        ValueError: an unknown preset or joint name.
    """
    if isinstance(spec, JointAngles):
        return spec
    if isinstance(spec, str):
        if spec not in POSES:
            raise ValueError(f"unknown pose {spec!r}: one of {sorted(POSES)} or a mapping of joint angles")
        return POSES[spec]
    values = dict(spec)
    base = pose_angles(str(values.pop("preset", "standing")))
    known = {f.name for f in fields(JointAngles)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"unknown joint angle(s) {unknown}: the joints are {sorted(known)}")
    return base.with_(**values)


def walk_cycle(angles: JointAngles, phase: float, amount: float = 1.0) -> JointAngles:
    """``angles`` with a walking gait laid over it at ``phase`` (radians; one stride per 2 pi), ``amount`` 0..1.

    The legs swing about the posture's hips, the swinging knee bends, the arms swing against the legs.
    """
    if amount <= 0:
        return angles
    a = min(1.0, float(amount))
    s = math.sin(phase)
    swing_l = max(0.0, math.sin(phase + 0.9))  # the left leg swings forward during this part of the cycle
    swing_r = max(0.0, math.sin(phase + 0.9 + math.pi))
    return angles.with_(
        l_hip_flex=angles.l_hip_flex + a * 22.0 * s,
        r_hip_flex=angles.r_hip_flex - a * 22.0 * s,
        l_knee=angles.l_knee + a * (8.0 + 45.0 * swing_l),
        r_knee=angles.r_knee + a * (8.0 + 45.0 * swing_r),
        l_ankle=angles.l_ankle - a * 12.0 * swing_l,  # toes up through the swing
        r_ankle=angles.r_ankle - a * 12.0 * swing_r,
        l_shoulder_flex=angles.l_shoulder_flex - a * 18.0 * s,
        r_shoulder_flex=angles.r_shoulder_flex + a * 18.0 * s,
        l_elbow=angles.l_elbow + a * 10.0 * max(0.0, -s),
        r_elbow=angles.r_elbow + a * 10.0 * max(0.0, s),
    )


@dataclass(frozen=True)
class Person:
    """A person's build and clothes (colours RGB 0..255).

    Attributes:
        height: standing height, sole to crown, m.
        shirt: the torso's and upper arms' colour (short sleeves), or the whole arm's with ``long_sleeves``.
        trousers: hips and legs.
        skin: face, neck, forearms, hands.
        hair: hair and brows.
        shoes: feet.
        long_sleeves: the shirt covers the forearms.
    """

    height: float = 1.7
    shirt: tuple[int, int, int] = (196, 48, 40)
    trousers: tuple[int, int, int] = (40, 58, 112)
    skin: tuple[int, int, int] = (222, 170, 135)
    hair: tuple[int, int, int] = (52, 36, 26)
    shoes: tuple[int, int, int] = (30, 30, 34)
    long_sleeves: bool = False

    def posed(self, angles: str | Mapping[str, Any] | JointAngles, x: float, y: float,
              heading: float) -> PosedPerson:
        """The person in posture ``angles`` set down on the floor at world (x, y) (the point under the hips),
        body facing ``heading`` (radians)."""
        return _build(self, pose_angles(angles), float(x), float(y), float(heading))


# --- skeleton -------------------------------------------------------------------------------------------------

def _rx(deg: float) -> np.ndarray:
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(deg: float) -> np.ndarray:
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(deg: float) -> np.ndarray:
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# Proportions as fractions of the height (Drillis & Contini): hip joints at 0.530, knees 0.285, ankles 0.039,
# shoulders 0.818, chin 0.870, crown 1.0 above the sole when standing.
_HIP_HALF = 0.05
_LUMBAR = 0.06  # the trunk bends about this point above the hip joints
_SHOULDER_Z = 0.285  # above the hip joints
_SHOULDER_HALF = 0.102
_NECK_Z = 0.326  # the head's pivot above the hip joints
_HEAD_CENTRE = (0.008, 0.0, 0.076)  # from the pivot, in the head's frame
_HEAD_SEMI = (0.058, 0.047, 0.068)  # forward, left, up
_UPPER_ARM, _FOREARM = 0.186, 0.146
_THIGH, _SHANK, _ANKLE_Z = 0.245, 0.246, 0.039


_L_HAND, _R_HAND = 0, 1  # capsule groups


@dataclass
class _Capsule:
    p0: np.ndarray
    p1: np.ndarray
    section0: tuple[float, float]  # semi-axes of the cross-section at p0: along e1, along e2 = axis x e1
    section1: tuple[float, float]
    e1: np.ndarray
    colour: tuple[int, int, int]
    caps: tuple[float, float] = (1.0, 1.0)  # each end cap's length as a share of its section's e1 semi-axis
    finger: bool = False
    group: int = -1  # the hand (_L_HAND, _R_HAND) a palm or finger belongs to


@dataclass
class _Ellipsoid:
    centre: np.ndarray
    axes: np.ndarray  # columns: the semi-axes' directions in the world
    semi: tuple[float, float, float]
    colour: tuple[int, int, int]
    face: bool = False  # paints hair and face features in its own coordinates (forward, left, up)


@dataclass
class PosedPerson:
    """A person in one posture at one place: world-frame joint positions and the solids that draw it.

    Attributes:
        person: build and clothes.
        angles: the posture.
        joints: world 3-D points by landmark name (see :data:`LANDMARKS`) plus ``mid_hip``, ``neck``,
            ``head_top`` (the crown along the head's up axis), ``head_centre``.
    """

    person: Person
    angles: JointAngles
    joints: dict[str, np.ndarray]
    capsules: _Packed
    ellipsoids: list[_Ellipsoid]
    head_axes: np.ndarray

    def landmarks(self) -> dict[str, np.ndarray]:
        """World 3-D positions of the MediaPipe-named landmarks (:data:`LANDMARKS`)."""
        return {k: self.joints[k] for k in LANDMARKS}

    def project(self, camera: CameraModel, car_pose: tuple[float, float, float],
                names: list[str] | None = None) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """Pixels and depths of joints (default: the landmarks) seen from ``car_pose`` by ``camera``."""
        names = list(LANDMARKS) if names is None else names
        rot, t = world_to_camera(camera, car_pose)
        pts = np.array([self.joints[n] for n in names]) @ rot.T + t
        px, z = _pixels(camera, pts)
        return {n: px[i] for i, n in enumerate(names)}, {n: float(z[i]) for i, n in enumerate(names)}

    def depth(self, camera: CameraModel, car_pose: tuple[float, float, float]) -> float | None:
        """The camera depth of the body's centre (for ordering with other drawn things); None when behind."""
        rot, t = world_to_camera(camera, car_pose)
        z = float((rot @ self.joints["body_centre"] + t)[2])
        return z if z > NEAR_M else None

    def draw(self, frame: np.ndarray, camera: CameraModel, car_pose: tuple[float, float, float]) -> None:
        """Draws the person into ``frame`` (RGB uint8, the camera's size) as seen from ``car_pose``."""
        _draw(self, frame, camera, car_pose)


def _build(person: Person, a: JointAngles, x: float, y: float, heading: float) -> PosedPerson:
    h = person.height
    root = _rz(math.degrees(heading)) @ _ry(a.root_pitch) @ _rx(-a.root_roll)
    o = np.zeros(3)  # mid-hip; the body is set down on the floor at the end
    pelvis = root
    lumbar = o + pelvis @ np.array([0.0, 0.0, _LUMBAR * h])
    trunk = pelvis @ _ry(a.spine_flex) @ _rx(-a.spine_side) @ _rz(a.spine_twist)
    head = trunk @ _rz(a.neck_turn) @ _ry(a.neck_flex) @ _rx(-a.neck_tilt)

    def at_trunk(px: float, py: float, pz: float) -> np.ndarray:
        return lumbar + trunk @ (np.array([px, py, pz - _LUMBAR]) * h)

    neck_pivot = at_trunk(0.0, 0.0, _NECK_Z)
    head_centre = neck_pivot + head @ (np.array(_HEAD_CENTRE) * h)
    semi = tuple(s * h for s in _HEAD_SEMI)
    joints: dict[str, np.ndarray] = {"mid_hip": o.copy(), "neck": at_trunk(0.0, 0.0, 0.30), "head_centre": head_centre,
                                     "head_top": head_centre + head[:, 2] * semi[2]}
    nose_local = np.array([semi[0] * 0.93 + 0.013 * h, 0.0, -0.012 * h])
    joints["nose"] = head_centre + head @ nose_local
    caps: list[_Capsule] = []
    ells: list[_Ellipsoid] = [
        _Ellipsoid(head_centre, head, semi, person.skin, face=True),
        _Ellipsoid(head_centre + head @ np.array([semi[0] * 0.93, 0.0, -0.012 * h]), head,
                   (0.013 * h, 0.0085 * h, 0.018 * h), person.skin),
    ]
    for side in (1.0, -1.0):
        ells.append(_Ellipsoid(head_centre + head @ np.array([-0.004 * h, side * semi[1] * 0.97, 0.0]), head,
                               (0.011 * h, 0.005 * h, 0.019 * h), person.skin))
    skin, shirt, trousers = person.skin, person.shirt, person.trousers
    # Torso: hips and belly in the trousers' colour, chest in the shirt's.
    caps.append(_Capsule(o + pelvis @ np.array([0.0, 0.0, -0.045 * h]), o + pelvis @ np.array([0.0, 0.0, 0.09 * h]),
                         (0.098 * h, 0.062 * h), (0.088 * h, 0.058 * h), pelvis[:, 1], trousers, (0.45, 0.2)))
    caps.append(_Capsule(at_trunk(0.0, 0.0, 0.075), at_trunk(0.0, 0.0, 0.262),
                         (0.086 * h, 0.058 * h), (0.1 * h, 0.06 * h), trunk[:, 1], shirt, (0.3, 0.4)))
    caps.append(_Capsule(at_trunk(0.0, 0.0, 0.27), neck_pivot + head @ np.array([0.0, 0.0, 0.03 * h]),
                         (0.03 * h, 0.03 * h), (0.029 * h, 0.029 * h), trunk[:, 1], skin))
    for side, name in ((1.0, "left"), (-1.0, "right")):
        p = "l_" if side > 0 else "r_"
        hand_group = _L_HAND if side > 0 else _R_HAND

        def ang(joint: str, p: str = p) -> float:
            return float(getattr(a, p + joint))

        shoulder = at_trunk(0.0, side * _SHOULDER_HALF, _SHOULDER_Z)
        upper = trunk @ _rx(side * ang("shoulder_abd")) @ _ry(-ang("shoulder_flex")) @ _rz(-side * ang("shoulder_rot"))
        elbow = shoulder + upper @ np.array([0.0, 0.0, -_UPPER_ARM * h])
        fore = upper @ _ry(-ang("elbow"))
        wrist = elbow + fore @ np.array([0.0, 0.0, -_FOREARM * h])
        hand = fore @ _rz(-side * ang("forearm_rot")) @ _ry(-ang("wrist"))
        sleeve = shirt if person.long_sleeves else skin
        caps.append(_Capsule(shoulder, elbow, (0.025 * h,) * 2, (0.021 * h,) * 2, upper[:, 1], shirt))
        caps.append(_Capsule(elbow, wrist, (0.02 * h,) * 2, (0.015 * h,) * 2, fore[:, 1], sleeve))
        caps.extend(_hand(wrist, hand, side, h, skin, hand_group))
        hip = o + pelvis @ np.array([0.0, side * _HIP_HALF * h, 0.0])
        thigh = pelvis @ _rx(side * ang("hip_abd")) @ _ry(-ang("hip_flex")) @ _rz(-side * ang("hip_rot"))
        knee = hip + thigh @ np.array([0.0, 0.0, -_THIGH * h])
        shank = thigh @ _ry(ang("knee"))
        ankle = knee + shank @ np.array([0.0, 0.0, -_SHANK * h])
        foot = shank @ _ry(ang("ankle"))
        caps.append(_Capsule(hip, knee, (0.047 * h,) * 2, (0.033 * h,) * 2, thigh[:, 1], trousers))
        caps.append(_Capsule(knee, ankle, (0.032 * h,) * 2, (0.022 * h,) * 2, shank[:, 1], trousers))
        sole = -_ANKLE_Z * h
        heel = ankle + foot @ np.array([-0.02 * h, 0.0, sole + 0.022 * h])
        toe = ankle + foot @ np.array([0.095 * h, 0.0, sole + 0.017 * h])
        caps.append(_Capsule(heel, toe, (0.026 * h, 0.022 * h), (0.03 * h, 0.017 * h), foot[:, 1], person.shoes))
        joints.update({f"{name}_shoulder": shoulder, f"{name}_elbow": elbow, f"{name}_wrist": wrist,
                       f"{name}_hip": hip, f"{name}_knee": knee, f"{name}_ankle": ankle,
                       f"{name}_heel": ankle + foot @ np.array([-0.035 * h, 0.0, sole + 0.01 * h]),
                       f"{name}_foot_index": ankle + foot @ np.array([0.11 * h, 0.0, sole + 0.01 * h])})
    stool = _stool(a, joints, h)
    # Set the body down: its lowest surface point on the floor, then move it to (x, y).
    packed = _pack(caps)
    low = min(_lowest(packed), min(_ellipsoid_low(e) for e in ells))
    shift = np.array([x, y, -low])
    if stool is not None:
        stool.p0 = np.array([stool.p0[0], stool.p0[1], low])  # a stool stands on the floor
        packed = _pack(caps + [stool])
    packed.p0 += shift
    packed.p1 += shift
    for e in ells:
        e.centre = e.centre + shift
    for k in joints:
        joints[k] = joints[k] + shift
    joints["body_centre"] = (joints["mid_hip"] + joints["neck"]) / 2
    return PosedPerson(person, a, joints, packed, ells, head)


def _stool(a: JointAngles, joints: dict[str, np.ndarray], h: float) -> _Capsule | None:
    """A round stool under a sitting person (both thighs raised, the trunk upright); None otherwise."""
    if min(a.l_hip_flex, a.r_hip_flex) < 60 or abs(a.root_pitch) > 30 or abs(a.root_roll) > 30:
        return None
    mid = joints["mid_hip"]
    top = mid + np.array([0.0, 0.0, -0.05 * h])
    return _Capsule(np.array([mid[0], mid[1], -10.0]), top, (0.1 * h,) * 2, (0.1 * h,) * 2,
                    np.array([0.0, 1.0, 0.0]), (70, 62, 55), (0.05, 0.05))


def _hand(wrist: np.ndarray, frame: np.ndarray, side: float, h: float, skin: tuple[int, int, int],
          group: int) -> list[_Capsule]:
    """Palm and five open fingers: the palm faces the hand frame's x, the thumb on the side ``side`` (y)."""
    out = [_Capsule(wrist + frame @ np.array([0.0, 0.0, -0.006 * h]), wrist + frame @ np.array([0.0, 0.0, -0.05 * h]),
                    (0.022 * h, 0.008 * h), (0.025 * h, 0.007 * h), frame[:, 1], skin, (0.5, 0.35), group=group)]
    # Index, middle, ring, little: knuckles across the palm's end, fanned out a little.
    for offset, length, spread in ((0.017, 0.042, 9.0), (0.006, 0.047, 2.0), (-0.006, 0.044, -5.0),
                                   (-0.017, 0.035, -12.0)):
        base = wrist + frame @ np.array([0.0, side * offset * h, -0.055 * h])
        direction = frame @ _rx(side * spread) @ np.array([0.0, 0.0, -1.0])
        out.append(_Capsule(base, base + direction * length * h, (0.0052 * h,) * 2, (0.0044 * h,) * 2,
                            frame[:, 1], skin, finger=True, group=group))
    base = wrist + frame @ np.array([0.004 * h, side * 0.017 * h, -0.016 * h])
    direction = frame @ _rx(side * 48.0) @ _ry(-18.0) @ np.array([0.0, 0.0, -1.0])
    out.append(_Capsule(base, base + direction * 0.036 * h, (0.0068 * h,) * 2, (0.0052 * h,) * 2, frame[:, 1], skin,
                        finger=True, group=group))
    return out


def _pack(caps: list[_Capsule]) -> _Packed:
    return _Packed(
        np.array([x.p0 for x in caps], float).reshape(-1, 3), np.array([x.p1 for x in caps], float).reshape(-1, 3),
        np.array([x.section0 for x in caps], float).reshape(-1, 2),
        np.array([x.section1 for x in caps], float).reshape(-1, 2), np.array([x.e1 for x in caps]).reshape(-1, 3),
        np.array([x.colour for x in caps], np.float32).reshape(-1, 3),
        np.array([x.caps for x in caps], float).reshape(-1, 2), np.array([x.finger for x in caps], bool),
        np.array([x.group for x in caps], int))


def _lowest(c: _Packed) -> float:
    """The height of the capsules' lowest surface point (each end: its cross-section or its cap, downwards)."""
    axis = c.p1 - c.p0
    n = np.linalg.norm(axis, axis=1, keepdims=True)
    a = np.where(n > 1e-9, axis / np.maximum(n, 1e-12), [0.0, 0.0, 1.0])
    e2 = np.cross(a, c.e1)
    lows = []
    for end, p, sec in ((0, c.p0, c.section0), (1, c.p1, c.section1)):
        across = np.hypot(sec[:, 0] * c.e1[:, 2], sec[:, 1] * e2[:, 2])
        down = a[:, 2] if end == 0 else -a[:, 2]  # how far the end's cap points down
        cap = c.caps[:, end] * sec[:, 0] * np.maximum(0.0, down)
        lows.append(p[:, 2] - np.maximum(across, cap))
    return float(np.min(lows))


def _ellipsoid_low(e: _Ellipsoid) -> float:
    return float(e.centre[2]) - float(np.sqrt(np.sum((np.array(e.semi) * e.axes[2]) ** 2)))


# --- drawing --------------------------------------------------------------------------------------------------

_LIGHT = np.array([-0.35, -0.6, -0.72])
_LIGHT = _LIGHT / np.linalg.norm(_LIGHT)  # towards the light, camera frame (x right, y down, z ahead)
_AMBIENT = 0.42


def world_to_camera(camera: CameraModel, car_pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation taking world points into the camera frame of a car at ``car_pose``."""
    x, y, yaw = car_pose
    c, s = math.cos(yaw), math.sin(yaw)
    to_car = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    t_car = np.array([-c * x - s * y, s * x - c * y, 0.0])
    r = camera.rotation_car_to_camera()
    mount = np.array([camera.mount_x_m, 0.0, camera.mount_height_m])
    return r @ to_car, r @ (t_car - mount)


def _pixels(camera: CameraModel, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    z = pts[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = camera.fx * pts[:, 0] / z + camera.cx
        v = camera.fy * pts[:, 1] / z + camera.cy
    return np.column_stack([u, v]), z


def _shade(nx: np.ndarray, ny: np.ndarray, nz: np.ndarray) -> np.ndarray:
    """Lambert shading of camera-frame normals (nz towards the camera is negative)."""
    d = nx * _LIGHT[0] + ny * _LIGHT[1] + nz * _LIGHT[2]
    return _AMBIENT + (1.0 - _AMBIENT) * np.maximum(d, 0.0)


def _draw(person: PosedPerson, frame: np.ndarray, camera: CameraModel, car_pose: tuple[float, float, float]) -> None:
    """Draws every solid's pixels as fragments (pixel, depth, colour); the nearest fragment of each pixel wins."""
    rot, t = world_to_camera(camera, car_pose)
    h, w = frame.shape[:2]
    caps = person.capsules
    ends = _capsule_ends(caps, rot, t, camera)
    drawn = ends.ok & (ends.radius >= 0.4)
    # A hand too small for its fingers to show is drawn as a mitt: the palm alone.
    for g in (_L_HAND, _R_HAND):
        fingers = (caps.group == g) & caps.finger
        if fingers.any() and ends.length[fingers].max() * 2.2 < MIN_FINGER_PX:
            drawn &= ~fingers
    heads = []
    for e in person.ellipsoids:
        centre = rot @ e.centre + t
        big = max(e.semi)
        if centre[2] - big < NEAR_M:
            continue
        u = camera.fx * centre[0] / centre[2] + camera.cx
        v = camera.fy * centre[1] / centre[2] + camera.cy
        r = camera.fx * big / (centre[2] - big) + 1.0
        heads.append((e, centre, (u - r, v - r, u + r, v + r)))
    boxes = [ends.box[drawn]] + [np.array([b]) for *_, b in heads]
    boxes = np.concatenate(boxes) if boxes else np.zeros((0, 4))
    if not len(boxes):
        return
    x0, y0 = max(0, int(math.floor(boxes[:, 0].min()))), max(0, int(math.floor(boxes[:, 1].min())))
    x1, y1 = min(w, int(math.ceil(boxes[:, 2].max())) + 1), min(h, int(math.ceil(boxes[:, 3].max())) + 1)
    if x1 <= x0 or y1 <= y0:
        return
    roi = (x0, y0, x1, y1)
    parts = [_capsule_fragments(roi, w, ends, np.flatnonzero(drawn), caps)]
    parts += [_ellipsoid_fragments(roi, w, camera, rot, e, centre, box, person.person) for e, centre, box in heads]
    parts = [p for p in parts if p is not None]
    if not parts:
        return
    pix = np.concatenate([p[0] for p in parts])
    depth = np.concatenate([p[1] for p in parts])
    colour = np.concatenate([p[2] for p in parts])
    zbuf = np.full(h * w, np.inf, np.float32)
    np.minimum.at(zbuf, pix, depth)
    won = depth <= zbuf[pix]
    pix, colour = pix[won], colour[won]
    if frame.flags.c_contiguous:
        rgb = np.dtype((np.void, 3))  # one pixel as one item: a single scatter writes all three channels
        frame.reshape(-1, 3).view(rgb)[pix, 0] = colour.view(rgb)[:, 0]
    else:
        frame[pix // w, pix % w] = colour


def _window(roi: tuple[int, int, int, int], box: np.ndarray | tuple) -> tuple[int, int, int, int] | None:
    x0 = max(roi[0], int(math.floor(box[0])))
    y0 = max(roi[1], int(math.floor(box[1])))
    x1 = min(roi[2], int(math.ceil(box[2])) + 1)
    y1 = min(roi[3], int(math.ceil(box[3])) + 1)
    return None if x1 <= x0 or y1 <= y0 else (x0, y0, x1, y1)


@dataclass
class _Packed:
    """A person's capsules as arrays (one row each)."""

    p0: np.ndarray
    p1: np.ndarray
    section0: np.ndarray
    section1: np.ndarray
    e1: np.ndarray
    colour: np.ndarray
    caps: np.ndarray
    finger: np.ndarray
    group: np.ndarray


# Columns of the per-capsule image parameters: the axis's start, direction, length and 1 / length; the radius at
# the start and its change along the axis; 1 / each cap's length; camera depth and surface depth offset at the
# start and their changes along the axis.
_U0, _V0, _AX, _AY, _LEN, _ILEN, _R0, _DR, _K0, _K1, _Z0, _DZ, _D0, _DD = range(14)
_COLOUR = 14  # RGB follow the parameters where the fragments carry them


@dataclass
class _Ends:
    """Image-space parameters of every capsule for one view."""

    ok: np.ndarray  # both ends in front of the camera
    radius: np.ndarray  # the larger projected radius, px
    length: np.ndarray  # projected axis length, px
    params: np.ndarray  # (K, 14) float32, columns _U0 ...
    box: np.ndarray  # (K, 4) x0, y0, x1, y1
    outline: np.ndarray  # (K, n, 2) pixel polygons around each capsule (a little grown)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(n > 1e-6, v / np.maximum(n, 1e-12), fallback)


def _capsule_ends(c: _Packed, rot: np.ndarray, t: np.ndarray, camera: CameraModel) -> _Ends:
    p0, p1 = c.p0 @ rot.T + t, c.p1 @ rot.T + t
    ok = (p0[:, 2] > NEAR_M) & (p1[:, 2] > NEAR_M)
    view = _unit((p0 + p1) / 2, np.array([0.0, 0.0, 1.0]))
    a = _unit(p1 - p0, view)
    e1 = c.e1 @ rot.T
    e1 = _unit(e1 - np.sum(e1 * a, axis=1, keepdims=True) * a, np.array([1.0, 0.0, 0.0]))
    e2 = np.cross(a, e1)
    across = _unit(np.cross(a, view), e1)
    towards = _unit(view - np.sum(view * a, axis=1, keepdims=True) * a, view)
    # The section's extent across the image axis (the impostor's radius), towards the camera (its depth), and in
    # the plane of the axis and the view (with the end cap, how far an end reaches along the image axis).
    inplane = np.cross(across, a)
    ca = (np.sum(across * e1, axis=1), np.sum(across * e2, axis=1))
    ct = (np.sum(towards * e1, axis=1), np.sum(towards * e2, axis=1))
    cu = (np.sum(inplane * e1, axis=1), np.sum(inplane * e2, axis=1))
    sin_view = np.linalg.norm(np.cross(a, view), axis=1)
    cos_view = np.abs(np.sum(a * view, axis=1))
    out = []
    z_safe0, z_safe1 = np.where(ok, p0[:, 2], 1.0), np.where(ok, p1[:, 2], 1.0)
    for p, z, sec, cap in ((p0, z_safe0, c.section0, c.caps[:, 0]), (p1, z_safe1, c.section1, c.caps[:, 1])):
        half = np.hypot(sec[:, 0] * ca[0], sec[:, 1] * ca[1])
        deep = np.hypot(sec[:, 0] * ct[0], sec[:, 1] * ct[1])
        reach = np.hypot(cap * sec[:, 0] * sin_view, np.hypot(sec[:, 0] * cu[0], sec[:, 1] * cu[1]) * cos_view)
        out.append((camera.fx * p[:, 0] / z + camera.cx, camera.fy * p[:, 1] / z + camera.cy, camera.fx * half / z,
                    z, deep, camera.fx * reach / z))
    (u0, v0, r0, z0, d0, c0), (u1, v1, r1, z1, d1, c1) = out
    length = np.hypot(u1 - u0, v1 - v0)
    ax = np.where(length > 1e-3, (u1 - u0) / np.maximum(length, 1e-9), 1.0)
    ay = np.where(length > 1e-3, (v1 - v0) / np.maximum(length, 1e-9), 0.0)
    # Outline: the far cap's half-ellipse, then the near one's, each a little grown to catch the edge pixels.
    grow = 0.8
    ca1, sa1 = np.cos(_ARC)[None, :], np.sin(_ARC)[None, :]
    lat1 = (r1[:, None] + grow) * sa1
    al1 = length[:, None] + (c1[:, None] + grow) * ca1
    lat0 = -(r0[:, None] + grow) * sa1
    al0 = -(c0[:, None] + grow) * ca1
    al, la = np.concatenate([al1, al0], axis=1), np.concatenate([lat1, lat0], axis=1)
    outline = np.stack([u0[:, None] + al * ax[:, None] - la * ay[:, None],
                        v0[:, None] + al * ay[:, None] + la * ax[:, None]], axis=2)
    box = np.column_stack([outline[:, :, 0].min(axis=1), outline[:, :, 1].min(axis=1),
                           outline[:, :, 0].max(axis=1), outline[:, :, 1].max(axis=1)])
    params = np.column_stack([u0, v0, ax, ay, length, 1.0 / np.maximum(length, 1e-6), r0, r1 - r0,
                              1.0 / np.maximum(c0, 1e-3), 1.0 / np.maximum(c1, 1e-3),
                              z0, z1 - z0, d0, d1 - d0]).astype(np.float32)
    return _Ends(ok, np.maximum(r0, r1), length, params, box, outline)


_ARC = np.linspace(-math.pi / 2, math.pi / 2, 9)


Fragments = tuple[np.ndarray, np.ndarray, np.ndarray]  # frame pixel index (row * width + column), depth, RGB


def _capsule_fragments(roi: tuple[int, int, int, int], width: int, e: _Ends, members: np.ndarray,
                       caps: _Packed) -> Fragments | None:
    """The pixels of capsules ``members`` inside the ROI (as indices into a frame ``width`` wide), with their
    surface depth and shaded colour."""
    outline = (e.outline * 16).astype(np.int32)  # 1/16 pixel
    pix, lats, excesses, ts, counts, used = [], [], [], [], [], []
    for i in members:
        win = _window(roi, e.box[i])
        if win is None:
            continue
        mask = np.zeros((win[3] - win[1], win[2] - win[0]), np.uint8)
        cv2.fillPoly(mask, [outline[i]], 1, cv2.LINE_8, 4, (-16 * win[0], -16 * win[1]))
        iy, ix = np.nonzero(mask)
        u0, v0, ax, ay, length, ilen, r0, dr, k0, k1 = e.params[i, :_Z0].tolist()
        x = ix.astype(np.float32)
        x -= u0 - win[0]
        y = iy.astype(np.float32)
        y -= v0 - win[1]
        along = x * ax
        along += y * ay
        side = y * ax
        side -= x * ay
        t = along * ilen
        np.maximum(t, 0.0, out=t)
        np.minimum(t, 1.0, out=t)
        excess = along - length
        excess *= k1
        along *= -k0
        np.maximum(excess, along, out=excess)
        np.maximum(excess, 0.0, out=excess)
        lat = t * dr
        lat += r0
        np.divide(side, lat, out=lat)
        rr = lat * lat
        rr += excess * excess
        sel = np.flatnonzero(rr < 1.0)
        if sel.size == 0:
            continue
        pix.append(iy[sel] * width + ix[sel] + (win[1] * width + win[0]))
        lats.append(lat[sel])
        excesses.append(excess[sel])
        ts.append(t[sel])
        counts.append(sel.size)
        used.append(i)
    if not pix:
        return None
    lat, excess, t = np.concatenate(lats), np.concatenate(excesses), np.concatenate(ts)
    per = np.concatenate([e.params[used][:, [_Z0, _DZ, _D0, _DD, _AX, _AY]], caps.colour[used]], axis=1)
    z0, dz, d0, dd, ax, ay, r, g, b = np.repeat(per.T, counts, axis=1)
    nz = lat * lat
    nz += excess * excess
    np.subtract(1.0, nz, out=nz)
    np.sqrt(nz, out=nz)
    depth = t * dz
    depth += z0
    dd *= t
    dd += d0
    dd *= nz
    depth -= dd
    light = (lat * -ay + excess * ax) * _LIGHT[0]
    light += (lat * ax + excess * ay) * _LIGHT[1]
    light -= nz * _LIGHT[2]
    np.maximum(light, 0.0, out=light)
    light *= 1.0 - _AMBIENT
    light += _AMBIENT
    colour = np.stack([light * r, light * g, light * b], axis=1).astype(np.uint8)
    return np.concatenate(pix), depth, colour


def _ellipsoid_fragments(roi: tuple[int, int, int, int], width: int, camera: CameraModel, rot: np.ndarray,
                         e: _Ellipsoid,
                         centre: np.ndarray, box: tuple, person: Person) -> Fragments | None:
    """Ray-casts an ellipsoid over its window; the ``face`` one is painted with hair and a face."""
    win = _window(roi, box)
    if win is None:
        return None
    rx = ((np.arange(win[0], win[2], dtype=np.float64) - camera.cx) / camera.fx)[None, :]
    ry = ((np.arange(win[1], win[3], dtype=np.float64) - camera.cy) / camera.fy)[:, None]
    axes = rot @ e.axes
    semi = np.asarray(e.semi)
    m = (axes / semi).T  # camera -> unit-sphere coordinates (forward, left, up)
    md = [m[j, 0] * rx + m[j, 1] * ry + m[j, 2] for j in range(3)]
    mc = m @ centre
    qa = md[0] ** 2 + md[1] ** 2 + md[2] ** 2
    qb = md[0] * mc[0] + md[1] * mc[1] + md[2] * mc[2]
    disc = qb * qb - qa * (float(mc @ mc) - 1.0)
    iy, ix = np.nonzero(disc > 0)
    if iy.size == 0:
        return None
    qa, qb = qa[iy, ix], qb[iy, ix]
    depth = (qb - np.sqrt(disc[iy, ix])) / qa  # camera z, the rays' z being 1
    s = np.stack([depth * md[j][iy, ix] - mc[j] for j in range(3)], axis=1)  # on the unit sphere
    normal = (s / semi) @ axes.T
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    shade = _shade(normal[:, 0], normal[:, 1], normal[:, 2])
    base = _face_colours(s, e.colour, person.hair) if e.face else np.asarray(e.colour, np.float64)[None, :]
    pix = (iy + win[1]) * width + ix + win[0]
    return pix, depth.astype(np.float32), np.clip(shade[:, None] * base, 0, 255).astype(np.uint8)


_EYE_WHITE = np.array([250.0, 250.0, 248.0])
_IRIS = np.array([40.0, 28.0, 20.0])
_LIPS = np.array([165.0, 60.0, 62.0])


def _face_colours(s: np.ndarray, skin: tuple[int, int, int], hair: tuple[int, int, int]) -> np.ndarray:
    """Colours of head pixels from their unit-sphere coordinates (forward, left, up): skin, hair, a face."""
    f, left, up = s[:, 0], s[:, 1], s[:, 2]
    out = np.empty((len(s), 3))
    out[:] = skin
    hairline = np.where(f > 0, 0.12 + 0.38 * f, 0.12 + 0.7 * f)
    out[up > hairline] = hair
    front = f > 0.4
    for sign in (1.0, -1.0):
        dl = left - sign * _FACE["eye_l"]
        du = up - _FACE["eye_u"]
        white = front & ((dl / _FACE["eye_w"]) ** 2 + (du / _FACE["eye_h"]) ** 2 < 1.0)
        out[white] = _EYE_WHITE
        out[white & (dl * dl + (du * _FACE["iris_squash"]) ** 2 < _FACE["iris"] ** 2)] = _IRIS
        arch = _FACE["brow_u"] + 0.04 * (1.0 - (dl / _FACE["brow_w"]) ** 2)
        brow = front & (np.abs(dl) < _FACE["brow_w"]) & (np.abs(up - arch) < _FACE["brow_t"])
        out[brow] = hair
    mouth = front & ((left / _FACE["mouth_w"]) ** 2 + ((up - _FACE["mouth_u"]) / _FACE["mouth_h"]) ** 2 < 1.0)
    out[mouth] = _LIPS
    return out


_FACE = {"eye_l": 0.37, "eye_u": 0.07, "eye_w": 0.17, "eye_h": 0.1, "iris": 0.085, "iris_squash": 1.2,
         "brow_u": 0.24, "brow_w": 0.2, "brow_t": 0.04, "mouth_u": -0.46, "mouth_w": 0.28, "mouth_h": 0.08}
