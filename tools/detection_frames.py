"""Labelled camera frames for training and evaluating the road-object detector.

Camera poses are drawn along and around the road, aimed at one prop from a random distance and
angle (or at nothing, for prop-free frames), with a random camera mount, traffic-light state,
lighting, noise, blur, colour cast and distractor shapes. Labels are the projected prop boxes
(:mod:`roverbt.hardware.sim.prop_boxes`); props mostly out of frame or too small to be fair are
not labels but *ignored*: a detection on them is neither required nor counted as false.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace

import cv2
import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap, load_course
from roverbt.common.road_classes import CROSSWALK, LIGHT_STATES
from roverbt.hardware.sim.ground import paint_ground
from roverbt.hardware.sim.prop_boxes import PropBox, prop_boxes
from roverbt.hardware.sim.renderer import Renderer, RenderOptions, degrade

MIN_VISIBLE_UPRIGHT = 0.6   # share of a sign's or light's face that must be in frame to be a label
MIN_VISIBLE_CROSSWALK = 0.4
MIN_SIDE_PX = 10.0          # smallest box side (full-resolution pixels) that is a label
EMPTY_SHARE = 0.15          # share of frames aimed at nothing
DISTANCE_M = (0.25, 2.6)    # how far before a prop the camera stands
PITCH_DEG = (20.0, 30.0)    # camera mounts drawn around the default 25 deg, 0.32 m
HEIGHT_M = (0.29, 0.35)
MOUNTS = 4


@dataclass(frozen=True)
class LabelledFrame:
    """A rendered RGB frame with its labels.

    Attributes:
        image: RGB uint8 (height, width, 3).
        labels: props a detector must find.
        ignored: props in view but mostly hidden or tiny.
    """

    image: np.ndarray
    labels: list[PropBox]
    ignored: list[PropBox]


def split_labels(boxes: list[PropBox]) -> tuple[list[PropBox], list[PropBox]]:
    """Splits projected boxes into labels and ignored props by visibility and size."""
    labels, ignored = [], []
    for b in boxes:
        need = MIN_VISIBLE_CROSSWALK if b.name == CROSSWALK else MIN_VISIBLE_UPRIGHT
        w, h = b.size
        (labels if b.visible >= need and min(w, h) >= MIN_SIDE_PX else ignored).append(b)
    return labels, ignored


class DetectionFrames:
    """Draws labelled frames from a world, deterministically for a seed.

    Args:
        world: the world (None: the default world).
        camera: the nominal camera; mounts are drawn around its pitch and height.
        seed: seeds every random choice.
        empty_share: share of frames aimed at no prop.
        distractors: draw distractor shapes (discs, squares, triangles) in some frames.
    """

    def __init__(self, world: CourseMap | None = None, camera: CameraModel | None = None, seed: int = 0,
                 empty_share: float = EMPTY_SHARE, distractors: bool = True) -> None:
        self.world = world or load_course()
        self.rng = np.random.default_rng(seed)
        self.empty_share = empty_share
        self.distractors = distractors
        camera = camera or CameraModel()
        ground = paint_ground(self.world)
        mount_rng = np.random.default_rng(seed + 7919)
        mounts = [camera] + [
            replace(camera, pitch_deg=float(mount_rng.uniform(*PITCH_DEG)),
                    mount_height_m=float(mount_rng.uniform(*HEIGHT_M)))
            for _ in range(MOUNTS - 1)
        ]
        self.renderers = [Renderer(self.world, m, ground=ground) for m in mounts]
        self.targets = [p for p in self.world.props if p["type"] in ("sign", "traffic_light", "crosswalk")]

    def __iter__(self) -> Iterator[LabelledFrame]:
        while True:
            yield self.sample()

    def sample(self) -> LabelledFrame:
        rng = self.rng
        renderer = self.renderers[int(rng.integers(len(self.renderers)))]
        light = LIGHT_STATES[int(rng.integers(len(LIGHT_STATES)))]
        empty = rng.random() < self.empty_share
        for _ in range(50):
            pose = self._empty_pose() if empty else self._pose_near(self.targets[int(rng.integers(len(self.targets)))])
            boxes = prop_boxes(renderer, pose, light)
            if not empty or not boxes:
                break
        image = renderer.render(pose, light)
        labels, ignored = split_labels(boxes)
        if self.distractors and rng.random() < 0.5:
            _draw_distractors(image, labels + ignored, rng)
        image = degrade(image, self._options(), rng)
        return LabelledFrame(image, labels, ignored)

    def _pose_near(self, prop: dict) -> tuple[float, float, float]:
        rng, world = self.rng, self.world
        d = float(rng.uniform(*DISTANCE_M))
        lateral = float(rng.uniform(-world.lanes * world.lane_width + 0.06, -0.04))
        x, y, heading = world.track.pose_at(prop["s"] - d, lateral)
        if prop["type"] != "crosswalk" and rng.random() < 0.3:
            px, py, _ = world.track.pose_at(prop["s"], float(prop.get("lateral", 0.12)))
            heading = math.atan2(py - y, px - x)
        return x, y, heading + math.radians(float(np.clip(rng.normal(0.0, 12.0), -35.0, 35.0)))

    def _empty_pose(self) -> tuple[float, float, float]:
        rng, world = self.rng, self.world
        s = float(rng.uniform(0.0, world.track.length))
        lateral = float(rng.uniform(-world.lanes * world.lane_width, 0.0))
        x, y, heading = world.track.pose_at(s, lateral)
        return x, y, heading + math.radians(float(rng.uniform(-60.0, 60.0)))

    def _options(self) -> RenderOptions:
        rng = self.rng
        return RenderOptions(
            noise_std=float(rng.integers(0, 9)),  # whole values: the renderer keeps one noise pool per level
            blur_sigma=float(rng.uniform(0.3, 1.6)) if rng.random() < 0.5 else 0.0,
            brightness=float(rng.uniform(0.6, 1.35)),
            color_cast=tuple(float(g) for g in rng.uniform(0.85, 1.15, 3)),
        )


_DISTRACTOR_COLOURS = ((20, 90, 200), (235, 30, 30), (40, 220, 70), (236, 196, 28), (245, 245, 245), (150, 60, 160))


def _draw_distractors(image: np.ndarray, keep_clear: list[PropBox], rng: np.random.Generator) -> None:
    """Draws 1-3 shapes (bare discs, squares, triangles, a blue disc with a cross) away from the props."""
    h, w = image.shape[:2]
    for _ in range(int(rng.integers(1, 4))):
        size = int(rng.integers(10, 70))
        x, y = int(rng.integers(0, w - size)), int(rng.integers(0, h - size))
        if any(x < b.box[2] + 4 and x + size > b.box[0] - 4 and y < b.box[3] + 4 and y + size > b.box[1] - 4
               for b in keep_clear):
            continue
        colour = _DISTRACTOR_COLOURS[int(rng.integers(len(_DISTRACTOR_COLOURS)))]
        shape = int(rng.integers(4))
        c = (x + size // 2, y + size // 2)
        if shape == 0:
            cv2.circle(image, c, size // 2, colour, -1, cv2.LINE_AA)
        elif shape == 1:
            cv2.rectangle(image, (x, y), (x + size, y + int(size * rng.uniform(0.4, 1.0))), colour, -1)
        elif shape == 2:
            pts = np.array([[x, y + size], [x + size, y + size], [x + size // 2, y]], np.int32)
            cv2.fillPoly(image, [pts], colour, cv2.LINE_AA)
        else:
            cv2.circle(image, c, size // 2, (20, 90, 200), -1, cv2.LINE_AA)
            t = max(2, size // 8)
            cv2.line(image, (x + size // 4, y + size // 4), (x + 3 * size // 4, y + 3 * size // 4), (245, 245, 245), t)
            cv2.line(image, (x + 3 * size // 4, y + size // 4), (x + size // 4, y + 3 * size // 4), (245, 245, 245), t)
