"""The tables of a campaign report: as :class:`~fosusp_bringup.report.Table` (HTML, Markdown), CSV and JSON rows.

- ``indices`` (Table-8 style): per road, speed and suspension the mean ± std over repetitions of
  each RMS index, the two models beside it, (a) on the measured drive and (b) exact on the
  requested road, each with the measurement's difference [%], and the change against the
  reference [%] with the spread the finite window gives it (docs/PHYSICS.md (25)-(26)), the
  model's change and the road seeds' standard error; ``bump`` the same for peak-to-peak
  values of bump roads;
- ``model_gap``: one line per road, speed, suspension and index splitting the gap between (b)
  and the measurement into the road actually played (band limit, tracking, ramps), the finite
  window (with the spread to expect of it; on a deterministic road, the sampled model's
  difference from the exact response, :data:`WINDOW_IS`) and the remainder, the strut
  (:class:`fosusp_core.model_gap.GapSplit`);
- ``runs``: every completed run with its indices and its differences against (a) and (b);
  ``failed``: the runs that did not complete, failed or stopped by the operator (``status``).

Differences are ``(measured / model - 1) x 100``: negative when the bench measured less.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from fosusp_core.model_gap import PREDICTIONS, STATIONARY_ROADS, GapSplit, split_gap
from fosusp_core.quarter_car import INDICES, LABELS, UNIT_SUFFIX, UNITS

from fosusp_bringup.campaign_results import CampaignResults, ReportedRun
from fosusp_bringup.evaluate import lift_off_json
from fosusp_bringup.report import Table

__all__ = ["UNIT_SUFFIX", "MODELS", "WINDOW_IS", "fmt", "summary_rows", "gap_rows", "tables"]

MODELS: Mapping[str, str] = {"on_drive": "model on the measured drive", "exact": "model on the requested road"}
"""The two predictions beside every measurement, (a) and (b), by their key in :mod:`fosusp_core.model_gap`."""
_KIND_WORD = {"rms": "RMS", "ptp": "peak-to-peak"}


def fmt(x: float) -> str:
    """Four significant digits, without exponents for 1e-4 .. 1e7; ``-`` for nan."""
    if isinstance(x, float) and math.isnan(x):
        return "-"
    ax = abs(x)
    if not math.isfinite(x) or ax == 0 or not (1e-4 <= ax < 1e7):
        return f"{x:.4g}"
    return f"{x:.{max(0, 3 - math.floor(math.log10(ax)))}f}"


def _pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{x:+.1f} %"


def _frac(x: float) -> str:
    return "-" if math.isnan(x) else f"{100.0 * x:+.1f} %"


def _diff_pct(measured: float, model: float) -> float:
    return 100.0 * (measured / model - 1.0) if model and math.isfinite(model) else math.nan


def _stats(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample std; one run has no spread to give (nan, not 0: a 0 would read as exact)."""
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else math.nan


def _predicted(r: ReportedRun, kind: str, name: str, k: str) -> float:
    values = getattr(r.model, kind, {}) if r.model is not None else {}
    return values[name][k] if name in values else math.nan


def _mean_predicted(g: Sequence[ReportedRun], kind: str, name: str, k: str) -> float:
    return float(np.mean([_predicted(r, kind, name, k) for r in g]))


def _groups(res: CampaignResults, kind: str) -> list[tuple[str, float, str, list[ReportedRun]]]:
    out = []
    for road, speed in ((rd, v) for rd in res.roads for v in res.speeds):
        if kind == "ptp" and not res.is_bump(road):
            continue
        for s in res.suspensions:
            g = [r for r in res.runs if r.suspension == s and r.speed == speed and r.road == road]
            if g:
                out.append((road, speed, s, g))
    return out


