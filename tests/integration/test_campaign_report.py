"""``fosusp report`` on a campaign recorded through the real graph: files, numbers, bad input,
and the HTML rendered by a real headless browser (Debian chromium)."""

from __future__ import annotations

import csv
import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from conftest import WIDE_WATCHDOGS, isolated_ros_env
from fosusp_core.model_gap import road_change_cov
from fosusp_core.quarter_car import preset
from fosusp_core.records import read_run

ROOT = Path(__file__).resolve().parents[2]
RAMP_S = 1.0  # config/bench_sim.yaml: actuator ramp_in and ramp_out [s]
INDEX_COLS = {"body_acc": "body_acc_rms_m_s2", "working_space": "working_space_rms_m", "tyre_load": "tyre_load_rms_N"}


def _fosusp(env: dict[str, str], *args: str, timeout: float = 240) -> subprocess.CompletedProcess[str]:
    """``fosusp ARGS``: a campaign, which brings up the graph, as a real subprocess; the offline
    commands (report, validate) in this process."""
    if args[0] != "campaign":
        return run_fosusp(*args, env=env)
    cmd = [sys.executable, "-m", "fosusp_bringup", *args]
    return subprocess.run(cmd, check=False, env=env, capture_output=True, text=True, timeout=timeout, cwd=ROOT)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str]]:
    """2 suspensions x 15 m/s x 2 repetitions of 3 s, every run completed.

    A run that fails is the campaign test's (``test_campaign_run``: a fault, through the graph);
    the report's tests of failed runs add them to a copy of this campaign's index."""
    home = tmp_path_factory.mktemp("report_campaign")
    env = isolated_ros_env(home)
    spec = {
        "name": "report_small",
        "reference": "passive",
        "suspensions": {"passive": "preset:passive", "integer_isd": "preset:integer_isd"},
        "road": {"type": "iso8608", "class": "C", "duration": 3.0, "seed": 5},
        "band_limit": 15.0,
        "speeds": [15.0],
        "repetitions": 2,
        "bench": {"nodes": WIDE_WATCHDOGS},
    }
    path = home / "small.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = home / "camp"
    proc = _fosusp(env, "campaign", "run", str(path), "--sim", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    return out, env


@pytest.fixture(scope="module")
def report(campaign: tuple[Path, dict[str, str]]) -> Path:
    out, env = campaign
    proc = _fosusp(env, "report", str(out))
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    assert last == f"report: {out / 'report' / 'report.html'}"
    return out / "report"


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_files_and_numbers_match_the_bags(campaign: tuple[Path, dict[str, str]], report: Path) -> None:
    out, _ = campaign
    for name in ("report.html", "report.md", "results.json", "tables/indices.csv", "tables/runs.csv"):
        assert (report / name).is_file(), name
    index = json.loads((out / "campaign.json").read_text())
    completed = {k: v for k, v in index["runs"].items() if v["status"] == "completed"}
    assert len(completed) == 4
    runs = {r["run_id"]: r for r in _rows(report / "tables/runs.csv")}
    assert set(runs) == set(completed)
    direct: dict[str, dict[str, float]] = {}
    for rid, entry in completed.items():
        data = read_run(out / entry["bag"])
        idx = data.indices(discard_start=RAMP_S, discard_end=RAMP_S)
        direct[rid] = {k: float(idx[k]) for k in INDEX_COLS}
        for k, col in INDEX_COLS.items():
            assert float(runs[rid][col]) == direct[rid][k], (rid, k)
        assert float(runs[rid]["window_start_s"]) == pytest.approx(RAMP_S, abs=1e-3)
        assert float(runs[rid]["window_end_s"]) == pytest.approx(data.samples.duration_s - RAMP_S, abs=2e-3)
        assert int(runs[rid]["samples"]) == int(data.window(discard_start=RAMP_S, discard_end=RAMP_S).sum())

    table = {(r["speed_m_s"], r["suspension"]): r for r in _rows(report / "tables/indices.csv")}
    assert set(table) == {("15.0", "passive"), ("15.0", "integer_isd")}
    means: dict[str, dict[str, float]] = {}
    for sus in ("passive", "integer_isd"):
        row = table[("15.0", sus)]
        assert row["n"] == "2"
        means[sus] = {}
        for k in INDEX_COLS:
            vals = [direct[f"{sus}_v15_r{r}"][k] for r in (0, 1)]
            u = INDEX_COLS[k].split("_rms_")[1]
            assert float(row[f"{k}_rms_mean_{u}"]) == pytest.approx(np.mean(vals), rel=1e-12)
            assert float(row[f"{k}_rms_std_{u}"]) == pytest.approx(np.std(vals, ddof=1), rel=1e-9)
            assert float(row[f"{k}_rms_std_{u}"]) > 0  # two road seeds: the repetitions differ
            means[sus][k] = float(row[f"{k}_rms_mean_{u}"])
    isd = table[("15.0", "integer_isd")]
    samples, fs = int(runs["integer_isd_v15_r0"]["samples"]), float(runs["integer_isd_v15_r0"]["sample_rate_hz"])
    for k in INDEX_COLS:
        expect = (means["integer_isd"][k] - means["passive"][k]) / means["passive"][k] * 100.0
        assert float(isd[f"{k}_change_pct"]) == pytest.approx(expect, rel=1e-9)
        assert float(table[("15.0", "passive")][f"{k}_change_pct"]) == 0.0
        # Its standard error: of each road seed's own change (both struts ran seeds 0 and 1).
        per_seed = [100.0 * (direct[f"integer_isd_v15_r{r}"][k] / direct[f"passive_v15_r{r}"][k] - 1.0) for r in (0, 1)]
        assert float(isd[f"{k}_change_se_pct"]) == pytest.approx(np.std(per_seed, ddof=1) / np.sqrt(2), rel=1e-9)
        u = INDEX_COLS[k].split("_rms_")[1]
        exact = [float(table[("15.0", s)][f"{k}_rms_model_exact_{u}"]) for s in ("integer_isd", "passive")]
        assert float(isd[f"{k}_change_model_exact_pct"]) == pytest.approx(100.0 * (exact[0] / exact[1] - 1.0))
        # The spread the finite window gives that change over the two seeds (docs/PHYSICS.md (26)).
        window = road_change_cov(preset("integer_isd"), preset("passive"), "C", 15.0, samples, fs)[k]
        spread = 100.0 * exact[0] / exact[1] * window / np.sqrt(2)
        assert float(isd[f"{k}_change_window_expected_pct"]) == pytest.approx(spread, rel=2e-3)
        assert spread > 1.0 and math.isnan(float(table[("15.0", "passive")][f"{k}_change_window_expected_pct"]))

    assert _rows(report / "tables/failed.csv") == []
    md = (report / "report.md").read_text()
    page = (report / "report.html").read_text()
    pct = f"{float(isd['body_acc_change_pct']):+.1f} ± {float(isd['body_acc_change_window_expected_pct']):.1f} %"
    pct += f" (model {float(isd['body_acc_change_model_exact_pct']):+.1f} %;"
    pct += f" seeds ± {float(isd['body_acc_change_se_pct']):.1f})"
    for text in (md, page):
        assert pct in text
        assert "Runs not completed" not in text
        assert "bench_config_sha256" in text  # the manifests
    assert len(re.findall(r'src="data:image/png;base64,', page)) == 3
    assert "figures/time_v15.png" in md and (report / "figures/time_v15.png").is_file()
    assert not list(out.glob(".report.*"))


def test_model_beside_every_measurement(campaign: tuple[Path, dict[str, str]], report: Path) -> None:
    """(a) on the measured drive within 1 % of every run, (b) exact, and the split of the gap."""
    from fosusp_core.quarter_car import preset
    from fosusp_core.simulate import rms_exact

    from fosusp_core import offline_loop

    out, _ = campaign
    runs = {r["run_id"]: r for r in _rows(report / "tables/runs.csv")}
    agreement = []
    for rid, row in runs.items():
        data = read_run(out / "bags" / rid)
        car = preset(row["suspension"])
        mask = data.window(discard_start=RAMP_S, discard_end=RAMP_S)
        loop = offline_loop.sampled_loop(car, data.samples["actuator_disp"], 1000.0)  # (a), recomputed here
        exact = rms_exact(car, "C", 15.0)  # (b)
        for k, col in INDEX_COLS.items():
            u = col.split("_rms_")[1]
            measured, on_drive = float(row[col]), float(row[f"{k}_rms_model_on_drive_{u}"])
            assert on_drive == pytest.approx(float(np.sqrt(np.mean(loop[k][mask] ** 2))), rel=1e-9), (rid, k)
            assert float(row[f"{k}_rms_model_exact_{u}"]) == pytest.approx(exact[k], rel=1e-12), (rid, k)
            diff = float(row[f"{k}_rms_vs_model_on_drive_pct"])
            assert diff == pytest.approx(100 * (measured / on_drive - 1), rel=1e-9)
            assert abs(diff) < 1.0, (rid, k, diff)  # the acceptance: within 1 % RMS for every run
            assert float(row[f"{k}_rms_window_expected_pct"]) > 1.0
            agreement.append(abs(diff))
    assert len(agreement) == 12
    print(f"model on the measured drive vs bench: largest |difference| {max(agreement):.3f} % over 4 runs x 3 indices")

    table = {r["suspension"]: r for r in _rows(report / "tables/indices.csv")}
    for sus, row in table.items():
        for k, col in INDEX_COLS.items():
            u = col.split("_rms_")[1]
            mean = float(row[f"{k}_rms_mean_{u}"])
            for m in ("on_drive", "exact"):
                model = float(row[f"{k}_rms_model_{m}_{u}"])
                assert float(row[f"{k}_vs_model_{m}_pct"]) == pytest.approx(100 * (mean / model - 1), rel=1e-9)
            assert abs(float(row[f"{k}_vs_model_on_drive_pct"])) < 1.0, (sus, k)

    gaps = _rows(report / "tables/model_gap.csv")
    assert {(g["suspension"], g["index"], g["quantity"]) for g in gaps} == {
        (s, k, "rms") for s in ("passive", "integer_isd") for k in INDEX_COLS
    }
    for g in gaps:
        factors = [float(g[f"{n}_pct"]) / 100 for n in ("strut", "tracking", "band_limit", "ramps", "window")]
        assert float(np.prod([1 + f for f in factors])) - 1 == pytest.approx(float(g["gap_pct"]) / 100, rel=1e-9)
        assert float(g["model_exact"]) == pytest.approx(
            float(table[g["suspension"]][f"{g['index']}_rms_model_exact_{INDEX_COLS[g['index']].split('_rms_')[1]}"])
        )
        assert abs(float(g["strut_pct"])) < 1.0 and float(g["window_expected_pct"]) > 1.0
    tyre = [g for g in gaps if g["index"] == "tyre_load"]
    assert all(float(g["band_limit_pct"]) < -5.0 for g in tyre)  # the 15 Hz band limit cuts the wheel hop

    results = json.loads((report / "results.json").read_text())
    assert len(results["model_gap"]) == len(gaps)
    assert results["model_gap"][0]["gap_pct"] == pytest.approx(float(gaps[0]["gap_pct"]), rel=1e-12)
    for r in results["runs"]:
        model = r["model"]
        assert set(model["rms"]) == {"on_drive", "commanded", "ramped", "requested", "exact"}, model
        assert model["rms"]["on_drive"]["body_acc"] == r["body_acc_rms_model_on_drive_m_s2"]
        assert set(model["window_expected_cov"]) == set(INDEX_COLS)
    for name in ("report.md", "report.html"):
        text = (report / name).read_text()
        assert "model on the measured drive" in text and "model on the requested road" in text
        assert "Gap between the model on the requested road and the measurement" in text


def test_bad_campaign_dir_is_one_line_exit_2_and_a_corrupt_bag_is_one_failed_run(
    campaign: tuple[Path, dict[str, str]], tmp_path: Path
) -> None:
    out, env = campaign
    missing = _fosusp(env, "report", str(tmp_path / "nope"), timeout=60)
    assert missing.returncode == 2
    assert missing.stderr.strip() == f"fosusp report: {tmp_path / 'nope'}: no such campaign folder"
    assert not (tmp_path / "nope").exists()

    empty = tmp_path / "empty"
    empty.mkdir()
    no_index = _fosusp(env, "report", str(empty), timeout=60)
    assert no_index.returncode == 2
    assert len(no_index.stderr.strip().splitlines()) == 1 and "no campaign.json" in no_index.stderr
    assert list(empty.iterdir()) == []

    copy = tmp_path / "corrupt"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("report"))
    mcap = next((copy / "bags" / "integer_isd_v15_r1").glob("*.mcap"))
    raw = mcap.read_bytes()
    mcap.write_bytes(raw[: len(raw) // 2] + b"\x00" * 64)
    bad = _fosusp(env, "report", str(copy), timeout=60)  # the other runs are reported, this one marked
    assert bad.returncode == 0, bad.stderr
    failed = {r["run_id"]: r for r in _rows(copy / "report" / "tables" / "failed.csv")}
    assert failed["integer_isd_v15_r1"]["outcome"] == "unreadable"
    assert "integer_isd_v15_r1" in failed["integer_isd_v15_r1"]["reason"]
    reported = {r["run_id"] for r in _rows(copy / "report" / "tables" / "runs.csv")}
    assert "integer_isd_v15_r0" in reported and "integer_isd_v15_r1" not in reported
    assert not [p.name for p in copy.iterdir() if p.name.startswith(".report")]


def test_a_bump_whose_every_run_failed_gives_a_report_that_says_so(
    campaign: tuple[Path, dict[str, str]], tmp_path: Path
) -> None:
    """Each run over the bump failed (a fault, as the index records one). The report of the runs
    that completed is written, and its bump table says that none over the bump did (it had raised
    an IndexError on the empty table)."""
    out, env = campaign
    copy = tmp_path / "bump_failed"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("report"))
    index = json.loads((copy / "campaign.json").read_text(encoding="utf-8"))
    index["roads"]["bump"] = {"type": "bump", "height": 0.05, "length": 0.3, "lead_in": 2.0, "duration": 5.0}
    index["has_bump"] = True
    played = next(iter(index["runs"].values()))
    for s in ("passive", "integer_isd"):
        rid = f"{s}_bump_v15_r0"
        index["runs"][rid] = {**played, "suspension": s, "road": "bump", "road_type": "bump", "speed": 15.0}
        index["runs"][rid].update(
            status="failed", outcome="fault", cause="guard_trip", reason="circuit model: passivity guard: ..."
        )
    (copy / "campaign.json").write_text(json.dumps(index), encoding="utf-8")
    proc = _fosusp(env, "report", str(copy), timeout=120)
    assert proc.returncode == 0, proc.stderr
    results = json.loads((copy / "report" / "results.json").read_text(encoding="utf-8"))
    assert results["bump"] == [] and len(results["runs"]) == 4
    failed = {r["run_id"] for r in _rows(copy / "report" / "tables" / "failed.csv")}
    assert failed == {"passive_bump_v15_r0", "integer_isd_bump_v15_r0"}
    assert not (copy / "report" / "tables" / "bump.csv").exists()
    page = (copy / "report" / "report.md").read_text(encoding="utf-8")
    assert "Bump: no run over the bump completed (the failed runs below say why)" in page


def _chromium(profile: Path, *args: str) -> subprocess.CompletedProcess[str]:
    cmd = [
        "chromium",
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--user-data-dir={profile}",
        "--virtual-time-budget=5000",
        *args,
    ]
    return subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=90)


