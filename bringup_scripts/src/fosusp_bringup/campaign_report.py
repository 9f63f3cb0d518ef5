"""The campaign report: what ``fosusp campaign run`` recorded, as tables and figures for a paper.

:func:`load_campaign_results` reads ``CAMPAIGN_DIR/campaign.json`` and every completed run's bag
(:func:`fosusp_core.records.read_run`, offline, no rclpy) and computes, on the evaluated window
of each run, the RMS of body acceleration [m/s^2], working space [m] and tyre load [N]
(:meth:`fosusp_core.records.RunData.indices`) and, for bump roads, their peak-to-peak values.
A campaign with several roads (``roads:``) is reported per road and speed.

The evaluated window leaves out the actuator's cosine ramp-in and ramp-out: their lengths are
the run spec's ``ramp_in`` / ``ramp_out`` (recorded in the run manifest) when set, else the
actuator's own as its run summary in the bag records them, else the actuator's ``ramp_in`` /
``ramp_out`` of the campaign's bench configuration (with the campaign's ``bench.nodes``
overrides), else :data:`DEFAULT_RAMP_S` (:func:`fosusp_bringup.campaign_model.record_ramps`). Bump peak-to-peak values
are taken over the whole record (the bump is the only event in it). The spectra of a run whose
record lost samples are over the contiguous stretches of its window between the holes
(:mod:`fosusp_core.stretches`), and their captions say how much of the window that is.

Beside every measurement stand two models (:mod:`fosusp_bringup.campaign_model`,
:mod:`fosusp_core.model_gap`): (a) the bench's sampled loop driven by the actuator displacement
the rig read, and (b) the exact model on the requested road (PSD method for random roads, the
exact response to a bump or a drive file); the gap between (b) and the measurement is split into the road
actually played (band limit, servo tracking, ramps), the finite window and the strut. A run
whose strut cannot be loaded any more (its suspension file moved) is reported without them,
with a note saying why. A run whose drive current was clamped at the drive's limit (its run
summaries count the clamps: :func:`fosusp_core.records.clamp_note`) is reported as it was,
with a warning in the introduction naming the count and the limit (over those samples the
emulated strut was not the designed one, and its models do not hold there) and its count in
``tables/runs.csv`` (``current_clamps``; beside it ``predicted_current_clamps``, the clamps the
campaign's check forecast before the run, :mod:`fosusp_bringup.current_check`).

:func:`write_campaign_report` writes, atomically (built in a temporary folder, then renamed):

- ``report.html``: self-contained (images base64-embedded), with an inline script that sets
  ``document.body.dataset.imagesOk = "<decoded>/<total>"`` on load;
- ``report.md`` (images referenced from ``figures/``), ``figures/*.png``;
- ``tables/indices.csv`` (Table-8 style: mean and std over repetitions beside models (a) and
  (b) and the change against the reference [%] per suspension and speed), ``tables/runs.csv``
  (every run's indices and models), ``tables/model_gap.csv`` (the split of the gap),
  ``tables/bump.csv`` (bump campaigns with a completed bump run), ``tables/failed.csv``
  (the runs not completed: failed, or stopped by the operator, with status, outcome and cause;
  :mod:`fosusp_bringup.campaign_tables`);
- ``results.json``: the same numbers as plain data, each run's every prediction with them.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.errors import FosuspError, YamlError
from fosusp_core.quarter_car import INDICES
from fosusp_core.yaml_files import dump_yaml, load_yaml_text

from fosusp_bringup.campaign_figures import figures
from fosusp_bringup.campaign_model import DEFAULT_RAMP_S, RampsError, ramps_window, record_ramps
from fosusp_bringup.campaign_results import STOPPED, CampaignResults, ReportedRun
from fosusp_bringup.campaign_tables import MODELS, UNIT_SUFFIX, summary_rows
from fosusp_bringup.campaign_tables import tables as campaign_tables
from fosusp_bringup.report import Table

if TYPE_CHECKING:
    from fosusp_core.model_gap import RunPrediction

__all__ = [
    "DEFAULT_RAMP_S",
    "INDEX_FILE",
    "UNIT_SUFFIX",
    "ReportError",
    "Table",
    "is_bag",
    "load_campaign_results",
    "summary_rows",
    "write_campaign_report",
]

INDEX_FILE = "campaign.json"


class ReportError(FosuspError, ValueError):
    """The campaign folder cannot be reported; ``str()`` is one line naming the file."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


