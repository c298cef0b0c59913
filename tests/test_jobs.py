"""Worker processes: results in task order, a crashed worker replaced, nothing left running.

The signal behaviour through the real ``lab run`` is in ``tests/test_cli.py``.
"""

from __future__ import annotations

import os
import signal
import time

import pytest

from lab.jobs import Interrupted, run_jobs, sigterm_interrupts


def test_results_come_back_in_task_order() -> None:
    events: list[tuple[object, ...]] = []
    assert run_jobs(abs, [-3, 1, -2, 5, -8], 2, on_event=lambda *e: events.append(e)) == [
        3,
        1,
        2,
        5,
        8,
    ]


def test_a_worker_that_dies_gives_its_task_the_crash_result() -> None:
    # os._exit(n) kills the worker inside the task with exit code n
    out = run_jobs(os._exit, [3, 4, 5], 2, on_crash=lambda task, code: ("crashed", task, code))
    assert out == [("crashed", 3, 3), ("crashed", 4, 4), ("crashed", 5, 5)]


def test_sigterm_raises_interrupted_only_inside_the_block() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Interrupted) as info, sigterm_interrupts():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler interrupts this at once
    assert info.value.exit_code == 143
    assert signal.getsignal(signal.SIGTERM) is before
