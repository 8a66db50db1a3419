"""Background work for replay: reading a log, running the offline pipeline on it, exporting.

Runs in a Python thread so the window never freezes; results come back to the GUI thread through
Qt signals (queued across threads). Cancellation is cooperative: it is checked between chunks
and the result of a cancelled job is dropped. ``join()`` is always called on close.
"""

from __future__ import annotations

import threading
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from pyqtgraph.Qt import QtCore

from imuscope.core.session import backend
from imuscope.core.files.outputs import replace_when_complete
from imuscope.core.errors import ImuscopeError, LogFormatError
from imuscope.core.logs.results import Results
from imuscope.core.samples import SampleBlock

READ_CHUNK_SAMPLES = 50_000


@dataclass
class LoadedLog:
    path: Path
    header: dict
    block: SampleBlock
    results: Results
    engine: str
    zupt: bool
    profile: dict | None = None  # the calibration processing applied (from the log header)
    zupt_preset: str = (
        "hand"  # the stationary detector's preset (imuscope.core.motion.zupt.ZUPT_PRESETS)
    )
    zupt_advice: str | None = (
        None  # why the foot preset would suit this log better than the hand one (imuscope.core.motion.gait)
    )
    mounting: dict | None = (
        None  # what the auto detector took the log for and chose (imuscope.core.motion.auto_choice), or None
    )
    compare_results: dict = field(
        default_factory=dict
    )  # engine name (or @log:path, another log) → Results
    read_warnings: list = field(
        default_factory=list
    )  # what the reader and the unit checks found (imuscope.core.logs.checks)
    log_format: str | None = None  # the reader's format name ("csv-v1", "mapped-csv", …)
    column_map: dict | None = None  # the column map a CSV in no known format was read with

    def warnings(self) -> list[str]:
        """Everything the user should be told about this log as processed now: what reading it
        found (units, gravity removed, …) and a trajectory no hand-held or worn motion makes."""
        from imuscope.core.logs.checks import trajectory_warnings
        from imuscope.core.motion.distance import summarise_trajectory

        found = list(self.read_warnings)
        if len(self.results):
            trajectory = summarise_trajectory(
                self.results.time_s, self.results.pos_m, self.results.vel_mps
            )
            found += trajectory_warnings(trajectory.as_dict())
        return found


class _Signals(QtCore.QObject):
    # Each signal carries the job first, so the window connects bound methods (queued into the
    # GUI thread) and knows which job spoke.
    progress = QtCore.Signal(object, float, str)  # job, fraction in [0, 1] (−1: unknown), what
    finished = QtCore.Signal(object, object)  # job, result
    failed = QtCore.Signal(object, str)  # job, message


class Cancelled(Exception):
    pass


class Job:
    """One background job; connect to ``signals`` before :meth:`start`."""

    inputs: tuple = ()  # the files it read (the loaded log an export comes from): never written over

    def __init__(self, name: str):
        self.signals = _Signals()
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._main, name=f"imuscope-{name}", daemon=False)

    def start(self) -> "Job":
        self._thread.start()
        return self

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def running(self) -> bool:
        return self._thread.is_alive()

    def join(self, timeout_s: float | None = None) -> None:
        if self._thread.is_alive():
            self._thread.join(timeout_s)

    def check(self) -> None:
        if self._cancel.is_set():
            raise Cancelled()

    def _main(self) -> None:
        try:
            result = self.work()
        except Cancelled:
            return
        except LogFormatError as exc:
            self.signals.failed.emit(self, str(exc))
        except ImuscopeError as exc:
            self.signals.failed.emit(self, str(exc))
        except OSError as exc:
            self.signals.failed.emit(
                self, f"{getattr(exc, 'filename', '') or ''}: {exc.strerror or exc}".lstrip(": ")
            )
        except Exception as exc:  # a bug: say so plainly, keep the app alive
            traceback.print_exc()
            self.signals.failed.emit(self, f"unexpected error: {type(exc).__name__}: {exc}")
        else:
            if not self.cancelled:
                self.signals.finished.emit(self, result)

    def work(self):
        raise NotImplementedError


