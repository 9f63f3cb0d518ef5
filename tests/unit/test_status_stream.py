"""The session's status stream as pure steps (fosusp_bringup.status_stream): changes, one cause, progress."""

from __future__ import annotations

from collections.abc import Iterable

import pytest
from fosusp_bringup.status_stream import (
    RIG_GRACE_S,
    PlannedRun,
    ProgressTick,
    RunProgress,
    SessionStatus,
    StreamEvent,
    StreamState,
    progress_due,
    progress_text,
    stream_over,
    stream_planned,
    stream_start,
    stream_step,
)
from fosusp_core.contract import RunState, StopCause

S = RunState
PLAN = PlannedRun(run_id="a", duration=2.0, samples=2000)


def st(
    source: str, state: RunState, run_id: str = "a", samples: int = 0, cause: StopCause = StopCause.NONE
) -> SessionStatus:
    return SessionStatus(source, state, run_id, "", samples / 1000.0, samples, cause)


def fold(
    state: StreamState, statuses: Iterable[SessionStatus], t0: float = 0.0
) -> tuple[list[StreamEvent], StreamState]:
    """Step every status in turn, 0.1 s apart from ``t0``."""
    events = []
    for k, status in enumerate(statuses):
        event, state = stream_step(state, status, now=t0 + 0.1 * k)
        events.append(event)
    return events, state


def test_a_repeated_status_is_no_change_and_a_new_state_cause_or_run_id_is() -> None:
    events, _ = fold(
        stream_start(),
        [
            *[st("rig", S.RUNNING, samples=100 * k) for k in range(10)],  # the rig's 10 Hz
            st("rig", S.FAULT, samples=1000, cause=StopCause.LOAD_LIMIT),
            st("rig", S.FAULT, samples=1000, cause=StopCause.GUARD_TRIP),
            st("rig", S.FAULT, "b", samples=1000, cause=StopCause.GUARD_TRIP),
            st("daq", S.FAULT, "b", cause=StopCause.GUARD_TRIP),  # each source has its own last status
        ],
    )
    assert [e.changed for e in events] == [True] + [False] * 9 + [True, True, True, True]
    assert [e.status.samples for e in events[:10]] == [100 * k for k in range(10)]  # told as they came


def test_an_estop_is_the_cause_of_every_status_of_its_run_the_rigs_finished_too() -> None:
    events, state = fold(
        stream_start(),
        [
            st("run", S.RUNNING),
            st("rig", S.RUNNING, samples=100),
            st("run", S.RAMPING_DOWN, samples=500, cause=StopCause.ESTOP),
            st("rig", S.RUNNING, samples=520),  # the rig has not seen the stop yet
            st("rig", S.RAMPING_DOWN, samples=600),
            st("rig", S.FINISHED, samples=900),  # its own cause: NONE, it came to rest as commanded
            st("run", S.ESTOP, samples=900, cause=StopCause.ESTOP),
            st("rig", S.ARMED),  # between runs: no run's stop
            st("run", S.RUNNING, "b"),
            st("rig", S.RUNNING, "b", samples=10),
        ],
    )
    told = [(e.status.source, e.status.state, e.status.cause) for e in events]
    assert told == [
        ("run", S.RUNNING, StopCause.NONE),
        ("rig", S.RUNNING, StopCause.NONE),
        ("run", S.RAMPING_DOWN, StopCause.ESTOP),
        ("rig", S.RUNNING, StopCause.ESTOP),
        ("rig", S.RAMPING_DOWN, StopCause.ESTOP),
        ("rig", S.FINISHED, StopCause.ESTOP),
        ("run", S.ESTOP, StopCause.ESTOP),
        ("rig", S.ARMED, StopCause.NONE),
        ("run", S.RUNNING, StopCause.NONE),
        ("rig", S.RUNNING, StopCause.NONE),
    ]
    assert all(e.changed for e in events)  # the RUNNING told with ESTOP is a change of cause
    assert state.run_cause == ("b", StopCause.NONE)


