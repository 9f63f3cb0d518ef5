"""sim_rig_node: the simulated bench (INSTRON actuator, quarter car with the ISD strut, sensors, drive).

Thin: every number comes from :mod:`fosusp_core.hil` (:func:`~fosusp_core.hil.rig_model`,
:func:`~fosusp_core.hil.rig_output`, :func:`~fosusp_core.hil.rig_advance`, the sensor model),
and every decision of the run (when to step, with what, when to fault, the run's statistics)
from :class:`fosusp_core.rig_control.RigRun`, given the time and the inputs; this node moves
messages in and out, waits in the executor and acts on those decisions.

Topics
------
- subscribes ``/rig/actuator/command`` (ActuatorCommand, the servo's command input),
  ``/rig/circuit/state`` (CircuitState, the motor drive's current command in emulate mode),
  ``/rig/actuator/status`` (the run id);
- publishes ``/rig/daq/samples`` (DaqSamples, N = 1: what the sensors read; the simulated
  rig stands in for the cDAQ's stream too, daq_node acquires it), ``/rig/status`` (RigStatus),
  ``/diagnostics``; with the network built on the motor (``electrical: built``) also
  ``/rig/daq/port`` (PortSamples: the motor's terminal voltage and current, as the bench's
  port channels measure them, with their noise: ``sensors.port_voltage_noise``,
  ``sensors.port_current_noise``).

The emulated drive (``electrical: emulated``) applies each current command ``drive.delay``
late through a current loop of ``drive.bandwidth`` (:class:`fosusp_core.hil.DriveDynamics`), so
the graph can be run with the delay of a real I/O path (150 ms on the cDAQ) and show what it
does to an emulated network. It takes no command beyond ``drive.current_limit`` [A], the lab
drive's limit: a larger one is clamped to it and counted (:mod:`fosusp_core.drive_limit`, in
the rig's state), and the run summary says how often (``drive_current_limit``). A FAULT from
the circuit model's passivity guard on ``/rig/circuit/status`` switches the drive off at once,
its pending commands included.

Pacing (parameter ``mode``)
---------------------------
``lockstep``: deterministic and as fast as the graph allows. Sample ``k`` is produced once
command ``k`` is there; the rig steps ``k -> k+1`` once the circuit state answering sample ``k``
and command ``k+1`` have both arrived. A circuit state that has not come ``circuit_timeout``
(wall time) after its sample went out is a fault: the rig reports FAULT on ``/rig/status`` with
the reason, the drive is switched off (no electrical force) and the rig keeps stepping on the
actuator's commands while the actuator ramps to rest.

``realtime``: an absolute-deadline loop at ``rate_hz`` on the wall clock, started by command 0:
tick ``k`` is at ``t0 + k / rate_hz``; the loop waits in the executor until ``spin_margin``
before the tick, then polls to the tick, then steps with whatever has arrived. A circuit state
or command that is not there at its tick is a deadline miss (the last value is held);
``missing_limit`` consecutive missing circuit states are a fault. The closed-loop latency, from
publishing a sample to receiving the circuit state that answers it, is recorded per sample.

Each run ends with the actuator's DONE command; the node then publishes its summary on
``/rig/run/summary`` (counts, latency percentiles, the deadline misses per second of bench
time, the fault and when it was detected, ``electrical``: how the network acted, and the drive's
current limit with its clamps), which
the run's bag records. Between runs the rig reports ARMED once its loop is wired, then the
last run's outcome (FINISHED or FAULT) while it stays wired, IDLE with what it waits for when
it is not (:func:`fosusp_core.rig_control.arming`):
the actuator starts a run on any of ARMED, FINISHED and FAULT.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.contract import (
    CIRCUIT_STATE_TOPIC,
    COMMAND_TOPIC,
    DRIVE_LIMIT_KEY,
    ELECTRICAL_KEY,
    RIG_STATUS_TOPIC,
    RUN_STATUS_TOPIC,
    SAMPLES_TOPIC,
    SIM_RIG_PARAMS,
    StopCause,
)
from fosusp_core.drive_limit import NO_LIMIT, limit_summary
from fosusp_interfaces.msg import ActuatorCommand, CircuitState, DaqSamples, PortSamples, RigStatus
from rclpy.event_handler import SubscriptionEventCallbacks

from bench_nodes.diagnostics import HealthCounters
from bench_nodes.polled import owner_name
from bench_nodes.qos import COMMAND, SENSOR, STATUS, circuit_state_qos
from bench_nodes.runtime import CIRCUIT_STATUS_TOPIC, PORT_TOPIC, BenchNode, load_suspension, run_node
from fosusp_core import hil, rig_control

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping

    from rclpy.executors import Executor

__all__ = ["SimRigNode", "main"]

_WATCH_PERIOD_S = 0.005  # lockstep input watchdog period: detection within timeout + 5 ms
_STATUS_PERIOD_S = 0.1


@dataclass
class _Run:
    """A run on the rig: its id, the model's state, its noise (the sensors', the port's), its run control."""

    run_id: str
    state: hil.RigState
    rng: np.random.Generator
    port_rng: np.random.Generator
    ctl: rig_control.RigRun


