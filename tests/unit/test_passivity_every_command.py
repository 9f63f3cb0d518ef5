"""One network that is not passive, through every command: the same verdict codes from each (in process).

``synthesize`` refuses it (exit 2); ``simulate``, ``sweep``, ``emulation check``, ``up --sim`` and
``campaign run`` print the warning line of :mod:`fosusp_bringup.network_check` before they compute
or start anything. The codes are compared (the ``[...]`` of the line, or the JSON's
``network_passivity``), not the words around them. ``up`` and ``campaign run`` start no graph
here: the test stops them where the bench session would start.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from fosusp_bringup.cli import main
from fosusp_bringup.fileio import load_suspension
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.session import BenchSession
from fosusp_core.network_passivity import NotPassive, PassivityVerdict, check_car

NEGATIVE_D = """\
name: negative-D
preset: fo_isd
inerter:
  network:
    coefficients: {A: 0.21, B: 3.70, C: 0.01, D: -0.20, F: 0.52, G: 2.88, H: 49.13, a: 0.82, b: 0.88}
"""
CODES = (NotPassive.NEGATIVE_COEFFICIENT, NotPassive.NEGATIVE_DC)
_LINE_CODES = re.compile(r"is not passive \[([a-z_, ]+)\]")


class _NotStarted(GraphError):
    """What the test raises where a bench session would bring its graph up."""


def _no_graph(*_: object) -> None:
    raise _NotStarted("stopped by the test before the graph starts")


def _run(capsys: pytest.CaptureFixture[str], *args: str | Path) -> tuple[int, str, str]:
    capsys.readouterr()
    rc = main([str(a) for a in args])
    out = capsys.readouterr()
    return rc, out.out, out.err


def _warned_codes(cmd: str, err: str, verdict: PassivityVerdict) -> tuple[str, ...]:
    """The codes of the one warning line ``fosusp CMD: warning: ...`` in ``err``, checked against ``verdict``."""
    lines = [ln for ln in err.splitlines() if ln.startswith(f"fosusp {cmd}: warning: ") and "not passive" in ln]
    assert len(lines) == 1, err
    assert verdict.describe() in lines[0], lines[0]  # the verdict's own line, whatever the command
    m = _LINE_CODES.search(lines[0])
    assert m is not None, lines[0]
    return tuple(m.group(1).split(", "))


@pytest.fixture
def suspension(tmp_path: Path) -> tuple[Path, PassivityVerdict]:
    path = tmp_path / "negative_d.yaml"
    path.write_text(NEGATIVE_D)
    verdict = check_car(load_suspension(path))
    assert verdict is not None and verdict.codes == CODES
    return path, verdict


@pytest.fixture
def no_graph(monkeypatch: pytest.MonkeyPatch) -> None:
    for cls in (Graph, BenchSession):
        monkeypatch.setattr(cls, "start", _no_graph)


def test_synthesize_refuses_it(suspension: tuple[Path, PassivityVerdict], capsys: pytest.CaptureFixture[str]) -> None:
    path, verdict = suspension
    rc, out, err = _run(capsys, "synthesize", "--file", path)
    assert (rc, out) == (2, "")
    m = _LINE_CODES.search(err)
    assert m is not None and tuple(m.group(1).split(", ")) == CODES
    assert err == f"fosusp synthesize: {verdict.describe()}\n"


def test_simulate_and_sweep_warn_with_its_codes(
    suspension: tuple[Path, PassivityVerdict], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path, verdict = suspension
    rc, out, err = _run(capsys, "simulate", path, "--speeds", "20", "--json")
    assert rc == 0 and _warned_codes("simulate", err, verdict) == CODES
    (j,) = json.loads(out)["suspensions"]
    assert tuple(f["code"] for f in j["network_passivity"]["findings"]) == CODES

    study = tmp_path / "study.yaml"
    study.write_text(f"name: s\nbase: {path.name}\nparameters:\n  k: {{values: [50000.0]}}\nobjectives: [rms_exact]\n")
    rc, out, err = _run(capsys, "sweep", study, "--executor", "inprocess", "--format", "csv", "--no-progress")
    assert rc == 0 and _warned_codes("sweep", err, verdict) == CODES


def test_emulation_check_warns_with_its_codes(
    suspension: tuple[Path, PassivityVerdict], capsys: pytest.CaptureFixture[str]
) -> None:
    path, verdict = suspension
    rc, out, err = _run(capsys, "emulation", "check", path, "--delay", "0.001", "--json")
    assert rc in (0, 3), err  # the delay margins decide the exit code; the warning comes all the same
    assert _warned_codes("emulation check", err, verdict) == CODES
    data = json.loads(out)
    assert data["network_passivity"]["passive"] is False
    assert tuple(f["code"] for f in data["network_passivity"]["findings"]) == CODES
    # In the plain report too, and a passive network gets no warning and passive: true.
    rc, out, err = _run(capsys, "emulation", "check", path, "--delay", "0.001")
    assert _warned_codes("emulation check", err, verdict) == CODES and out.startswith("suspension")
    rc, out, err = _run(capsys, "emulation", "check", "--preset", "fo_isd", "--delay", "0.001", "--json")
    assert rc == 0 and err == "" and json.loads(out)["network_passivity"]["passive"] is True


def test_up_sim_warns_before_the_graph_starts(
    suspension: tuple[Path, PassivityVerdict],
    tmp_path: Path,
    no_graph: None,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path, verdict = suspension
    config = tmp_path / "bench.yaml"
    config.write_text(f"suspension: {path}\nrun_dir: {tmp_path / 'runs'}\n")
    rc, _, err = _run(capsys, "up", "--sim", "--config", config)
    assert rc == 1 and "stopped by the test" in err, err  # it got as far as starting the session
    assert _warned_codes("up", err, verdict) == CODES
    assert err.index("warning: ") < err.index("starting ")  # said before anything starts
    # The shipped settings' strut is passive: no warning.
    rc, _, err = _run(capsys, "up", "--sim", "--run-dir", tmp_path / "runs")
    assert rc == 1 and "stopped by the test" in err and "not passive" not in err, err


def test_campaign_run_warns_before_the_graph_starts(
    suspension: tuple[Path, PassivityVerdict],
    tmp_path: Path,
    no_graph: None,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path, verdict = suspension
    campaign = tmp_path / "camp.yaml"
    campaign.write_text(
        f"name: neg\nreference: p\nsuspensions: {{p: preset:passive, n: {path.name}}}\n"
        "roads: {c: {type: iso8608, class: C, duration: 4.0, seed: 1}}\nband_limit: 15.0\nspeeds: [20.0]\n"
        "repetitions: 1\n"
    )
    rc, _, err = _run(capsys, "campaign", "run", campaign, "--out", tmp_path / "out", "--quiet", "--no-report")
    assert rc == 1 and "stopped by the test" in err, err
    assert _warned_codes("campaign", err, verdict) == CODES
    assert err.index("warning: ") < err.index("stopped by the test")
