"""The detector's commands: ``roverbt dataset``, ``roverbt detect`` and ``roverbt eval-detector``."""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

from roverbt.common.course import load_course
from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.perception.object_detector import parse_input_size
from roverbt.perception.yolo_dataset import SPLITS, write_data_yaml, write_split
from roverbt.tools.detection_frames import DetectionFrames


def add_dataset_parser(sub: argparse._SubParsersAction, int_at_least) -> None:
    p = sub.add_parser("dataset", help="render a labelled road-object dataset in the YOLO layout")
    p.add_argument("out", help="folder to write (images/, labels/, data.yaml)")
    p.add_argument("--train", type=int_at_least(0), default=10000, help="training frames (default 10000)")
    p.add_argument("--val", type=int_at_least(0), default=1000, help="validation frames (default 1000)")
    p.add_argument("--test", type=int_at_least(0), default=1000, help="test frames (default 1000)")
    p.add_argument("--seed", type=int_at_least(0), default=0,
                   help="the splits use seeds S, S+1, S+2 (default 0); eval-detector uses another")
    p.add_argument("--world", metavar="FILE", help="simulator world description (default: built-in)")


def cmd_dataset(args: argparse.Namespace) -> int:
    root = Path(args.out)
    world = load_course(args.world)
    counts = {"train": args.train, "val": args.val, "test": args.test}
    written = []
    for offset, split in enumerate(SPLITS):
        if counts[split] == 0:
            continue
        frames = DetectionFrames(world, seed=args.seed + offset)
        n = write_split(root, split, itertools.islice(frames, counts[split]), ROAD_CLASSES)
        written.append(split)
        print(f"{split}: {n} frames in {root / 'images' / split}")
    print(f"wrote {write_data_yaml(root, ROAD_CLASSES, written)}")
    return 0


VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")


class InputError(ValueError):
    """A command-line path or value that cannot be used."""


def _imgsz(text: str) -> tuple[int, int]:
    """``--imgsz``: one positive int (square) or HxW such as 480x640 -> (height, width)."""
    try:
        return parse_input_size(text, "--imgsz")
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an input size: give N (square) or HxW such as 480x640, "
                                         "positive whole numbers") from None


def _add_model_options(p: argparse.ArgumentParser, int_at_least) -> None:
    p.add_argument("--model", metavar="FILE", help="ONNX model (default: the config's, else models/road_detector.onnx)")
    p.add_argument("--names", metavar="FILE", help="class names (data.yaml or one per line) for a model without them")
    p.add_argument("--conf", type=float, metavar="X", help="confidence threshold 0..1 (default from the config)")
    p.add_argument("--threads", type=int_at_least(1), help="onnxruntime threads (default from the config)")
    p.add_argument("--imgsz", type=_imgsz, metavar="N|HxW",
                   help="input size the model was trained at, for a dynamic-shape model without imgsz metadata "
                        "(default: the config's detector.input_size)")
    p.add_argument("--config", metavar="FILE", help="YAML file overriding settings (see `roverbt config`)")
    p.add_argument("--json", action="store_true", help="print JSON")


def add_detector_parsers(sub: argparse._SubParsersAction, int_at_least) -> None:
    d = sub.add_parser("detect", help="detect road objects in images or a video")
    d.add_argument("paths", nargs="+", metavar="PATH", help="image files, folders of images, or video files")
    d.add_argument("--save", metavar="DIR", help="write annotated images into DIR")
    _add_model_options(d, int_at_least)
    e = sub.add_parser("eval-detector", help="score the detector on fresh simulator frames")
    e.add_argument("--frames", type=int_at_least(1), default=500, help="frames to render (default 500)")
    e.add_argument("--seed", type=int_at_least(0), default=None,
                   help="frame seed (default 1000, never a training seed of `roverbt dataset`)")
    e.add_argument("--world", metavar="FILE", help="simulator world description (default: built-in)")
    _add_model_options(e, int_at_least)


