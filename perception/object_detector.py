"""Road-object detector on onnxruntime: letterbox, inference, YOLO decoding, NMS, ground distances.

Takes roverbt's own model or a user's YOLOv5 / YOLOv8 / YOLO11 ONNX export, as long as its classes
are the six road classes (in any order). Class names come from the model's ``names`` metadata (as
Ultralytics exporters write it) or from a names file. The input size is the graph's when it is static;
for a dynamic-shape export it is the one given (``detector.input_size``), else the ``imgsz`` metadata.
"""

from __future__ import annotations

import ast
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml

from roverbt.common.camera_model import CameraModel
from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.models import model_path
from roverbt.perception.letterbox import Letterbox, letterbox
from roverbt.perception.road_facts import RoadObjects
from roverbt.perception.yolo_decode import LayoutError, decode, nms, output_layout

MIN_FRAME_SIDE = 16
INPUT_SIZE_FORM = "two positive whole numbers (height, width) such as [480, 640], or text N (square) or HxW"


class ModelError(ValueError):
    """A model file that cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class Detection:
    """One detected object.

    Attributes:
        name: class name.
        score: confidence 0..1.
        box: (x1, y1, x2, y2) in input-image pixels.
        ground: (x forward, y left) of the box's bottom centre in the car frame, metres, from the camera
            model and the class's bottom height; None when the frame is not the camera's size.
    """

    name: str
    score: float
    box: tuple[float, float, float, float]
    ground: tuple[float, float] | None = None

    @property
    def distance_m(self) -> float | None:
        """Forward ground distance from the car's centre, or None."""
        return None if self.ground is None else self.ground[0]

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"class": self.name, "score": round(self.score, 4),
                               "box": [round(v, 1) for v in self.box]}
        if self.ground is not None:
            out["ground_m"] = [round(v, 3) for v in self.ground]
        return out


def parse_input_size(value: Any, where: str = "input_size") -> tuple[int, int]:
    """(height, width) from two positive ints (a list or tuple), or from text ``N`` (square) or ``HxW``.

    Raises:
        ValueError: anything else; the message names ``where`` and says what is accepted.
    """
    parts: Any = value
    if isinstance(value, str):
        text = value.strip().lower()
        pieces = text.split("x")
        parts = None
        if len(pieces) in (1, 2) and all(p.strip().isascii() and p.strip().isdigit() for p in pieces):
            parts = [int(p) for p in pieces] * (3 - len(pieces))
    if (isinstance(parts, list | tuple) and len(parts) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in parts)):
        return int(parts[0]), int(parts[1])
    raise ValueError(f"{where} {value!r} is not an input size: give {INPUT_SIZE_FORM}")


def parse_names(value: Any, where: str) -> tuple[str, ...]:
    """Class names from a ``names`` entry: a list, an index -> name mapping, or their text form."""
    if isinstance(value, str):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            raise ModelError(f"{where}: 'names' is not a list or mapping of class names") from None
    if isinstance(value, dict):
        try:
            value = [value[k] for k in sorted(value, key=int)]
        except (TypeError, ValueError):
            raise ModelError(f"{where}: 'names' keys must be class indices") from None
    if not isinstance(value, list | tuple) or not value:
        raise ModelError(f"{where}: 'names' is not a list or mapping of class names")
    return tuple(str(v) for v in value)


