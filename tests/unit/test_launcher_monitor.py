"""The launcher's own DDS node: a teardown that never ends is bounded; a lost reply is confirmed.

The hang itself (two Fast DDS threads of one participant deadlocked, eProsima/Fast-DDS#6502)
cannot be provoked on demand; here the node's destruction is held on an event instead, which
is what the deadlock looks like from the launcher: a destroy call that does not return.
"""

from __future__ import annotations

import threading
import time

import pytest
from fosusp_bringup import launcher_node
from fosusp_bringup.graph_error import GraphError


def _destroyed(ctx: object) -> bool:
    from rclpy._rclpy_pybind11 import InvalidHandle

    try:
        ctx.ok()  # type: ignore[attr-defined]
    except InvalidHandle:
        return True  # the context and its participant are gone
    return False


@pytest.fixture
def monitor(ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> launcher_node._Monitor:
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    return launcher_node._Monitor(int(ros_env["ROS_DOMAIN_ID"]))


def test_a_clean_teardown_destroys_the_participant(monitor: launcher_node._Monitor) -> None:
    assert monitor.close() is True
    assert _destroyed(monitor.ctx) and not launcher_node.teardown_hung()


def test_a_hung_teardown_returns_after_the_bound_and_is_kept(
    monitor: launcher_node._Monitor, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(launcher_node, "TEARDOWN_S", 0.5)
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
        assert launcher_node.teardown_hung() and monitor.ctx in launcher_node._HUNG and not _destroyed(monitor.ctx)
    finally:
        gate.set()  # the stand-in deadlock ends: the teardown thread finishes the real destroy
        end = time.monotonic() + 10.0
        while not _destroyed(monitor.ctx) and time.monotonic() < end:
            time.sleep(0.01)
        launcher_node._HUNG.clear()  # this participant is gone: the session need not end with os._exit
    assert _destroyed(monitor.ctx)


def test_a_call_whose_reply_never_comes_is_answered_by_confirm(
    monitor: launcher_node._Monitor, ros_env: dict[str, str]
) -> None:
    """A reply the server could not send (its writer had not matched the new client: 'client
    will not receive response') looks like this to the launcher: no answer ever."""
    import rclpy
    from lifecycle_msgs.srv import GetState
    from rclpy.executors import SingleThreadedExecutor

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(ros_env["ROS_DOMAIN_ID"]))
    server = rclpy.create_node("silent", context=ctx)
    release = threading.Event()

    def never(req: GetState.Request, resp: GetState.Response) -> GetState.Response:
        release.wait(30.0)
        return resp

    server.create_service(GetState, "/silent/get_state", never)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(server)
    stop = threading.Event()

    def serve() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spin = threading.Thread(target=serve, daemon=True)
    spin.start()
    asked: list[float] = []

    def confirm() -> object:
        asked.append(time.monotonic())
        if len(asked) < 2:
            return None  # not yet: asked again a second later
        resp = GetState.Response()
        resp.current_state.id = 3
        return resp

    try:
        t0 = time.monotonic()
        resp = monitor.call(GetState, "/silent/get_state", GetState.Request(), 20.0, confirm=confirm)
        assert int(resp.current_state.id) == 3 and len(asked) == 2
        assert launcher_node._CONFIRM_AFTER_S <= asked[0] - t0 < launcher_node._CONFIRM_AFTER_S + 1.0
        assert 0.9 < asked[1] - asked[0] < 2.0
        with pytest.raises(GraphError, match="did not answer within 1 s"):
            monitor.call(GetState, "/silent/get_state", GetState.Request(), 1.0)  # no confirm: the timeout
    finally:
        release.set()
        stop.set()
        spin.join(timeout=5.0)
        executor.shutdown(timeout_sec=2.0)
        server.destroy_node()
        rclpy.shutdown(context=ctx)
        assert monitor.close()
