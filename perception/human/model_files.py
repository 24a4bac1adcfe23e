"""Where MediaPipe's ``solutions`` look for their model files, and the check made before any is built.

The solutions load graphs and models by paths relative to the folder that holds the ``mediapipe`` package
(site-packages): ``mediapipe/modules/<module>/<file>``. A few models are not in the wheel (pose
model_complexity 0 and 2, every Objectron model); for those, MediaPipe itself would try to download the file
into site-packages when the solution is built. roverbt never lets it: every file a solution needs is checked
here first, and a missing one is refused in one line that says where it must go.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable
from pathlib import Path

from roverbt.perception.object_detector import ModelError

ASSET_URL = "https://storage.googleapis.com/mediapipe-assets/"  # where MediaPipe's own downloader fetches from

POSE_LANDMARK_MODELS = {0: "pose_landmark_lite.tflite", 1: "pose_landmark_full.tflite",
                        2: "pose_landmark_heavy.tflite"}
OBJECTRON_MODELS = {"Shoe": "object_detection_3d_sneakers.tflite", "Chair": "object_detection_3d_chair.tflite",
                    "Cup": "object_detection_3d_cup.tflite", "Camera": "object_detection_3d_camera.tflite"}
OBJECTRON_DETECTOR = "object_detection_ssd_mobilenetv2_oidv4_fp16.tflite"


class ModelFileError(ModelError):
    """A MediaPipe model file the solution needs is not installed; the message names it and where it goes."""


def mediapipe_dir() -> Path:
    """The installed ``mediapipe`` package's folder (found without importing it).

    Raises:
        ModelFileError: mediapipe is not installed.
    """
    spec = importlib.util.find_spec("mediapipe")
    if spec is None or not spec.submodule_search_locations:
        raise ModelFileError("mediapipe is not installed: pip install 'mediapipe<=0.10.21'")
    return Path(next(iter(spec.submodule_search_locations)))


def module_file(module: str, name: str) -> Path:
    """The path where MediaPipe loads ``mediapipe/modules/<module>/<name>`` from."""
    return mediapipe_dir() / "modules" / module / name


def missing(module: str, names: Iterable[str]) -> list[str]:
    """The names among ``names`` that are not in ``mediapipe/modules/<module>/``."""
    return [n for n in names if not module_file(module, n).is_file()]


def require(what: str, module: str, names: Iterable[str], advice: str = "") -> None:
    """Raises ModelFileError naming every missing file of ``mediapipe/modules/<module>/`` and where it goes.

    Args:
        what: the solution and its setting, for the message (``pose model_complexity 0``).
        module: the folder under ``mediapipe/modules``.
        names: the files it needs there.
        advice: an alternative that works with the files installed, appended to the message.
    """
    absent = missing(module, names)
    if not absent:
        return
    folder = module_file(module, "")
    message = (f"{what} needs {', '.join(absent)}, which the installed mediapipe lacks: put "
               f"{'it' if len(absent) == 1 else 'them'} in {folder} (MediaPipe publishes its models at {ASSET_URL}); "
               f"roverbt never downloads models")
    raise ModelFileError(message + (f"; {advice}" if advice else ""))


def require_pose(model_complexity: int) -> None:
    """The pose landmark model of ``model_complexity`` and the pose detector (the wheel has complexity 1 only)."""
    require(f"pose model_complexity {model_complexity}", "pose_landmark",
            ("pose_landmark_cpu.binarypb", POSE_LANDMARK_MODELS[model_complexity]),
            "or use model_complexity 1, which the wheel ships")
    require("pose", "pose_detection", ("pose_detection.tflite",))


def require_hands(model_complexity: int) -> None:
    kind = "lite" if model_complexity == 0 else "full"
    require(f"hands model_complexity {model_complexity}", "palm_detection", (f"palm_detection_{kind}.tflite",))
    require(f"hands model_complexity {model_complexity}", "hand_landmark",
            ("hand_landmark_tracking_cpu.binarypb", f"hand_landmark_{kind}.tflite"))


def require_face_detection(model_selection: int) -> None:
    files = (("face_detection_full_range_cpu.binarypb", "face_detection_full_range_sparse.tflite")
             if model_selection == 1 else
             ("face_detection_short_range_cpu.binarypb", "face_detection_short_range.tflite"))
    require(f"face model_selection {model_selection}", "face_detection", files)


def require_face_mesh(refine_landmarks: bool) -> None:
    require("face mesh", "face_detection", ("face_detection_short_range.tflite",))
    require("face mesh" + (" with refined landmarks" if refine_landmarks else ""), "face_landmark",
            ("face_landmark_front_cpu.binarypb",
             "face_landmark_with_attention.tflite" if refine_landmarks else "face_landmark.tflite"))


def require_selfie_segmentation(model_selection: int) -> None:
    require(f"segmentation model_selection {model_selection}", "selfie_segmentation",
            ("selfie_segmentation_cpu.binarypb",
             "selfie_segmentation_landscape.tflite" if model_selection == 1 else "selfie_segmentation.tflite"))


def require_objectron(model_name: str) -> None:
    """The Objectron graph, the 2-D detector and the 3-D box model of ``model_name``: none is in the wheel."""
    require(f"objectron {model_name}", "objectron",
            ("objectron_cpu.binarypb", OBJECTRON_DETECTOR, OBJECTRON_MODELS[model_name]))