# ---------------------------------------------------------------------------- reading
def _read_index(folder: Path) -> dict[str, Any]:
    if not folder.exists():
        raise ReportError(f"{folder}: no such campaign folder")
    if not folder.is_dir():
        raise ReportError(f"{folder}: not a folder (expected a campaign folder with {INDEX_FILE})")
    path = folder / INDEX_FILE
    if not path.is_file():
        raise ReportError(f"{folder}: no {INDEX_FILE} (not a campaign folder written by fosusp campaign run)")
    try:
        index = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ReportError(f"{path}: cannot read the campaign index: {_one_line(str(e))}") from e
    if not isinstance(index, dict):
        raise ReportError(f"{path}: expected a JSON object, got {type(index).__name__}")
    for key, kind in (("name", str), ("reference", str), ("suspensions", dict), ("speeds", list), ("runs", dict)):
        if not isinstance(index.get(key), kind):
            raise ReportError(f"{path}: {key} = {index.get(key)!r} is not allowed: must be a {kind.__name__}")
    return index


def is_bag(path: Path) -> bool:
    """A bag folder (or its ``.mcap``) rather than a campaign folder."""
    if path.is_file():
        return path.suffix == ".mcap"
    return (
        path.is_dir()
        and not (path / INDEX_FILE).exists()
        and ((path / "metadata.yaml").is_file() or any(path.glob("*.mcap")))
    )


def _bag_index(path: Path, speed: float | None = None) -> dict[str, Any]:
    """A one-run campaign index for a single bag (e.g. ``fosusp up --run``), from its manifest.

    The run's road comes from the run spec the bag holds; its suspension from the manifest. The
    bag is its own campaign: the run is the reference, and its bench settings are the defaults
    unless the manifest names a bench file that is still there. ``speed`` [m/s] is the road's
    for a run whose spec gives none (a drive file's); one that gives another is refused.
    """
    from fosusp_core.campaign import road_name
    from fosusp_core.errors import BagError
    from fosusp_core.records import locate_bag, read_run

    try:
        folder = locate_bag(path).path
        manifest = read_run(folder).manifest
    except (BagError, OSError, ValueError, KeyError) as e:
        raise ReportError(f"{path}: cannot read the bag: {_one_line(str(e))}") from e
    if manifest is None:
        raise ReportError(f"{path}: the bag holds no run manifest (not a bench run's record)")
    try:
        spec = load_yaml_text(manifest.spec_yaml, source=f"{folder}: run spec", strict=False) or {}
    except YamlError as e:
        raise ReportError(str(e)) from e
    road = dict(spec.get("road") or {}) if isinstance(spec, dict) else {}
    speed = _bag_speed(folder, manifest.speed if manifest.speed is not None else road.get("speed"), speed, road)
    strut = dict(manifest.suspension)
    spec_name = str(strut.get("spec") or "")
    name = str(strut.get("name") or Path(spec_name.removeprefix("preset:")).stem or "strut")
    # The bag's path is absolute: a campaign's entries are read relative to its folder, and this
    # "campaign" folder is the bag itself (a relative path would be joined onto it twice).
    entry = {"status": "completed", "bag": str(folder.absolute()), "suspension": name, "road": road_name(road),
             "speed": float(speed), "repetition": 0}  # fmt: skip
    return {
        "name": manifest.run_id,
        "planned": [manifest.run_id],
        "reference": name,
        "suspensions": {name: spec_name},
        "speeds": [float(speed)],
        "roads": {road_name(road): road},
        "runs": {manifest.run_id: entry},
    }


def _bag_speed(folder: Path, recorded: Any, given: float | None, road: Mapping[str, Any]) -> float:
    """The road speed [m/s] of a bag's run: the one its spec gives, else ``--speed`` (``given``)."""
    if not isinstance(recorded, (int, float)) or isinstance(recorded, bool):
        if given is None:
            what = "its drive file's road.speed" if road.get("type") == "file" else "road.speed"
            raise ReportError(
                f"{folder}: the run spec gives no road speed [m/s]; a report needs one (its tables are per speed): "
                f"give it as fosusp report {folder} --speed V [m/s] (or {what} in the run spec of the next run)"
            )
        if not (math.isfinite(given) and given > 0):
            raise ReportError(f"{folder}: --speed {given:g} is not allowed: must be a finite speed > 0 [m/s]")
        return float(given)
    if given is not None and not math.isclose(float(given), float(recorded), rel_tol=1e-9):
        raise ReportError(
            f"{folder}: --speed {given:g} m/s differs from the {float(recorded):g} m/s its run spec gives: "
            "leave --speed out"
        )
    return float(recorded)


