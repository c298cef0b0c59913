"""CPU time per stage of one run, from the pipeline's stage events.

Why: a run's ``timings_s`` are wall times, which on a shared machine measure its load more
than the run; a campaign's cost is CPU time. :class:`StageCPU` is an ``on_stage`` callback of
:func:`lab.pipeline.run_scenario` that adds up ``time.process_time`` per stage, with the world
and verdict stages under ``execute`` as the pipeline's own timings count them. Process time,
not thread time: the recorder encodes partly in the Rerun SDK's own threads (thread time
missed about 30 % of the record stage's CPU). A Ray worker's own threads (gRPC, heartbeats)
count too, about 2 % of a run (``bench/campaign.py`` measures them apart).
"""

from __future__ import annotations

import time

#: Stages whose time the pipeline counts under another stage's timing.
COUNTED_UNDER = {"world": "execute", "verdict": "execute"}


class StageCPU:
    """``on_stage(scenario, stage, event)`` collecting CPU seconds per stage (and ``total``)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._started: dict[str, float] = {}
        self._t0 = time.process_time()

    def __call__(self, _scenario: str, stage: str, event: str) -> None:
        now = time.process_time()
        if event == "start":
            self._started[stage] = now
            return
        key = COUNTED_UNDER.get(stage, stage)
        self.seconds[key] = self.seconds.get(key, 0.0) + now - self._started.pop(stage, now)

    def result(self) -> dict[str, float]:
        """Seconds per stage and ``total`` (from construction to now), rounded to 0.1 ms."""
        out = {k: round(v, 4) for k, v in self.seconds.items()}
        out["total"] = round(time.process_time() - self._t0, 4)
        return out
