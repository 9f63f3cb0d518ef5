"""circuit_model_node: the strut's external network, run sample by sample on the measured velocity.

The model is :func:`fosusp_core.hil.circuit_model` (the FO network through its Oustaloup
realisation, an integer-order network, or none), stepped with
:func:`fosusp_core.guarded_port.guarded_step` (the network under the passivity guard) on the
relative velocity of every sample of ``/rig/daq/samples``; each answer goes out on
``/rig/circuit/state`` with the sample's sequence number.

Modes (parameter ``mode``): ``monitor`` predicts the network's current, terminal voltage and
strut force while the real network is on the motor; ``emulate`` publishes the same current as
the command of the motor drive, which then makes the motor behave as the virtual network (in
simulation the rig applies ``Kf`` times that current). The arithmetic is the same; the mode
tells the receivers what the current means.

A sample with sequence number 0 starts a run: the network restarts at rest.

The passivity guard (emulate mode): every answer goes through a time-domain passivity observer
(:mod:`fosusp_core.passivity_observer`, within the same element), which pairs each force
command with the velocity it acts on ``guard.loop_delay`` later and counts the energy the
emulated port has delivered over the run and over ``guard.window``; both go out with the
answer (``delivered_energy``, ``delivered_window``). Once either exceeds ``guard.energy_limit``
the node commands zero current from then on (``guard_tripped``) and reports FAULT with the
reason (:func:`fosusp_core.guarded_port.trip_reason`) on ``/rig/circuit/status``: the actuator
ramps to rest and the drive is switched off.

The port check (monitor mode): with the bench's port channels on ``/rig/daq/port``, the
predicted current of every sample is held against the measured one; ``/diagnostics`` gives the
error in % RMS over the last ``port.error_window`` (:func:`fosusp_core.port.pairing_measure`
pairs the two by sample number).

The I/O path (parameter ``io``, chosen at bring-up, one object made at configure):

- ``topic`` (:class:`TopicIo`): the model steps on every sample of ``/rig/daq/samples`` on the
  node's executor, as above; in emulate mode its current reaches the drive through the
  receivers of ``/rig/circuit/state`` (the simulated rig, or the cDAQ's buffered AO).
- ``hwtsp`` (:class:`HwtspIo`, emulate mode only): the loop closes on the hardware-timed
  single-point device of the bench file (parameter ``bench``, its ``emulation:`` section), in
  :class:`~bench_nodes.backends.nidaqmx_emulation.HwtspEmulation` on its own thread from
  activate to deactivate. Each sample clock it reads the relative velocity and asks
  :meth:`HwtspIo.step` for the current: the same element as on the topic path (one model step
  and the passivity observer, zero current once the guard tripped). The answers are queued and
  published on the executor as CircuitState (for the record; the drive already has the
  current), numbered by the loop's own sample count since activation or the latest run start
  (a RUNNING status with a new run id restarts the network and the observer at rest).
  ``/rig/daq/samples`` is not read. An error of the loop (``late_limit`` late samples, a model
  fault, a DAQmx error) goes through :meth:`~bench_nodes.runtime.BenchNode.fail_active` (one
  line, FAULT on the status topic); deactivate puts 0 A out and stops the loop, cleanup
  releases the device. The loop clamps the current at the file's ``emulation.current.limit``
  and counts it: the run summary carries the run's clamps (``drive_current_limit``,
  :mod:`fosusp_core.drive_limit`).
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections import deque
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

from fosusp_core.contract import (
    CIRCUIT_MODEL_PARAMS,
    CIRCUIT_STATE_TOPIC,
    DRIVE_LIMIT_KEY,
    RUN_STATUS_TOPIC,
    SAMPLES_TOPIC,
    StopCause,
)
from fosusp_core.drive_limit import CurrentLimit, LimitState, limit_since, limit_summary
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
from fosusp_core import guarded_port as gp
from fosusp_core import hil
from fosusp_core import passivity_observer as po
from fosusp_core import port as port_check

if TYPE_CHECKING:
    from collections.abc import Mapping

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
    velocity : float
        Measured relative velocity [m/s].
    out : GuardedPortOutput
        The model's answer: voltage [V], commanded current [A] and force [N] (0 once the guard
        tripped), the observer up to the previous sample, whether it tripped at this sample.
    """

    seq: int
    stamp_ns: int
    velocity: float
    out: gp.GuardedPortOutput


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

    def drive_limit(self) -> tuple[CurrentLimit, LimitState] | None:
        """The drive current's limit and its state since activation, when this path commands the drive."""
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

    def drive_limit(self) -> tuple[CurrentLimit, LimitState] | None:
        """None: the receivers of the current (the simulated rig, the cDAQ's AO) limit it."""
        return None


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
    While the loop runs, the model's and the observer's state (``node.model_state``) belongs to
    the loop's thread (:meth:`step`); the executor only reads its latest observer output. The
    queue of answers holds ``STALL_BUDGET_S`` of samples; older ones are dropped and show as
    sequence gaps.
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
        from bench_nodes.backends.bench_file import BenchFileError, load_bench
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

    def drive_limit(self) -> tuple[CurrentLimit, LimitState] | None:
        """The loop's current limit (the bench file's ``emulation.current.limit``) and its clamps."""
        loop = self.loop
        return None if loop is None else (CurrentLimit(limit=loop.config.current.limit), loop.watch.limit)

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
        out = node.answer(velocity)
        self.answers.append(Answer(self._seq, time.time_ns(), velocity, out))
        self._seq += 1
        return out.current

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
            if a.out.tripped_now:
                node.report_trip(a.seq, a.out)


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
        self.model: gp.GuardedPortConfig | None = None  # the network and its guard, from configure to cleanup
        self.model_state: gp.GuardedPortState | None = None
        self.guard: po.ObserverConfig | None = None  # kept after cleanup for the run summary
        self.mode_id = CircuitState.MODE_EMULATE
        self._run_id = ""
        self._started_run = ""
        self.io: CircuitIo | None = None
        self.pub: Any = None
        self._pending: tuple[str, int, float] | None = None
        self._limit_start = ("", LimitState())  # a run and the drive limit's state when it began
        self.guard_reason = ""
        self.port_cfg = port_check.ErrorConfig(1000.0)
        self.pairing = port_check.pairing_start(self.port_cfg)
        self.status_pub = self.create_publisher(RigStatus, CIRCUIT_STATUS_TOPIC, STATUS)
        self.create_subscription(RigStatus, RUN_STATUS_TOPIC, self.on_run_status, STATUS)
        self.create_timer(0.05, self.flush)

    def configure(self) -> None:
        p = self.params
        car = load_suspension(p.s("suspension"))
        if p.s("network") == "none":
            car = car.with_(inerter=None)
        kf = p.f("force_per_current")
        circuit = hil.circuit_model(
            car,
            p.f("rate_hz"),
            cells=p.i("oustaloup.cells"),
            band=(p.f("oustaloup.band_low"), p.f("oustaloup.band_high")),
            force_per_current=kf if kf > 0 else None,
        )
        self.mode_id = CircuitState.MODE_EMULATE if p.s("mode") == "emulate" else CircuitState.MODE_MONITOR
        guard = None
        if self.mode_id == CircuitState.MODE_EMULATE:
            guard = po.ObserverConfig(
                fs=p.f("rate_hz"),
                energy_limit=p.f("guard.energy_limit"),
                window=p.f("guard.window"),
                delay=p.f("guard.loop_delay"),
            )
        self.model = gp.GuardedPortConfig(model=circuit, guard=guard)
        self.guard = guard
        self.port_cfg = port_check.ErrorConfig(p.f("rate_hz"), p.f("port.error_window"))
        self.restart()
        io = IO_MAKERS[p.s("io")](self)
        io.configure()  # fails the transition (nothing left reserved) before anything else is made
        self.io = io
        self.pub = self.create_publisher(CircuitState, CIRCUIT_STATE_TOPIC, circuit_state_qos(p.f("liveliness_lease")))
        self._out = CircuitState()
        self.get_logger().info(
            f"network of {car.name}: {circuit.n_states} states, Kv {circuit.Kv:.4g} V s/m, "
            f"Kf {circuit.Kf:.4g} N/A, mode {p.s('mode')}, io {io.name}"
            + (
                f", passivity guard {guard.energy_limit:g} J over the run or {guard.window:g} s, "
                f"loop delay {guard.delay * 1e3:g} ms"
                if guard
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
        guard = self.guard_out
        if self.guard is not None:
            values.update(
                delivered_energy_J=f"{guard.delivered_run:.4g}",
                delivered_window_J=f"{guard.delivered_window:.4g}",
                guard="tripped" if guard.tripped else "ok",
            )
        if math.isfinite(self.pairing.pct):
            values["port_current_error_pct_rms"] = f"{self.pairing.pct:.3g}"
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
        self.model_state = gp.guarded_start(self.model)

    def restart_record(self) -> None:
        """The run's counts, the trip's reason and the port check afresh (on the executor)."""
        self.samples.reset()
        self.guard_reason = ""
        self.pairing = port_check.pairing_start(self.port_cfg)

    @property
    def guard_out(self) -> po.ObserverOutput:
        """The passivity observer up to the latest sample (at rest before one, and in monitor mode)."""
        return self.model_state.guard if self.model_state is not None else gp.AT_REST

    def answer(self, velocity: float) -> gp.GuardedPortOutput:
        """One step of the guarded network on the measured ``velocity`` [m/s], for both I/O paths."""
        assert self.model is not None and self.model_state is not None
        out, self.model_state = gp.guarded_step(self.model, self.model_state, velocity)
        return out

    def publish_answer(self, a: Answer) -> None:
        """Put one answer on ``/rig/circuit/state``."""
        cs = self._out  # reused: publish() serialises it at once
        cs.header.stamp.sec, cs.header.stamp.nanosec = divmod(a.stamp_ns, 1_000_000_000)
        cs.seq = a.seq
        cs.velocity = a.velocity
        cs.voltage = a.out.voltage
        cs.current = a.out.current
        cs.force = a.out.force
        cs.mode = self.mode_id
        cs.delivered_energy = a.out.guard.delivered_run
        cs.delivered_window = a.out.guard.delivered_window
        cs.guard_tripped = a.out.guard.tripped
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
        predicted: list[float] = []
        for j, v in enumerate(msg.relative_velocity):
            velocity = float(v)
            out = self.answer(velocity)
            self.publish_answer(Answer(seq0 + j, now, velocity, out))
            if out.tripped_now:
                self.report_trip(seq0 + j, out)
            predicted.append(out.current)
        if self.mode_id == CircuitState.MODE_MONITOR:
            self.pairing = port_check.pairing_predict(self.port_cfg, self.pairing, seq=seq0, predicted=predicted)

    def report_trip(self, seq: int, out: gp.GuardedPortOutput) -> None:
        """The guard tripped at sample ``seq`` (answer ``out``): say why, once, and FAULT on the circuit status."""
        assert self.model is not None
        self.guard_reason = gp.trip_reason(self.model, out, seq)
        self.get_logger().error(self.guard_reason)
        self.publish_status(RigStatus.STATE_FAULT, self.guard_reason, StopCause.GUARD_TRIP)

    def on_port(self, msg: PortSamples) -> None:
        """Monitor mode: the measured current against the prediction for the same samples."""
        _, self.pairing = port_check.pairing_measure(
            self.port_cfg, self.pairing, seq=int(msg.seq), measured=msg.current
        )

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
                    now = self.io.drive_limit()
                    self._limit_start = (msg.run_id, now[1] if now is not None else LimitState())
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
        guard, guard_out = self.guard, self.guard_out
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
                    "tripped": guard_out.tripped,
                    "reason": self.guard_reason,
                    "delivered_energy_J": guard_out.delivered_run,
                    "energy_limit_J": guard.energy_limit if guard else None,
                    "loop_delay_s": guard.delay if guard else None,
                },
                "port_current_error_pct_rms": self.pairing.pct if math.isfinite(self.pairing.pct) else None,
                **self._drive_limit_summary(run_id),
            },
        )

    def _drive_limit_summary(self, run_id: str) -> dict[str, object]:
        """The run's share of the drive limit's clamps, when this node's I/O commands the drive."""
        now = self.io.drive_limit() if self.io is not None else None
        if now is None or run_id != self._limit_start[0]:
            return {}
        return {DRIVE_LIMIT_KEY: limit_summary(now[0], limit_since(self._limit_start[1], now[1]))}


def main(argv: list[str] | None = None) -> int:
    return run_node(CircuitModelNode, argv)


if __name__ == "__main__":
    sys.exit(main())
