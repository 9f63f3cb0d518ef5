"""Ctrl-C as the stop button: the first SIGINT asks once for a smooth stop, a second interrupts."""

from __future__ import annotations

import os
import signal
import threading

import pytest
from fosusp_bringup.operator_stop import REASON, OperatorStop


class _Bench:
    def __init__(self) -> None:
        self.stops: list[str] = []

    def stop(self, reason: str = "") -> bool:
        self.stops.append(reason)
        return True


def test_first_sigint_asks_once_second_interrupts_and_the_handler_is_restored() -> None:
    before = signal.getsignal(signal.SIGINT)
    said: list[str] = []
    bench = _Bench()
    with OperatorStop(announce=said.append) as operator:
        operator.forward(bench)
        assert not operator.requested and bench.stops == []  # nothing asked yet
        os.kill(os.getpid(), signal.SIGINT)
        assert operator.requested and len(said) == 1 and "Ctrl-C again" in said[0]
        operator.forward(bench)
        operator.forward(bench)
        assert bench.stops == [REASON]  # asked once, however often the progress comes
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert signal.getsignal(signal.SIGINT) is before


def test_outside_the_main_thread_sigint_is_left_alone() -> None:
    before = signal.getsignal(signal.SIGINT)
    seen: list[object] = []

    def body() -> None:
        with OperatorStop(announce=print):
            seen.append(signal.getsignal(signal.SIGINT))

    t = threading.Thread(target=body)
    t.start()
    t.join()
    assert seen == [before]
