"""Our lane detector against the vendor pipeline, and the thresholds file format."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import lane_pose
from roverbt.config import Config
from roverbt.hardware.sim.renderer import RenderOptions
from roverbt.perception.lab_config import LabConfigError, lab_thresholds, load_lab_config
from roverbt.perception.lane import DEFAULT_ROIS, LaneDetector
from roverbt.perception.lane_vendor import vendor_binary, vendor_lane


def _frames(world, renderer, rng, n: int) -> list[np.ndarray]:
    frames = []
    for i in range(n):
        s = rng.uniform(0, world.track.length)
        if i % 10 == 0:  # looking away from the road: no line in view
            pose = lane_pose(world, s, 0.0, math.pi / 2)
        else:
            pose = lane_pose(world, s, rng.uniform(-0.12, 0.12), rng.uniform(-0.35, 0.35))
        opts = RenderOptions(noise_std=rng.uniform(0, 10), blur_sigma=rng.choice([0.0, 0.8]),
                             brightness=rng.uniform(0.6, 1.3))
        frames.append(renderer.render(pose, "red", opts, rng))
    return frames


def test_matches_vendor_angle_and_no_line(world, renderer, rng):
    det = LaneDetector()
    found = agree = 0
    for frame in _frames(world, renderer, rng, 120):
        ours = det(frame)
        theirs, their_max_x = vendor_lane(frame, det.lo, det.hi, DEFAULT_ROIS)
        assert (ours.angle is None) == (theirs is None), "both must agree on 'no line'"
        if theirs is None:
            assert ours.max_center_x == -1
            continue
        found += 1
        agree += abs(ours.angle - theirs) <= 0.5
        assert ours.max_center_x == their_max_x
    assert found >= 75  # most frames see the line; the rest test agreement on "no line"
    assert agree / found >= 0.95


@pytest.mark.parametrize("rois", [DEFAULT_ROIS, Config().lane.rois], ids=["course", "project"])
def test_binary_equals_vendor_inside_rois(world, renderer, rng, rois):
    det = LaneDetector(rois=rois)
    for frame in _frames(world, renderer, rng, 5):
        full = vendor_binary(frame, det.lo, det.hi)
        spans = det.binary_rows(frame)
        for (r0, r1), band in spans.items():
            np.testing.assert_array_equal(band, full[r0:r1, :band.shape[1]])
        for y0, y1, _, x1, _ in rois:  # every ROI pixel is covered
            assert any(r0 <= y0 and y1 <= r1 and x1 <= b.shape[1] for (r0, r1), b in spans.items())


def test_no_line_on_blank_frame():
    result = LaneDetector()(np.full((480, 640, 3), 70, np.uint8))
    assert result.angle is None and result.max_center_x == -1 and not result.found
    assert result.strength == 0.0


def test_line_on_left_gives_positive_angle():
    frame = np.full((480, 640, 3), 70, np.uint8)
    frame[:, 90:120] = (236, 196, 28)  # a vertical yellow stripe left of centre
    result = LaneDetector()(frame)
    assert result.angle is not None and result.angle > 0
    assert 90 <= result.max_center_x <= 120
    assert result.strength == pytest.approx(1.0)


def test_reads_vendor_lab_config_file(tmp_path):
    path = tmp_path / "lab_config.yaml"
    path.write_text("lab:\n  Stereo:\n    yellow:\n      min: [135, 129, 132]\n      max: [255, 255, 255]\n"
                    "size: {height: [480], width: [640]}\n")
    det = LaneDetector("yellow", lab_config=str(path))
    assert det.lo == (135, 129, 132) and det.hi == (255, 255, 255)


def test_accepts_a_mapping():
    det = LaneDetector("white", lab_config={"lab": {"Stereo": {"white": {"min": [200, 0, 0], "max": [255, 255, 255]}}}})
    assert det.lo == (200, 0, 0)


@pytest.mark.parametrize("content, message", [
    ("lab: [1, 2", "not valid YAML"),
    ("lab:\n  Stereo:\n    red: {min: [0, 0, 0], max: [255, 255, 255]}\n", "no lab: Stereo: yellow"),
    ("lab:\n  Stereo:\n    yellow: {min: [0, 0], max: [255, 255, 255]}\n", "three numbers"),
    ("- just a list\n", "must be a mapping"),
])
def test_bad_lab_config_names_file_and_problem(tmp_path, content, message):
    path = tmp_path / "bad.yaml"
    path.write_text(content)
    with pytest.raises(LabConfigError, match=message) as info:
        LaneDetector("yellow", lab_config=str(path))
    assert "bad.yaml" in str(info.value)


def test_missing_lab_config_file(tmp_path):
    with pytest.raises(LabConfigError, match="cannot read"):
        load_lab_config(tmp_path / "missing.yaml")


def test_shipped_thresholds_cover_sim_colours():
    lo, hi = lab_thresholds(load_lab_config(None), "yellow")
    assert lo[2] > 140  # the green mat and the floor must stay out


def test_custom_rois_and_validation():
    frame = np.full((480, 640, 3), 70, np.uint8)
    frame[:, 400:430] = (236, 196, 28)
    right_half = LaneDetector(rois=((440, 480, 320, 640, 1.0),))(frame)
    assert right_half.found and 400 <= right_half.centers[0][0] <= 430
    with pytest.raises(ValueError, match="ROI"):
        LaneDetector(rois=((480, 440, 0, 320, 1.0),))


def test_rejects_non_rgb_frames():
    with pytest.raises(ValueError, match="RGB uint8"):
        LaneDetector()(np.zeros((480, 640), np.uint8))
