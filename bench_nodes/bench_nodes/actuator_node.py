"""actuator_node: the run controller. Streams a checked road profile as displacement commands.

Nothing else on the graph can move the actuator: it takes run specifications (a road
definition or a profile file, :func:`fosusp_core.run_spec.run_spec_from_dict`) through its
``start_run`` service, never setpoints. Every run is planned before anything moves
(:meth:`fosusp_core.run_spec.RunSpec.plan`, the call a campaign's check makes too:
:func:`fosusp_core.actuation.plan_run`, cosine ramp-in and ramp-out, stroke, velocity,
acceleration and e-stop travel checked sample by sample); an unsafe profile is refused with the
first offending time and value and the quantity's peak. While it streams, each command comes from
:func:`fosusp_core.actuation.next_command`, which also makes every stop smooth (raised-cosine
velocity decay within ``limits.stop_time``): e-stop, stop request, rig fault, lost feedback.

Pacing (:class:`fosusp_core.pacing.CommandPacer`, which decides what to send when, given the
time and the samples): command ``k + 1 + lead`` is sent when sample ``k`` of the run has arrived on
``/rig/daq/samples`` (the rig's clock paces the run in both modes; the rig plays commands by
sequence number). The samples are taken every ``poll_period`` (a
:class:`~bench_nodes.polled.PolledSubscription`), not one wake-up each: the lead covers the
wait, and the loop keeps the CPU. ``k`` counts from the run's first sample, so a continuous
acquisition (the cDAQ, whose sample numbers run on from activation) paces the same way. The lead
(parameter ``lead``, a few samples) takes the actuator off the loop's critical path: the rig then
waits for the circuit model only, and in realtime a command is there before its tick even when
this node is a little late. A stop starts at the first command not yet sent, so it reaches the
tyre patch at most ``lead`` samples later. The samples are also the watchdog's feedback: none for
``watchdog_timeout`` stops the run, then on the node's own clock.

Limits: from the bench file when ``bench`` names one (the lab: ``limits`` of
``config/bench_cdaq9188.yaml``, the same the NI-DAQmx backend's own stop uses; giving ``limits.*``
as well is refused, since one of the two would be silently ignored), else from the ``limits.*``
parameters (simulation).

Interlock (:mod:`fosusp_core.interlock`, which decides on the facts this node gathers): a run
is accepted only while the DAQ reports ARMED (acquiring) on ``/rig/daq/status`` and the rig is
ready on ``rig_status_topic`` (``/rig/status`` from the simulated rig; the hardware bring-up
points it at ``/rig/daq/status`` too, since there the DAQ's AO is what plays the commands). Ready
is ARMED, or the outcome of the rig's last run (FINISHED or FAULT), which the rig shows until the
next run starts and only while its loop is wired: a campaign plays run after run on one graph and
goes on after a failed one. IDLE, RUNNING, RAMPING_DOWN and ESTOP are refused. The DAQ leaving
ARMED during a run stops the run (a FAULT), as does a FAULT of this run from the rig or the
circuit model. On the lab the DAQ's FAULT of this run with cause ``LOAD_LIMIT`` (its load limit
check; it goes on acquiring) stops it as the rig's would, and counts as acquiring for the next
run (:func:`fosusp_core.interlock.daq_acquiring`).

Services: ``/rig/actuator/start_run`` (StartRun), ``/rig/actuator/stop_run`` (StopRun),
``/rig/actuator/estop`` (EStop). Topics: publishes ``/rig/actuator/command``,
``/rig/actuator/status`` (the run's state, id and outcome); subscribes ``/rig/daq/samples``,
``/rig/status``. At the end of a run it publishes its summary on ``/rig/run/summary`` (the
commands themselves are in the run's bag, from ``/rig/actuator/command``), with its own ramps
(``default_ramps_s``), which a run spec without ramps was played with.
"""

from __future__ import annotations

import importlib
import sys
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import (
    ACTUATOR_PARAMS,
    COMMAND_TOPIC,
    DEFAULT_RAMPS_KEY,
    ESTOP_SERVICE,
    IDLE_STATUS_PERIOD_S,
    RUN_STATUS_TOPIC,
    SAMPLES_TOPIC,
    START_RUN_SERVICE,
    STOP_RUN_SERVICE,
    Refusal,
    StopCause,
)
from fosusp_core.errors import FosuspError
from fosusp_interfaces.msg import ActuatorCommand, DaqSamples, RigStatus
from fosusp_interfaces.srv import EStop, StartRun, StopRun

