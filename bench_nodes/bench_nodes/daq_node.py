"""daq_node: the bench's acquisition: ``/rig/daq/samples``, its health and each run's record.

The backend (parameter ``backend``, see :mod:`bench_nodes.backends.protocol`) is chosen at
bring-up: ``sim`` reads the simulated rig's samples, ``nidaqmx`` runs the lab's cDAQ-9188 from
the bench file named by ``bench``. The node has no branch on which one it is; it asks the
backend what it can do:

- ``publishes``: the backend's samples are not on the bus yet (the cDAQ); each block is
  published as soon as it is handed over (the closed loop waits for it). The simulated rig's
  samples are already there.
- :class:`~bench_nodes.backends.protocol.PumpedBackend` (the cDAQ's producer thread queues
  blocks): a timer (``poll_period``) takes them off on this node's executor, so publishing and
  the run record stay on one thread.
- :class:`~bench_nodes.backends.protocol.OutputBackend` (the cDAQ's NI 9263): the node
  subscribes to ``/rig/actuator/command`` (displacement) and ``/rig/circuit/state`` (the motor
  drive's current in emulate mode, 0 A in monitor mode) and writes each command as an
  :class:`~bench_nodes.backends.protocol.OutputSample` with the latest current. The AO lives
  here because AI and AO share one start trigger on one device. With ``drive_current`` false
  the current output is held at 0 A whatever the circuit model says: another device drives the
  drive (the bench file's hardware-timed single-point ``emulation:`` loop, run by the circuit
  model), and only one path may.
- The load limit (:class:`~bench_nodes.backends.protocol.LoadLimitedBackend`: the bench file's
  ``limits.load``): every sample of a run's ``tyre_load`` is checked against it
  (:mod:`fosusp_core.load_watch`, with :func:`fosusp_core.rig_control.load_limit_reason`, the
  simulated rig's own check), the static wheel load taken from the strut's quarter car
  (``suspension``). The first crossing faults the run: the current output goes to 0 A until the
  next run (the drive off), and the status turns FAULT with cause ``LOAD_LIMIT`` naming the run;
  the acquisition and the AO go on, so the actuator ramps to rest. The status shows that outcome
  until the next run starts (then ARMED), as a rig shows its last run's.
- The measured network port: when the backend publishes and its blocks carry
  :data:`~bench_nodes.backends.protocol.PORT_CHANNELS` (the bench file has ``port_voltage`` and
  ``port_current``), each block also goes out as a PortSamples on ``/rig/daq/port``, with the
  block's sequence number, stamp and sample period.

Lifecycle: configure opens and configures the device, activate starts the acquisition, deactivate
stops it (a moving AO command is brought to rest first), cleanup closes it. A backend error in a
transition fails it with one line (``[kind] message``, :func:`bench_nodes.runtime.error_line`); a
fault during acquisition (latched by the backend's thread, raised by ``pump`` or ``write``) ends
the activation through the lifecycle's error processing (:meth:`BenchNode.fail_active`). The
acquisition state is on ``/rig/daq/status`` (ARMED while acquiring, IDLE, FAULT with the line):
the actuator accepts no run unless it is ARMED. The status also says how far the run is: its
``run_id``, ``samples`` (the run's so far, as its record counts them: from the run's start, and
for a backend that numbers on, no more than the run had once its end is reported;
:func:`fosusp_core.run_tally.tally_count`) and ``bench_time`` (those samples' time [s]). It goes out
on every change (a run's start resets the count; a run's record settled gives its final count,
which the status keeps until the next run's start, as a rig shows its last run's) and every
``status_period`` during a run: on the lab's graph, which has no rig status, it is the run's
progress in samples.

The node counts rate and sequence gaps (``/diagnostics``, with the backend's counters: dropped
blocks and overruns, AO samples, command gaps), counts the run's samples and, when the actuator
reports the run's end on ``/rig/actuator/status`` (with the number of commands it sent), publishes
its summary on ``/rig/run/summary`` (the samples themselves are in the run's bag); a backend that
describes its acquisition (:class:`~bench_nodes.backends.protocol.DescribedBackend`: the cDAQ's
channel couplings, delays and clocks) adds that as ``hardware``; with an output backend it
says how the network acted on the rig (``electrical``, :data:`fosusp_core.contract.ELECTRICAL_KEY`:
``emulated`` when the circuit model's states were in emulate mode, ``built`` otherwise); an
output that commands the drive current within a limit
(:class:`~bench_nodes.backends.protocol.DriveLimitedBackend`: the bench file's
``outputs.current.limit``) adds the run's clamps of it (:data:`fosusp_core.contract.DRIVE_LIMIT_KEY`:
the limit, the clamps and samples since the run's RUNNING status). Outside a run only the newest
``IDLE_KEEP_S`` of samples is counted. A run's counts are its own: the simulated rig numbers its
samples from 0 in each run (a record that starts later lost its head), the cDAQ numbers on across
runs (``numbers_per_run`` false: the run's record starts with the first block after its start,
and ends with the samples it commanded). The summary says which (``numbers_per_run``) and the
number of the run's first sample (``first_sample``), so a reader of the bag can tell a record that
lost its head from one that numbers on. The record is a
:mod:`fosusp_core.run_tally`: the node hands it the blocks, the run and rig statuses and the
time, and publishes the tallies it settles.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import (
    CIRCUIT_STATE_TOPIC,
    COMMAND_TOPIC,
    DAQ_PARAMS,
    DRIVE_LIMIT_KEY,
    ELECTRICAL_KEY,
    RIG_STATUS_TOPIC,
    RUN_STATUS_TOPIC,
    SAMPLES_TOPIC,
    StopCause,
)
from fosusp_core.drive_limit import CurrentLimit, LimitState, limit_since, limit_summary
from fosusp_core.errors import ParameterError
from fosusp_interfaces.msg import ActuatorCommand, CircuitState, DaqSamples, PortSamples, RigStatus

from bench_nodes.backends import make_backend
from bench_nodes.backends.nidaqmx_errors import BenchFileError
from bench_nodes.backends.protocol import (
    CHANNELS,
    DAQ_STATUS_TOPIC,
    PORT_CHANNELS,
    DaqConfig,
    DescribedBackend,
    DriveLimitedBackend,
    LoadLimitedBackend,
    OutputBackend,
    OutputSample,
    PumpedBackend,
    SampleBlock,
)
from bench_nodes.backends.sim_rig import msg_from_block
from bench_nodes.diagnostics import HealthCounters, backend_values
from bench_nodes.qos import COMMAND, SENSOR, STATUS, circuit_state_qos
from bench_nodes.runtime import (
    FINAL_STATES,
    FLUSH_WAIT_S,
    PORT_TOPIC,
    BenchNode,
    load_suspension,
    run_node,
)
from fosusp_core import load_watch, run_tally

if TYPE_CHECKING:
    from collections.abc import Mapping

    from bench_nodes.backends.protocol import AcquisitionBackend

__all__ = ["DaqNode", "main", "IDLE_KEEP_S", "port_msg_from_block"]

IDLE_KEEP_S = 60.0
"""Samples kept outside a run [s of samples]. Generous on purpose: a lockstep run's first samples
may be taken before its RUNNING status when this (niced) node catches up on a backlog, and none
of a run may be dropped; the bound only matters for a continuous hardware acquisition."""


def port_msg_from_block(block: SampleBlock, frame_id: str = "rig") -> PortSamples | None:
    """The block's port channels as a PortSamples message; ``None`` unless it carries both.

    Parameters
    ----------
    block : SampleBlock
        An acquired block; its ``port_voltage`` [V] and ``port_current`` [A], if any.
    frame_id : str
        Header frame, as in :func:`bench_nodes.backends.sim_rig.msg_from_block`.

    Returns
    -------
    PortSamples or None
        Same ``seq``, stamp [ns] and ``sample_period`` [s] as the block's DaqSamples.
    """
    if not all(ch in block.data for ch in PORT_CHANNELS):
        return None
    msg = PortSamples()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(block.stamp_ns, 1_000_000_000)
    msg.header.frame_id = frame_id
    msg.seq = block.seq
    msg.sample_period = block.sample_period
    msg.voltage = block.data["port_voltage"].tolist()
    msg.current = block.data["port_current"].tolist()
    return msg


def _tally_config(*, numbers_per_run: bool) -> run_tally.TallyConfig:
    """The run record's settings: it waits ``FLUSH_WAIT_S`` and keeps ``IDLE_KEEP_S`` outside a run."""
    return run_tally.TallyConfig(
        numbers_per_run=numbers_per_run, quiet=FLUSH_WAIT_S, rig_wait=FLUSH_WAIT_S, idle_keep=IDLE_KEEP_S
    )


