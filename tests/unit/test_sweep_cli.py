"""``fosusp sweep|optimize|tolerance``: in this process through the CLI's ``main``, and as real
subprocesses (``python -m fosusp_bringup``) where a child matters: Ctrl-C and the Dask cluster.

Bad study files: exit 2, one line on stderr, nothing written. Ctrl-C (SIGINT) mid-study:
exit 130 with the finished chunks saved; the same command then computes only the rest.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py

ROOT = Path(__file__).resolve().parents[2]


def _env() -> dict[str, str]:
    return {**os.environ, "FOSUSP_ROOT": str(ROOT)}


def _cmd(*args: str | Path) -> list[str]:
    return [sys.executable, "-m", "fosusp_bringup", *(str(a) for a in args)]


def _run(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return run_fosusp(*args)


def _run_child(*args: str | Path, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        _cmd(*args), check=False, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=timeout
    )


def _read(path: Path) -> dict[str, np.ndarray]:
    import pyarrow.parquet as pq

    t = pq.read_table(path)
    return {n: t.column(n).to_numpy(zero_copy_only=False) for n in t.column_names}


@contextlib.contextmanager
def _umask(mask: int) -> Iterator[None]:
    old = os.umask(mask)  # the commands and their pool's children see it
    try:
        yield
    finally:
        os.umask(old)


def _assert_modes(folder: Path, names: list[str], mode: int, *, inputs: tuple[str, ...] = ()) -> None:
    """``folder`` holds ``names`` and ``inputs`` only (no temporary file left); ``names`` have ``mode``."""
    modes = {p.name: p.stat().st_mode & 0o777 for p in folder.iterdir() if p.name not in inputs}
    assert sorted(modes) == sorted(names) and all((folder / i).exists() for i in inputs)
    assert modes == dict.fromkeys(names, mode), {k: oct(v) for k, v in modes.items()}


_OPT = "name: opt\nbase: fo_isd\nparameters:\n  k: {lo: 12000.0, hi: 80000.0}\n  c: {lo: 100.0, hi: 3000.0}\n"
_TOL = (
    "name: tol\nbase: fo_isd\nsamples: 64\nseed: 1\nparameters:\n"
    "  network.R1: {random: uniform, tol: 0.05}\n  network.R3: {random: uniform, tol: 0.05}\n"
)

_GOOD = """\
name: tiny
base: fo_isd
road: {class: C, speed: 20.0}
parameters:
  inerter.b: {lo: 0.0, hi: 40.0, num: 5}
