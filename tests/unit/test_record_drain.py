"""The end of a recording, decided without ROS: the drain after a stop and the bag's outcome.

The drain (:func:`fosusp_core.records.drain_step`) is fed the message counts a recorder would
have at each tick, with times chosen exact in binary so no comparison rests on rounding. The
outcome (:func:`fosusp_core.records.run_end`) is checked for every run state and stop cause.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import pytest
from fosusp_core.contract import (
    DIAGNOSTICS_TOPIC,
    FINAL_STATES,
    RIG_STATUS_TOPIC,
    RUN_STATUS_TOPIC,
    SAMPLES_TOPIC,
    RunState,
    StopCause,
)
from fosusp_core.errors import BagError, ParameterError
from fosusp_core.records import (
    OUTCOMES,
    DrainConfig,
    DrainDecision,
    DrainState,
    RunEnd,
    RunManifest,
    drain_start,
    drain_step,
    run_end,
)

TICK = 0.0625  # [s]
CFG = DrainConfig(
    quiet=0.25, timeout=2.0, status_topics=frozenset({RIG_STATUS_TOPIC, RUN_STATUS_TOPIC, DIAGNOSTICS_TOPIC})
)


def _ticks(state: DrainState, ticks: Iterable[tuple[float, dict[str, int]]]) -> list[tuple[float, DrainDecision]]:
    """Every tick's decision, up to and with the first that closes the bag."""
    out = []
    for now, counts in ticks:
        decision, state = drain_step(CFG, state, now=now, counts=counts)
        out.append((now, decision))
        if decision.close:
            break
    return out


def _closed_at(decisions: list[tuple[float, DrainDecision]]) -> tuple[float, DrainDecision]:
    now, decision = decisions[-1]
    assert decision.close and all(d is DrainDecision.WAIT for _, d in decisions[:-1])
    return now, decision


def test_quiet_needs_two_quiet_ticks_in_a_row_after_the_last_data() -> None:
    state = drain_start(CFG, now=0.0, counts={SAMPLES_TOPIC: 100})
    # Data is taken up to the tick at 0.125, then nothing.
    ticks = [(k * TICK, {SAMPLES_TOPIC: 100 + 10 * min(k, 2)}) for k in range(1, 40)]
    decisions = _ticks(state, ticks)
    now, decision = _closed_at(decisions)
    assert decision is DrainDecision.QUIET
    # 0.375 is the first tick 0.25 after the last data; 0.4375 the second such tick in a row.
    assert now == 0.4375


def test_a_quiet_drain_waits_for_the_summaries_still_awaited_until_they_come_or_the_timeout() -> None:
    """A node's run summary can trail the data on a loaded machine: the bag waits for it."""
    quiet = [(k * TICK, {SAMPLES_TOPIC: 100}) for k in range(1, 80)]

    def closed(awaiting_until: float) -> tuple[float, DrainDecision]:
        state = drain_start(CFG, now=0.0, counts={SAMPLES_TOPIC: 100})
        for now, counts in quiet:
            decision, state = drain_step(CFG, state, now=now, counts=counts, awaiting=int(now < awaiting_until))
            if decision.close:
                return now, decision
        raise AssertionError("never closed")

    assert closed(0.0) == (0.3125, DrainDecision.QUIET)  # nothing awaited: as before
    assert closed(1.0) == (1.0, DrainDecision.QUIET)  # the summary came at 1 s: closed on that tick
    assert closed(99.0) == (CFG.timeout, DrainDecision.TIMEOUT)  # never came: the timeout still holds


