"""The simulated rig's run control on a fake clock: lockstep, the realtime tick, faults, statistics.

Every time is a number the test chooses (monotonic seconds); nothing sleeps or reads a clock.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fosusp_core.actuation import PHASE_DONE, PHASE_PROFILE, PHASE_STOPPING
from fosusp_core.contract import RunState, StopCause
from fosusp_core.errors import ParameterError
from fosusp_core.rig_control import (
    Alarm,
    RigRun,
    RigTiming,
    RunEnd,
    Step,
    arming,
    latency_summary,
    misses_per_second,
    starts_run,
)

DT = 1e-3
T0, WALL0 = 100.0, 1.7e9  # the run's monotonic start and its wall-clock time


def _lockstep(**timing: float) -> RigRun:
    run = RigRun(RigTiming(DT, **timing), "lockstep", now=T0, wall=WALL0, z0=0.0)  # type: ignore[arg-type]
    run.published(T0)
    return run


def _realtime(**timing: float) -> RigRun:
    run = RigRun(RigTiming(DT, **timing), "realtime", now=T0, wall=WALL0, z0=0.0)  # type: ignore[arg-type]
    run.published(T0)
    return run


def _answer_and_step(run: RigRun, now: float, current: float = 0.0, z: float = 0.0) -> Step:
    """Lockstep: the circuit state of sample k and command k + 1 arrive at ``now``; step and publish."""
    k = run.k
    run.circuit(k, current, now=now)
    run.command(k + 1, z, PHASE_PROFILE, now=now)
    step = run.step()
    assert step is not None and step.k == k
    run.published(now)
    return step


# ---------------------------------------------------------------------------- lockstep
def test_lockstep_steps_only_when_the_circuit_state_and_the_next_command_are_there() -> None:
    run = _lockstep()
    run.command(1, 0.002, PHASE_PROFILE, now=T0 + 1e-4)
    assert run.step() is None  # no circuit state for sample 0 yet
    run.command(2, 0.003, PHASE_PROFILE, now=T0 + 2e-4)
    run.circuit(0, 0.5, now=T0 + 3e-4)
    assert run.step() == Step(0, 0.5, 0.002, PHASE_PROFILE)
    assert run.k == 1
    run.published(T0 + 4e-4)
    assert run.step() is None  # command 2 is there, the circuit state of sample 1 is not
    run.circuit(1, -0.25, now=T0 + 5e-4)
    assert run.step() == Step(1, -0.25, 0.003, PHASE_PROFILE)
    run.published(T0 + 6e-4)
    run.circuit(2, 0.0, now=T0 + 7e-4)
    run.command(3, 0.003, PHASE_DONE, now=T0 + 8e-4)
    last = run.step()
    assert last is not None and last.done and last.k == 2
    assert not run.active and run.step() is None
    assert run.summary(T0 + 1e-3)["samples"] == 3


def test_a_stalled_circuit_model_faults_after_stall_timeout_and_the_rig_steps_on_drive_off() -> None:
    run = _lockstep(stall_timeout=0.5)
    _answer_and_step(run, T0 + 1e-3, current=1.0)
    t_pub = T0 + 1e-3  # sample 1 went out then; its circuit state never comes
    run.command(2, 0.004, PHASE_PROFILE, now=t_pub)
    assert run.step() is None
    assert run.watch(t_pub + 0.499, circuit_alive=True, lost_at=0.0) is None
    alarm = run.watch(t_pub + 0.501, circuit_alive=True, lost_at=0.0)
    assert alarm is not None and not alarm.end and alarm.fault is not None
    assert alarm.fault.kind is StopCause.CIRCUIT_STALLED and not alarm.fault.ends_run
    assert alarm.fault.due == t_pub and "no /rig/circuit/state for sample 1 after 501 ms" in alarm.fault.reason
    # Faulted: the rig steps on the commands alone, with no electrical force.
    step = run.step()
    assert step == Step(1, 0.0, 0.004, PHASE_PROFILE)
    run.published(t_pub + 0.502)
    run.circuit(2, 3.0, now=t_pub + 0.503)  # a late answer does not switch the drive back on
    run.command(3, 0.005, PHASE_PROFILE, now=t_pub + 0.503)
    assert run.step() == Step(2, 0.0, 0.005, PHASE_PROFILE)
    assert run.watch(t_pub + 10.0, circuit_alive=True, lost_at=0.0) is not None  # now the command is late
    fault = run.summary(t_pub + 1.0)["fault"]
    assert isinstance(fault, dict)
    assert fault["detection_latency_s"] == pytest.approx(0.501)
    assert fault["detected_wall_time"] == pytest.approx(WALL0 + (t_pub + 0.501 - T0))
    assert fault["input_due_wall_time"] == pytest.approx(WALL0 + 1e-3)


def test_a_circuit_model_that_is_not_alive_faults_after_circuit_timeout() -> None:
    run = _lockstep(circuit_timeout=0.03, stall_timeout=5.0)
    # 40 ms late but alive: waiting (a busy machine, not a dead model).
    assert run.watch(T0 + 0.04, circuit_alive=True, lost_at=0.0) is None
    assert run.watch(T0 + 0.029, circuit_alive=False, lost_at=T0 + 0.01) is None
    alarm = run.watch(T0 + 0.031, circuit_alive=False, lost_at=T0 + 0.01)
    assert alarm is not None and alarm.fault is not None
    assert alarm.fault.kind is StopCause.CIRCUIT_NOT_ALIVE
    assert "liveliness lost 21 ms ago" in alarm.fault.reason
    assert run.watch(T0 + 0.05, circuit_alive=False, lost_at=T0 + 0.01) is None  # raised once


def test_lockstep_ends_the_run_when_no_command_comes_within_command_timeout() -> None:
    run = _lockstep(command_timeout=2.0)
    run.circuit(0, 0.1, now=T0 + 1e-3)
    assert run.step() is None
    assert run.watch(T0 + 1.999, circuit_alive=True, lost_at=0.0) is None
    alarm = run.watch(T0 + 2.001, circuit_alive=True, lost_at=0.0)
    assert alarm is not None and alarm.end and alarm.fault is not None
    assert alarm.fault.kind is StopCause.COMMAND_TIMEOUT and alarm.fault.ends_run
    assert alarm.fault.reason == "no actuator command 1 within 2 s"


def test_a_run_that_faulted_already_still_ends_on_a_command_timeout_without_a_second_fault() -> None:
    run = _lockstep(stall_timeout=0.1, command_timeout=1.0)
    first = run.watch(T0 + 0.2, circuit_alive=True, lost_at=0.0)
    assert first is not None and first.fault is not None
    assert run.watch(T0 + 0.9, circuit_alive=True, lost_at=0.0) is None
    assert run.watch(T0 + 1.1, circuit_alive=True, lost_at=0.0) == Alarm(None, end=True)
    assert run.fault is first.fault


def test_the_circuit_guard_faults_once_and_the_first_fault_is_kept() -> None:
    run = _lockstep()
    fault = run.raise_fault(StopCause.GUARD_TRIP, "circuit model: passivity", now=T0 + 0.2)
    assert fault is not None and fault.due == fault.at == T0 + 0.2
    assert run.raise_fault(StopCause.GUARD_TRIP, "again", now=T0 + 0.3) is None
    assert run.fault is fault
    assert run.summary(T0 + 1.0)["fault"] == {
        "reason": "circuit model: passivity",
        "detected_wall_time": pytest.approx(WALL0 + 0.2),
        "input_due_wall_time": pytest.approx(WALL0 + 0.2),
        "last_circuit_wall_time": 0.0,
        "detection_latency_s": 0.0,
    }


def test_ramping_down_is_reported_once_and_not_over_a_fault() -> None:
    run = _lockstep()
    run.circuit(0, 0.0, now=T0)
    run.command(1, 0.0, PHASE_STOPPING, now=T0)
    step = run.step()
    assert step is not None and step.ramping_down
    run.published(T0)
    run.circuit(1, 0.0, now=T0)
    run.command(2, 0.0, PHASE_STOPPING, now=T0)
    step = run.step()
    assert step is not None and not step.ramping_down

    faulted = _lockstep()
    faulted.raise_fault(StopCause.GUARD_TRIP, "guard", now=T0)
    faulted.command(1, 0.0, PHASE_STOPPING, now=T0)
    step = faulted.step()
    assert step is not None and not step.ramping_down and step.current == 0.0


def test_late_inputs_are_counted_not_used() -> None:
    run = _lockstep()
    _answer_and_step(run, T0 + 1e-3)
    run.command(1, 9.0, PHASE_PROFILE, now=T0 + 2e-3)  # its sample is out already
    run.circuit(0, 9.0, now=T0 + 2e-3)  # a duplicate answer to a past sample
    summary = run.summary(T0 + 3e-3)
    assert summary["late_command"] == 1 and summary["late_circuit"] == 1
    assert run.commands == {} and run.currents == {}


# ---------------------------------------------------------------------------- realtime
def test_the_realtime_deadlines_and_the_blocking_wait() -> None:
    run = _realtime(spin_margin=2e-4)
    assert run.deadline == pytest.approx(T0 + DT)
    assert run.blocking_wait(T0) == pytest.approx(DT - 2e-4)
    assert run.blocking_wait(T0 + DT - 1e-4) < 0  # inside the margin: poll
    run.circuit(0, 0.0, now=T0 + 5e-4)
    run.command(1, 0.0, PHASE_PROFILE, now=T0 + 5e-4)
    assert run.tick(T0 + DT) == Step(0, 0.0, 0.0, PHASE_PROFILE)
    run.published(T0 + DT)
    assert run.deadline == pytest.approx(T0 + 2 * DT)


def test_realtime_deadline_misses_are_counted_with_the_tolerance() -> None:
    tol = 5e-4
    run = _realtime(deadline_tolerance=tol)
    for k, (late, answered) in enumerate([(0.0, True), (4.9e-4, True), (5.1e-4, True), (0.0, False), (0.0, True)]):
        if answered:
            run.circuit(k, 0.1, now=run.deadline - 5e-4)
        run.command(k + 1, 0.0, PHASE_PROFILE, now=run.deadline - 5e-4)
        deadline = run.deadline
        step = run.tick(deadline)
        assert step is not None and not step.done and step.fault is None
        run.published(deadline + late)
    s = run.summary(T0 + 1.0)
    # Cycle 2 published 0.51 ms after its tick (late), cycle 3 had no circuit state (missing).
    assert s["late_publish"] == 1 and s["missing_circuit"] == 1 and s["deadline_misses"] == 2
    assert s["max_consecutive_missing_circuit"] == 1 and s["fault"]["reason"] == ""  # type: ignore[index]
    assert s["max_write_s"] == 0.0  # no write was timed
    run.wrote(2e-5)
    run.wrote(1.2)  # a write held up
    run.wrote(3e-5)
    assert run.summary(T0 + 1.0)["max_write_s"] == 1.2
    np.testing.assert_array_equal(run.tally.missed_at.values(), [2.0, 3.0])
    assert s["deadline_misses_per_s"] == [2]


def _tick_without_circuit(run: RigRun) -> Step:
    run.command(run.k + 1, 0.0, PHASE_PROFILE, now=run.deadline - 1e-4)
    deadline = run.deadline
    step = run.tick(deadline)
    assert step is not None
    run.published(deadline)
    return step


def test_missing_limit_consecutive_missing_circuit_states_fault_and_a_shorter_gap_does_not() -> None:
    run = _realtime(missing_limit=5)
    run.circuit(0, 0.7, now=T0 + 1e-4)
    run.command(1, 0.0, PHASE_PROFILE, now=T0 + 1e-4)
    assert run.tick(run.deadline) == Step(0, 0.7, 0.0, PHASE_PROFILE)
    run.published(T0 + DT)
    for _ in range(4):  # a gap of 4 < 5: the drive holds its last current, no fault
        step = _tick_without_circuit(run)
        assert step.current == 0.7 and step.fault is None
    run.circuit(5, 0.2, now=run.deadline - 1e-4)
    run.command(6, 0.0, PHASE_PROFILE, now=run.deadline - 1e-4)
    assert run.tick(run.deadline) == Step(5, 0.2, 0.0, PHASE_PROFILE)
    run.published(T0 + 6 * DT)
    assert run.fault is None
    steps = [_tick_without_circuit(run) for _ in range(5)]  # samples 6..10 unanswered
    assert [s.fault is None for s in steps] == [True, True, True, True, False]
    fault = steps[-1].fault
    assert fault is not None and fault.kind is StopCause.CIRCUIT_MISSING and not fault.ends_run
    assert "5 consecutive cycles (samples 6..10)" in fault.reason
    assert fault.due == pytest.approx(T0 + 7 * DT)  # the answer to sample 6 was due at tick 7
    assert steps[-1].current == 0.0 and steps[-2].current == 0.2  # drive off from the fault on
    assert _tick_without_circuit(run).fault is None  # raised once
    s = run.summary(T0 + 1.0)
    assert s["max_consecutive_missing_circuit"] == 6 and s["missing_circuit"] == 10


def test_realtime_holds_a_missing_command_and_ends_the_run_after_command_timeout() -> None:
    run = _realtime(command_timeout=0.01)
    run.command(1, 0.003, PHASE_PROFILE, now=T0 + 1e-4)
    run.circuit(0, 0.0, now=T0 + 1e-4)
    assert run.tick(run.deadline) == Step(0, 0.0, 0.003, PHASE_PROFILE)
    run.published(T0 + DT)
    steps = []
    while True:  # the actuator is gone: commands held until command_timeout
        run.circuit(run.k, 0.0, now=run.deadline - 1e-4)
        deadline = run.deadline
        step = run.tick(deadline)
        assert step is not None
        steps.append(step)
        if step.done:
            break
        run.published(deadline)
    assert all(s.command == 0.003 and s.phase == PHASE_PROFILE for s in steps[:-1])
    last = steps[-1]
    assert last.fault is not None and last.fault.kind is StopCause.COMMAND_TIMEOUT
    assert last.fault.reason == f"no actuator command {last.k + 1} within 0.01 s"
    assert T0 + 1e-4 + 0.01 < T0 + (last.k + 1) * DT <= T0 + 1e-4 + 0.01 + DT  # the first tick past the timeout
    assert not run.active and run.summary(T0 + 1.0)["missing_command"] == len(steps)


def test_realtime_ends_on_the_done_command_even_when_it_comes_late() -> None:
    run = _realtime()
    run.circuit(0, 0.0, now=T0 + 1e-4)
    run.command(1, 0.0, PHASE_PROFILE, now=T0 + 1e-4)
    assert run.tick(run.deadline) is not None
    run.published(T0 + DT)
    run.command(1, 0.0, PHASE_DONE, now=T0 + DT + 1e-4)  # the DONE arrives after its tick
    step = run.tick(run.deadline)
    assert step is not None and step.done and step.fault is None
    assert run.summary(T0 + 1.0)["late_command"] == 1


# ---------------------------------------------------------------------------- statistics
def test_the_latency_statistics_against_hand_computed_values() -> None:
    run = _lockstep()
    for latency in (1e-3, 4e-3, 2e-3, 3e-3):  # sample k's circuit state comes this long after it went out
        t_pub = run.t_pub
        run.circuit(run.k, 0.0, now=t_pub + latency)
        run.command(run.k + 1, 0.0, PHASE_PROFILE, now=t_pub + latency)
        assert run.step() is not None
        run.published(t_pub + latency + 1e-3)
    lat = run.summary(T0 + 1.0)["latency_s"]
    # Sorted 1, 2, 3, 4 ms: the median halfway between 2 and 3; p99 at rank 0.99 * 3 = 2.97.
    assert lat == {"count": 4, "p50": pytest.approx(2.5e-3), "p99": pytest.approx(3.97e-3), "max": pytest.approx(4e-3)}
    assert latency_summary(np.array([0.5])) == {"count": 1, "p50": 0.5, "p99": 0.5, "max": 0.5}
    empty = latency_summary(np.array([]))
    assert empty["count"] == 0 and all(math.isnan(empty[k]) for k in ("p50", "p99", "max"))


def test_the_summary_counts_and_rates() -> None:
    run = _lockstep()
    for _ in range(1999):
        _answer_and_step(run, run.t_pub + 1e-4)
    s = run.summary(T0 + 4.0)
    assert s["samples"] == 2000 and s["bench_time_s"] == pytest.approx(2.0)
    assert s["wall_time_s"] == pytest.approx(4.0) and s["realtime_factor"] == pytest.approx(0.5)
    assert s["deadline_misses"] == 0 and s["deadline_misses_per_s"] == [0, 0]
    assert s["fault"]["last_circuit_wall_time"] == pytest.approx(WALL0 + 1999 * 1e-4)  # type: ignore[index]
    assert math.isnan(s["fault"]["detection_latency_s"])  # type: ignore[index]
    assert math.isnan(run.summary(T0)["realtime_factor"])  # type: ignore[arg-type]


def test_misses_per_second_has_one_count_per_second_of_bench_time() -> None:
    assert misses_per_second(np.array([0.0, 999.0, 1000.0, 2400.0]), 2500, 1e-3) == [2, 1, 1]
    assert misses_per_second(np.array([]), 2001, 1e-3) == [0, 0, 0]
    assert misses_per_second(np.array([]), 0, 1e-3) == []


# ---------------------------------------------------------------------------- the run's start and end
def test_command_0_starts_a_run_unless_it_is_a_done() -> None:
    assert starts_run(0, PHASE_PROFILE) and starts_run(0, PHASE_STOPPING)
    assert not starts_run(0, PHASE_DONE)
    assert not starts_run(1, PHASE_PROFILE) and not starts_run(7, PHASE_DONE)


def test_a_run_to_its_done_ends_finished_with_no_cause() -> None:
    run = _lockstep()
    run.circuit(0, 0.0, now=T0 + 1e-3)
    run.command(1, 0.0, PHASE_DONE, now=T0 + 1e-3)
    step = run.step()
    assert step is not None and step.done
    end = run.end()
    assert end == RunEnd(RunState.FINISHED, "", StopCause.NONE) and end.outcome == "finished"
    assert not run.active


def test_a_faulted_run_ends_as_a_fault_with_the_faults_reason_and_kind() -> None:
    run = _lockstep()
    run.raise_fault(StopCause.GUARD_TRIP, "circuit model: passivity", now=T0 + 0.1)
    end = run.end()
    assert end == RunEnd(RunState.FAULT, "circuit model: passivity", StopCause.GUARD_TRIP)
    assert end.outcome == "fault"


def test_a_command_timeout_that_ends_the_run_is_its_cause() -> None:
    run = _lockstep(command_timeout=1.0)
    run.circuit(0, 0.1, now=T0 + 1e-3)
    alarm = run.watch(T0 + 1.1, circuit_alive=True, lost_at=0.0)
    assert alarm is not None and alarm.end
    assert run.end() == RunEnd(RunState.FAULT, "no actuator command 1 within 1 s", StopCause.COMMAND_TIMEOUT)


def test_a_new_run_during_a_run_ends_it_as_a_fault_of_the_rig() -> None:
    run = _lockstep()
    _answer_and_step(run, T0 + 1e-3)
    _answer_and_step(run, T0 + 2e-3)
    end = run.superseded()
    assert end == RunEnd(RunState.FAULT, "a new run started at sample 2", StopCause.RIG_FAULT)
    assert not run.active and run.step() is None
    # A run that had faulted keeps its own fault as the reason and cause.
    faulted = _lockstep()
    faulted.raise_fault(StopCause.CIRCUIT_STALLED, "stalled", now=T0 + 0.1)
    assert faulted.superseded() == RunEnd(RunState.FAULT, "stalled", StopCause.CIRCUIT_STALLED)


def test_a_deactivation_during_a_run_ends_it_as_a_fault_of_the_rig() -> None:
    run = _realtime()
    assert run.deactivated() == RunEnd(
        RunState.FAULT, "rig deactivated during the run at sample 0", StopCause.RIG_FAULT
    )
    assert not run.active and run.tick(T0 + 1.0) is None


# ---------------------------------------------------------------------------- arming between runs
_WIRED = {
    "expected_readers": {"actuator", "circuit_model", "daq"},
    "readers": ["actuator", "circuit_model", "daq"],
    "matched": 3,
    "command_writers": 1,
    "circuit_writers": 1,
}


@pytest.mark.parametrize("status", [RunState.IDLE, RunState.ARMED])
def test_the_rig_arms_once_its_loop_is_wired(status: RunState) -> None:
    assert arming(status, **_WIRED) == (RunState.ARMED, "")  # type: ignore[arg-type]


@pytest.mark.parametrize("outcome", [RunState.FINISHED, RunState.FAULT])
def test_the_last_runs_outcome_is_kept_while_the_loop_stays_wired(outcome: RunState) -> None:
    assert arming(outcome, **_WIRED) is None  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("gap", "waiting_for"),
    [
        ({"readers": ["actuator", "daq"], "matched": 2}, "/rig/daq/samples readers circuit_model"),
        ({"matched": 2}, "/rig/daq/samples readers (2 of 3 matched)"),
        ({"expected_readers": set(), "readers": [], "matched": 0}, "/rig/daq/samples readers (0 of 0 matched)"),
        ({"command_writers": 0}, "actuator command writer"),
        ({"circuit_writers": 0}, "circuit state writer"),
    ],
)
@pytest.mark.parametrize("status", [RunState.IDLE, RunState.ARMED, RunState.FINISHED, RunState.FAULT])
def test_a_loop_that_is_not_wired_shows_idle_with_what_it_waits_for(
    gap: dict[str, object], waiting_for: str, status: RunState
) -> None:
    state, reason = arming(status, **{**_WIRED, **gap}) or (None, "")  # type: ignore[arg-type]
    assert state is RunState.IDLE
    assert reason == f"waiting for {waiting_for}"


def test_every_gap_is_named_at_once() -> None:
    decided = arming(RunState.FAULT, **{**_WIRED, "readers": [], "matched": 0, "circuit_writers": 0})  # type: ignore[arg-type]
    assert decided == (
        RunState.IDLE,
        "waiting for /rig/daq/samples readers actuator, circuit_model, daq, "
        "/rig/daq/samples readers (0 of 0 matched), circuit state writer",
    )


# ---------------------------------------------------------------------------- arguments
@pytest.mark.parametrize(
    ("field", "value"),
    [("dt", 0.0), ("stall_timeout", -1.0), ("command_timeout", math.inf), ("spin_margin", -1e-3), ("missing_limit", 0)],
)
def test_timing_out_of_range_is_refused_with_its_name(field: str, value: float) -> None:
    kwargs = {"dt": DT, field: value}
    with pytest.raises(ParameterError, match=field):
        RigTiming(**kwargs)  # type: ignore[arg-type]


def test_an_unknown_mode_is_refused() -> None:
    with pytest.raises(ParameterError, match="mode"):
        RigRun(RigTiming(DT), "fast", now=0.0, wall=0.0, z0=0.0)  # type: ignore[arg-type]