def make_detector(args: argparse.Namespace):
    """The detector the config and the command line describe (raises ModelError / ConfigError)."""
    import dataclasses

    from roverbt.config import load_config
    from roverbt.perception.workers import make_road_detector

    config = load_config(args.config)
    dc = config.detector
    conf = dc.confidence if args.conf is None else args.conf
    if not 0.0 <= conf <= 1.0:
        raise InputError(f"--conf {conf} must lie between 0 and 1")
    detector = dataclasses.replace(dc, model=args.model or dc.model, names=args.names or dc.names, confidence=conf,
                                   threads=args.threads or dc.threads,
                                   input_size=dc.input_size if args.imgsz is None else args.imgsz)
    return make_road_detector(config.replace(detector=detector))


def _inputs(paths: list[str]) -> list[Path]:
    from roverbt.perception.yolo_dataset import IMAGE_SUFFIXES

    out = []
    for text in paths:
        p = Path(text)
        if p.is_dir():
            out += sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES + VIDEO_SUFFIXES)
        elif p.is_file():
            out.append(p)
        else:
            raise InputError(f"{p}: no such file or folder")
    return out


def _frames(path: Path):
    """(label, RGB frame or None) for an image, or for every frame of a video."""
    import cv2

    if path.suffix.lower() in VIDEO_SUFFIXES:
        cap = cv2.VideoCapture(str(path))
        if not cap.isOpened():
            yield str(path), None
            return
        i = 0
        while True:
            ok, bgr = cap.read()
            if not ok:
                break
            yield f"{path}#{i}", cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            i += 1
        cap.release()
        return
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    yield str(path), None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def annotate(frame, detections) -> object:
    """A BGR copy of an RGB frame with the detections drawn (for saving)."""
    import cv2

    colours = {"go": (255, 160, 0), "right": (255, 80, 200), "park": (200, 60, 0), "red": (0, 0, 255),
               "green": (0, 200, 0), "crosswalk": (0, 220, 255)}
    img = cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)
    for d in detections:
        x1, y1, x2, y2 = (int(round(v)) for v in d.box)
        colour = colours.get(d.name, (255, 255, 255))
        cv2.rectangle(img, (x1, y1), (x2, y2), colour, 2)
        text = f"{d.name} {d.score:.2f}" + (f" {d.distance_m:.2f}m" if d.distance_m is not None else "")
        cv2.putText(img, text, (x1, max(12, y1 - 4)), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA)
    return img


def cmd_detect(args: argparse.Namespace) -> int:
    import json
    import sys

    import cv2

    inputs = _inputs(args.paths)
    detector = make_detector(args)
    save = Path(args.save) if args.save else None
    if save is not None:
        save.mkdir(parents=True, exist_ok=True)
    done = skipped = 0
    for path in inputs:
        for label, frame in _frames(path):
            if frame is None:
                skipped += 1
                print(f"roverbt: skipped {label}: not a readable image or video", file=sys.stderr)
                continue
            detections = detector.detect(frame)
            done += 1
            if args.json:
                print(json.dumps({"input": label, "width": frame.shape[1], "height": frame.shape[0],
                                  "detections": [d.summary() for d in detections]}))
            else:
                found = ", ".join(f"{d.name} {d.score:.2f}"
                                  + (f" at {d.distance_m:.2f} m" if d.distance_m is not None else "")
                                  for d in detections)
                print(f"{label}: {found or 'nothing'}")
            if save is not None:
                name = Path(label.replace("#", "_")).stem + ".jpg"
                cv2.imwrite(str(save / name), annotate(frame, detections))
    if skipped:
        print(f"roverbt: {skipped} input(s) skipped, {done} processed", file=sys.stderr)
    if done == 0:
        print("roverbt: error: no input could be read (give image or video files)", file=sys.stderr)
        return 2
    return 0


def cmd_eval_detector(args: argparse.Namespace) -> int:
    import json

    from roverbt.tools.detector_eval import EVAL_SEED, evaluate_detector

    detector = make_detector(args)
    world = load_course(args.world) if args.world else None
    result = evaluate_detector(detector, args.frames, EVAL_SEED if args.seed is None else args.seed, world)
    if args.json:
        print(json.dumps(result))
        return 0
    for k, v in result.items():
        if isinstance(v, dict):
            print(f"{k}:")
            for c, x in v.items():
                print(f"  {c:<22} {x}")
        else:
            print(f"{k:<24} {v}")
    return 0
