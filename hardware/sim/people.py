"""Scripted people for the simulator: a person walking a timed path in the world and changing posture on cue.

A script is plain data, so it can live in a YAML file or a test; a course file may list its own people the same
way (its ``people:`` entry, e.g. ``roverbt/common/courses/people.yaml``), which
:class:`~roverbt.hardware.sim.backend.SimCar` adds when it builds the world::

    people:
      - height: 1.7                       # m; optional, as are the colours (RGB 0..255)
        shirt: [196, 48, 40]
        path:                             # [time_s, x_m, y_m] or [time_s, x_m, y_m, heading_deg] in the world frame
          - [0.0, 3.2, 1.5, 180]          # heading: where the body faces, counter-clockwise from the world's x axis
          - [2.0, 2.2, 1.5]               # no heading: faces the way it walks (or keeps the last one when still)
        poses:                            # [time_s, pose] or [time_s, pose, transition_s]
          - [0.0, standing]               # a preset name (see roverbt.hardware.sim.person.POSES) ...
          - [2.5, arms_raised]
          - [5.0, {preset: standing, l_shoulder_abd: 90}, 0.3]   # ... or free joint angles over a preset
        walk: true                        # swing legs and arms while moving upright (default true)

Between waypoints the person moves in a straight line at constant speed (headings turn the short way round);
before the first and after the last one it stands at them. A pose change starts at its time and blends joint
angles linearly from the posture of that moment over its transition (default 0.5 s); a fall is a change to
``lying``. The person is set down on the floor in every posture (its lowest point on the ground).

The camera: the vendor raises the arm's camera for these lessons. With bus servo 4 at
:data:`PERSON_VIEW_POSITION` the simulated camera (default mount, 0.32 m up) pitches
:data:`PERSON_VIEW_PITCH_DEG` (up): a standing person 1.7 m tall is seen whole from about 1.7 m to beyond 3 m
from the camera; at 1.5 m the crown and the toes are cut by a few centimetres (no pitch shows all of a person
that close: the camera's vertical field of view, 53 degrees, is too narrow from 0.32 m up).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from roverbt.common.camera_model import CameraModel
from roverbt.common.camera_tilt import PERSON_VIEW_POSITION, camera_pitch_deg
from roverbt.hardware.sim.person import POSES, JointAngles, Person, PosedPerson, pose_angles, walk_cycle

PERSON_VIEW_PITCH_DEG = camera_pitch_deg(PERSON_VIEW_POSITION, CameraModel().pitch_deg)  # -13.88 from 25 down
DEFAULT_TRANSITION_S = 0.5
STRIDE_PER_HEIGHT = 0.83  # two steps of a normal walk, as a share of the height


class PeopleScriptError(ValueError):
    """A people script that cannot be used; the message says what is wrong."""


@dataclass(frozen=True)
class Waypoint:
    """Where the person is at time ``t``: world (x, y) and the heading it faces (radians; None: along the path)."""

    t: float
    x: float
    y: float
    heading: float | None = None


@dataclass(frozen=True)
class PoseChange:
    """From time ``t`` the posture blends into ``angles`` over ``transition_s``."""

    t: float
    angles: JointAngles
    transition_s: float = DEFAULT_TRANSITION_S


class ScriptedPerson:
    """A person following a path and a pose script on the simulator's clock.

    Args:
        path: waypoints (at least one), times rising.
        poses: pose changes, times rising; none: standing throughout.
        person: build and clothes.
        walk: swing the legs and arms while moving in an upright posture.
    """

    def __init__(self, path: Sequence[Waypoint], poses: Sequence[PoseChange] = (), person: Person | None = None,
                 walk: bool = True) -> None:
        if not path:
            raise PeopleScriptError("a person's path needs at least one waypoint")
        if any(b.t < a.t for a, b in zip(path, path[1:], strict=False)):
            raise PeopleScriptError("path times must rise")
        if any(b.t < a.t for a, b in zip(poses, poses[1:], strict=False)):
            raise PeopleScriptError("pose times must rise")
        self.path = tuple(path)
        self.poses = tuple(poses) or (PoseChange(0.0, POSES["standing"], 0.0),)
        self.person = person or Person()
        self.walk = walk
        # The heading at the start and the end of each leg: the given ones, else the way the leg goes (a leg that
        # does not move keeps the heading it starts with).
        starts, ends = [], []
        heading = next((w.heading for w in self.path if w.heading is not None), None)
        for a, b in zip(self.path, self.path[1:], strict=False):
            moving = math.hypot(b.x - a.x, b.y - a.y) > 1e-9
            way = math.atan2(b.y - a.y, b.x - a.x) if moving else None
            start = a.heading if a.heading is not None else (way if way is not None else heading)
            start = 0.0 if start is None else start
            end = b.heading if b.heading is not None else (way if way is not None else start)
            starts.append(start)
            ends.append(end)
            heading = end
        first = self.path[0].heading
        self._before = first if first is not None else (starts[0] if starts else 0.0)
        self._after = ends[-1] if ends else self._before
        self._legs = list(zip(starts, ends, strict=True))
        self._distance = [0.0]
        for a, b in zip(self.path, self.path[1:], strict=False):
            self._distance.append(self._distance[-1] + math.hypot(b.x - a.x, b.y - a.y))

    def place(self, t: float) -> tuple[float, float, float, float, float]:
        """(x, y, heading, speed m/s, distance walked m) at time ``t``."""
        path = self.path
        if t <= path[0].t or len(path) == 1:
            return path[0].x, path[0].y, self._before, 0.0, 0.0
        if t >= path[-1].t:
            return path[-1].x, path[-1].y, self._after, 0.0, self._distance[-1]
        i = max(k for k in range(len(path) - 1) if path[k].t <= t)
        a, b = path[i], path[i + 1]
        span = b.t - a.t
        w = (t - a.t) / span if span > 0 else 1.0
        length = self._distance[i + 1] - self._distance[i]
        h0, h1 = self._legs[i]
        turn = (h1 - h0 + math.pi) % (2 * math.pi) - math.pi
        return (a.x + (b.x - a.x) * w, a.y + (b.y - a.y) * w, h0 + turn * w, length / span if span > 0 else 0.0,
                self._distance[i] + length * w)

    def angles_at(self, t: float) -> JointAngles:
        """The scripted posture at time ``t`` (without the walking gait)."""
        start = end = self.poses[0].angles
        t0, duration = self.poses[0].t, 0.0
        for change in self.poses[1:]:
            if change.t > t:
                break
            start = _blend(start, end, change.t - t0, duration)
            end, t0, duration = change.angles, change.t, change.transition_s
        return _blend(start, end, t - t0, duration)

    def at(self, t: float) -> PosedPerson:
        """The person posed and placed at time ``t``."""
        x, y, heading, speed, walked = self.place(t)
        angles = self.angles_at(t)
        if self.walk and speed > 0.05 and _upright(angles):
            stride = STRIDE_PER_HEIGHT * self.person.height
            angles = walk_cycle(angles, 2 * math.pi * walked / stride, min(1.0, speed / 0.6))
        return self.person.posed(angles, x, y, heading)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "person") -> ScriptedPerson:
        """A person from script data (see the module's docstring).

        Raises:
            PeopleScriptError: malformed entries.
        """
        if not isinstance(data, Mapping):
            raise PeopleScriptError(f"{where}: must be a mapping with a path")
        known = {"path", "poses", "walk", "height", "shirt", "trousers", "skin", "hair", "shoes", "long_sleeves"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise PeopleScriptError(f"{where}: unknown key(s) {unknown}; the keys are {sorted(known)}")
        try:
            if any(len(w) not in (3, 4) for w in data["path"]):
                raise PeopleScriptError(f"{where}: a waypoint is [time_s, x, y] or [time_s, x, y, heading_deg]")
            path = [Waypoint(float(w[0]), float(w[1]), float(w[2]), math.radians(float(w[3])) if len(w) > 3 else None)
                    for w in data["path"]]
            poses = []
            for entry in data.get("poses") or []:
                if len(entry) not in (2, 3):
                    raise PeopleScriptError(f"{where}: a pose change is [time_s, pose] or [time_s, pose, transition_s]")
                transition = float(entry[2]) if len(entry) == 3 else DEFAULT_TRANSITION_S
                if transition < 0:
                    raise PeopleScriptError(f"{where}: a pose transition must be >= 0 s")
                poses.append(PoseChange(float(entry[0]), pose_angles(entry[1]), transition))
            look = {k: data[k] for k in ("shirt", "trousers", "skin", "hair", "shoes") if k in data}
            person = Person(height=float(data.get("height", 1.7)), long_sleeves=bool(data.get("long_sleeves", False)),
                            **{k: _rgb(v, f"{where}: {k}") for k, v in look.items()})
            if person.height <= 0:
                raise PeopleScriptError(f"{where}: height must be > 0 m")
            return cls(path, poses, person, bool(data.get("walk", True)))
        except PeopleScriptError:
            raise
        except KeyError as exc:
            raise PeopleScriptError(f"{where}: missing {exc}") from None
        except (TypeError, ValueError, IndexError) as exc:
            if isinstance(exc, ValueError) and str(exc).startswith(("unknown pose", "unknown joint")):
                raise PeopleScriptError(f"{where}: {exc}") from None
            raise PeopleScriptError(f"{where}: malformed: {exc}") from None


def load_people(source: str | Path | Mapping[str, Any] | Iterable[Mapping[str, Any]]) -> list[ScriptedPerson]:
    """People from a YAML file (a mapping with a ``people`` list, or the list itself) or the loaded data.

    Raises:
        PeopleScriptError: unreadable or malformed.
    """
    where = "people script"
    if isinstance(source, str | Path):
        where = str(source)
        try:
            source = yaml.safe_load(Path(source).read_text())
        except OSError as exc:
            raise PeopleScriptError(f"cannot read {where}: {exc.strerror}") from None
        except yaml.YAMLError as exc:
            raise PeopleScriptError(f"{where} is not valid YAML: {exc}") from None
    if isinstance(source, Mapping):
        source = source.get("people") or []
    return [ScriptedPerson.from_dict(p, f"{where}: person {i}") for i, p in enumerate(source)]


def _blend(a: JointAngles, b: JointAngles, elapsed: float, duration: float) -> JointAngles:
    if duration <= 0 or elapsed >= duration:
        return b
    return a.blend(b, max(0.0, elapsed) / duration)


def _upright(a: JointAngles) -> bool:
    return (abs(a.root_pitch) < 20 and abs(a.root_roll) < 20 and max(a.l_hip_flex, a.r_hip_flex) < 45
            and max(a.l_knee, a.r_knee) < 45)


def _rgb(value: Any, where: str) -> tuple[int, int, int]:
    if not (isinstance(value, list | tuple) and len(value) == 3 and all(0 <= int(c) <= 255 for c in value)):
        raise PeopleScriptError(f"{where}: a colour is three numbers 0..255")
    return int(value[0]), int(value[1]), int(value[2])