def _index_roads(index: Mapping[str, Any]) -> dict[str, Any]:
    """The index's roads by name; an index of one road, written before roads existed, gives one."""
    from fosusp_core.campaign import road_name

    roads = index.get("roads")
    if not isinstance(roads, dict) or not roads:
        one: dict[str, Any] = index["road"] if isinstance(index.get("road"), dict) else {}
        roads = {road_name(one): one}
    return roads


def _failed_run(run_id: str, entry: Mapping[str, Any], road: str, outcome: str, reason: Any) -> dict[str, Any]:
    """The row of a run that is not reported: its index entry's identity, status, outcome, cause
    (:class:`fosusp_core.contract.StopCause` as its label) and one-line reason.

    ``status`` is the index's ``stopped`` for a run the operator stopped, else ``failed`` (a
    completed run whose bag does not read is a failed one here). A stopped run's outcome is
    ``stopped``: it ramped to rest ("finished") before the end of its road.
    """
    status = STOPPED if entry.get("status") == STOPPED else "failed"
    return {
        "run_id": run_id,
        "suspension": str(entry.get("suspension", "")),
        "road": road,
        "speed_m_s": entry.get("speed"),
        "repetition": entry.get("repetition"),
        "seed": entry.get("seed"),
        "status": status,
        "outcome": STOPPED if status == STOPPED else outcome,
        "cause": str(entry.get("cause", "")),
        "reason": _one_line(reason),
    }


def _read_runs(
    root: Path, index: Mapping[str, Any], roads: Mapping[str, Any], settings: Any
) -> tuple[list[ReportedRun], list[dict[str, Any]], dict[tuple[str, str, float], dict[str, Any]]]:
    """Every run of the index: the reported ones, the failed ones and each case's first repetition's trace."""
    first_road = next(iter(roads))
    runs: list[ReportedRun] = []
    failed: list[dict[str, Any]] = []
    traces: dict[tuple[str, str, float], dict[str, Any]] = {}
    cars: dict[str, Any] = {}
    for run_id, entry in index["runs"].items():
        if not isinstance(entry, dict):
            raise ReportError(f"{root / INDEX_FILE}: runs.{run_id} is not an object")
        road = str(entry.get("road", first_road))
        if entry.get("status") != "completed":
            reason = entry.get("reason") or entry.get("status") or "unknown"
            failed.append(_failed_run(run_id, entry, road, str(entry.get("outcome", "")), reason))
            continue
        try:
            result, trace = _completed_run(root, run_id, entry, road, (roads.get(road) or {}), settings, cars)
            result = replace(result, predicted_clamps=_predicted_clamps(index, run_id))
        except ReportError as e:  # one damaged bag: report the others, and this run as not reported
            failed.append(_failed_run(run_id, entry, road, "unreadable", str(e)))
            continue
        runs.append(result)
        key = (road, result.suspension, result.speed)
        # The figures show one repetition: a whole record before one with holes, then the first.
        if key not in traces or _trace_rank(trace) < _trace_rank(traces[key]):
            traces[key] = trace
    return runs, failed, traces


def _trace_rank(trace: Mapping[str, Any]) -> tuple[bool, int]:
    return bool(trace["samples_missing"]), int(trace["repetition"])