def summary_rows(res: CampaignResults, *, kind: str = "rms") -> list[dict[str, Any]]:
    """Mean and std over repetitions per road, speed and suspension, beside the two models.

    The change [%] is against the reference suspension on the same road at the same speed
    (:func:`fosusp_core.metrics.improvement` of the means; nan when the reference has no
    completed run there; 0 for the reference itself), with two spreads: ``change_se_pct``, the
    standard error of the road seeds' own changes (nan for one seed), and
    ``change_window_expected_pct``, the spread the finite window gives a change over that many
    seeds, 1 sigma (:func:`_change_spread`; 0 on a deterministic road, nan where not known).
    The std of a single run is nan. The models are the means of the runs' predictions (a) and
    (b) (:data:`MODELS`), with the measured mean's difference from each [%].

    Parameters
    ----------
    res : CampaignResults
        The campaign.
    kind : str
        ``"rms"`` (every road) or ``"ptp"`` (bump roads only).
    """
    rows: list[dict[str, Any]] = []
    groups = _groups(res, kind)
    for road, speed in dict.fromkeys((rd, v) for rd, v, _s, _g in groups):
        here = {s: g for rd, v, s, g in groups if (rd, v) == (road, speed)}
        pct = _paired_change(here, res.reference, kind)
        random_road = kind == "rms" and res.roads.get(road, {}).get("type") in STATIONARY_ROADS
        spread = _change_spread(here, res.reference, res.roads.get(road, {}), speed, random_road=random_road)
        for s, g in here.items():
            row: dict[str, Any] = {"road": road, "speed_m_s": speed, "suspension": s, "n": len(g)}
            for k in INDICES:
                mean, std = _stats([getattr(r, kind)[k] for r in g])
                u = UNIT_SUFFIX[k]
                row[f"{k}_{kind}_mean_{u}"] = mean
                row[f"{k}_{kind}_std_{u}"] = std
                change, se = (0.0, math.nan) if s == res.reference else pct.get(s, {}).get(k, (math.nan, math.nan))
                row[f"{k}_change_pct"], row[f"{k}_change_se_pct"] = change, se
                row[f"{k}_change_window_expected_pct"] = spread.get(s, {}).get(k, math.nan)
                for name in MODELS:
                    model = _mean_predicted(g, kind, name, k)
                    row[f"{k}_{kind}_model_{name}_{u}"] = model
                    row[f"{k}_vs_model_{name}_pct"] = _diff_pct(mean, model)
            rows.append(row)
    _model_change(rows, res.reference, kind)
    return rows


def _paired_change(
    here: Mapping[str, Sequence[ReportedRun]], reference: str, kind: str
) -> dict[str, dict[str, tuple[float, float]]]:
    """Each suspension's change [%] against ``reference`` over the road seeds both have run, with
    its standard error over those seeds (nan for one seed).

    A repetition that failed for one of them leaves its seed out of that comparison: the mean of
    one road seed held against the mean of two would put the roads' difference into the strut's.
    The change is of the means; its standard error is that of the seeds' own changes (each
    strut on the same road), which the finite window spreads by several percent.
    """
    from fosusp_core.metrics import improvement

    if reference not in here:
        return {}

    def by_seed(g: Sequence[ReportedRun], k: str) -> dict[Any, float]:
        seeds = dict.fromkeys(r.manifest.get("road_seed") for r in g)
        return {sd: _stats([getattr(r, kind)[k] for r in g if r.manifest.get("road_seed") == sd])[0] for sd in seeds}

    out: dict[str, dict[str, tuple[float, float]]] = {}
    for s, g in here.items():
        mine = {k: by_seed(g, k) for k in INDICES}
        ref = {k: by_seed(here[reference], k) for k in INDICES}
        common = [sd for sd in mine[INDICES[0]] if sd in ref[INDICES[0]]]
        if s == reference or not common:  # no road both ran: no comparison
            continue
        means = {
            name: {k: float(np.mean([v[k][sd] for sd in common])) for k in INDICES}
            for name, v in ((s, mine), (reference, ref))
        }
        if all(means[reference][k] > 0 for k in INDICES):
            pct = improvement(means, reference)[s]
            out[s] = {
                k: (pct[k], _standard_error([_diff_pct(mine[k][sd], ref[k][sd]) for sd in common])) for k in INDICES
            }
    return out


