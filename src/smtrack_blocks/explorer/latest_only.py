"""Runs that coalesce: while one is in flight, only the latest request is
kept for the next, so dragging a slider never queues stale runs."""

from __future__ import annotations

import threading
from typing import Callable

__all__ = ["LatestOnly"]


class LatestOnly:
    """Run ``work(request)`` on a worker thread, latest request first.

    Parameters
    ----------
    work : callable
        ``work(request)``; what it raises is given to ``failed``.
    failed : callable
        ``failed(request, error)``, called on the worker thread.

    Attributes
    ----------
    ran : list
        The requests run, in order (the stale ones never appear).
    """

    def __init__(self, work: Callable, failed: Callable):
        self._work = work
        self._failed = failed
        self._lock = threading.Lock()
        self._idle = threading.Event()
        self._idle.set()
        self._pending = None
        self._has_pending = False
        self.ran: list = []

    def request(self, request) -> None:
        """Run ``request`` next (replacing one that has not started)."""
        with self._lock:
            self._pending, self._has_pending = request, True
            if not self._idle.is_set():
                return              # the worker takes it when it is free
            self._idle.clear()
        threading.Thread(target=self._drain, daemon=True,
                         name="smtrack-explorer").start()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until no run is in flight or pending; True if so."""
        return self._idle.wait(timeout)

    @property
    def busy(self) -> bool:
        return not self._idle.is_set()

    def _drain(self) -> None:
        while True:
            with self._lock:
                if not self._has_pending:
                    self._idle.set()
                    return
                request, self._pending = self._pending, None
                self._has_pending = False
            self.ran.append(request)
            try:
                self._work(request)
            except Exception as err:        # shown, not lost in a thread
                self._failed(request, err)