def test_headless_browser_renders_tables_and_decodes_images(report: Path, tmp_path: Path) -> None:
    from matplotlib.image import imread

    assert shutil.which("chromium"), "chromium is missing: apt-get install chromium (system-packages.txt)"
    page = report / "report.html"
    dom = _chromium(tmp_path / "profile", "--dump-dom", page.as_uri())
    assert dom.returncode == 0, dom.stderr[-2000:]
    m = re.search(r'<body[^>]*data-images-ok="(\d+)/(\d+)"', dom.stdout)
    assert m is not None, dom.stdout[:2000]
    assert m.group(1) == m.group(2) == "3"
    table = re.search(r'<table id="indices">.*?</table>', dom.stdout, re.S)
    assert table is not None
    # Wide tables scroll in a box of their own rather than run past the page.
    assert re.search(r'<div class="table-wrap" style="overflow-x: auto;[^"]*"><table id="indices">', dom.stdout)
    rows = re.findall(r"<tr>(.*?)</tr>", table.group(0), re.S)
    body = [r for r in rows if "<td" in r]
    assert len(body) == 2
    for r in body:
        cells = re.findall(r"<td[^>]*>(.*?)</td>", r, re.S)
        assert cells[:2] == ["class_C", "15"], cells
        assert re.fullmatch(r"\d+\.\d+ ± \d+\.\d+", cells[4]), cells
        for model in cells[5:7]:  # the model columns: (a) on the measured drive, (b) on the requested road
            assert re.fullmatch(r"\d+\.\d+ \([+-]\d+\.\d %\)", model), cells
    head = re.findall(r"<th>(.*?)</th>", table.group(0), re.S)
    assert head[4:8] == [
        "RMS body acceleration [m/s^2]",
        "model on the measured drive",
        "model on the requested road",
        "change [%]",
    ], head
    gap = re.search(r'<table id="model_gap">.*?</table>', dom.stdout, re.S)
    assert gap is not None
    assert len([r for r in re.findall(r"<tr>(.*?)</tr>", gap.group(0), re.S) if "<td" in r]) == 6

    shot = tmp_path / "shot.png"
    png = _chromium(tmp_path / "profile2", f"--screenshot={shot}", "--window-size=1200,1600", page.as_uri())
    assert png.returncode == 0, png.stderr[-2000:]
    pixels = np.asarray(imread(shot))[..., :3]
    assert pixels.shape[0] == 1600 and pixels.shape[1] == 1200
    assert float(pixels.std()) > 0.05  # not a blank page (0..1 floats)
    assert float((pixels.mean(axis=2) < 0.5).mean()) > 0.005  # dark pixels: text and lines


