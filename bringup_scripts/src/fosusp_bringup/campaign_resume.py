"""What ``fosusp campaign run --resume`` keeps of a campaign folder, and when it refuses.

A resumed campaign keeps its completed runs and plays the others, so a completed run must be the
run the campaign plans now under its id: otherwise the report pools two different roads, struts
or benches under one name. :func:`plan_resume` compares every completed run of the index with the
campaign as it is now, on what the run was played with (its :func:`planned_identity`):

- the run spec as given to the actuator (the road with its type, class or height, seed, duration,
  speed and ramps; the band limit), which the index keeps as ``run_spec`` (an older index, without
  it: the road the run's manifest keeps under ``extra.road``);
- the suspension, by the SHA-256 of its file as the run's manifest recorded it
  (:func:`fosusp_bringup.bag_suspension.suspension_record`), or its preset's name;
- the bench configuration's SHA-256 (``bench_config_sha256`` of the manifest) and the campaign's
  own ``bench:`` overrides (``bench_overrides`` of the index; not compared for an older index).

Any difference refuses the resume (:class:`ResumeError`, one line: the runs, what differs, what
to do) before anything is written. A failed or stopped run is played again as the campaign plans
it now, so it is not compared; its entry keeps how each earlier attempt ended (``attempts``,
:func:`with_attempts`), and the command says it is played again (:func:`replayed_line`). A
recorded run the campaign no longer plans (a speed or a repetition taken out) is moved to the
index's ``not_planned``: the report, which reads the index's ``runs``, leaves it out, and its bag
stays. Planned again, it comes back from there, under the same comparison.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fosusp_core.errors import FosuspError

from fosusp_bringup.bag_suspension import suspension_record

if TYPE_CHECKING:
    from fosusp_core.campaign import Campaign, CampaignRun

__all__ = [
    "ResumeError",
    "ResumePlan",
    "planned_identity",
    "recorded_identity",
    "differences",
    "plan_resume",
    "ATTEMPT_KEYS",
    "with_attempts",
    "replayed_line",
]

_SHOWN = 3
"""Run ids a message names before it gives only their count."""


class ResumeError(FosuspError, ValueError):
    """A campaign folder's runs were recorded otherwise than the campaign plans them now; one line."""


@dataclass(frozen=True, kw_only=True)
class ResumePlan:
    """What a resumed campaign's index holds before its first run.

    Attributes
    ----------
    runs : dict
        The recorded runs the campaign plans now, by run id (the index's ``runs``).
    not_planned : dict
        The recorded runs it no longer plans (the index's ``not_planned``).
    kept : tuple of str
        The completed runs among ``runs``: they are not played again.
    """

    runs: dict[str, Any]
    not_planned: dict[str, Any]
    kept: tuple[str, ...]


def _suspension_id(record: Mapping[str, Any]) -> str | None:
    """``sha256:<hex>`` of a suspension file, ``preset:NAME``, ``file:<path>`` of an unreadable one."""
    sha = record.get("sha256")
    if isinstance(sha, str) and sha:
        return f"sha256:{sha}"
    spec = record.get("spec")
    if not isinstance(spec, str) or not spec:
        return None
    return spec if spec.startswith("preset:") else f"file:{spec}"


def _plain(value: dict[str, Any]) -> dict[str, Any]:
    """``value`` as it reads back from the JSON index (tuples become lists)."""
    out: dict[str, Any] = json.loads(json.dumps(value))
    return out


def planned_identity(
    run: CampaignRun, *, suspension: Mapping[str, Any], bench_sha: str, bench: Mapping[str, Any]
) -> dict[str, Any]:
    """What a run of the campaign is played with, as :func:`recorded_identity` reads it back.

    Parameters
    ----------
    run : CampaignRun
        The run as the campaign plans it (:class:`fosusp_core.campaign.CampaignRun`).
    suspension : mapping
        Its suspension's manifest entry now (:func:`~fosusp_bringup.bag_suspension.suspension_record`).
    bench_sha : str
        SHA-256 of the bench configuration.
    bench : mapping
        The campaign's ``bench:`` overrides.

    Returns
    -------
    dict
        ``run_spec``, ``suspension``, ``bench_config_sha256`` and ``bench_overrides``.

    Examples
    --------
    >>> from fosusp_core.campaign import CampaignRun
    >>> run = CampaignRun("p_v20_r0", "p", "preset:passive", "class_C", 20.0, 0, 1, {"road": {"seed": 1}})
    >>> planned_identity(run, suspension={"spec": "preset:passive"}, bench_sha="ab", bench={})["suspension"]
    'preset:passive'
    """
    return _plain(
        {
            "run_spec": run.spec,
            "suspension": _suspension_id(suspension),
            "bench_config_sha256": bench_sha,
            "bench_overrides": dict(bench),
        }
    )


