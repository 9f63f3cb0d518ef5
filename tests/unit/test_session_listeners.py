"""The session's listeners, each on a thread of its own (fosusp_bringup.session_listeners)."""

from __future__ import annotations

import logging
import threading
import time

import pytest
from fosusp_bringup.session_listeners import Listener, on_listener_thread
from fosusp_bringup.status_stream import RunProgress
from fosusp_core.contract import RunState


def _progress(t: float, state: RunState = RunState.RUNNING, run_id: str = "r") -> RunProgress:
    return RunProgress(run_id, state, t, 10.0)


def test_a_slow_listener_delays_only_itself_and_each_gets_its_calls_in_order() -> None:
    slow_got: list[int] = []
    fast_got: list[tuple[int, float]] = []
    done = threading.Event()

    def slow(v: object) -> None:
        time.sleep(0.5)
        slow_got.append(int(v))  # type: ignore[call-overload]

    def fast(v: object) -> None:
        fast_got.append((int(v), time.monotonic()))  # type: ignore[call-overload]
        if v == 4:
            done.set()

    a, b = Listener(slow), Listener(fast)
    a.start(1)
    b.start(2)
    t0 = time.monotonic()
    for k in range(5):
        a.hand(k)
        b.hand(k)
    assert done.wait(2.0)
    assert [k for k, _ in fast_got] == [0, 1, 2, 3, 4] and fast_got[-1][1] - t0 < 0.4
    a.close()  # takes what it was given first
    b.close()
    assert slow_got == [0, 1, 2, 3, 4]


def test_a_slow_progress_listener_gets_the_newest_of_each_state_not_a_backlog() -> None:
    got: list[RunProgress] = []
    release = threading.Event()

    def blocked(p: RunProgress) -> None:
        release.wait(2.0)
        got.append(p)

    x = Listener(blocked, period=0.1)
    x.start(1)
    x.hand(_progress(0.0))
    time.sleep(0.1)  # the first is being taken: the rest wait in the mailbox
    for t in (0.1, 0.2, 0.3):
        x.hand(_progress(t))
    x.hand(_progress(0.4, RunState.FINISHED))
    x.hand(_progress(0.5, RunState.FINISHED))
    release.set()
    x.close()
    assert [(p.bench_time, p.state) for p in got] == [
        (0.0, RunState.RUNNING),
        (0.3, RunState.RUNNING),
        (0.5, RunState.FINISHED),
    ]


def test_a_listener_that_raises_is_logged_and_called_no_more(caplog: pytest.LogCaptureFixture) -> None:
    calls: list[object] = []
    where: list[bool] = []

    def broken(v: object) -> None:
        calls.append(v)
        where.append(on_listener_thread())
        raise ValueError("live view bug")

    x = Listener(broken)
    with caplog.at_level(logging.ERROR, logger="fosusp_bringup.session"):
        x.start(7)
        x.hand(1)
        x.hand(2)
        x.close()
    assert calls == [1] and not x.active and where == [True] and not on_listener_thread()
    assert "live view bug" in caplog.text and "unsubscribed" in caplog.text
    x.hand(3)  # a closed listener takes nothing
    assert calls == [1]
