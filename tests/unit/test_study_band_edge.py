"""A band whose gain still rises at its edge has no peak, in every output of sweep, optimize and tolerance.

The base is the passive strut with c = 5000 N s/m: the body mode is damped away and the body
acceleration's gain rises all the way to 4 Hz (tests/unit/test_peak_edge.py holds the physics).
A study point there has ``body_acc_lf_at_edge`` true and ``body_acc_lf_hz`` NaN: in the results
table (Parquet and CSV, typed), the JSON summaries (null, never NaN), the figures (the point
marked) and the printed summary.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fosusp_bringup import study_plots
from fosusp_bringup.cli import main
from fosusp_bringup.evaluate import peak_cell
from fosusp_bringup.report import fmt
from fosusp_core.design import OptimizeOptions, optimize_options
from fosusp_core.errors import ParameterError
from fosusp_core.executors import InProcessExecutor
from fosusp_core.quarter_car import peak_gains
from fosusp_core.result_stores import CsvStore, ParquetStore
from fosusp_core.study_parse import study_from_dict
from fosusp_core.sweep import evaluate_point, run_study

BASE = {"preset": "passive", "c": 5000.0}
LIGHT, HEAVY = 1000.0, 6000.0  # c [N s/m]: a body-mode peak near 1.3 Hz; none below 4 Hz


def _study(**extra: Any) -> Any:
    d: dict[str, Any] = {
        "name": "edge",
        "base": BASE,
        "parameters": {"c": {"values": [LIGHT, HEAVY]}},
        "objectives": ["rms_exact", "peaks"],
    }
    d.update(extra)
    return study_from_dict(d)


def _strict_json(text: str) -> Any:
    def no_constant(name: str) -> None:
        raise AssertionError(f"{name} in JSON")

    return json.loads(text, parse_constant=no_constant)


def test_the_base_is_the_case_simulate_calls_rising_to_the_edge() -> None:
    car = _study().base_car()
    for c, edge in ((LIGHT, False), (HEAVY, True)):
        p = peak_gains(car.with_(c=c))["body_acc"]
        assert p.lf_at_edge is edge and (p.edge("lf") == "upper") is edge
    assert peak_cell(peak_gains(car)["body_acc"], "lf", fmt) == "no peak below 4 Hz (rising to the edge)"


@pytest.mark.parametrize("store", [ParquetStore, CsvStore])
def test_the_table_flags_it_typed_and_reads_back(tmp_path: Path, store: type) -> None:
    s = _study()
    path = tmp_path / ("r.parquet" if store is ParquetStore else "r.csv")
    res = run_study(s, executor=InProcessExecutor(), store=store(path))
    flags, hz = res.column("body_acc_lf_at_edge"), res.column("body_acc_lf_hz")
    assert flags.dtype == np.bool_ and flags.tolist() == [False, True]
    car = s.base_car()
    light, heavy = (peak_gains(car.with_(c=c))["body_acc"] for c in (LIGHT, HEAVY))
    assert hz[0] == light.lf_hz and math.isnan(hz[1])  # a peak has its frequency, the edge none
    assert res.column("body_acc_lf_gain").tolist() == [light.lf_gain, heavy.lf_gain]  # the gain at the edge
    assert res.column("body_acc_hf_at_edge").dtype == np.bool_
    back = store(path).load()
    assert back is not None
    assert back.column("body_acc_lf_at_edge").dtype == np.bool_
    assert back.column("body_acc_lf_at_edge").tolist() == [False, True]
    assert np.array_equal(back.column("body_acc_lf_hz"), hz, equal_nan=True)
    again = run_study(s, executor=InProcessExecutor(), store=store(path))
    assert again.n_computed == 0 and again.column("body_acc_lf_at_edge").tolist() == [False, True]
    units = s.units()
    assert units["body_acc_lf_at_edge"] == "bool" and units["body_acc_lf_hz"] == "Hz"


def test_the_baseline_says_it_too() -> None:
    base = evaluate_point(_study())
    assert base["body_acc_lf_at_edge"] is True and math.isnan(base["body_acc_lf_hz"])


def _command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], body: str, *argv: str
) -> tuple[str, Any]:
    """Run ``fosusp argv[0] STUDY argv[1:]`` on the study ``body``; its output and its one figure."""
    name = body.partition("\n")[0].removeprefix("name: ")  # the outputs are named after the study
    study = tmp_path / f"{name}.yaml"
    study.write_text(body)
    figures: list[Any] = []
    monkeypatch.setattr(study_plots, "save_figure", lambda fig, path: figures.append(fig) or path)
    capsys.readouterr()
    rc = main([argv[0], str(study), "--executor", "inprocess", "--no-progress", "--format", "csv", *argv[1:]])
    out = capsys.readouterr().out
    assert rc == 0
    (fig,) = figures
    return out, fig


def test_sweep_prints_it_and_marks_it_in_the_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    body = (
        "name: edge\nbase: {preset: passive, c: 5000.0}\nparameters:\n  c: {values: [1000.0, 6000.0]}\n"
        "objectives: [peaks]\n"
    )
    out, fig = _command(tmp_path, monkeypatch, capsys, body, "sweep", "--plot")
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("body_acc:"))
    assert "no peak below 4 Hz at 1 of 2 points" in line and "rising to the band's edge" in line
    assert "body_acc_lf_hz NaN" in line
    rows = (tmp_path / "edge.results.csv").read_text().splitlines()
    head = rows[0].split(",")
    heavy = dict(zip(head, rows[2].split(",")))
    assert heavy["body_acc_lf_at_edge"] == "True" and heavy["body_acc_lf_hz"] == "nan"
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert study_plots.EDGE_LABEL in labels
    assert all("_hz" not in ax.get_ylabel() and "at edge" not in ax.get_ylabel() for ax in fig.axes)
    # A panel's minimum is among the points with a peak: the edge point (c = 6000) is no optimum.
    edged = [ax for ax in fig.axes if ax.get_legend() and study_plots.EDGE_LABEL in _texts(ax)]
    assert edged and all("minimum at 6000" not in _texts(ax) for ax in edged)
    assert all("minimum at 1000" in _texts(ax) for ax in edged)


def _texts(ax: Any) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_optimize_flags_front_points_and_writes_valid_json(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    body = (
        "name: opt\nbase: {preset: passive, c: 5000.0}\nparameters:\n  c: {lo: 1000.0, hi: 8000.0}\n"
        "objectives: [rms_exact, peaks]\noptimize:\n  objectives: [body_acc_lf_gain, tyre_load_rms]\n"
    )
    options = ("--divisions", "1", "--popsize", "3", "--maxiter", "2")
    out, fig = _command(tmp_path, monkeypatch, capsys, body, "optimize", *options)
    summary = _strict_json((tmp_path / "opt.pareto.json").read_text())
    assert summary["baseline"]["body_acc_lf_at_edge"] is True and summary["baseline"]["body_acc_lf_hz"] is None
    assert isinstance(summary["best_common_point"]["body_acc_lf_at_edge"], bool)
    front = CsvStore(tmp_path / "opt.front.csv").load()
    assert front is not None
    flags = front.column("body_acc_lf_at_edge")
    assert flags.dtype == np.bool_ and flags.any()
    assert np.all(np.isnan(front.column("body_acc_lf_hz")[flags]))
    assert f"no peak below 4 Hz at {int(flags.sum())} of {len(flags)} front points" in out
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert study_plots.EDGE_LABEL in labels


def test_a_peak_frequency_or_a_flag_is_no_objective() -> None:
    s = _study()
    for column in ("body_acc_lf_hz", "body_acc_lf_at_edge"):
        with pytest.raises(ParameterError, match=f"optimize.objectives = '{column}' is not allowed"):
            optimize_options(s.replace(sections={"optimize": {"objectives": [column, "tyre_load_rms"]}}))
    ok = optimize_options(s.replace(sections={"optimize": {"objectives": ["body_acc_lf_gain", "tyre_load_rms"]}}))
    assert isinstance(ok, OptimizeOptions)


def test_tolerance_counts_the_draws_without_a_peak(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    body = (
        "name: tol\nbase: {preset: passive, c: 4000.0}\nsamples: 40\nparameters:\n"
        "  c: {random: uniform, tol: 0.3}\n  k: {random: uniform, tol: 0.1}\nobjectives: [peaks]\n"
    )
    out, fig = _command(tmp_path, monkeypatch, capsys, body, "tolerance")
    table = CsvStore(tmp_path / "tol.results.csv").load()
    assert table is not None
    flags = table.column("body_acc_lf_at_edge")
    n = int(flags.sum())
    summary = _strict_json((tmp_path / "tol.tolerance.json").read_text())
    assert summary["no_peak_draws"]["body_acc_lf_at_edge"] == n
    assert "body_acc_lf_at_edge" not in summary["indices"]  # a flag has no distribution
    # The seeded draws give 25 without a peak: the frequency's spread is over the other 15 alone.
    assert n == 25 and summary["indices"]["body_acc_lf_hz"]["draws"] == 15
    assert summary["indices"]["body_acc_lf_gain"]["draws"] == 40
    assert f"no peak below 4 Hz at {n} of 40 draws" in out
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert study_plots.EDGE_LABEL in labels
