"""Per-node health counters published on ``/diagnostics``.

Every node keeps one :class:`HealthCounters` per stream it produces or consumes and a
:class:`DiagnosticsPublisher` that turns them into a ``diagnostic_msgs/DiagnosticArray``
once a second: achieved rate, sequence gaps, deadline misses and any node-specific values.

The hardware nodes add (keys as published):

- daq_node: ``samples.rate_hz`` (sample rate achieved), ``samples.sequence_gaps``,
  ``acquisition`` (acquiring / idle / fault), ``overruns`` (:func:`backend_values`: blocks lost
  between the driver and the node, plus a DAQmx buffer overrun), the backend's own counters as
  ``backend.<name>``, ``commands.*`` with an AO backend; ``hardware_id`` is the backend's name.
- actuator_node: ``watchdog`` (:func:`watchdog_state`), ``watchdog.quiet_s``,
  ``limit_margin.{stroke,velocity,acceleration}`` (1 - the run's peak / the limit, from
  :func:`fosusp_core.actuation.limit_margins`), ``limits.source`` and the DAQ ``interlock``.

A node's status level is ERROR with the one-line reason after a failed transition or a fault.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from fosusp_core.contract import DIAGNOSTICS_TOPIC

from bench_nodes.backends.nidaqmx_errors import BufferOverrun, IntermediateOverrun
from bench_nodes.qos import DIAGNOSTICS

_OVERRUN_KINDS = frozenset({BufferOverrun.kind, IntermediateOverrun.kind})

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = ["HealthCounters", "DiagnosticsPublisher", "backend_values", "watchdog_state"]


def backend_values(stats: Mapping[str, int | float | str]) -> dict[str, str]:
    """A backend's counters (``NidaqmxBackend.stats()``) as diagnostic values.

    Every counter appears as ``backend.<name>``; ``overruns`` sums the blocks dropped because the
    node did not take them in time and a DAQmx input buffer overrun, on the host or between the
    chassis and the host (the error that ends an acquisition), so one key says whether samples
    were lost.
    """
    out = {f"backend.{k}": (f"{v:.6g}" if isinstance(v, float) else str(v)) for k, v in stats.items()}
    if stats:
        dropped = stats.get("dropped_blocks", 0)
        overrun = 1 if stats.get("error") in _OVERRUN_KINDS else 0
        out["overruns"] = str(int(dropped) + overrun if isinstance(dropped, (int, float)) else overrun)
    return out


def watchdog_state(running: bool, quiet: float, timeout: float, tripped: bool) -> str:
    """The feedback watchdog as one word.

    Parameters
    ----------
    running : bool
        A run is in progress (the watchdog only watches runs).
    quiet : float
        Time since the last feedback sample [s].
    timeout : float
        The watchdog's limit [s].
    tripped : bool
        The watchdog has stopped this run.

    Returns
    -------
    str
        ``idle`` (no run), ``ok``, ``late`` (more than half the timeout without feedback) or ``tripped``.
    """
    if not running:
        return "idle"
    if tripped:
        return "tripped"
    return "late" if quiet > 0.5 * timeout else "ok"


@dataclass
class HealthCounters:
    """Counts of one stream: messages, sequence gaps, deadline misses."""

    name: str
    count: int = 0
    gaps: int = 0
    missed_samples: int = 0
    deadline_misses: int = 0
    last_seq: int | None = None
    _window_start: float = field(default_factory=time.monotonic)
    _window_count: int = 0
    rate_hz: float = 0.0

    def seen(self, seq: int, n: int = 1) -> bool:
        """Record a message whose first sequence number is ``seq`` and that holds ``n`` samples.

        Returns False if it did not follow the previous one (a gap).
        """
        ok = self.last_seq is None or seq == self.last_seq + 1
        if not ok and self.last_seq is not None:
            self.gaps += 1
            self.missed_samples += max(0, seq - self.last_seq - 1)
        self.last_seq = seq + n - 1
        self.count += n
        self._window_count += n
        return ok

    def reset(self) -> None:
        """Start counting afresh (a new run: sequence numbers restart at 0)."""
        self.count = self.gaps = self.missed_samples = self.deadline_misses = 0
        self.last_seq = None

    def roll_rate(self) -> float:
        now = time.monotonic()
        span = now - self._window_start
        if span > 0:
            self.rate_hz = self._window_count / span
        self._window_start, self._window_count = now, 0
        return self.rate_hz

    def values(self) -> dict[str, str]:
        return {
            f"{self.name}.rate_hz": f"{self.rate_hz:.1f}",
            f"{self.name}.count": str(self.count),
            f"{self.name}.sequence_gaps": str(self.gaps),
            f"{self.name}.missed_samples": str(self.missed_samples),
            f"{self.name}.deadline_misses": str(self.deadline_misses),
        }


class DiagnosticsPublisher:
    """Publishes the node's counters and extra values on /diagnostics at ``period`` seconds."""

    def __init__(
        self,
        node: Node,
        counters: list[HealthCounters],
        *,
        period: float = 1.0,
        extra: Callable[[], Mapping[str, str]] | None = None,
        hardware_id: str = "sim",
    ) -> None:
        self._node = node
        self._counters = counters
        self._extra = extra
        self.hardware_id = hardware_id
        """Published as the status's ``hardware_id`` (the backend's name on daq_node)."""
        self.level = DiagnosticStatus.OK
        self.message = "ok"
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS)
        self._timer = node.create_timer(period, self.publish)

    def set_status(self, level: bytes, message: str) -> None:
        """Set the level (``DiagnosticStatus.OK/WARN/ERROR``) and message, and publish at once."""
        self.level, self.message = level, message
        self.publish()

    def publish(self) -> None:
        status = DiagnosticStatus()
        status.name = self._node.get_fully_qualified_name()
        status.hardware_id = self.hardware_id
        status.level = self.level
        status.message = self.message
        values: dict[str, str] = {}
        for c in self._counters:
            c.roll_rate()
            values.update(c.values())
        if self._extra is not None:
            values.update(self._extra())
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        msg.status = [status]
        self._pub.publish(msg)
