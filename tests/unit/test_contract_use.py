"""The contract is written once: no topic literal, parameter declaration or QoS profile elsewhere.

Reads the product's source (fosusp_core, bench_nodes, fosusp_bringup) as Python syntax trees:
docstrings and comments may name a topic, code may not spell one; no code may branch on what a
response message or a status's reason says (refusals and stops have codes:
fosusp_core.contract.Refusal, StopCause); no node declares a
parameter but through its tuple of specs (fosusp_core.contract.ParamSpec, bench_nodes.params),
and no QoSProfile is built but by bench_nodes.qos from the contract's specs.
"""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = (
    ROOT / "fosusp_core" / "src" / "fosusp_core",
    ROOT / "bench_nodes" / "bench_nodes",
    ROOT / "bringup_scripts" / "src" / "fosusp_bringup",
)
CONTRACT = ROOT / "fosusp_core" / "src" / "fosusp_core" / "contract.py"
CONTRACT_FILES = frozenset({CONTRACT, CONTRACT.with_name("contract_params.py")})
DECLARER = ROOT / "bench_nodes" / "bench_nodes" / "params.py"
QOS = ROOT / "bench_nodes" / "bench_nodes" / "qos.py"
DECLARER_METHODS = frozenset({"number", "integer", "choice", "text", "flag"})
"""Declarer methods (public or ``_``-private) that take a parameter's name first."""
DECLARER_NAMES = frozenset({"p", "params", "declarer"})
"""How the nodes spell their Declarer (``p = self.params``): other objects have ``number`` methods too."""
SPEC_MAKERS = frozenset({"ParamSpec", "real", "integer", "choice", "text", "flag"})
WIRE_PREFIXES = ("/rig/", "/recorder/")
WIRE_NAMES = {"/diagnostics", "/rig/"}


def _sources() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in pkg.rglob("*.py") if p not in CONTRACT_FILES)


def _docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                ids.add(id(first.value))
    # attribute docstrings: a bare string right after an assignment
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list):
            for a, b in itertools.pairwise(body):
                if isinstance(a, (ast.Assign, ast.AnnAssign)) and isinstance(b, ast.Expr):
                    if isinstance(b.value, ast.Constant):
                        ids.add(id(b.value))
    return ids


def test_no_topic_or_service_literal_outside_the_contract() -> None:
    found = []
    for path in _sources():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docs = _docstrings(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
                text = node.value
                if text in WIRE_NAMES or (text.startswith(WIRE_PREFIXES) and " " not in text):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {text!r}")
    assert found == [], "topic literals outside fosusp_core/contract.py:\n" + "\n".join(found)


TEXT_FIELDS = ("message", "reason")
"""Words for people: a response's ``message``, a status's or a result's ``reason``. Codes decide
(``Refusal``, ``RunState``, ``StopCause``)."""


def _is_text(node: ast.AST) -> bool:
    """``x.reason`` or ``x.message``, also as ``str(x.reason)``."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "str" and node.args:
        node = node.args[0]
    return isinstance(node, ast.Attribute) and node.attr in TEXT_FIELDS


def _text_decisions(tree: ast.AST) -> list[int]:
    """Lines that decide on a text field: ``... in x.reason``, ``x.message == ...``, ``x.reason.startswith(...)``."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare) and any(_is_text(side) for side in (node.left, *node.comparators)):
            lines.append(node.lineno)
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("startswith", "endswith", "find", "index")
            and _is_text(node.func.value)
        ):
            lines.append(node.lineno)
    return lines


def test_no_code_decides_on_the_text_of_a_message_or_a_reason() -> None:
    found = []
    for path in _sources():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found += [f"{path.relative_to(ROOT)}:{line}" for line in _text_decisions(tree)]
    assert found == [], "decisions on a message's or a reason's text:\n" + "\n".join(found)


def _is_state(node: ast.AST) -> bool:
    inner = node.args[0] if isinstance(node, ast.Call) and node.args else node  # int(msg.state)
    return isinstance(inner, ast.Attribute) and inner.attr == "state"


def test_no_run_state_as_a_bare_integer() -> None:
    found = []
    for path in _sources():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Compare) and _is_state(node.left):
                for right in node.comparators:
                    values = right.elts if isinstance(right, (ast.Tuple, ast.List, ast.Set)) else [right]
                    if any(isinstance(v, ast.Constant) and isinstance(v.value, int) for v in values):
                        found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert found == [], "run states as bare integers (use fosusp_core.contract.RunState):\n" + "\n".join(found)


