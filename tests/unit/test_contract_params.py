"""Node parameters and QoS profiles in the contract: each spec sound, shared ones shared, and the
nodes (in this process, real rclpy, an isolated domain) declaring exactly their tuple."""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from typing import Any

import pytest
import rclpy
from fosusp_core.contract import PARAMS_BY_NODE, ParamSpec, QosSpec
from rcl_interfaces.msg import ParameterType
from rclpy.signals import SignalHandlerOptions

from fosusp_core import contract as C

ALL_SPECS = sorted({id(s): s for t in PARAMS_BY_NODE.values() for s in t}.values(), key=lambda s: s.name)
NODE_CLASSES = {
    "sim_rig": ("bench_nodes.sim_rig_node", "SimRigNode"),
    "actuator": ("bench_nodes.actuator_node", "ActuatorNode"),
    "circuit_model": ("bench_nodes.circuit_model_node", "CircuitModelNode"),
    "daq": ("bench_nodes.daq_node", "DaqNode"),
    "recorder": ("bench_nodes.recorder_node", "RecorderNode"),
}
ROS_TYPES = {
    "float": ParameterType.PARAMETER_DOUBLE,
    "int": ParameterType.PARAMETER_INTEGER,
    "choice": ParameterType.PARAMETER_STRING,
    "text": ParameterType.PARAMETER_STRING,
    "bool": ParameterType.PARAMETER_BOOL,
}


# ---------------------------------------------------------------------------- the specs
@pytest.mark.parametrize("spec", ALL_SPECS, ids=lambda s: s.name)
def test_every_spec_is_sound(spec: ParamSpec) -> None:
    assert spec.name and spec.description
    if spec.kind in ("float", "int"):
        assert spec.lo is not None and spec.hi is not None
        assert spec.lo <= spec.default <= spec.hi  # type: ignore[operator]
    if spec.kind == "float":
        assert isinstance(spec.default, float) and spec.unit
    if spec.kind == "int":
        assert isinstance(spec.default, int) and not isinstance(spec.default, bool)
    if spec.kind == "choice":
        assert spec.default in spec.choices
    if spec.kind == "bool":
        assert isinstance(spec.default, bool)
    assert spec.problem() == ""


@pytest.mark.parametrize(
    ("make", "why"),
    [
        (lambda: ParamSpec.real("x", 2.0, lo=0.0, hi=1.0, unit="s", description="d"), "outside"),
        (lambda: ParamSpec.real("x", 0.5, lo=0.0, hi=1.0, unit="", description="d"), "unit"),
        (lambda: ParamSpec.integer("x", 0, lo=1, hi=3, description="d"), "outside"),
        (lambda: ParamSpec.choice("x", "c", choices=("a", "b"), description="d"), "choices"),
        (lambda: ParamSpec.text("x", "", description=""), "description"),
        (lambda: ParamSpec(name="x", kind="text", default="", lo=0.0, hi=1.0, description="d"), "range"),
        (lambda: ParamSpec(name="x", kind="int", default=True, lo=0, hi=1, description="d"), "not a int"),
        (lambda: ParamSpec(name="x", kind="bool", default=1, description="d"), "not a bool"),
    ],
)
def test_a_contradictory_spec_is_refused(make: Any, why: str) -> None:
    with pytest.raises(ValueError, match=why):
        make()


def test_each_node_names_a_parameter_once_and_shared_parameters_are_one_object() -> None:
    holders: dict[str, dict[int, ParamSpec]] = {}
    for specs in PARAMS_BY_NODE.values():
        names = [s.name for s in specs]
        assert len(names) == len(set(names))
        for s in specs:
            holders.setdefault(s.name, {})[id(s)] = s
    distinct = {name for name, objs in holders.items() if len(objs) > 1}
    # The same name meaning different things: the nodes' poll periods, the two modes and the
    # status periods of the DAQ's and the run controller's statuses.
    assert distinct == {"poll_period", "mode", "status_period"}
    for shared in (C.RATE_HZ, C.OUSTALOUP_CELLS, C.OUSTALOUP_BAND_LOW, C.LIVELINESS_LEASE, C.BENCH):
        takers = [n for n, specs in PARAMS_BY_NODE.items() if any(s is shared for s in specs)]
        assert len(takers) >= 2, shared.name
    assert all(C.EXECUTOR in specs and C.RUN_DIR in specs for specs in PARAMS_BY_NODE.values())


