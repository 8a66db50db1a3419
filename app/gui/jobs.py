"""Background jobs of the window's parts, with a typed hand-back of each result.

A part starts a job (``imuscope.app.gui.workers``) with the function that takes its result and what the
banner says when it fails: ``jobs.start(ExportResultsJob(results, path), self._on_exported,
failure="Cannot export the results", announced=True)``. The result comes back in the GUI thread
(the runner is a QObject living there, so the job's signals are queued to it), as the job's
``work()`` returned it; no handler is looked up by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from pyqtgraph.Qt import QtCore

from imuscope.app.gui.workers import Job
from imuscope.core.memory import release_freed_memory

Done = Callable[[Any, Any], None]  # (the job, what its work() returned)
Failed = Callable[[Any, str], None]  # (the job, the message)


@dataclass
class _Started:
    done: Done
    failure: str | Failed  # a banner text ("Cannot …: message"), or a function of its own
    announced: bool  # it said "Writing …" in the status bar: cleared when it fails
    finish_on_close: bool  # an export in progress is finished, not thrown away, on closing


class JobRunner(QtCore.QObject):
    """Runs the parts' jobs; ``progressed`` relays every job's progress (fraction −1: unknown)."""

    progressed = QtCore.Signal(object, float, str)  # job, fraction in [0, 1], what it does

    def __init__(self, banner, status_bar, parent=None):
        super().__init__(parent)
        self._banner = banner
        self._status_bar = status_bar
        self._started: dict[Job, _Started] = {}

    def start(
        self,
        job: Job,
        done: Done,
        failure: str | Failed,
        announced: bool = False,
        finish_on_close: bool = False,
    ) -> Job:
        """Start ``job``; ``done(job, result)`` when it finishes, ``failure`` when it fails (a
        cancelled job calls neither)."""
        self._started[job] = _Started(done, failure, announced, finish_on_close)
        job.signals.progress.connect(self._on_progress)
        job.signals.finished.connect(self._on_finished)
        job.signals.failed.connect(self._on_failed)
        job.start()
        return job

    def running(self) -> list[Job]:
        return list(self._started)

    def _forget(self, job: Job) -> _Started | None:
        job.join(2.0)
        return self._started.pop(job, None)

    def _on_progress(self, job, fraction: float, text: str) -> None:
        self.progressed.emit(job, fraction, text)

    def _on_finished(self, job, result) -> None:
        started = self._forget(job)
        if started is not None:
            started.done(job, result)
        release_freed_memory()  # the job's temporaries: an hour's log leaves ~350 MB free but held

    def _on_failed(self, job, message: str) -> None:
        started = self._forget(job)
        if started is not None:
            if callable(started.failure):
                started.failure(job, message)
            else:
                if started.announced:  # "Writing …" / "Computing …" is no longer true
                    self._status_bar.clearMessage()
                self._banner.show_message(f"{started.failure}: {message}", "error")
        release_freed_memory()

    def shutdown(self, timeout_s: float = 5.0) -> None:
        """Cancel every job (an export finishes its file), wait for them (idempotent)."""
        for job, started in list(self._started.items()):
            if not started.finish_on_close:
                job.cancel()
        for job in list(self._started):
            job.join(timeout_s)
        self._started.clear()
