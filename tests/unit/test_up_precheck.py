"""``fosusp up``: a run the actuator would refuse is refused before anything starts; the strut it
puts on the rig (``--suspension``); what it says of a run (a bump's peak-to-peak); the bag a run
refused at run time leaves.

The command lines of every refusal are in tests/unit/test_bad_inputs.py (in process, the graph's
start stopped by the test); here one of them runs as the user runs it, nothing stopped, to show
that it exits at once and makes no folder.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_bringup import project_root
from fosusp_bringup.bag_suspension import suspension_record
from fosusp_bringup.campaign_report import load_campaign_results
from fosusp_bringup.cli import main
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.session import BenchSession
from fosusp_bringup.up_cmd import _drop_refused_bag, _index_lines
from fosusp_core.quarter_car import INDICES, UNITS
from fosusp_core.records import read_run
from test_bag_cli import CHANNELS, T0, N, batch_of  # tests/unit/test_bag_cli.py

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


def test_a_suspension_given_through_a_parent_folder_is_said_without_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, struts: dict[str, str], capsys: pytest.CaptureFixture[str]
) -> None:
    """``--suspension ../specs/car.yaml`` from another folder: the path the graph gets, and every
    line that names it, is the file's, not ``/cwd/../specs/car.yaml``."""
    (tmp_path / "specs").mkdir()
    (tmp_path / "repo").mkdir()
    car = tmp_path / "specs" / "car.yaml"
    car.write_text((ROOT / "config" / "suspensions" / "passive.yaml").read_text(encoding="utf-8"), encoding="utf-8")
    monkeypatch.chdir(tmp_path / "repo")
    assert main(["up", "--sim", "--suspension", "../specs/car.yaml", "--run-dir", str(tmp_path / "runs")]) == 1
    assert struts == {"sim_rig": str(car), "circuit_model": str(car)}
    err = capsys.readouterr().err
    assert f"suspension on the rig: {car}\n" in err and "/../" not in err


def test_suspension_outweighs_a_node_sections_own(tmp_path: Path, struts: dict[str, str]) -> None:
    config = tmp_path / "bench.yaml"
    config.write_text(
        "nodes:\n  sim_rig:\n    suspension: preset:fo_isd\n  circuit_model:\n    suspension: preset:fo_isd\n",
        encoding="utf-8",
    )
    argv = ["up", "--sim", "--config", str(config), "--suspension", "preset:passive", "--run-dir", str(tmp_path)]
    assert main(argv) == 1
    assert struts == {"sim_rig": "preset:passive", "circuit_model": "preset:passive"}


def _clamp_run(tmp_path: Path, limit: float, suspension: str) -> None:
    """``fosusp up --sim --run`` of a Class C run on a drive limited to ``limit`` [A] (no graph starts): stderr."""
    shipped = (ROOT / "config" / "bench_sim.yaml").read_text(encoding="utf-8")
    config = tmp_path / "bench.yaml"
    config.write_text(shipped.replace("current_limit: 30.0", f"current_limit: {limit}"), encoding="utf-8")
    spec = tmp_path / "run.yaml"
    spec.write_text(
        "road: {type: iso8608, class: C, speed: 20.0, duration: 6.0, seed: 2}\nband_limit: 15.0\n", encoding="utf-8"
    )
    argv = ["up", "--sim", "--config", str(config), "--suspension", suspension, "--run", str(spec)]
    assert main([*argv, "--run-dir", str(tmp_path / "runs")]) == 1  # stopped where the graph would start


def test_up_warns_before_the_graph_comes_up_of_a_run_its_drive_would_clamp(
    tmp_path: Path, struts: dict[str, str], capsys: pytest.CaptureFixture[str]
) -> None:
    _clamp_run(tmp_path, 5.0, "preset:integer_isd")
    warned = [ln for ln in capsys.readouterr().err.splitlines() if "warning: --run" in ln]
    (line,) = warned
    config = tmp_path / "bench.yaml"
    at = next(i for i, ln in enumerate(config.read_text().splitlines(), 1) if "current_limit: 5.0" in ln)
    assert line.startswith(f"fosusp up: warning: --run {tmp_path / 'run.yaml'}: the run (")
    assert f"beyond its limit of ±5 A (nodes.sim_rig.drive.current_limit, {config}:{at}) on " in line
    assert struts["sim_rig"] == "preset:integer_isd"  # warned, and the graph was to come up all the same
    for limit, suspension in ((5.0, "preset:passive"), (60.0, "preset:integer_isd")):  # no current; within it
        _clamp_run(tmp_path, limit, suspension)
        assert "warning: --run" not in capsys.readouterr().err


