"""Every GraphError says what kind of failure it is, so that a client decides on a code, not on text."""

from __future__ import annotations

import ast
import copy
import pickle
from pathlib import Path

import pytest
from fosusp_bringup.emulation_gate import EmulationRefused
from fosusp_bringup.graph_error import GraphError, GraphFailure
from fosusp_bringup.reconfigure_check import ReconfigureRefused
from fosusp_bringup.recording import RecordingError
from fosusp_bringup.ros_domain import DomainInUse
from fosusp_bringup.session import RunRefused
from fosusp_core.contract import Refusal

PRODUCT = Path(__file__).resolve().parents[2] / "bringup_scripts" / "src" / "fosusp_bringup"


def _graph_error_calls() -> list[tuple[str, int, ast.Call]]:
    calls = []
    for path in sorted(PRODUCT.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "GraphError":
                calls.append((path.name, node.lineno, node))
    return calls


def test_every_graph_error_the_product_raises_names_its_kind() -> None:
    calls = _graph_error_calls()
    assert len(calls) >= 15  # the walk found the raise sites
    unnamed = [f"{f}:{line}" for f, line, call in calls if not any(k.arg == "failure" for k in call.keywords)]
    assert unnamed == [], f"GraphError without failure=: {unnamed}"
    # A node process's own error class is raised through NodeProcess._error, which gives the kind.
    raw = []
    for path in sorted(PRODUCT.glob("*.py")):
        for fn in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(fn, ast.FunctionDef) or fn.name == "_error":
                continue
            raw += [
                f"{path.name}:{node.lineno}"
                for node in ast.walk(fn)
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "error"
                and isinstance(node.func.value, ast.Name) and node.func.value.id == "self"
            ]  # fmt: skip
    assert raw == [], f"self.error(...) without a kind: {raw}"


@pytest.mark.parametrize(
    "error",
    [
        RunRefused(Refusal.BAD_SPEC, "refused: bad road", Path("/bags/r1")),
        ReconfigureRefused(Refusal.BUSY, "refused: a run is in progress"),
        RecordingError("recorder: refused", Refusal.BUSY),
        RecordingError("the graph is not started", failure=GraphFailure.MISUSE),
        GraphError("node daq exited", failure=GraphFailure.NODE_EXITED),
    ],
)
def test_an_error_survives_pickle_and_copy_with_its_code_and_kind(error: GraphError) -> None:
    for again in (pickle.loads(pickle.dumps(error)), copy.copy(error)):
        assert type(again) is type(error) and str(again) == str(error) and again.failure is error.failure
        assert getattr(again, "code", None) == getattr(error, "code", None)
        assert getattr(again, "bag", None) == getattr(error, "bag", None)


@pytest.mark.parametrize(
    ("error", "kind"),
    [
        (DomainInUse("domain 7 is held"), GraphFailure.DOMAIN_IN_USE),
        (EmulationRefused("no margin"), GraphFailure.EMULATION_REFUSED),
        (RecordingError("recorder: refused", Refusal.BUSY), GraphFailure.RECORDER),
        (RunRefused(Refusal.BAD_SPEC, "refused: bad road"), GraphFailure.RUN_REFUSED),
        (ReconfigureRefused(Refusal.BUSY, "refused: a run is in progress"), GraphFailure.RECONFIGURE),
        (GraphError("something else"), GraphFailure.OTHER),
        (GraphError("start() the session first", failure=GraphFailure.MISUSE), GraphFailure.MISUSE),
        (RecordingError("the graph is not started", failure=GraphFailure.MISUSE), GraphFailure.MISUSE),
    ],
)
def test_each_error_class_has_its_kind_and_a_given_kind_wins(error: GraphError, kind: GraphFailure) -> None:
    assert error.failure is kind and isinstance(error, GraphError)


def test_a_run_before_start_is_misuse_by_code(tmp_path: Path) -> None:
    from fosusp_bringup.graph_config import load_config
    from fosusp_bringup.session import BenchSession

    session = BenchSession(load_config(), out=tmp_path / "s")
    with pytest.raises(GraphError) as err:
        session.run({"road": {"type": "bump", "height": 0.01, "length": 0.5, "speed": 1.0, "duration": 1.0}})
    assert err.value.failure is GraphFailure.MISUSE and "start()" in str(err.value)


def test_a_node_process_error_has_the_kind_given_unless_its_class_has_one(tmp_path: Path) -> None:
    from fosusp_bringup.graph import Graph
    from fosusp_bringup.graph_config import load_config
    from fosusp_bringup.recording import NodeProcess, Recorder

    graph = Graph(load_config(), run_dir=tmp_path / "runs")
    plain = NodeProcess(graph, "circuit_model", "bench_nodes.circuit_model_node", {})
    exited = plain._error("circuit_model exited with code -9", GraphFailure.NODE_EXITED)
    assert type(exited) is GraphError and exited.failure is GraphFailure.NODE_EXITED
    recorder = Recorder(graph, bag_dir=tmp_path / "bags")._error("recorder exited", GraphFailure.NODE_EXITED)
    assert isinstance(recorder, RecordingError) and recorder.failure is GraphFailure.RECORDER