class SimRigNode(BenchNode):
    """The simulated rig (see the module notes)."""

    def __init__(self) -> None:
        super().__init__("sim_rig")
        p = self.params
        p.declare_all(SIM_RIG_PARAMS)
        self.mode = p.s("mode")
        self.cmd_counts = HealthCounters("command")
        self.circuit_counts = HealthCounters("circuit_state")
        self.sample_counts = HealthCounters("signals")
        self.counters.extend([self.sample_counts, self.cmd_counts, self.circuit_counts])
        self.model: hil.RigModel | None = None
        self.sensors = hil.SensorModel()
        self.run: _Run | None = None
        self.status_state = RigStatus.STATE_IDLE
        self.status_reason = ""
        self.status_cause: int = StopCause.NONE
        self.status_seq = 0
        self.last_run: dict[str, Any] = {}
        self.run_id = ""
        self.circuit_alive = False
        self.circuit_lost = 0.0  # perf_counter when the liveliness was last lost
        self._subs: list[Any] = []
        self._circuit_sub: Any = None
        self._circuit_lease = 0.0
        self.port_pub: Any = None
        self.status_pub = self.create_publisher(RigStatus, RIG_STATUS_TOPIC, STATUS)
        self.create_timer(_STATUS_PERIOD_S, self.publish_status)

    # ------------------------------------------------------------------ lifecycle
    def configure(self) -> None:
        p = self.params
        self.mode = p.s("mode")
        car = load_suspension(p.s("suspension"))
        self.dt = 1.0 / p.f("rate_hz")
        self.model = self._rig_model(car)
        self.sensors = hil.SensorModel(
            accel_noise=p.f("sensors.accel_noise"),
            laser_resolution=p.f("sensors.laser_resolution"),
            load_noise=p.f("sensors.load_noise"),
            seed=p.i("sensors.seed"),
            port_voltage_noise=p.f("sensors.port_voltage_noise"),
            port_current_noise=p.f("sensors.port_current_noise"),
        )
        self.car_name = car.name
        self.static_load = car.static_wheel_load
        self.load_limit = p.f("load_limit")
        self.timing = rig_control.RigTiming(
            self.dt,
            circuit_timeout=p.f("circuit_timeout"),
            stall_timeout=p.f("stall_timeout"),
            command_timeout=p.f("command_timeout"),
            missing_limit=p.i("missing_limit"),
            deadline_tolerance=p.f("deadline_tolerance"),
            spin_margin=p.f("spin_margin"),
        )
        self._make_publishers(self.model)
        self._subscribe()
        self._watch = self.create_timer(_WATCH_PERIOD_S, self.watch)
        self.get_logger().info(
            f"{self.car_name} on the rig: {self.model.n_states} states, electrical {self.model.electrical}, "
            f"Kf {self.model.Kf:.4g} N/A, delay {self.model.delay} samples, "
            f"drive delay {self.model.drive_delay} samples, mode {self.mode}"
        )

    def _rig_model(self, car: Any) -> hil.RigModel:
        """The rig's sampled physics from the parameters: actuator, strut, drive, network."""
        p = self.params
        kf = p.f("force_per_current")
        electrical = p.s("electrical")
        drive, limit = None, math.inf  # a built network commands no drive
        if electrical == "emulated":
            drive = hil.DriveDynamics(delay=p.f("drive.delay"), bandwidth=p.f("drive.bandwidth"))
            limit = p.f("drive.current_limit")
        return hil.rig_model(
            car,
            p.f("rate_hz"),
            actuator=hil.ActuatorDynamics(
                natural_frequency=p.f("actuator.natural_frequency"),
                damping=p.f("actuator.damping"),
                delay=p.f("actuator.delay"),
            ),
            electrical=electrical,  # type: ignore[arg-type]
            cells=p.i("oustaloup.cells"),
            band=(p.f("oustaloup.band_low"), p.f("oustaloup.band_high")),
            force_per_current=kf if kf > 0 else None,
            drive=drive,
            current_limit=limit,
        )

    def _make_publishers(self, model: hil.RigModel) -> None:
        """The samples (and, with the network built on the motor, the port) publishers and their messages."""
        self.signals_pub = self.create_publisher(DaqSamples, SAMPLES_TOPIC, SENSOR)
        self._sample_msg = DaqSamples()
        self._sample_msg.header.frame_id = "rig"
        self._sample_msg.sample_period = self.dt
        for ch in ("body_acc", "working_space", "tyre_load", "relative_velocity", "actuator_disp"):
            setattr(self._sample_msg, ch, [0.0])
        self.port_pub = None
        if model.port is not None:
            self.port_pub = self.create_publisher(PortSamples, PORT_TOPIC, SENSOR)
            self._port_msg = PortSamples()
            self._port_msg.header.frame_id = "rig"
            self._port_msg.sample_period = self.dt
            self._port_msg.voltage, self._port_msg.current = [0.0], [0.0]

    def _subscribe(self) -> None:
        """The commands, the circuit state (with its liveliness) and the run and circuit statuses."""
        lease = self.params.f("liveliness_lease")
        if self._circuit_sub is None or lease != self._circuit_lease:
            # Kept across cleanups, replaced only when the lease changes: destroying a subscription
            # that has event callbacks can segfault the EventsExecutor (ros2/rclpy#1644; seen here
            # once in a reconfigure). Outside a run its callbacks do nothing.
            if self._circuit_sub is not None:
                self.destroy_subscription(self._circuit_sub)
            self._circuit_sub = self.create_subscription(
                CircuitState,
                CIRCUIT_STATE_TOPIC,
                self.on_circuit,
                circuit_state_qos(lease),
                event_callbacks=SubscriptionEventCallbacks(liveliness=self.on_circuit_liveliness),
            )
            self._circuit_lease = lease
        self._subs = [
            self.create_subscription(ActuatorCommand, COMMAND_TOPIC, self.on_command, COMMAND),
            self._circuit_sub,
            self.create_subscription(RigStatus, RUN_STATUS_TOPIC, self.on_actuator_status, STATUS),
            self.create_subscription(RigStatus, CIRCUIT_STATUS_TOPIC, self.on_circuit_status, STATUS),
        ]

    def activate(self) -> None:
        self.set_status(RigStatus.STATE_IDLE, "activating")
        self.lifecycle = "active"
        self.check_connected()

    def deactivate(self) -> None:
        if self.run is not None:
            self.end_run(self.run.ctl.deactivated())
        self.set_status(RigStatus.STATE_IDLE, "deactivated")

    def cleanup(self) -> None:
        for sub in self._subs:
            if sub is not self._circuit_sub:
                self.destroy_subscription(sub)
        self._subs = []
        self.destroy_timer(self._watch)
        self.destroy_publisher(self.signals_pub)
        if self.port_pub is not None:
            self.destroy_publisher(self.port_pub)
            self.port_pub = None
        self.model = None

    def diagnostic_values(self) -> Mapping[str, str]:
        r = self.run
        values = {"lifecycle": self.lifecycle, "mode": self.mode, "run_id": self.run_id}
        if r is not None:
            tally = r.ctl.tally
            values.update(
                bench_time_s=f"{r.ctl.k * self.dt:.3f}",
                deadline_misses=str(tally.deadline_misses),
                late_circuit=str(tally.late_circuit),
                late_command=str(tally.late_command),
                current_clamps=str(r.state.drive_limit.clamps),
            )
        return values

    # ------------------------------------------------------------------ status
    def set_status(self, state: int, reason: str, cause: int = StopCause.NONE) -> None:
        changed = (state, reason, cause) != (self.status_state, self.status_reason, self.status_cause)
        self.status_state, self.status_reason, self.status_cause = state, reason, cause
        if changed:
            self.publish_status()

    def publish_status(self) -> None:
        msg = RigStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        self.status_seq += 1
        msg.seq = self.status_seq
        msg.state = self.status_state
        msg.reason = self.status_reason
        msg.cause = int(self.status_cause)
        r = self.run
        msg.run_id = r.run_id if r is not None else self.last_run.get("run_id", "")
        if r is not None:
            msg.bench_time = r.ctl.k * self.dt
            msg.samples = r.ctl.tally.produced
            msg.deadline_misses = r.ctl.tally.deadline_misses
        else:
            msg.bench_time = float(self.last_run.get("bench_time_s", 0.0))
            msg.samples = int(self.last_run.get("samples", 0))
            msg.deadline_misses = int(self.last_run.get("deadline_misses", 0))
        msg.sequence_gaps = self.cmd_counts.gaps + self.circuit_counts.gaps
        self.status_pub.publish(msg)

    def on_actuator_status(self, msg: RigStatus) -> None:
        if msg.state == RigStatus.STATE_RUNNING and msg.run_id:
            self.run_id = msg.run_id
            if self.run is not None and self.run.run_id != msg.run_id:
                self.run.run_id = msg.run_id  # the status may trail the run's first command

    def on_circuit_status(self, msg: RigStatus) -> None:
        """The circuit model's guard tripped: the drive goes off now, the run to rest."""
        run = self.run
        if run is not None and msg.state == RigStatus.STATE_FAULT and msg.run_id == run.run_id:
            kind = StopCause.received(msg.cause, StopCause.CIRCUIT_ERROR)
            self.report_fault(run.ctl.raise_fault(kind, f"circuit model: {msg.reason}", now=time.perf_counter()))

    # ------------------------------------------------------------------ inputs
    def on_circuit_liveliness(self, info: Any) -> None:
        alive = int(info.alive_count) > 0
        if self.circuit_alive and not alive:
            self.circuit_lost = time.perf_counter()
        self.circuit_alive = alive
        if not alive:
            self.watch()  # decide now rather than at the next watchdog tick

    def on_command(self, msg: ActuatorCommand) -> None:
        if self.lifecycle != "active" or self.model is None:
            return
        seq = int(msg.seq)
        if rig_control.starts_run(seq, int(msg.phase)):
            if self.run is not None:
                self.end_run(self.run.ctl.superseded())
            for c in (self.cmd_counts, self.circuit_counts, self.sample_counts):
                c.reset()
            self.cmd_counts.seen(seq)
            self.start_run(float(msg.displacement))
            return
        run = self.run
        if run is None:
            return  # a stale command of a finished run
        self.cmd_counts.seen(seq)
        run.ctl.command(seq, float(msg.displacement), int(msg.phase), now=time.perf_counter())
        if self.mode == "lockstep":
            self.try_step()

    def on_circuit(self, msg: CircuitState) -> None:
        run = self.run
        if run is None:
            return
        seq = int(msg.seq)
        self.circuit_counts.seen(seq)
        run.ctl.circuit(seq, float(msg.current), now=time.perf_counter())
        if self.mode == "lockstep":
            self.try_step()

    # ------------------------------------------------------------------ the run
    def start_run(self, z0: float) -> None:
        assert self.model is not None
        state = hil.rig_start(self.model, z0)
        mode: rig_control.RigMode = "realtime" if self.mode == "realtime" else "lockstep"
        ctl = rig_control.RigRun(self.timing, mode, now=time.perf_counter(), wall=time.time(), z0=z0)
        self.run = _Run(self.run_id or "run", state, self.sensors.generator(), self.sensors.port_generator(), ctl)
        self.set_status(RigStatus.STATE_RUNNING, "")
        self.produce(z0)

    def produce(self, command: float) -> None:
        """Read the sensors at the current sample with ``command`` acting, and publish."""
        run, model = self.run, self.model
        assert run is not None and model is not None
        y, run.state = hil.rig_output(model, run.state, command)
        r = self.sensors.apply_one(y, run.rng.standard_normal(3))
        k = run.state.k
        msg = self._sample_msg  # reused: publish() serialises it at once
        stamp = run.ctl.wall0 + k * self.dt  # acquisition time on the bench clock
        msg.header.stamp.sec = int(stamp)
        msg.header.stamp.nanosec = int((stamp % 1.0) * 1e9)
        msg.seq = k
        msg.body_acc[0], msg.working_space[0], msg.tyre_load[0] = r[0], r[1], r[2]
        msg.relative_velocity[0], msg.actuator_disp[0] = r[3], r[4]
        over = rig_control.load_limit_reason(r[2], self.static_load, self.load_limit)
        if over is not None:  # the load channel's limit detector: drive off, FAULT, the actuator ramps to rest
            self.report_fault(run.ctl.raise_fault(StopCause.LOAD_LIMIT, over, now=time.perf_counter()))
        t_write = time.perf_counter()
        run.ctl.published(t_write)
        self.signals_pub.publish(msg)
        if self.port_pub is not None:
            port = self._port_msg
            port.header.stamp = msg.header.stamp
            port.seq = k
            volts, amps = hil.rig_port(model, run.state)
            port.voltage[0], port.current[0] = self.sensors.apply_port_one(volts, amps, run.port_rng.standard_normal(2))
            self.port_pub.publish(port)
        run.ctl.wrote(time.perf_counter() - t_write)
        self.sample_counts.seen(k)

    def apply(self, step: rig_control.Step) -> bool:
        """Act on a step of the run control; False once the run has ended."""
        run, model = self.run, self.model
        assert run is not None and model is not None
        self.report_fault(step.fault)
        run.state = hil.rig_advance(model, run.state, step.current)
        if step.done:
            self.end_run(run.ctl.end())
            return False
        if step.ramping_down:
            self.set_status(RigStatus.STATE_RAMPING_DOWN, "actuator ramping to rest")
        self.produce(step.command)
        return True

    def try_step(self) -> None:
        """Lockstep: step as far as the inputs that have arrived allow."""
        run = self.run
        if run is None:
            return
        while (step := run.ctl.step()) is not None and self.apply(step):
            pass

    def report_fault(self, fault: rig_control.Fault | None) -> None:
        """A fault the run control raised: the drive off, its pending commands dropped; FAULT."""
        run = self.run
        if run is None or fault is None:
            return
        run.state = hil.rig_drive_off(run.state)  # a switched-off drive applies nothing it was given
        self.get_logger().error(fault.reason)
        self.set_status(RigStatus.STATE_FAULT, fault.reason, fault.kind)

    def watch(self) -> None:
        """Lockstep input watchdog (realtime mode watches inside its loop).

        A circuit state is missing when it is ``circuit_timeout`` late and the circuit model is
        not alive (DDS liveliness, parameter ``liveliness_lease``), or ``stall_timeout`` late at all.
        """
        run = self.run
        if run is None or self.mode != "lockstep":
            self.check_connected()
            return
        alarm = run.ctl.watch(time.perf_counter(), circuit_alive=self.circuit_alive, lost_at=self.circuit_lost)
        if alarm is None:
            return
        self.report_fault(alarm.fault)
        if alarm.end:
            self.end_run(run.ctl.end())
        else:
            self.try_step()

    def check_connected(self) -> None:
        """Between runs, show what :func:`fosusp_core.rig_control.arming` makes of the graph:
        ARMED once the loop is wired, the last run's outcome while it stays wired, else IDLE."""
        if self.lifecycle != "active" or self.run is not None:
            return  # no graph queries during a run: its status is the run's
        infos = self.get_subscriptions_info_by_topic(SAMPLES_TOPIC)
        decided = rig_control.arming(
            self.status_state,
            expected_readers={n.strip() for n in self.params.s("expected_readers").split(",") if n.strip()},
            readers=[owner_name(i.node_name) for i in infos],
            matched=self.signals_pub.get_subscription_count(),
            command_writers=self._subs[0].get_publisher_count(),
            circuit_writers=self._subs[1].get_publisher_count(),
        )
        if decided is not None:
            self.set_status(*decided)

    def end_run(self, end: rig_control.RunEnd) -> None:
        """The run has ended as ``end`` says (from its run control): summary, then its last status."""
        run, model = self.run, self.model
        if run is None:
            return
        self.run = None
        limit = run.state.drive_limit
        if limit.clamps and model is not None:  # not a fault (the lab's drive clamps too): said, and counted below
            self.get_logger().warning(
                f"run {run.run_id}: the drive current was clamped at ±{model.current_limit.limit:g} A on "
                f"{limit.clamps} of {limit.samples} samples (largest asked {limit.peak:.4g} A)"
            )
        summary = {
            "node": "sim_rig",
            "run_id": run.run_id,
            "suspension": self.car_name,
            "mode": self.mode,
            ELECTRICAL_KEY: self.params.s("electrical"),  # how the network acted: the record's readers decide on it
            # The drive's current limit over the run (no limit and no samples with a built network).
            DRIVE_LIMIT_KEY: limit_summary(model.current_limit if model else NO_LIMIT, limit),
            "executor": self.executor_kind,
            "outcome": end.outcome,
            "reason": end.reason,
            "cause": end.cause.label,
            **run.ctl.summary(time.perf_counter()),
            "sequence_gaps": {"command": self.cmd_counts.gaps, "circuit_state": self.circuit_counts.gaps},
            "missed_samples": {
                "command": self.cmd_counts.missed_samples,
                "circuit_state": self.circuit_counts.missed_samples,
            },
        }
        self.last_run = summary
        self.publish_summary(run.run_id, summary)
        self.set_status(end.state, end.reason or "finished", end.cause)

    # ------------------------------------------------------------------ realtime loop
    def spin(self, executor: Executor, stopping: Callable[[], bool]) -> None:
        while not stopping():
            run = self.run
            if self.mode != "realtime" or run is None:
                executor.spin_once(timeout_sec=0.05)
                continue
            deadline = run.ctl.deadline
            while not stopping():
                wait = run.ctl.blocking_wait(time.perf_counter())
                if wait <= 0.0:
                    break
                executor.spin_once(timeout_sec=wait)
            # Poll to the tick: callbacks that arrive now still count for this cycle.
            while time.perf_counter() < deadline and self.run is run:
                executor.spin_once(timeout_sec=0.0)
            if self.run is run and run.ctl.active:
                self.tick()

    def tick(self) -> None:
        """Realtime: step ``k -> k+1`` with whatever has arrived by the tick."""
        run = self.run
        assert run is not None
        step = run.ctl.tick(time.perf_counter())
        if step is not None and self.apply(step):
            self.sample_counts.deadline_misses = run.ctl.tally.deadline_misses


def main(argv: list[str] | None = None) -> int:
    return run_node(SimRigNode, argv)


if __name__ == "__main__":
    sys.exit(main())