def recorded_identity(entry: Mapping[str, Any]) -> dict[str, Any]:
    """What a run of a campaign index was played with, as far as its entry and manifest say.

    A key the entry does not hold (an index written before it was kept) is left out, and so not
    compared; the run spec then is the road its manifest keeps (``extra.road``).

    Parameters
    ----------
    entry : mapping
        The run's entry in ``campaign.json`` (with its bag's ``manifest``).

    Returns
    -------
    dict
        Those of ``run_spec``, ``suspension``, ``bench_config_sha256`` and ``bench_overrides`` it holds.

    Examples
    --------
    >>> recorded_identity({"manifest": {"extra": {"road": {"seed": 3}}, "bench_config_sha256": "ab"}})
    {'run_spec': {'road': {'seed': 3}}, 'bench_config_sha256': 'ab'}
    """
    manifest = _mapping(entry.get("manifest"))
    out: dict[str, Any] = {}
    spec = _mapping(entry.get("run_spec"))
    if not spec:
        road = _mapping(_mapping(manifest.get("extra")).get("road"))
        spec = {"road": dict(road)} if road else {}
    if spec:
        out["run_spec"] = dict(spec)
    sus = _suspension_id(_mapping(manifest.get("suspension")))
    if sus is not None:
        out["suspension"] = sus
    if isinstance(manifest.get("bench_config_sha256"), str):
        out["bench_config_sha256"] = manifest["bench_config_sha256"]
    if isinstance(entry.get("bench_overrides"), Mapping):
        out["bench_overrides"] = dict(entry["bench_overrides"])
    return out


def _mapping(value: object) -> Mapping[str, Any]:
    return value if isinstance(value, Mapping) else {}


_MISSING = object()