def test_validate_model_matches_the_simulated_rig(campaign: tuple[Path, dict[str, str]], tmp_path: Path) -> None:
    out, env = campaign
    bag = out / "bags" / "integer_isd_v15_r0"
    plot = tmp_path / "plots"
    proc = _fosusp(env, "validate", str(bag), "--coherence", "0.5", "--plot", str(plot), "--json", timeout=60)
    assert proc.returncode == 0, proc.stderr
    j = json.loads(proc.stdout)
    assert j["suspension"] == "preset:integer_isd"
    idx = read_run(bag).indices(discard_start=RAMP_S, discard_end=RAMP_S)
    for k, col in INDEX_COLS.items():
        u = col.split("_rms_")[1]
        assert j[f"{k}_rms_measured_{u}"] == float(idx[k])
        assert abs(j[f"{k}_rms_error_pct"]) < 0.5, (k, j)
    # A 1 s window: too short for a spectral comparison, and it says so.
    assert j["h1_bins_compared"] == 0 and j["spectral_note"].startswith("too short for a spectral comparison"), j
    assert sorted(p.name for p in plot.iterdir()) == ["h1.png", "psd.png"]
    # The wrong strut on the model: the error shows.
    wrong = _fosusp(env, "validate", str(bag), "--suspension", "preset:passive", "--json", timeout=60)
    verdict = json.loads(wrong.stdout)
    assert abs(verdict["working_space_rms_error_pct"]) > 2.0
    assert wrong.returncode == (1 if verdict["disagreements"] else 0), wrong.stderr  # 1: validation failed
    bad = _fosusp(env, "validate", str(tmp_path / "nobag"), timeout=60)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "nobag" in bad.stderr