from bench_nodes.backends.protocol import DAQ_STATUS_TOPIC
from bench_nodes.diagnostics import HealthCounters, watchdog_state
from bench_nodes.polled import PolledSubscription
from bench_nodes.qos import COMMAND, SENSOR, STATUS
from bench_nodes.runtime import CIRCUIT_STATUS_TOPIC, BenchNode, run_node
from fosusp_core import actuation, interlock, pacing, run_spec

if TYPE_CHECKING:
    from collections.abc import Mapping

__all__ = ["ActuatorNode", "main"]


@dataclass
class _Stream:
    """A run in progress: its id and profile, its pacer (what to send, and when), and the ramps
    [s] the actuator planned it with where its spec gives none."""

    run_id: str
    description: str
    pacer: pacing.CommandPacer
    default_ramps: tuple[float, float]

    @property
    def state(self) -> actuation.StreamState:
        return self.pacer.state

    @property
    def plan(self) -> actuation.CommandPlan:
        return self.pacer.plan

    @property
    def stop_reason(self) -> str:
        return self.pacer.stop_reason

    @property
    def outcome(self) -> int:
        return int(self.pacer.outcome)

    @property
    def seq0(self) -> int | None:
        return self.pacer.seq0


class ActuatorNode(BenchNode):
    """The actuator / run-control node (see the module notes)."""

    def __init__(self) -> None:
        super().__init__("actuator")
        p = self.params
        p.declare_all(ACTUATOR_PARAMS)
        self.feedback = HealthCounters("feedback")
        self.counters.append(self.feedback)
        self.stream: _Stream | None = None
        self.rig_state = RigStatus.STATE_IDLE
        self.rig_reason = ""
        self.status_seq = 0
        self.last_status: tuple[int, str, str, int, int] = (RigStatus.STATE_IDLE, "", "", 0, StopCause.NONE)
        self.cmd_pub = self.create_publisher(ActuatorCommand, COMMAND_TOPIC, COMMAND)
        self.status_pub = self.create_publisher(RigStatus, RUN_STATUS_TOPIC, STATUS)
        self.create_subscription(RigStatus, p.s("rig_status_topic"), self.on_rig_status, STATUS)
        self.daq_state = RigStatus.STATE_IDLE
        self.daq_reason = "no status from the DAQ yet"
        self.daq_cause: int = StopCause.NONE
        self.create_subscription(RigStatus, DAQ_STATUS_TOPIC, self.on_daq_status, STATUS)
        self.create_subscription(RigStatus, CIRCUIT_STATUS_TOPIC, self.on_circuit_status, STATUS)
        self.limits_source = ""
        self.create_service(StartRun, START_RUN_SERVICE, self.on_start_run)
        self.create_service(StopRun, STOP_RUN_SERVICE, self.on_stop_run)
        self.create_service(EStop, ESTOP_SERVICE, self.on_estop)
        self.create_timer(0.005, self.watchdog)
        self._status_period = p.f("status_period")
        # A run's road is filtered with scipy.signal, a second to import: imported beside the
        # other nodes' bring-up, not once the first run is asked for.
        threading.Thread(target=importlib.import_module, args=("scipy.signal",), daemon=True).start()
        self._status_at = 0.0  # when the status last went out (monotonic) [s]
        # Ticks at a quarter of the shortest period allowed: a repeat is about one tick (25 ms) late.
        lo = next(s.lo for s in ACTUATOR_PARAMS if s.name == "status_period") or 0.1
        self.create_timer(lo / 4, self._status_tick)
        self._samples_sub: PolledSubscription[DaqSamples] | None = None
        self.sample_period: float | None = None
        """The sample period of the DAQ's last samples [s]: runs start only at the planned rate."""
        self._poll_timer: Any = None
        self._pace_timer: object | None = None

    # ------------------------------------------------------------------ lifecycle
    def configure(self) -> None:
        p = self.params
        self.fs = p.f("rate_hz")
        self.limits, self.limits_source = self._load_limits()
        self.watchdog_timeout = p.f("watchdog_timeout")
        self.lead = p.i("lead")
        self._status_period = p.f("status_period")

    def _load_limits(self) -> tuple[actuation.ActuatorLimits, str]:
        p = self.params
        bench = p.s("bench").strip()
        if not bench:
            limits = actuation.ActuatorLimits(
                stroke=p.f("limits.stroke"),
                velocity=p.f("limits.velocity"),
                acceleration=p.f("limits.acceleration"),
                stop_time=p.f("limits.stop_time"),
            )
            return limits, "parameters"
        from bench_nodes.backends.bench_file import BenchFileError, load_bench

        names = ("limits.stroke", "limits.velocity", "limits.acceleration", "limits.stop_time")
        given = [n for n in names if p.given(n)]
        if given:
            raise BenchFileError(
                f"{given[0]} is given and so is bench = {bench}: the bench file's limits apply; "
                "give one of the two (remove limits.* or bench)"
            )
        config = load_bench(bench, rate_hz=self.fs, who="the actuator")
        return config.limits, f"bench {config.source}"

    def activate(self) -> None:
        # Polled, not served per sample: the pacing only needs to see the samples well within
        # `lead` of them, and a wake-up per sample costs the loop's CPU (bench_nodes.polled).
        # Made at activation, after every node has configured, so the circuit model's reader
        # (made at its configure) is matched before this one: the rig's writer serves its
        # readers in the order they matched, and the loop's reader goes first.
        self._samples_sub = PolledSubscription(self, DaqSamples, SAMPLES_TOPIC, SENSOR)
        self._poll_timer = self.create_timer(self.params.f("poll_period"), self.poll)
        lim = self.limits
        self.get_logger().info(
            f"active: limits ({self.limits_source}) stroke {lim.stroke:g} m, velocity {lim.velocity:g} m/s, "
            f"acceleration {lim.acceleration:g} m/s^2, stop within {lim.stop_time:g} s; commands {self.lead} "
            f"samples ahead, paced every {1e3 * self.params.f('poll_period'):g} ms"
        )

    def deactivate(self) -> None:
        s = self.stream
        if s is not None:
            # Deactivate brings the actuator to rest now: the whole smooth stop is sent at once
            # (the rig plays commands by sequence number, so it still steps through every one).
            self.request_stop("deactivated during the run", RigStatus.STATE_FAULT, StopCause.DEACTIVATED)
            self.send(s.pacer.drain())
        self._stop_polling()

    def cleanup(self) -> None:
        self._stop_polling()

    def _stop_polling(self) -> None:
        if self._poll_timer is not None:
            self.destroy_timer(self._poll_timer)
            self._poll_timer = None
        if self._samples_sub is not None:
            self._samples_sub.destroy()
            self._samples_sub = None

    def diagnostic_values(self) -> Mapping[str, str]:
        s = self.stream
        out = {"lifecycle": self.lifecycle, "run_id": s.run_id if s else "", "rig_state": str(self.rig_state)}
        if s is not None:
            out["bench_time_s"] = f"{s.state.index / self.fs:.3f}"
            out["planned_s"] = f"{s.plan.duration:.3f}"
        quiet = s.pacer.quiet(time.monotonic()) if s is not None else 0.0
        timeout = getattr(self, "watchdog_timeout", 0.0)
        out["watchdog"] = watchdog_state(s is not None, quiet, timeout, s is not None and s.pacer.self_paced)
        if s is not None:
            out["watchdog.quiet_s"] = f"{quiet:.3f}"
        acquiring = interlock.daq_acquiring(self.daq_state, self.daq_cause)
        out["interlock"] = "daq acquiring" if acquiring else f"daq not acquiring: {self.daq_reason}"
        if self.limits_source:
            out["limits.source"] = self.limits_source
            if s is not None:
                peak_z, peak_v, peak_a = s.pacer.peaks
                margins = actuation.limit_margins(peak_z, peak_v, peak_a, self.limits)
                out.update({f"limit_margin.{k}": f"{v:.4f}" for k, v in margins.items()})
        return out

    # ------------------------------------------------------------------ status
    def publish_status(self, state: int, reason: str, run_id: str, samples: int, cause: int = StopCause.NONE) -> None:
        self.last_status = (state, reason, run_id, samples, cause)
        msg = RigStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        self.status_seq += 1
        msg.seq = self.status_seq
        msg.state, msg.reason, msg.run_id, msg.samples = state, reason, run_id, samples
        msg.cause = int(cause)
        s = self.stream
        msg.bench_time = s.state.index / self.fs if s is not None else samples / getattr(self, "fs", 1000.0)
        msg.sequence_gaps = self.feedback.gaps
        self.status_pub.publish(msg)
        self._status_at = time.monotonic()

    def _status_tick(self) -> None:
        """The status again once it is ``status_period`` old during a run, ``IDLE_STATUS_PERIOD_S`` between runs."""
        period = self._status_period if self.stream is not None else IDLE_STATUS_PERIOD_S
        if time.monotonic() - self._status_at >= period:
            self.republish_status()

    def republish_status(self) -> None:
        s = self.stream
        if s is not None:
            state = RigStatus.STATE_RAMPING_DOWN if s.stop_reason else RigStatus.STATE_RUNNING
            self.publish_status(state, s.stop_reason, s.run_id, s.state.index, s.pacer.cause)
        else:
            self.publish_status(*self.last_status)

    def on_rig_status(self, msg: RigStatus) -> None:
        self.rig_state, self.rig_reason = int(msg.state), str(msg.reason)
        self._stop_on("rig", msg)

    def on_circuit_status(self, msg: RigStatus) -> None:
        """The circuit model's passivity guard stops this run (on the lab's graph as in simulation)."""
        self._stop_on("circuit", msg)

    def on_daq_status(self, msg: RigStatus) -> None:
        self.daq_state, self.daq_reason = int(msg.state), str(msg.reason) or "no reason given"
        self.daq_cause = int(msg.cause)
        self._stop_on("daq", msg)

    def _stop_on(self, source: interlock.StatusSource, msg: RigStatus) -> None:
        s = self.stream
        order = interlock.status_stop(
            source,
            state=int(msg.state),
            reason=str(msg.reason),
            cause=int(msg.cause),
            run_id=str(msg.run_id),
            current_run=s.run_id if s is not None else None,
        )
        if order is not None:
            self.request_stop(order.reason, order.outcome, order.cause)

    # ------------------------------------------------------------------ services
    def on_start_run(self, req: StartRun.Request, resp: StartRun.Response) -> StartRun.Response:
        resp.accepted, resp.duration = False, 0.0
        refusal = self._refusal(req.run_id or "run")
        if refusal is not None:
            resp.code, resp.message = int(refusal[0]), refusal[1]
            return resp
        run_id = req.run_id or time.strftime("run-%Y%m%d-%H%M%S")
        try:
            spec = run_spec.run_spec_from_yaml(req.spec_yaml)
            p = self.params
            ramps = (p.f("ramp_in"), p.f("ramp_out"))
            profile, plan = spec.plan(self.fs, self.limits, ramp_in=ramps[0], ramp_out=ramps[1])
        except actuation.UnsafeProfileError as e:
            resp.code, resp.message = int(Refusal.UNSAFE_PROFILE), str(e)
            self.get_logger().warning(f"run {run_id}: {e}")
            return resp
        except (FosuspError, ValueError, KeyError) as e:  # a YamlError is a ValueError
            resp.code, resp.message = int(Refusal.BAD_SPEC), f"refused: bad run spec: {e}"
            return resp
        resp.accepted, resp.duration, resp.code = True, plan.duration, int(Refusal.ACCEPTED)
        resp.message = f"run {run_id}: {profile.description}, {plan.duration:g} s planned"
        # Logged before command 0 starts the rig's clock: a log call took 35 ms here once
        # (console, file and /rosout), and after command 0 that is 35 ms of commands not sent.
        self.get_logger().info(resp.message)
        pacer = pacing.CommandPacer(
            plan, lead=self.lead, watchdog_timeout=self.watchdog_timeout, now=time.monotonic(), wall=time.time()
        )
        self.stream = _Stream(run_id, profile.description, pacer, ramps)
        self.feedback.reset()
        self.publish_status(RigStatus.STATE_RUNNING, "", run_id, 0)
        self.send(pacer.start())  # command 0 (the rig starts the run on it) and the lead
        return resp

    def _refusal(self, run_id: str) -> tuple[Refusal, str] | None:
        """Why no run can start now (code and one line), or None."""
        return interlock.start_refusal(
            lifecycle=self.lifecycle,
            run_in_progress=self.stream.run_id if self.stream is not None else None,
            daq_state=self.daq_state,
            daq_reason=self.daq_reason,
            rig_state=self.rig_state,
            rig_reason=self.rig_reason,
            command_readers=self.cmd_pub.get_subscription_count(),
            run_id=run_id,
            sample_period=self.sample_period,
            rate_hz=self.fs,
            daq_cause=self.daq_cause,
        )

    def on_stop_run(self, req: StopRun.Request, resp: StopRun.Response) -> StopRun.Response:
        if self.stream is None:
            resp.accepted, resp.message = False, "no run in progress"
            return resp
        reason = f"stopped on request: {req.reason or 'no reason given'}"
        self.request_stop(reason, RigStatus.STATE_FINISHED, StopCause.STOP_REQUEST)
        resp.accepted, resp.message = True, "ramping to rest"
        return resp

    def on_estop(self, req: EStop.Request, resp: EStop.Response) -> EStop.Response:
        s = self.stream
        resp.accepted = True
        if s is None:
            resp.message, resp.rest_within = "no run in progress: the actuator is at rest", 0.0
            return resp
        self.request_stop(f"e-stop: {req.reason or 'no reason given'}", RigStatus.STATE_ESTOP, StopCause.ESTOP)
        resp.rest_within = actuation.stop_duration(s.state.v, self.limits)
        resp.message = f"stopping from sample {s.state.index}, at rest within {resp.rest_within:.3f} s"
        return resp

    # ------------------------------------------------------------------ streaming
    def request_stop(self, reason: str, outcome: int, cause: int) -> None:
        """Stop the run smoothly, ending in ``outcome`` (RunState) for ``cause`` (StopCause)."""
        s = self.stream
        if s is not None and s.pacer.request_stop(reason, outcome, cause=cause, now=time.monotonic()):
            self._announce_stop(s, reason)

    def _announce_stop(self, s: _Stream, reason: str) -> None:
        self.get_logger().warning(f"run {s.run_id}: {reason}")
        self.publish_status(RigStatus.STATE_RAMPING_DOWN, reason, s.run_id, s.state.index, s.pacer.cause)

    def send(self, commands: list[actuation.Command]) -> None:
        """Publish the commands the pacer released, in order; the DONE command ends the run."""
        s = self.stream
        assert s is not None
        for cmd in commands:
            msg = ActuatorCommand()
            due = s.pacer.due_wall(cmd.index)
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(due), int((due % 1.0) * 1e9)
            msg.seq = cmd.index
            msg.displacement, msg.velocity, msg.acceleration = cmd.z, cmd.v, cmd.a
            msg.phase = cmd.phase
            self.cmd_pub.publish(msg)
            if cmd.phase == actuation.PHASE_DONE:
                self.end_run()

    def poll(self) -> None:
        """Take the samples received since the last poll, oldest first."""
        if self._samples_sub is not None:
            for msg in self._samples_sub.take():
                self.on_samples(msg)

    def on_samples(self, msg: DaqSamples) -> None:
        s = self.stream
        first, count = int(msg.seq), len(msg.actuator_disp)
        if first == 0:
            self.feedback.reset()
        self.feedback.seen(first, count)
        if msg.sample_period != self.sample_period:
            self.sample_period = float(msg.sample_period)
            mismatch = interlock.rate_mismatch(self.sample_period, self.fs)
            if mismatch is not None:  # the rig plays these commands at another rate than checked
                self.get_logger().error(mismatch)
                self.request_stop(mismatch, RigStatus.STATE_FAULT, StopCause.RATE_MISMATCH)
        if s is not None:
            self.send(s.pacer.on_samples(first, count, now=time.monotonic()))

    def watchdog(self) -> None:
        s = self.stream
        if s is None:
            return
        trip = s.pacer.watchdog(time.monotonic())
        if trip is None:
            return
        if trip.stopping:
            self._announce_stop(s, trip.reason)
        # Nothing paces the stream any more: play the stop on this node's own clock.
        self._pace_timer = self.create_timer(1.0 / self.fs, self._self_paced)

    def _self_paced(self) -> None:
        s = self.stream
        if s is not None:
            cmd = s.pacer.next()
            self.send([cmd] if cmd is not None else [])
        if self.stream is None and self._pace_timer is not None:
            self.destroy_timer(self._pace_timer)  # type: ignore[arg-type]
            self._pace_timer = None

    def end_run(self) -> None:
        s = self.stream
        assert s is not None
        self.stream = None
        outcome = int(s.pacer.final_state)
        summary = s.pacer.summary(time.monotonic())
        reason = s.pacer.stop_reason or "finished"
        commands = s.pacer.done_index if s.pacer.done_index is not None else s.state.index
        self.publish_summary(
            s.run_id,
            {
                "node": "actuator",
                "run_id": s.run_id,
                "profile": s.description,
                DEFAULT_RAMPS_KEY: list(s.default_ramps),  # what a spec without ramps was played with
                **summary,
                "limits": {
                    "stroke_m": self.limits.stroke,
                    "velocity_m_s": self.limits.velocity,
                    "acceleration_m_s2": self.limits.acceleration,
                    "stop_time_s": self.limits.stop_time,
                },
                "sequence_gaps": {"feedback": self.feedback.gaps},
                "missed_samples": {"feedback": self.feedback.missed_samples},
            },
        )
        self.publish_status(outcome, reason, s.run_id, commands, s.pacer.cause)
        self.get_logger().info(f"run {s.run_id}: {reason} after {commands} commands")


def main(argv: list[str] | None = None) -> int:
    return run_node(ActuatorNode, argv)


if __name__ == "__main__":
    sys.exit(main())
