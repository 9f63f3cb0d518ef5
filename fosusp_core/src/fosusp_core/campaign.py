"""Bench campaigns as data: suspension configurations x road x speed x repetitions.

A campaign YAML (``config/campaigns/*.yaml``)::

    name: paper_bench
    reference: passive            # the suspension improvements are measured against
    on_failure: continue          # continue | stop: what a failed run (fault, e-stop, watchdog) does
    suspensions:                  # name -> preset:NAME or a suspension YAML path
      passive: preset:passive
      integer_isd: preset:integer_isd
    road: {type: iso8608, class: C, duration: 12.0, seed: 1}   # duration [s], ramps included
    # ... or several roads, a dimension of the matrix (``road`` and ``roads`` exclude each other):
    # roads:
    #   class_c: {type: iso8608, class: C, duration: 12.0, seed: 1}
    #   bump: {type: bump, height: 0.05, length: 0.3, duration: 4.0, speeds: [10.0]}
    # (a road's own ``speeds`` replace the campaign's for that road)
    band_limit: 20.0              # servo band limit [Hz] (optional)
    speeds: [10.0, 20.0, 30.0]    # vehicle speeds [m/s]
    repetitions: 2                # repetition r runs the road seed seed + r
    bench: {nodes: {...}}         # overrides of the bench configuration's node sections (optional)

:func:`load_campaign` validates it (one line per error: unknown key, speed <= 0, unknown
suspension, duplicate run id ...) into a :class:`Campaign` whose :attr:`Campaign.runs` is the
matrix in run order (suspension-major, so a graph is reconfigured once per suspension; then
road, speed and repetition). Run ids are ``<suspension>_v<speed>_r<repetition>`` with one
``road`` and ``<suspension>_<road>_v<speed>_r<repetition>`` with ``roads``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fosusp_core.errors import FosuspError, YamlError
from fosusp_core.yaml_files import load_yaml_file

__all__ = [
    "CampaignError",
    "CampaignRun",
    "Campaign",
    "campaign_from_dict",
    "load_campaign",
    "road_name",
    "POLICIES",
]

POLICIES = ("continue", "stop")
_KEYS = {
    "name",
    "reference",
    "on_failure",
    "suspensions",
    "road",
    "roads",
    "band_limit",
    "speeds",
    "repetitions",
    "bench",
}
_ROAD_KEYS = {
    "iso8608": {"type", "class", "duration", "seed", "method"},
    "bump": {"type", "height", "length", "lead_in", "duration"},
}
_PRESETS = ("fo_isd", "integer_isd", "passive")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")


class CampaignError(FosuspError, ValueError):
    """A campaign spec is invalid; ``str()`` is one line naming the file, the key and the value."""


@dataclass(frozen=True)
class CampaignRun:
    """One run of the matrix.

    Attributes
    ----------
    run_id : str
        ``<suspension>_v<speed>_r<repetition>`` (one road) or
        ``<suspension>_<road>_v<speed>_r<repetition>`` (``roads``), unique in the campaign.
    suspension : str
        Name of the suspension configuration.
    road : str
        Name of the road (the key under ``roads``; for one ``road``, :func:`road_name` of it).
    suspension_spec : str
        ``preset:NAME`` or the path of its YAML.
    speed : float
        Vehicle speed [m/s].
    repetition : int
        Repetition index (0-based).
    seed : int or None
        Road seed (ISO 8608 roads).
    spec : dict
        The run spec for the actuator node (``road``, ``band_limit``).
    """

    run_id: str
    suspension: str
    suspension_spec: str
    road: str
    speed: float
    repetition: int
    seed: int | None
    spec: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Campaign:
    """A validated campaign (see the module notes)."""

    name: str
    reference: str
    on_failure: str
    suspensions: dict[str, str]
    roads: dict[str, dict[str, Any]]
    speeds: tuple[float, ...]
    repetitions: int
    band_limit: float | None
    bench: dict[str, Any]
    runs: tuple[CampaignRun, ...]
    source: str = "<dict>"

    @property
    def road(self) -> dict[str, Any]:
        """The first road (the only one of a campaign with ``road``)."""
        return next(iter(self.roads.values()))

    @property
    def has_bump(self) -> bool:
        """True if any road is a bump (its runs get peak-to-peak values)."""
        return any(r.get("type") == "bump" for r in self.roads.values())


def road_name(road: Mapping[str, Any]) -> str:
    """The name a campaign's single ``road`` goes by: ``class_C`` (ISO 8608) or ``bump``."""
    if road.get("type", "iso8608") == "iso8608":
        return f"class_{road.get('class', '?')}"
    return str(road.get("type"))


