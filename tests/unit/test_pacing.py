"""The actuator's command pacing and feedback watchdog on a fake clock.

Every time is a number the test chooses (monotonic seconds); nothing sleeps or reads a clock.
"""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.actuation import (
    PHASE_DONE,
    PHASE_PROFILE,
    PHASE_STOPPING,
    ActuatorLimits,
    next_command,
    plan_run,
    start_stream,
)
from fosusp_core.contract import RunState, StopCause
from fosusp_core.errors import ParameterError
from fosusp_core.pacing import CommandPacer, Trip

FS = 1000.0
LIMITS = ActuatorLimits(stroke=0.1, velocity=1.0, acceleration=100.0, stop_time=0.5)
T0, WALL0 = 50.0, 1.7e9


def _plan(n: int = 400, amplitude: float = 0.01):  # type: ignore[no-untyped-def]
    t = np.arange(n) / FS
    return plan_run(amplitude * np.sin(2 * np.pi * 2.0 * t), FS, LIMITS, ramp_in=0.05, ramp_out=0.05)


def _pacer(plan=None, *, lead: int = 10, timeout: float = 0.5) -> CommandPacer:  # type: ignore[no-untyped-def]
    return CommandPacer(plan if plan is not None else _plan(), lead=lead, watchdog_timeout=timeout, now=T0, wall=WALL0)


def test_the_start_sends_command_0_and_the_lead() -> None:
    pacer = _pacer(lead=10)
    assert [c.index for c in pacer.start()] == list(range(11))
    assert pacer.state.index == 11
    assert [c.index for c in _pacer(lead=0).start()] == [0]


@pytest.mark.parametrize("lead", [0, 1, 10])
def test_each_sample_keeps_lead_commands_ahead_of_it(lead: int) -> None:
    pacer = _pacer(lead=lead)
    pacer.start()
    for k in range(100):  # the rig answers command k with sample k
        sent = pacer.on_samples(k, 1, now=T0 + k / FS)
        assert [c.index for c in sent] == [k + 1 + lead]
        assert pacer.state.index - 1 == k + 1 + lead  # the last command sent
    assert pacer.on_samples(50, 1, now=T0 + 0.2) == []  # a repeated sample releases nothing


def test_skipped_samples_are_caught_up_and_a_block_releases_its_whole_span() -> None:
    pacer = _pacer(lead=5)
    pacer.start()  # 0..5
    assert [c.index for c in pacer.on_samples(0, 1, now=T0)] == [6]
    assert [c.index for c in pacer.on_samples(10, 1, now=T0 + 0.01)] == list(range(7, 17))
    assert [c.index for c in pacer.on_samples(11, 50, now=T0 + 0.06)] == list(range(17, 67))


def test_a_continuous_acquisition_paces_from_its_first_sample_number() -> None:
    pacer = _pacer(lead=10)
    pacer.start()
    assert len(pacer.on_samples(123450, 50, now=T0 + 0.05)) == 50  # its samples 0..49: up to 49 + 1 + 10
    assert pacer.seq0 == 123450 and pacer.state.index == 61
    assert len(pacer.on_samples(123500, 50, now=T0 + 0.1)) == 50
    assert pacer.state.index == 111
    # A number below the base is a restarted sequence: counted from 0 again.
    assert pacer.on_samples(0, 1, now=T0 + 0.11) == [] and pacer.seq0 == 0


def test_the_commands_are_the_plans_and_the_stream_ends_with_one_done() -> None:
    plan = _plan(n=120)
    pacer = _pacer(plan, lead=3)
    sent = pacer.start()
    k = 0
    while not pacer.ended:
        sent += pacer.on_samples(k, 1, now=T0 + k / FS)
        k += 1
    np.testing.assert_array_equal([c.z for c in sent[:-1]], plan.z)
    assert sent[-1].phase == PHASE_DONE and [c.phase for c in sent].count(PHASE_DONE) == 1
    assert pacer.done_index == len(plan) and pacer.on_samples(k, 1, now=T0 + 1.0) == [] and pacer.next() is None
    summary = pacer.summary(T0 + 2.0)
    assert summary == {
        "outcome": "finished",
        "reason": "finished",
        "cause": "none",
        "commands": len(plan),
        "planned_samples": len(plan),
        "planned_duration_s": plan.duration,
        "stop_index": -1,
        "stop_wall_time": 0.0,
        "wall_time_s": 2.0,
    }
    z = np.array([c.z for c in sent])
    assert pacer.peaks[0] == pytest.approx(np.max(np.abs(z)))


