"""The live terminal view: the tree with each node's status, key blackboard values, the tick rate."""

from __future__ import annotations

import time
from typing import Any

import py_trees
from rich.console import Group
from rich.live import Live
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

_STYLE = {"SUCCESS": "green", "FAILURE": "red", "RUNNING": "yellow", "INVALID": "dim"}


def tree_text(root: py_trees.behaviour.Behaviour) -> Text:
    """The tree, one node per line, coloured by status, with each node's feedback message."""
    text = Text()

    def walk(node: py_trees.behaviour.Behaviour, depth: int) -> None:
        status = node.status.value
        text.append("    " * depth)
        text.append(f"[{status[0] if status != 'INVALID' else '-'}] ", style=_STYLE[status])
        text.append(node.name, style="bold" if depth == 0 else "")
        if node.feedback_message:
            text.append(f"  {node.feedback_message}", style="dim")
        text.append("\n")
        for child in node.children:
            walk(child, depth + 1)

    walk(root, 0)
    return text


def values_table(values: dict[str, Any]) -> Table:
    table = Table(show_header=True, header_style="bold", expand=True)
    table.add_column("value")
    table.add_column("now", overflow="fold")
    for name, value in values.items():
        table.add_row(name, str(value))
    return table


class LiveView:
    """Redraws the tree and values at most ``hz`` times a second (rendering is not free)."""

    def __init__(self, title: str, hz: float = 8.0) -> None:
        self.title = title
        self.period = 1.0 / hz
        self._live = Live(auto_refresh=False, transient=False)
        self._last = 0.0
        self._last_ticks = 0
        self._rate = 0.0

    def __enter__(self) -> LiveView:
        self._live.__enter__()
        self._last = time.monotonic()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._live.__exit__(*exc)

    def update(self, root: py_trees.behaviour.Behaviour, ticks: int, values: dict[str, Any],
               force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last < self.period:
            return
        if now > self._last:
            self._rate = (ticks - self._last_ticks) / (now - self._last)
        self._last, self._last_ticks = now, ticks
        header = Text(f"{self.title}   tick {ticks}   {self._rate:.0f} ticks/s", style="bold")
        self._live.update(Group(header, Panel(tree_text(root), title="tree"), values_table(values)), refresh=True)
