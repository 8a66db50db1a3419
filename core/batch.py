"""One function over many inputs (a log a task) on every core, or on a Dask cluster.

The results come back in the order of the inputs and are those of a plain loop bit for bit: each
task runs the same code on the same input, only in another process. A task that raises is
reported as a :class:`TaskResult` with its input and the reason, and the others go on.

Workers are started with ``spawn`` (never ``fork``): a window's process holds Qt and threads
that a forked child must not inherit. The function must be importable at module level (a worker
imports it by name), and so must everything its inputs and results hold.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any

CLUSTER_EXTRA = "pip install 'imuscope[cluster]'"


@dataclass(frozen=True)
class TaskResult:
    """One input's outcome: ``value`` when the task returned, else ``error`` ("TypeError: …")."""

    index: int
    item: Any
    value: Any = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


def default_jobs() -> int:
    """The cores this process may run on (``os.sched_getaffinity``; ``os.cpu_count`` elsewhere)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # macOS and Windows have no affinity call
        return max(1, os.cpu_count() or 1)


def parse_jobs(text: str) -> int:
    """``--jobs N``: a whole number from 1 to 256 (0 or "auto": every core)."""
    if text.strip().lower() in ("0", "auto"):
        return default_jobs()
    try:
        jobs = int(text)
    except ValueError:
        raise ValueError(
            f"--jobs {text!r}: a whole number of processes, 1 or more (0: every core)"
        ) from None
    if not 1 <= jobs <= 256:
        raise ValueError(f"--jobs {jobs}: from 1 to 256 processes (0: every core)")
    return jobs


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def _guarded(function: Callable, item):
    """Run in the worker: (value, None) or (None, reason), so one task's fault stays its own."""
    try:
        return function(item), None
    except Exception as exc:  # noqa: BLE001 - any fault of one input is reported with it, not raised
        return None, _error_text(exc)


def run_batch(
    function: Callable,
    items: Iterable,
    *,
    jobs: int = 1,
    cluster: str | None = None,
    on_done: Callable[[int, int], None] | None = None,
    cancel: threading.Event | None = None,
) -> Iterator[TaskResult]:
    """``function(item)`` for every item, yielded as :class:`TaskResult` in the items' order.

    ``jobs`` processes on this machine (1: in this process, as a plain loop), or the Dask
    scheduler at ``cluster`` ("tcp://host:8786"). ``on_done(done, total)`` is called as tasks
    finish, in any order (a progress line). Setting ``cancel`` stops handing out tasks: the
    ones not started are dropped, and the iteration ends after those already running."""
    items = list(items)
    if cluster:
        yield from _run_on_cluster(function, items, cluster, on_done, cancel)
    elif jobs <= 1 or len(items) <= 1:
        yield from _run_here(function, items, on_done, cancel)
    else:
        yield from _run_in_pool(function, items, min(jobs, len(items)), on_done, cancel)


def _run_here(function, items, on_done, cancel):
    for index, item in enumerate(items):
        if cancel is not None and cancel.is_set():
            return
        value, error = _guarded(function, item)
        if on_done:
            on_done(index + 1, len(items))
        yield TaskResult(index, item, value, error)


class _InOrder:
    """Holds finished tasks until every earlier one is out: results leave in the inputs' order
    without waiting for the slowest before reporting progress."""

    def __init__(self, items):
        self.items, self.finished, self.next_index = items, {}, 0

    def add(self, index, future, lost: str, on_done):
        """The outcome of ``future`` (a :func:`_guarded` call) for input ``index``; ``lost``
        prefixes the reason when the future itself failed (a worker died, a result that would
        not travel)."""
        try:
            value, error = future.result()
        except Exception as exc:  # noqa: BLE001 - whatever ended the worker is that input's failure
            value, error = None, f"{lost}: {_error_text(exc)}"
        self.finished[index] = (value, error)
        if on_done:
            on_done(len(self.finished) + self.next_index, len(self.items))

    def ready(self):
        while self.next_index in self.finished:
            value, error = self.finished.pop(self.next_index)
            yield TaskResult(self.next_index, self.items[self.next_index], value, error)
            self.next_index += 1


def _run_in_pool(function, items, jobs, on_done, cancel):
    order = _InOrder(items)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        pending = {pool.submit(_guarded, function, item): index for index, item in enumerate(items)}
        try:
            while pending:
                if cancel is not None and cancel.is_set():
                    for future in pending:
                        future.cancel()
                    return
                finished, _ = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                for future in finished:
                    order.add(pending.pop(future), future, "the worker stopped", on_done)
                yield from order.ready()
        finally:
            for future in pending:
                future.cancel()


def _run_on_cluster(function, items, address, on_done, cancel):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise RuntimeError(
            f"--cluster needs Dask's distributed scheduler client: {CLUSTER_EXTRA}"
        ) from None
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise RuntimeError(
            f"--cluster {address}: cannot reach the scheduler ({_error_text(exc)})"
        ) from exc
    order = _InOrder(items)
    try:
        futures = client.map(_guarded, [function] * len(items), items, pure=False)
        index_of = {future.key: index for index, future in enumerate(futures)}
        for future in as_completed(futures, loop=client.loop):
            if cancel is not None and cancel.is_set():
                client.cancel(futures)
                return
            order.add(index_of[future.key], future, "on the cluster", on_done)
            yield from order.ready()
    finally:
        client.close()


class BatchProgress:
    """``on_done`` for :func:`run_batch` that tells a person on stderr how far a batch is: logs
    done of total, elapsed and remaining. A bar redrawn in place on a terminal, plain lines at
    most every ``every_s`` otherwise; nothing for a batch that ends within ``quiet_s``."""

    def __init__(
        self, what: str, stream, quiet_s: float = 2.0, every_s: float = 5.0, clock=time.monotonic
    ):
        self.what, self.stream, self.quiet_s, self.every_s, self.clock = (
            what,
            stream,
            quiet_s,
            every_s,
            clock,
        )
        self.started = clock()
        self.last_shown = None
        self.terminal = bool(getattr(stream, "isatty", lambda: False)())

    def __call__(self, done: int, total: int) -> None:
        now = self.clock()
        elapsed = now - self.started
        if elapsed < self.quiet_s and done < total:
            return
        if (
            not self.terminal
            and done < total
            and self.last_shown is not None
            and now - self.last_shown < self.every_s
        ):
            return
        if self.last_shown is None and done == total and elapsed < self.quiet_s:
            return  # a quick batch says nothing
        self.last_shown = now
        remaining = elapsed / done * (total - done) if done else float("nan")
        text = f"{self.what}: {done} of {total} done, {_clock(elapsed)} elapsed"
        if done < total:
            text += f", about {_clock(remaining)} left"
        if self.terminal:
            width = 20
            filled = round(width * done / total) if total else width
            end = "\n" if done == total else ""
            self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {text}\x1b[K{end}")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    if seconds != seconds:  # NaN: nothing finished yet
        return "?"
    seconds = round(seconds)
    return f"{seconds // 60}:{seconds % 60:02d}" if seconds >= 60 else f"{seconds} s"