def test_the_checks_see_a_literal_and_a_text_decision_when_there_is_one() -> None:
    bad = ast.parse('t = "/rig/daq/samples"\nif "not armed" in resp.message:\n    pass\n')
    consts = [n for n in ast.walk(bad) if isinstance(n, ast.Constant) and n.value == "/rig/daq/samples"]
    assert consts and id(consts[0]) not in _docstrings(bad)
    assert _text_decisions(bad) == [2]
    on_reason = ast.parse(
        'if result.reason.startswith("passivity"):\n    pass\nok = result.cause is StopCause.GUARD_TRIP\n'
        'stopped = str(msg.reason).startswith("stopped on request")\n'
    )
    assert _text_decisions(on_reason) == [1, 4]


def _parameter_declarations(tree: ast.AST, *, declarer: bool = False) -> list[int]:
    """Lines that declare a parameter outside the contract: a ``declare_parameter(...)`` call
    (unless ``declarer``: the one place that turns specs into declarations), a Declarer method
    called with a literal name, or a ``ParamSpec`` built."""
    lines = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        attr = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else ""
        owner = func.value if isinstance(func, ast.Attribute) else None
        on_declarer = (isinstance(owner, ast.Name) and owner.id in DECLARER_NAMES) or (
            isinstance(owner, ast.Attribute) and owner.attr.lstrip("_") in DECLARER_NAMES
        )
        literal_name = (
            bool(node.args) and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
        )
        if attr == "declare_parameter" and not declarer:
            lines.append(node.lineno)
        elif on_declarer and attr.lstrip("_") in DECLARER_METHODS and literal_name and not declarer:
            lines.append(node.lineno)
        elif attr == "ParamSpec" or (
            isinstance(func, ast.Attribute)
            and attr in SPEC_MAKERS
            and isinstance(func.value, ast.Name)
            and func.value.id == "ParamSpec"
        ):
            lines.append(node.lineno)
    return lines


def _qos_constructions(tree: ast.AST) -> list[int]:
    """Lines that build a ``QoSProfile`` (by name or as ``rclpy.qos.QoSProfile``)."""
    return [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and (
            (isinstance(node.func, ast.Name) and node.func.id == "QoSProfile")
            or (isinstance(node.func, ast.Attribute) and node.func.attr == "QoSProfile")
        )
    ]


def test_no_parameter_is_declared_outside_the_contract() -> None:
    found = []
    for path in _sources():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found += [f"{path.relative_to(ROOT)}:{n}" for n in _parameter_declarations(tree, declarer=path == DECLARER)]
    assert found == [], "parameters declared outside fosusp_core/contract.py (use a ParamSpec tuple):\n" + "\n".join(
        found
    )


def test_no_qos_profile_is_built_outside_qos_py() -> None:
    found = []
    for path in _sources():
        if path != QOS:
            found += [f"{path.relative_to(ROOT)}:{n}" for n in _qos_constructions(ast.parse(path.read_text("utf-8")))]
    assert found == [], "QoS profiles built outside bench_nodes/qos.py (add a QosSpec to the contract):\n" + "\n".join(
        found
    )


@pytest.mark.parametrize(
    "source",
    [
        'node.declare_parameter("rate_hz", 1000.0)',
        "self.declare_parameter(name, value, descriptor)",
        'p.number("rate_hz", 1000.0, 100.0, 1e4, "Hz", "sample rate")',
        'self.params.choice("mode", "lockstep", ("lockstep", "realtime"), "pacing")',
        'p._flag("drive_current", True, "drive it")',
        'X = ParamSpec.real("x", 1.0, lo=0.0, hi=2.0, unit="s", description="d")',
        'X = ParamSpec(name="x", kind="text", default="", description="d")',
    ],
)
def test_the_declaration_check_sees_a_planted_declaration(source: str) -> None:
    assert _parameter_declarations(ast.parse(source)) == [1]


def test_the_declaration_check_passes_a_declaration_from_specs() -> None:
    ok = "p.declare_all(SIM_RIG_PARAMS)\nmode = p.s('mode')\nrandom.choice(names)\ns.number('slope', 'm/s per V')\n"
    assert _parameter_declarations(ast.parse(ok)) == []
    inside = 'self._node.declare_parameter(name, default, descriptor)\nself._number(spec.name, 1.0, 0.0, 2.0, "s", "d")'
    assert _parameter_declarations(ast.parse(inside), declarer=True) == []


@pytest.mark.parametrize(
    "source",
    [
        "q = QoSProfile(depth=10)",
        "q = rclpy.qos.QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10)",
    ],
)
def test_the_qos_check_sees_a_planted_profile(source: str) -> None:
    assert _qos_constructions(ast.parse(source)) == [1]
    assert _qos_constructions(ast.parse("q = to_qos(STATUS_PROFILE)")) == []
