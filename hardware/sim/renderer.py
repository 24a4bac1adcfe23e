"""Camera renderer: the ground by one homography warp of a top-down texture, upright props as billboards."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

from roverbt.common.camera_model import CameraModel
from roverbt.common.course import CourseMap
from roverbt.hardware.sim.ground import GroundTexture, paint_ground
from roverbt.hardware.sim.sprites import prop_sprite

if TYPE_CHECKING:
    from roverbt.hardware.sim.person import PosedPerson

POLE_WIDTH_M = 0.012
LIGHT_WIDTH_M = 0.06  # traffic-light housing
LIGHT_HEIGHT_M = 0.12


@dataclass(frozen=True)
class RenderOptions:
    """Image degradations for robustness tests; the defaults render a clean frame.

    Attributes:
        noise_std: standard deviation of additive Gaussian pixel noise (0..255 scale).
        blur_sigma: Gaussian blur sigma in pixels (motion/focus blur stand-in).
        brightness: multiplies all channels (lighting level).
        color_cast: per-channel RGB gains (white balance error).
    """

    noise_std: float = 0.0
    blur_sigma: float = 0.0
    brightness: float = 1.0
    color_cast: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @property
    def clean(self) -> bool:
        return (
            self.noise_std == 0
            and self.blur_sigma == 0
            and self.brightness == 1.0
            and self.color_cast == (1.0, 1.0, 1.0)
        )


@dataclass(frozen=True)
class Billboard:
    """An upright picture standing on the ground at (x, y), facing ``yaw`` (the direction its face looks)."""

    x: float
    y: float
    yaw: float
    bottom: float
    width: float
    height: float
    sprite: np.ndarray

    def corners(self) -> np.ndarray:
        """World 3-D corners: top-left, top-right, bottom-right, bottom-left as seen from the front."""
        # Seen from the front, the viewer's right is the face direction rotated by +90 deg.
        rx, ry = -math.sin(self.yaw), math.cos(self.yaw)
        hw = self.width / 2
        top, bot = self.bottom + self.height, self.bottom
        return np.array(
            [
                [self.x - rx * hw, self.y - ry * hw, top],
                [self.x + rx * hw, self.y + ry * hw, top],
                [self.x + rx * hw, self.y + ry * hw, bot],
                [self.x - rx * hw, self.y - ry * hw, bot],
            ]
        )


def world_to_car(pose: tuple[float, float, float]) -> np.ndarray:
    """3x3 planar transform taking world (x, y, 1) into the car frame of ``pose`` = (x, y, yaw)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, -c * x - s * y], [-s, c, s * x - c * y], [0.0, 0.0, 1.0]])


