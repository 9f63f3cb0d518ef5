"""``fosusp campaign run`` refuses bad input before anything starts: in-process, no ROS graph.

Each bad input (the campaign file, a suspension, a road, the bench overrides and limits, the
bench configuration, the output folder) is refused with exit code 2 and at most two lines on
stderr naming the file and line, the key, the value and what is allowed, and nothing is
written. The graph is replaced by a stand-in that fails the test if a campaign gets that far
unexpectedly, and records the configuration when it is meant to.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config" / "bench_sim.yaml"

CAMPAIGN = """\
name: small
reference: passive
suspensions:
  passive: ../sus/passive.yaml
  isd: ../sus/integer_isd.yaml
roads:
  class_c:
    type: iso8608
    class: C
    duration: 3.0
    seed: 1
band_limit: 15.0
speeds: [10.0]
bench:
  nodes:
    sim_rig:
      circuit_timeout: 2.0
    actuator:
      limits:
        velocity: 2.0
"""
"""Two suspensions from a folder beside the campaign's, one 3 s road at one speed."""


class GraphStarted(Exception):
    """The campaign got past its checks and would have started the bench graph."""


@dataclass
class Home:
    """A lab folder: ``camp/camp.yaml``, ``sus/*.yaml``, and where the campaign would write."""

    root: Path
    sessions: list[Any] = field(default_factory=list)

    @property
    def campaign(self) -> Path:
        return self.root / "camp" / "camp.yaml"

    @property
    def out(self) -> Path:
        return self.root / "results"

    def write(self, text: str = CAMPAIGN, **changes: str) -> Path:
        """The campaign file with each ``old=new`` line change (keys name the old line's text)."""
        for old, new in changes.items():
            assert text.count(old) == 1, old
            text = text.replace(old, new)
        self.campaign.write_text(text, encoding="utf-8")
        return self.campaign

    def line(self, text: str, path: Path | None = None) -> int:
        """1-based line of the only line of ``path`` (the campaign) holding ``text``."""
        lines = (path or self.campaign).read_text(encoding="utf-8").splitlines()
        (hit,) = [i for i, ln in enumerate(lines) if text in ln]
        return hit + 1

    def files(self) -> list[Path]:
        return sorted(self.root.rglob("*"))


@pytest.fixture
def home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Home]:
    from fosusp_bringup import session, up_cmd  # noqa: F401  (up_cmd binds the real BenchSession first)

    h = Home(tmp_path)
    (tmp_path / "camp").mkdir()
    shutil.copytree(ROOT / "config" / "suspensions", tmp_path / "sus")

    def no_graph(cfg: Any, **kwargs: Any) -> Any:
        h.sessions.append(cfg)
        raise GraphStarted

    monkeypatch.setattr(session, "BenchSession", no_graph)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # relative paths must not be read from the working directory
    yield h


def _run(home: Home, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, list[str]]:
    """``fosusp campaign run`` in this process; its exit code and stderr lines (stdout must stay empty)."""
    from fosusp_bringup.cli import main

    args = ["campaign", "run", str(home.campaign), "--sim", "--quiet", "--config", str(CONFIG)]
    rc = main([*args, "--out", str(home.out), *extra])
    captured = capsys.readouterr()
    assert captured.out == ""
    return rc, captured.err.splitlines()


def _refused(home: Home, capsys: pytest.CaptureFixture[str], *extra: str) -> str:
    """Run a campaign that must be refused: exit 2, one or two lines, nothing written; the first line."""
    before = home.files()
    rc, err = _run(home, capsys, *extra)
    assert rc == 2, err
    assert 1 <= len(err) <= 2 and err[0].startswith("fosusp campaign: "), err
    assert home.files() == before and not home.out.exists()
    assert home.sessions == []
    return err[0].removeprefix("fosusp campaign: ")


