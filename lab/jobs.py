"""Run independent jobs in worker processes, and stop them cleanly on Ctrl-C or SIGTERM.

Why not ``concurrent.futures``: a process pool hands queued jobs to its workers ahead of time,
so after an interrupt they still start, and SIGTERM to the parent leaves its workers running.
Here each worker gets a job only when it is idle (nothing is queued anywhere), ignores SIGINT
(the parent decides) and turns SIGTERM into :class:`Interrupted`, so a job that is stopped
unwinds through its ``finally`` blocks: temporary files are removed, the physics client is
closed, and a file is either complete under its real name or absent. The parent terminates
every worker on the way out, whatever ended the loop, and waits for them.

Progress events travel from the workers over a queue to ``on_event`` in the parent.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import queue
import signal
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from types import FrameType
from typing import Any

#: Seconds a stopped worker gets to unwind before it is killed.
STOP_GRACE_S = 10.0

#: The event sink of a worker process (set by :func:`_worker`); ``None`` in the parent.
_EVENTS: Any = None


class Interrupted(BaseException):
    """SIGTERM (or SIGINT) arrived: unwind and stop. ``exit_code`` is 128 + the signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.exit_code = 128 + signum


def _raise_interrupted(signum: int, _frame: FrameType | None) -> None:
    raise Interrupted(signum)


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Interrupted` (Ctrl-C raises KeyboardInterrupt)."""
    previous = signal.signal(signal.SIGTERM, _raise_interrupted)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def emit(event: tuple[Any, ...]) -> bool:
    """Send a progress event to the parent from inside a worker; False outside one."""
    if _EVENTS is None:
        return False
    _EVENTS.put(event)
    return True


def _worker(tasks: Any, results: Any, events: Any, fn: Callable[[Any], Any]) -> None:
    """A worker process: run one task at a time until ``None`` or SIGTERM."""
    global _EVENTS
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _raise_interrupted)
    _EVENTS = events
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)  # N workers on N cores: one BLAS/OpenMP thread each
        while (item := tasks.get()) is not None:
            index, task = item
            results.put((index, fn(task)))
    except Interrupted:
        # Stopped: what is still in the queues' buffers is not needed; exit without waiting.
        events.cancel_join_thread()
        results.cancel_join_thread()


@dataclass
class _Pool:
    """The worker processes, one inbox each, and the queues they answer on."""

    fn: Callable[[Any], Any]
    ctx: Any = field(default_factory=lambda: mp.get_context("spawn"))
    workers: list[Any] = field(default_factory=list)
    inboxes: list[Any] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.results, self.events = self.ctx.Queue(), self.ctx.Queue()

    def start(self, slot: int | None = None) -> int:
        """Start a worker (in ``slot``, replacing a dead one, or a new slot); returns the slot."""
        inbox = self.ctx.Queue()
        w = self.ctx.Process(
            target=_worker, args=(inbox, self.results, self.events, self.fn), daemon=True
        )
        with _signals_ignored():  # a child inherits "ignored" across exec: no Ctrl-C in its boot
            w.start()
        if slot is None:
            self.workers.append(w)
            self.inboxes.append(inbox)
            return len(self.workers) - 1
        self.workers[slot], self.inboxes[slot] = w, inbox
        return slot


def run_jobs(
    fn: Callable[[Any], Any],
    tasks: Sequence[Any],
    n_jobs: int,
    on_event: Callable[..., None] | None = None,
    on_crash: Callable[[Any, int | None], Any] | None = None,
) -> list[Any]:
    """``[fn(t) for t in tasks]`` in ``n_jobs`` spawned processes (``fn`` must not raise).

    A worker that dies inside a task (a crash in native code) gives that task the result
    ``on_crash(task, exitcode)`` (default None) and is replaced. An interrupt in the parent
    (KeyboardInterrupt, :class:`Interrupted`) propagates after every worker has been stopped
    and has exited; tasks not yet started never start.
    """
    pool = _Pool(fn)
    out: list[Any] = [None] * len(tasks)
    try:
        for _ in range(n_jobs):
            pool.start()
        _dispatch(pool, tasks, out, on_event, on_crash or (lambda _t, _c: None))
        for inbox in pool.inboxes:
            inbox.put(None)
        for w in pool.workers:
            w.join()
    finally:
        _stop(pool.workers)
    return out


def _dispatch(
    pool: _Pool,
    tasks: Sequence[Any],
    out: list[Any],
    on_event: Callable[..., None] | None,
    on_crash: Callable[[Any, int | None], Any],
) -> None:
    """Give each idle worker the next task until every task has a result."""
    idle = list(range(len(pool.workers)))
    busy: dict[int, int] = {}  # task index -> worker slot
    next_task = 0
    while next_task < len(tasks) or busy:
        while idle and next_task < len(tasks):
            slot = idle.pop(0)
            pool.inboxes[slot].put((next_task, tasks[next_task]))
            busy[next_task] = slot
            next_task += 1
        _drain(pool.events, on_event)
        try:
            index, result = pool.results.get(timeout=0.1)
        except queue.Empty:
            for index, slot in list(busy.items()):
                if not pool.workers[slot].is_alive():
                    out[index] = on_crash(tasks[index], pool.workers[slot].exitcode)
                    del busy[index]
                    idle.append(pool.start(slot))
            continue
        out[index] = result
        if index in busy:  # else its worker died just after answering, and was replaced
            idle.append(busy.pop(index))
    _drain(pool.events, on_event)


def _drain(events: Any, on_event: Callable[..., None] | None) -> None:
    while True:
        try:
            event = events.get_nowait()
        except queue.Empty:
            return
        if on_event is not None:
            on_event(*event)


@contextlib.contextmanager
def _signals_ignored() -> Iterator[None]:
    """SIGINT and SIGTERM ignored within the block (restored after, whatever happens)."""
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _stop(workers: list[Any]) -> None:
    """SIGTERM every live worker, give it :data:`STOP_GRACE_S` to unwind, then kill it.

    A second Ctrl-C or SIGTERM meanwhile is ignored, so the clean-up itself is never cut short.
    """
    with _signals_ignored():
        _terminate_and_wait(workers)


def _terminate_and_wait(workers: list[Any]) -> None:
    for w in workers:
        if w.is_alive():
            w.terminate()
    for w in workers:
        if w.pid is None:
            continue
        w.join(STOP_GRACE_S)
        if w.is_alive():
            w.kill()
            w.join()