objectives: [rms_exact]
"""


@pytest.mark.parametrize(
    ("body", "words"),
    [
        (_GOOD.replace("inerter.b:", "network.R7:"), [":5: unknown key 'network.R7'", "network.R1", "inerter.b"]),
        (_GOOD.replace("parameters:", "paramters:"), [":4: unknown key 'paramters' in study", "parameters"]),
        (_GOOD.replace("num: 5", "nmu: 5"), [":5: unknown key 'nmu' in parameters.inerter.b", "num"]),
        (
            _GOOD.replace("base: fo_isd", "base: ../nope.yaml"),
            [":2: base = '../nope.yaml' is not allowed", "a relative path is from the study's folder"],
        ),
        (_GOOD.replace("lo: 0.0, hi: 40.0", "lo: 40.0, hi: 40.0"), ["parameters.inerter.b", "range is empty"]),
        (
            _GOOD.replace(
                "inerter.b: {lo: 0.0, hi: 40.0, num: 5}", "network.R1: {lo: 0.0, hi: 10.0, num: 5, scale: log}"
            ),
            ["parameters.network.R1.lo", "> 0 for a log scale"],
        ),
        (_GOOD.replace("[rms_exact]", "[rms_exact, rms_fast]"), ["unknown key 'rms_fast'", "rms_exact"]),
        (_GOOD + "parameters: {}\n", [":7: duplicate key 'parameters' (first on line 4)"]),
        (
            _GOOD.replace("num: 5", "num: 010"),
            [":5: parameters.inerter.b.num = 010 is 8 in YAML 1.1 but 10 in YAML 1.2"],
        ),
        (
            _GOOD.replace("parameters:\n  inerter.b: {lo: 0.0, hi: 40.0, num: 5}", "parameters: {}"),
            [":4: parameters = {} is not allowed", "varies nothing", "`fosusp simulate`"],
        ),
    ],
    ids=[
        "unknown-parameter",
        "unknown-key",
        "unknown-option",
        "missing-base",
        "empty-range",
        "log-bound",
        "unknown-objective",
        "duplicate-key",
        "octal",
        "nothing-varies",
    ],
)
def test_bad_study_is_one_line_exit_2_and_writes_nothing(tmp_path: Path, body: str, words: list[str]) -> None:
    study = tmp_path / "study.yaml"
    study.write_text(body)
    r = _run("sweep", study, "--executor", "inprocess")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"fosusp sweep: {study}:")
    for w in words:
        assert w in lines[0], lines[0]
    assert r.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.yaml"]


def test_sweep_writes_table_and_figures_then_reuses_them(tmp_path: Path) -> None:
    study = tmp_path / "tiny.yaml"
    study.write_text(_GOOD)
    out = tmp_path / "out"
    with _umask(0o022):
        r = _run("sweep", study, "--executor", "inprocess", "--out", out, "--format", "csv", "--plot")
    assert r.returncode == 0, r.stderr
    _assert_modes(out, ["tiny.results.csv", "tiny.rms_exact.png"], 0o644)
    assert r.stdout.startswith("tiny on an ISO 8608 Class C road at 20 m/s: 5 points (5 computed, 0 from the results")
    table = out / "tiny.results.csv"
    assert table.exists() and (out / "tiny.rms_exact.png").stat().st_size > 10_000
    header = table.read_text().splitlines()[0].split(",")
    assert header[:3] == ["point", "point_key", "inerter.b"] and "tyre_load_rms" in header
    again = _run("sweep", study, "--executor", "inprocess", "--out", out, "--format", "csv")
    assert "(0 computed, 5 from the results file)" in again.stdout, again.stdout


def test_sweep_on_a_dask_local_cluster(tmp_path: Path) -> None:
    study = tmp_path / "tiny.yaml"
    study.write_text(_GOOD)
    r = _run_child("sweep", study, "--dask-local", "1", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "dask (1 worker, LocalCluster tcp://127.0.0.1:" in r.stdout
    assert len(_read(tmp_path / "tiny.results.parquet")["point_key"]) == 5


def test_sigint_keeps_finished_chunks_and_a_rerun_computes_only_the_rest(tmp_path: Path) -> None:
    # peaks on a 40,000-point frequency grid: ~12 ms a point on an idle machine, so the 640
    # points take ~4 s on two workers, time enough to interrupt after the first save (1 s
    # into the run) even when the machine is idle and fast.
    study = tmp_path / "slow.yaml"
    study.write_text(
        "name: slow\nbase: fo_isd\nparameters:\n"
        "  k: {lo: 20000.0, hi: 70000.0, num: 16}\n  c: {lo: 500.0, hi: 2500.0, num: 40}\n"
        "objectives: [{name: peaks, points: 40000}]\n"
    )
    table = tmp_path / "slow.results.parquet"
    args = ("sweep", study, "--executor", "process", "--workers", "2", "--chunk-size", "4", "--no-progress")
    # A shell starts a background job with SIGINT ignored and Python keeps an ignored SIGINT, so
    # a suite run with `&` would see no interrupt at all: the child gets the default disposition.
    proc = subprocess.Popen(
        _cmd(*args), cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # noqa: PLW1509 (one signal call)
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while not table.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the study ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and "run the same command again" in lines[0], stderr
    first = _read(table)
    saved = len(first["point_key"])
    assert 0 < saved < 640
    assert f"{saved} of 640 points saved" in lines[0]

    r = _run(*args)
    assert r.returncode == 0, r.stderr
    m = re.search(r"640 points \((\d+) computed, (\d+) from the results file\)", r.stdout)
    assert m is not None, r.stdout
    assert (int(m.group(1)), int(m.group(2))) == (640 - saved, saved)
    final = _read(table)
    keys = list(final["point_key"])
    assert len(keys) == 640 and len(set(keys)) == 640
    pos = {k: i for i, k in enumerate(keys)}
    rows = np.array([pos[k] for k in first["point_key"]])
    for col in ("body_acc_lf_gain", "tyre_load_hf_hz"):
        assert np.array_equal(final[col][rows], first[col])


def test_optimize_and_tolerance_commands(tmp_path: Path) -> None:
    opt = tmp_path / "opt.yaml"
    opt.write_text(_OPT)
    with _umask(0o022):
        r = _run("optimize", opt, "--executor", "inprocess", "--divisions", "1", "--popsize", "3", "--maxiter", "2")
    assert r.returncode == 0, r.stderr
    assert "Pareto points" in r.stdout and "base design (FO-ISD)" in r.stdout
    # No road: in the file: the summary line and every output say which road the points ran on.
    default = "ISO 8608 Class C road at 20 m/s (the default class and speed: the study gives no road:)"
    assert r.stdout.startswith(f"opt on an {default}: "), r.stdout
    road = {"class": "C", "speed_m_s": 20.0, "defaults": ["class", "speed"]}
    assert json.loads((tmp_path / "opt.pareto.json").read_text())["road"] == road
    import pyarrow.parquet as pq

    meta = pq.read_schema(tmp_path / "opt.front.parquet").metadata
    assert json.loads(meta[b"fosusp.road"]) == road
    # the point it names carries the parameters' units, as the JSON does
    assert re.search(r"\(?k = [0-9.e+]+ N/m, c = [0-9.e+]+ N s/m\b", r.stdout), r.stdout
    summary = json.loads((tmp_path / "opt.pareto.json").read_text())
    assert summary["baseline"]["k"] == 53100.0 and summary["front_points"] > 0
    assert (tmp_path / "opt.front.parquet").exists() and (tmp_path / "opt.pareto.png").exists()

    tol = tmp_path / "tol.yaml"
    tol.write_text(_TOL)
    with _umask(0o022):
        r = _run("tolerance", tol, "--executor", "inprocess")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "tol.tolerance.json").read_text())
    assert summary["indices"]["tyre_load_rms"]["dominant"] == "network.R1"
    assert r.stdout.startswith(f"tol on an {default}: 64 draws") and summary["road"] == road, r.stdout
    assert json.loads(pq.read_schema(tmp_path / "tol.results.parquet").metadata[b"fosusp.road"]) == road
    # Each index's variance line adds up to 100 %: the components' shares and the rest beyond the fit.
    lines = [ln for ln in r.stdout.splitlines() if "; variance: " in ln]
    assert len(lines) == 3, r.stdout
    for ln in lines:
        shares = re.findall(r"(?:network\.R\d|beyond the linear fit) (\d+\.\d) %", ln.split("; variance: ")[1])
        assert len(shares) == 3 and sum(map(float, shares)) == pytest.approx(100.0, abs=0.15), ln
    for index in summary["indices"].values():
        assert sum(index["variance_share"].values()) == pytest.approx(index["linear_r2"])
    assert (tmp_path / "tol.tolerance.png").exists() and (tmp_path / "tol.results.parquet").exists()
    outputs = ["opt.front.parquet", "opt.evaluated.parquet", "opt.pareto.json", "opt.pareto.png"]
    outputs += ["tol.results.parquet", "tol.tolerance.json", "tol.tolerance.png"]
    _assert_modes(tmp_path, outputs, 0o644, inputs=("opt.yaml", "tol.yaml"))
    bad = _run("tolerance", opt, "--executor", "inprocess")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "random" in bad.stderr


def test_tolerance_samples_on_the_command_line_complete_a_file_without_them(tmp_path: Path) -> None:
    """``--samples N`` is what the study is checked with: a file with random parameters and no
    ``samples`` key runs N draws, and a file's own count is replaced by N."""
    bare = tmp_path / "bare.yaml"
    bare.write_text("\n".join(ln for ln in _TOL.splitlines() if not ln.startswith("samples:")) + "\n")
    refused = _run("tolerance", bare, "--executor", "inprocess")
    assert refused.returncode == 2 and "samples = null is not allowed" in refused.stderr
    r = _run("tolerance", bare, "--executor", "inprocess", "--samples", "12", "--format", "csv")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "bare.tolerance.json").read_text())["samples"] == 12
    assert len((tmp_path / "bare.results.csv").read_text().strip().splitlines()) == 1 + 12
    full = tmp_path / "full.yaml"
    full.write_text(_TOL)  # samples: 64
    r = _run("tolerance", full, "--executor", "inprocess", "--samples", "5", "--format", "csv")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "full.tolerance.json").read_text())["samples"] == 5


