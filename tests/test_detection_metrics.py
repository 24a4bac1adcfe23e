"""Scoring detections: matching, AP at IoU 0.5, ignored props, and the facts the trees read."""

from __future__ import annotations

import numpy as np
import pytest

from roverbt.common import keys
from roverbt.perception.detection_metrics import Box, DetectionTally, average_precision, match_frame
from roverbt.perception.object_detector import Detection
from roverbt.perception.road_facts import RoadObjects
from roverbt.perception.workers import road_object_entries
from roverbt.perception.yolo_decode import Candidates, nms

SIGN = Box("go", (100, 100, 140, 140))


def test_a_detection_matches_a_label_of_its_class_once() -> None:
    dets = [Box("go", (102, 101, 141, 139), 0.9), Box("go", (99, 100, 139, 141), 0.8), Box("park", (100, 100, 140, 140),
                                                                                            0.7)]
    assert match_frame(dets, [SIGN]) == [True, False, False]  # the duplicate and the wrong class are false


def test_a_detection_on_an_ignored_prop_counts_neither_way() -> None:
    hidden = Box("red", (0, 50, 8, 70))
    dets = [Box("red", (0, 51, 9, 69), 0.9), Box("red", (300, 50, 310, 70), 0.9)]
    assert match_frame(dets, [], [hidden]) == [None, False]


def test_average_precision_of_perfect_and_imperfect_rankings() -> None:
    assert average_precision(np.array([0.9, 0.8]), np.array([True, True]), 2) == pytest.approx(1.0)
    # A false positive ranked first: precision 0.5 then 2/3 at full recall.
    assert average_precision(np.array([0.95, 0.9, 0.8]), np.array([False, True, True]), 2) == pytest.approx(2 / 3)
    # Half the labels never found.
    assert average_precision(np.array([0.9]), np.array([True]), 2) == pytest.approx(0.5)
    assert np.isnan(average_precision(np.array([]), np.array([], bool), 0))


def test_tally_gives_per_class_ap_and_an_f1_threshold() -> None:
    tally = DetectionTally(("go", "park"))
    tally.add([Box("go", SIGN.box, 0.9), Box("go", (300, 300, 320, 320), 0.3)], [SIGN])
    tally.add([], [Box("park", (10, 10, 30, 30))])
    ap = tally.ap50()
    assert ap == {"go": pytest.approx(1.0), "park": pytest.approx(0.0)}
    assert tally.precision_recall(0.5) == (1.0, 0.5)
    threshold, f1 = tally.best_f1_threshold()
    assert threshold > 0.3 and f1 == pytest.approx(2 / 3)


def test_nms_keeps_the_best_box_per_class() -> None:
    c = Candidates(np.array([[0, 0, 10, 10], [1, 1, 11, 11], [1, 1, 11, 11], [50, 50, 60, 60]], np.float32),
                   np.array([0.6, 0.9, 0.8, 0.5], np.float32), np.array([0, 0, 1, 0]))
    kept = nms(c, 0.45)
    assert kept.scores.tolist() == pytest.approx([0.9, 0.8, 0.5])
    assert kept.class_ids.tolist() == [0, 1, 0]


def _det(name: str, score: float, ground=None) -> Detection:
    return Detection(name, score, (10.0, 10.0, 30.0, 40.0), ground)


def test_road_facts_for_the_trees() -> None:
    objects = RoadObjects((_det("green", 0.9), _det("red", 0.6), _det("crosswalk", 0.8, (1.4, 0.0)),
                           _det("crosswalk", 0.7, (0.8, 0.1)), _det("park", 0.9, (1.9, 0.4)), _det("right", 0.8)))
    assert objects.traffic_light == "green"
    assert objects.crosswalk_distance_m == pytest.approx(0.8)
    assert (objects.park_sign.x_m, objects.park_sign.y_m) == (1.9, 0.4)
    assert objects.right_sign.name == "right"
    entries = road_object_entries(objects)
    assert set(entries) == {keys.OBJECTS, keys.TRAFFIC_LIGHT, keys.CROSSWALK_DISTANCE, keys.PARK_SIGN, keys.RIGHT_SIGN}
    nothing = road_object_entries(RoadObjects(()))
    assert nothing[keys.TRAFFIC_LIGHT] is None and nothing[keys.CROSSWALK_DISTANCE] is None
    assert nothing[keys.PARK_SIGN] is None and nothing[keys.OBJECTS] == []
