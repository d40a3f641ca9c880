"""Background jobs: a function run on the global QThreadPool, its result back on the GUI thread.

`start_job(fn, on_done, on_error)` runs `fn()` in a worker thread and calls
`on_done(result)` or `on_error(exception)` on the GUI thread (queued signal).

A cancellable job (`cancellable=True`) is called as `fn(control)` with a
`JobControl`: its `progress(stage, fraction)` tells the GUI thread how far the
work is (`on_progress(stage, fraction)`, at most every 40 ms and at every new
stage), and both it and `check()` stop the work once `Job.cancel()` was
called: they raise a private exception that unwinds `fn` and that the job
swallows (`Job.stopped_early` is then True, and `on_stopped()` is called).
Python code cannot be interrupted from outside, so the work stops at its
next check: pass `control.reporter(stage)` as a reader's or Skel2Laban's
`progress=` callback, and call `check()` between steps. A job that is not
cancellable runs to its end when cancelled; its result is dropped.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable

from PySide6.QtCore import QObject, QRunnable, QThreadPool, Signal, Slot

PROGRESS_INTERVAL = 0.04  # seconds between two progress reports of one stage


class _Cancelled(BaseException):
    """Raised inside a cancelled job's function by `JobControl`; the job swallows it.

    A BaseException, so that an `except Exception` on the way does not stop it."""


class _Signals(QObject):
    done = Signal(object)
    failed = Signal(object)
    stopped = Signal()
    progress = Signal(str, float)


class JobControl:
    """What a job's function uses to report progress and to stop when cancelled.

    Thread-safe: the function calls it in the worker, `cancel()` comes from the
    GUI thread."""

    def __init__(self, signals: _Signals | None = None) -> None:
        self._cancel = threading.Event()
        self._signals = signals
        self._stage: str | None = None
        self._last = 0.0

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def cancel(self) -> None:
        self._cancel.set()

    def check(self) -> None:
        """Stop the work here (unwind the job's function) if the job was cancelled."""
        if self._cancel.is_set():
            raise _Cancelled

    def progress(self, stage: str, fraction: float = -1.0) -> None:
        """`check()`, then tell the GUI thread: `stage` (what is being done) and
        `fraction` (0–1 of that stage; negative: unknown)."""
        self.check()
        now = time.perf_counter()
        if self._signals is None:
            return
        if stage != self._stage or now - self._last >= PROGRESS_INTERVAL or fraction >= 1.0:
            self._stage, self._last = stage, now
            self._signals.progress.emit(stage, float(fraction))

    def reporter(self, stage: str) -> Callable[..., None]:
        """A `progress` callback for readers and engine functions: called as
        `(done, total)` or `(fraction)`, it reports `stage` and checks."""

        def report(done: float, total: float = 1.0) -> None:
            self.progress(stage, done / total if total else -1.0)

        return report


class Job(QRunnable):
    """One call of `fn` off the GUI thread."""

    def __init__(self, fn: Callable[..., object], cancellable: bool = False) -> None:
        super().__init__()
        self.setAutoDelete(False)
        self.fn = fn
        self.signals = _Signals()
        self.control = JobControl(self.signals)
        self.cancellable = cancellable
        self.finished = False  # its result (or error, or stop) reached the GUI thread
        self.stopped_early = False  # a cancellable job whose function was unwound

    @property
    def cancelled(self) -> bool:
        return self.control.cancelled

    def cancel(self) -> None:
        """Drop the result; a cancellable job's function also stops at its next check."""
        self.control.cancel()

    def run(self) -> None:
        # the function goes once called: whatever its closure holds (a document's
        # snapshot, a solved session) must not live as long as this QRunnable
        fn, self.fn = self.fn, None
        try:
            result = fn(self.control) if self.cancellable else fn()
        except _Cancelled:
            self.stopped_early = True
            self.signals.stopped.emit()
        except Exception as e:  # handed to the GUI thread, which reports it
            e.__traceback_text__ = traceback.format_exc()
            self.signals.failed.emit(e)
        else:
            self.signals.done.emit(result)


class _Relay(QObject):
    """Lives on the GUI thread: the worker's signals reach it queued."""

    def __init__(self, job: Job, on_done, on_error, on_progress, on_stopped) -> None:
        super().__init__()
        self.job, self.on_done, self.on_error = job, on_done, on_error
        self.on_progress, self.on_stopped = on_progress, on_stopped

    @Slot(object)
    def done(self, result: object) -> None:
        self._finish()
        if not self.job.cancelled:
            self.on_done(result)

    @Slot(object)
    def failed(self, error: object) -> None:
        self._finish()
        if not self.job.cancelled:
            self.on_error(error)

    @Slot()
    def stopped(self) -> None:
        self._finish()
        if self.on_stopped is not None:
            self.on_stopped()

    @Slot(str, float)
    def progress(self, stage: str, fraction: float) -> None:
        if self.on_progress is not None and not self.job.cancelled and not self.job.finished:
            self.on_progress(stage, fraction)

    def _finish(self) -> None:
        self.job.finished = True
        _running.pop(self.job, None)


_running: dict[Job, _Relay] = {}


def start_job(
    fn: Callable[..., object],
    on_done: Callable[[object], None],
    on_error: Callable[[BaseException], None],
    *,
    cancellable: bool = False,
    on_progress: Callable[[str, float], None] | None = None,
    on_stopped: Callable[[], None] | None = None,
) -> Job:
    """Run `fn()` (or `fn(control)` when `cancellable`) on the thread pool; the
    callbacks run on the GUI thread, `on_done` and `on_error` only if the job
    was not cancelled, `on_stopped` when a cancelled job's function stopped.

    Call from the GUI thread."""
    job = Job(fn, cancellable)
    relay = _Relay(job, on_done, on_error, on_progress, on_stopped)
    job.signals.done.connect(relay.done)
    job.signals.failed.connect(relay.failed)
    job.signals.stopped.connect(relay.stopped)
    job.signals.progress.connect(relay.progress)
    _running[job] = relay
    QThreadPool.globalInstance().start(job)
    return job