def read_names_file(path: str | Path) -> tuple[str, ...]:
    """Class names from a data.yaml (its ``names``), a YAML list, or a text file with one name per line."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ModelError(f"{p}: cannot read names file ({exc.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        data = None
    if isinstance(data, dict) and "names" in data:
        return parse_names(data["names"], str(p))
    if isinstance(data, list):
        return parse_names(data, str(p))
    names = tuple(line.strip() for line in text.splitlines() if line.strip())
    if not names:
        raise ModelError(f"{p}: no class names in the file")
    return names


def check_road_classes(names: tuple[str, ...], where: str) -> None:
    """Raises ModelError unless ``names`` are exactly the six road classes (any order)."""
    if len(names) != len(ROAD_CLASSES) or set(names) != set(ROAD_CLASSES):
        raise ModelError(f"{where}: class names {list(names)} do not match the six roverbt needs: "
                         f"{', '.join(ROAD_CLASSES)} (pass --names FILE for a model without them)")


def _session(path: Path, threads: int) -> Any:
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    opts.log_severity_level = 3
    try:
        return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    except Exception as exc:  # noqa: BLE001 - onnxruntime raises its own exception types for bad files
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(f"{path}: not a usable ONNX model ({reason[:160]})") from None


def _box_bottom_heights() -> dict[str, float]:
    return {"go": 0.12, "right": 0.12, "park": 0.12, "red": 0.18, "green": 0.18, "crosswalk": 0.0}


@dataclass(frozen=True)
class DetectorConfig:
    """The road-object detector (onnxruntime).

    Attributes:
        model: ONNX file (ours or a YOLOv5 / YOLOv8 / YOLO11 export); None uses models/road_detector.onnx.
        names: class-names file (a data.yaml, or one name per line) for a model without ``names`` metadata.
        confidence: lowest score a detection may have. The vendor uses 0.75; 0.3 was chosen on the validation
            frames (seed 1) for the shipped model: precision 1.0 at recall 0.988 there (models/road_detector.md).
        iou: NMS overlap above which the weaker box of a class is dropped.
        threads: onnxruntime intra-op threads.
        box_bottom_m: height above the ground of each class's box bottom edge, for ground distances: the sign
            faces' lower edge, the traffic-light housing's lower edge, the crosswalk's near edge.
        input_size: (height, width) the model was trained at; needed only for a dynamic-shape model without
            ``imgsz`` metadata (a static input shape is read from the graph, and must then agree with it).
    """

    model: str | None = None
    names: str | None = None
    confidence: float = 0.3
    iou: float = 0.45
    threads: int = 2
    box_bottom_m: dict[str, float] = field(default_factory=_box_bottom_heights)
    input_size: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        if self.input_size is not None:  # YAML gives a list; keep a tuple of ints
            object.__setattr__(self, "input_size", parse_input_size(self.input_size, "detector.input_size"))


class ObjectDetector:
    """Perception worker: ``process(frame, stamp)`` -> :class:`RoadObjects`.

    Args:
        model: ONNX file (None: the shipped model).
        names: class-names file for a model without ``names`` metadata.
        confidence: lowest score kept.
        iou: NMS overlap threshold.
        threads: onnxruntime intra-op threads.
        camera: camera model for ground distances (None: no ground estimates).
        box_bottom_m: height above ground of each class's box bottom edge.
        input_size: (height, width) the model was trained at, for a dynamic-shape model; it wins over the
            model's ``imgsz`` metadata. None: the graph's static shape, else the ``imgsz`` metadata.

    Raises:
        ModelError: missing or corrupt file, an input that is not ``[1, 3, H, W]``, a dynamic input size with
            neither ``input_size`` nor ``imgsz`` metadata, an ``input_size`` that differs from a static input
            shape, an output in neither YOLO layout, or class names that are not the six road classes.
        ValueError: ``input_size`` is not two positive ints.
    """

    def __init__(self, model: str | Path | None = None, names: str | Path | None = None, confidence: float = 0.5,
                 iou: float = 0.45, threads: int = 2, camera: CameraModel | None = None,
                 box_bottom_m: dict[str, float] | None = None, input_size: tuple[int, int] | None = None) -> None:
        given = None if input_size is None else parse_input_size(input_size)
        path = Path(model) if model is not None else model_path("road_detector.onnx")
        if not path.is_file():
            raise ModelError(f"{path}: no such model file" + (" (pass --model FILE)" if model is None else ""))
        self.path = path
        self.confidence = confidence
        self.iou = iou
        self.camera = camera
        self.box_bottom_m = dict(box_bottom_m or {})
        self.session = _session(path, threads)
        meta = self.session.get_modelmeta().custom_metadata_map
        if names is not None:
            self.names = read_names_file(names)
        elif "names" in meta:
            self.names = parse_names(meta["names"], f"{path} metadata")
        else:
            raise ModelError(f"{path}: no 'names' in the model's metadata; pass --names FILE (a data.yaml)")
        check_road_classes(self.names, str(path))
        inp = self.session.get_inputs()[0]
        self.input_name = inp.name
        self.input_size = self._input_size(inp.shape, meta, given)
        self.input_dtype = np.float16 if inp.type == "tensor(float16)" else np.float32
        if inp.type not in ("tensor(float)", "tensor(float16)"):
            raise ModelError(f"{path}: input {inp.name!r} is {inp.type}; a float image tensor is needed")
        self._buffer = np.empty((*self.input_size, 3), np.uint8)
        try:
            out = self.session.run(None, {self.input_name: np.zeros((1, 3, *self.input_size), self.input_dtype)})[0]
        except Exception as exc:  # noqa: BLE001 - a graph that loads but cannot run on its own input size
            raise ModelError(f"{path}: inference on a {list(self.input_size)} input failed ({exc})") from None
        try:
            self.layout = output_layout(np.shape(out), len(self.names))
        except LayoutError as exc:
            raise ModelError(f"{path}: {exc}") from None
        self.skipped_frames = 0
        # Per class, a finer measurement of a detection's ground point from the frame (None: not measurable).
        self.ground_refiners: dict[str, Callable[[np.ndarray, Detection], tuple[float, float] | None]] = {}

    def _input_size(self, shape: list, meta: dict[str, str], given: tuple[int, int] | None) -> tuple[int, int]:
        """A static shape, else ``given``, else the ``imgsz`` metadata; never a guess."""
        if len(shape) != 4 or shape[1] != 3:
            raise ModelError(f"{self.path}: input shape {list(shape)} is not [1, 3, H, W]")
        h, w = shape[2], shape[3]
        if isinstance(h, int) and isinstance(w, int) and h > 0 and w > 0:
            if given is not None and given != (h, w):
                raise ModelError(f"{self.path}: the model's input is fixed at {h}x{w} and the configured input size "
                                 f"{given[0]}x{given[1]} differs; drop detector.input_size / --imgsz, or export the "
                                 f"model again at {given[0]}x{given[1]}")
            return h, w
        if given is not None:
            return given
        hint = "give the size it was trained at with detector.input_size (or --imgsz on detect / eval-detector)"
        size = meta.get("imgsz")
        if not size:
            raise ModelError(f"{self.path}: the model's input size is dynamic and it carries no 'imgsz' metadata; "
                             f"{hint}")
        try:
            value = ast.literal_eval(size.strip())
            return parse_input_size([value, value] if isinstance(value, int) else list(value))
        except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
            raise ModelError(f"{self.path}: the model's input size is dynamic and its 'imgsz' metadata {size[:40]!r} "
                             f"is not a size; {hint}") from None

    def preprocess(self, frame: np.ndarray) -> tuple[np.ndarray, Letterbox]:
        """RGB uint8 frame -> (NCHW blob in 0..1, placement)."""
        img, place = letterbox(frame, self.input_size, self._buffer)
        blob = cv2.dnn.blobFromImage(img, 1.0 / 255.0)
        return (blob if self.input_dtype == np.float32 else blob.astype(self.input_dtype)), place

    def infer(self, blob: np.ndarray) -> np.ndarray:
        return self.session.run(None, {self.input_name: blob})[0]

    def postprocess(self, output: np.ndarray, place: Letterbox, frame_shape: tuple[int, ...],
                    confidence: float | None = None) -> list[Detection]:
        """Raw output -> detections in image pixels, best first, with ground positions where possible.

        Args:
            confidence: lowest score kept for this call (None: the detector's threshold).
        """
        conf = self.confidence if confidence is None else confidence
        kept = nms(decode(np.asarray(output, np.float32), self.layout, conf), self.iou)
        h, w = frame_shape[:2]
        boxes = place.to_image(kept.boxes)
        boxes[:, [0, 2]] = boxes[:, [0, 2]].clip(0, w)
        boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(0, h)
        names = [self.names[i] for i in kept.class_ids]
        grounds = self._ground(boxes, names, w, h)
        return [Detection(n, float(s), tuple(float(v) for v in b), g)
                for n, s, b, g in zip(names, kept.scores, boxes, grounds, strict=True)]

    def _ground(self, boxes: np.ndarray, names: list[str], w: int, h: int) -> list[tuple[float, float] | None]:
        cam = self.camera
        if cam is None or (w, h) != (cam.width, cam.height):
            return [None] * len(names)
        out: list[tuple[float, float] | None] = []
        for box, name in zip(boxes, names, strict=True):
            foot = cam.pixels_to_plane(np.array([[(box[0] + box[2]) / 2, box[3]]]), self.box_bottom_m.get(name, 0.0))[0]
            out.append((float(foot[0]), float(foot[1])) if np.isfinite(foot).all() else None)
        return out

    def detect(self, frame: np.ndarray) -> list[Detection]:
        """Detections in one RGB uint8 frame (ground points refined where a refiner is set for the class)."""
        blob, place = self.preprocess(frame)
        found = self.postprocess(self.infer(blob), place, frame.shape)
        if self.ground_refiners:
            found = [replace(d, ground=self.ground_refiners[d.name](frame, d)) if d.name in self.ground_refiners
                     and d.ground is not None else d for d in found]
        return found

    def process(self, frame: Any, stamp: float) -> RoadObjects:
        """The worker's step: a frame that is not an (H, W, 3) uint8 image is skipped and counted."""
        if not usable_frame(frame):
            self.skipped_frames += 1
            return RoadObjects.skipped()
        return RoadObjects(tuple(self.detect(frame)))


def usable_frame(frame: Any) -> bool:
    """True for an RGB uint8 image of at least 16 x 16 pixels."""
    return (isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
            and min(frame.shape[:2]) >= MIN_FRAME_SIDE)
