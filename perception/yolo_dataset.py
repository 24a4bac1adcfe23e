"""Datasets in the standard YOLO layout: ``images/SPLIT/*.jpg``, ``labels/SPLIT/*.txt`` with one
``class cx cy w h`` line per object (normalised to the image size), and a ``data.yaml`` naming the
classes, so the same data trains our detector or any off-the-shelf YOLO.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np
import yaml

SPLITS = ("train", "val", "test")
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")


class Label(Protocol):
    name: str
    box: tuple[float, float, float, float]


class LabelledFrame(Protocol):
    """An image and its labels (class name and pixel box ``x1, y1, x2, y2`` each), e.g. a simulator frame."""

    image: np.ndarray
    labels: Sequence[Label]


class DatasetError(ValueError):
    """A dataset folder that cannot be read; the message names the file and the problem."""


def label_lines(frame: LabelledFrame, names: tuple[str, ...]) -> list[str]:
    """The YOLO label lines of a frame's labels."""
    h, w = frame.image.shape[:2]
    lines = []
    for b in frame.labels:
        x1, y1, x2, y2 = b.box
        lines.append(f"{names.index(b.name)} {(x1 + x2) / 2 / w:.6f} {(y1 + y2) / 2 / h:.6f} "
                     f"{(x2 - x1) / w:.6f} {(y2 - y1) / h:.6f}")
    return lines


def write_split(root: Path, split: str, frames: Iterable[LabelledFrame], names: tuple[str, ...],
                quality: int = 92) -> int:
    """Writes frames as ``images/SPLIT/NNNNNN.jpg`` and their labels; returns how many were written."""
    images, labels = root / "images" / split, root / "labels" / split
    images.mkdir(parents=True, exist_ok=True)
    labels.mkdir(parents=True, exist_ok=True)
    n = 0
    for n, frame in enumerate(frames, start=1):
        stem = f"{n - 1:06d}"
        cv2.imwrite(str(images / f"{stem}.jpg"), cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR),
                    [cv2.IMWRITE_JPEG_QUALITY, quality])
        text = "\n".join(label_lines(frame, names))
        (labels / f"{stem}.txt").write_text(text + "\n" if text else "")
    return n


def write_data_yaml(root: Path, names: tuple[str, ...], splits: Iterable[str] = SPLITS) -> Path:
    """Writes ``data.yaml`` (Ultralytics style: path, split folders, ``names`` by index)."""
    data = {"path": str(root.resolve()), **{s: f"images/{s}" for s in splits},
            "nc": len(names), "names": dict(enumerate(names))}
    path = root / "data.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def read_names(root: Path) -> tuple[str, ...]:
    """Class names from a dataset's ``data.yaml`` (a list or an index -> name mapping)."""
    path = root / "data.yaml"
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read ({exc.strerror})") from None
    names = data.get("names") if isinstance(data, dict) else None
    if isinstance(names, dict):
        names = [names[k] for k in sorted(names, key=int)]
    if not isinstance(names, list) or not names:
        raise DatasetError(f"{path}: no 'names' list of classes")
    return tuple(str(n) for n in names)


def read_labels(path: Path, classes: int) -> np.ndarray:
    """Label rows (N, 5) of ``class cx cy w h`` from a YOLO label file; an absent file means no objects."""
    text = path.read_text() if path.exists() else ""
    if not text.strip():
        return np.zeros((0, 5), np.float32)
    try:
        rows = np.array([[float(v) for v in line.split()] for line in text.splitlines() if line.strip()],
                        np.float32)
    except ValueError:
        raise DatasetError(f"{path}: lines must be 'class cx cy w h'") from None
    if rows.ndim != 2:
        raise DatasetError(f"{path}: lines must be 'class cx cy w h'")
    if rows.shape[1] != 5 or (rows[:, 0] < 0).any() or (rows[:, 0] >= classes).any() or (rows[:, 1:] < 0).any():
        raise DatasetError(f"{path}: lines must be 'class cx cy w h' with 0 <= class < {classes}")
    return rows


def iter_split(root: Path, split: str, classes: int) -> Iterator[tuple[Path, np.ndarray]]:
    """Yields (image path, label rows) for every image of a split, in name order."""
    folder = root / "images" / split
    if not folder.is_dir():
        raise DatasetError(f"{folder}: no such split folder")
    for image in sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES):
        yield image, read_labels(root / "labels" / split / f"{image.stem}.txt", classes)
