"""The wire contract is written once: no topic literal and no decision on a message's text elsewhere.

Reads the product's source (fosusp_core, bench_nodes, fosusp_bringup) as Python syntax trees:
docstrings and comments may name a topic, code may not spell one; no code may branch on what a
response message says (refusals have codes: fosusp_core.contract.Refusal).
"""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = (
    ROOT / "fosusp_core" / "src" / "fosusp_core",
    ROOT / "bench_nodes" / "bench_nodes",
    ROOT / "bringup_scripts" / "src" / "fosusp_bringup",
)
CONTRACT = ROOT / "fosusp_core" / "src" / "fosusp_core" / "contract.py"
WIRE_PREFIXES = ("/rig/", "/recorder/")
WIRE_NAMES = {"/diagnostics", "/rig/"}


def _sources() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in pkg.rglob("*.py") if p != CONTRACT)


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


def test_no_code_decides_on_the_text_of_a_response_message() -> None:
    found = []
    for path in _sources():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            # "... in resp.message" / "resp.message.startswith(...)" / "resp.message == ..."
            if isinstance(node, ast.Compare):
                for side in (node.left, *node.comparators):
                    if isinstance(side, ast.Attribute) and side.attr == "message":
                        found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr in ("startswith", "endswith", "find", "index")
                and isinstance(node.func.value, ast.Attribute)
                and node.func.value.attr == "message"
            ):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert found == [], "decisions on a message's text:\n" + "\n".join(found)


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
    compares = [n for n in ast.walk(bad) if isinstance(n, ast.Compare)]
    assert consts and id(consts[0]) not in _docstrings(bad)
    assert any(isinstance(c.comparators[0], ast.Attribute) and c.comparators[0].attr == "message" for c in compares)