class Renderer:
    """Renders what the car's camera sees from a pose.

    Args:
        world: the loaded world.
        camera: intrinsics and mount.
        resolution_m: ground texture resolution (metres per pixel).
        ground: an already painted texture of the same world (renderers for several cameras share one).
    """

    def __init__(self, world: CourseMap, camera: CameraModel, resolution_m: float = 0.002,
                 ground: GroundTexture | None = None) -> None:
        self.world = world
        self.camera = camera
        self.ground: GroundTexture = ground or paint_ground(world, resolution_m)
        self._floor = tuple(int(v) for v in world.colors["floor"])
        self._backdrop = np.array(world.colors["backdrop"], np.uint8)
        self._first_row = max(0, min(camera.height, int(math.floor(camera.horizon_row() + 2.0))))
        self._image_from_car = camera.ground_to_image()
        self._static = self._static_billboards()

    def _static_billboards(self) -> list[tuple[dict, Billboard]]:
        out = []
        self._face_heights: dict[int, float] = {}
        track = self.world.track
        for prop in self.world.props:
            if prop["type"] not in ("sign", "traffic_light"):
                continue
            x, y, heading = track.pose_at(prop["s"], float(prop.get("lateral", 0.12)))
            facing = heading + math.pi  # faces the oncoming car
            if prop["type"] == "sign":
                kind, width, face_h = prop["kind"], float(prop.get("size", 0.10)), float(prop.get("size", 0.10))
                top = float(prop.get("height", 0.22))
            else:
                kind, width, face_h = "traffic_light", LIGHT_WIDTH_M, LIGHT_HEIGHT_M
                top = float(prop.get("height", 0.30))
            sprite = prop_sprite(kind, None, face_h / top, POLE_WIDTH_M / width)
            self._face_heights[id(prop)] = face_h
            out.append((prop, Billboard(x, y, facing, 0.0, width, top, sprite)))
        self._corners = np.array([b.corners() for _, b in out]).reshape(-1, 4, 3) if out else np.zeros((0, 4, 3))
        return out

    def billboards(self, light_state: str | None) -> list[Billboard]:
        """The upright props, with the traffic light's sprite for ``light_state``."""
        out: list[Billboard] = []
        for prop, board in self._static:
            if prop["type"] == "traffic_light" and light_state is not None:
                sprite = prop_sprite("traffic_light", light_state, LIGHT_HEIGHT_M / board.height,
                                     POLE_WIDTH_M / board.width)
                board = Billboard(board.x, board.y, board.yaw, board.bottom, board.width, board.height, sprite)
            out.append(board)
        return out

    def render(
        self,
        pose: tuple[float, float, float],
        light_state: str | None = None,
        options: RenderOptions | None = None,
        rng: np.random.Generator | None = None,
        people: Sequence[PosedPerson] = (),
    ) -> np.ndarray:
        """Renders one RGB uint8 frame of shape (height, width, 3) from car ``pose`` (x, y, yaw), with ``people``
        (posed, see :mod:`roverbt.hardware.sim.person`) drawn among the upright props, far to near."""
        cam = self.camera
        frame = np.empty((cam.height, cam.width, 3), np.uint8)
        r0 = self._first_row
        frame[:r0] = self._backdrop
        if r0 < cam.height:
            m = self._image_from_car @ world_to_car(pose) @ self.ground.world_from_tex
            m = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -r0], [0.0, 0.0, 1.0]]) @ m
            cv2.warpPerspective(
                self.ground.image,
                m,
                (cam.width, cam.height - r0),
                dst=frame[r0:],
                flags=cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_CONSTANT,
                borderValue=self._floor,
            )
        self._draw_billboards(frame, pose, light_state, people)
        if options is not None and not options.clean:
            frame = degrade(frame, options, rng or np.random.default_rng(0))
        return frame

    def _project(self, corners: np.ndarray, pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (..., 4, 2) and depths (..., 4) of world corners (..., 4, 3) seen from ``pose``."""
        to_car = world_to_car(pose)
        flat = corners.reshape(-1, 3)
        xy = flat[:, :2] @ to_car[:2, :2].T + to_car[:2, 2]
        px, depth = self.camera.points_to_pixels(np.column_stack([xy, flat[:, 2]]))
        return px.reshape(corners.shape[:-1] + (2,)), depth.reshape(corners.shape[:-1])

    def _draw_billboards(self, frame: np.ndarray, pose: tuple[float, float, float], light_state: str | None,
                         people: Sequence[PosedPerson] = ()) -> None:
        if people:
            self._draw_with_people(frame, pose, light_state, people)
            return
        if not self._static:
            return
        px, depth = self._project(self._corners, pose)
        h, w = frame.shape[:2]
        visible = (
            (depth.min(axis=1) > 0.05)
            & (px[:, :, 0].max(axis=1) >= 0)
            & (px[:, :, 0].min(axis=1) < w)
            & (px[:, :, 1].max(axis=1) >= 0)
            & (px[:, :, 1].min(axis=1) < h)
        )
        if not visible.any():
            return
        boards = self.billboards(light_state)
        for i in sorted(np.flatnonzero(visible), key=lambda j: -depth[j].mean()):
            _paste(frame, boards[i].sprite, px[i])

    def _draw_with_people(self, frame: np.ndarray, pose: tuple[float, float, float], light_state: str | None,
                          people: Sequence[PosedPerson]) -> None:
        """Draws the upright props and the people in one order, far to near (a prop by its face's mean depth, a
        person by its body centre's)."""
        items: list[tuple[float, int, object]] = []
        if self._static:
            px, depth = self._project(self._corners, pose)
            h, w = frame.shape[:2]
            visible = ((depth.min(axis=1) > 0.05) & (px[:, :, 0].max(axis=1) >= 0) & (px[:, :, 0].min(axis=1) < w)
                       & (px[:, :, 1].max(axis=1) >= 0) & (px[:, :, 1].min(axis=1) < h))
            if visible.any():
                boards = self.billboards(light_state)
                items += [(float(depth[i].mean()), 0, (boards[i].sprite, px[i])) for i in np.flatnonzero(visible)]
        for person in people:
            d = person.depth(self.camera, pose)
            if d is not None:
                items.append((d, 1, person))
        for _, kind, what in sorted(items, key=lambda item: -item[0]):
            if kind == 0:
                _paste(frame, *what)
            else:
                what.draw(frame, self.camera, pose)

    def prop_face(self, prop: dict) -> Billboard | None:
        """The face of an upright prop (a sign's plate, the light's housing) as a billboard; None for others."""
        for p, board in self._static:
            if p is prop:
                face_h = self._face_heights[id(prop)]
                return Billboard(board.x, board.y, board.yaw, board.height - face_h, board.width, face_h, board.sprite)
        return None

    def project(self, points: np.ndarray, pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (..., 2) and depths (...) of world points (..., 3) seen from ``pose``."""
        return self._project(points, pose)

    def prop_pixels(self, prop: dict, pose: tuple[float, float, float]) -> np.ndarray | None:
        """Image corners (4, 2) of an upright prop's face (TL, TR, BR, BL) seen from ``pose``; None if behind."""
        face = self.prop_face(prop)
        if face is None:
            return None
        px, depth = self._project(face.corners()[None], pose)
        return None if depth.min() < 0.05 else px[0]


def _paste(frame: np.ndarray, sprite: np.ndarray, dst: np.ndarray) -> None:
    """Warps an RGBA sprite onto ``frame`` with its corners at ``dst`` (TL, TR, BR, BL), clipped to the frame."""
    h, w = frame.shape[:2]
    x0 = max(0, int(math.floor(dst[:, 0].min())))
    y0 = max(0, int(math.floor(dst[:, 1].min())))
    x1 = min(w, int(math.ceil(dst[:, 0].max())) + 1)
    y1 = min(h, int(math.ceil(dst[:, 1].max())) + 1)
    if x1 <= x0 or y1 <= y0:
        return
    sh, sw = sprite.shape[:2]
    # Pixel k of the sprite and of the frame is centred on coordinate k: the sprite's outer edges are at -0.5
    # and size - 0.5, and those go onto the corners.
    src = np.array([[-0.5, -0.5], [sw - 0.5, -0.5], [sw - 0.5, sh - 0.5], [-0.5, sh - 0.5]], np.float32)
    m = cv2.getPerspectiveTransform(src, (dst - [x0, y0]).astype(np.float32))
    patch = cv2.warpPerspective(
        sprite, m, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0)
    )
    # Hard alpha: sprites are opaque shapes; a copy under a mask is several times cheaper than blending.
    roi = frame[y0:y1, x0:x1]
    np.copyto(roi, patch[:, :, :3], where=patch[:, :, 3:4] > 127)


_NOISE_POOL_FRAMES = 4


@functools.cache
def _noise_pool(std: float, height: int, width: int) -> np.ndarray:
    """A tall block of Gaussian noise (int16); frames take a random window of it, which is far cheaper
    than drawing 900k fresh samples per frame."""
    return np.random.default_rng(0).normal(0.0, std, (height * _NOISE_POOL_FRAMES, width, 3)).round().astype(np.int16)


def degrade(frame: np.ndarray, options: RenderOptions, rng: np.random.Generator) -> np.ndarray:
    """Applies lighting, colour cast, blur and noise to a rendered frame."""
    out = frame
    gains = np.array(options.color_cast, np.float64) * options.brightness
    if not np.allclose(gains, 1.0):
        out = cv2.multiply(out, (*gains.tolist(), 0.0), dtype=cv2.CV_8U)
    if options.blur_sigma > 0:
        out = cv2.GaussianBlur(out, (0, 0), options.blur_sigma)
    if options.noise_std > 0:
        h, w = out.shape[:2]
        pool = _noise_pool(float(options.noise_std), h, w)
        row = int(rng.integers(0, pool.shape[0] - h + 1))
        out = cv2.add(out, pool[row:row + h], dtype=cv2.CV_8U)
    return out
