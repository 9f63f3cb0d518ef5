"""``fosusp campaign run`` on a real graph: recorded runs, a failed run, the index, --resume, Ctrl-C."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml
from conftest import WIDE_WATCHDOGS
from fosusp_core.records import read_run

ROOT = Path(__file__).resolve().parents[2]
_LIMIT_S = 300  # a campaign of two suspensions, its report and a resume: three graphs on a loaded machine


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _fosusp(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "fosusp_bringup", *args]
    return subprocess.run(cmd, check=False, env=env, capture_output=True, text=True, timeout=240, cwd=ROOT)


def _campaign_file(
    tmp_path: Path,
    name: str,
    *,
    duration: float,
    speeds: list[float],
    suspension: str = "preset:passive",
    seed: int = 2,
    **extra: Any,
) -> Path:
    """A campaign of the passive strut (``suspension``; ``suspensions=`` for others) on Class C
    roads of ``duration`` s at ``speeds``, as a file."""
    spec = {
        "name": name,
        "reference": "passive",
        "suspensions": {"passive": suspension},
        "road": {"type": "iso8608", "class": "C", "duration": duration, "seed": seed},
        "band_limit": 15.0,
        "speeds": speeds,
        "bench": {"nodes": WIDE_WATCHDOGS},
        **extra,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_campaign_records_runs_keeps_going_and_resumes(ros_env: dict[str, str], tmp_path: Path) -> None:
    # A 150 ms drive delay, played though beyond the ISD's margins: the emulated ISD pumps energy
    # into the strut and the circuit model's passivity guard ends its run; the passive
    # strut has no network to emulate and completes. (A road beyond a limit never starts.)
    strut = tmp_path / "passive.yaml"  # a file, read from the campaign's folder, so that it can change
    strut.write_text((ROOT / "config" / "suspensions" / "passive.yaml").read_text())
    nodes = {"sim_rig": {"circuit_timeout": 2.0, "drive": {"delay": 0.15}}}
    both = {"passive": "passive.yaml", "isd": "preset:integer_isd"}
    small = {"duration": 4.0, "on_failure": "continue", "bench": {"nodes": nodes, "play_unsafe_emulation": True}}
    path = _campaign_file(tmp_path, "small", speeds=[20.0], suspensions=both, **small)
    out = tmp_path / "camp"
    proc = _fosusp(ros_env, "campaign", "run", str(path), "--sim", "--out", str(out), "--quiet")
    assert proc.returncode == 1, proc.stderr
    index = json.loads((out / "campaign.json").read_text())
    assert set(index["runs"]) == {"passive_v20_r0", "isd_v20_r0"}, proc.stderr
    ok, bad = index["runs"]["passive_v20_r0"], index["runs"]["isd_v20_r0"]
    assert ok["status"] == "completed" and ok["outcome"] == "finished" and ok["cause"] == "none", ok["reason"]
    assert bad["status"] == "failed" and bad["outcome"] == "fault" and bad["cause"] == "guard_trip"
    assert "passivity guard" in bad["reason"]
    # --quiet hides the bars, not why a run failed.
    failed_lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("run isd_v20_r0 failed: ")]
    assert len(failed_lines) == 1 and "passivity guard" in failed_lines[0], proc.stderr
    run = read_run(out / ok["bag"])
    assert run.manifest is not None and run.manifest.outcome == "completed" and run.manifest.cause == "none"
    assert run.manifest.speed == 20.0 and run.manifest.road_seed == 2
    assert run.manifest.bench_config_sha256 == ok["manifest"]["bench_config_sha256"]
    assert run.samples.seq.size == 4000
    # The campaign ends with its report: the completed run in the table, the failed one with why.
    last = proc.stdout.strip().splitlines()[-1]
    assert last == f"report: {out / 'report' / 'report.html'}", proc.stdout
    failed = {r["run_id"]: r for r in _rows(out / "report" / "tables" / "failed.csv")}
    assert set(failed) == {"isd_v20_r0"} and failed["isd_v20_r0"]["cause"] == "guard_trip"
    assert failed["isd_v20_r0"]["outcome"] == "fault" and "passivity guard" in failed["isd_v20_r0"]["reason"]
    for page in ("report.md", "report.html"):
        text = (out / "report" / page).read_text()
        assert "Runs not completed" in text and "isd_v20_r0" in text and "passivity guard" in text
    assert (out / "report" / "report.html").stat().st_size > 10_000
    first_finish = ok["finished_at"]
    mtime = (out / ok["bag"] / "metadata.yaml").stat().st_mtime_ns

    again = _fosusp(ros_env, "campaign", "run", str(path), "--sim", "--out", str(out), "--quiet")
    assert again.returncode == 2
    assert "--resume" in again.stderr and len(again.stderr.strip().splitlines()) == 1

    # The ISD taken out: its run is set aside, out of the report; nothing to play, so no graph.
    _campaign_file(tmp_path, "small", speeds=[20.0], suspensions={"passive": "passive.yaml"}, **small)
    fewer = _fosusp(ros_env, "campaign", "run", str(path), "--sim", "--resume", "--out", str(out), "--quiet")
    assert fewer.returncode == 0, fewer.stderr
    assert "fosusp campaign: resuming small: 1 of 1 runs completed, 0 to run" in fewer.stdout.splitlines()
    assert "1 recorded run (isd_v20_r0) is not in" in fewer.stderr and "left out of the report" in fewer.stderr
    aside = json.loads((out / "campaign.json").read_text())
    assert list(aside["runs"]) == ["passive_v20_r0"] and list(aside["not_planned"]) == ["isd_v20_r0"]
    assert "isd_v20_r0" not in (out / "report" / "report.md").read_text()

    # The ISD back: the run set aside comes back, failed, and is played again.
    _campaign_file(tmp_path, "small", speeds=[20.0], suspensions=both, **small)
    resumed = _fosusp(
        ros_env, "campaign", "run", str(path), "--sim", "--resume", "--out", str(out), "--quiet", "--no-report"
    )
    assert resumed.returncode == 1, resumed.stderr
    assert "fosusp campaign: resuming small: 1 of 2 runs completed, 1 to run" in resumed.stdout.splitlines()
    index2 = json.loads((out / "campaign.json").read_text())
    assert "not_planned" not in index2
    assert index2["runs"]["passive_v20_r0"]["finished_at"] == first_finish  # skipped
    assert (out / ok["bag"] / "metadata.yaml").stat().st_mtime_ns == mtime
    assert index2["runs"]["isd_v20_r0"]["finished_at"] >= bad["finished_at"]
    assert index2["runs"]["isd_v20_r0"]["status"] == "failed"
    assert "1/2 runs completed, 1 failed, 0 stopped" in resumed.stdout
    assert "report:" not in resumed.stdout
    _resume_refuses_a_changed_campaign(ros_env, tmp_path, path, out, {**small, "suspensions": both})


def _resume_refuses_a_changed_campaign(
    ros_env: dict[str, str], tmp_path: Path, path: Path, out: Path, small: dict[str, Any]
) -> None:
    """A completed run is not kept when the campaign now plans it otherwise: the road's seed, or
    the strut's file changed (with a speed or a repetition added). Exit 2, one line, nothing written."""
    before = (out / "campaign.json").read_bytes()
    bags = sorted((p.name, p.stat().st_mtime_ns) for p in (out / "bags").rglob("*"))
    _campaign_file(tmp_path, "small", speeds=[20.0, 30.0], seed=3, **small)
    seed = _fosusp(ros_env, "campaign", "run", str(path), "--sim", "--resume", "--out", str(out), "--quiet")
    assert seed.returncode == 2 and seed.stdout == "", seed.stderr
    assert seed.stderr.strip() == (
        f"fosusp campaign: {out / 'campaign.json'}: 1 completed run (passive_v20_r0) differs from what {path} "
        f"plans now: road.seed 2 recorded, 3 now; run the changed campaign into another --out, or restore {path}"
    )
    _campaign_file(tmp_path, "small", speeds=[20.0], repetitions=2, **small)
    strut = tmp_path / "passive.yaml"
    strut.write_text(strut.read_text().replace("k: 49000.0", "k: 52000.0"))
    k = _fosusp(ros_env, "campaign", "run", str(path), "--sim", "--resume", "--out", str(out), "--quiet")
    assert k.returncode == 2 and len(k.stderr.strip().splitlines()) == 1, k.stderr
    assert "1 completed run (passive_v20_r0) differs" in k.stderr and "suspension passive sha256:" in k.stderr
    assert k.stderr.strip().endswith(f"or restore {strut}")
    assert (out / "campaign.json").read_bytes() == before
    assert sorted((p.name, p.stat().st_mtime_ns) for p in (out / "bags").rglob("*")) == bags


