"""The backend registry: ``--backend NAME`` from the entry-point group ``roverbt.backends``."""

from __future__ import annotations

import functools

from roverbt.hardware.backends import BackendSpec
from roverbt.plugins import PluginError, entry_point_targets, load_target

GROUP = "roverbt.backends"


@functools.cache
def available_backends() -> dict[str, BackendSpec]:
    """Every registered backend by name (``sim`` first)."""
    out: dict[str, BackendSpec] = {}
    for name, target in sorted(entry_point_targets(GROUP).items(), key=lambda item: item[0] != "sim"):
        spec = load_target(target, f"backend {name!r}")
        if not isinstance(spec, BackendSpec) or spec.name != name:
            raise PluginError(f"backend {name!r} ({target}) is not a BackendSpec named {name!r}")
        out[name] = spec
    return out