def test_a_late_status_of_the_estopped_run_keeps_its_cause_until_the_next_run() -> None:
    _, state = fold(stream_start(), [st("run", S.ESTOP, cause=StopCause.ESTOP)])
    late, state = stream_step(state, st("rig", S.FINISHED, samples=900), now=1.0)
    assert late.status.cause is StopCause.ESTOP
    _, state = stream_step(state, st("run", S.RUNNING, "b"), now=2.0)
    trailing, _ = stream_step(state, st("rig", S.FINISHED, samples=900), now=2.1)
    assert trailing.status.cause is StopCause.NONE  # only the latest run's cause is kept: the rig's own


def test_a_nodes_own_cause_stands_until_the_run_has_one_then_the_runs_decides() -> None:
    events, _ = fold(
        stream_start(),
        [
            st("run", S.RUNNING),
            st("rig", S.FAULT, samples=700, cause=StopCause.GUARD_TRIP),  # the rig saw the trip first
            st("run", S.RAMPING_DOWN, samples=720, cause=StopCause.GUARD_TRIP),
            st("daq", S.FAULT, cause=StopCause.DAQ_FAULT),  # a fault after the run's stop: the run's cause
            st("daq", S.IDLE),
        ],
    )
    assert [e.status.cause for e in events] == [
        StopCause.NONE,
        StopCause.GUARD_TRIP,
        StopCause.GUARD_TRIP,
        StopCause.GUARD_TRIP,
        StopCause.NONE,
    ]
    assert events[3].status.state is S.FAULT  # the state is the node's own


def test_a_final_status_without_a_cause_has_its_states() -> None:
    events, _ = fold(stream_start(), [st("run", S.ESTOP), st("rig", S.FINISHED)])
    assert [e.status.cause for e in events] == [StopCause.ESTOP, StopCause.ESTOP]
    events, _ = fold(stream_start(), [st("run", S.FAULT), st("run", S.FINISHED, "b")])
    assert [e.status.cause for e in events] == [StopCause.RIG_FAULT, StopCause.NONE]


def test_the_progress_counts_rise_to_the_planned_samples_and_ends_with_the_rigs_count() -> None:
    state = stream_planned(stream_start(), PLAN)
    events, state = fold(
        state,
        [
            st("rig", S.FINISHED, "before", samples=3000),  # the last run's: not this one's
            st("run", S.RUNNING, samples=20),
            st("rig", S.RUNNING, samples=100),
            st("rig", S.RUNNING, samples=200),
            st("run", S.RUNNING, samples=520),
            st("rig", S.RUNNING, samples=1980),
            st("run", S.FINISHED, samples=2000),  # before the rig's last samples
            st("rig", S.FINISHED, samples=2000),
            st("rig", S.FINISHED, samples=2000),  # repeats: nothing more of this run
            st("run", S.FINISHED, samples=2000),
        ],
    )
    progress = [e.progress for e in events]
    assert progress[0] is None and progress[-2:] == [None, None]
    told = [p for p in progress if p is not None]
    assert [(p.commands, p.samples) for p in told] == [
        (20, None),
        (20, 100),
        (20, 200),
        (520, 200),
        (520, 1980),
        (2000, 1980),
        (2000, 2000),
    ]
    assert [p.bench_time for p in told] == pytest.approx([0.02, 0.1, 0.2, 0.52, 1.98, 2.0, 2.0])
    assert all(p.planned == 2000 and p.duration == 2.0 and p.cause is StopCause.NONE for p in told)
    assert told[-1].state is S.FINISHED and told[-2].state is S.FINISHED
    assert [e.last for e in events] == [False] * 7 + [True, False, False]
    assert state.ended and stream_over(state, 0.0) and state.progress == told[-1]