def _fail(source: str, message: str) -> CampaignError:
    return CampaignError(f"{source}: {message}")


def _number(source: str, where: str, value: object, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise _fail(source, f"{where} = {value!r} is not allowed: must be a finite number [{unit}]")
    return float(value)


def _suspension_spec(source: str, name: str, value: object, base: Path) -> str:
    if not isinstance(value, str) or not value:
        raise _fail(source, f"suspensions.{name} = {value!r} is not allowed: must be preset:NAME or a YAML path")
    if value.startswith("preset:"):
        if value.removeprefix("preset:") not in _PRESETS:
            raise _fail(source, f"unknown suspension {value!r} for {name}: presets are {', '.join(_PRESETS)}")
        return value
    path = Path(value)
    if not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise _fail(source, f"unknown suspension {name}: no file {path}")
    return str(path)


def _road(source: str, where: str, road: object) -> dict[str, Any]:
    if not isinstance(road, Mapping):
        raise _fail(source, f"{where} must be a mapping (type, class, duration, seed ...)")
    kind = road.get("type", "iso8608")
    if kind not in _ROAD_KEYS:
        raise _fail(source, f"{where}.type = {kind!r} is not allowed: must be one of {', '.join(_ROAD_KEYS)}")
    for key in road:
        if key not in _ROAD_KEYS[kind]:
            raise _fail(source, f"unknown key {where}.{key!r}; allowed: {', '.join(sorted(_ROAD_KEYS[kind]))}")
    if "duration" not in road or _number(source, f"{where}.duration", road["duration"], "s") <= 0:
        raise _fail(source, f"{where}.duration = {road.get('duration')!r} is not allowed: must be > 0 s")
    seed0 = road.get("seed", 0)
    if isinstance(seed0, bool) or not isinstance(seed0, int) or seed0 < 0:
        raise _fail(source, f"{where}.seed = {seed0!r} is not allowed: must be an integer >= 0")
    return {**road, "type": kind}


def _speeds(source: str, where: str, raw: object) -> tuple[float, ...]:
    if not isinstance(raw, list) or not raw:
        raise _fail(source, f"{where} must be a non-empty list of speeds [m/s]")
    out = tuple(_number(source, f"{where}[{i}]", v, "m/s") for i, v in enumerate(raw))
    for i, v in enumerate(out):
        if v <= 0:
            raise _fail(source, f"{where}[{i}] = {v:g} is not allowed: must be > 0 m/s")
    return out


def _roads(source: str, data: Mapping[str, Any]) -> tuple[dict[str, dict[str, Any]], dict[str, tuple[float, ...]]]:
    """The campaign's roads by name (``road`` or ``roads``), and the speeds of those that give their own."""
    if ("road" in data) == ("roads" in data):
        raise _fail(source, "give either road (one road) or roads (name -> road), not both and not neither")
    road_speeds: dict[str, tuple[float, ...]] = {}
    if "road" in data:
        one = _road(source, "road", data["road"])
        return {road_name(one): one}, road_speeds
    many = data["roads"]
    if not isinstance(many, Mapping) or not many:
        raise _fail(source, "roads must map road names to roads (type, class, duration, seed ...)")
    roads: dict[str, dict[str, Any]] = {}
    for rname, rspec in many.items():
        if not isinstance(rname, str) or not _NAME.fullmatch(rname):
            raise _fail(source, f"road name {rname!r} is not allowed: must be letters, digits, _ or -")
        own = dict(rspec) if isinstance(rspec, Mapping) else rspec
        own_speeds = own.pop("speeds", None) if isinstance(own, dict) else None
        roads[rname] = _road(source, f"roads.{rname}", own)
        if own_speeds is not None:
            road_speeds[rname] = _speeds(source, f"roads.{rname}.speeds", own_speeds)
    return roads, road_speeds


def _run_matrix(
    source: str,
    suspensions: Mapping[str, str],
    roads: Mapping[str, dict[str, Any]],
    road_speeds: Mapping[str, tuple[float, ...]],
    speeds: tuple[float, ...],
    reps: int,
    band_limit: float | None,
    *,
    one_road: bool,
) -> list[CampaignRun]:
    """Every run: suspension x road x speed x repetition, in that order; the ISO seed is the road's + rep."""
    runs: list[CampaignRun] = []
    seen: set[str] = set()
    for sname, sspec in suspensions.items():
        for rname, road in roads.items():
            for speed in road_speeds.get(rname, speeds):
                for rep in range(reps):
                    rid = f"{sname}_v{speed:g}_r{rep}" if one_road else f"{sname}_{rname}_v{speed:g}_r{rep}"
                    if rid in seen:
                        raise _fail(source, f"duplicate run id {rid!r} (a speed, road or suspension is listed twice)")
                    seen.add(rid)
                    rroad: dict[str, Any] = {**road, "speed": speed}
                    seed: int | None = None
                    if road["type"] == "iso8608":
                        seed = int(road.get("seed", 0)) + rep
                        rroad["seed"] = seed
                    spec: dict[str, Any] = {"road": rroad}
                    if band_limit is not None:
                        spec["band_limit"] = band_limit
                    runs.append(CampaignRun(rid, sname, sspec, rname, speed, rep, seed, spec))
    return runs


def campaign_from_dict(data: object, *, source: str = "<dict>", base: Path | None = None) -> Campaign:
    """Validate a campaign mapping (see the module notes).

    Parameters
    ----------
    data : mapping
        The parsed YAML.
    source : str
        Where it came from, for messages.
    base : Path, optional
        Folder relative suspension paths are resolved against (default the working directory).

    Raises
    ------
    CampaignError
        One line: the first problem found.
    """
    root = base if base is not None else Path.cwd()
    if not isinstance(data, Mapping):
        raise _fail(source, "expected a mapping (name, suspensions, road, speeds, ...)")
    for key in data:
        if key not in _KEYS:
            raise _fail(source, f"unknown key {key!r}; allowed: {', '.join(sorted(_KEYS))}")
    for key in ("name", "suspensions", "speeds"):
        if key not in data:
            raise _fail(source, f"missing key {key!r}")
    name = data["name"]
    if not isinstance(name, str) or not name.strip() or "/" in name:
        raise _fail(source, f"name = {name!r} is not allowed: must be a plain non-empty name")
    sus = data["suspensions"]
    if not isinstance(sus, Mapping) or not sus:
        raise _fail(source, "suspensions must map names to preset:NAME or a suspension YAML path")
    suspensions = {str(k): _suspension_spec(source, str(k), v, root) for k, v in sus.items()}
    reference = data.get("reference", next(iter(suspensions)))
    if reference not in suspensions:
        raise _fail(source, f"unknown suspension {reference!r} as reference; suspensions: {', '.join(suspensions)}")
    policy = data.get("on_failure", "continue")
    if policy not in POLICIES:
        raise _fail(source, f"on_failure = {policy!r} is not allowed: must be one of {', '.join(POLICIES)}")
    roads, road_speeds = _roads(source, data)
    speeds = _speeds(source, "speeds", data["speeds"])
    reps = data.get("repetitions", 1)
    if isinstance(reps, bool) or not isinstance(reps, int) or not 1 <= reps <= 1000:
        raise _fail(source, f"repetitions = {reps!r} is not allowed: must be an integer 1 .. 1000")
    band = data.get("band_limit")
    band_limit = None if band is None else _number(source, "band_limit", band, "Hz")
    if band_limit is not None and band_limit <= 0:
        raise _fail(source, f"band_limit = {band_limit:g} is not allowed: must be > 0 Hz")
    bench = data.get("bench", {}) or {}
    if not isinstance(bench, Mapping) or set(bench) - {"nodes"}:
        raise _fail(source, "bench may hold only 'nodes' (overrides of the bench configuration's node sections)")
    one_road = "road" in data
    runs = _run_matrix(source, suspensions, roads, road_speeds, speeds, reps, band_limit, one_road=one_road)
    return Campaign(
        name=name,
        reference=str(reference),
        on_failure=str(policy),
        suspensions=suspensions,
        roads=roads,
        # Every speed of the matrix, the campaign's first, then those only some road runs at.
        speeds=tuple(dict.fromkeys([*speeds, *(v for vs in road_speeds.values() for v in vs)])),
        repetitions=reps,
        band_limit=band_limit,
        bench={k: v for k, v in bench.items()},
        runs=tuple(runs),
        source=source,
    )


def load_campaign(path: str | Path, *, base: Path | None = None) -> Campaign:
    """Read and validate a campaign YAML (:func:`fosusp_core.yaml_files.load_yaml_file`).

    Raises
    ------
    CampaignError
        One line naming the file (and the line): unreadable, not YAML, a duplicate key, a
        value YAML 1.1 reads otherwise, or invalid.
    """
    p = Path(path)
    try:
        data = load_yaml_file(p)
    except YamlError as err:
        raise CampaignError(str(err)) from err
    return campaign_from_dict(data, source=str(p), base=base)