def test_a_stop_starts_at_the_first_command_not_yet_sent() -> None:
    pacer = _pacer(lead=10)
    pacer.start()  # 0..10
    pacer.on_samples(0, 5, now=T0 + 0.005)  # up to 4 + 1 + 10 = 15
    assert pacer.request_stop("e-stop: test", RunState.ESTOP, cause=StopCause.ESTOP, now=T0 + 0.006)
    assert not pacer.request_stop(
        "again", RunState.FAULT, cause=StopCause.DAQ_FAULT, now=T0 + 0.007
    )  # the first stop counts
    assert pacer.stop_index == 16 and pacer.stop_reason == "e-stop: test"
    rest = pacer.drain()
    assert rest[0].index == 16 and rest[0].phase == PHASE_STOPPING and rest[-1].phase == PHASE_DONE
    # The same stop as the pure stream stopped at 16.
    state, expected = start_stream(), []
    for i in range(16 + len(rest)):
        cmd, state = next_command(pacer.plan, state, stop="e-stop: test" if i >= 16 else "")
        expected.append(cmd.z)
    np.testing.assert_array_equal([c.z for c in rest], expected[16:])
    summary = pacer.summary(T0 + 1.0)
    assert summary["outcome"] == "estop" and summary["reason"] == "e-stop: test" and summary["cause"] == "estop"
    assert pacer.cause is StopCause.ESTOP  # the first stop's, not the later ones'
    assert summary["stop_index"] == 16 and summary["stop_wall_time"] == pytest.approx(WALL0 + 0.006)
    assert pacer.final_state is RunState.ESTOP and not pacer.request_stop(
        "late", RunState.FAULT, cause=StopCause.DAQ_FAULT, now=T0 + 2.0
    )


def test_the_watchdog_stops_after_watchdog_timeout_without_feedback_and_paces_itself() -> None:
    pacer = _pacer(lead=2, timeout=0.5)
    pacer.start()
    pacer.on_samples(0, 1, now=T0 + 0.1)
    assert pacer.watchdog(T0 + 0.6) is None  # 0.5 s quiet: not more than the timeout
    assert pacer.quiet(T0 + 0.6) == pytest.approx(0.5)
    trip = pacer.watchdog(T0 + 0.601)
    assert trip == Trip("no feedback on /rig/daq/samples for 0.501 s (watchdog 0.5 s)", stopping=True)
    assert pacer.self_paced and pacer.final_state is RunState.FAULT and pacer.stop_index == 4
    assert pacer.cause is StopCause.FEEDBACK_LOST
    assert pacer.watchdog(T0 + 5.0) is None  # once
    assert pacer.on_samples(1, 1, now=T0 + 0.7) == []  # a late sample no longer paces the stop
    played = []
    while (cmd := pacer.next()) is not None:  # the caller's own clock, one per sample period
        played.append(cmd)
    assert played[0].index == 4 and all(c.phase == PHASE_STOPPING for c in played[:-1])
    assert played[-1].phase == PHASE_DONE and abs(played[-2].v) < 1e-4  # at rest
    assert len(played) - 1 <= LIMITS.stop_time * FS + 1


def test_the_watchdog_counts_from_the_start_until_the_first_sample() -> None:
    pacer = _pacer(timeout=0.5)
    pacer.start()
    assert pacer.watchdog(T0 + 0.49) is None
    trip = pacer.watchdog(T0 + 0.51)
    assert trip is not None and trip.stopping


def test_a_watchdog_trip_during_a_stop_keeps_its_reason_and_paces_the_rest() -> None:
    pacer = _pacer(timeout=0.5)
    pacer.start()
    assert pacer.request_stop("the DAQ stopped acquiring", RunState.FAULT, cause=StopCause.DAQ_FAULT, now=T0 + 0.1)
    trip = pacer.watchdog(T0 + 1.0)
    assert trip is not None and not trip.stopping and pacer.self_paced
    assert pacer.stop_reason == "the DAQ stopped acquiring" and pacer.cause is StopCause.DAQ_FAULT
    assert pacer.drain()[-1].phase == PHASE_DONE


def test_the_stamps_are_on_the_bench_wall_clock() -> None:
    pacer = _pacer()
    assert pacer.due_wall(0) == WALL0 and pacer.due_wall(1500) == pytest.approx(WALL0 + 1.5)


def test_out_of_range_arguments_are_refused() -> None:
    with pytest.raises(ParameterError, match="lead"):
        CommandPacer(_plan(), lead=-1, watchdog_timeout=0.5, now=0.0, wall=0.0)
    with pytest.raises(ParameterError, match="watchdog_timeout"):
        CommandPacer(_plan(), lead=1, watchdog_timeout=0.0, now=0.0, wall=0.0)
    with pytest.raises(ParameterError, match="reason"):
        _pacer().request_stop("", RunState.FAULT, cause=StopCause.DAQ_FAULT, now=0.0)
    with pytest.raises(ParameterError, match="cause"):
        _pacer().request_stop("a stop", RunState.FAULT, cause=StopCause.NONE, now=0.0)


def test_the_profile_phase_is_streamed_between_the_ramps() -> None:
    pacer = _pacer(_plan(n=200), lead=300)  # a lead longer than the plan: the whole run at the start
    sent = pacer.start()
    assert PHASE_PROFILE in {c.phase for c in sent} and sent[-1].phase == PHASE_DONE and pacer.ended
