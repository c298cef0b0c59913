"""Run a campaign's runs as Ray tasks: shared skills, one writer, resume, clean interrupts.

Why it is written this way:

- Every run is one Ray task (``num_cpus=1``): a Ray worker process runs one task at a time and
  each run connects and closes its own PyBullet DIRECT client, so there is one PyBullet
  process per worker. BLAS/OpenMP threads are pinned to 1 in every worker (environment of the
  runtime and threadpoolctl), so N workers use N cores, not N x cores.
- Runs whose scenarios differ only in the world share one prepared skill: a ``prepare`` task
  per (scenario, seed) puts demonstrations + fit into Ray's object store and the runs take it
  as an argument (Ray resolves it before they start). A skill used by one run only is not
  prepared apart (nothing to share).
- Of the runs that share a skill, those whose worlds differ only in frictions or grip force
  also share its plan (candidates, checks, the twist check: ``lab.stage_results.PreparedPlan``),
  made once by the same ``prepare`` task for every such world; their reports say
  ``approach.plan_reused``. The plans follow from the run plan alone, so whether a run reuses
  does not depend on the number of workers or the order they finish in.
- Workers return the report (and the recording's bytes for a failed run or on request); the
  driver alone writes files, atomically, so a cluster needs no shared file system and an
  interrupt (Ctrl-C, a lost worker) never leaves a half-written file. Ray re-executes a task
  whose worker died (``max_retries``); the runs are deterministic, so a retry is the same run.
- Without ``address`` Ray starts locally (``num_cpus`` = workers or the machine's) and stops at
  the end; with one, the cluster's nodes need screwlab installed (the same version).
- Runs are submitted in a window of twice the cluster's CPUs, so the wall budget can stop
  submitting and an interrupt has little to cancel. The window counts work a worker can start:
  a run still waiting for its shared skill holds no CPU, so it does not count, while the
  ``prepare`` task it waits for does. Otherwise a window full of runs of one skill leaves
  every worker but the preparing one idle until the skill is ready (measured with
  ``bench/campaign.py``: one core of two idle during every skill's preparation). Waiting runs
  are capped too (``WAITING_PER_CPU``), so an interrupt still has little to cancel.
"""

from __future__ import annotations

import copy
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from lab.campaign.cpu import StageCPU
from lab.campaign.plan import RunSpec
from lab.campaign.store import RunStore
from lab.scenario import Scenario
from lab.stage_results import skill_key

THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
RECORD_NOT_KEPT = "campaign: passed run, recorded for failures only (record: failures)"
#: Runs in flight per CPU that may wait for a skill still being prepared.
WAITING_PER_CPU = 4


class RunInfeasible(Exception):
    """The scripted teacher cannot demonstrate this run's scenario: a measured outcome of the
    perturbation (cause "demonstration infeasible"), not a crash. One string: picklable."""


class ClusterError(RuntimeError):
    """The Ray cluster given by ``--address`` cannot be reached (one line, exit 2)."""


@dataclass
class RunResult:
    """What the driver knows about one run once it has finished (or could not)."""

    run: RunSpec
    report: dict[str, Any] | None
    skill: str  # "shared" (prepared once for several runs) | "own"
    skill_key: str
    error: str | None = None
    resumed: bool = False
    infeasible: bool = False

    @property
    def passed(self) -> bool:
        return bool(self.report is not None and self.report.get("passed"))


@dataclass
class CampaignRun:
    """All results in plan order (``None``: not run, because of the budget or an interrupt)."""

    results: list[RunResult | None]
    wall_s: float
    workers: int
    skills_prepared: int
    plans_prepared: int = 0
    interrupted: bool = False
    budget_stopped: bool = False
    extras: dict[str, Any] = field(default_factory=dict)


