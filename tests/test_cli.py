"""The roverbt command line: output formats and one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml

from roverbt.cli import main
from roverbt.recorder import read_records


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_modes_lists_every_mode_with_its_description(capsys):
    code, out, _ = _run(capsys, "modes")
    lines = out.splitlines()
    names = [line.split()[0] for line in lines]
    assert code == 0 and names == sorted(names)
    assert {"lane-keeping", "parking", "self-driving", "fingertip-drawing"} <= set(names)
    assert "yellow" in next(line for line in lines if line.startswith("lane-keeping"))


@pytest.mark.parametrize("fmt, needle", [("unicode", "Follow lane"), ("ascii", "Follow lane"),
                                         ("dot", '"/perception/lane" -> "Follow lane"')])
def test_tree_formats(capsys, fmt, needle):
    code, out, _ = _run(capsys, "tree", "lane-keeping", "--format", fmt)
    assert code == 0 and needle in out


def test_dot_output_is_parseable(capsys):
    import pydot

    _, out, _ = _run(capsys, "tree", "lane-keeping", "--format", "dot")
    graph = pydot.graph_from_dot_data(out)[0]
    names = {n.get_name().strip('"') for n in graph.get_nodes()}
    assert {"Lane keeping", "Follow lane", "Hold stopped"} <= names


def test_run_json_prints_exactly_one_object(capsys):
    code, out, _ = _run(capsys, "run", "lane-keeping", "--ticks", "60", "--json", "--chassis", "tank", "--seed", "2")
    assert code == 0
    lines = out.strip().splitlines()
    assert len(lines) == 1
    summary = json.loads(lines[0])
    for key in ("mode", "chassis", "seed", "ticks", "sim_seconds", "wall_seconds", "laps", "departures",
                "cross_track_rms_m", "cross_track_max_m", "distance_m"):
        assert key in summary
    assert summary["ticks"] == 60 and summary["chassis"] == "tank" and summary["seed"] == 2
    assert summary["distance_m"] > 0.2


def test_run_record_writes_a_line_per_tick(capsys, tmp_path):
    path = tmp_path / "run.jsonl"
    code, _, _ = _run(capsys, "run", "lane-keeping", "--duration", "1", "--record", str(path), "--no-view")
    assert code == 0
    records = read_records(path)
    assert len(records) == 30
    last = records[-1]
    assert last["tip"] == "Follow lane" and last["statuses"]["Follow lane"] == "RUNNING"
    assert last["blackboard"]["/perception/lane"]["value"]["found"] is True
    assert last["command"][0] > 0 and "cross_track_m" in last["truth"]


def test_speed_option(capsys):
    _, out, _ = _run(capsys, "run", "lane-keeping", "--ticks", "90", "--json", "--speed", "0.2")
    assert json.loads(out)["distance_m"] < 0.2 * 3.0 + 1e-6


@pytest.mark.parametrize("argv, message", [
    (["tree", "nope"], "unknown mode 'nope'"),
    (["run", "nope", "--ticks", "1"], "unknown mode 'nope'"),
    (["run", "lane-keeping", "--chassis", "hover"], "invalid choice"),
    (["run", "lane-keeping", "--laps", "0"], "at least 1"),
    (["run", "lane-keeping", "--ticks", "x"], "not a whole number"),
    (["run", "lane-keeping", "--speed", "-1"], "greater than 0"),
    (["run", "lane-keeping", "--speed", "5"], "above the chassis limit"),
    (["run", "lane-keeping", "--laps", "1", "--ticks", "3"], "not allowed with"),
    (["run", "lane-keeping", "--lab-config", "/no/such/lab_config.yaml"], "cannot read colour thresholds"),
    (["run", "lane-keeping", "--world", "/no/such/world.yaml"], "cannot read world file"),
    (["run", "lane-keeping", "--config", "/no/such/config.yaml"], "cannot read config file"),
    (["run", "lane-keeping", "--record", "/no/such/dir/run.jsonl"], "cannot write record file"),
    (["run", "lane-keeping", "--camera", "/no/such/video.mp4"], "cannot open camera or video"),
    (["frobnicate"], "invalid choice"),
])
def test_usage_errors_are_one_line_exit_2(capsys, argv, message):
    with pytest.raises(SystemExit) as info:
        raise SystemExit(main(argv))
    assert info.value.code == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert message in err and "Traceback" not in err


def test_bad_config_file_values(capsys, tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("lane_keeping: {speed_m_s: fast}\n")
    code, _, err = _run(capsys, "run", "lane-keeping", "--config", str(path), "--ticks", "1")
    assert code == 2 and "lane_keeping.speed_m_s must be a number" in err
    path.write_text("lane_keeping: {sped: 0.2}\n")
    code, _, err = _run(capsys, "run", "lane-keeping", "--config", str(path), "--ticks", "1")
    assert code == 2 and "has no setting 'sped'" in err


def test_config_prints_loadable_defaults(capsys, tmp_path):
    code, out, _ = _run(capsys, "config")
    assert code == 0
    path = tmp_path / "defaults.yaml"
    path.write_text(out)
    data = yaml.safe_load(out)
    assert data["lane_keeping"]["speed_m_s"] == 0.25
    code, out, _ = _run(capsys, "run", "lane-keeping", "--config", str(path), "--ticks", "3", "--json")
    assert code == 0 and json.loads(out)["ticks"] == 3


def test_console_script_runs():
    proc = subprocess.run([sys.executable, "-m", "roverbt.cli", "tree", "nope"], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
