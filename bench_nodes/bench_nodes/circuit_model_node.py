"""circuit_model_node: the strut's external network, run sample by sample on the measured velocity.

The model is :func:`fosusp_core.hil.circuit_model` (the FO network through its Oustaloup
realisation, an integer-order network, or none), stepped with
:func:`fosusp_core.hil.circuit_step` on the relative velocity of every sample of
``/rig/daq/samples``; each answer goes out on ``/rig/circuit/state`` with the sample's sequence
number.

Modes (parameter ``mode``): ``monitor`` predicts the network's current, terminal voltage and
strut force while the real network is on the motor; ``emulate`` publishes the same current as
the command of the motor drive, which then makes the motor behave as the virtual network (in
simulation the rig applies ``Kf`` times that current). The arithmetic is the same; the mode
tells the receivers what the current means.

A sample with sequence number 0 starts a run: the network restarts at rest.

The passivity guard (emulate mode): every answer goes through a time-domain passivity observer
(:mod:`fosusp_core.passivity_observer`), which pairs each force command with the velocity it
acts on ``guard.loop_delay`` later and counts the energy the emulated port has delivered over
the run and over ``guard.window``; both go out with the answer (``delivered_energy``,
``delivered_window``). Once either exceeds ``guard.energy_limit`` the node commands zero current
from then on (``guard_tripped``) and reports FAULT with the reason on ``/rig/circuit/status``:
the actuator ramps to rest and the drive is switched off.

The port check (monitor mode): with the bench's port channels on ``/rig/daq/port``, the
predicted current of every sample is held against the measured one; ``/diagnostics`` gives the
error in % RMS over the last ``port.error_window`` (:mod:`fosusp_core.port`).
"""

from __future__ import annotations

import math
import sys
import time
from typing import TYPE_CHECKING

from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS
from fosusp_interfaces.msg import CircuitState, DaqSamples, PortSamples, RigStatus

from bench_nodes.diagnostics import HealthCounters
from bench_nodes.qos import CIRCUIT_LEASE_S, SENSOR, STATUS, circuit_state_qos
from bench_nodes.runtime import (
    CIRCUIT_STATUS_TOPIC,
    FINAL_STATES,
    FLUSH_WAIT_S,
    PORT_TOPIC,
    BenchNode,
    load_suspension,
    run_node,
    write_json,
)
from fosusp_core import hil
from fosusp_core import passivity_observer as po
from fosusp_core import port as port_check

if TYPE_CHECKING:
    from collections.abc import Mapping

    import numpy as np

__all__ = ["CircuitModelNode", "main"]