def load_campaign_results(folder: str | Path, *, speed: float | None = None) -> CampaignResults:
    """Read a campaign folder (see the module notes), or a single bag.

    Parameters
    ----------
    folder : str or Path
        A campaign folder (holds ``campaign.json``) or one run's bag.
    speed : float, optional
        Road speed [m/s] of a single bag whose run spec gives none (a drive file's run); refused
        for a campaign folder and for a bag whose spec gives another.

    Raises
    ------
    ReportError
        One line: no folder, no or unreadable ``campaign.json``, no run to report at all, a
        bag without a road speed (and no ``speed``), or a ``speed`` that does not apply.
        A completed run whose bag is missing, damaged or too short for its ramps is listed
        among the failed runs (outcome ``"unreadable"``, the reason naming the bag), and the
        others are reported.
    """
    from fosusp_bringup.campaign_model import BenchSettingsError, bench_settings

    root = Path(folder)
    index = _bag_index(root, speed) if is_bag(root) else _read_index(root)
    if speed is not None and not is_bag(root):  # a folder that is no campaign is refused as such first
        raise ReportError(f"{root}: --speed is for a single bag; a campaign's runs record their speeds")
    try:
        settings = bench_settings(index)
    except BenchSettingsError as err:
        raise ReportError(str(err)) from err
    roads = _index_roads(index)
    runs, failed, traces = _read_runs(root, index, roads, settings)
    if not runs:
        if is_bag(root):  # no campaign.json to name: the one run's own reason (it names the bag)
            raise ReportError(str(failed[0]["reason"]))
        stopped = sum(1 for f in failed if f["status"] == STOPPED)
        raise ReportError(
            f"{root / INDEX_FILE}: no completed run to report ({len(failed) - stopped} failed, {stopped} stopped)"
        )
    suspensions = list(index["suspensions"])
    done = {r.run_id for r in runs} | {f["run_id"] for f in failed}
    missing = [rid for rid in _planned_ids(index) if rid not in done]
    return CampaignResults(
        folder=root,
        name=str(index["name"]),
        reference=str(index["reference"]),
        suspensions=suspensions,
        speeds=[float(v) for v in index["speeds"]],
        has_bump=any((r or {}).get("type") == "bump" for r in roads.values()),
        roads={str(k): dict(v or {}) for k, v in roads.items()},
        runs=runs,
        failed=failed,
        missing=missing,
        traces=traces,
        replayed=_replayed(index),
    )


def _replayed(index: Mapping[str, Any]) -> dict[str, int]:
    """How many runs were played again, by how the attempt before their last ended (``runs.*.attempts``)."""
    out: dict[str, int] = {}
    for entry in index["runs"].values():
        attempts = entry.get("attempts") if isinstance(entry, Mapping) else None
        if isinstance(attempts, list) and len(attempts) > 1 and isinstance(attempts[-2], Mapping):
            status = str(attempts[-2].get("status"))
            out[status] = out.get(status, 0) + 1
    return out


def _read_samples(bag: Path, run_id: str) -> Any:
    """The run's record; a bag that cannot be read or holds no samples says which and why."""
    from fosusp_core.errors import BagError
    from fosusp_core.records import read_run

    try:
        data = read_run(bag)
    except (BagError, OSError, ValueError, KeyError) as e:
        raise ReportError(f"{bag}: run {run_id}: cannot read its bag: {_one_line(str(e))}") from e
    if data.samples is None or len(data.samples) < 2:
        m = data.manifest
        if m is not None and m.outcome not in ("completed", "running"):  # e.g. refused: nothing moved
            why = f": {_one_line(m.reason)}" if m.reason else ""
            raise ReportError(f"{bag}: run {run_id} was {m.outcome}{why}; its bag holds no DAQ samples")
        raise ReportError(f"{bag}: run {run_id}: holds no DAQ samples")
    return data


def _model_or_why(
    data: Any,
    lost: Any,
    suspension: Mapping[str, Any],
    mask: Any,
    discard: tuple[float, float],
    settings: Any,
    cars: dict[str, Any],
) -> tuple[RunPrediction | None, str]:
    """The run's model predictions, or none and why: a drive with holes or a record cut short.

    A model driven by a drive with holes or repeats would be wrong silently; a recovered bag's
    end is no ramp-out, and the model of the requested road would be held against another road.
    """
    from fosusp_bringup.record_holes import cut_short, flaw

    note = flaw(lost)
    if not note and (short := cut_short(data)):
        note = f"{short}: the model of the requested road would be held against another road"
    if note:
        return None, note
    return _run_model(data, suspension, mask, discard, settings, cars)


