"""What every bench node process shares: start-up, the executor, clean shutdown, run files.

A node module's ``main()`` calls :func:`run_node` with a factory. It initialises rclpy without
its signal handlers (the node decides how to stop: SIGINT and SIGTERM set a flag, the spin loop
sees it within 50 ms, the node deactivates and cleans up through its lifecycle, and
``rclpy.shutdown`` removes the process's Fast DDS shared-memory segments). A node also stops
when its parent (the launcher) has gone, so a killed launcher leaves no orphans. A bad
parameter ends the process with exit code 2 and one line naming it.
:data:`~fosusp_core.contract.STACKS_SIGNAL` writes where each of the process's threads is into
its log (``faulthandler``, from C, so also while the main thread is stuck in rclpy or Fast DDS):
the launcher asks for it before it kills a node that did not stop.

Lifecycle failures (:meth:`BenchNode._transition`): a transition whose hook raises fails with one
log line, :func:`error_line` of the exception (``[kind] message``: the ``kind`` of a backend error
such as ``driver-missing``, else the exception's class name), the same text as the node's
/diagnostics message at level ERROR, and no traceback; the node stays in the state it was in
(configure -> unconfigured, activate -> inactive). A fault while active (an NI-DAQmx error the
producer thread latched, an AO write refused) goes through :meth:`BenchNode.fail_active`: one
line, then the node deactivates (to rest) and the deactivation ends in the lifecycle's error
processing, whose :meth:`BenchNode.on_error` releases the device (cleanup) and leaves the node
unconfigured with the fault still on /diagnostics until the next configure.

Executors (parameter ``executor``): ``events`` (``rclpy.experimental.EventsExecutor``, C++
event queue, the default: measured on this machine about half the per-message CPU of the
SingleThreadedExecutor and a third of its loop latency) or ``single_threaded``.
"""

from __future__ import annotations

import faulthandler
import gc
import json
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from fosusp_core.atomic_files import atomic_open
from fosusp_core.contract import (
    CIRCUIT_STATUS_TOPIC,
    EXECUTOR,
    FINAL_STATES,
    NODE_PARAMS,
    PORT_TOPIC,
    STACKS_SIGNAL,
    SUMMARY_TOPIC,
)
from fosusp_interfaces.msg import RunSummary
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.signals import SignalHandlerOptions

from bench_nodes.dds_profile import use_bench_profile
from bench_nodes.diagnostics import DiagnosticsPublisher, HealthCounters
from bench_nodes.params import BadParameter, Declarer
from bench_nodes.polled import destroy_owned
from bench_nodes.qos import SUMMARY

if TYPE_CHECKING:
    from rclpy.executors import Executor

__all__ = [
    "CIRCUIT_STATUS_TOPIC",
    "PORT_TOPIC",
    "EXECUTORS",
    "FINAL_STATES",
    "error_line",
    "FLUSH_WAIT_S",
    "BenchNode",
    "make_executor",
    "run_node",
    "write_json",
    "load_suspension",
]

EXECUTORS = EXECUTOR.choices
"""The executors a node can spin with (parameter ``executor``)."""
FLUSH_WAIT_S = 3.0
"""How long a node waits for a run's last samples after the end-of-run report [s]."""
_POLL_S = 0.05  # longest a spin call blocks: how fast a stop request or a dead parent is seen