def test_a_campaign_plays_a_drive_file_and_reports_the_exact_model_on_it(tmp_path: Path) -> None:
    """A drive file as a campaign road, through the graph: its runs at the drive's own speed, the
    model on the measured drive within 1 %, and (b) the exact response to the file's samples."""
    from fosusp_core.quarter_car import preset
    from fosusp_core.road import iso_road
    from fosusp_core.simulate import time_response

    env = isolated_ros_env(tmp_path / "home")
    z = iso_road("C", 20.0, 3.0, fs=1000.0, seed=11).z
    (tmp_path / "drives").mkdir()
    rows = "".join(f"{i / 1000.0:.3f},{v:.9e}\n" for i, v in enumerate(z))
    (tmp_path / "drives" / "pg.csv").write_text("time_s,displacement_m\n" + rows, encoding="utf-8")
    spec = {
        "name": "drive_small",
        "suspensions": {"integer_isd": "preset:integer_isd"},
        # A raw Class C road: low-passed by its own band_limit (the campaign's would not apply to it).
        "roads": {"pg": {"type": "file", "path": "drives/pg.csv", "speed": 20.0, "band_limit": 15.0}},
        "bench": {"nodes": WIDE_WATCHDOGS},
    }
    (tmp_path / "drive.yaml").write_text(yaml.safe_dump(spec))
    out = tmp_path / "camp"
    proc = _fosusp(env, "campaign", "run", str(tmp_path / "drive.yaml"), "--sim", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    (row,) = _rows(out / "report" / "tables" / "runs.csv")
    assert (row["run_id"], row["road"], row["speed_m_s"]) == ("integer_isd_pg_v20_r0", "pg", "20.0")
    data = read_run(out / "bags" / row["run_id"])
    assert data.drive is not None and data.drive.data == (tmp_path / "drives" / "pg.csv").read_bytes()  # kept
    assert data.manifest is not None and yaml.safe_load(data.manifest.spec_yaml)["band_limit"] == 15.0  # its own
    mask = data.window(discard_start=RAMP_S, discard_end=RAMP_S)
    t = np.arange(mask.size) / 1000.0
    exact = time_response(preset("integer_isd"), (t, z[: mask.size]), method="fft")
    for k, col in INDEX_COLS.items():
        assert abs(float(row[f"{k}_rms_vs_model_on_drive_pct"])) < 1.0, (k, row)
        want = float(np.sqrt(np.mean(exact[k][mask] ** 2)))
        unit = col.split("_rms_")[1]
        assert float(row[f"{k}_rms_model_exact_{unit}"]) == pytest.approx(want, rel=1e-3), k
