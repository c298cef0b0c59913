"""The driver's window: runs waiting for a skill still being prepared hold no worker, so they
do not fill the window (else every worker but the preparing one idles), and StageCPU's
per-stage CPU times. No Ray needed: the tasks are stand-ins that hand out tokens."""

from __future__ import annotations

import itertools
import time

from lab.campaign.cpu import StageCPU
from lab.campaign.engine import WAITING_PER_CPU, CampaignRun, _Dispatch, _fill


class _Task:
    """A stand-in for a Ray remote function: ``remote(...)`` returns a fresh token."""

    def __init__(self, kind: str, log: list[str]) -> None:
        self.kind, self.log, self.ids = kind, log, itertools.count()

    def remote(self, *args: object) -> str:
        token = f"{self.kind}{next(self.ids)}"
        self.log.append(token)
        return token


def _dispatch(keys: list[str], shared: set[str]) -> tuple[_Dispatch, list[str]]:
    log: list[str] = []
    left: dict[str, int] = {}
    for k in keys:
        left[k] = left.get(k, 0) + 1
    d = _Dispatch(
        runs=[None] * len(keys),  # type: ignore[list-item]
        scenarios=[None] * len(keys),  # type: ignore[list-item]
        keys=keys,
        shared=shared,
        left=left,
        record="none",
        out=CampaignRun([None] * len(keys), 0.0, 2, 0),
        prep_task=_Task("prep", log),
        run_task=_Task("run", log),
    )
    return d, log


def test_runs_waiting_for_their_skill_do_not_fill_the_window() -> None:
    # three skills of four runs each, two CPUs: a window of four startable tasks
    keys = [k for k in "abc" for _ in range(4)]
    d, log = _dispatch(keys, set("abc"))
    queue = list(range(len(keys)))
    _fill(d, queue, window=4, cpus=2)
    # two preparations run at once (their runs queued behind them), instead of one
    # preparation and three runs that cannot start before it; the cap of waiting runs
    # (WAITING_PER_CPU per CPU) holds back the third skill
    assert [t for t in log if t.startswith("prep")] == ["prep0", "prep1"]
    assert d.busy() == 2 and d.n_waiting() == 8 and len(queue) == 4
    d.prepared("prep0")  # skill a is ready: its four runs can start
    assert d.busy() == 1 + 4 and d.n_waiting() == 4


def test_waiting_runs_are_capped() -> None:
    keys = [k for k in "abcdefgh" for _ in range(3)]
    d, _ = _dispatch(keys, set("abcdefgh"))
    queue = list(range(len(keys)))
    _fill(d, queue, window=100, cpus=1)
    assert d.n_waiting() == WAITING_PER_CPU  # the cap stops submitting, not the window
    assert queue


def test_own_skills_fill_the_window_as_before() -> None:
    d, log = _dispatch(list("abcdef"), set())
    queue = list(range(6))
    _fill(d, queue, window=4, cpus=2)
    assert log == ["run0", "run1", "run2", "run3"] and d.busy() == 4 and queue == [4, 5]


def test_stage_cpu_adds_up_per_stage_with_world_under_execute() -> None:
    cpu = StageCPU()

    def busy(s: float) -> None:
        t = time.thread_time()
        while time.thread_time() - t < s:
            pass

    for stage, seconds in (("learn", 0.02), ("world", 0.01), ("execute", 0.02)):
        cpu("sc", stage, "start")
        busy(seconds)
        cpu("sc", stage, "done")
    out = cpu.result()
    assert set(out) == {"learn", "execute", "total"}
    assert out["learn"] >= 0.02 and out["execute"] >= 0.03
    assert out["total"] >= out["learn"] + out["execute"] - 1e-3
