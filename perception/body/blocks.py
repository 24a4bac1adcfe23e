"""Frames judged in non-overlapping blocks: the vendor's vote for falls and raised limbs.

A block collects ``size`` frames' flags (one or more per frame); when it is full, its counts are given back and
the next frame starts a new block. Frames are counted as they come: the caller decides which frames count (the
vendor's scripts count only frames with a person in them).
"""

from __future__ import annotations

from collections.abc import Sequence


class BlockCounter:
    """Counts ``width`` flags over blocks of ``size`` frames.

    Args:
        size: frames per block.
        width: flags per frame.
    """

    def __init__(self, size: int, width: int = 1) -> None:
        if size < 1 or width < 1:
            raise ValueError("a block needs a size and a width of at least 1")
        self.size, self.width = size, width
        self._counts = [0] * width
        self.frames = 0

    def add(self, flags: Sequence[bool] | bool) -> tuple[int, ...] | None:
        """Adds one frame's flags.

        Returns:
            the block's counts (how many of its frames had each flag set) when this frame completes it, else None.
        """
        values = (flags,) if isinstance(flags, bool) else tuple(flags)
        if len(values) != self.width:
            raise ValueError(f"a frame has {self.width} flag(s) here, got {len(values)}")
        for i, v in enumerate(values):
            self._counts[i] += bool(v)
        self.frames += 1
        if self.frames < self.size:
            return None
        counts = tuple(self._counts)
        self.reset()
        return counts

    @property
    def counts(self) -> tuple[int, ...]:
        """The counts of the block so far."""
        return tuple(self._counts)

    def reset(self) -> None:
        """Drops the block so far: the next frame starts a new one."""
        self._counts = [0] * self.width
        self.frames = 0
