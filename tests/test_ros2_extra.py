"""Without the ros2 extra, everything that needs it says so in one line (exit code 2), and the rest of roverbt
(its configuration included) does not notice: this test runs on the core install too."""

from __future__ import annotations

import sys

import pytest

from roverbt.cli import main
from roverbt.config import Config

HINT = "needs the ros2 extra: pip install 'roverbt[ros2]'"


@pytest.mark.parametrize("missing", ["zenoh", "rosbags"])
@pytest.mark.parametrize(("argv", "who"), [
    (["run", "lane-keeping", "--backend", "ros2", "--json"], "the ros2 backend"),
    (["sim", "serve", "--duration", "1"], "roverbt sim serve"),
    (["worker", "serve", "lane", "--duration", "1"], "roverbt worker serve"),
])
def test_a_missing_extra_is_one_line_and_exit_2(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                                                missing: str, argv: list[str], who: str) -> None:
    monkeypatch.setitem(sys.modules, missing, None)  # `import zenoh` (or rosbags) now fails as if not installed
    if missing == "rosbags":
        monkeypatch.setitem(sys.modules, "rosbags.typesys", None)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"roverbt: error: {who} {HINT}"]


def test_the_ros2_section_is_there_without_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "zenoh", None)
    ros2 = Config().with_overrides({"ros2": {"endpoint": "tcp/192.168.149.1:7447", "namespace": "car1"}}).ros2
    assert ros2.key("/controller/cmd_vel") == "car1/controller/cmd_vel"
    assert ros2.camera_topic == "/depth_cam/rgb/image_raw" and ros2.stop_repeats == 3
    with pytest.raises(ValueError, match="not a zenoh endpoint"):
        Config().with_overrides({"ros2": {"endpoint": "192.168.149.1"}})
