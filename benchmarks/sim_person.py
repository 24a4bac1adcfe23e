"""The simulator's drawn people: ms per frame, what MediaPipe Pose finds of them (rate, landmark errors), hands.

    python benchmarks/sim_person.py [--frames N] [--save DIR]

The camera is raised by servo 4 to PERSON_VIEW_POSITION. The walk: a person walks up to the camera from 3 m to
1.5 m over 2.5 s, facing it (MediaPipe Pose, complexity 1, tracking between frames). The poses: each preset
seen from 2.0 and 2.6 m (still images). Errors are between MediaPipe's landmarks (nose, shoulders, elbows,
wrists, hips, knees, ankles) and the drawn person's projected joints, in px and in % of the person's size in
the image (its height, or its length when lying); "swapped" counts frames where MediaPipe took the person's left
for its right (errors are then taken with the sides swapped). --save writes sample frames (PNG) into DIR.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _common import table, time_ms  # noqa: E402

from roverbt.common.camera_model import CameraModel  # noqa: E402
from roverbt.common.course import load_course  # noqa: E402
from roverbt.hardware.sim.backend import SimCar  # noqa: E402
from roverbt.hardware.sim.devices import CAMERA_TILT_SERVO  # noqa: E402
from roverbt.hardware.sim.people import (  # noqa: E402
    PERSON_VIEW_PITCH_DEG,
    PERSON_VIEW_POSITION,
    ScriptedPerson,
    Waypoint,
)
from roverbt.hardware.sim.person import LANDMARKS, POSES, Person  # noqa: E402
from roverbt.hardware.sim.renderer import Renderer  # noqa: E402

CAR = (0.3, 1.5, 0.0)
COMPARED = [0, 11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28]
MIRROR = {0: 0, 11: 12, 12: 11, 13: 14, 14: 13, 15: 16, 16: 15, 23: 24, 24: 23, 25: 26, 26: 25, 27: 28, 28: 27}
NAMES = {v: k for k, v in LANDMARKS.items()}
HEADINGS = {"lying": math.pi / 2, "sitting": math.radians(140)}


def errors(result, posed, camera, car_pose) -> tuple[np.ndarray, bool, float]:
    px, _ = posed.project(camera, car_pose, list(LANDMARKS) + ["head_top"])
    lm = result.pose_landmarks.landmark
    w, h = camera.width, camera.height
    straight = np.array([math.dist((lm[k].x * w, lm[k].y * h), px[NAMES[k]]) for k in COMPARED])
    swapped = np.array([math.dist((lm[MIRROR[k]].x * w, lm[MIRROR[k]].y * h), px[NAMES[k]]) for k in COMPARED])
    pts = np.array(list(px.values()))
    tall = float((pts.max(axis=0) - pts.min(axis=0)).max())  # the body's extent in the image (its length lying)
    flipped = swapped.mean() < straight.mean()
    return (swapped if flipped else straight), bool(flipped), float(tall)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=40, help="frames of the walk")
    parser.add_argument("--save", type=Path, help="write sample frames here")
    args = parser.parse_args()
    world = load_course()
    camera = replace(CameraModel(), pitch_deg=PERSON_VIEW_PITCH_DEG)
    renderer = Renderer(world, camera)
    ahead = CAR[0] + camera.mount_x_m
    print(f"camera: servo {CAMERA_TILT_SERVO} at {PERSON_VIEW_POSITION}, pitch {PERSON_VIEW_PITCH_DEG:+.2f} deg")

    rows = []
    for name in ("standing", "arms_raised", "lying"):
        for d in (1.5, 2.2, 3.0):
            posed = Person().posed(name, ahead + d, CAR[1], HEADINGS.get(name, math.pi))
            frame = renderer.render(CAR)
            person_ms = time_ms(lambda posed=posed, frame=frame: posed.draw(frame, camera, CAR), 30)
            full_ms = time_ms(lambda posed=posed: renderer.render(CAR, people=[posed]), 30)
            px = int(np.any(renderer.render(CAR) != renderer.render(CAR, people=[posed]), axis=2).sum())
            rows.append((name, d, px, float(np.median(person_ms)), float(np.median(full_ms))))
    print("\ndrawing one person (640x480)")
    print(table(rows, ("pose", "distance m", "pixels", "person median ms", "frame median ms")))

    try:
        import mediapipe as mp
    except ImportError:
        print("\nmediapipe is not installed: no detection figures")
        return 0
    car = SimCar(world, "mecanum", CameraModel(), start=CAR, start_jitter=False)
    car.servos.move({CAMERA_TILT_SERVO: PERSON_VIEW_POSITION}, 0.0)
    car.add_person(ScriptedPerson([Waypoint(0.0, ahead + 3.0, CAR[1] - 0.2, math.pi),
                                   Waypoint(2.5, ahead + 1.5, CAR[1] + 0.15, math.pi)]))
    found, swapped, errs = 0, 0, []
    with mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1) as pose:
        for i in range(args.frames):
            car.time = 2.5 * i / (args.frames - 1)
            frame = car.render()
            if args.save and i in (0, args.frames // 2, args.frames - 1):
                args.save.mkdir(parents=True, exist_ok=True)
                cv2.imwrite(str(args.save / f"walk_{i:02d}.png"), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
            result = pose.process(frame)
            if result.pose_landmarks:
                found += 1
                e, flipped, tall = errors(result, car.people_at()[0], car.camera, car.vehicle.pose)
                swapped += flipped
                errs.append((e, tall))
    every = np.concatenate([e for e, _ in errs])
    share = np.concatenate([e / t * 100 for e, t in errs])
    print(f"\nwalk from 3 m to 1.5 m: found in {found}/{args.frames} frames ({100 * found / args.frames:.0f} %), "
          f"left/right swapped in {swapped}")
    print(f"landmark error: median {np.median(every):.1f} px, mean {every.mean():.1f} px, p95 "
          f"{np.percentile(every, 95):.1f} px; median {np.median(share):.2f} %, mean {share.mean():.2f} % of the size")
    per = np.array([e / t * 100 for e, t in errs])
    print("mean % by landmark: " + ", ".join(f"{NAMES[k]} {per[:, j].mean():.1f}" for j, k in enumerate(COMPARED)))

    rows, tiles = [], []
    with mp.solutions.pose.Pose(static_image_mode=True, model_complexity=1) as pose:
        for name in POSES:
            for d in (2.0, 2.6):
                posed = Person().posed(name, ahead + d, CAR[1], HEADINGS.get(name, math.pi))
                frame = renderer.render(CAR, people=[posed])
                if d == 2.0:
                    tiles.append(frame)
                result = pose.process(frame)
                if not result.pose_landmarks:
                    rows.append((name, d, "no", "", "", "", ""))
                    continue
                e, flipped, tall = errors(result, posed, camera, CAR)
                rows.append((name, d, "yes", "yes" if flipped else "no", round(float(tall)),
                             float(e.mean()), float(e.mean() / tall * 100)))
    print("\nposes (still images)")
    print(table(rows, ("pose", "distance m", "found", "swapped", "size px", "mean err px", "mean err %")))
    # Open hands, palms to the camera (forearms up, elbows forward): MediaPipe Hands on still images.
    up = {"preset": "standing", **{f"{s}_{k}": v for s in "lr" for k, v in
                                   (("shoulder_flex", 60), ("elbow", 70), ("forearm_rot", 0))}}
    rows = []
    with mp.solutions.hands.Hands(static_image_mode=True, max_num_hands=2, model_complexity=1) as hands:
        for d in (1.9, 2.2, 2.5, 2.8):
            result = hands.process(renderer.render(CAR, people=[Person().posed(up, ahead + d, CAR[1], math.pi)]))
            rows.append(("hands up, palms forward", d, len(result.multi_hand_landmarks or [])))
    print("\nMediaPipe Hands (2 open hands in view)")
    print(table(rows, ("pose", "distance m", "hands found")))
    if args.save:
        while len(tiles) % 4:
            tiles.append(np.zeros_like(tiles[0]))
        grid = np.vstack([np.hstack(tiles[i:i + 4]) for i in range(0, len(tiles), 4)])
        cv2.imwrite(str(args.save / "poses.png"), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR))
        print(f"\nsample frames in {args.save}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
