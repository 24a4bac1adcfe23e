"""Tiny hand-made ONNX graphs standing in for YOLO exports: a fixed raw output, whatever the image."""

from __future__ import annotations

from pathlib import Path

import numpy as np

onnx = __import__("pytest").importorskip("onnx")
from onnx import TensorProto, helper, numpy_helper  # noqa: E402

from roverbt.common.road_classes import ROAD_CLASSES  # noqa: E402


def constant_model(path: Path, output: np.ndarray, input_shape: tuple = (1, 3, 640, 640),
                   names: object = None, input_type: int = TensorProto.FLOAT) -> Path:
    """Writes a graph whose output is ``output`` plus 0 x the image's mean (so the input is really read).

    Args:
        names: written as the ``names`` metadata entry (str() of it, as Ultralytics does); None writes none.
    """
    const = numpy_helper.from_array(output.astype(np.float32), "raw")
    nodes = [
        helper.make_node("ReduceMean", ["images"], ["mean"], keepdims=0),
        helper.make_node("Cast", ["mean"], ["mean_f"], to=TensorProto.FLOAT),
        helper.make_node("Mul", ["mean_f", "zero"], ["nothing"]),
        helper.make_node("Add", ["raw", "nothing"], ["output0"]),
    ]
    graph = helper.make_graph(
        nodes, "yolo_stand_in",
        [helper.make_tensor_value_info("images", input_type, list(input_shape))],
        [helper.make_tensor_value_info("output0", TensorProto.FLOAT, list(output.shape))],
        initializer=[const, numpy_helper.from_array(np.zeros((), np.float32), "zero")],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    if names is not None:
        entry = model.metadata_props.add()
        entry.key, entry.value = "names", str(names)
    onnx.save(model, str(path))
    return path


def ultralytics_names(order: tuple[str, ...] = ROAD_CLASSES) -> dict[int, str]:
    return dict(enumerate(order))


def yolov5_rows(boxes: list[tuple[float, float, float, float, float, int, float]], classes: int = 6,
                filler: int = 20) -> np.ndarray:
    """[1, N, 5 + C] from (cx, cy, w, h, objectness, class, class score) rows, padded with empty rows."""
    out = np.zeros((1, len(boxes) + filler, 5 + classes), np.float32)
    out[0, :, :4] = (100.0, 100.0, 10.0, 10.0)
    for i, (cx, cy, w, h, obj, c, score) in enumerate(boxes):
        out[0, i, :5] = (cx, cy, w, h, obj)
        out[0, i, 5 + c] = score
    return out


def yolov8_columns(boxes: list[tuple[float, float, float, float, int, float]], classes: int = 6,
                   filler: int = 20) -> np.ndarray:
    """[1, 4 + C, N] from (cx, cy, w, h, class, score) columns, padded with empty columns."""
    out = np.zeros((1, 4 + classes, len(boxes) + filler), np.float32)
    out[0, :4, :] = np.array([100.0, 100.0, 10.0, 10.0])[:, None]
    for i, (cx, cy, w, h, c, score) in enumerate(boxes):
        out[0, :4, i] = (cx, cy, w, h)
        out[0, 4 + c, i] = score
    return out


def add_metadata(path: Path, **entries: object) -> Path:
    """Adds ``key = str(value)`` metadata entries to a saved model (e.g. ``imgsz=[480, 640]``, as Ultralytics does)."""
    model = onnx.load(str(path))
    for key, value in entries.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, str(value)
    onnx.save(model, str(path))
    return path
