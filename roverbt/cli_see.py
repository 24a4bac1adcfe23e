"""``roverbt see``: people and objects by MediaPipe in images, folders, videos or a camera.

``roverbt see pose|hands|face|face-mesh|segment|objectron SOURCE... [--save DIR | --out VIDEO] [--json]
[--background IMAGE | --blur] [--camera N]`` runs the registered worker (``pose``, ``hands``, ``face``,
``face-mesh``, ``segmentation``, ``objectron``) on every frame: still images in static-image mode (each detected
afresh), videos and the camera in tracking mode (reset for each video). ``--json`` prints one object per frame,
coordinates in the input's pixels; ``--save`` writes annotated images, ``--out`` one annotated video. Unreadable
inputs are skipped and counted; a missing model file is refused in one line (exit 2) before anything runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from roverbt.cli_detector import VIDEO_SUFFIXES, InputError, _inputs

# what -> (registry name of the worker, its config section)
SEE = {"pose": ("pose", "pose"), "hands": ("hands", "hands"), "face": ("face", "face"),
       "face-mesh": ("face-mesh", "face_mesh"), "segment": ("segmentation", "segmentation"),
       "objectron": ("objectron", "objectron")}
OBJECTRON_NAMES = ("Cup", "Shoe", "Chair", "Camera")
IMAGE_FPS = 1.0  # a still image lasts a second in an --out video
CAMERA_FPS = 30.0


def _intermixed(parser: argparse.ArgumentParser) -> None:
    """Lets options stand between ``what`` and the SOURCEs (``see pose --json a.png``): argparse alone binds an
    optional list of positionals the first time it meets one, so SOURCEs after an option would be refused."""

    class Intermixed(type(parser)):
        def parse_known_args(self, args=None, namespace=None):
            if getattr(self, "_intermixing", False):  # parse_known_intermixed_args calls back here
                return super().parse_known_args(args, namespace)
            self._intermixing = True
            try:
                return self.parse_known_intermixed_args(args, namespace)
            finally:
                self._intermixing = False

    parser.__class__ = Intermixed


def add_see_parser(sub: argparse._SubParsersAction, int_at_least) -> None:
    p = sub.add_parser("see", help="people and objects by MediaPipe in images, videos or a camera")
    _intermixed(p)
    p.add_argument("what", choices=tuple(SEE), help="pose, hands, face, face-mesh, segment or objectron")
    p.add_argument("paths", nargs="*", metavar="SOURCE", help="image files, folders of images, or video files")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--save", metavar="DIR", help="write annotated images into DIR")
    out.add_argument("--out", metavar="VIDEO", help="write the annotated frames into one video file")
    p.add_argument("--json", action="store_true", help="print one JSON object per frame")
    background = p.add_mutually_exclusive_group()
    background.add_argument("--background", metavar="IMAGE",
                            help="segment: the person over this image (resized to the frame) instead of grey")
    background.add_argument("--blur", action="store_true", help="segment: the person over the blurred frame")
    p.add_argument("--camera", metavar="N", type=int_at_least(0), help="read camera N after the SOURCEs (Ctrl-C ends)")
    p.add_argument("--frames", metavar="N", type=int_at_least(1), help="at most N frames of each video and the camera")
    p.add_argument("--conf", type=float, metavar="X", help="min_detection_confidence 0..1 (default from the config)")
    p.add_argument("--model-complexity", type=int, choices=(0, 1, 2),
                   help="pose: 0, 1 or 2 (the mediapipe wheel has 1 only); hands: 0 or 1")
    p.add_argument("--model-selection", type=int, choices=(0, 1),
                   help="face: 0 short range, 1 full range; segment: 0 general, 1 landscape")
    p.add_argument("--object", choices=OBJECTRON_NAMES, help="objectron: the class of object (default Cup)")
    p.add_argument("--config", metavar="FILE", help="YAML file overriding settings (see `roverbt config`)")


def _section_changes(args: argparse.Namespace) -> dict[str, Any]:
    """The command line's settings for the section of ``args.what``; an option of another kind is refused."""
    what = args.what
    given = {"--conf": args.conf, "--model-complexity": args.model_complexity,
             "--model-selection": args.model_selection, "--object": args.object,
             "--background": args.background, "--blur": args.blur or None}
    allowed = {"--conf": ("pose", "hands", "face", "face-mesh", "objectron"), "--model-complexity": ("pose", "hands"),
               "--model-selection": ("face", "segment"), "--object": ("objectron",),
               "--background": ("segment",), "--blur": ("segment",)}
    for flag, value in given.items():
        if value is not None and what not in allowed[flag]:
            raise InputError(f"{flag} goes with `roverbt see {' or '.join(allowed[flag])}`, not {what}")
    changes: dict[str, Any] = {}
    if args.conf is not None:
        if not 0.0 <= args.conf <= 1.0:
            raise InputError(f"--conf {args.conf} must lie between 0 and 1")
        changes["min_detection_confidence"] = args.conf
    if args.model_complexity is not None:
        changes["model_complexity"] = args.model_complexity
    if args.model_selection is not None:
        changes["model_selection"] = args.model_selection
    if args.object is not None:
        changes["model_name"] = args.object
    return changes