def test_too_few_tolerance_samples_are_refused_before_any_draw_is_computed(tmp_path: Path) -> None:
    """Two random parameters need four draws for the sensitivities; fewer is refused at once,
    blamed on ``--samples`` or on the file's line, and nothing is written."""
    study = tmp_path / "tol.yaml"
    study.write_text(_TOL)
    flag = _run("tolerance", study, "--executor", "inprocess", "--samples", "3", "--format", "csv")
    assert flag.returncode == 2
    assert flag.stderr.strip() == "fosusp tolerance: --samples 3 is not allowed: must be >= 4 for 2 random parameters"
    short = tmp_path / "short.yaml"
    short.write_text(_TOL.replace("samples: 64", "samples: 2"))
    file = _run("tolerance", short, "--executor", "inprocess", "--format", "csv")
    assert file.returncode == 2
    assert f"{short}:3: samples = 2 is not allowed: must be >= 4 for 2 random parameters" in file.stderr
    assert "RuntimeWarning" not in flag.stderr + file.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.yaml", "tol.yaml"]


# ---------------------------------------------------------------------------- output files
def test_every_output_file_has_the_umask_mode_and_no_temporary_file_is_left(tmp_path: Path) -> None:
    """sweep (table and figures), optimize (front, evaluated points, JSON, figure) and tolerance
    (table, JSON, figure) under umask 002: every file is 0o664, as a plain ``open()`` makes it
    (umask 022, 0o644, is checked by the tests above)."""
    studies = tmp_path / "studies"
    studies.mkdir()
    (studies / "tiny.yaml").write_text(_GOOD)
    (studies / "opt.yaml").write_text(_OPT)
    (studies / "tol.yaml").write_text(_TOL.replace("samples: 64", "samples: 16"))
    out = tmp_path / "out"
    common = ("--executor", "inprocess", "--no-progress", "--out", out, "--format", "csv")
    with _umask(0o002):
        runs = [
            _run("sweep", studies / "tiny.yaml", *common, "--plot"),
            _run("optimize", studies / "opt.yaml", *common, "--divisions", "1", "--popsize", "3", "--maxiter", "2"),
            _run("tolerance", studies / "tol.yaml", *common),
        ]
    for r in runs:
        assert r.returncode == 0, r.stderr
    expected = [
        "tiny.results.csv", "tiny.rms_exact.png",
        "opt.front.csv", "opt.evaluated.csv", "opt.pareto.json", "opt.pareto.png",
        "tol.results.csv", "tol.tolerance.json", "tol.tolerance.png",
    ]  # fmt: skip
    _assert_modes(out, expected, 0o664)