class DaqNode(BenchNode):
    """The acquisition node (see the module notes)."""

    def __init__(self) -> None:
        super().__init__("daq")
        p = self.params
        p.declare_all(DAQ_PARAMS)
        self._drive_current = bool(p.get("drive_current"))
        self.samples = HealthCounters("samples")
        self.counters.append(self.samples)
        self.commands = HealthCounters("commands")  # on the counters list only with an output backend
        self.backend: AcquisitionBackend | None = None
        self.pub: Any = None
        self.port_pub: Any = None
        self._out_subs: list[Any] = []
        self._pump_timer: Any = None
        self._current = 0.0  # latest motor drive current command [A]
        self._emulated = False  # the circuit model's states were in emulate mode (what drives the motor)
        self._discarded = 0  # commands that came while the AO was not running
        self._watch: load_watch.LoadWatch | None = None  # the bench's load limit detector, if it sets a limit
        self._watch_state = load_watch.LoadWatchState()
        self._drive_off = False  # the load limit tripped: 0 A until the next run
        self._limit_start = ("", LimitState())  # a run and the drive limit's state when it began
        self._cause: int = StopCause.NONE  # the cause of the status published last
        self.status_pub = self.create_publisher(RigStatus, DAQ_STATUS_TOPIC, STATUS)
        self._status_seq = 0
        self._status = (RigStatus.STATE_IDLE, "unconfigured")
        self._status_at = -math.inf  # when the status went out last (monotonic) [s]
        self._status_period = p.f("status_period")
        self._dt = 1.0 / p.f("rate_hz")  # sample period [s]
        self._shown = ("", 0)  # the last run whose record was settled, and its samples
        self.create_subscription(RigStatus, RUN_STATUS_TOPIC, self.on_run_status, STATUS)
        self.create_subscription(RigStatus, RIG_STATUS_TOPIC, self.on_rig_status, STATUS)
        self._tally_cfg = _tally_config(numbers_per_run=True)  # the backend's, kept past its cleanup
        self._tally = run_tally.tally_start(self._tally_cfg)
        self._blocks: list[SampleBlock] = []  # the blocks the run's record counts
        self.create_timer(0.05, self.flush)
        self._last_block = 0.0
        self.publish_status(RigStatus.STATE_IDLE, "unconfigured")

    def configure(self) -> None:
        p = self.params
        self._drive_current = bool(p.get("drive_current"))
        self._status_period, self._dt = p.f("status_period"), 1.0 / p.f("rate_hz")
        backend = make_backend(p.s("backend"), self)
        device = {"topic": p.s("samples_topic"), "bench": p.s("bench")}
        try:
            backend.open()
            backend.configure(DaqConfig(p.f("rate_hz"), CHANNELS, device))
            self._watch = self._load_watch(backend)
        except BaseException:
            try:
                backend.close()  # release whatever the failed configure had reserved
            except Exception as e:  # the configure error is the one to report
                self.get_logger().warning(f"while releasing after the failed configure: {e}")
            raise
        self.backend = backend
        self._tally_cfg = _tally_config(numbers_per_run=bool(backend.numbers_per_run))
        self.diag.hardware_id = backend.name
        if backend.publishes:
            self.pub = self.create_publisher(DaqSamples, SAMPLES_TOPIC, SENSOR)
            # Carries messages only if the blocks have the port channels (the bench file's inputs).
            self.port_pub = self.create_publisher(PortSamples, PORT_TOPIC, SENSOR)
        if isinstance(backend, OutputBackend):
            self.commands.reset()
            self.counters.append(self.commands)
            self._out_subs = [
                self.create_subscription(ActuatorCommand, COMMAND_TOPIC, self.on_command, COMMAND),
                self.create_subscription(
                    CircuitState, CIRCUIT_STATE_TOPIC, self.on_circuit, circuit_state_qos(p.f("liveliness_lease"))
                ),
            ]
        self.publish_status(RigStatus.STATE_IDLE, "configured")

    def _load_watch(self, backend: AcquisitionBackend) -> load_watch.LoadWatch | None:
        """The load limit detector of a bench that sets a limit, on the static load of the strut's quarter car.

        Raises
        ------
        BenchFileError
            The limit is beyond the force the bench's load channel can show with that static load.
        """
        bench = backend.load_limit if isinstance(backend, LoadLimitedBackend) else None
        self._watch_state = load_watch.LoadWatchState()
        if bench is None:
            return None
        car = load_suspension(self.params.s("suspension"))
        try:
            watch = load_watch.watch_for_bench(bench, float(car.static_wheel_load))
        except ParameterError as err:
            raise BenchFileError(f"{err} (strut {car.name})") from err
        self.get_logger().info(
            f"load limit {watch.limit:g} N on tyre_load, static wheel load {watch.static_load:.0f} N ({car.name})"
        )
        return watch

    def activate(self) -> None:
        assert self.backend is not None
        self._current = 0.0
        self._drive_off = False
        self.backend.start(self.on_block)
        self._last_block = time.monotonic()
        if isinstance(self.backend, PumpedBackend):
            self._pump_timer = self.create_timer(self.params.f("poll_period"), self.pump)
        self.publish_status(RigStatus.STATE_ARMED, "")

    def deactivate(self) -> None:
        if self._pump_timer is not None:
            self.destroy_timer(self._pump_timer)
            self._pump_timer = None
        if self.backend is not None:
            self.backend.stop()  # a moving AO command is brought to rest before the tasks stop
        if not self.fault_line:
            self.publish_status(RigStatus.STATE_IDLE, "deactivated")

    def cleanup(self) -> None:
        if self._pump_timer is not None:
            self.destroy_timer(self._pump_timer)
            self._pump_timer = None
        for sub in self._out_subs:
            self.destroy_subscription(sub)
        self._out_subs = []
        if self.commands in self.counters:
            self.counters.remove(self.commands)
        try:
            if self.backend is not None:
                self.backend.close()
        finally:
            self.backend = None
            for pub in (self.pub, self.port_pub):
                if pub is not None:
                    self.destroy_publisher(pub)
            self.pub = self.port_pub = None
        if not self.fault_line:
            self.publish_status(RigStatus.STATE_IDLE, "unconfigured")

    def on_fault(self, line: str) -> None:
        self.publish_status(RigStatus.STATE_FAULT, line, StopCause.DAQ_FAULT)

    def publish_status(self, state: int, reason: str, cause: int = StopCause.NONE, run_id: str | None = None) -> None:
        """Put the acquisition state on ``/rig/daq/status`` (the actuator's interlock) with the run's
        samples so far; ``run_id``: the run it names (default: the run counted)."""
        self._status, self._cause = (state, reason), cause
        counted, samples = self._run_count()
        msg = RigStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        self._status_seq += 1
        msg.seq = self._status_seq
        msg.state, msg.reason, msg.run_id = state, reason, counted if run_id is None else run_id
        msg.cause = int(cause)
        msg.samples = samples
        msg.bench_time = samples * self._dt
        msg.sequence_gaps = self.samples.gaps
        self.status_pub.publish(msg)
        self._status_at = time.monotonic()

    def republish_status(self) -> None:
        """The status again, as it stands (a run's new count)."""
        self.publish_status(*self._status, self._cause)

    def _run_count(self) -> tuple[str, int]:
        """The run the status tells of and its samples: the run counted, else the last one settled."""
        if self._tally.run_id:
            return self._tally.run_id, run_tally.tally_count(self._tally_cfg, self._tally)
        return self._shown

    def diagnostic_values(self) -> Mapping[str, str]:
        state = {RigStatus.STATE_ARMED: "acquiring", RigStatus.STATE_FAULT: "fault"}.get(self._status[0], "idle")
        out = {
            "lifecycle": self.lifecycle,
            "backend": self.params.s("backend"),
            "run_id": self._run_id,
            "acquisition": state,
        }
        if state == "acquiring":
            out["acquisition.quiet_s"] = f"{time.monotonic() - self._last_block:.3f}"
        if self.fault_line:
            out["fault"] = self.fault_line
        stats: dict[str, int | float | str] = self.backend.stats() if isinstance(self.backend, PumpedBackend) else {}
        out.update(backend_values(stats))
        if self._watch is not None:
            out["load_limit_n"] = f"{self._watch.limit:g}"
            out["load_limit.static_load_n"] = f"{self._watch.static_load:.0f}"
            out["load_limit.tripped"] = "yes" if self._drive_off else "no"
        if self._out_subs:
            out["commands.discarded"] = str(self._discarded)
            out["drive_current_a"] = f"{self._current:.4g}"
            out["drive_current"] = "circuit model" if self._drive_current else "held at 0 A"
        return out

    # ------------------------------------------------------------------ outputs (AO)
    def on_command(self, msg: ActuatorCommand) -> None:
        seq = int(msg.seq)
        if seq == 0:
            self.commands.reset()  # a new run: the actuator's sequence restarts
        self.commands.seen(seq)
        backend = self.backend
        if self.lifecycle != "active" or backend is None or self.fault_line or not isinstance(backend, OutputBackend):
            self._discarded += 1  # nothing may move the actuator unless the acquisition runs
            return
        try:
            backend.write(OutputSample(seq, float(msg.displacement), self._current))
        except Exception as e:
            self.fail_active(e)

    def on_circuit(self, msg: CircuitState) -> None:
        # Emulate mode: the drive follows the model's current; monitor mode drives nothing, and
        # neither does this node when another device drives the drive (drive_current false).
        emulate = int(msg.mode) == CircuitState.MODE_EMULATE
        self._emulated = emulate
        self._current = float(msg.current) if emulate and self._drive_current and not self._drive_off else 0.0

    def pump(self) -> None:
        """Take the blocks the backend's thread queued (executor side); a latched error is a fault."""
        backend = self.backend
        if backend is None or self.lifecycle != "active" or not isinstance(backend, PumpedBackend):
            return
        try:
            backend.pump()
        except Exception as e:
            self.fail_active(e)

    # ------------------------------------------------------------------ acquisition
    def on_block(self, block: SampleBlock) -> None:
        if block.seq == 0:  # a new run (or a new acquisition): sequence numbers restart
            self.samples.reset()
        if self._watch is not None:
            trip, self._watch_state = load_watch.watch_block(
                self._watch, self._watch_state, block.data["tyre_load"], seq=block.seq
            )
            if trip is not None:
                self._load_tripped(trip)
        if self.pub is not None:
            self.pub.publish(msg_from_block(block))
            port = port_msg_from_block(block) if self.port_pub is not None else None
            if port is not None:
                self.port_pub.publish(port)
        self.samples.seen(block.seq, len(block))
        self._last_block = time.monotonic()
        self._blocks.append(block)
        self._write(
            run_tally.tally_block(
                self._tally_cfg,
                self._tally,
                seq=block.seq,
                size=len(block),
                period=block.sample_period,
                now=self._last_block,
            )
        )

    def _load_tripped(self, trip: load_watch.LoadTrip) -> None:
        """The run's load went beyond the limit: the drive off now, the run faulted; the AO plays the stop."""
        self._drive_off = True
        self._current = 0.0
        self.publish_status(RigStatus.STATE_FAULT, trip.reason, StopCause.LOAD_LIMIT, run_id=trip.run_id)
        self.get_logger().warning(f"run {trip.run_id}: {trip.reason} (sample {trip.seq}); drive off")

    # ------------------------------------------------------------------ the run record
    @property
    def _run_id(self) -> str:
        """The run whose record is kept, from its RUNNING status until its record is written."""
        return self._tally.run_id

    @_run_id.setter
    def _run_id(self, run_id: str) -> None:  # a run under way, as its RUNNING status would mark it
        self._tally = dataclasses.replace(self._tally, run_id=run_id)

    @property
    def _have(self) -> int:
        """Samples the run's record holds."""
        return self._tally.samples

    def on_run_status(self, msg: RigStatus) -> None:
        if msg.state == RigStatus.STATE_RUNNING:
            begun = str(msg.run_id) != self._run_id
            self._write(run_tally.tally_begin(self._tally_cfg, self._tally, run_id=str(msg.run_id)))
            self._watch_run(str(msg.run_id))
            self._mark_drive_limit(str(msg.run_id))
            if begun:  # the count starts over
                self.republish_status()
        elif msg.state in FINAL_STATES:
            self._watch_state = load_watch.watch_end(self._watch_state, str(msg.run_id))
            # The actuator repeats its last status; the first report of the end counts.
            self._write(
                run_tally.tally_end(
                    self._tally_cfg,
                    self._tally,
                    run_id=str(msg.run_id),
                    commanded=int(msg.samples),
                    reason=str(msg.reason),
                    now=time.monotonic(),
                )
            )

    def _watch_run(self, run_id: str) -> None:
        """A run started: its load is watched; the last run's load limit FAULT gives way to ARMED."""
        if self._watch is None or run_id == self._watch_state.run_id:
            return
        self._watch_state = load_watch.watch_begin(self._watch_state, run_id)
        self._drive_off = False
        if self._cause == StopCause.LOAD_LIMIT and self.lifecycle == "active" and not self.fault_line:
            self.publish_status(RigStatus.STATE_ARMED, "")

    def on_rig_status(self, msg: RigStatus) -> None:
        if msg.state in FINAL_STATES:
            # A FAULT is reported when it is detected and again when the run ends: the count
            # only grows, and the last report is the rig's total.
            self._write(
                run_tally.tally_rig_count(
                    self._tally_cfg, self._tally, run_id=str(msg.run_id), samples=int(msg.samples), now=time.monotonic()
                )
            )

    def flush(self) -> None:
        """Write the run record once every sample the run should have is in, or the wait is over.

        Samples may trail the end-of-run report (this node is off the loop and may lag a
        lockstep run); the record is written anyway once no sample has come for
        ``FLUSH_WAIT_S``, with ``complete`` false. Without a rig count (the hardware bench, where
        samples never stop) it is written ``FLUSH_WAIT_S`` after the end once every commanded
        sample is in (:mod:`fosusp_core.run_tally`). While a run is counted, the status goes
        out again every ``status_period`` with its samples so far.
        """
        now = time.monotonic()
        self._write(run_tally.tally_poll(self._tally_cfg, self._tally, now=now))
        if self._tally.run_id and self.lifecycle == "active" and now - self._status_at >= self._status_period:
            self.republish_status()  # the run's progress

    def _write(self, step: run_tally.TallyStep) -> None:
        """Keep the tally's new state (and the blocks it counts); publish a run's record it settled, and its count."""
        tally, self._tally = step
        del self._blocks[: max(0, len(self._blocks) - self._tally.blocks)]
        if tally is None:
            return
        self._shown = (tally.run_id, tally.samples)
        self.publish_summary(
            tally.run_id,
            {
                "node": "daq",
                "run_id": tally.run_id,
                "backend": self.params.s("backend"),
                # A record of the run that starts after its first sample lost its head (records' readers check).
                "numbers_per_run": self._tally_cfg.numbers_per_run,
                "first_sample": tally.first,
                "samples": tally.samples,  # the samples themselves are in the run's bag
                "expected_samples": tally.expected,
                "commanded_samples": tally.commanded,
                "sequence_gaps": {"samples": tally.gaps},
                "missed_samples": {"samples": tally.missed},
                "complete": tally.complete,
                "run_reason": tally.reason,
                "hardware": dict(self.backend.run_info()) if isinstance(self.backend, DescribedBackend) else {},
                **self._electrical(),
                **self._drive_limit_summary(tally.run_id),
            },
        )
        self.republish_status()  # the run's final count

    def _drive_limit(self) -> tuple[CurrentLimit, LimitState] | None:
        backend = self.backend
        return backend.drive_limit() if isinstance(backend, DriveLimitedBackend) else None

    def _mark_drive_limit(self, run_id: str) -> None:
        """A run started (its first RUNNING status): where the current output's clamp count stands."""
        if run_id != self._limit_start[0]:
            now = self._drive_limit()
            self._limit_start = (run_id, now[1] if now is not None else LimitState())

    def _drive_limit_summary(self, run_id: str) -> dict[str, object]:
        """The run's share of the current output's clamps (an output that commands the drive), else nothing."""
        now = self._drive_limit()
        if now is None or run_id != self._limit_start[0]:
            return {}
        return {DRIVE_LIMIT_KEY: limit_summary(now[0], limit_since(self._limit_start[1], now[1]))}

    def _electrical(self) -> dict[str, str]:
        """How the network acted on the rig, said by the node whose output drives the motor drive
        (an output backend: the lab's cDAQ); the simulated rig says it on its graph."""
        if not isinstance(self.backend, OutputBackend):
            return {}
        return {ELECTRICAL_KEY: "emulated" if self._emulated else "built"}


def main(argv: list[str] | None = None) -> int:
    return run_node(DaqNode, argv)


if __name__ == "__main__":
    sys.exit(main())