class _Workers:
    """The worker of ``what``: one in static-image mode for still images, one tracking for videos and cameras."""

    def __init__(self, args: argparse.Namespace) -> None:
        from roverbt.config import load_config
        from roverbt.workers import get_worker

        name, self.section = SEE[args.what]
        self.spec = get_worker(name)
        self.config = load_config(args.config)
        try:
            self.base = dataclasses.replace(getattr(self.config, self.section), **_section_changes(args))
        except ValueError as exc:  # a section's own check, e.g. hands model_complexity 2
            raise InputError(str(exc)) from None
        self.tracks = any(f.name == "static_image_mode" for f in dataclasses.fields(self.base))
        self._made: dict[bool, Any] = {}

    def get(self, static: bool) -> Any:
        static = static and self.tracks  # a worker without tracking is the same for both
        if static not in self._made:
            section = dataclasses.replace(self.base, static_image_mode=static) if self.tracks else self.base
            self._made[static] = self.spec.make(self.config.replace(**{self.section: section}))
        return self._made[static]

    def close(self) -> None:
        for worker in self._made.values():
            close = getattr(worker, "close", None)
            if close is not None:
                close()


def _video_frames(cap: Any, limit: int | None) -> Iterator[Any]:
    import cv2

    n = 0
    while limit is None or n < limit:
        ok, bgr = cap.read()
        if not ok or bgr is None:
            return
        yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        n += 1


def _rounded(points: Any, digits: int = 1) -> list[list[float]]:
    return [[round(float(v), digits) for v in p] for p in points]


def _gesture_classifier() -> Callable[[Any], str]:
    """``classify_gesture`` of :mod:`roverbt.perception.hand_gesture` when it is there, else a ``none`` label."""
    try:
        from roverbt.perception.hand_gesture import classify_gesture
    except ImportError:
        return lambda points: "none"
    return classify_gesture


def _payload(what: str, value: Any, gestures: list[str]) -> dict[str, Any]:
    if what == "pose":
        if value is None:
            return {"landmarks": []}
        return {"landmarks": [[round(float(x), 1), round(float(y), 1), round(float(v), 3)]
                              for (x, y), v in zip(value.points_px, value.visibility, strict=True)]}
    if what == "hands":
        return {"hands": [{"handedness": h.handedness, "score": round(h.score, 3),
                           "landmarks": _rounded(h.points_px), "gesture": g}
                          for h, g in zip(value.hands, gestures, strict=True)]}
    if what == "face":
        return {"faces": [{"box": [round(v, 1) for v in f.box], "keypoints": _rounded(f.keypoints_px),
                           "score": round(f.score, 3)} for f in value.faces]}
    if what == "face-mesh":
        return {"faces": [{"points": _rounded(f.points_px)} for f in value.faces]}
    if what == "segment":
        return {"person_fraction": round(value.person_fraction, 4)}
    return {"objects": [{"label": o.label, "landmarks": _rounded(o.points_px),
                         "translation": [round(float(v), 4) for v in o.translation],
                         "rotation": _rounded(o.rotation, 4), "scale": [round(float(v), 4) for v in o.scale]}
                        for o in value.objects]}


