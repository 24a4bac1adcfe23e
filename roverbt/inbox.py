"""Thread-safe staging inbox: workers post results from any thread; the tick thread commits them.

The py_trees blackboard has no locks, so only the tick thread writes it, in one go, before each tick.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import py_trees

from roverbt.common import keys
from roverbt.common.stamped import Stamped


class Inbox:
    """Collects the newest stamped value per key until the next commit.

    Args:
        allowed: the keys that may be posted (default: every key declared so far, see :mod:`roverbt.common.keys`).

    Attributes:
        on_commit: called in the tick thread with every commit's values by path (a recorder's tap), or None.
    """

    def __init__(self, allowed: tuple[keys.Key, ...] | None = None) -> None:
        allowed = keys.registered() if allowed is None else allowed
        self._lock = threading.Lock()
        self._pending: dict[str, Stamped[Any]] = {}
        self._clients: dict[str, py_trees.blackboard.Client] = {}
        self._allowed = {k.path for k in allowed}
        self.on_commit: Callable[[dict[str, Stamped[Any]]], None] | None = None
        for key in allowed:
            ns = keys.namespace(key)
            client = self._clients.get(ns)
            if client is None:
                client = py_trees.blackboard.Client(name=f"inbox{ns}")
                self._clients[ns] = client
            client.register_key(key=key.path, access=py_trees.common.Access.WRITE)

    def post(self, key: keys.Key | str, value: Any, stamp: float) -> None:
        """Stages ``value`` observed at ``stamp``; an older stamp than the one staged is ignored."""
        path = str(key)
        if path not in self._allowed:
            raise KeyError(f"{path} is not a blackboard key this inbox may write")
        item = value if isinstance(value, Stamped) else Stamped(value, float(stamp))
        with self._lock:
            old = self._pending.get(path)
            if old is None or item.stamp >= old.stamp:
                self._pending[path] = item

    def commit(self, *_: Any) -> int:
        """Writes everything staged to the blackboard; returns how many keys were written.

        Accepts and ignores extra arguments so it can be a py_trees pre-tick handler.
        """
        with self._lock:
            pending, self._pending = self._pending, {}
        for path, item in pending.items():
            self._clients[keys.namespace(path)].set(path, item, overwrite=True)
        if self.on_commit is not None:
            self.on_commit(pending)
        return len(pending)