class LoadLogJob(Job):
    """Read ``path`` (any supported format) and process it with ``engine``.

    ``profile=None`` takes the calibration from the log's header
    (:func:`imuscope.core.session.backend.profile_from_header`)."""

    def __init__(
        self,
        path,
        engine: str,
        zupt: bool,
        profile=None,
        zupt_preset: str = "hand",
        column_map: dict | None = None,
        fallback: str | None = None,
    ):
        """``column_map``: the column map (JSON object) to read a CSV in no known format with;
        ``fallback``: the attitude engine's spec to run where the auto default finds the INS
        does not apply (the parameters set for it; None: its defaults)."""
        super().__init__("load-log")
        self.path = Path(path)
        self.engine = engine
        self.zupt = zupt
        self.profile = profile
        self.zupt_preset = zupt_preset
        self.column_map = column_map
        self.fallback = fallback

    def work(self) -> LoadedLog:
        self.signals.progress.emit(self, 0.0, f"reading {self.path.name}")
        reader = backend.open_log(self.path, self.column_map)
        header = dict(getattr(reader, "header", {}) or {})
        blocks, samples = [], 0
        total = _total_samples_hint(reader)
        for chunk in reader.iter_blocks(chunk_samples=READ_CHUNK_SAMPLES):
            self.check()
            blocks.append(chunk)
            samples += len(chunk)
            fraction = 0.5 * min(samples / total, 1.0) if total else -1.0
            self.signals.progress.emit(
                self, fraction, f"reading {self.path.name}: {samples:,} samples"
            )
        close = getattr(reader, "close", None)
        if close:
            close()
        block = SampleBlock.concat(blocks)
        if len(block) == 0:
            raise LogFormatError(self.path, "the log holds no samples")
        if not block.has_sensor("acc") and not block.has_sensor("gyro"):
            raise LogFormatError(
                self.path, "the log has neither accelerometer nor gyroscope readings"
            )
        if (getattr(reader, "header", None) or {}).get("acc_gravity_removed"):
            # as `imuscope process` does: a trajectory from it would be wrong, so none is made
            raise LogFormatError(
                self.path,
                "the accelerometer has gravity removed (a linear/user acceleration); attitude "
                "and dead reckoning need the reading with gravity (see File → Information…)",
            )
        self.check()
        profile = self.profile if self.profile is not None else backend.profile_from_header(header)
        self.signals.progress.emit(self, 0.5, f"processing {len(block):,} samples ({self.engine})")
        engine = backend.log_engine(self.engine, profile, self.zupt_preset)
        results = backend.process_whole_block(
            block,
            engine,
            self.zupt,
            profile,
            progress=lambda f: self.signals.progress.emit(self, 0.5 + 0.5 * f, "processing"),
            zupt_preset=self.zupt_preset,
        )
        results, ran = _with_fallback(self, block, engine, results, profile)
        self.check()
        advice = backend.foot_preset_advice(
            block, profile
        )  # shown while ZUPT is on and the detector "hand"
        return LoadedLog(
            self.path,
            header,
            block,
            results,
            ran,
            self.zupt,
            profile,
            self.zupt_preset,
            advice,
            read_warnings=list(getattr(reader, "warnings", []) or []),
            log_format=getattr(reader, "format", None),
            column_map=self.column_map,
            mounting=backend.mounting(engine),
        )


