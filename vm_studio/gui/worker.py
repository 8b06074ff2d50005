"""Run model computations off the GUI thread (STYLE.md habit 8).

:class:`LatestJobRunner` is made for live plots: while one job runs, only the newest request waits; older
pending requests are dropped, so a burst of edits costs at most two computations and the plot always ends
on the result of the last edit. A job submitted with :meth:`LatestJobRunner.submit_cancellable` can also
stop early once it is superseded (it polls ``superseded()`` between its steps), so a burst costs little
more than the last computation.

Each runner has its own worker thread (a one-thread ``concurrent.futures`` pool): a runner runs one job
at a time anyway, and a long simulation of one plot never delays the quick curves of another. Not
``QThreadPool``: a ``QRunnable`` whose Python wrapper is collected while it runs (its editor closed
mid-simulation) takes its signals with it and can crash the interpreter. Here the worker thread only calls
a Python function and then emits a signal of the runner's own QObject (Qt queues it to the GUI thread); if
the runner is gone by then, the result is dropped, and its thread ends after that job.
"""

from __future__ import annotations

import contextlib
import time
import traceback
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from PySide6.QtCore import QCoreApplication, QEvent, QObject, Qt, Signal, Slot


class JobCancelledError(Exception):
    """Raised by a cancellable job that saw ``superseded()`` turn True; the runner emits nothing for it."""


class _RequestCount:
    """Number of requests made of one runner (a plain object: worker threads read it without Qt)."""

    __slots__ = ("value",)

    def __init__(self) -> None:
        self.value = 0


class _Relay(QObject):
    """Carries a job's outcome from the worker thread to the GUI thread (queued connection)."""

    done = Signal(int, object)
    failed = Signal(int, str)
    cancelled = Signal(int)


class LatestJobRunner(QObject):
    """Runs one job at a time off the GUI thread; keeps only the newest pending request.

    Signals
    -------
    finished(object)
        Result of the newest completed request (results of superseded requests are not emitted).
    failed(str)
        Error message (with traceback) of a failed request.
    busy(bool)
        True while a job runs or waits.
    """

    finished = Signal(object)
    failed = Signal(str)
    busy = Signal(bool)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._token = 0
        self._requests = _RequestCount()
        self._running: Future | None = None
        self._pending: tuple[Callable[..., Any], tuple, dict, bool] | None = None
        self._relay = _Relay(self)
        self._relay.done.connect(self._on_done)
        self._relay.failed.connect(self._on_failed)
        self._relay.cancelled.connect(self._on_cancelled)
        executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vm-studio-worker")
        self._executor = executor
        # the thread ends once its job (if any) is done; the GUI thread never waits for it
        self.destroyed.connect(lambda *_: executor.shutdown(wait=False))

    def submit(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        """Ask for ``fn(*args, **kwargs)`` to run off the GUI thread (replacing any pending request)."""
        self._queue(fn, args, kwargs, False)

    def submit_cancellable(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        """Like :meth:`submit`, for a job that can stop early: it is called as
        ``fn(*args, superseded=check, **kwargs)``, where ``check()`` turns True as soon as a newer request
        is made (or :meth:`cancel` is called); the job may then raise :class:`JobCancelledError`."""
        self._queue(fn, args, kwargs, True)

    def cancel(self) -> None:
        """Drop the pending request and ask a running cancellable job to stop; nothing more is emitted
        for either."""
        self._requests.value += 1
        self._pending = None
        self._token += 1

    def _queue(self, fn: Callable[..., Any], args: tuple, kwargs: dict, cancellable: bool) -> None:
        self._requests.value += 1
        self._pending = (fn, args, kwargs, cancellable)
        if self._running is None:
            self._start_pending()

    def is_busy(self) -> bool:
        return self._running is not None or self._pending is not None

    def wait(self, timeout_ms: int = 30000) -> bool:
        """Process events until every submitted job has run and its result was delivered (tests, shutdown).

        Returns False on timeout.
        """
        deadline = time.monotonic() + timeout_ms / 1000.0
        while self.is_busy():
            if time.monotonic() > deadline:
                return False
            QCoreApplication.processEvents()
            time.sleep(0.002)
        return True

    def _start_pending(self) -> None:
        if self._pending is None:
            self._running = None
            self.busy.emit(False)
            return
        fn, args, kwargs, cancellable = self._pending
        self._pending = None
        self._token += 1
        token, relay = self._token, self._relay
        requests, request = self._requests, self._requests.value
        if cancellable:
            kwargs = {**kwargs, "superseded": lambda: requests.value != request}

        def job() -> None:
            try:
                result = fn(*args, **kwargs)
            except JobCancelledError:
                _emit(relay.cancelled, token)
            except Exception as exc:  # reported to the GUI, never lost
                message = f"{exc}\n{traceback.format_exc()}"
                _emit(relay.failed, token, message)
            else:
                _emit(relay.done, token, result)

        self.busy.emit(True)
        self._running = self._executor.submit(job)

    @Slot(int, object)
    def _on_done(self, token: int, result: object) -> None:
        if self._pending is None and token == self._token:
            self.finished.emit(result)
        self._start_pending()

    @Slot(int, str)
    def _on_failed(self, token: int, message: str) -> None:
        if self._pending is None and token == self._token:
            self.failed.emit(message)
        self._start_pending()

    @Slot(int)
    def _on_cancelled(self, _token: int) -> None:
        self._start_pending()


_NEXT_PASS = QEvent.Type(QEvent.registerEventType())


class NextPassTimer(QObject):
    """A single-shot "timer" that fires at the start of the next pass of the event loop, ahead of the
    repaints that the current work asked for (a high-priority posted event).

    Every :meth:`start` before it fires collapses into one ``timeout``, so the changes of one turn of the
    event loop cost one request; the request reaches the worker before the window spends time
    repainting. Same interface as a single-shot ``QTimer``: ``start``, ``stop``, ``isActive``,
    ``timeout``.
    """

    timeout = Signal()

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._active = False
        self._posted = False

    def start(self) -> None:
        self._active = True
        if not self._posted:
            self._posted = True
            QCoreApplication.postEvent(self, QEvent(_NEXT_PASS), Qt.EventPriority.HighEventPriority.value)

    def stop(self) -> None:
        self._active = False

    def isActive(self) -> bool:
        return self._active

    def event(self, event: QEvent) -> bool:
        if event.type() == _NEXT_PASS:
            self._posted = False
            if self._active:
                self._active = False
                self.timeout.emit()
            return True
        return super().event(event)


def _emit(signal: Any, *args: Any) -> None:
    """Emit from a worker thread; a runner deleted meanwhile (its window closed) just drops the result."""
    with contextlib.suppress(RuntimeError):
        signal.emit(*args)
