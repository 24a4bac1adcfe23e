"""Plug-ins by entry point: modes (``roverbt.modes``), workers (``roverbt.workers``) and backends
(``roverbt.backends``). roverbt registers its own the same way, in pyproject.toml, so a separately
installed package adds one without touching roverbt."""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points
from typing import Any, TypeVar

T = TypeVar("T")


class PluginError(ValueError):
    """A plug-in that cannot be loaded; the message names it and what went wrong."""


def entry_point_targets(group: str) -> dict[str, str]:
    """``{name: "module:attribute"}`` of the group's entry points.

    Raises:
        PluginError: two installed packages register one name for different objects.
    """
    out: dict[str, str] = {}
    for ep in entry_points(group=group):
        if out.setdefault(ep.name, ep.value) != ep.value:
            raise PluginError(f"{group} {ep.name!r} is registered twice, as {out[ep.name]} and {ep.value}: "
                              f"uninstall one of the packages")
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


def load_group(group: str, spec_type: type[T], what: str, first: str | None = None) -> dict[str, T]:
    """Every plug-in of an entry-point group by name (``first`` leads, the rest by name).

    Raises:
        PluginError: an entry point that does not load, or is not a ``spec_type`` with the entry point's name.
    """
    out: dict[str, T] = {}
    for name, target in sorted(entry_point_targets(group).items(), key=lambda item: (item[0] != first, item[0])):
        spec = load_target(target, f"{what} {name!r}")
        if not isinstance(spec, spec_type) or getattr(spec, "name", None) != name:
            raise PluginError(f"{what} {name!r} ({target}) is not a {spec_type.__name__} named {name!r}")
        out[name] = spec
    return out