def _text(what: str, value: Any, gestures: list[str]) -> str:
    if what == "pose":
        return "no person" if value is None else f"a person, {int(value.visible.sum())} of 33 landmarks visible"
    if what == "hands":
        n = len(value.hands)
        return "no hands" if n == 0 else f"{n} hand{'s' * (n > 1)}: " + ", ".join(
            f"{h.handedness} {g}" for h, g in zip(value.hands, gestures, strict=True))
    if what == "face":
        n = len(value.faces)
        return "no face" if n == 0 else f"{n} face{'s' * (n > 1)} (" + ", ".join(
            f"{f.score:.2f}" for f in value.faces) + ")"
    if what == "face-mesh":
        return "no face" if not value.faces else ", ".join(f"a face of {len(f.points_px)} points" for f in value.faces)
    if what == "segment":
        return f"person {100 * value.person_fraction:.1f}% of the frame"
    return "nothing" if not value.objects else ", ".join(o.label for o in value.objects)


def _annotate(what: str, rgb: Any, value: Any, gestures: list[str], background: Any, blur: bool) -> Any:
    """The annotated frame, BGR (for OpenCV to write)."""
    import cv2

    from roverbt.perception.human import drawing

    if what == "segment":
        return cv2.cvtColor(drawing.composite(rgb, value, background, blur), cv2.COLOR_RGB2BGR)
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    if what == "pose":
        return drawing.draw_pose(bgr, value)
    if what == "hands":
        return drawing.draw_hands(bgr, value, gestures)
    if what == "face":
        return drawing.draw_faces(bgr, value)
    if what == "face-mesh":
        return drawing.draw_face_meshes(bgr, value)
    return drawing.draw_objects(bgr, value)


class _VideoOut:
    """``--out``: opened at the first frame with its size and its source's frame rate; later frames are resized."""

    FOURCC = {".avi": "MJPG", ".webm": "VP80"}

    def __init__(self, path: Path) -> None:
        if path.suffix.lower() not in VIDEO_SUFFIXES:
            raise InputError(f"--out {path}: give a video file name ({', '.join(VIDEO_SUFFIXES)})")
        self.path = path
        self.writer = None
        self.size: tuple[int, int] | None = None

    def write(self, bgr: Any, fps: float) -> None:
        import cv2

        if self.writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.size = (bgr.shape[1], bgr.shape[0])
            fourcc = cv2.VideoWriter_fourcc(*self.FOURCC.get(self.path.suffix.lower(), "mp4v"))
            self.writer = cv2.VideoWriter(str(self.path), fourcc, fps, self.size)
            if not self.writer.isOpened():
                raise InputError(f"--out {self.path}: cannot write a video there")
        if (bgr.shape[1], bgr.shape[0]) != self.size:
            bgr = cv2.resize(bgr, self.size, interpolation=cv2.INTER_AREA)
        self.writer.write(bgr)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()


