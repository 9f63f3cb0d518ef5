"""The bench session's listeners, each on a thread of its own.

A listener of :meth:`fosusp_bringup.session.BenchSession.subscribe` (or ``subscribe_progress``)
is called on its own thread, with its own mailbox, never on the ROS spin thread: one that is
slow (a live view drawing, a client writing a file) delays only itself, not another listener
that would e-stop the bench, and never a service answer of the session. A listener's calls come
one at a time and in order. A progress listener's mailbox keeps the latest progress of each
state of a run: a slow one is given the newest, not a backlog; every state still comes.

A listener that raises is logged and called no more; one may call ``estop()``, ``stop()`` or
``close()`` of the session (not ``run()``: :func:`on_listener_thread` lets the session refuse it).
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from fosusp_bringup.status_stream import ProgressTick, RunProgress

__all__ = ["Listener", "on_listener_thread"]

_LOG = logging.getLogger("fosusp_bringup.session")
_LOCAL = threading.local()
_JOIN_S = 5.0
"""Longest wait for a listener's thread to end at the session's close [s]."""


def on_listener_thread() -> bool:
    """Whether the calling thread is a session listener's."""
    return bool(getattr(_LOCAL, "listener", False))


@dataclass(eq=False)
class Listener:
    """A subscriber of the status stream: its callable, what it wants, and its thread.

    Attributes
    ----------
    call : callable
        Called with each :class:`~fosusp_bringup.status_stream.SessionStatus` (a status
        listener) or :class:`~fosusp_bringup.status_stream.RunProgress` (a progress listener).
    changes_only : bool
        A status listener's choice: only the changes, or every status message.
    period : float or None
        A progress listener's shortest time between two progresses of one state [s]; None: a
        status listener.
    tick : ProgressTick
        When it was last given a progress (kept by the session's fan-out).
    """

    call: Callable[[Any], None]
    changes_only: bool = True
    period: float | None = None
    tick: ProgressTick = field(default_factory=ProgressTick)
    active: bool = True
    _box: deque[object] = field(default_factory=deque, repr=False)
    _ready: threading.Condition = field(default_factory=threading.Condition, repr=False)
    _thread: threading.Thread | None = field(default=None, repr=False)
    _closed: bool = field(default=False, repr=False)

    def start(self, number: int) -> None:
        """Start its thread (``fosusp-session-listener-<number>``)."""
        self._thread = threading.Thread(target=self._serve, name=f"fosusp-session-listener-{number}", daemon=True)
        self._thread.start()

    def hand(self, value: object) -> None:
        """Give it ``value`` (without waiting for it); a progress of the same run and state as
        one not yet taken replaces that one."""
        with self._ready:
            if self._closed or not self.active:
                return
            if self._box and _same_state(self._box[-1], value):
                self._box[-1] = value
            else:
                self._box.append(value)
            self._ready.notify()

    def close(self, *, wait: bool = True) -> None:
        """End its thread once it has taken what it was given; ``wait``: for it (not from it)."""
        with self._ready:
            self._closed = True
            self._ready.notify()
        t = self._thread
        if wait and t is not None and t is not threading.current_thread():
            t.join(timeout=_JOIN_S)

    def _serve(self) -> None:
        _LOCAL.listener = True
        while True:
            with self._ready:
                while not self._box and not self._closed:
                    self._ready.wait()
                if not self._box:
                    return
                value = self._box.popleft()
            self._call(value)

    def _call(self, value: object) -> None:
        if not self.active:
            return
        try:
            self.call(value)
        except Exception:
            self.active = False
            _LOG.exception("session listener %r raised on %s; it is unsubscribed", self.call, value)


def _same_state(pending: object, value: object) -> bool:
    return (
        isinstance(pending, RunProgress)
        and isinstance(value, RunProgress)
        and (pending.run_id, pending.state) == (value.run_id, value.state)
    )