def _change_spread(
    here: Mapping[str, Sequence[ReportedRun]],
    reference: str,
    road: Mapping[str, Any],
    speed: float,
    *,
    random_road: bool,
) -> dict[str, dict[str, float]]:
    """Each suspension's expected spread of its change against ``reference`` [%, 1 sigma].

    On a random road, the spread of a ratio of two RMS over the same window of the same road
    (:func:`fosusp_core.model_gap.road_change_cov`, docs/PHYSICS.md (25)-(26)), divided by the
    square root of the road seeds both ran: what two seeds agreeing closely cannot show. 0 on
    a deterministic road (a window has no statistics there); nan without both struts' models.
    """
    from fosusp_core.model_gap import road_change_cov

    ref = here.get(reference, [])
    out: dict[str, dict[str, float]] = {}
    for s, g in here.items():
        if s == reference or not ref:
            continue
        if not random_road:
            out[s] = dict.fromkeys(INDICES, 0.0)
            continue
        seeds = {r.manifest.get("road_seed") for r in g} & {r.manifest.get("road_seed") for r in ref}
        runs = [r for r in (*g, *ref) if r.manifest.get("road_seed") in seeds]
        car, ref_car = g[0].car, ref[0].car
        if not seeds or car is None or ref_car is None or any(r.model is None for r in runs) or "class" not in road:
            out[s] = dict.fromkeys(INDICES, math.nan)
            continue
        samples = int(np.median([r.samples for r in runs]))
        cov = road_change_cov(car, ref_car, str(road["class"]), speed, samples, runs[0].fs)
        ratio = {k: _mean_predicted(g, "rms", "exact", k) / _mean_predicted(ref, "rms", "exact", k) for k in INDICES}
        out[s] = {k: 100.0 * ratio[k] * cov[k] / math.sqrt(len(seeds)) for k in INDICES}
    return out


def _standard_error(values: Sequence[float]) -> float:
    """Standard error of the mean of ``values``; nan for fewer than two."""
    return _stats(values)[1] / math.sqrt(len(values)) if len(values) > 1 else math.nan


def _model_change(rows: Sequence[dict[str, Any]], reference: str, kind: str) -> None:
    """Each row's change of the model on the requested road (b) against the reference's [%]."""
    for k in INDICES:
        key = f"{k}_{kind}_model_exact_{UNIT_SUFFIX[k]}"
        ref = {(r["road"], r["speed_m_s"]): r[key] for r in rows if r["suspension"] == reference}
        for r in rows:
            r[f"{k}_change_model_exact_pct"] = _diff_pct(r[key], ref.get((r["road"], r["speed_m_s"]), math.nan))


def _expected_spread(g: Sequence[ReportedRun], k: str) -> float:
    """The window's expected spread for the mean of ``g``: repetitions on distinct road seeds average it down."""
    covs = [r.model.window_cov[k] if r.model is not None else math.nan for r in g]
    seeds = {r.manifest.get("road_seed") for r in g}
    return float(np.mean(covs)) / math.sqrt(max(1, len(seeds)))


def gap_rows(res: CampaignResults) -> list[dict[str, Any]]:
    """The split of the gap between (b) and the measurement, one row per road, speed, suspension,
    quantity (``rms``; ``ptp`` for bump roads) and index; fractions as percent."""
    rows: list[dict[str, Any]] = []
    for kind in ("rms", "ptp"):
        for road, speed, s, g in _groups(res, kind):
            if any(r.model is None for r in g):
                continue
            for k in INDICES:
                measured = float(np.mean([getattr(r, kind)[k] for r in g]))
                predicted = {n: _mean_predicted(g, kind, n, k) for n in PREDICTIONS}
                spread = _expected_spread(g, k) if kind == "rms" else 0.0
                split = split_gap(measured, predicted, expected_spread=spread)
                row = _gap_row(road, speed, s, len(g), kind, k, split)
                row["window_is"] = _window_is(res, road)
                rows.append(row)
    return rows


WINDOW_IS = {True: "finite_window", False: "sampled_model"}
"""What the gap's window factor is (``model_gap.csv`` ``window_is``), by whether the road is
random: a finite stretch of it against its expectation, or, on a deterministic road (bump,
sine, drive file), the sampled loop's difference from the exact response to the same profile
(discretisation, the fractional-order realisation; docs/PHYSICS.md §9.1)."""


