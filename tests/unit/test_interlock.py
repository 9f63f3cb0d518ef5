"""The run controller's interlock: which facts refuse a run, and which status stops the run in progress.

Plain facts in, a code and a line out; no node, no graph. The last tests play the rig's status
between the runs of a campaign (fosusp_core.rig_control.arming) into the actuator's start check.
"""

from __future__ import annotations

from typing import Any

import pytest
from fosusp_core.contract import COMMAND_TOPIC, TRANSIENT_REFUSALS, Refusal, RunState, StopCause
from fosusp_core.errors import ParameterError
from fosusp_core.interlock import (
    ACQUIRING_FAULTS,
    RIG_READY_STATES,
    StopOrder,
    daq_acquiring,
    rate_mismatch,
    start_refusal,
    status_stop,
)
from fosusp_core.rig_control import arming

READY: dict[str, Any] = {
    "lifecycle": "active",
    "run_in_progress": None,
    "daq_state": RunState.ARMED,
    "daq_reason": "",
    "rig_state": RunState.ARMED,
    "rig_reason": "",
    "command_readers": 2,
    "run_id": "class-c-20",
    "sample_period": 1e-3,
    "rate_hz": 1000.0,
}


def _refusal(**facts: Any) -> tuple[Refusal, str] | None:
    return start_refusal(**{**READY, **facts})


# ---------------------------------------------------------------------------- starting a run
def test_a_run_starts_when_every_fact_is_right() -> None:
    assert _refusal() is None


@pytest.mark.parametrize("state", list(RunState))
def test_the_rig_is_ready_armed_or_showing_its_last_runs_outcome(state: RunState) -> None:
    got = _refusal(rig_state=state, rig_reason="why")
    if state in (RunState.ARMED, RunState.FINISHED, RunState.FAULT):
        assert got is None
    else:  # IDLE (not wired), RUNNING / RAMPING_DOWN (a run on it), ESTOP (reset by a person)
        assert got == (Refusal.RIG_NOT_ARMED, f"refused: the rig is not armed (state {int(state)}: why)")
    assert RIG_READY_STATES == {RunState.ARMED, RunState.FINISHED, RunState.FAULT}


def test_a_rig_state_this_version_does_not_know_is_not_ready() -> None:
    assert _refusal(rig_state=42) == (Refusal.RIG_NOT_ARMED, "refused: the rig is not armed (state 42: no status)")


@pytest.mark.parametrize(
    ("facts", "code", "message"),
    [
        ({"lifecycle": "inactive"}, Refusal.NOT_ACTIVE, "refused: the actuator node is inactive, not active"),
        ({"run_in_progress": "r0"}, Refusal.BUSY, "refused: run 'r0' is in progress"),
        (
            {"daq_state": RunState.IDLE, "daq_reason": "configured"},
            Refusal.DAQ_NOT_ACQUIRING,
            "refused: the DAQ is not acquiring (state 0: configured)",
        ),
        (
            {"daq_state": RunState.FAULT, "daq_reason": ""},
            Refusal.DAQ_NOT_ACQUIRING,
            "refused: the DAQ is not acquiring (state 5: no reason given)",
        ),
        ({"command_readers": 0}, Refusal.NO_RIG, f"refused: no rig is listening on {COMMAND_TOPIC}"),
        ({"run_id": "../x"}, Refusal.BAD_RUN_ID, "refused: run id '../x' must be a plain name"),
        ({"run_id": ""}, Refusal.BAD_RUN_ID, "refused: run id '' must be a plain name"),
        (
            {"sample_period": 5e-4},
            Refusal.RATE_MISMATCH,
            "refused: the DAQ samples at 2000 Hz (sample period 0.0005 s) but runs are planned at 1000 Hz",
        ),
        ({"sample_period": 4e-3}, Refusal.RATE_MISMATCH, "refused: the DAQ samples at 250 Hz"),
        ({"sample_period": 0.0}, Refusal.RATE_MISMATCH, "refused: the DAQ samples at no rate"),
    ],
)
def test_each_fact_refuses_with_its_code(facts: dict[str, Any], code: Refusal, message: str) -> None:
    got = _refusal(**facts)
    assert got is not None and got[0] is code
    assert got[1].startswith(message), got[1]