def test_one_quiet_tick_does_not_close() -> None:
    state = drain_start(CFG, now=0.0, counts={SAMPLES_TOPIC: 100})
    quiet_ticks = []
    for k in range(1, 30):  # a message every fifth tick: the fourth tick after it is quiet, 0.25 s on
        decision, state = drain_step(CFG, state, now=k * TICK, counts={SAMPLES_TOPIC: 100 + k // 5})
        assert decision is DrainDecision.WAIT, k * TICK
        quiet_ticks.append(state.quiet_ticks)
    assert max(quiet_ticks) == 1 and quiet_ticks.count(1) == 6


def test_the_first_tick_cannot_show_the_topics_still() -> None:
    """What the first tick takes may have waited since before the stop: it is no baseline."""
    state = drain_start(CFG, now=0.0, counts={SAMPLES_TOPIC: 100})
    decision, state = drain_step(CFG, state, now=1.0, counts={SAMPLES_TOPIC: 100})
    assert decision is DrainDecision.WAIT and state.quiet_ticks == 0
    decision, state = drain_step(CFG, state, now=1.0625, counts={SAMPLES_TOPIC: 100})
    assert decision is DrainDecision.WAIT and state.quiet_ticks == 1
    decision, state = drain_step(CFG, state, now=1.125, counts={SAMPLES_TOPIC: 100})
    assert decision is DrainDecision.QUIET


def test_a_backlog_taken_after_a_stalled_tick_is_not_quiet() -> None:
    state = drain_start(CFG, now=0.0, counts={SAMPLES_TOPIC: 100})
    decision, state = drain_step(CFG, state, now=TICK, counts={SAMPLES_TOPIC: 120})
    assert decision is DrainDecision.WAIT
    # The process stalls for a second. The timer's tick runs first and its readers hold nothing
    # new yet: it looks quiet, 1 s after the last data.
    decision, state = drain_step(CFG, state, now=1.0625, counts={SAMPLES_TOPIC: 120})
    assert decision is DrainDecision.WAIT and state.quiet_ticks == 1
    # The next tick takes the backlog that came in during the stall: the quiet starts over.
    decision, state = drain_step(CFG, state, now=1.125, counts={SAMPLES_TOPIC: 1120})
    assert decision is DrainDecision.WAIT and state.quiet_ticks == 0 and state.last_data == 1.125
    rest = [(1.125 + k * TICK, {SAMPLES_TOPIC: 1120}) for k in range(1, 20)]
    now, decision = _closed_at(_ticks(state, rest))
    assert decision is DrainDecision.QUIET and now == 1.125 + 0.25 + TICK


def test_data_taken_between_the_stop_and_the_first_tick_counts_from_that_tick() -> None:
    state = drain_start(CFG, now=0.0, counts={SAMPLES_TOPIC: 100})
    decision, state = drain_step(CFG, state, now=0.5, counts={SAMPLES_TOPIC: 101})
    assert decision is DrainDecision.WAIT and state.last_data == 0.5
    ticks = [(0.5 + k * TICK, {SAMPLES_TOPIC: 101}) for k in range(1, 20)]
    assert _closed_at(_ticks(state, ticks)) == (0.8125, DrainDecision.QUIET)


def test_only_the_data_topics_count() -> None:
    """The status topics and /diagnostics go on after a run: they must not hold the bag open."""
    counts = {SAMPLES_TOPIC: 100, RIG_STATUS_TOPIC: 0, RUN_STATUS_TOPIC: 0, DIAGNOSTICS_TOPIC: 0}
    state = drain_start(CFG, now=0.0, counts=counts)
    ticks = []
    for k in range(1, 40):
        status = {RIG_STATUS_TOPIC: k, RUN_STATUS_TOPIC: k, DIAGNOSTICS_TOPIC: k // 2}
        ticks.append((k * TICK, {SAMPLES_TOPIC: 100, **status}))
    # The first tick is no baseline; the fourth is 0.25 after the stop, the fifth the second quiet one.
    assert _closed_at(_ticks(state, ticks)) == (0.3125, DrainDecision.QUIET)
    # A topic not named a status topic (one found by discovery, say) is data: it holds the bag.
    other = [(k * TICK, {SAMPLES_TOPIC: 100, "/rig/extra": k}) for k in range(1, 40)]
    assert _closed_at(_ticks(state, other)) == (2.0, DrainDecision.TIMEOUT)
    assert CFG.data_count({SAMPLES_TOPIC: 5, "/rig/extra": 2, RIG_STATUS_TOPIC: 9, DIAGNOSTICS_TOPIC: 9}) == 7


def test_a_stream_that_never_goes_quiet_is_closed_at_the_timeout() -> None:
    state = drain_start(CFG, now=10.0, counts={SAMPLES_TOPIC: 0})
    ticks = [(10.0 + k * TICK, {SAMPLES_TOPIC: k}) for k in range(1, 100)]
    assert _closed_at(_ticks(state, ticks)) == (12.0, DrainDecision.TIMEOUT)
    # The timeout runs from the stop, however late the ticks come.
    decision, _ = drain_step(CFG, state, now=17.0, counts={SAMPLES_TOPIC: 1})
    assert decision is DrainDecision.TIMEOUT and decision.close


def test_the_drain_reads_no_clock_and_keeps_its_input_state() -> None:
    state = drain_start(CFG, now=0.0, counts={SAMPLES_TOPIC: 1})
    before = dataclasses.replace(state)
    first = drain_step(CFG, state, now=0.5, counts={SAMPLES_TOPIC: 1})
    assert drain_step(CFG, state, now=0.5, counts={SAMPLES_TOPIC: 1}) == first
    assert state == before
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.quiet_ticks = 5  # type: ignore[misc]


@pytest.mark.parametrize(("quiet", "timeout"), [(0.0, 1.0), (0.3, -1.0), (float("nan"), 1.0), (0.3, float("inf"))])
def test_a_drain_rule_needs_positive_finite_times(quiet: float, timeout: float) -> None:
    with pytest.raises(ParameterError, match="drain"):
        DrainConfig(quiet=quiet, timeout=timeout)


# ---------------------------------------------------------------------- the bag's outcome


@pytest.mark.parametrize("cause", list(StopCause))
def test_a_finished_run_is_completed_or_stopped_on_request(cause: StopCause) -> None:
    end = run_end(RunState.FINISHED, cause, reason="the status's words")
    if cause is StopCause.STOP_REQUEST:
        assert end == RunEnd("stopped", "the status's words", StopCause.STOP_REQUEST)
    else:
        assert end == RunEnd("completed", "", cause)  # no reason for a completed run


@pytest.mark.parametrize("cause", list(StopCause))
@pytest.mark.parametrize(("state", "outcome"), [(RunState.FAULT, "fault"), (RunState.ESTOP, "estop")])
def test_a_fault_or_an_estop_keeps_its_outcome_reason_and_cause(
    state: RunState, outcome: str, cause: StopCause
) -> None:
    assert run_end(state, cause, reason="why") == RunEnd(outcome, "why", cause)


@pytest.mark.parametrize("state", [s for s in RunState if not s.final])
def test_a_state_that_does_not_end_a_run_gives_no_outcome(state: RunState) -> None:
    for cause in StopCause:
        assert run_end(state, cause, reason="x") is None
        assert run_end(int(state), cause) is None


def test_every_final_state_has_an_outcome_and_a_code_of_a_later_version_has_none() -> None:
    assert {s for s in RunState if run_end(s) is not None} == FINAL_STATES
    assert run_end(max(RunState) + 1, StopCause.ESTOP) is None
    assert run_end(int(RunState.ESTOP)) == RunEnd("estop")  # a wire code, as a message gives it


def test_without_a_final_status_the_recording_is_aborted_with_the_stops_reason() -> None:
    assert run_end(None, reason="stopped on request") == RunEnd("aborted", "stopped on request", StopCause.NONE)


def test_every_outcome_is_one_a_manifest_takes() -> None:
    ends = [run_end(None, reason="r")] + [run_end(s, c, reason="r") for s in RunState for c in StopCause]
    outcomes = {e.outcome for e in ends if e is not None}
    assert outcomes == {"completed", "stopped", "fault", "estop", "aborted"} and outcomes <= set(OUTCOMES)
    manifest = RunManifest(run_id="r1", started_ns=1)
    for e in ends:
        if e is not None:
            ended = manifest.ended(e.outcome, ended_ns=2, reason=e.reason, cause=e.cause)
            assert (ended.outcome, ended.stop_cause) == (e.outcome, e.cause)
    with pytest.raises(BagError, match="outcome"):
        RunEnd("finished")