class ScoreLogsJob(Job):
    """Score the engines ``specs`` on each log of ``paths``, as Score the engines… does on one:
    read whole, its header's calibration applied, offline, with the window's ZUPT settings; the
    logs on every core (imuscope.core.batch, one process a log), cancellable between logs.
    The result: ([(path, scores)], [what went wrong with each log that could not be scored])."""

    def __init__(
        self,
        paths,
        specs: list[str],
        zupt: bool,
        zupt_preset: str,
        detectors=(None,),
        jobs: int | None = None,
    ):
        """``detectors``: stationary-detector specs to score each engine with (None: the one in use);
        ``jobs``: processes (None: every core)."""
        super().__init__("score-logs")
        self.paths = [Path(p) for p in paths]
        self.specs = list(specs)
        self.zupt = zupt
        self.zupt_preset = zupt_preset
        self.detectors = tuple(detectors)
        self.jobs = jobs

    def work(self):
        from imuscope.core.batch import default_jobs, run_batch

        def done(count: int, total: int) -> None:
            self.signals.progress.emit(self, count / total, f"scored {count} of {total} logs")

        self.signals.progress.emit(self, 0.0, f"scoring {len(self.paths)} logs")
        tasks = [
            (str(path), tuple(self.specs), self.zupt, self.zupt_preset, self.detectors)
            for path in self.paths
        ]
        per_log, problems = [], []
        for task in run_batch(
            backend.score_log_task,
            tasks,
            jobs=self.jobs or default_jobs(),
            on_done=done,
            cancel=self._cancel,
        ):
            scores, problem = task.value or (None, f"{task.item[0]}: {task.error}")
            if problem:
                problems.append(problem)
            else:
                per_log.append((Path(task.item[0]), scores))
        self.check()  # a cancelled batch ends without a result
        return per_log, problems


class ProcessJob(Job):
    """Reprocess an already loaded block (engine or ZUPT changed, or a comparison engine)."""

    def __init__(
        self,
        block: SampleBlock,
        engine: str,
        zupt: bool,
        profile=None,
        zupt_preset: str = "hand",
        fallback: str | None = None,
    ):
        """``fallback``: as :class:`LoadLogJob`'s."""
        super().__init__("process")
        self.block = block
        self.engine = engine
        self.zupt = zupt
        self.profile = profile
        self.zupt_preset = zupt_preset
        self.fallback = fallback
        self.mounting: dict | None = (
            None  # what the auto detector chose, once done (LoadedLog.mounting)
        )

    def work(self) -> Results:
        self.signals.progress.emit(
            self, -1.0, f"processing {len(self.block):,} samples ({self.engine})"
        )
        engine = backend.log_engine(self.engine, self.profile, self.zupt_preset)
        results = backend.process_whole_block(
            self.block,
            engine,
            self.zupt,
            self.profile,
            progress=lambda f: self.signals.progress.emit(self, f, "processing"),
            zupt_preset=self.zupt_preset,
        )
        results, self.engine = _with_fallback(self, self.block, engine, results, self.profile)
        self.check()
        self.mounting = backend.mounting(engine)
        return results


class ExportResultsJob(Job):
    """Write ``results`` as the results CSV that ``imuscope process`` writes (same columns,
    diagnostics and digits: imuscope.core.logs.results_csv) to ``path``; the result is the number of rows.

    The text goes to a temporary file beside ``path`` that replaces it only when complete, so a
    full disk or a cancel never leaves half a file in place of an earlier export."""

    def __init__(self, results: Results, path):
        super().__init__("export-results")
        self.results = results
        self.path = Path(path)

    def work(self) -> int:
        from imuscope.core.logs.results_csv import write_results_csv

        self.signals.progress.emit(self, -1.0, f"writing {self.path.name}")
        return _write_whole(
            self, self.path, lambda partial: write_results_csv(self.results, partial)
        )


class ExportLogJob(Job):
    """Write ``block`` as a CSV v1 log with ``header`` to ``path`` (a time range cut out of a
    loaded log, or the live buffer: it replays and calibrates like any recording); the result is
    the number of rows.
    Like :class:`ExportResultsJob`, the file appears only when complete. ``markers``: (shown,
    recorded) markers of the range (``imuscope.core.logs.markers``), whose notes and added markers go into the
    new log's markers file."""

    def __init__(self, block: SampleBlock, header: dict, path, markers=None):
        super().__init__("export-log")
        self.block = block
        self.header = header
        self.path = Path(path)
        self.markers = markers

    def work(self) -> int:
        from imuscope.core.logs import CsvV1Writer

        def write(partial: Path) -> int:
            with CsvV1Writer(partial, self.header) as writer:
                writer.write(self.block)
            return len(self.block)

        self.signals.progress.emit(self, -1.0, f"writing {self.path.name}")
        rows = _write_whole(self, self.path, write)
        if self.markers is not None:
            from imuscope.core.logs.markers import save_markers

            save_markers(self.path, *self.markers)
        return rows


