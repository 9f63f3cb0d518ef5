"""The launcher's own ROS node: what the graph reports, and the service calls into it.

:class:`_Monitor` is one rclpy node (``fosusp_launcher``) in a private context, spun in a
daemon thread. It keeps the latest rig, DAQ and run status, every node's /diagnostics and the
run summaries, and makes service calls (lifecycle transitions, run control) that survive a
lost reply. Its teardown is bounded (:data:`TEARDOWN_S`): a participant that hangs there is
left to the process exit, which then must be ``os._exit`` (:func:`teardown_hung`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Any

from fosusp_core.contract import (
    DAQ_STATUS_TOPIC,
    DIAGNOSTICS_TOPIC,
    FINAL_STATES,
    RIG_STATUS_TOPIC,
    RUN_STATUS_TOPIC,
    SUMMARY_TOPIC,
)

from fosusp_bringup.graph_error import GraphError, GraphFailure

__all__ = ["TEARDOWN_S", "teardown_hung"]

_LOG = logging.getLogger(__name__)
_SETTLE_S = 0.3  # after discovery, for the writers' side of matching to catch up
_MATCH_POLL_S = 0.02  # how often an unmatched client is looked at
_CONFIRM_AFTER_S = 3.0  # without an answer, ask whether the call took effect (a lost reply)
TEARDOWN_S = 10.0
"""Longest the launcher waits for its own DDS participant to be destroyed [s]."""
_HUNG: list[Any] = []  # contexts whose teardown hung: never destroyed, kept out of the collector


def teardown_hung() -> bool:
    """True once a launcher participant's teardown hung in this process (see :meth:`_Monitor.close`).

    Such a participant's threads are deadlocked, and destroying it again at interpreter exit
    (Fast DDS's participant factory does) would hang the exit too: the process must end with
    ``os._exit`` (the CLI and the test session do).
    """
    return bool(_HUNG)


class _Monitor:
    """The launcher's own rclpy node in a private context, spun in a daemon thread."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from bench_nodes.qos import DIAGNOSTICS, STATUS, SUMMARY
        from diagnostic_msgs.msg import DiagnosticArray
        from fosusp_interfaces.msg import RigStatus, RunSummary
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("fosusp_launcher", context=self.ctx)
        self._clients: dict[tuple[str, Any], Any] = {}
        self._matched: dict[tuple[str, Any], float] = {}  # client -> when it was first seen matched
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        status_qos, diag_qos = STATUS, DIAGNOSTICS
        self.lock = threading.Lock()
        self.rig_status: Any = None
        self.daq_status: Any = None
        self.run_status: Any = None
        self.final: dict[str, Any] = {}  # run id -> final actuator status
        self.diagnostics: dict[str, dict[str, str]] = {}
        self.summaries: dict[str, dict[str, dict[str, Any]]] = {}  # run id -> node -> its summary
        self.listeners: list[Callable[[str, Any], None]] = []
        """Called with (source, RigStatus) on every status message: ``rig``, ``daq`` or ``run``."""
        self.changed = threading.Condition(self.lock)
        self.node.create_subscription(RigStatus, RIG_STATUS_TOPIC, self._on_rig, status_qos)
        self.node.create_subscription(RigStatus, DAQ_STATUS_TOPIC, self._on_daq, status_qos)
        self.node.create_subscription(RigStatus, RUN_STATUS_TOPIC, self._on_run, status_qos)
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diag, diag_qos)
        self.node.create_subscription(RunSummary, SUMMARY_TOPIC, self._on_summary, SUMMARY)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, name="fosusp-launcher-spin", daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # the context was shut down under us: stop quietly
                if self._stop.is_set():
                    return
                raise

    def _on_rig(self, msg: Any) -> None:
        with self.changed:
            self.rig_status = msg
            self.changed.notify_all()
        self._tell("rig", msg)

    def _on_daq(self, msg: Any) -> None:
        with self.changed:
            self.daq_status = msg
            self.changed.notify_all()
        self._tell("daq", msg)

    def _on_run(self, msg: Any) -> None:
        with self.changed:
            self.run_status = msg
            if msg.state in FINAL_STATES and msg.run_id:
                self.final[msg.run_id] = msg
            self.changed.notify_all()
        self._tell("run", msg)

    def _tell(self, source: str, msg: Any) -> None:
        # On the spin thread: an exception here would end it, and with it every service answer.
        for listener in list(self.listeners):
            try:
                listener(source, msg)
            except Exception:
                _LOG.exception("status listener %r raised on a %s status", listener, source)

    def _on_summary(self, msg: Any) -> None:
        import json

        with self.changed:
            self.summaries.setdefault(str(msg.run_id), {})[str(msg.node)] = json.loads(msg.summary_json)
            self.changed.notify_all()

    def _on_diag(self, msg: Any) -> None:
        with self.lock:
            for st in msg.status:
                self.diagnostics[st.name.lstrip("/")] = {kv.key: kv.value for kv in st.values} | {
                    "_level": str(int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else st.level),
                    "_message": st.message,
                }

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        with self.changed:
            while not predicate():
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self.changed.wait(min(left, 0.1))
        return True

    def call(
        self,
        srv_type: Any,
        name: str,
        request: Any,
        timeout: float,
        check: Callable[[], None] | None = None,
        confirm: Callable[[], Any] | None = None,
    ) -> Any:
        """Call a service; ``check`` runs every 0.1 s while waiting and may raise (a dead node).

        One client per service, kept for the launcher's life. ``wait_for_service`` only says that
        this side has matched; the server's reply writer matches this client's reader a little
        later, and a reply sent before that is lost (seen: "failed to send response (timeout):
        client will not receive response" in the rig's log, and a bring-up waiting 56 s for its
        configure). So a client is not used before ``_SETTLE_S`` has passed since it was first
        seen matched (:meth:`wait_matched`: the bring-up waits for each node that way, and makes
        the e-stop's and the run controls' clients then, so they never wait). The settling
        time is not a bound on a loaded machine (a recorder's configure reply was lost that way
        once more): ``confirm``, when given, is asked every second after ``_CONFIRM_AFTER_S``
        without an answer and may return the answer the lost reply would have carried.
        """
        end = time.monotonic() + timeout
        client = self.prepare(srv_type, name)
        while not self.wait_matched(srv_type, name, 0.1):
            if check is not None:
                check()
            if time.monotonic() > end:
                raise GraphError(f"service {name} is not available after {timeout:g} s", failure=GraphFailure.SERVICE)
        time.sleep(max(0.0, self._matched[(name, srv_type)] + _SETTLE_S - time.monotonic()))
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        next_confirm = time.monotonic() + _CONFIRM_AFTER_S
        while not done.wait(0.1):
            if check is not None:
                check()
            if confirm is not None and time.monotonic() > next_confirm:
                confirmed = confirm()
                if confirmed is not None:
                    return confirmed
                next_confirm = time.monotonic() + 1.0
            if time.monotonic() > end:
                raise GraphError(f"service {name} did not answer within {timeout:g} s", failure=GraphFailure.SERVICE)
        return future.result()

    def prepare(self, srv_type: Any, name: str) -> Any:
        """The client of service ``name`` (made now if it does not exist)."""
        key = (name, srv_type)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(srv_type, name)
        return self._clients[key]

    def wait_matched(self, srv_type: Any, name: str, timeout: float) -> bool:
        """Wait up to ``timeout`` [s] for the client of ``name`` to match its server; True once it has.

        The first time it has is kept: :meth:`call` lets the server's side of the match settle from then.
        """
        key = (name, srv_type)
        if key in self._matched:
            return True
        client = self.prepare(srv_type, name)
        end = time.monotonic() + timeout
        # Polled here, not by ``wait_for_service``, which sleeps in steps of 0.25 s.
        while not client.service_is_ready():
            if time.monotonic() >= end or not self.ctx.ok():
                return False
            time.sleep(_MATCH_POLL_S)
        self._matched[key] = time.monotonic()
        return True

    def change_state(self, node: str, transition: int, timeout: float, check: Callable[[], None] | None = None) -> bool:
        """Ask ``node`` for a lifecycle ``transition``; True when it reports success.

        A lost reply is caught by asking the node's state: a node already in the transition's
        goal state has made it.
        """
        from lifecycle_msgs.msg import State, Transition
        from lifecycle_msgs.srv import ChangeState, GetState

        goal = {
            Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
            Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
            Transition.TRANSITION_DEACTIVATE: State.PRIMARY_STATE_INACTIVE,
            Transition.TRANSITION_CLEANUP: State.PRIMARY_STATE_UNCONFIGURED,
        }.get(transition)

        def confirm() -> Any:
            try:
                state = self.call(GetState, f"/{node}/get_state", GetState.Request(), 1.0, check)
            except GraphError as err:
                if err.failure is not GraphFailure.SERVICE:
                    raise  # the node is gone (``check``): no answer will come
                return None
            if goal is not None and int(state.current_state.id) == goal:
                return ChangeState.Response(success=True)
            return None

        req = ChangeState.Request()
        req.transition.id = transition
        return bool(self.call(ChangeState, f"/{node}/change_state", req, timeout, check, confirm).success)

    def close(self) -> bool:
        """Destroy the node and the context; False if that did not end within :data:`TEARDOWN_S`.

        Fast DDS can deadlock two of a participant's own threads when a remote writer goes away
        while the participant announces itself (its PDP lock against its event thread; seen once
        here as a shutdown that never returned, the pattern of eProsima/Fast-DDS#6502). The
        teardown then never ends: it runs in a daemon thread, and a hung one is reported and
        left (the participant's shared memory stays until the process exits).
        """
        import rclpy

        self._stop.set()
        self.thread.join(timeout=2.0)
        done = threading.Event()

        def teardown() -> None:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
            if self.ctx.ok():
                rclpy.shutdown(context=self.ctx)
            # Finalise the context now, not when a garbage collection gets to it: that deletes
            # the participant and with it the launcher's shared-memory segments.
            self.ctx.destroy()
            done.set()

        threading.Thread(target=teardown, name="fosusp-launcher-teardown", daemon=True).start()
        if done.wait(TEARDOWN_S):
            return True
        _HUNG.append(self.ctx)
        return False