def _window_is(res: CampaignResults, road: str) -> str:
    return WINDOW_IS[res.roads.get(road, {}).get("type") in STATIONARY_ROADS]


def _gap_row(road: str, speed: float, s: str, n: int, kind: str, k: str, split: GapSplit) -> dict[str, Any]:
    row: dict[str, Any] = {"road": road, "speed_m_s": speed, "suspension": s, "n": n, "quantity": kind, "index": k}
    row["unit"] = UNITS[k]
    row["measured"] = split.measured
    for name in PREDICTIONS:
        row[f"model_{name}"] = float(getattr(split, name))
    row["gap_pct"] = 100.0 * split.gap
    row["road_pct"] = 100.0 * split.road
    for name, value in split.factors().items():
        row[f"{name}_pct"] = 100.0 * value
    row["window_expected_pct"] = 100.0 * split.expected_spread
    return row


def _model_cell(value: float, diff: float) -> str:
    return "-" if math.isnan(value) else f"{fmt(value)} ({_pct(diff)})"


def _change_cell(row: Mapping[str, Any], k: str) -> str:
    """``-16.0 ± 6.0 % (model -4.6 %; seeds ± 0.1)``: the bench's change, the spread the finite
    window gives it (a random road whose models are known), the change the model on the
    requested road gives, and the standard error over the road seeds (two or more)."""
    bench = _pct(row[f"{k}_change_pct"])
    spread = row.get(f"{k}_change_window_expected_pct", math.nan)
    if bench != "-" and math.isfinite(spread) and spread > 0:
        bench = f"{bench[:-2]} ± {spread:.1f} %"
    notes = []
    if not math.isnan(model := row[f"{k}_change_model_exact_pct"]):
        notes.append(f"model {_pct(model)}")
    if not math.isnan(se := row[f"{k}_change_se_pct"]) and bench != "-":
        notes.append(f"seeds ± {se:.1f}")
    return f"{bench} ({'; '.join(notes)})" if notes else bench


IDENTICAL = "identical"
"""Said instead of ``± 0`` of repetitions that gave one value: a deterministic road does, by design."""

_IDENTICAL_NOTE = (
    f"; ({IDENTICAL}): the repetitions of a deterministic road (bump, drive file) gave the same value, "
    "as the same road played on the same simulated bench does by design (no spread to give)"
)


def _spread_cell(mean: float, std: float, n: int, *, deterministic: bool) -> str:
    """``mean ± std`` over ``n`` repetitions; the mean alone for one, ``mean (identical)`` for a
    deterministic road whose repetitions agree to float precision (the std kept in the CSV)."""
    if n == 1:  # one run has no spread to give
        return fmt(mean)
    if deterministic and abs(std) <= 1e-9 * abs(mean):
        return f"{fmt(mean)} ({IDENTICAL})"
    return f"{fmt(mean)} ± {fmt(std)}"


def _summary_table(res: CampaignResults, rows: list[dict[str, Any]], kind: str, caption: str) -> Table:
    word = _KIND_WORD[kind]
    header = ["road", "speed [m/s]", "suspension", "n"]
    for k in INDICES:
        header += [f"{word} {LABELS[k]} [{UNITS[k]}]", *(f"{MODELS[m]}" for m in MODELS), "change [%]"]
    body = []
    for row in rows:
        cells = [row["road"], f"{row['speed_m_s']:g}", row["suspension"], str(row["n"])]
        deterministic = res.roads.get(row["road"], {}).get("type") not in STATIONARY_ROADS
        for k in INDICES:
            u = UNIT_SUFFIX[k]
            mean, std = row[f"{k}_{kind}_mean_{u}"], row[f"{k}_{kind}_std_{u}"]
            cells.append(_spread_cell(mean, std, row["n"], deterministic=deterministic))
            for m in MODELS:
                cells.append(_model_cell(row[f"{k}_{kind}_model_{m}_{u}"], row[f"{k}_vs_model_{m}_pct"]))
            cells.append("(ref)" if row["suspension"] == res.reference else _change_cell(row, k))
        body.append(tuple(cells))
    if any(c.endswith(f"({IDENTICAL})") for cells in body for c in cells):
        caption += _IDENTICAL_NOTE
    return Table(caption, tuple(header), tuple(body), numeric_from=3)