class ReportJob(Job):
    """Write a loaded log's report (``imuscope.core.analysis.report``) to ``path``: its results as shown and every
    engine's scores, computed here; the result is the page's size in bytes. Like the other
    exports, the file appears only when complete."""

    def __init__(self, loaded: LoadedLog, processing: str, path, engines: list[str] | None = None):
        """``engines``: the specs to score (default: every engine on its defaults)."""
        super().__init__("report")
        self.loaded = loaded
        self.processing = processing
        self.path = Path(path)
        self.engines = engines

    def work(self) -> int:
        from imuscope.core.session.backend import zupt_profile
        from imuscope.core.errors import LogFormatError
        from imuscope.core.fusion import ENGINES
        from imuscope.core.logs import detect_format
        from imuscope.core.analysis.report import log_report
        from imuscope.core.analysis.scoring import score_engines

        loaded = self.loaded
        self.signals.progress.emit(self, -1.0, "scoring every engine for the report")
        scores = score_engines(
            loaded.block,
            self.engines or list(ENGINES),
            zupt_profile(loaded.profile, loaded.zupt_preset),
            offline=True,
            zupt=loaded.zupt,
        )
        self.check()
        log_format = loaded.log_format
        if log_format is None:
            try:
                log_format = detect_format(loaded.path)
            except (
                LogFormatError,
                OSError,
            ):  # the file went away since it was loaded: the page says so
                log_format = "unknown (the file is gone)"
        from imuscope.core.fusion import get_engine

        page = log_report(
            loaded.path,
            loaded.block,
            loaded.header,
            loaded.results,
            log_format,
            self.processing,
            scores,
            engine=get_engine(loaded.engine, offline=True),
            read_warnings=loaded.read_warnings,
            mounting=loaded.mounting,
        )

        def write(partial: Path) -> int:
            partial.write_text(page, encoding="utf-8")
            return len(page.encode())

        return _write_whole(self, self.path, write)


class AnalysisJob(Job):
    """``analyse(block)`` of a range in the background (its noise, its spectra); the result is
    what it returns. A stretch it refuses (ValueError: too few samples, a gap) fails with the
    reason, which the window shows."""

    def __init__(self, role: str, block: SampleBlock, analyse, what: str):
        super().__init__(role)
        self.block = block
        self.analyse = analyse
        self.what = what  # for the progress text: "Allan deviation", "spectrum"

    def work(self):
        self.signals.progress.emit(self, -1.0, f"{self.what} of {len(self.block):,} samples")
        try:
            return self.analyse(self.block)
        except ValueError as exc:
            raise ImuscopeError(str(exc)) from exc


def _with_fallback(
    job, block: SampleBlock, engine, results: Results, profile
) -> tuple[Results, str]:
    """(results, the spec that gave them). Where the auto default found the INS does not apply,
    its results are the attitude engine's on its defaults: with parameters set for that engine
    (``job.fallback``), the log is processed with them instead, as the engine box's "default"
    would have run it, and that spec is the one said."""
    choice = backend.mounting(engine)
    fallback = getattr(job, "fallback", None)
    if (
        not (choice and choice["mounting"].get("fallback") and fallback)
        or fallback.partition(":")[2] == ""
    ):
        return results, job.engine
    job.check()
    return backend.process_whole_block(
        block, fallback, job.zupt, profile, zupt_preset=job.zupt_preset
    ), fallback


def _write_whole(job: Job, path: Path, write):
    """``write(partial_path)`` into a temporary file beside ``path`` that replaces ``path`` only
    once complete and not cancelled (``imuscope.core.files.outputs``); errors name ``path``."""
    return replace_when_complete(path, write, before_replace=job.check, inputs=job.inputs)


def _total_samples_hint(reader) -> int | None:
    for name in ("total_samples", "n_samples", "sample_count"):
        value = getattr(reader, name, None)
        if isinstance(value, int) and value > 0:
            return value
    return None