def _predicted_clamps(index: Mapping[str, Any], run_id: str) -> int | None:
    """The clamps the campaign's check forecast for ``run_id`` (``predicted_drive_current``); None: none."""
    forecast = (index.get("predicted_drive_current") or {}).get(run_id)
    clamps = forecast.get("clamps") if isinstance(forecast, Mapping) else None
    return clamps if isinstance(clamps, int) and not isinstance(clamps, bool) else None


def _completed_run(
    root: Path,
    run_id: str,
    entry: Mapping[str, Any],
    road: str,
    road_spec: Mapping[str, Any],
    settings: Any,
    cars: dict[str, Any],
) -> tuple[ReportedRun, dict[str, Any]]:
    """One completed run's indices and models, and the arrays its figures need."""
    from fosusp_core.errors import BagError, ParameterError
    from fosusp_core.metrics import peak_to_peak
    from fosusp_core.records import clamp_note, drive_clamps

    from fosusp_bringup.record_holes import sample_stats

    bag = root / str(entry.get("bag", ""))
    data = _read_samples(bag, run_id)
    manifest = data.manifest.as_dict() if data.manifest is not None else dict(entry.get("manifest") or {})
    discard = record_ramps(data, settings.ramps)
    try:  # the run's own ramps: a record they leave nothing of is said so, blaming no option
        mask = ramps_window(data, discard)
        idx = data.indices(discard_start=discard[0], discard_end=discard[1])
    except (ParameterError, BagError, RampsError) as e:
        raise ReportError(f"{bag}: run {run_id}: {_one_line(str(e))}") from e
    s = data.samples
    t = s.t
    fs = 1.0 / s.sample_period
    lost = sample_stats(data) or s.gaps
    model, note = _model_or_why(data, lost, manifest.get("suspension") or {}, mask, discard, settings, cars)
    car = _car(data, manifest.get("suspension") or {}, cars)
    car = None if isinstance(car, str) else car
    result = ReportedRun(
        run_id=run_id,
        suspension=str(entry.get("suspension", "")),
        road=road,
        speed=float(entry.get("speed", manifest.get("speed") or 0.0)),
        repetition=int(entry.get("repetition", 0)),
        bag=bag,
        discard=discard,
        window=(_time(t[mask][0]), _time(t[mask][-1])),
        samples=int(mask.sum()),
        fs=fs,
        rms={k: float(idx[k]) for k in INDICES},
        ptp={k: peak_to_peak(s[k]) for k in INDICES} if road_spec.get("type") == "bump" else {},
        manifest=manifest,
        model=model,
        model_note=note,
        samples_missing=lost.missing,
        seed=_seed(entry.get("seed", manifest.get("road_seed"))),
        car=car,
        current_clamps=sum(c.clamps for c in drive_clamps(data)),
        clamp_note=clamp_note(data),
    )
    trace = {
        "repetition": result.repetition,
        "samples_missing": result.samples_missing,
        "run_id": run_id,
        "t": t,
        "actuator_disp": np.asarray(s["actuator_disp"]),
        **{k: np.asarray(s[k]) for k in INDICES},
        "mask": mask,
        "fs": fs,
        "car": car,
        "model": model.on_drive if model is not None else {},
    }
    return result, trace


_TIME_DECIMALS = 6
"""Times in the tables are rounded to 1 us, finer than any bench sample period: a time stamp's
float noise (6.999000072 against 6.999000073 s) would otherwise differ between runs."""


def _time(t: Any) -> float:
    return round(float(t), _TIME_DECIMALS)


def _seed(value: Any) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def _car(data: Any, suspension: Mapping[str, Any], cars: dict[str, Any]) -> Any:
    """The strut kept in the bag's manifest (:func:`~fosusp_bringup.bag_suspension.car_from_manifest`),
    or one line saying why it cannot be loaded; ``cars`` keeps each file's once."""
    from fosusp_bringup.bag_suspension import car_from_manifest

    spec = str(suspension.get("spec") or "")
    if not spec and not suspension.get("yaml"):
        return "the manifest names no suspension"
    key = f"{spec}#{suspension.get('sha256', '')}"  # the same path may hold another file by now
    if key not in cars:
        try:
            cars[key] = car_from_manifest(suspension, where=str(data.path))
        except (FosuspError, OSError, ValueError) as e:
            cars[key] = f"its suspension {spec} cannot be loaded: {_one_line(str(e))}"
    return cars[key]


