"""Progress of ``lab run`` on stderr: one bar per scenario, advancing stage by stage.

Why stderr: stdout carries the verdict table, which scripts may parse. On a terminal this is a
rich live display; otherwise (CI logs, tests, pipes) one plain line per stage event, because a
live display written to a file is noise.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import Self, TextIO

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from lab.report import STAGES


class LiveBar:
    """A rich live display on a terminal, nothing otherwise: the context-manager half shared by
    the run and campaign progress reporters (``_bar`` is set by the subclass when live)."""

    _bar: Progress | None = None

    def __enter__(self) -> Self:
        if self._bar is not None:
            self._bar.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._bar is not None:
            self._bar.stop()


class RunProgress(LiveBar):
    """Receives ``(scenario, stage, event)`` from the pipeline (directly or via a queue)."""

    def __init__(self, scenarios: list[str], stream: TextIO | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.live = self.stream.isatty()
        self._t0: dict[tuple[str, str], float] = {}
        self._tasks: dict[str, int] = {}
        if self.live:
            self._bar = Progress(
                TextColumn("{task.fields[name]:<18}"),
                BarColumn(),
                TextColumn("{task.description}"),
                TimeElapsedColumn(),
                console=Console(file=self.stream),
            )
            for name in scenarios:
                self._tasks[name] = self._bar.add_task(
                    "waiting", total=len(STAGES), name=name, start=False
                )

    def __call__(self, scenario: str, stage: str, event: str) -> None:
        key = (scenario, stage)
        if event == "start":
            self._t0[key] = time.perf_counter()
        took = time.perf_counter() - self._t0.get(key, time.perf_counter())
        if self._bar is not None:
            task = self._tasks.get(scenario)
            if task is None:
                return
            self._bar.start_task(task)
            if event == "start":
                self._bar.update(task, description=f"{stage} ...")
            else:
                self._bar.update(task, advance=1, description=f"{stage} {event}")
            if stage == "record" or (stage == "verdict" and event != "start"):
                self._bar.update(task, description="finished")
            return
        if event != "start":
            print(f"[{scenario}] {stage} {event} ({took:.2f} s)", file=self.stream, flush=True)