def _flat(value: Any, prefix: str) -> dict[str, Any]:
    """A nested mapping as ``{dotted.key: leaf}`` (a leaf at the top is under ``prefix``)."""
    if not isinstance(value, Mapping):
        return {prefix: value}
    out: dict[str, Any] = {}
    for k, v in value.items():
        out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def differences(recorded: Mapping[str, Any], planned: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """``(key, recorded, now)`` for each value that differs, keys as the campaign file names them.

    Only what ``recorded`` holds is compared; within it, a key on one side only differs. For a
    run spec known only by its road (an older index), only the road is compared.

    Examples
    --------
    >>> differences({"run_spec": {"road": {"seed": 11}}}, {"run_spec": {"road": {"seed": 12}, "band_limit": 15.0}})
    [('road.seed', 11, 12)]
    """
    out: list[tuple[str, Any, Any]] = []
    for part, prefix in (
        ("run_spec", ""),
        ("suspension", "suspension"),
        ("bench_config_sha256", "bench config"),
        ("bench_overrides", "bench"),
    ):
        if part not in recorded:
            continue
        now = planned.get(part)
        if part == "run_spec" and set(recorded[part]) == {"road"} and isinstance(now, Mapping):
            now = {"road": now.get("road")}
        was, is_ = _flat(recorded[part], prefix), _flat(now, prefix)
        for key in dict.fromkeys([*was, *is_]):
            a, b = was.get(key, _MISSING), is_.get(key, _MISSING)
            if a != b:
                out.append((key, a, b))
    return out


def _show(value: Any) -> str:
    if value is _MISSING:
        return "absent"
    if isinstance(value, str) and value.startswith("sha256:"):
        return value[: len("sha256:") + 12]
    if isinstance(value, str) and len(value) == 64 and all(c in "0123456789abcdef" for c in value):
        return f"sha256:{value[:12]}"
    return repr(value)


def _ids(run_ids: Sequence[str]) -> str:
    shown = ", ".join(run_ids[:_SHOWN])
    return shown if len(run_ids) <= _SHOWN else f"{shown} and {len(run_ids) - _SHOWN} more"


@dataclass(frozen=True, kw_only=True)
class _Files:
    """The files a difference is undone in."""

    index: Path
    campaign: Path
    bench_config: Path


def _refusal(changed: Sequence[tuple[CampaignRun, list[tuple[str, Any, Any]]]], files: _Files) -> str:
    """The one line that refuses the resume: which runs, what differs, what to do."""
    first: dict[str, str] = {}
    restore: dict[str, None] = {}
    for run, diffs in changed:
        for key, was, now in diffs:
            name = f"suspension {run.suspension}" if key == "suspension" else key
            drive = run.spec["road"].get("path") if key == "road.sha256" else None
            if drive is not None:
                name = f"drive file {drive}"  # its bytes changed, not the campaign file
            first.setdefault(name, f"{name} {_show(was)} recorded, {_show(now)} now")
            if key == "bench config":
                restore[str(files.bench_config)] = None
            elif key == "suspension" and not run.suspension_spec.startswith("preset:"):
                restore[run.suspension_spec] = None
            elif drive is not None:
                restore[str(drive)] = None
            else:
                restore[str(files.campaign)] = None
    n = len(changed)
    runs = _ids([run.run_id for run, _ in changed])
    return (
        f"{files.index}: {n} completed run{'s' if n != 1 else ''} ({runs}) "
        f"{'differ' if n != 1 else 'differs'} from what {files.campaign} plans now: {'; '.join(first.values())}; "
        f"run the changed campaign into another --out, or restore {' and '.join(restore)}"
    )


def plan_resume(
    index: Mapping[str, Any],
    campaign: Campaign,
    *,
    bench_sha: str,
    campaign_file: Path,
    bench_config: Path,
    index_path: Path,
) -> ResumePlan:
    """Check the recorded runs of ``index`` against ``campaign`` as it is now (see the module notes).

    Parameters
    ----------
    index : mapping
        The campaign index already in the folder (``campaign.json``; empty for a new campaign).
    campaign : Campaign
        The campaign as its file is now (:class:`fosusp_core.campaign.Campaign`).
    bench_sha : str
        SHA-256 of the bench configuration now.
    campaign_file, bench_config, index_path : Path
        The campaign file, the bench configuration and the index, for the message.

    Returns
    -------
    ResumePlan
        The runs to keep in the index's ``runs``, those moved to ``not_planned``, the completed ones.

    Raises
    ------
    ResumeError
        One line: a completed run was played otherwise than the campaign plans it now.
    """
    old_runs = dict(index.get("runs") or {})
    old_not = dict(index.get("not_planned") or {})
    recorded = {**old_not, **old_runs}
    planned = {r.run_id: r for r in campaign.runs}
    records = {spec: suspension_record(spec) for spec in dict.fromkeys(r.suspension_spec for r in campaign.runs)}
    changed: list[tuple[CampaignRun, list[tuple[str, Any, Any]]]] = []
    for rid, entry in recorded.items():
        run = planned.get(rid)
        if run is None or not isinstance(entry, Mapping) or entry.get("status") != "completed":
            continue
        now = planned_identity(run, suspension=records[run.suspension_spec], bench_sha=bench_sha, bench=campaign.bench)
        diffs = differences(recorded_identity(entry), now)
        if diffs:
            changed.append((run, diffs))
    if changed:
        raise ResumeError(
            _refusal(changed, _Files(index=index_path, campaign=campaign_file, bench_config=bench_config))
        )
    runs = {rid: e for rid, e in old_runs.items() if rid in planned}
    runs.update({rid: e for rid, e in old_not.items() if rid in planned and rid not in runs})
    kept = tuple(rid for rid, e in runs.items() if isinstance(e, Mapping) and e.get("status") == "completed")
    not_planned = {rid: e for rid, e in recorded.items() if rid not in planned}
    return ResumePlan(runs=runs, not_planned=not_planned, kept=kept)


ATTEMPT_KEYS = ("status", "outcome", "cause", "finished_at")
"""What the index keeps of each attempt at a run (``runs.<id>.attempts``); and ``failure``, the
kind of a graph failure the run ended under, where there was one."""


def _attempt(entry: Mapping[str, Any]) -> dict[str, Any]:
    kept = {k: entry.get(k) for k in ATTEMPT_KEYS}
    if "failure" in entry:  # the graph failed under it: the failure's kind (GraphFailure's label)
        kept["failure"] = entry["failure"]
    return kept


def with_attempts(previous: object, entry: dict[str, Any]) -> dict[str, Any]:
    """A run's new index entry with its ``attempts``: every earlier one's end, then its own.

    Parameters
    ----------
    previous : mapping or None
        The run's entry before this attempt (``None`` for its first). An entry written before
        attempts were kept is one attempt.
    entry : dict
        The entry of this attempt.

    Returns
    -------
    dict
        ``entry`` with ``attempts``, a list of ``{status, outcome, cause, finished_at}`` (and
        ``failure`` for a run the graph failed under), oldest first.

    Examples
    --------
    >>> was = {"status": "stopped", "outcome": "stopped", "cause": "stop_request", "finished_at": "t1"}
    >>> now = {"status": "completed", "outcome": "finished", "cause": "none", "finished_at": "t2"}
    >>> [a["status"] for a in with_attempts(was, now)["attempts"]]
    ['stopped', 'completed']
    """
    earlier: list[Any] = []
    if isinstance(previous, Mapping):
        kept = previous.get("attempts")
        earlier = list(kept) if isinstance(kept, list) and kept else [_attempt(previous)]
    return {**entry, "attempts": [*earlier, _attempt(entry)]}


def replayed_line(run_id: str, entry: Mapping[str, Any], *, bag: bool = True) -> str:
    """The line that says a failed or stopped run is played again, how it ended before, and
    (with ``bag``: it left one) that its bag is replaced.

    Examples
    --------
    >>> was = {"status": "stopped", "outcome": "stopped", "cause": "stop_request", "finished_at": "2026-12-25T03:10:02"}
    >>> replayed_line("p_v20_r0", was)
    'run p_v20_r0 is played again: it was stopped (stop_request) at 2026-12-25T03:10:02; its bag is replaced'
    """
    status = str(entry.get("status"))
    parts = [] if status == "stopped" else [str(entry.get("outcome"))]  # a stop's outcome is its status
    if entry.get("cause") not in (None, "", "none"):
        parts.append(str(entry["cause"]))
    verb = {"stopped": "was stopped", "failed": "failed"}.get(status, f"ended {status}")
    how = f"{verb} ({', '.join(parts)})" if parts else verb
    when = f" at {entry['finished_at']}" if entry.get("finished_at") else ""
    return f"run {run_id} is played again: it {how}{when}" + ("; its bag is replaced" if bag else "")