def _run_model(
    data: Any, suspension: Mapping[str, Any], mask: Any, ramps: tuple[float, float], settings: Any, cars: dict[str, Any]
) -> tuple[RunPrediction | None, str]:
    """The run's models, or ``None`` and one line saying why not (the strut cannot be loaded)."""
    from fosusp_bringup.campaign_model import predict

    car = _car(data, suspension, cars)
    if isinstance(car, str):
        return None, car
    try:
        return predict(data, car, mask=mask, ramps=ramps, loop=settings.loop), ""
    except (FosuspError, ValueError) as e:
        return None, _one_line(str(e))


def _planned_ids(index: Mapping[str, Any]) -> list[str]:
    planned = index.get("planned")
    if isinstance(planned, list):
        return [str(p) for p in planned]
    reps = index.get("repetitions", 1)
    reps = reps if isinstance(reps, int) and reps > 0 else 1
    return [f"{s}_v{float(v):g}_r{r}" for s in index["suspensions"] for v in index["speeds"] for r in range(reps)]


# ---------------------------------------------------------------------------- writing
_STYLE = """
body { font-family: sans-serif; max-width: 70em; margin: 2em auto; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
caption { font-weight: bold; text-align: left; padding: 0.3em 0; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; }
th { background: #eee; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; }
details { margin: 0.3em 0; } pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; }
"""
_SCRIPT = """
window.addEventListener("load", function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) { if (imgs[i].complete && imgs[i].naturalWidth > 0) { ok++; } }
  document.body.dataset.imagesOk = ok + "/" + imgs.length;
});
"""


_ROAD_UNITS = {"speed": "m/s", "duration": "s", "height": "m", "length": "m", "lead_in": "s", "band_limit": "Hz"}
"""Units of a road's settings, as the report's introduction names them."""


def _road_text(spec: Mapping[str, Any], *, per_repetition: bool = False) -> str:
    """``type iso8608, class C, duration 8 s, seed 1``: a road's settings with their units.

    ``per_repetition``: a campaign's road, whose repetition r plays the seed ``seed + r`` (the
    runs table gives each run's).
    """
    parts = []
    for k, v in spec.items():
        if k == "seed" and per_repetition:
            parts.append(f"seed {v} + repetition")
            continue
        unit = _ROAD_UNITS.get(k)
        value = f"{v:g}" if isinstance(v, float) else str(v)
        parts.append(f"{k} {value} {unit}" if unit and isinstance(v, (int, float)) else f"{k} {value}")
    return ", ".join(parts)


def _intro(res: CampaignResults) -> list[str]:
    campaign = not is_bag(res.folder)
    road = "; ".join(f"{name} ({_road_text(spec, per_repetition=campaign)})" for name, spec in res.roads.items())
    ramps = sorted({r.discard for r in res.runs})
    ramp_text = "; ".join(f"{a:g} s ramp-in, {b:g} s ramp-out" for a, b in ramps)
    what = "Campaign" if campaign else "Run"
    replays = res.replays()
    return [
        f"{what} {res.name} ({res.folder}): {res.tally()}."
        + (f" {replays[0].upper()}{replays[1:]}." if replays else ""),
        f"Suspensions: {', '.join(res.suspensions)} (reference {res.reference}); speeds "
        f"{', '.join(f'{v:g}' for v in res.speeds)} m/s; road{'s' if len(res.roads) > 1 else ''}: {road}.",
        f"Indices are RMS values over each run's evaluated window: the actuator's ramps are left out ({ramp_text}).",
        "Beside each measurement: (a) the model on the measured drive, the bench's sampled loop driven by the "
        "actuator displacement the rig read, and (b) the model on the requested road, exact (PSD method for "
        "random roads, the exact response to a bump or a drive file). The gap between (b) and the measurement "
        "is split into the "
        "road actually played (band limit, servo tracking, ramps), the finite window (beside the spread of an "
        "RMS to expect over it; on a deterministic road, the sampled model's difference from the exact "
        "response) and the remainder, the strut (docs/PHYSICS.md §9.1).",
        *sorted({f"No model for {r.run_id}: {r.model_note}." for r in res.runs if r.model is None}),
        *sorted(f"Warning: {r.run_id}: {r.clamp_note}." for r in res.runs if r.clamp_note),
        *_lift_off_lines(res),
    ]