def _bag(path: Path, spec_yaml: str, n: int = N) -> None:
    """An ``n``-sample (8 s) record of the DAQ samples of the run ``spec_yaml`` (noise; a step in each
    index at 4 s)."""
    interfaces = R.load_interfaces()
    rng = np.random.default_rng(3)
    sig = {k: rng.normal(scale=0.01, size=n) + 0.1 * (np.arange(n) >= N // 2) for k in CHANNELS}
    manifest = R.RunManifest(
        run_id=path.name, started_ns=T0, speed=10.0, suspension={"spec": "preset:passive"}, spec_yaml=spec_yaml
    )
    w = R.BagWriter(path, manifest, topics=R.RIG_TOPICS, interfaces=interfaces)
    w.write_batches(batch_of(R.daq_batch(interfaces, sig, t0_ns=T0), np.arange(n)))
    w.close(ended_ns=T0 + (n - 1) * 1_000_000)


ISO = "road: {type: iso8608, class: C, speed: 10.0, duration: 20.0, seed: 1}\n"


def test_the_summary_of_a_cut_run_says_where_it_was_cut_and_gives_a_partial_rms(tmp_path: Path) -> None:
    """An e-stopped or stopped run had no ramp-out: its RMS is over what followed the ramp-in, said so."""
    from fosusp_core.metrics import rms

    _bag(tmp_path / "cut", ISO)  # 8 s recorded of a planned 20 s
    data = read_run(tmp_path / "cut")
    head, line = _index_lines(data, planned=20.0)
    assert head == "the run was cut at 8.00 s of its planned 20 s"
    assert line.startswith(
        "partial run (8.00 s of 20 s): RMS over 1.000 .. 7.999 s, after the 1 s ramp-in; no ramp-out:"
    )
    assert "without the ramps" not in line
    tail = np.asarray(data.samples["body_acc"])[1000:]  # all after the 1 s ramp-in, nothing cut at the end
    assert f"body_acc {rms(tail):.5g} m/s^2" in line


def test_a_run_cut_within_its_ramp_in_gives_no_rms(tmp_path: Path) -> None:
    _bag(tmp_path / "early", ISO, n=650)  # e-stopped at 0.65 s
    assert _index_lines(read_run(tmp_path / "early"), planned=20.0) == [
        "the run was cut at 0.65 s of its planned 20 s: no RMS (it ended within its 1 s ramp-in)"
    ]


def test_the_summary_of_a_bump_run_gives_the_peak_to_peak_fosusp_report_gives(tmp_path: Path) -> None:
    bump = tmp_path / "bump"
    _bag(bump, "road: {type: bump, height: 0.05, length: 0.3, speed: 10.0, duration: 8.0}\n")
    lines = _index_lines(read_run(bump))
    assert len(lines) == 2 and lines[0].startswith("RMS without the ramps (1 s in, 1 s out): body_acc "), lines
    (reported,) = load_campaign_results(bump).runs  # `fosusp report BAG`'s numbers
    ptp = ", ".join(f"{i} {reported.ptp[i]:.5g} {UNITS[i]}" for i in INDICES)
    assert lines[1] == f"peak-to-peak over the whole record (a bump road): {ptp}"
    assert all(reported.ptp[i] > 0.1 for i in INDICES)  # the step is in it: the whole record is taken
    iso = tmp_path / "iso"  # a random road: RMS only, as the report gives it
    _bag(iso, "road: {type: iso8608, class: C, speed: 10.0, duration: 8.0, seed: 1}\n")
    (line,) = _index_lines(read_run(iso))
    assert line.startswith("RMS without the ramps")


def test_a_run_refused_at_run_time_leaves_no_bag_and_no_other_runs_is_touched(tmp_path: Path) -> None:
    bags = tmp_path / "bags"
    (bags / "r1").mkdir(parents=True)
    (bags / "r1" / "recorder.json").write_text("{}\n", encoding="utf-8")
    _drop_refused_bag(bags / "r1", bags)
    assert not bags.exists()  # the folder the recorder made for it goes too
    (bags / "older").mkdir(parents=True)
    (bags / "r2").mkdir()
    _drop_refused_bag(bags / "r2", bags)
    assert [p.name for p in bags.iterdir()] == ["older"]
    elsewhere = tmp_path / "elsewhere" / "r3"  # not one of the session's bags: left alone
    elsewhere.mkdir(parents=True)
    _drop_refused_bag(elsewhere, bags)
    _drop_refused_bag(None, bags)
    assert elsewhere.is_dir() and (bags / "older").is_dir()


def _emulating_bench(path: Path, limit: float) -> Path:
    """The lab bench file with its hardware-timed emulation loop (the commented section) limited to ``limit`` [A]."""
    text = (ROOT / "config" / "bench_cdaq9188.yaml").read_text(encoding="utf-8")
    head, tail = text.split("# emulation:\n")
    lines = [ln[2:] if ln.startswith("#   ") else ln for ln in ("# emulation:\n" + tail).splitlines()]
    lines[0] = "emulation:"
    body = "\n".join(lines).replace("limit: 10.0           # largest |current|", f"limit: {limit}  # largest |current|")
    path.write_text(head + body + "\n", encoding="utf-8")
    return path


def test_the_labs_emulating_graph_is_forecast_on_its_bench_files_limit(tmp_path: Path) -> None:
    """``up --hw --emulate``: the bench file's loop limit, its declared delay; monitor mode draws no current."""
    from fosusp_bringup.current_check import graph_drive, run_warning
    from fosusp_bringup.graph import Graph
    from fosusp_bringup.graph_config import load_config
    from fosusp_core.quarter_car import integer_isd

    config = load_config().with_(suspension="preset:integer_isd")
    bench = _emulating_bench(tmp_path / "lab.yaml", 0.5)
    graph = Graph(config, bench=bench, emulate=True)
    drive = graph_drive(graph, "unused on the lab's graph")
    assert drive is not None and drive.limit.limit == 0.5 and drive.loop.drive is not None
    assert drive.source == f"emulation.current.limit of bench file {bench}"
    assert graph.emulation is not None and drive.loop.drive.delay == graph.emulation.guard_delay == 1e-3  # one sample
    road = {"road": {"type": "iso8608", "class": "B", "speed": 10.0, "duration": 6.0, "seed": 2}, "band_limit": 15.0}
    line = run_warning(road, graph.parameters("actuator"), drive, integer_isd())
    assert line.startswith("the run (") and f"beyond its limit of ±0.5 A ({drive.source}) on " in line
    roomy = graph_drive(Graph(config, bench=_emulating_bench(tmp_path / "lab.yaml", 10.0), emulate=True), "")
    assert roomy is not None and run_warning(road, graph.parameters("actuator"), roomy, integer_isd()) == ""
    assert graph_drive(Graph(config, bench=ROOT / "config" / "bench_cdaq9188.yaml"), "") is None  # monitor mode
