"""The launcher's own DDS participant: a teardown that never ends is bounded, reported and kept.

The hang itself (two Fast DDS threads of one participant deadlocked, eProsima/Fast-DDS#6502)
cannot be provoked on demand; here the node's destruction is held on an event instead, which
is what the deadlock looks like from the launcher: a destroy call that does not return.
"""

from __future__ import annotations

import threading
import time

import pytest
from fosusp_bringup import graph


def _destroyed(ctx: object) -> bool:
    from rclpy._rclpy_pybind11 import InvalidHandle

    try:
        ctx.ok()  # type: ignore[attr-defined]
    except InvalidHandle:
        return True  # the context and its participant are gone
    return False


@pytest.fixture
def monitor(ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> graph._Monitor:
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    return graph._Monitor(int(ros_env["ROS_DOMAIN_ID"]))


def test_a_clean_teardown_destroys_the_participant(monitor: graph._Monitor) -> None:
    assert monitor.close() is True
    assert _destroyed(monitor.ctx) and not graph.teardown_hung()


def test_a_hung_teardown_returns_after_the_bound_and_is_kept(
    monitor: graph._Monitor, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(graph, "TEARDOWN_S", 0.5)
    gate = threading.Event()
    real_destroy = monitor.node.destroy_node

    def stuck() -> None:
        gate.wait(30.0)
        real_destroy()

    monitor.node.destroy_node = stuck  # type: ignore[method-assign]
    t0 = time.monotonic()
    try:
        assert monitor.close() is False
        assert time.monotonic() - t0 < 0.5 + 2.0 + 1.0  # the spin thread's join, then the bound
        assert graph.teardown_hung() and monitor.ctx in graph._HUNG and not _destroyed(monitor.ctx)
    finally:
        gate.set()  # the stand-in deadlock ends: the teardown thread finishes the real destroy
        end = time.monotonic() + 10.0
        while not _destroyed(monitor.ctx) and time.monotonic() < end:
            time.sleep(0.01)
        graph._HUNG.clear()  # this participant is gone: the session need not end with os._exit
    assert _destroyed(monitor.ctx)
