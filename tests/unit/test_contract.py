"""The wire contract (fosusp_core.contract) against the interface files it mirrors."""

from __future__ import annotations

import re
from pathlib import Path

from fosusp_core.contract import FINAL_STATES, TRANSIENT_REFUSALS, Refusal, RunState, StopCause, run_id_problem

IFACE = Path(__file__).resolve().parents[2] / "ros_ws" / "src" / "fosusp_interfaces"


def _constants(path: Path, prefix: str) -> dict[str, int]:
    found = re.findall(rf"^uint8 {prefix}(\w+) = (\d+)", path.read_text(encoding="utf-8"), flags=re.M)
    return {name: int(value) for name, value in found}


def test_run_states_are_the_rig_status_constants() -> None:
    consts = _constants(IFACE / "msg" / "RigStatus.msg", "STATE_")
    assert consts == {s.name: int(s) for s in RunState}
    assert {s for s in RunState if s.final} == FINAL_STATES == {RunState.FINISHED, RunState.FAULT, RunState.ESTOP}


def test_refusal_codes_are_the_start_run_constants() -> None:
    text = (IFACE / "srv" / "StartRun.srv").read_text(encoding="utf-8")
    consts = _constants(IFACE / "srv" / "StartRun.srv", "REFUSED_")
    accepted = re.search(r"^uint8 ACCEPTED = (\d+)", text, flags=re.M)
    assert accepted is not None and int(accepted.group(1)) == Refusal.ACCEPTED == 0
    assert consts == {r.name: int(r) for r in Refusal if r is not Refusal.ACCEPTED}
    assert Refusal.UNSAFE_PROFILE not in TRANSIENT_REFUSALS and Refusal.BAD_SPEC not in TRANSIENT_REFUSALS


def test_stop_causes_are_the_rig_status_constants() -> None:
    consts = _constants(IFACE / "msg" / "RigStatus.msg", "CAUSE_")
    assert consts == {c.name: int(c) for c in StopCause}
    assert StopCause.NONE == 0
    assert re.search(r"^uint8 cause$", (IFACE / "msg" / "RigStatus.msg").read_text(encoding="utf-8"), flags=re.M)


def test_a_received_cause_of_none_or_of_a_later_version_is_the_default() -> None:
    assert StopCause.received(11, StopCause.RIG_FAULT) is StopCause.GUARD_TRIP
    assert StopCause.received(0, StopCause.RIG_FAULT) is StopCause.RIG_FAULT
    assert StopCause.received(200, StopCause.CIRCUIT_ERROR) is StopCause.CIRCUIT_ERROR


def test_a_run_controllers_cause_is_its_code_and_a_final_state_without_one_has_the_states() -> None:
    assert StopCause.of_run(RunState.FINISHED, StopCause.STOP_REQUEST) is StopCause.STOP_REQUEST
    assert StopCause.of_run(RunState.ESTOP, StopCause.GUARD_TRIP) is StopCause.GUARD_TRIP
    got = {s: StopCause.of_run(s, StopCause.NONE) for s in RunState}
    assert got[RunState.ESTOP] is StopCause.ESTOP and got[RunState.FAULT] is StopCause.RIG_FAULT
    assert {s for s, c in got.items() if c is StopCause.NONE} == set(RunState) - {RunState.ESTOP, RunState.FAULT}


def test_a_state_or_cause_written_as_a_word_reads_back_as_its_code() -> None:
    for enum in (RunState, StopCause):
        for code in enum:
            assert code.label == code.name.lower() and enum.from_label(code.label, None) is code
    # Not a word this version wrote: the default, whether unknown, in another case or not text.
    assert StopCause.from_label("GUARD_TRIP", StopCause.RIG_FAULT) is StopCause.RIG_FAULT
    assert StopCause.from_label("lost_in_space", StopCause.RIG_FAULT) is StopCause.RIG_FAULT
    assert RunState.from_label(None, RunState.IDLE) is RunState.IDLE
    assert RunState.from_label(5, RunState.IDLE) is RunState.IDLE


def test_a_run_id_must_be_a_plain_name_for_its_bag_folder() -> None:
    assert run_id_problem("class-c-20_r0") is None
    for bad in ("", "a/b", "../up", ".hidden"):
        problem = run_id_problem(bad)
        assert problem is not None and repr(bad) in problem and "plain name" in problem
