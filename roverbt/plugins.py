"""Plug-ins by entry point: modes (``roverbt.modes``), workers (``roverbt.workers``) and backends
(``roverbt.backends``). roverbt registers its own the same way, in pyproject.toml, so a separately
installed package adds one without touching roverbt."""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points
from typing import Any


class PluginError(ValueError):
    """A plug-in that cannot be loaded; the message names it and what went wrong."""


def entry_point_targets(group: str) -> dict[str, str]:
    """``{name: "module:attribute"}`` of the group's entry points; the first of a name wins."""
    out: dict[str, str] = {}
    for ep in entry_points(group=group):
        out.setdefault(ep.name, ep.value)
    return out


def load_target(target: str, what: str) -> Any:
    """Imports ``module:attribute``.

    Raises:
        PluginError: the module or attribute cannot be loaded.
    """
    module_name, _, attribute = target.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
        for part in attribute.split(".") if attribute else ():
            obj = getattr(obj, part)
    except Exception as exc:  # noqa: BLE001 - a broken plug-in is reported in one line, whatever broke it
        raise PluginError(f"{what} ({target}) cannot be loaded: {type(exc).__name__}: {exc}") from None
    return obj
