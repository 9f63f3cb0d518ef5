"""A session's reconfiguration, checked before any node changes (fosusp_bringup.reconfigure_check)."""

from __future__ import annotations

import pytest
from fosusp_bringup.graph_config import HW_NODES, NODES
from fosusp_bringup.reconfigure_check import (
    ReconfigureRefused,
    earlier_values,
    flat_values,
    reconfigure_problem,
    strut_spec,
)
from fosusp_core.contract import Refusal

SIM = tuple(n for n, _ in NODES)
LAB = tuple(n for n, _ in HW_NODES)


def test_values_the_nodes_take_pass_and_nested_sections_are_dotted_names() -> None:
    every = {n: {"suspension": "preset:passive"} for n in ("sim_rig", "circuit_model", "daq")}
    assert reconfigure_problem({**every, "actuator": {"limits": {"velocity": 2}}}, nodes=SIM) == ""
    assert flat_values({"actuator": {"limits": {"velocity": 2}}}) == {"actuator": {"limits.velocity": 2.0}}


@pytest.mark.parametrize(
    ("values", "nodes", "said"),
    [
        ({"actuator": {"limits": {"velocity": -2.0}}}, SIM, "limits.velocity = -2.0 is not allowed"),
        ({"actuator": {"nosuch": 1}}, SIM, "unknown key nosuch"),
        ({"sim_rig": {"suspension": "preset:passive"}}, LAB, "this graph has no node 'sim_rig'"),
        ({"circuit_model": 3}, SIM, "must be a mapping"),
        ({"sim_rig": {"suspension": "preset:passive"}}, SIM, "(given: sim_rig 'preset:passive')"),
        (
            {n: {"suspension": "preset:passive"} for n in ("sim_rig", "circuit_model")},
            SIM,
            "sim_rig and circuit_model and daq take the same strut",
        ),
    ],
)
def test_what_a_node_would_refuse_is_said_in_one_line(values: dict, nodes: tuple[str, ...], said: str) -> None:
    problem = reconfigure_problem(values, nodes=nodes)
    assert said in problem and problem.startswith("reconfigure: ") and "\n" not in problem


def test_on_the_lab_graph_the_circuit_model_and_the_daq_take_the_strut_together() -> None:
    """The DAQ's load limit check uses the strut's static wheel load: a strut for the circuit
    model alone would leave it checking another strut's."""
    both = {n: {"suspension": "preset:passive"} for n in ("circuit_model", "daq")}
    assert reconfigure_problem(both, nodes=LAB) == ""
    alone = reconfigure_problem({"circuit_model": {"suspension": "preset:passive"}}, nodes=LAB)
    assert alone.startswith("reconfigure: circuit_model and daq take the same strut on this graph")


def test_a_strut_that_does_not_load_is_refused_and_a_relative_file_is_made_absolute() -> None:
    with pytest.raises(ReconfigureRefused) as err:
        strut_spec("preset:nosuch")
    assert err.value.code is Refusal.BAD_SPEC and "nosuch" in str(err.value)
    spec = strut_spec("config/suspensions/passive.yaml")
    assert spec.startswith("/") and spec.endswith("config/suspensions/passive.yaml")


def test_the_earlier_values_are_the_nodes_own_or_their_defaults() -> None:
    now = {"actuator": {"limits.velocity": 0.8}}
    back = earlier_values({"actuator": {"limits.velocity": 2.0, "limits.stroke": 0.5}}, now)
    assert back["actuator"]["limits.velocity"] == 0.8
    assert back["actuator"]["limits.stroke"] == 0.1  # the declared default