def pin_threads() -> None:
    """One BLAS/OpenMP thread in this process (a worker per core, no oversubscription)."""
    for k, v in THREAD_ENV.items():
        os.environ.setdefault(k, v)
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def prepare(scenario: Scenario, plan_worlds: tuple[Scenario, ...] = ()) -> Any:
    """Demonstrate + fit once, and plan + check once for each of ``plan_worlds`` (the worlds
    several runs of this skill share, differing only in frictions or grip force); a Ray task
    body, also used in-process by the benchmark."""
    pin_threads()
    from lab.pipeline import StageFailed, prepare_plans, prepare_skill

    try:
        skill = prepare_skill(scenario)
        return prepare_plans(skill, plan_worlds) if plan_worlds else skill
    except StageFailed as exc:
        raise RunInfeasible(exc.reason) from None


def _run(
    run: RunSpec, scenario: Scenario, prepared: Any, record: bool, cpu: StageCPU
) -> tuple[Any, bytes | None]:
    from lab.pipeline import run_scenario

    with tempfile.TemporaryDirectory(prefix="screwlab-run-") as tmp:
        outcome = run_scenario(
            scenario,
            scenario_file=run.scenario_file,
            out_dir=tmp if record else None,
            record=record,
            prepared=prepared,
            on_stage=cpu,
        )
        rrd = outcome.rrd_path.read_bytes() if outcome.rrd_path is not None else None
    return outcome, rrd


def execute_run(
    run: RunSpec, scenario: Scenario, prepared: Any, record: str
) -> tuple[dict[str, Any], bytes | None]:
    """One run in this process: the report as ``lab run`` writes it, and the recording's bytes
    when it is kept (``record``: failures | all | none).

    ``failures``: the run goes without a recording; a failed one is run again with it (the
    same run: same scenario, seed and skill, so the same report), so passing runs pay nothing
    for recordings. A demonstration that cannot be made is a failed run like any other (the
    report names the stage and the reason). ``timings_s.cpu_s`` adds the CPU seconds per
    stage (both passes of a failed run: what the run cost the campaign).
    """
    pin_threads()
    if prepared is not None:
        prepared = copy.deepcopy(prepared)  # the object store's arrays are read-only views
    cpu = StageCPU()
    outcome, rrd = _run(run, scenario, prepared, record == "all", cpu)
    if record == "failures" and not outcome.passed:
        outcome, rrd = _run(run, scenario, prepared, True, cpu)
    report = outcome.report
    if rrd is not None:
        report["recording"] = f"{run.run_id}.rrd"
    elif record == "failures":
        report["stages"]["record"] = {"ran": False, "reason": RECORD_NOT_KEPT}
    report["timings_s"]["cpu_s"] = cpu.result()
    return report, rrd


def init_ray(address: str | None, workers: int | None) -> bool:
    """Connect (or start) Ray; True when this call started it (and so must stop it)."""
    import ray

    if ray.is_initialized():
        return False
    # Ray runs its workers at nice 15 by default; a campaign is the job in the foreground here,
    # run at the priority `lab run` would have (a cluster's own settings are left alone).
    if not address:
        os.environ.setdefault("RAY_worker_niceness", "0")
    env = {"env_vars": dict(THREAD_ENV)}
    if address:
        try:
            ray.init(address=address, runtime_env=env, logging_level="WARNING")
        except (ConnectionError, RuntimeError) as exc:
            lines = [ln for ln in str(exc).splitlines() if ln.strip()]
            first = lines[0] if lines else str(exc)
            raise ClusterError(f"cannot connect to the Ray cluster ({first})") from exc
    else:
        ray.init(
            num_cpus=workers or os.cpu_count() or 1,
            runtime_env=env,
            include_dashboard=False,
            logging_level="WARNING",
            log_to_driver=False,  # a crashed run's traceback comes back with its exception
        )
    return True


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    tail = [ln for ln in text if ln.strip()][-1:] if text else []
    return f"{type(exc).__name__}: {tail[0] if tail else ''}".strip()


