"""The worker registry: perception workers by name, from the entry-point group ``roverbt.workers``."""

from __future__ import annotations

import functools
from collections.abc import Mapping

from roverbt.common.workers import WorkerSpec
from roverbt.plugins import load_group

GROUP = "roverbt.workers"


class UnknownWorkerError(KeyError):
    def __str__(self) -> str:
        return str(self.args[0])


@functools.cache
def available_workers() -> dict[str, WorkerSpec]:
    """Every registered worker by name.

    Raises:
        PluginError: an entry point that does not load or is not a WorkerSpec of its name.
    """
    return load_group(GROUP, WorkerSpec, "worker")


def get_worker(name: str) -> WorkerSpec:
    """Raises UnknownWorkerError, listing the known workers."""
    workers = available_workers()
    try:
        return workers[name]
    except KeyError:
        raise UnknownWorkerError(f"unknown worker {name!r}; known workers: {', '.join(sorted(workers))}") from None


def worker_sections() -> list[tuple[str, Mapping[str, type]]]:
    """(owner, sections) of every registered worker, for the configuration."""
    return [(f"worker {spec.name!r}", spec.config) for spec in available_workers().values()]