def _read_background(path: str | None) -> Any:
    if path is None:
        return None
    import cv2

    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(f"--background {path}: not a readable image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def cmd_see(args: argparse.Namespace) -> int:
    import cv2

    if not args.paths and args.camera is None:
        raise InputError("give images, folders or videos to look at, or --camera N")
    workers = _Workers(args)  # checks the options before anything is read
    inputs = _inputs(args.paths)
    background = _read_background(args.background)
    save = Path(args.save) if args.save else None
    video_out = _VideoOut(Path(args.out)) if args.out else None
    annotating = save is not None or video_out is not None
    is_video = [p.suffix.lower() in VIDEO_SUFFIXES for p in inputs]
    classify = _gesture_classifier() if args.what == "hands" else None
    done = skipped = 0
    camera = None

    def handle(source: str, index: int, rgb: Any, static: bool, fps: float, name: str) -> None:
        nonlocal done
        worker = workers.get(static)
        value = worker.process(rgb, time.monotonic())[worker.keys[0]]
        gestures = [classify(h.points_px.astype(float)) for h in value.hands] if classify is not None else []
        done += 1
        if args.json:
            record = {"source": source, "frame": index, "width": rgb.shape[1], "height": rgb.shape[0],
                      **_payload(args.what, value, gestures)}
            print(json.dumps(record), flush=args.camera is not None)
        else:
            print(f"{source}" + (f"#{index}" if not static else "") + f": {_text(args.what, value, gestures)}",
                  flush=args.camera is not None)
        if annotating:
            bgr = _annotate(args.what, rgb, value, gestures, background, args.blur)
            if save is not None:
                cv2.imwrite(str(save / name), bgr)
            if video_out is not None:
                video_out.write(bgr, fps)

    def skip(label: str, why: str) -> None:
        nonlocal skipped
        skipped += 1
        print(f"roverbt: skipped {label}: {why}", file=sys.stderr)

    try:
        if args.camera is not None:
            from roverbt.hardware.video_camera import VideoCamera

            camera = VideoCamera(str(args.camera))  # CameraOpenError: one line, exit 2, before any frame
        # Built before the first frame, so a missing model is refused before anything is printed.
        for static in sorted({not v for v in is_video} | ({False} if camera is not None else set())):
            workers.get(static)
        if save is not None:
            save.mkdir(parents=True, exist_ok=True)
        for path, video in zip(inputs, is_video, strict=True):
            if not video:
                bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
                if bgr is None:
                    skip(str(path), "not a readable image")
                    continue
                handle(str(path), 0, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), True, IMAGE_FPS, f"{path.stem}.png")
                continue
            cap = cv2.VideoCapture(str(path))
            try:
                fps = cap.get(cv2.CAP_PROP_FPS) if cap.isOpened() else 0.0
                workers.get(False).reset()  # each video is tracked from its own first frame
                n = 0
                for n, rgb in enumerate(_video_frames(cap, args.frames), start=1):
                    handle(str(path), n - 1, rgb, False, fps if fps > 0 else CAMERA_FPS, f"{path.stem}_{n - 1}.png")
                if n == 0:
                    skip(str(path), "not a readable video")
            finally:
                cap.release()
        if camera is not None:
            _see_camera(camera, args, workers, handle)
    finally:
        if camera is not None:
            camera.close()
        workers.close()
        if video_out is not None:
            video_out.close()
    if skipped:
        print(f"roverbt: {skipped} input(s) skipped, {done} processed", file=sys.stderr)
    if done == 0:
        print("roverbt: error: no input could be read (give image or video files)", file=sys.stderr)
        return 2
    return 0


def _see_camera(camera: Any, args: argparse.Namespace, workers: _Workers, handle: Callable[..., None]) -> None:
    """Frames of camera ``args.camera`` until it ends, ``--frames`` are read, or Ctrl-C."""
    workers.get(False).reset()
    source = f"camera {args.camera}"
    n = 0
    try:
        while args.frames is None or n < args.frames:
            rgb, _ = camera.read()
            if rgb is None:
                break
            handle(source, n, rgb, False, CAMERA_FPS, f"camera{args.camera}_{n}.png")
            n += 1
    except KeyboardInterrupt:
        print(f"roverbt: {source} stopped after {n} frame(s)", file=sys.stderr)
