"""The backend registry: ``--backend NAME`` from the entry-point group ``roverbt.backends``."""

from __future__ import annotations

import functools

from roverbt.hardware.backends import BackendSpec
from roverbt.plugins import load_group

GROUP = "roverbt.backends"


@functools.cache
def available_backends() -> dict[str, BackendSpec]:
    """Every registered backend by name (``sim`` first).

    Raises:
        PluginError: an entry point that does not load or is not a BackendSpec of its name.
    """
    return load_group(GROUP, BackendSpec, "backend", first="sim")
