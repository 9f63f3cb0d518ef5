"""The ``fosusp simulate`` and ``fosusp demo`` commands.

The demo, which brings up the graph, and the launcher script run as real subprocesses; the
other command lines run in this process through the CLI's ``main`` (``tests/cli_inprocess.py``).

Numbers printed by the CLI are checked against the core called in this process: the CLI must
add presentation only, never physics of its own.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_bringup.evaluate import BUMP_METHOD
from fosusp_core.metrics import improvement
from fosusp_core.quarter_car import (
    INDICES,
    UNIT_SUFFIX,
    QuarterCar,
    fo_isd,
    from_dict,
    passive_reference,
    peak_gains,
    preset,
)
from fosusp_core.simulate import Indices, bump_ptp, rms_exact

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = sorted((ROOT / "config" / "suspensions").glob("*.yaml"))
GAIN_SUFFIX = {"body_acc": "m_s2_per_m", "working_space": "m_per_m", "tyre_load": "N_per_m"}


def run_cli(*args: str | Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``fosusp ARGS`` as a real ``python -m fosusp_bringup`` subprocess."""
    env = {**os.environ, "FOSUSP_ROOT": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "fosusp_bringup", *map(str, args)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def load_yaml_car(path: Path) -> QuarterCar:
    import yaml

    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data.setdefault("name", path.stem)
    return from_dict(data)


# ---------------------------------------------------------------------------- simulate
def test_example_configs_exist_and_match_the_presets() -> None:
    names = {p.stem for p in CONFIGS}
    assert {"fo_isd", "integer_isd", "passive"} <= names
    for stem in ("fo_isd", "integer_isd", "passive"):
        from_file = rms_exact(load_yaml_car(ROOT / "config" / "suspensions" / f"{stem}.yaml"), "C", 20.0)
        from_preset = rms_exact(preset(stem), "C", 20.0)
        for i in INDICES:
            assert from_file[i] == pytest.approx(from_preset[i], rel=1e-12), (stem, i)


def test_simulate_help_explains_options_with_units_and_defaults() -> None:
    r = run_fosusp("simulate", "--help")
    assert r.returncode == 0, r.stderr
    text = " ".join(r.stdout.split())  # argparse wraps to the terminal width
    for option in ("--preset", "--road-class", "--speeds", "--bump-height", "--bump-length", "--bump-speed"):
        assert option in text
    for option in ("--json", "--out"):
        assert option in text
    for unit in ("[m/s]", "[m]", "m/s^2", "[N]", "Hz"):
        assert unit in text, unit
    assert "default: 10,20,30" in text
    assert "default: C" in text
    assert "default: 0.05" in text


def test_simulate_prints_a_table_with_units_for_the_example_configs() -> None:
    r = run_fosusp("simulate", *CONFIGS)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    for name in ("FO-ISD", "IO-ISD", "passive"):
        assert name in out
    for row in ("RMS at 10 m/s", "RMS at 20 m/s", "RMS at 30 m/s", "LF peak", "HF peak", "bump peak-to-peak"):
        assert row in out, row
    for unit in ("m/s^2", "(m/s^2)/m", "N/m", " Hz"):
        assert unit in out, unit
    fo = rms_exact(load_yaml_car(ROOT / "config" / "suspensions" / "fo_isd.yaml"), "C", 20.0)
    assert f"{fo.working_space:.4g}" in out


def test_simulate_json_has_unit_keys_and_the_core_numbers() -> None:
    speeds = (10.0, 25.0)
    r = run_fosusp("simulate", *CONFIGS, "--speeds", "10,25", "--road-class", "d", "--bump-height", "0.04", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["study"]["road_class"] == "D"
    assert data["study"]["speeds_m_s"] == list(speeds)
    assert data["study"]["bump"] == {"shape": "1 - cos", "height_m": 0.04, "length_m": 0.3, "speed_m_s": 10.0}
    assert [s["source"] for s in data["suspensions"]] == [str(p) for p in CONFIGS]
    for path, entry in zip(CONFIGS, data["suspensions"]):
        car = load_yaml_car(path)
        assert entry["name"] == car.name
        assert [row["speed_m_s"] for row in entry["rms"]] == list(speeds)
        for row, v in zip(entry["rms"], speeds):
            expected = rms_exact(car, "D", v)
            for i in INDICES:
                assert row[f"{i}_rms_{UNIT_SUFFIX[i]}"] == pytest.approx(expected[i], rel=1e-12)
        peaks = peak_gains(car)
        for i in INDICES:
            p = entry["peaks"][i]
            assert p[f"lf_gain_{GAIN_SUFFIX[i]}"] == pytest.approx(peaks[i].lf_gain, rel=1e-12)
            assert p[f"hf_gain_{GAIN_SUFFIX[i]}"] == pytest.approx(peaks[i].hf_gain, rel=1e-12)
            assert p["lf_freq_hz"] == pytest.approx(peaks[i].lf_hz, rel=1e-12)
            assert p["hf_freq_hz"] == pytest.approx(peaks[i].hf_hz, rel=1e-12)
        ptp = bump_ptp(car, height=0.04, length=0.3, speed=10.0, method=BUMP_METHOD)
        for i in INDICES:
            assert entry["bump_ptp"][f"{i}_ptp_{UNIT_SUFFIX[i]}"] == pytest.approx(ptp[i], rel=1e-12)


def test_simulate_presets_and_out_file(tmp_path: Path) -> None:
    target = tmp_path / "results.json"
    r = run_fosusp("simulate", "--preset", "passive", "--preset", "fo_isd", "--speeds", "20", "--json", "--out", target)
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
    data = json.loads(target.read_text(encoding="utf-8"))
    assert [s["name"] for s in data["suspensions"]] == ["passive", "FO-ISD"]
    assert data["suspensions"][0]["source"] == "preset:passive"
    expected = rms_exact(passive_reference(), "C", 20.0)
    assert data["suspensions"][0]["rms"][0]["body_acc_rms_m_s2"] == pytest.approx(expected.body_acc, rel=1e-12)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]  # no temporary file left


def test_suspensions_of_one_name_get_a_column_each_told_apart_by_their_file(tmp_path: Path) -> None:
    fo = (ROOT / "config" / "suspensions" / "fo_isd.yaml").read_text(encoding="utf-8")
    for path in (tmp_path / "a" / "x.yaml", tmp_path / "b" / "x.yaml", tmp_path / "b" / "y.yaml"):
        path.parent.mkdir(exist_ok=True)
        path.write_text(fo, encoding="utf-8")  # each name: FO-ISD
    a, b, y = tmp_path / "a" / "x.yaml", tmp_path / "b" / "x.yaml", tmp_path / "b" / "y.yaml"
    r = run_fosusp("simulate", a, b, y, "--preset", "fo_isd", "--preset", "passive", "--speeds", "20", "--json")
    assert r.returncode == 0, r.stderr
    names = [s["name"] for s in json.loads(r.stdout)["suspensions"]]
    # the stem where it tells them apart, the path where two stems are one, a unique name as it is
    assert names == [f"FO-ISD ({a})", f"FO-ISD ({b})", "FO-ISD (y)", "FO-ISD (preset:fo_isd)", "passive"]
    table = run_fosusp("simulate", y, "--preset", "fo_isd", "--speeds", "20")
    assert table.returncode == 0 and "FO-ISD (y)  FO-ISD (preset:fo_isd)" in table.stdout, table.stdout


def test_simulate_reads_1e_3_as_the_number_1_0e_3(tmp_path: Path) -> None:
    """YAML 1.1 (PyYAML alone) reads 1e-3 as text; the suspension loader reads it as YAML 1.2."""
    dot = (ROOT / "config" / "suspensions" / "integer_isd.yaml").read_text(encoding="utf-8")
    plain = tmp_path / "integer_isd.yaml"
    plain.write_text(dot.replace("wb: 1.0e-3", "wb: 1e-3").replace("wh: 1.0e+3", "wh: 1E3"), encoding="utf-8")
    assert "wb: 1e-3" in plain.read_text() and "wh: 1E3" in plain.read_text()
    runs = [
        run_fosusp("simulate", f, "--speeds", "20", "--json")
        for f in (ROOT / "config/suspensions/integer_isd.yaml", plain)
    ]
    assert [r.returncode for r in runs] == [0, 0], [r.stderr for r in runs]
    with_dot, without = (json.loads(r.stdout)["suspensions"][0] for r in runs)
    assert with_dot.pop("source") != without.pop("source")
    assert without == with_dot  # the same numbers, bit for bit


def _bad_yaml(tmp_path: Path, case: str) -> tuple[Path, list[str]]:
    """A broken copy of an example config and the words its error line must contain."""
    good = (ROOT / "config" / "suspensions" / "fo_isd.yaml").read_text(encoding="utf-8")
    path = tmp_path / f"{case}.yaml"
    if case == "negative_mass":
        text, words = good.replace("ms: 675.0", "ms: -675.0"), ["ms", "-675", "> 0", "kg"]
    elif case == "order_2_5":
        text, words = good.replace("a: 0.82", "a: 2.5"), ["inerter.network.elements.a", "2.5", "(0, 2)"]
    elif case == "unknown_key":
        text, words = good.replace("k: 53100.0", "k_spring: 53100.0"), ["k_spring", "allowed keys", "ms"]
    elif case == "unknown_nested_key":
        text, words = good.replace("R3: 246.86", "R4: 246.86"), ["R4", "inerter.network.elements", "R3"]
    elif case == "syntax_error":
        text, words = good.replace("mu: 62.5", "mu: [62.5"), ["YAML"]
    elif case == "duplicate_key":
        first = good.splitlines().index(next(x for x in good.splitlines() if x.startswith("k:"))) + 1
        second = len(good.splitlines()) + 1
        text, words = good + "k: 1.0\n", [f"{path}:{second}: duplicate key 'k' (first on line {first})"]
    else:
        return path, ["no such file"]  # "missing": never written
    assert text != good
    path.write_text(text, encoding="utf-8")
    return path, words


@pytest.mark.parametrize(
    "case",
    ["negative_mass", "order_2_5", "unknown_key", "unknown_nested_key", "syntax_error", "duplicate_key", "missing"],
)
def test_bad_yaml_fails_with_one_line_and_writes_nothing(tmp_path: Path, case: str) -> None:
    bad, words = _bad_yaml(tmp_path, case)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    good = ROOT / "config" / "suspensions" / "passive.yaml"
    r = run_fosusp("simulate", good, bad, "--json", "--out", out_dir / "results.json")
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert bad.name in lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert "Traceback" not in r.stderr
    assert list(out_dir.iterdir()) == []


def test_bad_option_values_are_usage_errors() -> None:
    bad = (
        ["--road-class", "Z"],
        ["--speeds", "10,-5"],
        ["--speeds", "10,10"],
        ["--bump-length", "0"],
        ["--preset", "x"],
    )
    for args in bad:
        r = run_fosusp("simulate", *args)
        assert r.returncode == 2, args
        assert r.stdout == ""
        assert "error:" in r.stderr


# ---------------------------------------------------------------------------- demo
def test_demo_writes_the_report_with_the_core_numbers(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    r = run_cli("demo", "--out", out, "--duration", "4", timeout=300)  # the shortest roads it takes
    assert r.returncode == 0, r.stderr
    assert "roads of 4 s in" in r.stdout
    # The bench's changes are of one short road each: the spread to expect of them is said beside them.
    from fosusp_core.model_gap import road_window_cov
    from fosusp_core.quarter_car import passive_reference

    spread = 100.0 * road_window_cov(passive_reference(), "C", 20.0, 4000, 1000.0).body_acc
    said = f"one 4 s road's RMS at 20 m/s spreads about the exact (1 sigma): body acceleration ±{spread:.1f} %"
    assert said in r.stdout
    assert r.stdout.strip().splitlines()[-1] == f"report: {out / 'report.html'}"
    assert "FO-ISD" in r.stdout

    pngs = {
        "gain_body_acc.png",
        "gain_working_space.png",
        "gain_tyre_load.png",
        "rms_per_speed.png",
        "bump_time_history.png",
        "network_admittance_bode.png",
    }
    assert {p.name for p in out.iterdir()} == {"report.md", "report.html", "results.json", *pngs}
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert [p.name for p in tmp_path.iterdir()] == ["demo"]  # the temporary folder was renamed

    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.count('src="data:image/png;base64,') == len(pngs)  # self-contained
    md = (out / "report.md").read_text(encoding="utf-8")
    for name in pngs:
        assert f"]({name})" in md

    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert data["study"]["road_class"] == "C"
    assert data["study"]["speeds_m_s"] == [10.0, 20.0, 30.0]
    assert data["reference"] == "passive"
    cars = {"FO-ISD": fo_isd(), "passive": passive_reference()}
    entries = {s["name"]: s for s in data["suspensions"]}
    assert set(entries) == set(cars)
    rms_by_car: dict[str, dict[float, Indices]] = {}
    for name, car in cars.items():
        rms_by_car[name] = {}
        for row in entries[name]["rms"]:
            v = row["speed_m_s"]
            rms_by_car[name][v] = expected = rms_exact(car, "C", v)
            for i in INDICES:
                assert row[f"{i}_rms_{UNIT_SUFFIX[i]}"] == pytest.approx(expected[i], rel=1e-12)
        ptp = bump_ptp(car, height=0.05, length=0.3, speed=10.0)
        peaks = peak_gains(car)
        for i in INDICES:
            assert entries[name]["bump_ptp"][f"{i}_ptp_{UNIT_SUFFIX[i]}"] == pytest.approx(ptp[i], rel=1e-12)
            assert entries[name]["peaks"][i][f"hf_gain_{GAIN_SUFFIX[i]}"] == pytest.approx(peaks[i].hf_gain, rel=1e-12)
    change = data["change_vs_reference_pct"]["FO-ISD"]
    for row in change["rms"]:
        v = row["speed_m_s"]
        values = {n: rms_by_car[n][v].as_dict() for n in cars}
        expected_pct = improvement(values, "passive")["FO-ISD"]
        for i in INDICES:
            assert row[f"{i}_rms_change_pct"] == pytest.approx(expected_pct[i], rel=1e-12, abs=1e-12)
            assert f"{expected_pct[i]:+.1f} %" in md
    assert data["network_admittance"]["max_magnitude_gap_db"] > 0
    assert sorted(data["plots"]) == sorted(pngs)
    # The bump is played on the bench (low-passed so that it fits the default actuator limits),
    # and the bench's peak-to-peak agrees with the model of the bump it played.
    bump = data["bench"]["bump"]
    assert bump is not None and bump["suspension"] == "FO-ISD", data["bench"]["bump_answer"]
    for i in INDICES:
        key = f"{i}_ptp_{UNIT_SUFFIX[i]}"
        assert bump[key] == pytest.approx(bump[f"offline_{key}"], rel=0.02), (i, bump)  # 0.5 % measured
    assert "The bump: played on the bench (FO-ISD) low-passed at 15 Hz" in md


def test_demo_refuses_a_foreign_folder_and_leaves_it_alone(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me", encoding="utf-8")
    r = run_fosusp("demo", "--out", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert str(out) in lines[0]
    assert "not a fosusp report" in lines[0]
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_demo_default_folder_is_timestamped_under_out() -> None:
    import datetime as dt

    from fosusp_bringup import project_root
    from fosusp_bringup.demo_cmd import default_out

    path = default_out(dt.datetime(2026, 1, 2, 3, 4, 5))
    assert path == project_root() / "out" / "demo-20260102-030405"


def test_simulate_out_into_a_missing_folder_is_one_line(tmp_path: Path) -> None:
    r = run_fosusp("simulate", "--preset", "passive", "--out", tmp_path / "nope" / "r.txt")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "does not exist" in lines[0]
    assert str(tmp_path / "nope") in lines[0]
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- atomic output, in process
def test_atomic_directory_leaves_nothing_on_failure_and_replaces_a_previous_report(tmp_path: Path) -> None:
    from fosusp_bringup.fileio import atomic_directory

    target = tmp_path / "report"
    with pytest.raises(RuntimeError, match="half way"), atomic_directory(target) as tmp:
        (tmp / "report.md").write_text("partial", encoding="utf-8")
        raise RuntimeError("half way")
    assert list(tmp_path.iterdir()) == []

    with atomic_directory(target) as tmp:
        (tmp / "results.json").write_text("{}", encoding="utf-8")
        (tmp / "old.png").write_bytes(b"1")
    with atomic_directory(target) as tmp:
        (tmp / "results.json").write_text('{"run": 2}', encoding="utf-8")
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    assert [p.name for p in target.iterdir()] == ["results.json"]
    assert (target / "results.json").read_text(encoding="utf-8") == '{"run": 2}'


def test_atomic_write_text_keeps_the_old_file_on_failure(tmp_path: Path) -> None:
    from fosusp_bringup.fileio import atomic_write_text

    target = tmp_path / "out.txt"
    atomic_write_text(target, "first\n")
    with pytest.raises(TypeError):
        atomic_write_text(target, 42)  # type: ignore[arg-type]
    assert target.read_text(encoding="utf-8") == "first\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_the_launcher_ignores_an_inherited_pythonpath(tmp_path: Path) -> None:
    # A sourced ROS setup.bash exports PYTHONPATH; its packages would shadow this checkout's.
    shadow = tmp_path / "fosusp_bringup"
    shadow.mkdir()
    (shadow / "__init__.py").write_text("raise SystemExit('the inherited PYTHONPATH was used')\n")
    (shadow / "__main__.py").write_text("raise SystemExit('the inherited PYTHONPATH was used')\n")
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    launcher = str(ROOT / "bringup_scripts" / "fosusp")
    proc = subprocess.run([launcher, "--help"], check=False, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert f"fosusp: ignoring PYTHONPATH={tmp_path}" in proc.stderr
    assert "usage: fosusp" in proc.stdout
