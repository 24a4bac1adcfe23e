"""``roverbt see`` on real photos (read from the installed packages) and on a short video made from one."""

from __future__ import annotations

import json
import sys
import types
import urllib.request
from pathlib import Path

import cv2
import numpy as np
import pytest

from roverbt.cli import main
from roverbt.perception.human import model_files
from roverbt.perception.human.config import SegmentationConfig
from roverbt.perception.human.workers import SegmentationWorker
from tests.photos import photo, rgb
from tests.test_human_workers import modules_snapshot


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _records(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines()]


def test_see_pose_puts_the_nose_where_mediapipe_does(capsys) -> None:
    import mediapipe as mp

    path = photo("astronaut")
    code, out, err = _run(capsys, "see", "pose", "--json", str(path))
    assert code == 0, err
    (record,) = _records(out)
    assert record["source"] == str(path) and record["frame"] == 0 and (record["width"], record["height"]) == (512, 512)
    assert len(record["landmarks"]) == 33 and all(len(p) == 3 for p in record["landmarks"])
    with mp.solutions.pose.Pose(static_image_mode=True, model_complexity=1) as pose:
        nose = pose.process(rgb("astronaut")).pose_landmarks.landmark[0]
    x, y, visibility = record["landmarks"][0]
    assert np.hypot(x - nose.x * 512, y - nose.y * 512) < 15.0 and visibility > 0.9


def test_see_face_mesh_gives_478_points(capsys) -> None:
    code, out, err = _run(capsys, "see", "face-mesh", str(photo("grace_hopper")), "--json")
    assert code == 0, err
    (record,) = _records(out)
    (face,) = record["faces"]
    assert len(face["points"]) == 478
    xs, ys = np.array(face["points"]).T
    assert 0 < xs.min() < xs.max() < record["width"] and 0 < ys.min() < ys.max() < record["height"]


def test_see_face_finds_a_face_in_each_photo(capsys) -> None:
    paths = [str(photo(n)) for n in ("astronaut", "camera", "grace_hopper")]
    code, out, err = _run(capsys, "see", "face", *paths, "--json")
    assert code == 0, err
    records = _records(out)
    assert [r["source"] for r in records] == paths
    for r in records:
        assert len(r["faces"]) >= 1, r["source"]
        face = r["faces"][0]
        x1, y1, x2, y2 = face["box"]
        assert 0 <= x1 < x2 <= r["width"] and 0 <= y1 < y2 <= r["height"] and face["score"] >= 0.5
        assert len(face["keypoints"]) == 6
        nose_x, nose_y = face["keypoints"][2]
        assert x1 <= nose_x <= x2 and y1 <= nose_y <= y2


def test_see_face_applies_the_confidence_mediapipe_ignores(capsys) -> None:
    path = str(photo("camera"))  # the cameraman scores 0.77 with the short-range model, 0.87 with the full-range
    found = {}
    for conf, selection in (("0.7", "0"), ("0.8", "0"), ("0.8", "1")):
        code, out, err = _run(capsys, "see", "face", path, "--json", "--conf", conf, "--model-selection", selection)
        assert code == 0, err
        found[conf, selection] = [f["score"] for f in _records(out)[0]["faces"]]
    assert len(found["0.7", "0"]) == 1 and found["0.8", "0"] == [] and found["0.8", "1"][0] > 0.8


def _laplacian_variance(gray: np.ndarray, where: np.ndarray) -> float:
    return float(cv2.Laplacian(gray, cv2.CV_64F)[where].var())


def test_see_segment_blur_blurs_the_background_not_the_person(capsys, tmp_path: Path) -> None:
    path = photo("astronaut")
    code, out, err = _run(capsys, "see", "segment", str(path), "--blur", "--save", str(tmp_path), "--json")
    assert code == 0, err
    (record,) = _records(out)
    assert 0.3 < record["person_fraction"] < 0.8
    saved = cv2.imread(str(tmp_path / "astronaut.png"), cv2.IMREAD_GRAYSCALE)
    original = cv2.cvtColor(rgb("astronaut"), cv2.COLOR_RGB2GRAY)
    with SegmentationWorker(SegmentationConfig()) as worker:
        person = worker.process(rgb("astronaut"), 0.0)
    person = next(iter(person.values())).person.astype(np.uint8)
    inside = cv2.erode(person, np.ones((15, 15), np.uint8)) > 0
    outside = cv2.dilate(person, np.ones((41, 41), np.uint8)) == 0
    assert inside.sum() > 20000 and outside.sum() > 20000
    ratio_inside = _laplacian_variance(saved, inside) / _laplacian_variance(original, inside)
    ratio_outside = _laplacian_variance(saved, outside) / _laplacian_variance(original, outside)
    assert ratio_inside == pytest.approx(1.0, abs=0.05)  # the person's pixels are the original's
    assert ratio_outside < 0.1  # the background lost its detail


def test_see_segment_over_another_background(capsys, tmp_path: Path) -> None:
    background = tmp_path / "bg.png"
    cv2.imwrite(str(background), np.full((100, 300, 3), (0, 255, 0), np.uint8))  # green, another size
    code, _, err = _run(capsys, "see", "segment", str(photo("grace_hopper")), "--background", str(background),
                        "--save", str(tmp_path / "out"))
    assert code == 0, err
    out = cv2.imread(str(tmp_path / "out" / "grace_hopper.png"))
    assert out.shape == (600, 512, 3)
    assert (out[5, 5] == (0, 255, 0)).all() and not (out[300, 256] == (0, 255, 0)).all()  # corner vs her face