def test_defaults_come_from_their_core_home() -> None:
    from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS

    assert C.OUSTALOUP_CELLS.default == DEFAULT_CELLS
    assert (C.OUSTALOUP_BAND_LOW.default, C.OUSTALOUP_BAND_HIGH.default) == DEFAULT_BAND
    assert C.LIVELINESS_LEASE.default == C.CIRCUIT_LEASE_S == C.CIRCUIT_STATE_PROFILE.liveliness_lease
    assert C.RIG_STATUS_TOPIC_PARAM.default == C.RIG_STATUS_TOPIC
    assert C.REQUIRED_TOPICS_PARAM.default.split(",") == list(C.RECORDER_REQUIRED_TOPICS)  # type: ignore[union-attr]


def test_choices_match_what_the_nodes_can_build() -> None:
    from bench_nodes.backends import BACKENDS
    from bench_nodes.circuit_model_node import IO_PATHS
    from bench_nodes.runtime import EXECUTORS

    daq = {s.name: s for s in C.DAQ_PARAMS}
    assert daq["backend"].choices == tuple(BACKENDS)
    assert IO_PATHS == ("topic", "hwtsp") and EXECUTORS == C.EXECUTOR.choices == ("events", "single_threaded")


# ---------------------------------------------------------------------------- QoS
def test_qos_specs_become_the_bench_profiles() -> None:
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, ReliabilityPolicy

    from bench_nodes import qos

    for profile, depth, durability in (
        (qos.SENSOR, 2000, DurabilityPolicy.VOLATILE),
        (qos.COMMAND, 2000, DurabilityPolicy.VOLATILE),
        (qos.STATUS, 10, DurabilityPolicy.TRANSIENT_LOCAL),
        (qos.SUMMARY, 32, DurabilityPolicy.TRANSIENT_LOCAL),
        (qos.DIAGNOSTICS, 50, DurabilityPolicy.VOLATILE),
    ):
        assert profile.history == HistoryPolicy.KEEP_LAST and profile.depth == depth
        assert profile.reliability == ReliabilityPolicy.RELIABLE and profile.durability == durability
    circuit = qos.circuit_state_qos(0.25)
    assert circuit.liveliness == LivelinessPolicy.AUTOMATIC and circuit.depth == 2000
    assert circuit.liveliness_lease_duration == Duration(seconds=0.25)
    assert qos.circuit_state_qos().liveliness_lease_duration == Duration(seconds=C.CIRCUIT_LEASE_S)
    best_effort = qos.to_qos(QosSpec(depth=3, reliable=False))
    assert best_effort.reliability == ReliabilityPolicy.BEST_EFFORT
    reader = qos.matching(qos.STATUS)
    assert reader.durability == DurabilityPolicy.TRANSIENT_LOCAL and reader.depth == qos.SENSOR.depth
    assert qos.matching(best_effort).reliability == ReliabilityPolicy.BEST_EFFORT
    with pytest.raises(ValueError, match="depth"):
        QosSpec(depth=0)
    with pytest.raises(ValueError, match="lease"):
        QosSpec(depth=1, liveliness_lease=0.0)