def test_an_estopped_runs_progress_gives_its_cause_and_the_counts_it_played() -> None:
    state = stream_planned(stream_start(), PLAN)
    events, state = fold(
        state,
        [
            st("run", S.RUNNING, samples=400),
            st("rig", S.RUNNING, samples=380),
            st("run", S.RAMPING_DOWN, samples=420, cause=StopCause.ESTOP),
            st("run", S.ESTOP, samples=700, cause=StopCause.ESTOP),
            st("rig", S.FINISHED, samples=700),
        ],
    )
    last = events[-1].progress
    assert last == RunProgress("a", S.ESTOP, 0.7, 2.0, commands=700, samples=700, planned=2000, cause=StopCause.ESTOP)
    assert events[-1].last and events[2].progress is not None and events[2].progress.cause is StopCause.ESTOP


def test_a_fault_the_rig_saw_first_is_the_progress_cause_and_its_first_fault_report_does_not_end_it() -> None:
    state = stream_planned(stream_start(), PLAN)
    events, state = fold(
        state,
        [
            st("run", S.RUNNING, samples=800),
            st("rig", S.FAULT, samples=780, cause=StopCause.GUARD_TRIP),
            st("run", S.FAULT, samples=1000, cause=StopCause.GUARD_TRIP),  # the rig's report on detection
            st("rig", S.FAULT, samples=1000, cause=StopCause.GUARD_TRIP),  # and at the run's end
        ],
    )
    assert [e.progress.cause for e in events if e.progress is not None] == [StopCause.NONE] + [StopCause.GUARD_TRIP] * 3
    assert [e.last for e in events] == [False, False, False, True]


def test_a_rig_that_is_gone_ends_the_progress_after_the_grace_and_a_graph_without_one_at_once() -> None:
    state = stream_planned(stream_start(), PLAN)
    _, state = fold(
        state, [st("rig", S.RUNNING, samples=500), st("run", S.FAULT, samples=600, cause=StopCause.FEEDBACK_LOST)]
    )
    assert not state.ended and state.final_at == pytest.approx(0.1)
    assert not stream_over(state, 0.1 + 0.9 * RIG_GRACE_S) and stream_over(state, 0.1 + RIG_GRACE_S)
    repeat, state = stream_step(
        state, st("run", S.FAULT, samples=600, cause=StopCause.FEEDBACK_LOST), now=1.0 + RIG_GRACE_S
    )
    assert repeat.last and repeat.progress is not None and repeat.progress.samples == 500
    lab = stream_planned(stream_start(), PLAN)  # the lab's graph: no rig status at all
    events, lab = fold(lab, [st("run", S.RUNNING, samples=100), st("run", S.FINISHED, samples=2000)])
    assert events[-1].last and events[-1].progress is not None and events[-1].progress.samples is None


def test_on_a_graph_without_a_rig_status_the_daqs_count_is_the_progress_and_its_full_count_ends_it() -> None:
    """The lab's graph: the DAQ stays ARMED through runs and gives the samples it acquired in each."""
    state = stream_planned(stream_start(), PLAN)
    events, state = fold(
        state,
        [
            st("daq", S.ARMED, "before", samples=3000),  # the last run's count, kept until this run's start
            st("run", S.RUNNING, samples=60),
            st("daq", S.ARMED, samples=0),  # the run's start: the count starts over
            st("daq", S.ARMED, samples=200),
            st("run", S.RUNNING, samples=1060),
            st("daq", S.ARMED, samples=1000),
            st("run", S.FINISHED, samples=2000),  # the last samples of its commands still to come
            st("daq", S.ARMED, samples=1990),
            st("daq", S.ARMED, samples=2000),
            st("daq", S.ARMED, samples=2000),
        ],
    )
    told = [e.progress for e in events if e.progress is not None]
    assert [p.samples for p in told] == [None, 0, 200, 200, 1000, 1000, 1990, 2000]
    assert [p.commands for p in told] == [60, 60, 60, 1060, 1060, 2000, 2000, 2000]
    assert [e.last for e in events] == [False] * 8 + [True, False]
    assert told[-1] == RunProgress("a", S.FINISHED, 2.0, 2.0, commands=2000, samples=2000, planned=2000)
    # A DAQ count that stays short ends the progress after the grace, as a rig gone does.
    short = stream_planned(stream_start(), PLAN)
    _, short = fold(
        short, [st("daq", S.ARMED, samples=0), st("run", S.FINISHED, samples=2000), st("daq", S.ARMED, samples=1500)]
    )
    assert not short.ended and not stream_over(short, 0.2) and stream_over(short, 0.1 + RIG_GRACE_S)