def test_pose_complexity_0_is_refused_in_one_line_without_a_download(capsys, monkeypatch) -> None:
    if not model_files.missing("pose_landmark", ["pose_landmark_lite.tflite"]):
        pytest.skip("pose_landmark_lite.tflite is installed here")
    calls: list[str] = []
    monkeypatch.setattr(urllib.request, "urlopen", lambda url, *a, **k: calls.append(url))
    before = modules_snapshot()
    code, out, err = _run(capsys, "see", "pose", str(photo("astronaut")), "--model-complexity", "0", "--json")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "pose_landmark_lite.tflite" in err and "Traceback" not in err
    assert calls == [] and modules_snapshot() == before


def test_objectron_without_its_model_files_says_which_are_missing(capsys) -> None:
    if not model_files.missing("objectron", [model_files.OBJECTRON_MODELS["Cup"]]):
        pytest.skip("the Objectron cup model is installed here")
    code, out, err = _run(capsys, "see", "objectron", str(photo("astronaut")))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "object_detection_3d_cup.tflite" in err
    assert str(model_files.module_file("objectron", "")) in err


def test_unreadable_inputs_are_skipped_and_counted(capsys, tmp_path: Path) -> None:
    bad = tmp_path / "broken.jpg"
    bad.write_bytes(b"not an image")
    bad_video = tmp_path / "broken.mp4"
    bad_video.write_bytes(b"not a video")
    code, out, err = _run(capsys, "see", "face", str(bad), str(photo("grace_hopper")), str(bad_video))
    assert code == 0
    assert out.startswith(f"{photo('grace_hopper')}: 1 face")
    assert "skipped" in err and "2 input(s) skipped, 1 processed" in err
    code, _, err = _run(capsys, "see", "face", str(bad))
    assert code == 2 and "no input could be read" in err


@pytest.mark.parametrize(("args", "message"), [
    (["see", "pose", "{photo}", "--blur"], "--blur goes with `roverbt see segment`"),
    (["see", "face", "{photo}", "--model-complexity", "1"], "--model-complexity goes with"),
    (["see", "hands", "{photo}", "--model-complexity", "2"], "hands model_complexity 2 must be one of 0, 1"),
    (["see", "pose", "{photo}", "--conf", "2"], "--conf 2.0 must lie between 0 and 1"),
    (["see", "segment", "{photo}", "--background", "{tmp}/none.png"], "not a readable image"),
    (["see", "pose"], "give images, folders or videos"),
    (["see", "pose", "{tmp}/missing.png"], "missing.png: no such file"),
    (["see", "pose", "{photo}", "--out", "{tmp}/frames.txt"], "give a video file name"),
], ids=["blur-not-segment", "complexity-not-face", "hands-complexity", "conf", "background", "nothing",
        "no-such-file", "out-not-video"])
def test_bad_options_are_one_line_and_exit_2(capsys, tmp_path: Path, args: list[str], message: str) -> None:
    argv = [a.format(photo=photo("astronaut"), tmp=tmp_path) for a in args]
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and err.count("\n") == 1


def test_see_hands_labels_gestures_when_the_classifier_is_there(capsys, monkeypatch) -> None:
    from roverbt.cli_see import _gesture_classifier, _payload
    from roverbt.perception.human.workers import hands_from_result

    monkeypatch.setitem(sys.modules, "roverbt.perception.hand_gesture", None)  # not there: "none"
    assert _gesture_classifier()(np.zeros((21, 2))) == "none"
    fake = types.ModuleType("roverbt.perception.hand_gesture")
    fake.classify_gesture = lambda points: f"fist of {len(points)}"
    monkeypatch.setitem(sys.modules, "roverbt.perception.hand_gesture", fake)
    classify = _gesture_classifier()
    point = types.SimpleNamespace(x=0.25, y=0.5, z=0.0, visibility=0.0)
    lms = types.SimpleNamespace(landmark=[point] * 21)
    best = types.SimpleNamespace(classification=[types.SimpleNamespace(label="Right", score=0.8)])
    hands = hands_from_result(types.SimpleNamespace(multi_hand_landmarks=[lms], multi_handedness=[best],
                                                    multi_hand_world_landmarks=[lms]), 400, 200)
    (record,) = _payload("hands", hands, [classify(h.points_px) for h in hands.hands])["hands"]
    assert record["handedness"] == "Left" and record["gesture"] == "fist of 21"
    assert len(record["landmarks"]) == 21 and record["landmarks"][0] == [100.0, 100.0]
    code, out, err = _run(capsys, "see", "hands", str(photo("astronaut")), "--json")  # no hand in the photo
    assert code == 0, err
    assert _records(out)[0]["hands"] == []


def test_see_tracks_through_a_video_and_writes_an_annotated_one(capsys, tmp_path: Path) -> None:
    image = cv2.cvtColor(rgb("astronaut"), cv2.COLOR_RGB2BGR)
    video = tmp_path / "walk.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (512, 512))
    for dx in (0, 4, 8):
        writer.write(np.roll(image, dx, axis=1))
    writer.release()
    out_video = tmp_path / "annotated.mp4"
    code, out, err = _run(capsys, "see", "pose", str(video), "--json", "--out", str(out_video))
    assert code == 0, err
    records = _records(out)
    assert [(r["source"], r["frame"]) for r in records] == [(str(video), i) for i in range(3)]
    noses = [r["landmarks"][0][0] for r in records]
    assert all(len(r["landmarks"]) == 33 for r in records) and noses[2] > noses[0]  # the person moved right
    cap = cv2.VideoCapture(str(out_video))
    assert cap.isOpened() and int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 3
    cap.release()
    code, out, _ = _run(capsys, "see", "pose", str(video), "--frames", "2")
    assert code == 0 and out.splitlines()[1].startswith(f"{video}#1: a person") and len(out.splitlines()) == 2