def _resumed_and_todo(
    runs: list[RunSpec],
    keys: list[str],
    store: RunStore,
    resume: bool,
    results: list[RunResult | None],
    on_result: Callable[[RunResult, int, int], None] | None,
) -> list[int]:
    """Fill ``results`` with the runs a resumed campaign already has; the indices left to run."""
    todo: list[int] = []
    for i, run in enumerate(runs):
        done = store.load_complete(run) if resume else None
        if done is None:
            todo.append(i)
            continue
        results[i] = RunResult(run, done, "own", keys[i], resumed=True)
        if on_result:
            on_result(results[i], i, len(runs))
    return todo


def _group_sizes(todo: list[int], keys: list[str]) -> dict[str, int]:
    """How many runs still to run take each skill."""
    sizes: dict[str, int] = {}
    for i in todo:
        sizes[keys[i]] = sizes.get(keys[i], 0) + 1
    return sizes


def shared_worlds(
    indices: list[int], keys: list[str], scenarios: list[Scenario], shared: set[str]
) -> dict[str, tuple[Scenario, ...]]:
    """Per shared skill, one scenario for each world (plan key) that two or more of its runs
    share: the plans its ``prepare`` task makes once. A function of the run plan alone, so the
    same runs reuse whatever the number of workers and whatever a resume left to run."""
    from lab.stage_results import plan_key

    runs_per_world: dict[tuple[str, str], list[int]] = {}
    for i in indices:
        if keys[i] in shared:
            runs_per_world.setdefault((keys[i], plan_key(scenarios[i])), []).append(i)
    worlds: dict[str, tuple[Scenario, ...]] = {}
    for (k, _), idx in runs_per_world.items():
        if len(idx) >= 2:
            worlds[k] = (*worlds.get(k, ()), scenarios[idx[0]])
    return worlds


@dataclass
class _Dispatch:
    """The driver's bookkeeping while runs are in flight: which skill each run takes, the
    prepared skills still to hand out, the submitted tasks, and which skills are ready."""

    runs: list[RunSpec]
    scenarios: list[Scenario]
    keys: list[str]
    shared: set[str]
    left: dict[str, int]  # runs still to submit per skill key
    record: str
    out: CampaignRun
    prep_task: Any
    run_task: Any
    worlds: dict[str, tuple[Scenario, ...]] = field(default_factory=dict)
    skill_refs: dict[str, Any] = field(default_factory=dict)
    pending: dict[Any, int] = field(default_factory=dict)
    preparing: dict[Any, str] = field(default_factory=dict)  # prepare task -> skill key
    waiting: dict[str, set[Any]] = field(default_factory=dict)  # key -> runs not yet startable

    def busy(self) -> int:
        """Tasks a worker can run now: preparations, and runs whose skill is ready."""
        return len(self.preparing) + len(self.pending) - self.n_waiting()

    def n_waiting(self) -> int:
        return sum(len(v) for v in self.waiting.values())

    def submit(self, i: int) -> None:
        """Submit run ``i``, preparing its skill first when several runs share it."""
        k = self.keys[i]
        ref = None
        if k in self.shared:
            if k not in self.skill_refs:
                worlds = self.worlds.get(k, ())
                self.skill_refs[k] = self.prep_task.remote(self.scenarios[i], worlds)
                self.preparing[self.skill_refs[k]] = k
                self.waiting[k] = set()
                self.out.skills_prepared += 1
                self.out.plans_prepared += len(worlds)
            ref = self.skill_refs[k]
            self.left[k] -= 1
            if self.left[k] == 0:
                self.skill_refs.pop(k)  # the tasks hold the reference from here on
        task = self.run_task.remote(self.runs[i], self.scenarios[i], ref, self.record)
        self.pending[task] = i
        if k in self.waiting:
            self.waiting[k].add(task)

    def prepared(self, ref: Any) -> None:
        """A skill is ready (or failed: its runs then fail fast); its runs can start."""
        self.waiting.pop(self.preparing.pop(ref), None)

    def collect(self, ref: Any, store: RunStore) -> int:
        """Take a finished task's outcome into the results (writing its files); its index."""
        import ray

        i = self.pending.pop(ref)
        run, key = self.runs[i], self.keys[i]
        for tasks in self.waiting.values():
            tasks.discard(ref)
        skill = "shared" if key in self.shared else "own"
        try:
            report, rrd = ray.get(ref)
        except RunInfeasible as exc:
            msg = str(getattr(exc, "cause", None) or exc)
            self.out.results[i] = RunResult(run, None, skill, key, msg, infeasible=True)
        except Exception as exc:  # a crashed run is named, never counted a pass
            self.out.results[i] = RunResult(run, None, skill, key, _first_line(exc))
        else:
            store.write(run, report, rrd)
            self.out.results[i] = RunResult(run, report, skill, key)
        return i


