"""``fosusp up``: a run the actuator would refuse is refused before anything starts; the strut it
puts on the rig (``--suspension``).

The command lines of every refusal are in tests/unit/test_bad_inputs.py (in process, the graph's
start stopped by the test); here one of them runs as the user runs it, nothing stopped, to show
that it exits at once and makes no folder.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from fosusp_bringup import project_root
from fosusp_bringup.bag_suspension import suspension_record
from fosusp_bringup.cli import main
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.session import BenchSession

ROOT = Path(__file__).resolve().parents[2]
GRAPH_UP_S = 5.0
"""The least a graph takes to come up on this machine kind (5-8 s): a refusal takes far less."""


def test_a_road_shorter_than_its_ramps_exits_2_at_once_and_makes_nothing(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """The user's case: ``duration: 1.0`` with the default 1 s + 1 s ramps, through the real entry point."""
    spec = tmp_path / "short.yaml"
    spec.write_text("road: {type: iso8608, class: C, speed: 20.0, duration: 1.0, seed: 4}\n", encoding="utf-8")
    runs = tmp_path / "runs"
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", "fosusp_bringup", "up", "--sim", "--run", str(spec), "--run-dir", str(runs)],
        cwd=ROOT,
        env={**ros_env, "FOSUSP_ROOT": str(ROOT)},
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    wall = time.perf_counter() - t0
    assert r.returncode == 2, r.stderr
    assert r.stdout == ""
    (line,) = r.stderr.strip().splitlines()  # no "starting ..." line: no node process was started
    assert line.startswith(f"fosusp up: --run {spec}:1: road.duration = 1.0 (a 1 s road): the run cannot be played: ")
    assert "ramps (in, out) = (1.0, 1.0) is not allowed: must be >= 0 s and together <= 1 s" in line
    assert f"(ramp_in: {ROOT / 'config' / 'bench_sim.yaml'}:" in line  # where the ramps it is too short for are set
    assert not runs.exists()  # no bag folder, no logs
    assert wall < GRAPH_UP_S + 10.0, wall  # an import and a plan; a loaded machine gets room


class _NotStarted(GraphError):
    """Raised by the test where the bench session would bring its graph up."""


@pytest.fixture
def struts(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """The suspension each node of the graph would be started with, as ``fosusp up`` left it (no graph starts)."""
    seen: dict[str, str] = {}

    def start(self: BenchSession) -> None:
        seen.update({n: str(self.graph.parameters(n)["suspension"]) for n in ("sim_rig", "circuit_model")})
        raise _NotStarted("stopped by the test before the graph starts")

    monkeypatch.setattr(BenchSession, "start", start)
    return seen


def test_suspension_puts_a_file_relative_to_the_cwd_on_the_rig_and_in_the_circuit_model(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, struts: dict[str, str]
) -> None:
    car = tmp_path / "car.yaml"
    car.write_text((ROOT / "config" / "suspensions" / "passive.yaml").read_text(encoding="utf-8"), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert main(["up", "--sim", "--suspension", "car.yaml", "--run-dir", str(tmp_path / "runs")]) == 1
    assert struts == {"sim_rig": str(car), "circuit_model": str(car)}  # not read from the repository folder
    # What the run's manifest will keep of it (the session's suspension_record): the file's text.
    assert suspension_record(struts["circuit_model"])["yaml"] == car.read_text(encoding="utf-8")
    struts.clear()
    assert main(["up", "--sim", "--run-dir", str(tmp_path / "runs")]) == 1  # without it: the config's
    default = str(project_root() / "config" / "suspensions" / "fo_isd.yaml")
    assert struts == {"sim_rig": default, "circuit_model": default}


def test_suspension_outweighs_a_node_sections_own(tmp_path: Path, struts: dict[str, str]) -> None:
    config = tmp_path / "bench.yaml"
    config.write_text(
        "nodes:\n  sim_rig:\n    suspension: preset:fo_isd\n  circuit_model:\n    suspension: preset:fo_isd\n",
        encoding="utf-8",
    )
    argv = ["up", "--sim", "--config", str(config), "--suspension", "preset:passive", "--run-dir", str(tmp_path)]
    assert main(argv) == 1
    assert struts == {"sim_rig": "preset:passive", "circuit_model": "preset:passive"}