# ---------------------------------------------------------------------------- the nodes
@pytest.fixture
def ros_args(ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> Iterator[list[str]]:
    """rclpy initialised by the test (with its ``--ros-args``), shut down after it."""
    for key in ("ROS_LOCALHOST_ONLY", "_ROS_WHEELS_BOOTSTRAP_COMPLETE"):
        monkeypatch.delenv(key, raising=False)
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    args = ["test", "--ros-args"]
    yield args
    if rclpy.ok():
        rclpy.shutdown()


def _node(name: str) -> Any:
    module, cls = NODE_CLASSES[name]
    return getattr(importlib.import_module(module), cls)()


@pytest.mark.parametrize("name", sorted(NODE_CLASSES))
def test_each_node_declares_exactly_its_tuple(name: str, ros_args: list[str]) -> None:
    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    node = _node(name)
    try:
        specs = {s.name: s for s in PARAMS_BY_NODE[name]}
        declared = set(node._parameters) - {"use_sim_time", "start_type_description_service"}
        assert declared == set(specs)
        for spec in specs.values():
            assert node.get_parameter(spec.name).value == spec.default
            d = node.describe_parameter(spec.name)
            assert d.type == ROS_TYPES[spec.kind] and spec.description in d.description
            if spec.kind == "float":
                (r,) = d.floating_point_range
                assert (r.from_value, r.to_value) == (spec.lo, spec.hi) and f"[{spec.unit}]" in d.description
            if spec.kind == "int":
                (r,) = d.integer_range
                assert (r.from_value, r.to_value) == (spec.lo, spec.hi)
    finally:
        node.destroy_node()


@pytest.mark.parametrize(
    ("override", "says"),
    [
        ("rate_hz:=50.0", r"rate_hz.*100 \.\. 10000 Hz"),
        ("rate_hz:=1000", r"rate_hz must be a float"),
        ("backend:=labview", r"backend = 'labview': must be one of"),
        ("drive_current:=1", r"drive_current must be a bool"),
    ],
)
def test_a_bad_value_is_refused_with_the_spec_range(override: str, says: str, ros_args: list[str]) -> None:
    from bench_nodes.params import BadParameter

    rclpy.init(args=[*ros_args, "-p", override], signal_handler_options=SignalHandlerOptions.NO)
    with pytest.raises(BadParameter, match=says):
        _node("daq")


# ---------------------------------------------------------------------------- checks without a node
_PROBES: dict[str, tuple[object, ...]] = {
    "float": (0.0, -1.0, 1e300, float("nan"), 1, True, "1.0"),
    "int": (0, -1, 2**31, 1.0, False, "1"),
    "choice": ("", "nope", 1, True),
    "text": ("", "a, b", 1.5, True),
    "bool": (True, False, 1, "true"),
}
"""Values to give each kind at start-up besides the spec's ends and default: out of range, wrong types."""


def _probes(spec: ParamSpec) -> list[object]:
    values = [spec.default, *_PROBES[spec.kind], *spec.choices]
    if spec.lo is not None and spec.hi is not None:  # the ends, just inside and just outside them
        lo, hi = spec.lo, spec.hi
        step = 1 if spec.kind == "int" else 1e-3 * max(abs(hi - lo), 1e-9)
        kind = int if spec.kind == "int" else float
        values += [kind(v) for v in (lo, hi, lo - step, hi + step, lo + step, hi - step)]
    return values


def test_a_spec_refuses_exactly_what_the_node_refuses(ros_args: list[str]) -> None:
    """``ParamSpec.refusal`` (the campaign's check before a graph starts) against a real rclpy node
    declaring the same spec through ``Declarer`` with the value given at start-up."""
    from bench_nodes.params import BadParameter, Declarer
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("probe")
    declarer = Declarer(node)
    answers = {True: 0, False: 0}
    try:
        for spec in ALL_SPECS:
            for value in _probes(spec):
                # What a params file gives at start-up: the override the declaration takes.
                node._parameter_overrides = {spec.name: Parameter(spec.name, value=value)}
                try:
                    declarer.declare(spec)
                    refused = False
                except BadParameter:
                    refused = True
                if node.has_parameter(spec.name):
                    node.undeclare_parameter(spec.name)
                assert (spec.refusal(value) != "") == refused, (spec.name, value, spec.refusal(value))
                answers[refused] += 1
    finally:
        node.destroy_node()
    assert answers[True] > 4 * len(ALL_SPECS) and answers[False] > 2 * len(ALL_SPECS), answers
