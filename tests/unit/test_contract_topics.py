"""The bench graph's topic table (fosusp_core.contract_topics) against the nodes, the docs and the CLI."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest
from fosusp_bringup.cli import main
from fosusp_core.contract_topics import TOPICS, topic, topics_table

from fosusp_core import contract

ROOT = Path(__file__).resolve().parents[2]
NODES = ROOT / "bench_nodes" / "bench_nodes"


def test_every_topic_of_the_contract_is_in_the_table_once() -> None:
    names = [t.name for t in TOPICS]
    constants = {getattr(contract, n) for n in dir(contract) if n.endswith("_TOPIC")}
    assert len(names) == len(set(names)) and set(names) == constants
    with pytest.raises(KeyError, match="no topic '/rig/nosuch' on the bench graph; its topics: /rig/daq/samples"):
        topic("/rig/nosuch")


def _publishers() -> list[tuple[str, str, str, str]]:
    """(file stem, message type, topic constant, QoS name) of every create_publisher call of the nodes."""
    out = []
    for path in sorted(NODES.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "create_publisher":
                kind, name, qos = node.args[:3]
                assert isinstance(kind, ast.Name) and isinstance(name, ast.Name), ast.dump(node)
                out.append((path.stem, kind.id, name.id, ast.unparse(qos)))
    return out


def test_every_publisher_of_the_nodes_is_the_table_s_type_and_node() -> None:
    found = _publishers()
    assert len(found) >= 10
    for stem, kind, constant, _qos in found:
        spec = topic(getattr(contract, constant))
        assert spec.type.endswith(f"/msg/{kind}"), (stem, constant)
        if stem.endswith("_node") and stem != "recorder_node":
            assert stem.removesuffix("_node") in spec.publishers, (stem, constant)
    published = {getattr(contract, c) for _, _, c, _ in found}
    assert published == {t.name for t in TOPICS}


def test_the_session_doc_holds_the_table_as_built() -> None:
    doc = (ROOT / "docs" / "SESSION.md").read_text(encoding="utf-8")
    assert topics_table() in doc


def test_fosusp_topics_prints_the_table_and_its_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["topics"]) == 0
    assert capsys.readouterr().out.strip() == topics_table()
    assert main(["topics", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    samples = next(r for r in rows if r["name"] == "/rig/daq/samples")
    assert samples["type"] == "fosusp_interfaces/msg/DaqSamples" and samples["profile"]["reliable"] is True
    assert samples["profile"]["depth"] == contract.SENSOR_PROFILE.depth and len(rows) == len(TOPICS)