def test_the_rate_is_checked_once_samples_have_come_and_within_a_relative_1e_6() -> None:
    assert _refusal(sample_period=None) is None  # lockstep: no samples before the first run
    assert _refusal(sample_period=1e-3 * (1 + 5e-7)) is None
    assert _refusal(sample_period=1e-3 * (1 + 2e-6)) is not None
    assert rate_mismatch(1.0 / 3000.0, 3000.0) is None and rate_mismatch(float("nan"), 1000.0) is not None


def test_the_first_failing_check_answers() -> None:
    everything_wrong = {
        "lifecycle": "inactive",
        "run_in_progress": "r0",
        "daq_state": RunState.IDLE,
        "rig_state": RunState.IDLE,
        "command_readers": 0,
        "run_id": ".x",
        "sample_period": 5e-4,
    }
    order = [
        Refusal.NOT_ACTIVE,
        Refusal.BUSY,
        Refusal.DAQ_NOT_ACQUIRING,
        Refusal.RATE_MISMATCH,
        Refusal.RIG_NOT_ARMED,
        Refusal.NO_RIG,
    ]
    keys = ("lifecycle", "run_in_progress", "daq_state", "sample_period", "rig_state", "command_readers")
    fixed = dict(everything_wrong)
    for code, key in zip(order, keys, strict=True):
        got = _refusal(**fixed)
        assert got is not None and got[0] is code
        fixed[key] = READY[key]
    got = _refusal(**fixed)
    assert got is not None and got[0] is Refusal.BAD_RUN_ID


# ---------------------------------------------------------------------------- a campaign, run after run
def _rig_between_runs(status: RunState, **gaps: Any) -> RunState:
    """What the rig shows after a run ended in ``status`` (its arming decision, applied)."""
    wired: dict[str, Any] = {
        "expected_readers": {"daq"},
        "readers": ["daq"],
        "matched": 1,
        "command_writers": 1,
        "circuit_writers": 1,
    }
    decided = arming(status, **{**wired, **gaps})
    return decided[0] if decided is not None else status


@pytest.mark.parametrize("last", [RunState.FINISHED, RunState.FAULT])
def test_the_next_run_starts_after_a_finished_or_a_failed_one_on_a_wired_loop(last: RunState) -> None:
    shown = _rig_between_runs(last)
    assert shown is last  # the last run's outcome stays on show, the next run may start on it
    assert _refusal(rig_state=shown) is None


def test_no_run_starts_after_a_run_once_the_loop_is_broken() -> None:
    shown = _rig_between_runs(RunState.FAULT, circuit_writers=0)  # the circuit model is gone
    assert shown is RunState.IDLE
    got = _refusal(rig_state=shown)
    assert got is not None and got[0] is Refusal.RIG_NOT_ARMED
    assert got[0] in TRANSIENT_REFUSALS  # a caller retries it for a few seconds, then gives up


# ---------------------------------------------------------------------------- stopping the run in progress
def _stop(source: Any, state: int, cause: int = StopCause.NONE, run_id: str = "r1", reason: str = "why") -> Any:
    return status_stop(source, state=state, reason=reason, cause=cause, run_id=run_id, current_run="r1")


@pytest.mark.parametrize(
    ("source", "cause", "expected"),
    [
        ("rig", StopCause.NONE, StopCause.RIG_FAULT),
        ("rig", StopCause.CIRCUIT_NOT_ALIVE, StopCause.CIRCUIT_NOT_ALIVE),
        ("rig", StopCause.COMMAND_TIMEOUT, StopCause.COMMAND_TIMEOUT),
        ("rig", StopCause.GUARD_TRIP, StopCause.GUARD_TRIP),  # the guard's trip seen by the rig first
        ("rig", 999, StopCause.RIG_FAULT),  # a code this version does not know
        ("circuit", StopCause.GUARD_TRIP, StopCause.GUARD_TRIP),
        ("circuit", StopCause.NONE, StopCause.CIRCUIT_ERROR),
        ("circuit", 999, StopCause.CIRCUIT_ERROR),
    ],
)
def test_a_fault_of_this_run_stops_it_with_the_cause_it_gave(source: str, cause: int, expected: StopCause) -> None:
    prefix = {"rig": "rig fault: ", "circuit": "circuit model: "}[source]
    assert _stop(source, RunState.FAULT, cause) == StopOrder(f"{prefix}why", RunState.FAULT, expected)


