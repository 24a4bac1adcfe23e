"""Blackboard inbox, keys and configuration."""

from __future__ import annotations

import threading

import py_trees
import pytest

from roverbt.common import keys
from roverbt.common.stamped import Stamped
from roverbt.config import Config, ConfigError
from roverbt.inbox import Inbox


def _read(path: str):
    client = py_trees.blackboard.Client(name="reader")
    client.register_key(key=path, access=py_trees.common.Access.READ)
    return client.get(path)


def test_inbox_commits_the_newest_stamp():
    inbox = Inbox()
    inbox.post(keys.LANE, "new", 2.0)
    inbox.post(keys.LANE, "old", 1.0)  # arrives late: ignored
    assert inbox.commit() == 1
    assert _read(keys.LANE.path) == Stamped("new", 2.0)
    assert inbox.commit() == 0  # nothing new: the blackboard keeps the last value
    assert _read(keys.LANE.path).value == "new"


def test_inbox_rejects_unknown_keys():
    with pytest.raises(KeyError, match="not a blackboard key"):
        Inbox().post("/perception/unicorns", 1, 0.0)


def test_inbox_is_thread_safe():
    inbox = Inbox()

    def post(offset: int) -> None:
        for i in range(2000):
            inbox.post(keys.LANE, offset + i, float(offset + i))

    threads = [threading.Thread(target=post, args=(k * 10000,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    inbox.commit()
    assert _read(keys.LANE.path).stamp == 31999.0


def test_keys_are_declared_once_with_one_meaning():
    from roverbt.actions.parking import keys as parking_keys

    paths = [k.path for k in keys.registered()]
    assert len(paths) == len(set(paths))
    assert {keys.namespace(p) for p in paths} >= {"/perception", "/robot", "/parking"}
    assert parking_keys.PARKING_SLOT in keys.registered()
    assert keys.Key(keys.LANE.path, keys.LANE.type, keys.LANE.doc) == keys.LANE  # the same declaration again is fine
    with pytest.raises(ValueError, match="already declared"):
        keys.Key(keys.LANE.path, "int", "something else")
    with pytest.raises(ValueError, match="absolute path"):
        keys.Key("perception/lane", "int", "no leading slash")


def test_stamped_freshness():
    item = Stamped(1, 10.0)
    assert item.fresh(10.2, 0.25) and not item.fresh(10.3, 0.25)


def test_config_overrides_and_errors():
    cfg = Config().with_overrides({"lane_keeping": {"speed_m_s": 0.3}, "camera": {"pitch_deg": 20}})
    assert cfg.lane_keeping.speed_m_s == 0.3 and cfg.camera.pitch_deg == 20.0
    assert Config().lane_keeping.speed_m_s == 0.25  # defaults untouched
    with pytest.raises(ConfigError, match="unknown section"):
        Config().with_overrides({"lanes": {}})
    with pytest.raises(ConfigError, match="must be a number"):
        Config().with_overrides({"sim": {"dt_s": "fast"}})
