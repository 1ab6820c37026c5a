"""The one progress display of every study (``easdst bench``, ``swarm compare``, ``navigate
study``): one rich bar per phase, with counts, failures and ETA."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


class BenchProgress:
    """One bar per phase (the benchmark's ``instances``, ``references``, ``runs``; a study's
    own phases); counts the cases that failed (``failed_label`` says how)."""

    def __init__(self, console: Console | None = None) -> None:
        self.progress = Progress(
            TextColumn("{task.description:<11}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[note]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
        )
        self.tasks: dict[str, Any] = {}
        self.labels: dict[str, str] = {}
        self.failed = 0

    def __enter__(self) -> BenchProgress:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def start_phase(
        self, name: str, total: int, done: int = 0, failed_label: str = "without schedule"
    ) -> None:
        note = f"({done} resumed)" if done else ""
        self.labels[name] = failed_label
        self.tasks[name] = self.progress.add_task(name, total=total, completed=done, note=note)

    def advance(self, name: str, failed: bool = False) -> None:
        if failed:
            self.failed += 1
            self.progress.update(self.tasks[name], note=f"{self.failed} {self.labels[name]}")
        self.progress.advance(self.tasks[name])
