"""``fosusp up --sim`` as the user runs it: a real launcher process, its node processes, Ctrl-C."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_bringup.node_logs import latest
from fosusp_bringup.up_cmd import IDLE
from fosusp_core.records import read_run, run_summaries, sha256_file

ROOT = Path(__file__).resolve().parents[2]
_LIMIT_S = 120


def _env(ros_env: dict[str, str]) -> dict[str, str]:
    return {**ros_env, "FOSUSP_ROOT": str(ROOT)}


def _config(tmp_path: Path) -> Path:
    """The shipped bench configuration with a long liveliness lease (a loaded CI machine must not
    make a live circuit model look dead; detection is the fault tests' business)."""
    data = yaml.safe_load((ROOT / "config" / "bench_sim.yaml").read_text(encoding="utf-8"))
    data["liveliness_lease"] = 0.5
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _spec(tmp_path: Path, duration: float) -> Path:
    path = tmp_path / "run.yaml"
    path.write_text(
        f"road: {{type: iso8608, class: C, speed: 20.0, duration: {duration}, seed: 4}}\nband_limit: 25.0\n",
        encoding="utf-8",
    )
    return path


def _up(*args: str | Path, env: dict[str, str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "fosusp_bringup", "up", *map(str, args)],
        cwd=ROOT,
        env={**env, "PYTHONFAULTHANDLER": "1"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finish(proc: subprocess.Popen[str], pids: dict[str, int], timeout: float) -> tuple[str, str]:
    """``proc.communicate`` within ``timeout``; past it, the launcher's threads and nothing left behind.

    A launcher that has not exited gets SIGABRT: its fault handler (PYTHONFAULTHANDLER, set by
    ``_up``) prints where every thread is, and that is the failure's message. Its nodes are killed.
    """
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        _, err = proc.communicate(timeout=30)
        for pid in pids.values():
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        raise AssertionError(f"fosusp up did not exit within {timeout:g} s; its threads:\n{err[-6000:]}") from None


def _pids(stderr: str) -> dict[str, int]:
    line = next(ln for ln in stderr.splitlines() if "graph up in" in ln)
    return {name: int(pid) for name, pid in re.findall(r"(\w+) (\d+)", line.split("pids:")[1])}


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"


def _wait_for_line(proc: subprocess.Popen[str], needle: str, timeout: float = 60.0) -> list[str]:
    assert proc.stderr is not None
    lines: list[str] = []
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if needle in line:
            return lines
    raise AssertionError(f"no {needle!r} in {''.join(lines)}")


def test_up_without_sim_is_refused(ros_env: dict[str, str]) -> None:
    r = subprocess.run(
        [sys.executable, "-m", "fosusp_bringup", "up"],
        cwd=ROOT,
        env=_env(ros_env),
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 2
    assert "--sim" in r.stderr and r.stdout == ""


def test_a_bad_config_is_one_line_and_exit_2(ros_env: dict[str, str], tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("mode: lockstep\nrate: 1000.0\n", encoding="utf-8")
    r = subprocess.run(
        [sys.executable, "-m", "fosusp_bringup", "up", "--sim", "--config", str(bad)],
        check=False,
        cwd=ROOT,
        env=_env(ros_env),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "'rate'" in lines[0], r.stderr


def test_up_runs_a_spec_reports_it_and_leaves_nothing_behind(ros_env: dict[str, str], tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    car = tmp_path / "strut.yaml"  # another strut than the config's, given on the command line
    car.write_text((ROOT / "config" / "suspensions" / "passive.yaml").read_text(encoding="utf-8"), encoding="utf-8")
    p = _up("--sim", "--config", _config(tmp_path), "--suspension", car, "--run", _spec(tmp_path, 3.0),
            "--run-id", "cli", "--run-dir", runs, env=_env(ros_env))  # fmt: skip
    out, err = p.communicate(timeout=90)
    assert p.returncode == 0, err
    assert "run cli: finished in " in out  # no "(finished)" repeated as its reason
    (logs,) = re.findall(r"^fosusp up: node logs in (.+)$", err, flags=re.M)
    assert Path(logs).parent == runs / ".logs" and latest(runs / ".logs") == Path(logs)  # this bring-up's folder
    assert sorted(p.name for p in Path(logs).iterdir()) == sorted(
        f"{n}.log" for n in ("sim_rig", "daq", "circuit_model", "actuator", "recorder")
    )
    assert f"fosusp up: suspension on the rig: {car}\n" in err  # said before the run, as the operator checks it
    assert "sequence gaps: 0 (" in out
    bag = runs / "bags" / "cli"
    # The RMS leaves the ramps out, as report, validate and replay do: the same numbers for the bag.
    (rms_line,) = [ln.strip() for ln in out.splitlines() if ln.strip().startswith("RMS ")]
    idx = read_run(bag).indices(discard_start=1.0, discard_end=1.0)
    assert rms_line.startswith("RMS without the ramps (1 s in, 1 s out): body_acc "), rms_line
    assert f"body_acc {idx['body_acc']:.5g} m/s^2" in rms_line, (rms_line, idx)
    assert f"record: {bag}" in out
    status = [ln for ln in err.splitlines() if ln.startswith("lockstep | sim_rig")]
    assert status and "gaps 0" in status[-1], err
    # Each status line says where the run is: bench time and samples, units in the text.
    shown = [re.search(r" \| (\d+\.\d) s of 3\.0 s, (\d+/3000 samples|samples not reported yet)$", ln) for ln in status]
    assert all(shown), status
    times = [float(m.group(1)) for m in shown if m]
    assert times == sorted(times) and any(m.group(2).endswith("/3000 samples") for m in shown if m), status
    assert err.strip().splitlines()[-1] == "fosusp up: all nodes stopped, no shared memory left"
    assert all(_gone(pid) for pid in _pids(err).values())
    # The run's one record is its bag: every node's summary is in it, and no node wrote a file.
    data = read_run(bag)
    summary = run_summaries(data)["sim_rig"]
    assert summary["samples"] == 3000 and summary["outcome"] == "finished"
    daq = run_summaries(data)["daq"]  # numbered from 0 in the run: the record holds its first sample
    assert (daq["numbers_per_run"], daq["first_sample"], daq["samples"]) == (True, 0, 3000)
    # The bag says what was played, on which bench: the spec's speed and seed, the config's hash.
    manifest = data.manifest
    assert manifest is not None and manifest.speed == 20.0 and manifest.road_seed == 4
    assert manifest.bench_config_sha256 == sha256_file(_config(tmp_path))
    # The strut of --suspension, its file's text kept in the bag (the file may move or change later).
    kept = {"spec": str(car), "yaml": car.read_text(encoding="utf-8"), "sha256": sha256_file(car)}
    assert manifest.suspension == kept
    assert not [f for f in runs.rglob("*") if f.is_file() and bag not in f.parents and ".logs" not in f.parts]
    # The project's own readers take it as it is.
    read: dict[str, str] = {}
    report = tmp_path / "report"
    for name, cmd in (
        ("validate", ["validate", str(bag), "--json"]),
        ("info", ["bag", "info", str(bag)]),
        ("report", ["report", str(bag), "--out", str(report)]),
    ):
        r = run_fosusp(*cmd, env=_env(ros_env))
        assert r.returncode == 0, (cmd, r.stderr)
        read[name] = r.stdout
    assert json.loads(read["validate"])["samples"] > 0
    assert "/rig/run/summary" in read["info"] and "/rig/daq/samples" in read["info"]
    assert read["report"].splitlines()[-1] == f"report: {report / 'report.html'}"
    results = json.loads((report / "results.json").read_text())
    assert "cli" in json.dumps(results) and (report / "report.html").stat().st_size > 10_000


def test_ctrl_c_shuts_the_graph_down_cleanly(ros_env: dict[str, str], tmp_path: Path) -> None:
    p = _up("--sim", "--config", _config(tmp_path), "--run-dir", tmp_path / "runs", env=_env(ros_env))
    lines = _wait_for_line(p, "graph up in")
    pids = _pids("".join(lines))
    assert set(pids) == {"sim_rig", "daq", "circuit_model", "actuator"}
    assert not any(_gone(pid) for pid in pids.values())
    status = _wait_for_line(p, "lockstep | sim_rig")[-1]  # the status line runs
    assert status.rstrip().endswith(f" | {IDLE}"), status  # its 0 Hz is no fault: no run is in progress
    p.send_signal(signal.SIGINT)
    _, err = _finish(p, pids, 60.0)
    assert p.returncode == 0, err
    assert "stopping (interrupted)" in err
    assert err.strip().splitlines()[-1] == "fosusp up: all nodes stopped, no shared memory left"
    assert all(_gone(pid) for pid in pids.values())


def test_ctrl_c_during_a_run_brings_it_to_rest_first(ros_env: dict[str, str], tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    p = _up("--sim", "--config", _config(tmp_path), "--run", _spec(tmp_path, 20.0), "--run-id", "cut",
            "--run-dir", runs, env=_env(ros_env))  # fmt: skip
    lines = _wait_for_line(p, "graph up in")
    pids = _pids("".join(lines))
    running = _wait_for_line(p, "run cut running")[-1]  # the run is under way: the status line reports it
    assert "idle" not in running, running
    p.send_signal(signal.SIGINT)
    out, err = _finish(p, pids, 60.0)
    assert p.returncode == 130, err
    assert all(_gone(pid) for pid in pids.values())
    assert "run cut: estop [estop] (e-stop: interrupted at the terminal) in " in out, out  # the cause, as a code
    # No ramp-out was played: the summary says where the run was cut, and no whole-run RMS.
    assert "the run was cut at " in out and " s of its planned 20 s" in out, out
    assert "RMS without the ramps" not in out, out
    actuator = run_summaries(read_run(runs / "bags" / "cut"))["actuator"]
    assert actuator["outcome"] == "estop"
    assert actuator["reason"] == "e-stop: interrupted at the terminal"
    assert 0 < actuator["commands"] < actuator["planned_samples"]  # it stopped early, smoothly
    assert "interrupted: e-stop, at rest within" in err
