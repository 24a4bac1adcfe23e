"""The recent odometry poses by stamp: a sighting is placed by the pose nearest to its frame's time."""

from __future__ import annotations

from roverbt.common.geometry import Pose


class OdometryHistory:
    """The last ``size`` odometry poses, newest last.

    Args:
        size: how many poses are kept.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self.poses: list[tuple[float, Pose]] = []

    def add(self, stamp: float, pose: Pose) -> None:
        """Keeps ``pose`` unless it is not newer than the last one."""
        if not self.poses or stamp > self.poses[-1][0]:
            self.poses = [*self.poses[-(self.size - 1):], (stamp, pose)]

    def nearest(self, stamp: float) -> tuple[float, Pose]:
        """The (stamp, pose) nearest to ``stamp``; the history must not be empty."""
        return min(self.poses, key=lambda item: abs(item[0] - stamp))