def test_bad_campaign_is_one_line_exit_2(ros_env: dict[str, str], tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nsuspensions: {a: preset:passive}\nroad: {class: C, duration: 4.0}\nspeeds: [0.0]\n")
    proc = _fosusp(ros_env, "campaign", "run", str(path), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"fosusp campaign: {path}:4: speeds[0] = 0 is not allowed: must be > 0 m/s"
    assert not (tmp_path / "o").exists()


def test_ctrl_c_stops_the_run_smoothly_and_starts_no_other(ros_env: dict[str, str], tmp_path: Path) -> None:
    """The operator's Ctrl-C: the run in progress ramps to rest and is recorded as stopped (cause
    stop_request); the next run never starts; exit 130 with how to continue."""
    path = _campaign_file(tmp_path, "two", duration=6.0, speeds=[20.0, 30.0])
    out = tmp_path / "camp"
    cmd = [sys.executable, "-m", "fosusp_bringup", "campaign", "run", str(path), "--sim", "--out", str(out), "--quiet"]
    with subprocess.Popen(cmd, env=ros_env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        end = time.monotonic() + 120.0
        while not (out / "bags" / "passive_v20_r0").is_dir():  # the first run's recording has begun
            assert p.poll() is None and time.monotonic() < end, p.communicate()
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr
    assert "stopped by the operator during run passive_v20_r0: --resume continues it" in stderr
    index = json.loads((out / "campaign.json").read_text())
    assert list(index["runs"]) == ["passive_v20_r0"], stderr
    run = index["runs"]["passive_v20_r0"]
    assert run["status"] == "stopped" and run["outcome"] == "stopped" and run["cause"] == "stop_request"
    assert run["reason"] == "stopped on request: Ctrl-C by the operator"
    assert not (out / "bags" / "passive_v30_r0").exists()
    data = read_run(out / run["bag"])
    assert data.manifest is not None and data.manifest.outcome == "stopped" and data.manifest.cause == "stop_request"
    assert data.samples is not None and 0 < len(data.samples) < 6000  # it ended early, after it had begun
    assert "0/2 runs completed, 0 failed, 1 stopped" in stdout
    # No bars into a pipe: a plain line as the run starts and as it ends, and none for the run never started.
    lines = [ln for ln in stderr.splitlines() if ln.startswith("fosusp campaign: run ")]
    assert lines[0] == "fosusp campaign: run 1/2 passive_v20_r0: started (6 s of road)", stderr
    assert lines[1].startswith("fosusp campaign: run 1/2 passive_v20_r0: stopped (stop_request), "), stderr
    assert lines[1].endswith(" s wall") and len(lines) == 2, stderr


def _descendant(pid: int, needle: str) -> int | None:
    """The pid of a process below ``pid`` whose command line holds ``needle`` (from /proc)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    for child in parents:
        up = child
        while up in parents and up != pid:
            up = parents[up]
        if up == pid and child != pid:
            try:
                if needle in (Path("/proc") / str(child) / "cmdline").read_bytes().decode(errors="replace"):
                    return child
            except OSError:
                continue
    return None


def test_a_recorder_lost_mid_campaign_fails_that_run_stops_and_reports_the_others(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """The bench graph breaking under a run (here: its recorder killed) fails that run with why,
    starts no other, writes the report of the completed ones and says how to go on."""
    path = _campaign_file(tmp_path, "broken", duration=6.0, speeds=[20.0, 30.0, 10.0], on_failure="continue")
    out = tmp_path / "camp"
    cmd = [sys.executable, "-m", "fosusp_bringup", "campaign", "run", str(path), "--sim", "--out", str(out), "--quiet"]
    with subprocess.Popen(cmd, env=ros_env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        end = time.monotonic() + 150.0
        while not (out / "bags" / "passive_v30_r0").is_dir():  # the first run is closed, the second recording
            assert p.poll() is None and time.monotonic() < end, p.communicate()
            time.sleep(0.05)
        recorder = _descendant(p.pid, "recorder_node")
        assert recorder is not None
        os.kill(recorder, signal.SIGKILL)
        t_kill = time.monotonic()
        stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 1, stderr
    assert time.monotonic() - t_kill < 60.0  # not a service timeout per remaining run
    index = json.loads((out / "campaign.json").read_text())
    assert list(index["runs"]) == ["passive_v20_r0", "passive_v30_r0"], stderr  # the third never started
    lost = index["runs"]["passive_v30_r0"]
    assert lost["status"] == "failed" and lost["outcome"] == "graph error"
    assert lost["reason"].startswith("graph error: the recorder exited with code -9"), lost["reason"]
    assert lost["failure"] == lost["attempts"][-1]["failure"] == "recorder"  # the kind (GraphFailure.RECORDER)
    assert index["runs"]["passive_v20_r0"]["status"] == "completed"
    assert "1/3 runs completed, 1 failed" in stdout
    assert "--resume runs the failed and the remaining runs" in stderr
    md = (out / "report" / "report.md").read_text()
    assert "passive_v30_r0" in md and "graph error" in md