class CircuitModelNode(BenchNode):
    """The circuit model node (see the module notes)."""

    def __init__(self) -> None:
        super().__init__("circuit_model")
        p = self.params
        p.choice("mode", "emulate", ("monitor", "emulate"), "predict (monitor) or command the drive (emulate)")
        p.number("rate_hz", 1000.0, 100.0, 10000.0, "Hz", "sample rate the network is discretised at")
        p.text("suspension", "preset:fo_isd", "strut whose network is modelled: preset:NAME or a suspension YAML")
        p.choice("network", "suspension", ("suspension", "none"), "the suspension's network, or none (no current)")
        p.integer("oustaloup.cells", DEFAULT_CELLS, 1, 60, "Oustaloup cells per fractional element")
        p.number("oustaloup.band_low", DEFAULT_BAND[0], 1e-6, 1e3, "rad/s", "Oustaloup band lower edge")
        p.number("oustaloup.band_high", DEFAULT_BAND[1], 1.0, 1e7, "rad/s", "Oustaloup band upper edge")
        p.number("force_per_current", 0.0, 0.0, 1e5, "N/A", "motor force constant Kf (0: sqrt(Ke))")
        p.number("liveliness_lease", CIRCUIT_LEASE_S, 0.005, 60.0, "s", "liveliness lease of /rig/circuit/state")
        p.number("guard.energy_limit", 1.0, 1e-6, 1e6, "J", "emulate: energy the port may deliver before the run stops")
        p.number("guard.window", 1.0, 0.001, 600.0, "s", "emulate: sliding window of the passivity observer")
        p.number("guard.loop_delay", 0.0, 0.0, 1.0, "s", "emulate: the I/O path's declared delay, whole samples")
        p.number("port.error_window", 1.0, 0.01, 60.0, "s", "monitor: window of the predicted vs measured current")
        self.samples = HealthCounters("samples")
        self.counters.append(self.samples)
        self.model: hil.CircuitModel | None = None
        self.state: np.ndarray | None = None
        self.mode_id = CircuitState.MODE_EMULATE
        self._run_id = ""
        self._subs: list[object] = []
        self._pending: tuple[str, int, float] | None = None
        self.guard: po.ObserverConfig | None = None
        self.guard_state: po.ObserverState | None = None
        self.guard_out = po.ObserverOutput(0.0, 0.0, False)
        self.guard_reason = ""
        self.port_cfg = port_check.ErrorConfig(1000.0)
        self.port_state = port_check.error_start(self.port_cfg)
        self.port_error = math.nan
        self.predicted: dict[int, float] = {}
        self.status_pub = self.create_publisher(RigStatus, CIRCUIT_STATUS_TOPIC, STATUS)
        self.create_subscription(RigStatus, "/rig/actuator/status", self.on_run_status, STATUS)
        self.create_timer(0.05, self.flush)

    def configure(self) -> None:
        p = self.params
        car = load_suspension(p.s("suspension"))
        if p.s("network") == "none":
            car = car.with_(inerter=None)
        kf = p.f("force_per_current")
        self.model = hil.circuit_model(
            car,
            p.f("rate_hz"),
            cells=p.i("oustaloup.cells"),
            band=(p.f("oustaloup.band_low"), p.f("oustaloup.band_high")),
            force_per_current=kf if kf > 0 else None,
        )
        self.state = hil.circuit_start(self.model)
        self.mode_id = CircuitState.MODE_EMULATE if p.s("mode") == "emulate" else CircuitState.MODE_MONITOR
        self.guard = None
        if self.mode_id == CircuitState.MODE_EMULATE:
            self.guard = po.ObserverConfig(
                p.f("rate_hz"), p.f("guard.energy_limit"), p.f("guard.window"), p.f("guard.loop_delay")
            )
        self.port_cfg = port_check.ErrorConfig(p.f("rate_hz"), p.f("port.error_window"))
        self.restart()
        self.pub = self.create_publisher(CircuitState, "/rig/circuit/state", circuit_state_qos(p.f("liveliness_lease")))
        self._out = CircuitState()
        self._subs = [self.create_subscription(DaqSamples, "/rig/daq/samples", self.on_samples, SENSOR)]
        if self.mode_id == CircuitState.MODE_MONITOR:
            self._subs.append(self.create_subscription(PortSamples, PORT_TOPIC, self.on_port, SENSOR))
        self.get_logger().info(
            f"network of {car.name}: {self.model.n_states} states, Kv {self.model.Kv:.4g} V s/m, "
            f"Kf {self.model.Kf:.4g} N/A, mode {p.s('mode')}"
            + (
                f", passivity guard {self.guard.energy_limit:g} J over the run or {self.guard.window:g} s, "
                f"loop delay {self.guard.delay * 1e3:g} ms"
                if self.guard
                else ""
            )
        )

    def cleanup(self) -> None:
        for sub in self._subs:
            self.destroy_subscription(sub)  # type: ignore[arg-type]
        self._subs = []
        self.destroy_publisher(self.pub)
        self.model = None

    def diagnostic_values(self) -> Mapping[str, str]:
        values = {"lifecycle": self.lifecycle, "mode": self.params.s("mode"), "run_id": self._run_id}
        if self.guard is not None:
            values.update(
                delivered_energy_J=f"{self.guard_out.delivered_run:.4g}",
                delivered_window_J=f"{self.guard_out.delivered_window:.4g}",
                guard="tripped" if self.guard_out.tripped else "ok",
            )
        if math.isfinite(self.port_error):
            values["port_current_error_pct_rms"] = f"{self.port_error:.3g}"
        return values

    def restart(self) -> None:
        """A run starts: the network, the observer and the port check at rest."""
        assert self.model is not None
        self.state = hil.circuit_start(self.model)
        self.samples.reset()
        self.guard_state = po.observer_start(self.guard) if self.guard else None
        self.guard_out = po.ObserverOutput(0.0, 0.0, False)
        self.guard_reason = ""
        self.port_state = port_check.error_start(self.port_cfg)
        self.port_error = math.nan
        self.predicted.clear()

    def on_samples(self, msg: DaqSamples) -> None:
        model = self.model
        if model is None or self.lifecycle != "active":
            return
        seq0 = int(msg.seq)
        if seq0 == 0:
            self.restart()
        self.samples.seen(seq0, len(msg.relative_velocity))
        now = time.time_ns()
        cs = self._out  # reused: publish() serialises it at once
        for j, v in enumerate(msg.relative_velocity):
            out, self.state = hil.circuit_step(model, self.state, v)
            current, force = (0.0, 0.0) if self.guard_out.tripped else (out.current, out.force)
            cs.header.stamp.sec, cs.header.stamp.nanosec = divmod(now, 1_000_000_000)
            cs.seq = seq0 + j
            cs.velocity = float(v)
            cs.voltage = out.voltage
            cs.current = current
            cs.force = force
            cs.mode = self.mode_id
            cs.delivered_energy = self.guard_out.delivered_run
            cs.delivered_window = self.guard_out.delivered_window
            cs.guard_tripped = self.guard_out.tripped
            self.pub.publish(cs)
            self.watch_port(seq0 + j, float(v), force)  # after the answer is out: off the loop's latency
            if self.mode_id == CircuitState.MODE_MONITOR:
                self.predicted[seq0 + j] = out.current

    def watch_port(self, seq: int, velocity: float, force: float) -> None:
        """Emulate mode: the passivity observer on the force commanded now; trip once."""
        if self.guard is None or self.guard_state is None:
            return
        was = self.guard_out.tripped
        step = po.observer_step(self.guard, self.guard_state, force=force, velocity=velocity)
        self.guard_out, self.guard_state = step
        if self.guard_out.tripped and not was:
            out = self.guard_out
            self.guard_reason = (
                f"passivity guard: the emulated port delivered {max(out.delivered_run, out.delivered_window):.3g} J "
                f"(limit {self.guard.energy_limit:g} J over the run or {self.guard.window:g} s) by sample {seq} "
                f"({seq / self.guard.fs:.3f} s) with a {self.guard.delay * 1e3:g} ms loop delay; "
                "drive current to zero, actuator to rest"
            )
            self.get_logger().error(self.guard_reason)
            self.publish_status(RigStatus.STATE_FAULT, self.guard_reason)

    def on_port(self, msg: PortSamples) -> None:
        """Monitor mode: the measured current against the prediction for the same samples."""
        for j, measured in enumerate(msg.current):
            predicted = self.predicted.pop(int(msg.seq) + j, None)
            if predicted is not None:
                self.port_error, self.port_state = port_check.error_step(
                    self.port_cfg, self.port_state, predicted=predicted, measured=float(measured)
                )
        if len(self.predicted) > 4 * self.port_cfg.samples:  # predictions nobody measured
            for seq in sorted(self.predicted)[: len(self.predicted) - self.port_cfg.samples]:
                del self.predicted[seq]

    def publish_status(self, state: int, reason: str) -> None:
        msg = RigStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.state = state
        msg.run_id = self._run_id
        msg.reason = reason
        msg.samples = self.samples.count
        self.status_pub.publish(msg)

    def on_run_status(self, msg: RigStatus) -> None:
        if msg.state == RigStatus.STATE_RUNNING:
            self._run_id = msg.run_id
        elif msg.state in FINAL_STATES and msg.run_id and msg.run_id == self._run_id and self._pending is None:
            self._run_id = ""
            self._pending = (msg.run_id, int(msg.samples), time.monotonic() + FLUSH_WAIT_S)
            self.flush()

    def flush(self) -> None:
        """Write the run summary once the run's last sample is answered (or time is up)."""
        if self._pending is None:
            return
        run_id, expected, deadline = self._pending
        if self.samples.count < expected and time.monotonic() < deadline:
            return
        self._pending = None
        write_json(
            self.run_dir / run_id / "circuit_model.json",
            {
                "node": "circuit_model",
                "run_id": run_id,
                "mode": self.params.s("mode"),
                "samples": self.samples.count,
                "expected_samples": expected,
                "sequence_gaps": {"samples": self.samples.gaps},
                "missed_samples": {"samples": self.samples.missed_samples},
                "guard": {
                    "tripped": self.guard_out.tripped,
                    "reason": self.guard_reason,
                    "delivered_energy_J": self.guard_out.delivered_run,
                    "energy_limit_J": self.guard.energy_limit if self.guard else None,
                    "loop_delay_s": self.guard.delay if self.guard else None,
                },
                "port_current_error_pct_rms": self.port_error if math.isfinite(self.port_error) else None,
            },
        )


def main(argv: list[str] | None = None) -> int:
    return run_node(CircuitModelNode, argv)


if __name__ == "__main__":
    sys.exit(main())