def test_on_a_graph_with_a_rig_status_the_rigs_count_is_the_progress_not_the_daqs() -> None:
    """The simulated graph has both: the rig's count, whatever the DAQ (which lags it) says."""
    state = stream_planned(stream_start(), PLAN)
    events, state = fold(
        state,
        [
            st("rig", S.ARMED, "", samples=0),  # the rig reports before any run
            st("run", S.RUNNING, samples=520),
            st("daq", S.ARMED, samples=450),
            st("rig", S.RUNNING, samples=500),
            st("run", S.FINISHED, samples=2000),
            st("daq", S.ARMED, samples=2000),  # the DAQ's full count does not end it: the rig's does
            st("rig", S.FINISHED, samples=2000),
        ],
    )
    told = [e.progress for e in events if e.progress is not None]
    assert [p.samples for p in told] == [None, None, 500, 500, 500, 2000]
    assert [e.last for e in events] == [False] * 6 + [True]


def test_the_progress_line_says_bench_time_and_samples_with_their_units() -> None:
    p = RunProgress("a", S.RUNNING, 12.345, 20.0, commands=12400, samples=12300, planned=20000)
    assert progress_text(p) == "12.3 s of 20.0 s, 12300/20000 samples"
    assert progress_text(RunProgress("a", S.RUNNING, 0.0, 2.0, planned=2000)) == (
        "0.0 s of 2.0 s, samples not reported yet"
    )


def test_a_new_plan_starts_the_progress_over_and_statuses_before_any_plan_give_none() -> None:
    events, state = fold(stream_start(), [st("run", S.RUNNING, samples=10), st("run", S.FINISHED, samples=2000)])
    assert all(e.progress is None for e in events)
    _, state = fold(
        stream_planned(state, PLAN), [st("run", S.FINISHED, samples=2000), st("rig", S.FINISHED, samples=2000)]
    )
    assert state.ended
    state = stream_planned(state, PlannedRun(run_id="b", duration=1.0, samples=1000))
    assert not state.ended and state.progress is None and state.final_at is None
    event, state = stream_step(state, st("run", S.RUNNING, "b", samples=30), now=5.0)
    assert event.progress is not None and (event.progress.run_id, event.progress.planned) == ("b", 1000)


def test_a_progress_listener_gets_one_a_period_and_every_new_state_and_the_last() -> None:
    def event(t: float, state: RunState = S.RUNNING, run_id: str = "a", last: bool = False) -> StreamEvent:
        p = RunProgress(run_id, state, t, 2.0)
        return StreamEvent(st("rig", state, run_id), False, p, last)

    tick, told = ProgressTick(), []
    for k in range(30):  # 10 Hz statuses for 3 s, one listener at 0.5 s
        t = 0.1 * k
        state = S.RUNNING if t < 1.55 else S.RAMPING_DOWN if t < 2.85 else S.FINISHED
        due, tick = progress_due(tick, event(t, state, last=k == 29), now=t, period=0.5)
        told += [round(t, 1)] if due else []
    assert told == [0.0, 0.5, 1.0, 1.5, 1.6, 2.1, 2.6, 2.9]
    due, _ = progress_due(tick, event(2.95, run_id="b"), now=2.95, period=0.5)
    assert due  # a new run at once
    nothing = StreamEvent(st("rig", S.ARMED), False, None)
    assert progress_due(tick, nothing, now=10.0, period=0.5) == (False, tick)