def _fill(d: _Dispatch, queue: list[int], window: int, cpus: int) -> None:
    """Submit from the queue, in plan order, while a worker would find work to start."""
    while queue and d.busy() < window and d.n_waiting() < WAITING_PER_CPU * cpus:
        d.submit(queue.pop(0))


def _drive(
    d: _Dispatch,
    queue: list[int],
    store: RunStore,
    cpus: int,
    over_budget: Callable[[], bool],
    on_result: Callable[[RunResult, int, int], None] | None,
) -> None:
    """Keep up to ``2 cpus`` startable tasks in flight until all are done (or the budget stops
    submitting); an interrupt cancels what is in flight."""
    import ray

    n = len(d.runs)
    try:
        while queue or d.pending:
            if queue and over_budget():
                d.out.budget_stopped = True
                queue.clear()
            _fill(d, queue, 2 * cpus, cpus)
            if not d.pending:
                break
            ready, _ = ray.wait([*d.preparing, *d.pending], num_returns=1, timeout=1.0)
            for r in ready:
                if r in d.preparing:
                    d.prepared(r)
                    continue
                i = d.collect(r, store)
                if on_result:
                    on_result(d.out.results[i], i, n)  # type: ignore[arg-type]
    except KeyboardInterrupt:
        d.out.interrupted = True
        for r in [*d.pending, *d.preparing]:
            ray.cancel(r, force=True)


def run_campaign(
    runs: list[RunSpec],
    scenarios: list[Scenario],
    store: RunStore,
    *,
    record: str = "failures",
    address: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    reuse: bool = True,
    max_wall_s: float | None = None,
    on_result: Callable[[RunResult, int, int], None] | None = None,
) -> CampaignRun:
    """Run every run (``scenarios[i]`` is ``runs[i]``'s validated, perturbed scenario)."""
    import ray

    t0 = time.perf_counter()
    results: list[RunResult | None] = [None] * len(runs)
    keys = [skill_key(sc) for sc in scenarios]
    todo = _resumed_and_todo(runs, keys, store, resume, results, on_result)
    group_size = _group_sizes(todo, keys)
    # Who shares follows from the whole plan, not from what is left to run, so a resumed
    # campaign's reports say the same as an uninterrupted one's (a skill left with one run
    # is still prepared apart: the same work, done in its prepare task).
    planned = _group_sizes(list(range(len(runs))), keys)
    shared = {k for k in group_size if reuse and planned[k] >= 2}

    started = init_ray(address, workers) if todo else False
    out = CampaignRun(results, 0.0, 0, 0)
    try:
        if not todo:
            return out
        cpus = int(ray.cluster_resources().get("CPU", 1))
        out.workers = cpus
        dispatch = _Dispatch(
            runs,
            scenarios,
            keys,
            shared,
            dict(group_size),
            record,
            out,
            prep_task=ray.remote(num_cpus=1, max_retries=3)(prepare),
            run_task=ray.remote(num_cpus=1, max_retries=3, num_returns=1)(execute_run),
            worlds=shared_worlds(list(range(len(runs))), keys, scenarios, shared),
        )

        def over_budget() -> bool:
            return max_wall_s is not None and time.perf_counter() - t0 >= max_wall_s

        _drive(dispatch, list(todo), store, cpus, over_budget, on_result)
    finally:
        out.wall_s = time.perf_counter() - t0
        if started:
            ray.shutdown()
    return out