def _window_cell(row: Mapping[str, Any]) -> str:
    if row["window_is"] == WINDOW_IS[False]:
        return f"{_pct(row['window_pct'])} (sampled model)"
    return f"{_pct(row['window_pct'])} (± {row['window_expected_pct']:.1f} %)"


def _gap_table(rows: list[dict[str, Any]]) -> Table:
    header = (
        "road",
        "speed [m/s]",
        "suspension",
        "index",
        "measured",
        "model on the requested road",
        "gap [%]",
        "road played [%] (band limit / tracking / ramps)",
        "window [%] (expected ±), or sampled model [%]",
        "strut [%]",
    )
    body = []
    for row in rows:
        word = _KIND_WORD[row["quantity"]]
        parts = (row[f"{n}_pct"] for n in ("band_limit", "tracking", "ramps"))
        played = " / ".join(f"{v:+.1f}" if math.isfinite(v) else "-" for v in parts)
        body.append(
            (
                row["road"],
                f"{row['speed_m_s']:g}",
                row["suspension"],
                f"{word} {LABELS[row['index']]} [{row['unit']}]",
                fmt(row["measured"]),
                fmt(row["model_exact"]),
                _pct(row["gap_pct"]),
                f"{_pct(row['road_pct'])} ({played})",
                _window_cell(row),
                _pct(row["strut_pct"]),
            )
        )
    caption = (
        "Gap between the model on the requested road and the measurement, split: the road actually "
        "played, the finite window (beside the spread to expect of it, 1 sigma), and the remainder, "
        "the strut; the factors multiply: 1 + gap = (1 + road)(1 + window)(1 + strut). On a deterministic "
        'road (bump, sine, drive file) there are no window statistics: that factor, marked "sampled '
        "model\", is the sampled loop's difference from the exact response (discretisation, fractional-order "
        "realisation)"
    )
    return Table(caption, header, tuple(body), numeric_from=4)


def _run_rows(res: CampaignResults) -> list[dict[str, Any]]:
    out = []
    for r in res.runs:
        row: dict[str, Any] = {
            "run_id": r.run_id,
            "suspension": r.suspension,
            "road": r.road,
            "speed_m_s": r.speed,
            "repetition": r.repetition,
            "seed": r.seed,
            "window_start_s": r.window[0],
            "window_end_s": r.window[1],
            "samples": r.samples,
            "samples_missing": r.samples_missing,
            "current_clamps": r.current_clamps,
            "predicted_current_clamps": "" if r.predicted_clamps is None else r.predicted_clamps,
            "sample_rate_hz": r.fs,
        }
        kinds = ("rms", "ptp") if res.has_bump else ("rms",)
        for kind in kinds:
            for k in INDICES:
                u = UNIT_SUFFIX[k]
                measured = getattr(r, kind).get(k, math.nan)
                row[f"{k}_{kind}_{u}"] = measured
                for m in MODELS:
                    model = _predicted(r, kind, m, k)
                    row[f"{k}_{kind}_model_{m}_{u}"] = model
                    row[f"{k}_{kind}_vs_model_{m}_pct"] = _diff_pct(measured, model)
        for k in INDICES:
            row[f"{k}_rms_window_expected_pct"] = 100.0 * r.model.window_cov[k] if r.model is not None else math.nan
        out.append(row)
    return out


