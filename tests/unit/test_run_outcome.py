"""How the launcher names a run's end: the final state's own word, so a summary, the campaign's
index and the report agree with the wire's codes."""

from __future__ import annotations

import json

from fosusp_bringup.graph import RunOutcome, _state_word
from fosusp_core.contract import FINAL_STATES, RunState


def test_every_final_state_has_its_outcome_and_the_outcome_is_the_states_word() -> None:
    for state in FINAL_STATES:
        outcome = RunOutcome.of(state)
        assert outcome == state.label and RunState.from_label(str(outcome), RunState.IDLE) is state
    # The launcher's own outcomes are no state's word: none can be read as a state.
    for own in (RunOutcome.REFUSED, RunOutcome.TIMEOUT, RunOutcome.RUNNING):
        assert RunState.from_label(str(own), RunState.IDLE) in (RunState.IDLE, RunState.RUNNING)
    # Written as plain words in the campaign's index (JSON) and in f-strings.
    assert json.dumps({"outcome": RunOutcome.FAULT}) == '{"outcome": "fault"}'
    assert f"{RunOutcome.ESTOP}" == "estop"


def test_the_progress_line_names_each_state_and_an_unknown_code() -> None:
    assert [_state_word(int(s)) for s in RunState] == [
        "idle",
        "armed",
        "running",
        "ramping down",
        "finished",
        "FAULT",
        "ESTOP",
    ]
    assert _state_word(99) == "state 99"
