"""Colour thresholds in the vendor's ``lab_config.yaml`` layout: ``lab: Stereo: COLOUR: {min, max}``."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import yaml


class LabConfigError(ValueError):
    """A thresholds file or mapping that cannot be used; the message names the file and the problem."""


def default_lab_config_path() -> Path:
    return Path(str(resources.files("roverbt.perception") / "data" / "lab_config.yaml"))


def load_lab_config(source: str | Path | dict[str, Any] | None) -> dict[str, Any]:
    """Reads a thresholds mapping from a file path or returns a given mapping; None means the shipped defaults."""
    if isinstance(source, dict):
        return source
    path = Path(source) if source is not None else default_lab_config_path()
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise LabConfigError(f"cannot read colour thresholds {path}: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else "syntax error"
        raise LabConfigError(f"colour thresholds {path} are not valid YAML: {first}") from None
    if not isinstance(data, dict):
        raise LabConfigError(f"colour thresholds {path} must be a mapping with a 'lab' section")
    data.setdefault("_source", str(path))
    return data


def lab_thresholds(config: dict[str, Any], color: str,
                   camera: str = "Stereo") -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Returns the (min, max) LAB triples for ``color``.

    Raises:
        LabConfigError: when the section or colour is missing or the values are not three numbers 0..255.
    """
    where = config.get("_source", "the colour thresholds")
    try:
        entry = config["lab"][camera][color]
        lo, hi = entry["min"], entry["max"]
    except (KeyError, TypeError):
        raise LabConfigError(f"{where} has no lab: {camera}: {color}: min/max entry") from None
    out = []
    for name, triple in (("min", lo), ("max", hi)):
        if not (isinstance(triple, list | tuple) and len(triple) == 3
                and all(isinstance(v, int | float) and 0 <= v <= 255 for v in triple)):
            raise LabConfigError(f"{where}: lab: {camera}: {color}: {name} must be three numbers 0..255")
        out.append(tuple(int(v) for v in triple))
    return out[0], out[1]
