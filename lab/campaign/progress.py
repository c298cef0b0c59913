"""Campaign progress on stderr: done / failed / remaining and the running success rate.

On a terminal a rich progress bar; otherwise (logs, tests, pipes) one line per finished run.
stderr, because stdout carries the summary tables.
"""

from __future__ import annotations

import sys
from typing import TextIO

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from lab.campaign.engine import RunResult
from lab.progress import LiveBar


class CampaignProgress(LiveBar):
    """Called with each finished run (``on_result`` of ``lab.campaign.engine.run_campaign``)."""

    def __init__(self, total: int, stream: TextIO | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.total = total
        self.done = self.passed = self.failed = 0
        if self.stream.isatty():
            self._bar = Progress(
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.description}"),
                TimeElapsedColumn(),
                console=Console(file=self.stream),
            )
            self._task = self._bar.add_task(self._text(), total=total)

    def _text(self) -> str:
        rate = f"{100 * self.passed / self.done:.1f} %" if self.done else "-"
        return (
            f"done {self.done} · failed {self.failed} · remaining {self.total - self.done}"
            f" · success {self.passed}/{self.done} = {rate}"
        )

    def __call__(self, res: RunResult, index: int, total: int) -> None:
        self.done += 1
        if res.passed:
            self.passed += 1
        else:
            self.failed += 1
        if self._bar is not None:
            self._bar.update(self._task, advance=1, description=self._text())
            return
        word = "PASS" if res.passed else ("ERROR" if res.report is None else "FAIL")
        how = " (resumed)" if res.resumed else ""
        print(f"{res.run.run_id} {word}{how} · {self._text()}", file=self.stream, flush=True)