@pytest.mark.parametrize("source", ["rig", "circuit"])
def test_a_fault_of_another_run_or_any_other_state_does_not_stop_the_run(source: str) -> None:
    assert _stop(source, RunState.FAULT, StopCause.GUARD_TRIP, run_id="r0") is None  # the last run's, repeated
    assert _stop(source, RunState.FAULT, run_id="") is None
    for state in set(RunState) - {RunState.FAULT}:
        assert _stop(source, state, StopCause.GUARD_TRIP) is None, state


@pytest.mark.parametrize("state", sorted(set(RunState) - {RunState.ARMED}))
def test_the_daq_leaving_armed_stops_any_run_as_a_daq_fault(state: RunState) -> None:
    for run_id in ("r1", "r0", ""):  # the DAQ's status need not name the run
        order = _stop("daq", state, StopCause.GUARD_TRIP, run_id=run_id, reason="device gone")
        assert order == StopOrder("the DAQ stopped acquiring: device gone", RunState.FAULT, StopCause.DAQ_FAULT)
    assert _stop("daq", state, reason="").reason == "the DAQ stopped acquiring: no reason given"


def test_the_daq_acquiring_stops_nothing() -> None:
    assert _stop("daq", RunState.ARMED) is None


def test_the_labs_load_limit_fault_on_the_daq_stops_its_run_as_the_rigs_and_the_daq_still_acquires() -> None:
    """The lab's DAQ faults the run it names on the load limit and goes on acquiring (its AO plays the stop)."""
    assert ACQUIRING_FAULTS == {StopCause.LOAD_LIMIT}
    reason = "load limit: the actuator pushes 16000 N"
    expected = StopOrder(f"rig fault: {reason}", RunState.FAULT, StopCause.LOAD_LIMIT)
    for source in ("daq", "rig"):  # the lab's actuator reads the rig on the DAQ's status: both agree
        assert _stop(source, RunState.FAULT, StopCause.LOAD_LIMIT, reason=reason) == expected
    assert _stop("daq", RunState.FAULT, StopCause.LOAD_LIMIT, run_id="r0") is None  # the last run's outcome
    assert daq_acquiring(RunState.FAULT, StopCause.LOAD_LIMIT) and daq_acquiring(RunState.ARMED, StopCause.NONE)
    for cause in (StopCause.DAQ_FAULT, StopCause.NONE, StopCause.GUARD_TRIP):
        assert not daq_acquiring(RunState.FAULT, cause)
    # The next run may start while the DAQ shows the last run's load limit fault, as after a rig's fault.
    facts = {"daq_state": RunState.FAULT, "daq_cause": StopCause.LOAD_LIMIT, "rig_state": RunState.FAULT}
    assert _refusal(**facts) is None
    refused = _refusal(**{**facts, "daq_cause": StopCause.DAQ_FAULT, "daq_reason": "[buffer-overrun] lost"})
    assert refused is not None and refused[0] is Refusal.DAQ_NOT_ACQUIRING


@pytest.mark.parametrize("source", ["rig", "circuit", "daq"])
def test_no_status_stops_a_run_when_none_is_in_progress(source: str) -> None:
    assert status_stop(source, state=RunState.FAULT, reason="x", cause=0, run_id="", current_run=None) is None  # type: ignore[arg-type]
    assert status_stop(source, state=RunState.IDLE, reason="x", cause=0, run_id="", current_run=None) is None  # type: ignore[arg-type]


def test_an_unknown_source_is_refused() -> None:
    with pytest.raises(ParameterError, match="status source"):
        status_stop("recorder", state=RunState.FAULT, reason="x", cause=0, run_id="r1", current_run="r1")  # type: ignore[arg-type]