def test_a_failing_write_of_a_table_json_or_figure_leaves_no_temporary_file(tmp_path: Path) -> None:
    from fosusp_bringup import study_plots, sweep_cmd
    from fosusp_core.result_stores import ResultTable, store_for
    from matplotlib.figure import Figure

    table = ResultTable({"point": np.arange(3), "k": np.array([1.0, 2.0, 3.0])})
    for name in ("a.results.parquet", "a.results.csv", "a.pareto.json", "a.pareto.png"):
        (tmp_path / name).mkdir()  # a folder where the file should go: the rename fails
    with pytest.raises(IsADirectoryError):
        store_for(tmp_path / "a.results.parquet").save(table)
    with pytest.raises(IsADirectoryError):
        store_for(tmp_path / "a.results.csv").save(table)
    with pytest.raises(IsADirectoryError):
        sweep_cmd._atomic_text(tmp_path / "a.pareto.json", "{}\n")
    fig = Figure()
    fig.subplots().plot([0, 1], [1, 0])
    with pytest.raises(IsADirectoryError):
        study_plots.save_figure(fig, tmp_path / "a.pareto.png")
    with pytest.raises(ValueError, match="Format 'xyz' is not supported"):
        study_plots.save_figure(fig, tmp_path / "a.pareto.xyz")  # the writer itself fails half way
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["a.pareto.json", "a.pareto.png", "a.results.csv", "a.results.parquet"]
    assert all(not any(p.iterdir()) for p in tmp_path.iterdir())