def _csv(rows: Sequence[Mapping[str, Any]], header: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([repr(v) if isinstance(v, float) else v for v in (row[h] for h in header)])
    return buf.getvalue()


def _runs_table(res: CampaignResults, run_rows: list[dict[str, Any]]) -> Table:
    header = ["run", "suspension", "road", "speed [m/s]", "rep.", "seed", "window [s]"]
    for k in INDICES:
        header += [f"RMS {LABELS[k]} [{UNITS[k]}]", "vs (a) [%]", "vs (b) [%]"]
    body = []
    for r, row in zip(res.runs, run_rows):
        cells = [
            r.run_id,
            r.suspension,
            r.road,
            f"{r.speed:g}",
            str(r.repetition),
            "-" if r.seed is None else str(r.seed),
        ]
        cells.append(f"{r.window[0]:.3f} .. {r.window[1]:.3f}")
        for k in INDICES:
            cells.append(fmt(r.rms[k]))
            cells += [_pct(row[f"{k}_rms_vs_model_{m}_pct"]) for m in MODELS]
        body.append(tuple(cells))
    caption = (
        "Every completed run (RMS over the evaluated window), against (a) the model on the measured "
        "drive and (b) the model on the requested road"
    )
    return Table(caption, tuple(header), tuple(body), numeric_from=3)


def _failed_table(res: CampaignResults) -> Table:
    """The runs that did not complete: failed, or stopped by the operator (status, outcome, cause)."""
    header = ("run", "suspension", "road", "speed [m/s]", "status", "outcome", "cause", "reason")
    keys = ("run_id", "suspension", "road", "speed_m_s", "status", "outcome", "cause", "reason")
    body = tuple(tuple(f"{f[k]:g}" if isinstance(f[k], float) else str(f[k]) for k in keys) for f in res.failed)
    return Table("Runs not completed (failed, or stopped by the operator)", header, body, numeric_from=len(header))


def _model_json(r: ReportedRun) -> dict[str, Any]:
    if r.model is None:
        return {"note": r.model_note}
    out: dict[str, Any] = {kind: {n: v.as_dict() for n, v in getattr(r.model, kind).items()} for kind in ("rms", "ptp")}
    out["window_expected_cov"] = r.model.window_cov.as_dict()
    out["lift_off"] = {name: lift_off_json(lift) for name, lift in r.model.lift_off.items()}
    return out


def tables(res: CampaignResults) -> tuple[list[tuple[str, Table]], dict[str, str], dict[str, Any]]:
    """The report's tables (id, table), CSV files (name -> text) and ``results.json`` data."""
    rms_rows = summary_rows(res, kind="rms")
    caption = (
        f"RMS indices per suspension and speed (mean ± std over repetitions) beside (a) the model on the "
        f"measured drive and (b) the model on the requested road (the measurement's difference from each); "
        f"change against {res.reference} [%], negative is lower: the bench's, ± the spread the finite window "
        f"gives it over the road seeds both ran (1 sigma, from the model: docs/PHYSICS.md (25)-(26)), beside "
        f"the change (b) gives and the standard error of those seeds' own changes (two or more; two seeds "
        f"can agree far more closely than the window allows)"
    )
    out = [("indices", _summary_table(res, rms_rows, "rms", caption))]
    csvs = {"indices.csv": _csv(rms_rows, list(rms_rows[0]))}
    data: dict[str, Any] = {"indices": rms_rows}
    if res.has_bump:
        ptp_rows = summary_rows(res, kind="ptp")
        caption = f"Bump: peak-to-peak values (whole record) beside (a) and (b); change against {res.reference} [%]"
        if not ptp_rows:  # every run over the bump failed: the table says so, the failed runs say why
            caption = "Bump: no run over the bump completed (the failed runs below say why)"
        out.append(("bump", _summary_table(res, ptp_rows, "ptp", caption)))
        if ptp_rows:
            csvs["bump.csv"] = _csv(ptp_rows, list(ptp_rows[0]))
        data["bump"] = ptp_rows
    gaps = gap_rows(res)
    data["model_gap"] = gaps
    if gaps:
        out.append(("model_gap", _gap_table(gaps)))
        csvs["model_gap.csv"] = _csv(gaps, list(gaps[0]))
    run_rows = _run_rows(res)
    csvs["runs.csv"] = _csv(run_rows, list(run_rows[0]))
    data["runs"] = [{**row, "model": _model_json(r)} for r, row in zip(res.runs, run_rows)]
    out.append(("runs", _runs_table(res, run_rows)))
    fail_header = ["run_id", "suspension", "road", "speed_m_s", "repetition", "seed", "status", "outcome", "cause",
                   "reason"]  # fmt: skip
    csvs["failed.csv"] = _csv(res.failed, fail_header)
    data["failed"] = res.failed
    data["missing"] = res.missing
    if res.failed:
        out.append(("failed", _failed_table(res)))
    return out, csvs, data
