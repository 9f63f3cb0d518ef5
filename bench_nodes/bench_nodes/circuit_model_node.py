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

The I/O path (parameter ``io``, chosen at bring-up, one object made at configure):

- ``topic`` (:class:`TopicIo`): the model steps on every sample of ``/rig/daq/samples`` on the
  node's executor, as above; in emulate mode its current reaches the drive through the
  receivers of ``/rig/circuit/state`` (the simulated rig, or the cDAQ's buffered AO).
- ``hwtsp`` (:class:`HwtspIo`, emulate mode only): the loop closes on the hardware-timed
  single-point device of the bench file (parameter ``bench``, its ``emulation:`` section), in
  :class:`~bench_nodes.backends.nidaqmx_emulation.HwtspEmulation` on its own thread from
  activate to deactivate. Each sample clock it reads the relative velocity and asks
  :meth:`HwtspIo.step` for the current: one model step and the passivity observer, zero
  current once the guard tripped. The answers are queued and published on the executor as
  CircuitState (for the record; the drive already has the current), numbered by the loop's
  own sample count since activation or the latest run start (a RUNNING status with a new run
  id restarts the network and the observer at rest). ``/rig/daq/samples`` is not read. An error
  of the loop (``late_limit`` late samples, a model fault, a DAQmx error) goes through
  :meth:`~bench_nodes.runtime.BenchNode.fail_active` (one line, FAULT on the status topic);
  deactivate puts 0 A out and stops the loop, cleanup releases the device.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections import deque
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

from fosusp_core.contract import CIRCUIT_MODEL_PARAMS, CIRCUIT_STATE_TOPIC, RUN_STATUS_TOPIC, SAMPLES_TOPIC, StopCause
from fosusp_interfaces.msg import CircuitState, DaqSamples, PortSamples, RigStatus

from bench_nodes.diagnostics import HealthCounters
from bench_nodes.params import BadParameter
from bench_nodes.qos import SENSOR, STALL_BUDGET_S, STATUS, circuit_state_qos
from bench_nodes.runtime import (
    CIRCUIT_STATUS_TOPIC,
    FINAL_STATES,
    FLUSH_WAIT_S,
    PORT_TOPIC,
    BenchNode,
    load_suspension,
    run_node,
)
from fosusp_core import hil
from fosusp_core import passivity_observer as po
from fosusp_core import port as port_check

if TYPE_CHECKING:
    from collections.abc import Mapping

    import numpy as np

    from bench_nodes.backends.nidaqmx_emulation import HwtspEmulation

__all__ = ["IO_PATHS", "CircuitModelNode", "TopicIo", "HwtspIo", "main"]

IO_PATHS = next(s.choices for s in CIRCUIT_MODEL_PARAMS if s.name == "io")
"""Values of the ``io`` parameter (see the module notes)."""
DRAIN_PERIOD_S = 0.01
"""How often the answers of the hardware-timed loop are published from the executor [s]."""


class Answer(NamedTuple):
    """One sample's answer of the model, as published on ``/rig/circuit/state``.

    Attributes
    ----------
    seq : int
        Sample number [-].
    stamp_ns : int
        When it was computed [ns, wall clock].
    velocity, voltage, current, force : float
        Measured relative velocity [m/s], terminal voltage [V], commanded current [A] (0 once
        the guard tripped) and force [N].
    guard : ObserverOutput
        The passivity observer up to the previous sample (energies [J]; tripped: the current is 0).
    tripped_now : bool
        The guard tripped at this sample.
    """

    seq: int
    stamp_ns: int
    velocity: float
    voltage: float
    current: float
    force: float
    guard: po.ObserverOutput
    tripped_now: bool


class CircuitIo(Protocol):
    """How the model meets the bench: made at configure from ``io``, driven by the lifecycle."""

    name: str

    def configure(self) -> None: ...

    def activate(self) -> None: ...

    def deactivate(self) -> None: ...

    def cleanup(self) -> None: ...

    def new_run(self) -> None:
        """A run starts (RUNNING with a new run id)."""

    def values(self) -> dict[str, str]:
        """Values for /diagnostics and the run summary."""
        ...


class TopicIo:
    """``io: topic``: the model steps on the samples of ``/rig/daq/samples`` (see the module notes)."""

    name = "topic"

    def __init__(self, node: CircuitModelNode) -> None:
        self.node = node
        self._subs: list[Any] = []

    def configure(self) -> None:
        node = self.node
        self._subs = [node.create_subscription(DaqSamples, SAMPLES_TOPIC, node.on_samples, SENSOR)]
        if node.mode_id == CircuitState.MODE_MONITOR:
            self._subs.append(node.create_subscription(PortSamples, PORT_TOPIC, node.on_port, SENSOR))

    def activate(self) -> None:
        """Nothing to start: the samples drive the model."""

    def deactivate(self) -> None:
        """Nothing to stop: inactive, the node ignores the samples."""

    def cleanup(self) -> None:
        for sub in self._subs:
            self.node.destroy_subscription(sub)
        self._subs = []

    def new_run(self) -> None:
        """Nothing: a sample with sequence number 0 restarts the model."""

    def values(self) -> dict[str, str]:
        return {"io": self.name}


class HwtspIo:
    """``io: hwtsp``: the model steps in the bench file's hardware-timed single-point loop.

    Parameters
    ----------
    node : CircuitModelNode
        The node: its model, observer, publishers and fault path.
    api : EmulationApi, optional
        The nidaqmx pieces for the loop (default: the real nidaqmx, at configure).

    Notes
    -----
    While the loop runs, the model's and the observer's states belong to the loop's thread
    (:meth:`step`); the executor only reads the latest observer output. The queue of answers
    holds ``STALL_BUDGET_S`` of samples; older ones are dropped and show as sequence gaps.
    """

    name = "hwtsp"

    def __init__(self, node: CircuitModelNode, api: Any = None) -> None:
        self.node = node
        self.api = api
        self.loop: HwtspEmulation | None = None
        self.answers: deque[Answer] = deque()
        self._timer: Any = None
        self._restart = threading.Event()
        self._seq = 0

    def configure(self) -> None:
        """Load the bench file, check its ``emulation:`` section, make and configure the loop."""
        from bench_nodes.backends.nidaqmx_backend import BenchFileError, load_bench
        from bench_nodes.backends.nidaqmx_emulation import HwtspEmulation

        node = self.node
        if node.mode_id != CircuitState.MODE_EMULATE:
            raise BadParameter("io = hwtsp closes the drive's loop: it needs mode = emulate (monitor: io = topic)")
        source = node.params.s("bench")
        if not source.strip():
            raise BenchFileError("io = hwtsp needs a bench file: give circuit_model's bench parameter")
        bench = load_bench(source, who="the circuit model")
        em = bench.emulation
        if em is None:
            raise BenchFileError(f"io = hwtsp needs an emulation: section in the bench file; {bench.source} has none")
        rate = node.params.f("rate_hz")
        if abs(rate - em.rate_hz) > 1e-9 * em.rate_hz:
            raise BenchFileError(
                f"rate_hz = {rate:g} Hz of the circuit model is not the emulation loop's rate_hz = {em.rate_hz:g} Hz "
                f"({bench.source}): they must be equal"
            )
        self.answers = deque(maxlen=max(1, round(STALL_BUDGET_S * em.rate_hz)))
        loop = HwtspEmulation(em, self.step, api=self.api)
        try:
            loop.open()
            loop.configure()
        except BaseException:
            loop.close()
            raise
        self.loop = loop
        self._timer = node.create_timer(DRAIN_PERIOD_S, self.drain)
        node.diag.hardware_id = f"{loop.name} {em.product} {em.device}"

    def activate(self) -> None:
        """Start the loop on its own thread, the model and the observer at rest."""
        assert self.loop is not None
        self.node.restart_model()
        self._restart.clear()
        self._seq = 0
        self.answers.clear()
        self.loop.start()

    def deactivate(self) -> None:
        """0 A out and the loop stopped; the answers it gave are published."""
        if self.loop is not None:
            self.loop.stop()
        self.publish_queued()

    def cleanup(self) -> None:
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
        loop, self.loop = self.loop, None
        if loop is not None:
            loop.close()

    def new_run(self) -> None:
        """The next step restarts the network and the observer (on the loop's thread)."""
        self._restart.set()

    def values(self) -> dict[str, str]:
        out = {"io": self.name}
        if self.loop is not None:
            out.update({f"io.{k}": str(v) for k, v in self.loop.stats().items()})
        return out

    # ------------------------------------------------------------------ the loop's thread
    def step(self, velocity: float) -> float:
        """One sample clock: the model's current for the measured ``velocity`` [m/s], in [A].

        Called by the loop's thread; nothing here waits or publishes.
        """
        node = self.node
        if self._restart.is_set():
            self._restart.clear()
            node.restart_model()
            self._seq = 0
        guard = node.guard_out  # as published on the topic path: the observer before this sample
        out, current, force = node.answer(velocity)
        tripped_now = node.observe(velocity, force)
        answer = Answer(self._seq, time.time_ns(), velocity, out.voltage, current, force, guard, tripped_now)
        self.answers.append(answer)
        self._seq += 1
        return current

    # ------------------------------------------------------------------ the executor
    def drain(self) -> None:
        """Publish the queued answers; an error that ended the loop is a fault of the node."""
        self.publish_queued()
        err = self.loop.error if self.loop is not None else None
        if err is not None and self.node.lifecycle == "active":
            self.node.fail_active(err)

    def publish_queued(self) -> None:
        node = self.node
        while self.answers:
            a = self.answers.popleft()
            if a.seq == 0:
                node.restart_record()
            node.samples.seen(a.seq)
            node.publish_answer(a)
            if a.tripped_now:
                node.report_trip(a.seq)


IO_MAKERS = {"topic": TopicIo, "hwtsp": HwtspIo}
"""The I/O paths by ``io`` value."""


class CircuitModelNode(BenchNode):
    """The circuit model node (see the module notes)."""

    def __init__(self) -> None:
        super().__init__("circuit_model")
        p = self.params
        p.declare_all(CIRCUIT_MODEL_PARAMS)
        self.samples = HealthCounters("samples")
        self.counters.append(self.samples)
        self.model: hil.CircuitModel | None = None
        self.state: np.ndarray | None = None
        self.mode_id = CircuitState.MODE_EMULATE
        self._run_id = ""
        self._started_run = ""
        self.io: CircuitIo | None = None
        self.pub: Any = None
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
        self.create_subscription(RigStatus, RUN_STATUS_TOPIC, self.on_run_status, STATUS)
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
                fs=p.f("rate_hz"),
                energy_limit=p.f("guard.energy_limit"),
                window=p.f("guard.window"),
                delay=p.f("guard.loop_delay"),
            )
        self.port_cfg = port_check.ErrorConfig(p.f("rate_hz"), p.f("port.error_window"))
        self.restart()
        io = IO_MAKERS[p.s("io")](self)
        io.configure()  # fails the transition (nothing left reserved) before anything else is made
        self.io = io
        self.pub = self.create_publisher(CircuitState, CIRCUIT_STATE_TOPIC, circuit_state_qos(p.f("liveliness_lease")))
        self._out = CircuitState()
        self.get_logger().info(
            f"network of {car.name}: {self.model.n_states} states, Kv {self.model.Kv:.4g} V s/m, "
            f"Kf {self.model.Kf:.4g} N/A, mode {p.s('mode')}, io {io.name}"
            + (
                f", passivity guard {self.guard.energy_limit:g} J over the run or {self.guard.window:g} s, "
                f"loop delay {self.guard.delay * 1e3:g} ms"
                if self.guard
                else ""
            )
        )

    def activate(self) -> None:
        assert self.io is not None
        self.io.activate()

    def deactivate(self) -> None:
        if self.io is not None:
            self.io.deactivate()

    def cleanup(self) -> None:
        io, self.io = self.io, None
        try:
            if io is not None:
                io.cleanup()  # the loop stops (0 A) before the model goes
        finally:
            if self.pub is not None:
                self.destroy_publisher(self.pub)
                self.pub = None
            self.model = None

    def on_fault(self, line: str) -> None:
        """A fault of the I/O path stops the run as the guard does: FAULT on the circuit status."""
        self.publish_status(RigStatus.STATE_FAULT, line, StopCause.CIRCUIT_ERROR)

    def diagnostic_values(self) -> Mapping[str, str]:
        values = {"lifecycle": self.lifecycle, "mode": self.params.s("mode"), "run_id": self._run_id}
        if self.io is not None:
            values.update(self.io.values())
        if self.guard is not None:
            values.update(
                delivered_energy_J=f"{self.guard_out.delivered_run:.4g}",
                delivered_window_J=f"{self.guard_out.delivered_window:.4g}",
                guard="tripped" if self.guard_out.tripped else "ok",
            )
        if math.isfinite(self.port_error):
            values["port_current_error_pct_rms"] = f"{self.port_error:.3g}"
        if self.fault_line:
            values["fault"] = self.fault_line
        return values

    # ------------------------------------------------------------------ the model, sample by sample
    def restart(self) -> None:
        """A run starts: the network, the observer and the port check at rest."""
        self.restart_model()
        self.restart_record()

    def restart_model(self) -> None:
        """The network and the observer at rest (on the thread that steps them)."""
        assert self.model is not None
        self.state = hil.circuit_start(self.model)
        self.guard_state = po.observer_start(self.guard) if self.guard else None
        self.guard_out = po.ObserverOutput(0.0, 0.0, False)

    def restart_record(self) -> None:
        """The run's counts, the trip's reason and the port check afresh (on the executor)."""
        self.samples.reset()
        self.guard_reason = ""
        self.port_state = port_check.error_start(self.port_cfg)
        self.port_error = math.nan
        self.predicted.clear()

    def answer(self, velocity: float) -> tuple[hil.CircuitOutput, float, float]:
        """One model step on the measured ``velocity`` [m/s].

        Returns
        -------
        out : CircuitOutput
            The network's answer (voltage [V], current [A], force [N]).
        current, force : float
            What is commanded [A], [N]: the answer's, or 0 once the guard has tripped.
        """
        assert self.model is not None and self.state is not None
        out, self.state = hil.circuit_step(self.model, self.state, velocity)
        if self.guard_out.tripped:
            return out, 0.0, 0.0
        return out, out.current, out.force

    def observe(self, velocity: float, force: float) -> bool:
        """Emulate mode: the passivity observer on the force commanded now; True if it trips now."""
        if self.guard is None or self.guard_state is None:
            return False
        was = self.guard_out.tripped
        self.guard_out, self.guard_state = po.observer_step(
            self.guard, self.guard_state, force=force, velocity=velocity
        )
        return self.guard_out.tripped and not was

    def publish_answer(self, a: Answer) -> None:
        """Put one answer on ``/rig/circuit/state``."""
        cs = self._out  # reused: publish() serialises it at once
        cs.header.stamp.sec, cs.header.stamp.nanosec = divmod(a.stamp_ns, 1_000_000_000)
        cs.seq = a.seq
        cs.velocity = a.velocity
        cs.voltage = a.voltage
        cs.current = a.current
        cs.force = a.force
        cs.mode = self.mode_id
        cs.delivered_energy = a.guard.delivered_run
        cs.delivered_window = a.guard.delivered_window
        cs.guard_tripped = a.guard.tripped
        self.pub.publish(cs)

    def on_samples(self, msg: DaqSamples) -> None:
        """``io: topic``: answer every sample of the block, then watch the port."""
        if self.model is None or self.lifecycle != "active":
            return
        seq0 = int(msg.seq)
        if seq0 == 0:
            self.restart()
        self.samples.seen(seq0, len(msg.relative_velocity))
        now = time.time_ns()
        for j, v in enumerate(msg.relative_velocity):
            velocity = float(v)
            out, current, force = self.answer(velocity)
            self.publish_answer(Answer(seq0 + j, now, velocity, out.voltage, current, force, self.guard_out, False))
            if self.observe(velocity, force):  # after the answer is out: off the loop's latency
                self.report_trip(seq0 + j)
            if self.mode_id == CircuitState.MODE_MONITOR:
                self.predicted[seq0 + j] = out.current

    def report_trip(self, seq: int) -> None:
        """The guard tripped at sample ``seq``: say why, once, and FAULT on the circuit status."""
        out, guard = self.guard_out, self.guard
        assert guard is not None
        self.guard_reason = (
            f"passivity guard: the emulated port delivered {max(out.delivered_run, out.delivered_window):.3g} J "
            f"(limit {guard.energy_limit:g} J over the run or {guard.window:g} s) by sample {seq} "
            f"({seq / guard.fs:.3f} s) with a {guard.delay * 1e3:g} ms loop delay; "
            "drive current to zero, actuator to rest"
        )
        self.get_logger().error(self.guard_reason)
        self.publish_status(RigStatus.STATE_FAULT, self.guard_reason, StopCause.GUARD_TRIP)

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

    def publish_status(self, state: int, reason: str, cause: int = StopCause.NONE) -> None:
        msg = RigStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.state = state
        msg.run_id = self._run_id
        msg.reason = reason
        msg.cause = int(cause)
        msg.samples = self.samples.count
        self.status_pub.publish(msg)

    def on_run_status(self, msg: RigStatus) -> None:
        if msg.state == RigStatus.STATE_RUNNING:
            self._run_id = msg.run_id
            if msg.run_id != self._started_run:  # the status repeats: the first report starts the run
                self._started_run = msg.run_id
                if self.io is not None:
                    self.io.new_run()
        elif msg.state in FINAL_STATES and msg.run_id and msg.run_id == self._run_id and self._pending is None:
            self._run_id = ""
            self._pending = (msg.run_id, int(msg.samples), time.monotonic() + FLUSH_WAIT_S)
            self.flush()

    def flush(self) -> None:
        """Publish the run summary once the run's last sample is answered (or time is up)."""
        if self._pending is None:
            return
        run_id, expected, deadline = self._pending
        if self.samples.count < expected and time.monotonic() < deadline:
            return
        self._pending = None
        self.publish_summary(
            run_id,
            {
                "node": "circuit_model",
                "run_id": run_id,
                "mode": self.params.s("mode"),
                "io": self.io.values() if self.io is not None else {"io": self.params.s("io")},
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