def test_dask_options_are_refused_by_their_own_names(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from fosusp_bringup.cli import main

    studies = ROOT / "config" / "studies"
    for cmd, name in (("sweep", "ca_order"), ("optimize", "pareto_k_c_b"), ("tolerance", "tolerance_1pct")):
        rc = main([cmd, str(studies / f"{name}.yaml"), "--dask-local", "0", "--out", str(tmp_path)])
        err = capsys.readouterr().err
        assert rc == 2 and err == f"fosusp {cmd}: --dask-local = 0 is not allowed: must be an integer >= 1\n", err
    both = ["--dask-local", "2", "--scheduler", "tcp://127.0.0.1:1"]
    rc = main(["sweep", str(studies / "ca_order.yaml"), *both, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "--scheduler and --dask-local exclude each other" in err and "dask_local" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_normal_tolerance_whose_draws_can_cross_zero_is_refused_at_its_line(tmp_path: Path) -> None:
    """tol 0.99 of a normal is a 3-sigma of 99 %: R1 below 0 ohm is a likely draw. Refused when the
    study is read, at the tol's line, not mid-way with a drawn value nobody wrote."""
    study = tmp_path / "wide.yaml"
    study.write_text(
        _TOL.replace("network.R1: {random: uniform, tol: 0.05}", "network.R1: {random: normal, tol: 0.99}")
    )
    r = _run("tolerance", study, "--executor", "inprocess", "--format", "csv")
    assert r.returncode == 2
    line = r.stderr.strip()
    assert line.startswith(f"fosusp tolerance: {study}:6: parameters.network.R1.tol = 0.99 is not allowed: "), line
    assert "5-sigma range -" in line and "R1 resistance must be a finite number > 0 ohm" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["wide.yaml"]
    study.write_text(_TOL.replace("network.R1: {random: uniform, tol: 0.05}", "network.R1: {random: normal, tol: 0.5}"))
    assert _run("tolerance", study, "--executor", "inprocess", "--format", "csv").returncode == 0


def test_a_tolerance_of_1_is_refused_at_its_line_though_the_seed_is_1_too(tmp_path: Path) -> None:
    study = tmp_path / "pct.yaml"
    study.write_text(_TOL.replace("network.R1: {random: uniform, tol: 0.05}", "network.R1: {random: uniform, tol: 1}"))
    r = _run("tolerance", study, "--executor", "inprocess", "--format", "csv")
    assert r.returncode == 2
    assert r.stderr.startswith(f"fosusp tolerance: {study}:6: parameters.network.R1.tol = 1.0 is not allowed"), r.stderr


def test_a_large_study_says_at_its_start_how_many_points_and_how_to_stop(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from fosusp_bringup import sweep_cmd
    from fosusp_bringup.cli import main

    study = tmp_path / "tiny.yaml"
    study.write_text(_GOOD)
    assert main(["sweep", str(study), "--executor", "inprocess", "--no-progress"]) == 0
    assert "Ctrl-C" not in capsys.readouterr().err  # 5 points: nothing to say
    (tmp_path / "tiny.results.parquet").unlink()
    monkeypatch.setattr(sweep_cmd, "LARGE_STUDY", 5)
    assert main(["sweep", str(study), "--executor", "inprocess", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert f"fosusp sweep: tiny: 5 points on in-process into {tmp_path / 'tiny.results.parquet'}; Ctrl-C" in err


def test_tolerance_sobol_prints_every_index_with_its_interval_and_warns_when_unsettled(tmp_path: Path) -> None:
    tol = tmp_path / "tol.yaml"
    tol.write_text(_TOL)
    r = _run("tolerance", tol, "--executor", "inprocess", "--samples", "8", "--sobol", "16", "--format", "csv")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "tol.tolerance.json").read_text())
    rows = [ln.strip() for ln in r.stdout.splitlines() if ln.startswith("      network.")]
    assert len(rows) == sum(len(index["sobol"]) for index in summary["indices"].values()) > 0
    for column, index in summary["indices"].items():
        for name, v in index["sobol"].items():
            (s1_lo, s1_hi), (st_lo, st_hi) = v["S1_ci95"], v["ST_ci95"]
            assert s1_lo <= v["S1"] <= s1_hi and st_lo <= v["ST"] <= st_hi, (column, name)
            cells = f"{v['S1']:6.3f} [{s1_lo:6.3f}, {s1_hi:6.3f}]  {v['ST']:6.3f} [{st_lo:6.3f}, {st_hi:6.3f}]"
            assert any(ln.split()[0] == name and ln.endswith(cells) for ln in rows), (name, r.stdout)
    unsettled = [c for c, index in summary["indices"].items() if index["sobol_unsettled"]]
    warnings = [ln for ln in r.stdout.splitlines() if ln.startswith("warning: Sobol indices")]
    assert unsettled and len(warnings) == 1 and "--sobol 16" in warnings[0], r.stdout  # N = 16 is too few
    assert all(c in warnings[0] for c in unsettled) and re.search(r"e\.g\. --sobol (\d+)", warnings[0])


def test_tolerance_histogram_tick_labels_do_not_run_together(monkeypatch: pytest.MonkeyPatch) -> None:
    """A +-1 % spread needs 5-6 digits a tick: the labels stay apart (they ran together as 1.217751.22001)."""
    from fosusp_bringup import study_plots
    from fosusp_core.executors import InProcessExecutor
    from fosusp_core.study_parse import study_from_dict
    from fosusp_core.tolerance import tolerance

    params: dict[str, Any] = {f"network.R{i}": {"random": "uniform", "tol": 0.01} for i in (1, 2, 3)}
    params |= {f"network.{n}": {"random": "normal", "tol": 0.05} for n in ("Ca", "Lb")}
    params |= {f"network.{n}": {"random": "normal", "tol": 0.02} for n in ("a", "b")}
    study = study_from_dict(  # config/studies/tolerance_1pct.yaml at the draws of the trial that saw it
        {
            "name": "tol",
            "base": "fo_isd",
            "road": {"class": "C", "speed": 20.0},
            "samples": 200,
            "seed": 1,
            "parameters": params,
            "objectives": ["rms_exact"],
        },
        purpose="tolerance",
    )
    res = tolerance(study, executor=InProcessExecutor())
    figures: list[Any] = []
    monkeypatch.setattr(study_plots, "save_figure", lambda fig, path: figures.append(fig) or path)
    study_plots.plot_tolerance(study, res, Path("unused.png"))
    (fig,) = figures
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes[: len(res.columns)]:  # the histograms' row
        lo, hi = ax.get_xlim()
        labels = [t for t in ax.get_xticklabels() if t.get_text() and lo <= t.get_position()[0] <= hi]
        boxes = sorted((t.get_window_extent(renderer) for t in labels), key=lambda b: b.x0)
        assert len(boxes) >= 2, ax.get_xlabel()
        gaps = [b.x0 - a.x1 for a, b in itertools.pairwise(boxes)]
        assert min(gaps) > 0, (ax.get_xlabel(), [t.get_text() for t in labels])


@pytest.mark.parametrize(
    ("command", "files"),
    [
        ("sweep", ["STEM.results.parquet|csv", "STEM.OBJECTIVE.png"]),
        ("optimize", ["STEM.front.parquet|csv", "STEM.evaluated.parquet|csv", "STEM.pareto.json", "STEM.pareto.png"]),
        ("tolerance", ["STEM.results.parquet|csv", "STEM.tolerance.json", "STEM.tolerance.png"]),
    ],
)
def test_help_lists_the_outputs_their_columns_and_units_and_examples_that_parse(command: str, files: list[str]) -> None:
    from fosusp_bringup.cli import build_parser

    r = _run(command, "--help")
    assert r.returncode == 0, r.stderr
    for text in (*files, "INDEX_rms [m/s^2, m, N]", "INDEX_lf_at_edge", "(m/s^2)/m", "exits 2", "examples:"):
        assert text in r.stdout, text
    examples = [ln.split()[1:] for ln in r.stdout.split("examples:")[1].splitlines() if ln.strip()]
    assert len(examples) >= 2
    for argv in examples:  # every example is a command line this parser takes, of a shipped study
        args = build_parser().parse_args(argv)
        assert args.command == command and (ROOT / args.study).is_file(), argv
