"""The installed OpenCV works next to the opencv-contrib wheel mediapipe pulls in."""

from __future__ import annotations

import cv2
import numpy as np


def test_opencv_operations_the_project_uses():
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[10:30, 20:40] = (236, 196, 28)
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
    mask = cv2.inRange(cv2.GaussianBlur(lab, (3, 3), 3), (80, 100, 160), (255, 160, 255))
    contours = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_TC89_L1)[-2]
    assert len(contours) == 1 and cv2.contourArea(contours[0]) > 300
    warped = cv2.warpPerspective(rgb, np.eye(3), (64, 48))
    np.testing.assert_array_equal(warped, rgb)


def test_mediapipe_imports_with_its_bundled_models():
    import mediapipe as mp

    assert mp.solutions.pose.Pose is not None
    assert mp.solutions.hands.Hands is not None