def make_executor(kind: str) -> Executor:
    """The rclpy executor named ``kind`` (one of :data:`EXECUTORS`)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor  # type: ignore[attr-defined]

        return EventsExecutor()
    if kind == "single_threaded":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor()
    raise BadParameter(f"executor = {kind!r}: must be one of {', '.join(EXECUTORS)}")


class BenchNode(LifecycleNode):
    """A lifecycle node with the bench's common parts.

    Subclasses implement :meth:`configure`, :meth:`activate`, :meth:`deactivate`,
    :meth:`cleanup` (each returns nothing or raises to fail the transition) and may override
    :meth:`spin` for their own loop. The common parameters are ``executor`` and ``run_dir``
    (where run summaries are written, one folder per run id).
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.params = Declarer(self)
        self.params.declare_all(NODE_PARAMS)
        self.executor_kind = self.params.s("executor")
        self.run_dir = Path(self.params.s("run_dir"))
        self.lifecycle = "unconfigured"
        self.fault_line = ""
        """The fault that ended the last activation (:meth:`fail_active`), as one line; "" if none."""
        self.counters: list[HealthCounters] = []
        self.diag = DiagnosticsPublisher(self, self.counters, extra=self.diagnostic_values)
        self._summary_pub = self.create_publisher(RunSummary, SUMMARY_TOPIC, SUMMARY)

    def publish_summary(self, run_id: str, summary: Mapping[str, Any]) -> None:
        """Say what this node has to say about run ``run_id``, once it has ended.

        The summary travels in the run's bag (the recorder takes ``/rig/run/summary``), so the
        bag is the run's one record; non-finite numbers become null.
        """
        msg = RunSummary()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.run_id = run_id
        msg.node = self.get_name()
        msg.summary_json = json.dumps(_plain(summary), sort_keys=True)
        self._summary_pub.publish(msg)

    # ------------------------------------------------------------------ lifecycle plumbing
    def _transition(self, hook: Callable[[], None], new_state: str) -> TransitionCallbackReturn:
        try:
            hook()
        except Exception as e:  # the transition fails and says why, once; the process stays up
            line = error_line(e)
            self.get_logger().error(line)
            self.diag.set_status(DiagnosticStatus.ERROR, line)
            return TransitionCallbackReturn.FAILURE
        self.lifecycle = new_state
        if self.fault_line:  # a latched fault stays the node's status until the next configure
            self.diag.set_status(DiagnosticStatus.ERROR, self.fault_line)
        else:
            self.diag.set_status(DiagnosticStatus.OK, new_state)
        return TransitionCallbackReturn.SUCCESS

    def fail_active(self, err: BaseException) -> None:
        """A fault while active: log it once, deactivate, and release through error processing.

        Later faults (consequences of the first) are not logged again. Safe to call from any
        executor callback; the transitions run synchronously.
        """
        if self.fault_line:
            return
        self.fault_line = error_line(err)
        self.get_logger().error(self.fault_line)
        self.diag.set_status(DiagnosticStatus.ERROR, self.fault_line)
        self.on_fault(self.fault_line)
        if self.lifecycle == "active":
            self.trigger_deactivate()

    def on_fault(self, line: str) -> None:
        """Called once by :meth:`fail_active` before the node deactivates (e.g. to publish a FAULT)."""

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.fault_line = ""  # configuring again is the way out of a fault
        return self._transition(self.configure, "inactive")

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = self._transition(self.activate, "active")
        if result == TransitionCallbackReturn.SUCCESS:
            # What exists now (rclpy, numpy, the model) lives as long as the node: out of the
            # collector's reach, a collection during a run walks only what the run made (measured:
            # the realtime loop's worst cycle 8.9 -> 4.8 ms).
            gc.collect()
            gc.freeze()
            return super().on_activate(state)  # activates the lifecycle publishers
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = self._transition(self.deactivate, "inactive")
        super().on_deactivate(state)
        if self.fault_line:
            # After a fault the device is in an unknown state (and a failed stop cannot leave it
            # active): error processing releases it.
            return TransitionCallbackReturn.ERROR
        return result

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition(self.cleanup, "unconfigured")

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Error processing (after a fault or a transition that returned ERROR): release, unconfigured."""
        try:
            self.cleanup()
        except Exception as e:  # releasing what it can; the first fault is the one reported
            self.get_logger().warning(f"while releasing after the fault: {error_line(e)}")
        self.lifecycle = "unconfigured"
        if self.fault_line:
            self.get_logger().warning("released after the fault; configure to try again")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        return TransitionCallbackReturn.SUCCESS

    def configure(self) -> None:
        """Open the device / build the model (``configure`` transition)."""

    def activate(self) -> None:
        """Arm (``activate`` transition)."""

    def deactivate(self) -> None:
        """Bring to rest (``deactivate`` transition)."""

    def cleanup(self) -> None:
        """Release (``cleanup`` transition)."""

    def diagnostic_values(self) -> Mapping[str, str]:
        """Node-specific values for /diagnostics."""
        return {"lifecycle": self.lifecycle}

    def destroy_node(self) -> None:
        """Destroy the node with its polled subscriptions' helper nodes and its lifecycle state machine.

        rclpy's ``LifecycleNode.destroy_node`` leaves the state machine, which holds the node's
        handle: the rmw node, and with the process's last node its DDS participant and shared
        memory, then lives until the collector finds the node object, at the interpreter's exit
        perhaps never (a node's port files were then left in /dev/shm). A helper node left alive
        would keep the participant the same way.
        """
        destroy_owned(self)
        super().destroy_node()
        self._state_machine.destroy_when_not_in_use()

    # ------------------------------------------------------------------ spinning and exit
    def spin(self, executor: Executor, stopping: Callable[[], bool]) -> None:
        """Run callbacks until ``stopping()`` is true."""
        while not stopping():
            executor.spin_once(timeout_sec=_POLL_S)

    def finish(self) -> None:
        """Leave through the lifecycle on exit: deactivate (to rest), then clean up."""
        if self.lifecycle == "active":
            self.trigger_deactivate()
        if self.lifecycle == "inactive":
            self.trigger_cleanup()


def error_line(err: BaseException) -> str:
    """One line for a failed transition or a fault: ``[kind] message``.

    ``kind`` is the exception's ``kind`` attribute when it has one (the NI-DAQmx backend's errors:
    ``driver-missing``, ``device-not-found``, ``buffer-overrun``, ...), else its class name.
    """
    kind = getattr(err, "kind", None)
    label = kind if isinstance(kind, str) and kind else type(err).__name__
    text = " ".join(str(err).split()) or type(err).__name__
    return f"[{label}] {text}"


def run_node(factory: Callable[[], BenchNode], argv: list[str] | None = None) -> int:
    """Run one bench node process until SIGINT/SIGTERM or until its parent exits.

    Returns the process exit code: 0 after a clean stop, 2 for a bad parameter.
    """
    args = list(sys.argv if argv is None else argv)
    prog = Path(args[0]).stem if args else "bench_node"
    # A plain flag, not a threading.Event: Event.set() takes a lock, and a second signal landing
    # while the first handler holds it (SIGINT, then SIGTERM when the launcher goes) would wait
    # on that lock in the same thread for good.
    stop: list[int] = []

    def on_signal(signum: int, frame: object) -> None:
        stop.append(signum)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    faulthandler.register(STACKS_SIGNAL, file=sys.stderr, all_threads=True)
    parent = os.getppid()
    use_bench_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node: BenchNode | None = None
    executor: Executor | None = None
    try:
        try:
            node = factory()
            node.params.check_unknown()
            executor = make_executor(node.executor_kind)
        except (BadParameter, ValueError) as e:
            print(f"{prog}: {e}", file=sys.stderr, flush=True)
            return 2
        executor.add_node(node)

        def stopping() -> bool:
            return bool(stop) or os.getppid() != parent

        node.spin(executor, stopping)
        node.finish()
        return 0
    finally:
        # Back in the collector's reach: rclpy's handles are in reference cycles, and a frozen
        # participant is never destroyed (its shared memory would be left behind).
        gc.unfreeze()
        gc.collect()
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        # Finalise the context before the interpreter exits: the participant (and its Fast DDS
        # shared-memory segments) goes with it.
        rclpy.get_default_context().destroy()


# ---------------------------------------------------------------------------- run files
def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_json(path: Path, data: Mapping[str, Any]) -> Path:
    """Write ``data`` as JSON atomically (non-finite numbers become null).

    Through :func:`fosusp_core.atomic_files.atomic_open`: temporary file, fsync, rename, the
    umask's mode; a reader sees the old file or the whole new one.
    """
    with atomic_open(path, "w", parents=True) as f:
        json.dump(_plain(data), f, indent=1, sort_keys=True)
    return path


def load_suspension(spec: str) -> Any:
    """The :class:`fosusp_core.quarter_car.QuarterCar` named by ``spec``.

    ``preset:NAME`` (``fo_isd``, ``integer_isd``, ``passive``) or the path of a suspension
    YAML (``config/suspensions/*.yaml``), read by :func:`fosusp_core.yaml_files.load_yaml_file`
    like the CLI reads it: a duplicate key, a YAML 1.1-only value or a syntax error is refused
    with the file and line.

    Raises
    ------
    ValueError
        One line: a :class:`fosusp_core.errors.YamlError` (``FILE:LINE: problem``) or the
        suspension's own :class:`~fosusp_core.errors.ParameterError`, after the file name.
    """
    from fosusp_core.quarter_car import from_dict, preset, preset_name
    from fosusp_core.yaml_files import load_yaml_file

    name = preset_name(spec)
    if name is not None:
        return preset(name)
    path = Path(spec)
    data = load_yaml_file(path, mapping_of="suspension parameters (ms, mu, kt, k, c, ...)")
    try:
        return from_dict({"name": path.stem, **data})
    except (KeyError, ValueError) as e:
        raise ValueError(f"{spec}: {' '.join(str(e).split())}") from e


def now_ns() -> int:
    """Wall-clock time [ns] (for header stamps: the same clock as ROS time)."""
    return time.time_ns()