def _lift_off_lines(res: CampaignResults) -> list[str]:
    """A warning per suspension, road and speed whose models (a) or (b) lift the tyre off the road."""
    from fosusp_bringup.evaluate import lift_off_line

    lines: dict[tuple[str, str, float, str], str] = {}
    for r in res.runs:
        for name, lift in r.model.lift_off.items() if r.model is not None else ():
            key = (r.suspension, r.road, r.speed, name)
            if name in MODELS and key not in lines:  # the first repetition's; the others' are alike
                what = f"{r.suspension}, {r.road} at {r.speed:g} m/s, the {MODELS[name]} ({r.run_id})"
                lines[key] = f"Warning: {what}: {lift_off_line(lift, what='the run')}."
    return list(lines.values())


def _manifest_html(res: CampaignResults) -> str:
    parts = ["<h2>Run manifests</h2>"]
    for r in res.runs:
        text = dump_yaml(r.manifest)
        parts.append(f"<details><summary>{html.escape(r.run_id)}</summary><pre>{html.escape(text)}</pre></details>")
    return "\n".join(parts)


def write_campaign_report(
    res: CampaignResults, out: str | Path, *, progress: Callable[[str], None] | None = None
) -> Path:
    """Write the report folder ``out`` atomically; returns the path of ``report.html``.

    Raises
    ------
    fosusp_bringup.fileio.OutputError
        If ``out`` is a file or a foreign non-empty folder, or cannot be created.
    """
    from fosusp_bringup.fileio import atomic_directory
    from fosusp_core import __version__

    step = progress or (lambda _name: None)
    tables, csvs, data = campaign_tables(res)
    dest = Path(out)
    with atomic_directory(dest) as tmp:
        (tmp / "tables").mkdir()
        for name, text in csvs.items():
            (tmp / "tables" / name).write_text(text, encoding="utf-8")
        figs = figures(res, tmp, step)
        intro = _intro(res)
        title = f"{'Run' if is_bag(res.folder) else 'Campaign'} report: {res.name}"
        md = [f"# {title}", "", *intro, ""]
        for _tid, t in tables:
            md += [t.markdown(), ""]
        if res.missing:
            md += [f"Not run: {', '.join(res.missing)}", ""]
        for f in figs:
            md += [f"![{f.caption}]({f.file})", "", f"*{f.caption}*", ""]
        md += ["## Run manifests", ""]
        for r in res.runs:
            md += [f"<details><summary>{r.run_id}</summary>", "", "```yaml"]
            md += [dump_yaml(r.manifest).rstrip(), "```", "", "</details>", ""]
        md += [f"Generated by fosusp {__version__}.", ""]
        (tmp / "report.md").write_text("\n".join(md), encoding="utf-8")
        body = [f"<h1>{html.escape(title)}</h1>"]
        body += [f"<p>{html.escape(p)}</p>" for p in intro]
        for tid, t in tables:
            body.append(t.html(tid))
        if res.missing:
            body.append(f"<p>Not run: {html.escape(', '.join(res.missing))}</p>")
        for f in figs:
            b64 = base64.b64encode((tmp / f.file).read_bytes()).decode("ascii")
            body.append(
                f'<figure><img alt="{html.escape(f.caption)}" src="data:image/png;base64,{b64}">'
                f"<figcaption>{html.escape(f.caption)}</figcaption></figure>"
            )
        body.append(_manifest_html(res))
        body.append(f"<p>Generated by fosusp {html.escape(__version__)}.</p>")
        page = (
            '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(title)}</title><style>{_STYLE}</style>"
            f"<script>{_SCRIPT}</script></head>\n<body>\n" + "\n".join(body) + "\n</body></html>\n"
        )
        (tmp / "report.html").write_text(page, encoding="utf-8")
        step("report.html")
        data.update(name=res.name, reference=res.reference, speeds=res.speeds, suspensions=res.suspensions)
        (tmp / "results.json").write_text(
            json.dumps(_plain(data), indent=1, default=_json_default) + "\n", encoding="utf-8"
        )
    return dest / "report.html"


def _plain(o: Any) -> Any:
    """Nan -> None (strict JSON), recursively."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    return o


def _json_default(o: object) -> Any:
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON: {type(o).__name__}")
