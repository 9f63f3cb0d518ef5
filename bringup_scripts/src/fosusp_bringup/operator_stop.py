"""Ctrl-C as the bench's stop button: the first asks for a smooth stop, a second one interrupts.

A series of runs (a campaign, and any client that plays runs one after another) should not end
the run in progress with a jolt, nor throw away what it recorded, when the operator presses
Ctrl-C. So the first SIGINT only raises a flag. The run loop turns it into
:meth:`~fosusp_bringup.session.BenchSession.stop` (the run ramps to rest, limits kept, and ends
with cause ``STOP_REQUEST``) and ends the series after that run. A second SIGINT raises
:class:`KeyboardInterrupt` as usual; the session's exit still brings the rig to rest.

Node processes run in their own sessions (:mod:`fosusp_bringup.processes`), so the terminal's
SIGINT reaches only this process.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType, TracebackType
from typing import Any, Protocol

__all__ = ["OperatorStop", "REASON"]

REASON = "Ctrl-C by the operator"
"""The stop reason the bench records for an operator's Ctrl-C."""


class _Stoppable(Protocol):
    def stop(self, reason: str = ...) -> bool: ...


class OperatorStop:
    """SIGINT handling for a series of runs, as a context manager.

    Parameters
    ----------
    announce : callable
        Called with one line for the operator when the first Ctrl-C arrives (e.g. ``tqdm.write``).

    Examples
    --------
    >>> with OperatorStop(announce=print) as operator:
    ...     operator.requested
    False
    """

    def __init__(self, *, announce: Callable[[str], None]) -> None:
        self._announce = announce
        self._previous: Any = None
        self._installed = False
        self._forwarded = False
        self.requested = False
        """True once the operator pressed Ctrl-C: start no further run."""

    def __enter__(self) -> OperatorStop:
        # Signal handlers can only be set from the main thread; elsewhere Ctrl-C keeps its default.
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._on_sigint)
            self._installed = True
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False

    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        self._announce(
            "Ctrl-C: the run in progress ramps to rest and no further run starts (Ctrl-C again to interrupt now)"
        )

    def forward(self, bench: _Stoppable) -> None:
        """Ask ``bench`` once to stop its run if the operator asked; call it from the run's progress."""
        if self.requested and not self._forwarded:
            self._forwarded = True
            bench.stop(REASON)