def test_the_campaign_passes_its_checks_and_reads_paths_from_its_own_folder(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    """The good campaign reaches the graph, run from another folder: its ``../sus`` is beside it."""
    home.write()
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    (cfg,) = home.sessions
    assert cfg.suspension == str(home.root / "sus" / "passive.yaml")
    index = json.loads((home.out / "campaign.json").read_text())
    assert index["suspensions"]["isd"] == str(home.root / "sus" / "integer_isd.yaml")
    assert index["source"] == str(home.campaign)


def test_a_key_given_twice(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(CAMPAIGN + "name: other\n")
    second = len(CAMPAIGN.splitlines()) + 1
    assert _refused(home, capsys) == (
        f"{path}:{second}: duplicate key 'name' (first on line 1); a mapping takes each key once"
    )


def test_a_road_longer_than_a_run_may_be(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"duration: 3.0": "duration: 1.0e+300"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('duration:')}: roads.class_c.duration = 1e+300 is not allowed: "
        "must be a finite number > 0 s and <= 3600 s"
    )


def test_an_unknown_road_class(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"class: C": "class: Z"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('class: Z')}: roads.class_c.class = 'Z' is not allowed: "
        "must be one of A, B, C, D, E, F, G, H (ISO 8608)"
    )


def test_a_road_shorter_than_its_ramps(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """The actuator's plan (1 s ramps in and out, bench_sim.yaml) does not fit a 1.5 s road."""
    path = home.write(**{"duration: 3.0": "duration: 1.5"})
    msg = _refused(home, capsys)
    where = f"{path}:{home.line('duration: 1.5')}"
    assert msg.startswith(f"{where}: roads.class_c.duration = 1.5: run passive_class_c_v10_r0 cannot be played: ")
    assert "ramps (in, out) = (1.0, 1.0) is not allowed: must be >= 0 s and together <= 1.5 s" in msg


def test_a_band_limit_above_the_bench_nyquist_frequency(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """The campaign file cannot know the bench's rate: the plan at 1000 Hz refuses 5000 Hz, naming band_limit."""
    path = home.write(**{"band_limit: 15.0": "band_limit: 5000.0"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('band_limit:')}: band_limit = 5000.0 is not allowed: "
        "must be in (0, 500) Hz (below Nyquist) at the bench's 1000 Hz"
    )


def test_an_out_folder_the_system_will_not_create(
    home: Home, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A folder the checks cannot foresee failing (a read-only or special file system, e.g. /sys):
    one line naming --out and the system's reason, exit 2."""
    home.write()
    real_mkdir = Path.mkdir

    def refuse(self: Path, *args: Any, **kwargs: Any) -> None:
        if self == home.out:
            raise PermissionError(1, "Operation not permitted", str(self))
        real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", refuse)
    assert _refused(home, capsys) == f"--out {home.out}: cannot create the folder: Operation not permitted"


def test_a_negative_mass_in_the_second_suspension(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """Refused before the first suspension's runs, naming the suspension file's line and the campaign's."""
    sus = home.root / "sus" / "integer_isd.yaml"
    sus.write_text(sus.read_text().replace("ms: 675.0", "ms: -675.0"))
    path = home.write()
    where = f"{sus}:{home.line('ms: -675.0', sus)}"
    assert _refused(home, capsys) == (
        f"{where}: ms (sprung mass) = -675.0 is not allowed: must be a finite number > 0 kg "
        f"(suspension isd of {path}:{home.line('isd:')})"
    )


def test_a_key_given_twice_in_a_suspension(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    sus = home.root / "sus" / "passive.yaml"
    sus.write_text(sus.read_text() + "name: other\n")
    home.write()
    msg = _refused(home, capsys)
    assert msg.startswith(f"{sus}:{len(sus.read_text().splitlines())}: duplicate key 'name'")


def test_an_unknown_key_in_the_bench_overrides(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"circuit_timeout: 2.0": "circuit_timeoot: 2.0"})
    msg = _refused(home, capsys)
    assert msg.startswith(
        f"{path}:{home.line('circuit_timeoot')}: unknown key bench.nodes.sim_rig.circuit_timeoot: node sim_rig "
        "has no parameter 'circuit_timeoot' (did you mean circuit_timeout?); known: "
    )
    assert "stall_timeout" in msg


def test_an_unknown_node_in_the_bench_overrides(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"    sim_rig:": "    sim_rgi:"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('sim_rgi')}: unknown node 'sim_rgi' under bench.nodes; "
        "known: sim_rig, daq, circuit_model, actuator"
    )


def test_a_negative_velocity_limit(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"velocity: 2.0": "velocity: -2.0"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('velocity')}: bench.nodes.actuator.limits.velocity = -2.0 is not allowed: "
        "must be 0.0001 .. 20 m/s (actuator's parameter limits.velocity)"
    )


def test_a_whole_number_where_a_node_takes_a_float_is_that_float(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    """``circuit_timeout: 2`` means 2.0 s: the node (which ROS would give an integer) is given 2.0."""
    home.write(**{"circuit_timeout: 2.0": "circuit_timeout: 2"})
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    (cfg,) = home.sessions
    value = cfg.node_parameters("sim_rig", home.out)["circuit_timeout"]
    assert value == 2.0 and type(value) is float


def test_an_integer_out_of_its_float_range_gets_no_hint_to_write_a_dot(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    path = home.write(**{"circuit_timeout: 2.0": "circuit_timeout: 200"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('circuit_timeout')}: bench.nodes.sim_rig.circuit_timeout = 200.0 is not allowed: "
        "must be 0.001 .. 60 s (sim_rig's parameter circuit_timeout)"
    )


def test_a_nodes_own_rate_is_refused_at_its_line(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """An actuator planning at 250 Hz whose commands the rig plays at 1 kHz: 4x the checked velocity."""
    path = home.write(**{"      limits:": "      rate_hz: 250.0\n      limits:"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('rate_hz: 250')}: bench.nodes.actuator.rate_hz = 250.0 is not allowed: rate_hz is one "
        "for the whole graph (now 1000.0); set the top-level rate_hz, which every node takes"
    )


def test_a_strut_emulated_beyond_its_delay_margins_is_refused_at_its_line(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    """The cDAQ's 150 ms: the passive strut has no network to emulate, the ISD is refused."""
    path = home.write(**{"circuit_timeout: 2.0": "circuit_timeout: 2.0\n      drive: {delay: 0.15}"})
    msg = _refused(home, capsys)
    assert msg.startswith(f"{path}:{home.line('isd:')}: suspension isd: {CONFIG}: emulating IO-ISD "), msg
    assert "loop delay 150.0 ms at 1000 Hz" in msg and "not safe" in msg and "play_unsafe_emulation" in msg


def test_play_unsafe_emulation_plays_it(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    home.write(
        **{
            "circuit_timeout: 2.0": "circuit_timeout: 2.0\n      drive: {delay: 0.15}",
            "bench:": "bench:\n  play_unsafe_emulation: true",
        }
    )
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    (cfg,) = home.sessions
    assert cfg.data["play_unsafe_emulation"] is True


def test_play_unsafe_emulation_is_true_or_false(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"bench:": "bench:\n  play_unsafe_emulation: 'yes'"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('play_unsafe_emulation')}: bench.play_unsafe_emulation = 'yes' is not allowed: "
        "must be true or false"
    )


def test_a_setting_the_campaign_makes_itself(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"circuit_timeout: 2.0": "circuit_timeout: 2.0\n      suspension: preset:fo_isd"})
    assert _refused(home, capsys) == (
        f"{path}:{home.line('suspension: preset')}: bench.nodes.sim_rig.suspension is set by the campaign "
        "itself; remove it"
    )


def test_a_bad_value_in_the_bench_configuration_names_that_file(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    config = home.root / "bench.yaml"
    text = CONFIG.read_text().replace("rate_hz: 1000.0", "rate_hz: 50.0")
    config.write_text(text)
    home.write()
    before = home.files()
    from fosusp_bringup.cli import main

    args = ["campaign", "run", str(home.campaign), "--quiet", "--config", str(config), "--out", str(home.out)]
    assert main(args) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"fosusp campaign: --config {config}:{home.line('rate_hz: 50.0', config)}: rate_hz = 50.0 is not allowed: "
        "must be 100 .. 10000 Hz (sim_rig's parameter rate_hz)"
    ]
    assert home.files() == before and home.sessions == []


def test_a_relative_bench_file_is_read_from_the_campaign_folder(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"      limits:": "      bench: lab.yaml\n      limits:"})
    msg = _refused(home, capsys)
    assert msg.startswith(f"{path}:{home.line('bench: lab.yaml')}: bench file {home.root / 'camp' / 'lab.yaml'}: ")
    assert "cannot be read" in msg


def test_an_out_folder_of_other_files_is_refused(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    home.write()
    home.out.mkdir()
    (home.out / "thesis.tex").write_text("mine")
    before = home.files()
    rc, err = _run(home, capsys)
    assert rc == 2 and err == [
        f"fosusp campaign: {home.out}: exists and holds files that are not a fosusp campaign; choose another --out"
    ]
    assert home.files() == before and home.sessions == []


def test_a_folder_with_recorded_runs_needs_resume(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    home.write()
    home.out.mkdir()
    (home.out / "campaign.json").write_text(json.dumps({"name": "small", "runs": {"a": {"status": "completed"}}}))
    before = home.files()
    rc, err = _run(home, capsys)
    assert rc == 2 and err == [
        f"fosusp campaign: {home.out} holds a campaign already: use --resume to continue it, or another --out"
    ]
    assert home.files() == before and home.sessions == []


def test_a_campaign_whose_graph_never_came_up_starts_again(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """The index a failed bring-up leaves (no runs, the node logs) does not block the next try."""
    home.write()
    (home.out / ".logs" / "20261225T061500Z-4242").mkdir(parents=True)
    (home.out / ".logs" / "20261225T061500Z-4242" / "sim_rig.log").write_text("why it failed")
    (home.out / "campaign.json").write_text(json.dumps({"name": "small", "runs": {}}))
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    assert len(home.sessions) == 1


def _plan_facts(quantity: str, road: dict[str, Any], limit: float) -> tuple[int, float, int, float]:
    """The first sample over ``limit`` and the peak of ``quantity`` of a road as the actuator plays it
    (bench_sim.yaml: 1000 Hz, 1 s ramps; the campaign's 15 Hz band limit): ``(k, value, k, value)``."""
    from fosusp_core.actuation import cosine_window, finite_differences
    from fosusp_core.run_spec import run_spec_from_dict

    z = run_spec_from_dict({"road": road, "band_limit": 15.0}).profile(1000.0).z
    z = z * cosine_window(z.size, 1000, 1000)
    values = {"stroke": z, "velocity": finite_differences(z, 1000.0)[0]}[quantity]
    first, peak = int(np.argmax(np.abs(values) > limit)), int(np.argmax(np.abs(values)))
    assert abs(values[first]) > limit
    return first, float(values[first]), peak, float(values[peak])


CLASS_C = {"type": "iso8608", "class": "C", "duration": 3.0, "seed": 1}
NO_OVERRIDE = {"    actuator:\n      limits:\n        velocity: 2.0\n": ""}
"""The campaign without its velocity limit: the bench configuration's 1.2 m/s holds."""


def test_a_road_beyond_the_benchs_velocity_limit_is_refused_naming_the_run_and_the_peak(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    """400 m/s: the actuator would refuse both runs at that speed when they came (the profile is
    known now), so the campaign starts nothing; the line says which run, the peak, the limit and
    where it is set, and what to change."""
    path = home.write(CAMPAIGN.replace("speeds: [10.0]", "speeds: [10.0, 400.0]"), **NO_OVERRIDE)
    k, value, p, peak = _plan_facts("velocity", {**CLASS_C, "speed": 400.0}, 1.2)
    assert 1.2 < abs(peak) < 2.0 and abs(value) < abs(peak)
    assert _refused(home, capsys) == (
        f"{path}:{home.line('class_c:')}: run passive_class_c_v400_r0 (road class_c at 400 m/s) breaks an actuator "
        f"limit: velocity peaks at {peak:+.4g} m/s at t = {p / 1000:.3f} s; the limit is ±1.2 m/s "
        f"(nodes.actuator.limits.velocity, {CONFIG}:{home.line('velocity: 1.2', CONFIG)}), first crossed at "
        f"t = {k / 1000:.3f} s ({value:+.4g} m/s); 2 of the 4 runs would be refused: give a lower speed or "
        "band_limit, a lower road, or a larger limits.velocity"
    )


def test_the_campaigns_own_limit_is_the_one_held(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """The same 400 m/s runs within the campaign's 2 m/s: they pass, and the graph is given that limit."""
    home.write(**{"speeds: [10.0]": "speeds: [10.0, 400.0]"})
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    (cfg,) = home.sessions
    assert cfg.node("actuator")["limits"]["velocity"] == 2.0


def test_a_limit_the_campaign_lowers_is_named_at_its_line(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    path = home.write(**{"velocity: 2.0": "velocity: 0.2"})
    k, value, p, peak = _plan_facts("velocity", {**CLASS_C, "speed": 10.0}, 0.2)
    msg = _refused(home, capsys)
    assert msg.startswith(
        f"{path}:{home.line('class_c:')}: run passive_class_c_v10_r0 (road class_c at 10 m/s) breaks an actuator "
        f"limit: velocity peaks at {peak:+.4g} m/s at t = {p / 1000:.3f} s; the limit is ±0.2 m/s "
        f"(bench.nodes.actuator.limits.velocity, {path}:{home.line('velocity: 0.2')}), first crossed at "
        f"t = {k / 1000:.3f} s ({value:+.4g} m/s); 2 of the 2 runs would be refused: "
    )


BUMP = "  bump:\n    type: bump\n    height: 0.05\n    length: 0.3\n    lead_in: 2.0\n    duration: 5.0\n"
"""A second road, the paper's bump, under ``roads:`` after class_c."""


def _with_bump(home: Home, height: str) -> Path:
    text = CAMPAIGN.replace("    seed: 1\n", "    seed: 1\n" + BUMP.replace("0.05", height))
    return home.write(text)


def test_a_bump_too_high_for_the_stroke_is_refused_with_its_peak(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    """0.4 m: low-passed at 15 Hz the bump still peaks at 0.175 m, beyond the bench's 0.1 m stroke."""
    path = _with_bump(home, "0.4")
    bump = {"type": "bump", "height": 0.4, "length": 0.3, "lead_in": 2.0, "duration": 5.0, "speed": 10.0}
    k, value, p, peak = _plan_facts("stroke", bump, 0.1)
    assert peak == pytest.approx(0.175, abs=1e-3) and p == 2015  # the crest: 2 s + 0.3 m / 10 m/s / 2
    assert _refused(home, capsys) == (
        f"{path}:{home.line('bump:')}: run passive_bump_v10_r0 (road bump at 10 m/s) breaks an actuator limit: "
        f"stroke peaks at {peak:+.4g} m at t = 2.015 s; the limit is ±0.1 m (nodes.actuator.limits.stroke, "
        f"{CONFIG}:{home.line('stroke: 0.1', CONFIG)}), first crossed at t = {k / 1000:.3f} s ({value:+.4g} m); "
        "2 of the 4 runs would be refused: give a lower road (a bump's height, a milder ISO class) or a larger "
        "limits.stroke"
    )


@pytest.mark.parametrize(("key", "value"), [("height", "30"), ("height", "0.0"), ("height", "0.6"), ("length", "0.0")])
def test_a_bump_outside_the_range_simulate_takes_is_refused_at_its_line(
    home: Home, capsys: pytest.CaptureFixture[str], key: str, value: str
) -> None:
    """30 (millimetres typed as metres) and 0 m (it ran and reported zeros) are refused as
    ``fosusp simulate --bump-height`` refuses them; so is a bump of no length."""
    from fosusp_core.road import BUMP_HEIGHT_RANGE, BUMP_LENGTH_RANGE

    lo, hi = {"height": BUMP_HEIGHT_RANGE, "length": BUMP_LENGTH_RANGE}[key]
    text = CAMPAIGN.replace("    seed: 1\n", "    seed: 1\n" + BUMP.replace(f"{key}: ", f"{key}: {value} #"))
    path = home.write(text)
    assert _refused(home, capsys) == (
        f"{path}:{home.line(f'{key}: {value}')}: roads.bump.{key} = {value} "
        f"is not allowed: must be a number in {lo:g} .. {hi:g} m"
    )


def test_the_shipped_campaign_passes_every_check(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """config/campaigns/paper_bench.yaml as shipped: every run within the limits the graph is given."""
    from fosusp_bringup.cli import main

    shipped = ROOT / "config" / "campaigns" / "paper_bench.yaml"
    with pytest.raises(GraphStarted):
        main(["campaign", "run", str(shipped), "--sim", "--quiet", "--config", str(CONFIG), "--out", str(home.out)])
    (cfg,) = home.sessions
    assert cfg.node("actuator")["limits"]["velocity"] == 2.0
    assert capsys.readouterr().err == ""  # nor a clamp warning: the simulated drive's 30 A holds every run
    forecast = _forecast_in_index(home)
    assert len(forecast) == 8 and all(r["clamps"] == 0 and 10.0 < r["peak_A"] < 30.0 for r in forecast.values())


DRIVE = "  pg:\n    type: file\n    path: drives/pg.csv\n    speed: 20.0\n"
"""A drive file's road under ``roads:`` after class_c, its file read from the campaign's folder."""


def _with_drive(home: Home, z: np.ndarray, *, fs: float = 1000.0, road: str = DRIVE) -> Path:
    """The campaign with :data:`DRIVE` (changed to ``road``) and its CSV of ``z`` [m] at ``fs`` [Hz]."""
    (home.root / "camp" / "drives").mkdir(exist_ok=True)
    rows = "".join(f"{i / fs:.6f},{v:.6e}\n" for i, v in enumerate(z))
    (home.root / "camp" / "drives" / "pg.csv").write_text("time_s,displacement_m\n" + rows, encoding="utf-8")
    return home.write(CAMPAIGN.replace("    seed: 1\n", "    seed: 1\n" + road))


def _drive(seconds: float = 4.0, height: float = 0.01) -> np.ndarray:
    t = np.arange(round(seconds * 1000.0)) / 1000.0
    return height * np.sin(2 * np.pi * 1.5 * t)


def test_a_drive_file_is_a_road_of_the_campaign_at_its_own_speed(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    """Its path is read from the campaign's folder and handed on whole; its length is its samples'."""
    from fosusp_core.campaign import load_campaign

    path = _with_drive(home, _drive(4.0))
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    runs = [r for r in load_campaign(path).runs if r.road == "pg"]
    assert [r.run_id for r in runs] == ["passive_pg_v20_r0", "isd_pg_v20_r0"]  # 20 m/s only, not the campaign's 10
    drive = home.root / "camp" / "drives" / "pg.csv"
    sha = hashlib.sha256(drive.read_bytes()).hexdigest()  # pinned: a resume notices an edited drive
    # Played as written: the campaign's band_limit (15 Hz) is the generated roads'.
    assert runs[0].spec == {"road": {"type": "file", "path": str(drive), "speed": 20.0, "sha256": sha}}
    home.write(path.read_text().replace("    speed: 20.0\n", "    speed: 20.0\n    band_limit: 30.0\n"))
    own = next(r for r in load_campaign(path).runs if r.road == "pg")
    assert own.spec["band_limit"] == 30.0 and "band_limit" not in own.spec["road"]
    assert runs[0].duration == pytest.approx(4.0, abs=1e-9)


NO_FILE = "roads.pg.path: no file {camp}/drives/missing.csv (relative paths are read from {camp})"
BAD_DRIVE_ROADS = [
    (DRIVE.replace("drives/pg.csv", "drives/missing.csv"), "path:", NO_FILE),
    (
        DRIVE.replace("    speed: 20.0\n", ""),
        "pg:",
        "roads.pg needs speed: the vehicle speed its drive was recorded at [m/s]",
    ),
    (
        DRIVE.replace("speed: 20.0", "speeds: [10.0, 20.0]"),
        "speeds:",
        "roads.pg.speeds: a drive file plays at the one speed it was recorded at; give speed",
    ),
    (
        DRIVE.replace("speed: 20.0", "speed: 0.0"),
        "speed:",
        "roads.pg.speed = 0 is not allowed: must be > 0 and <= 1000 m/s",
    ),
    (
        DRIVE + "    duration: 4.0\n",
        "duration:",
        "unknown key roads.pg.'duration'; allowed: band_limit, path, sha256, speed, type",
    ),
]
"""A drive road, the text on the line it is refused at (from ``pg:`` on), and the message."""


@pytest.mark.parametrize(("road", "line", "message"), BAD_DRIVE_ROADS)
def test_a_bad_drive_road_is_refused_at_its_line(
    home: Home, capsys: pytest.CaptureFixture[str], road: str, line: str, message: str
) -> None:
    path = _with_drive(home, _drive(), road=road)
    lines = path.read_text(encoding="utf-8").splitlines()
    at = next(i for i, ln in enumerate(lines) if i > home.line("pg:") - 2 and line in ln) + 1
    assert _refused(home, capsys) == f"{path}:{at}: " + message.format(camp=home.root / "camp")


def test_a_drive_at_another_rate_than_the_benchs_is_refused_at_its_path(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _with_drive(home, _drive()[::2], fs=500.0)
    msg = _refused(home, capsys)
    assert msg.startswith(
        f"{path}:{home.line('path:')}: roads.pg.path = '{home.root / 'camp' / 'drives' / 'pg.csv'}': "
    ), msg
    assert "road.path sample rate [Hz] = 500.0 is not allowed: must be the bench rate 1000 Hz" in msg, msg


def test_a_drive_beyond_the_stroke_is_refused_before_anything_starts(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _with_drive(home, _drive(height=0.3))
    msg = _refused(home, capsys)
    assert msg.startswith(
        f"{path}:{home.line('pg:')}: run passive_pg_v20_r0 (road pg at 20 m/s) breaks an actuator limit: "
        "stroke peaks at "
    ), msg
    assert msg.endswith("2 of the 4 runs would be refused: give a drive within the limit, or a larger limits.stroke")
    _with_drive(home, _drive(height=10.0))  # 10 mm written as 10 (metres)
    assert _refused(home, capsys).endswith(
        "give a drive within the limit (a drive's displacement is in metres: this looks like millimetres), "
        "or a larger limits.stroke"
    )


def test_speeds_no_road_takes_are_refused(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """Only a drive: the campaign's speeds would not apply to it, which is a mistake to say."""
    text = CAMPAIGN.split("roads:\n", maxsplit=1)[0] + "roads:\n" + DRIVE + "band_limit: 15.0\nspeeds: [10.0]\n"
    _with_drive(home, _drive())
    path = home.write(text)
    assert _refused(home, capsys) == (
        f"{path}:{home.line('speeds:')}: speeds apply to no road: every road gives its own (a drive file its speed); "
        "remove speeds"
    )
    home.write(text.replace("speeds: [10.0]\n", ""))
    with pytest.raises(GraphStarted):
        _run(home, capsys)


# ---------------------------------------------------------------------------- the drive current forecast
LAB_DRIVE = "      circuit_timeout: 2.0\n      drive:\n        current_limit: 10.0  # the lab's drive\n"
"""The simulated rig's drive limited as the lab's (config/bench_cdaq9188.yaml outputs.current.limit)."""


def _forecast_in_index(home: Home) -> dict[str, Any]:
    forecast: dict[str, Any] = json.loads((home.out / "campaign.json").read_text())["predicted_drive_current"]
    return forecast


def test_the_paper_campaign_on_a_10_A_drive_is_warned_of_before_it_runs(
    home: Home, capsys: pytest.CaptureFixture[str]
) -> None:
    """Each distinct ISD run the lab's 10 A would clamp gets one line naming it, its forecast peak,
    the limit at its line, the share clamped and what to do; the campaign still comes up."""
    shipped = (ROOT / "config" / "campaigns" / "paper_bench.yaml").read_text(encoding="utf-8")
    timeout = "      circuit_timeout: 2.0    # lockstep on shared cores: wall time a circuit state may take [s]\n"
    home.write(shipped.replace("../suspensions/", "../sus/"), **{timeout: LAB_DRIVE})
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    err = capsys.readouterr().err.splitlines()
    assert len(home.sessions) == 1 and len(err) == 7, err  # 6 Class C specs, and the bump's (both repetitions)
    where = f"bench.nodes.sim_rig.drive.current_limit, {home.campaign}:{home.line('current_limit: 10.0')}"
    pattern = re.compile(
        r"fosusp campaign: warning: runs? (\S+?)(?:, \S+)? \(integer_isd, road (\w+) at (\d+) m/s\) would ask "
        rf"the drive up to ([\d.]+) A, beyond its limit of ±10 A \({re.escape(where)}\) on ([\d.]+) % of its "
        r"samples \(forecast\): clamped there, the rig does not emulate the designed strut; give the drive a larger "
        r"limit if it allows it, play a lower road or speed, or play it knowing its report will flag the run$"
    )
    forecast = _forecast_in_index(home)
    assert sorted(forecast) == sorted(
        r for r in json.loads((home.out / "campaign.json").read_text())["planned"] if r.startswith("integer_isd")
    )
    for line in err:
        m = pattern.match(line)
        assert m, line
        run = forecast[m.group(1)]
        assert run["limit_A"] == 10.0 and float(m.group(4)) == pytest.approx(run["peak_A"], rel=5e-3)
        assert float(m.group(5)) == pytest.approx(100 * run["clamps"] / run["samples"], rel=0.05)
        assert 10.0 < run["peak_A"] < 30.0  # the simulated bench's 30 A would hold them all
    assert "runs integer_isd_bump_v10_r0, integer_isd_bump_v10_r1 (" in err[-1]


def test_no_warning_for_a_passive_strut_or_a_built_network(home: Home, capsys: pytest.CaptureFixture[str]) -> None:
    """A limit no run can keep (1 mA): the passive strut draws no current, nor does a built network."""
    tiny = "      circuit_timeout: 2.0\n      drive:\n        current_limit: 0.001\n"
    home.write(**{"      circuit_timeout: 2.0\n": tiny})
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "run isd_class_c_v10_r0 (isd, road class_c at 10 m/s) would ask" in err[0], err
    assert list(_forecast_in_index(home)) == ["isd_class_c_v10_r0"]  # the passive strut is not forecast
    shutil.rmtree(home.out)
    home.sessions.clear()
    home.write(**{"      circuit_timeout: 2.0\n": tiny + "      electrical: built\n"})
    with pytest.raises(GraphStarted):
        _run(home, capsys)
    assert capsys.readouterr().err == "" and _forecast_in_index(home) == {}
