"""Parameter studies as data: grids, lists and seeded random draws over a suspension.

A study names a base suspension (a preset, a suspension YAML or an inline mapping), the
parameters to vary, the road and the objectives. It expands into points; each point is a pure
function of (study, point parameters), so its result does not depend on which executor computed
it, in which chunk or in which order. Results are a tidy table, one row per point, keyed by a
per-point hash that folds in the study's hash (the suspension, road and objectives, not the
ranges): a re-run reuses every point already in the results file and computes only the rest,
and a finer grid reuses the points it shares with a coarser one.

Study file (YAML, every number SI)::

    name: k_c_grid
    base: fo_isd                 # preset, suspension YAML (relative to this file) or a mapping
    road: {class: C, speed: 20.0}            # ISO 8608 class, speed [m/s]
    parameters:                  # Cartesian product, first parameter outermost
      k: {lo: 12000.0, hi: 80000.0, num: 50}             # grid, scale lin (default) or log
      network.R1: {lo: 0.01, hi: 1000.0, num: 61, scale: log}
      inerter.b: {values: [0.0, 10.0, 20.0]}             # a list
      network.Ca: {random: uniform, tol: 0.05}           # random: nominal x (1 +- 5 %)
    samples: 1000                # random draws (needed with random parameters)
    seed: 1                      # seed of the draws
    objectives: [rms_exact, {name: peaks, indices: [body_acc]}]

Parameter names are dotted paths into the suspension (:func:`known_parameters`): ``ms``,
``mu``, ``kt``, ``k``, ``c``, ``inerter.b``, ``inerter.Ke``, ``inerter.Rm``, ``network.<element>``
for each element of the network (``network.R1``, ``network.Ca``, ...), ``network.a`` and
``network.b`` for the orders of the fractional capacitor and inductor, and ``road.speed``.

Random parameters: ``uniform`` (``lo``/``hi``, or ``tol``: nominal x (1 +- tol)),
``loguniform`` (``lo``/``hi`` > 0) and ``normal`` (``mean``, default the nominal value, and
``std``, or ``tol`` = 3 sigma relative to the nominal value). Draws are made once, in the
parent, each parameter from its own stream ``numpy.random.default_rng([seed, hash(name)])``:
more ``samples`` keep the earlier draws, and another parameter leaves them alone, so both
reuse cached points. With grid parameters as well, every grid point sees the same ``samples``
draws (common random numbers).

Objectives (:data:`OBJECTIVES`): ``rms_exact`` (RMS by exact PSD integration), ``peaks`` (LF/HF
gain peaks), ``rms_time`` (RMS of a time-domain run on a seeded road) and ``bump_ptp``
(peak-to-peak over a 1 - cos bump), each for any of the three indices.

Examples
--------
>>> from fosusp_core.executors import InProcessExecutor
>>> study = study_from_dict({"base": "fo_isd", "parameters": {"k": {"lo": 4e4, "hi": 6e4, "num": 3}}})
>>> result = run_study(study, executor=InProcessExecutor())
>>> result.n_points, result.column("k").tolist()
(3, [40000.0, 50000.0, 60000.0])
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import importlib
import io
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Protocol

import numpy as np

from fosusp_core import quarter_car, simulate
from fosusp_core.errors import ParameterError, UnknownKeyError
from fosusp_core.executors import Executor, ProcessPool
from fosusp_core.fotf import FOTF
from fosusp_core.inerter import MechatronicInerter
from fosusp_core.networks import (
    Capacitor,
    Element,
    FracCapacitor,
    FracInductor,
    Inductor,
    Network,
    Parallel,
    Resistor,
    Series,
)
from fosusp_core.quarter_car import GAIN_UNITS, INDICES, UNITS, QuarterCar
from fosusp_core.road import iso_level

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "FORMAT_VERSION",
    "Grid",
    "Values",
    "Random",
    "Bounds",
    "Parameter",
    "Objective",
    "OBJECTIVES",
    "available_objectives",
    "Study",
    "PointSet",
    "ChunkTask",
    "ResultTable",
    "SweepResult",
    "ResultStore",
    "MemoryStore",
    "ParquetStore",
    "CsvStore",
    "store_for",
    "Progress",
    "known_parameters",
    "parameter_value",
    "parameter_unit",
    "apply_parameters",
    "load_study",
    "study_from_dict",
    "study_hash",
    "evaluate_chunk",
    "evaluate_point",
    "run_study",
]

FORMAT_VERSION = 1
"""Version of the point-hash recipe; bumping it invalidates every cached result."""

Purpose = Literal["sweep", "optimize", "tolerance"]
_BOUNDS_ONLY = "given (>= 2): a sweep grid needs a number of points; lo/hi alone are the bounds of `fosusp optimize`"


# ---------------------------------------------------------------------------- parameter specs
@dataclass(frozen=True)
class Grid:
    """``num`` points from ``lo`` to ``hi`` (both included), evenly spaced or log-spaced.

    Parameters
    ----------
    name : str
        Dotted parameter name (e.g. ``"network.R1"``).
    lo, hi : float
        Range ends, ``lo < hi``, in the parameter's unit; both > 0 for ``scale="log"``.
    num : int
        Number of points, >= 2.
    scale : {"lin", "log"}
        Spacing.
    """

    name: str
    lo: float
    hi: float
    num: int
    scale: Literal["lin", "log"] = "lin"

    def values(self) -> NDArray[np.float64]:
        """The grid values, ``lo`` and ``hi`` exact."""
        if self.scale == "log":
            v = np.logspace(math.log10(self.lo), math.log10(self.hi), self.num)
        else:
            v = np.linspace(self.lo, self.hi, self.num)
        v[0], v[-1] = self.lo, self.hi  # logspace rounds the ends; the baseline marks need them exact
        return v


@dataclass(frozen=True)
class Values:
    """An explicit list of values."""

    name: str
    values_: tuple[float, ...]

    def values(self) -> NDArray[np.float64]:
        """The listed values, in the order given."""
        return np.asarray(self.values_, dtype=float)


@dataclass(frozen=True)
class Random:
    """A seeded random draw: ``uniform``/``loguniform`` on ``[lo, hi]`` or ``normal(mean, std)``.

    ``tol`` records a relative tolerance the bounds or ``std`` were derived from (for reports).
    """

    name: str
    dist: Literal["uniform", "loguniform", "normal"]
    lo: float = math.nan
    hi: float = math.nan
    mean: float = math.nan
    std: float = math.nan
    tol: float | None = None

    def draw(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """``n`` draws from ``rng``."""
        if self.dist == "uniform":
            return rng.uniform(self.lo, self.hi, n)
        if self.dist == "loguniform":
            return np.exp(rng.uniform(math.log(self.lo), math.log(self.hi), n))
        return rng.normal(self.mean, self.std, n)

    def describe(self) -> str:
        """One-line summary, e.g. ``uniform +-1 %``."""
        if self.tol is not None:
            spread = f"+-{100 * self.tol:g} %" + (" (3 sigma)" if self.dist == "normal" else "")
            return f"{self.dist} {spread}"
        if self.dist == "normal":
            return f"normal mean {self.mean:g} std {self.std:g}"
        return f"{self.dist} [{self.lo:g}, {self.hi:g}]"


@dataclass(frozen=True)
class Bounds:
    """A range without points: the search box of ``fosusp optimize``."""

    name: str
    lo: float
    hi: float
    scale: Literal["lin", "log"] = "lin"


Parameter = Grid | Values | Random | Bounds


# ---------------------------------------------------------------------------- objectives
@dataclass(frozen=True)
class _ObjectiveKind:
    columns: Callable[[str], tuple[tuple[str, str], ...]]  # index -> ((column, unit), ...)
    options: Mapping[str, type]
    needs: str | None  # a function of fosusp_core.simulate this objective calls, if any


def _rms_columns(index: str) -> tuple[tuple[str, str], ...]:
    return ((f"{index}_rms", UNITS[index]),)


def _peak_columns(index: str) -> tuple[tuple[str, str], ...]:
    g = GAIN_UNITS[index]
    return ((f"{index}_lf_gain", g), (f"{index}_lf_hz", "Hz"), (f"{index}_hf_gain", g), (f"{index}_hf_hz", "Hz"))


def _rms_time_columns(index: str) -> tuple[tuple[str, str], ...]:
    return ((f"{index}_rms_time", UNITS[index]),)


def _ptp_columns(index: str) -> tuple[tuple[str, str], ...]:
    return ((f"{index}_ptp", UNITS[index]),)


OBJECTIVES: Mapping[str, _ObjectiveKind] = {
    "rms_exact": _ObjectiveKind(_rms_columns, {"f_lo": float, "f_hi": float, "points": int}, None),
    "peaks": _ObjectiveKind(
        _peak_columns, {"split_hz": float, "f_max_hz": float, "f_min_hz": float, "points": int}, None
    ),
    "rms_time": _ObjectiveKind(
        _rms_time_columns,
        {"duration": float, "fs": float, "seed": int, "road_method": str, "method": str, "discard": float},
        "rms_time",
    ),
    "bump_ptp": _ObjectiveKind(
        _ptp_columns,
        {"height": float, "length": float, "speed": float, "fs": float, "method": str, "tail": float},
        "bump_ptp",
    ),
}
"""Every objective fosusp knows, with its options; see :func:`available_objectives`."""

_RMS_TIME_DEFAULTS: Mapping[str, Any] = {"duration": 60.0, "fs": 1000.0, "seed": 0, "discard": 5.0}


def available_objectives() -> list[str]:
    """The objectives this build can evaluate (``rms_time``/``bump_ptp`` need the simulator)."""
    return sorted(n for n, k in OBJECTIVES.items() if k.needs is None or hasattr(simulate, k.needs))


@dataclass(frozen=True)
class Objective:
    """One objective of a study.

    Parameters
    ----------
    name : str
        A key of :data:`OBJECTIVES`.
    indices : tuple of str
        Which of ``body_acc``, ``working_space``, ``tyre_load`` (default all three).
    options : tuple of (str, value)
        Options of the objective (e.g. ``("split_hz", 4.0)`` for ``peaks``), sorted by name.
    """

    name: str
    indices: tuple[str, ...] = INDICES
    options: tuple[tuple[str, float | int | str], ...] = ()

    def columns(self) -> list[tuple[str, str]]:
        """Result columns and their units, in table order."""
        kind = OBJECTIVES[self.name]
        return [col for idx in INDICES if idx in self.indices for col in kind.columns(idx)]

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "indices": list(self.indices), "options": dict(self.options)}


# ---------------------------------------------------------------------------- suspension paths
_TOP = ("ms", "mu", "kt", "k", "c")
_TOP_UNITS: Mapping[str, str] = {"ms": "kg", "mu": "kg", "kt": "N/m", "k": "N/m", "c": "N s/m"}
_INERTER_UNITS: Mapping[str, str] = {"b": "kg", "Ke": "N s m^-1 S^-1", "Rm": "ohm"}
_ORDER_ALIASES: Mapping[str, type] = {"a": FracCapacitor, "b": FracInductor}


def _network(car: QuarterCar) -> Network | None:
    if car.inerter is None or not isinstance(car.inerter.network, Network):
        return None
    return car.inerter.network


def _element_fields(e: Element) -> dict[str, tuple[str, str]]:
    """``suffix -> (dataclass field, unit)`` for one element: its value and, if fractional, order."""
    if isinstance(e, Resistor):
        return {"": ("R", "ohm")}
    if isinstance(e, Capacitor):
        return {"": ("C", "F")}
    if isinstance(e, Inductor):
        return {"": ("L", "H")}
    if isinstance(e, FracCapacitor):
        return {"": ("C", "F s^(a-1)"), ".order": ("order", "-")}
    if isinstance(e, FracInductor):
        return {"": ("L", "H s^(1-b)"), ".order": ("order", "-")}
    return {}


def _network_paths(net: Network) -> dict[str, tuple[str, str, str]]:
    """``dotted name -> (element name, field, unit)`` for every settable network value."""
    out: dict[str, tuple[str, str, str]] = {}
    elements = list(net.elements())
    for e in elements:
        for suffix, (fld, unit) in _element_fields(e).items():
            out[f"network.{e.name}{suffix}"] = (e.name, fld, unit)
    for alias, kind in _ORDER_ALIASES.items():
        hits = [e for e in elements if isinstance(e, kind)]
        # The paper writes the orders as a and b; with one element of each kind that is unambiguous.
        if len(hits) == 1 and f"network.{alias}" not in out:
            out[f"network.{alias}"] = (hits[0].name, "order", "-")
    return out


def known_parameters(car: QuarterCar) -> list[str]:
    """Every parameter name a study may vary on ``car``, e.g. ``["c", "inerter.b", "k", ...]``.

    Examples
    --------
    >>> "network.R1" in known_parameters(quarter_car.fo_isd())
    True
    """
    names = [*_TOP, "road.speed"]
    if car.inerter is not None:
        names += [f"inerter.{n}" for n in _INERTER_UNITS]
    net = _network(car)
    if net is not None:
        names += list(_network_paths(net))
    return sorted(names)


def _unknown(car: QuarterCar, name: str) -> UnknownKeyError:
    return UnknownKeyError("study parameters", name, known_parameters(car))


def parameter_unit(car: QuarterCar, name: str) -> str:
    """Unit of a parameter, e.g. ``"N/m"`` for ``k``.

    Raises
    ------
    UnknownKeyError
        If ``name`` is not one of :func:`known_parameters`.
    """
    if name in _TOP_UNITS:
        return _TOP_UNITS[name]
    if name == "road.speed":
        return "m/s"
    if name.startswith("inerter.") and car.inerter is not None and name[8:] in _INERTER_UNITS:
        return _INERTER_UNITS[name[8:]]
    net = _network(car)
    paths = _network_paths(net) if net is not None else {}
    if name in paths:
        return paths[name][2]
    raise _unknown(car, name)


def parameter_value(car: QuarterCar, name: str, *, speed: float = math.nan) -> float:
    """Current value of a parameter on ``car`` (``road.speed`` returns ``speed``).

    Raises
    ------
    UnknownKeyError
        If ``name`` is not one of :func:`known_parameters`.
    """
    if name in _TOP:
        return float(getattr(car, name))
    if name == "road.speed":
        return float(speed)
    if name.startswith("inerter.") and car.inerter is not None and name[8:] in _INERTER_UNITS:
        return float(getattr(car.inerter, name[8:]))
    net = _network(car)
    paths = _network_paths(net) if net is not None else {}
    if name in paths:
        el, fld, _ = paths[name]
        element = next(e for e in net.elements() if e.name == el) if net is not None else None
        return float(getattr(element, fld))
    raise _unknown(car, name)


def _rewrite(net: Network, changes: Mapping[str, Mapping[str, float]]) -> Network:
    if isinstance(net, Element):
        upd = changes.get(net.name)
        return dataclasses.replace(net, **upd) if upd else net  # type: ignore[type-var]
    if isinstance(net, (Series, Parallel)):
        return type(net)(tuple(_rewrite(p, changes) for p in net.parts))
    return net


def apply_parameters(car: QuarterCar, changes: Mapping[str, float]) -> QuarterCar:
    """A validated copy of ``car`` with the named parameters set (``road.speed`` is ignored).

    Parameters
    ----------
    car : QuarterCar
        The base suspension.
    changes : mapping of str to float
        Dotted parameter names (:func:`known_parameters`) and their new values, in SI units.

    Returns
    -------
    QuarterCar
        The changed copy (``car`` itself when nothing changes).

    Raises
    ------
    UnknownKeyError
        For a name that is not a parameter of ``car``.
    ParameterError
        For a value outside the parameter's range (from the constructors).

    Examples
    --------
    >>> car = apply_parameters(quarter_car.fo_isd(), {"k": 40000.0, "network.R1": 10.0})
    >>> car.k, parameter_value(car, "network.R1")
    (40000.0, 10.0)
    """
    top: dict[str, float] = {}
    inerter: dict[str, float] = {}
    network: dict[str, dict[str, float]] = {}
    paths: dict[str, tuple[str, str, str]] | None = None
    for name, value in changes.items():
        v = float(value)
        if name in _TOP:
            top[name] = v
        elif name == "road.speed":
            continue
        elif name.startswith("inerter.") and car.inerter is not None and name[8:] in _INERTER_UNITS:
            inerter[name[8:]] = v
        else:
            if paths is None:
                net = _network(car)
                paths = _network_paths(net) if net is not None else {}
            if name not in paths:
                raise _unknown(car, name)
            el, fld, _ = paths[name]
            network.setdefault(el, {})[fld] = v
    if not (top or inerter or network):
        return car
    new_inerter = car.inerter
    if new_inerter is not None and (inerter or network):
        net = _network(car)
        if network and net is not None:
            inerter["network"] = _rewrite(net, network)  # type: ignore[assignment]
        new_inerter = dataclasses.replace(new_inerter, **inerter)  # type: ignore[arg-type]
    return car.with_(**top, inerter=new_inerter)


# ---------------------------------------------------------------------------- the study
@dataclass(frozen=True, eq=False)
class Study:
    """A parameter study: base suspension, parameters, road, objectives.

    Build one with :func:`load_study` (a YAML file) or :func:`study_from_dict`.

    Parameters
    ----------
    name : str
        Label, also the stem of the results file.
    base : mapping
        The base suspension in :func:`fosusp_core.quarter_car.from_dict` form (self-contained:
        a suspension file named by the study is read into it), so workers need no files.
    road_class : str
        ISO 8608 class ``"A"`` .. ``"H"``.
    speed : float
        Vehicle speed [m/s] (unless ``road.speed`` is a parameter).
    parameters : tuple of Parameter
        Grids and lists (Cartesian product, first outermost) and random draws.
    objectives : tuple of Objective
        What to compute per point.
    samples : int
        Number of random draws (0 without random parameters).
    seed : int
        Seed of the random draws.
    chunk_size : int or None
        Points per task (``None``: chosen from the number of points and workers).
    sections : mapping
        Other top-level sections (``optimize``, ``tolerance``), as parsed, for :mod:`fosusp_core.design`.
    source : Path or None
        The study file, if it came from one.
    description : str
        Free text.
    """

    name: str
    base: Mapping[str, Any]
    road_class: str = "C"
    speed: float = 20.0
    parameters: tuple[Parameter, ...] = ()
    objectives: tuple[Objective, ...] = (Objective("rms_exact"),)
    samples: int = 0
    seed: int = 0
    chunk_size: int | None = None
    sections: Mapping[str, Any] = field(default_factory=dict)
    source: Path | None = None
    description: str = ""

    def base_car(self) -> QuarterCar:
        """The base suspension."""
        return quarter_car.from_dict(self.base)

    def names(self) -> tuple[str, ...]:
        """Parameter names, in table order."""
        return tuple(p.name for p in self.parameters)

    def value_columns(self) -> list[tuple[str, str]]:
        """Objective columns and their units, in table order."""
        return [c for o in self.objectives for c in o.columns()]

    def units(self) -> dict[str, str]:
        """Unit of every column of the results table."""
        car = self.base_car()
        out = {n: parameter_unit(car, n) for n in self.names()}
        out.update(dict(self.value_columns()))
        return out

    def base_values(self) -> dict[str, float]:
        """Each varied parameter's value on the base suspension (the baseline)."""
        car = self.base_car()
        return {n: parameter_value(car, n, speed=self.speed) for n in self.names()}

    def evaluation_spec(self) -> dict[str, Any]:
        """What a worker needs to evaluate a point (JSON-able)."""
        return {
            "base": dict(self.base),
            "road": {"class": self.road_class, "speed": self.speed},
            "objectives": [o.as_dict() for o in self.objectives],
        }

    def grid_shape(self) -> tuple[int, ...]:
        """Lengths of the grid/list axes, then ``samples`` if there are random parameters."""
        shape = [len(_axis_values(p)) for p in self.parameters if isinstance(p, (Grid, Values))]
        if any(isinstance(p, Random) for p in self.parameters):
            shape.append(self.samples)
        return tuple(shape)

    def points(self) -> PointSet:
        """Expand into points (grid product x random draws), each checked against the suspension.

        Raises
        ------
        ParameterError
            If a parameter has no points (bounds only) or a value the suspension refuses.
        """
        names = self.names()
        axes = [p for p in self.parameters if isinstance(p, (Grid, Values))]
        randoms = [p for p in self.parameters if isinstance(p, Random)]
        bounds = [p for p in self.parameters if isinstance(p, Bounds)]
        if bounds:
            raise ParameterError(f"parameters.{bounds[0].name}.num", None, _BOUNDS_ONLY)
        cols: dict[str, NDArray[np.float64]] = {}
        if axes:
            mesh = np.meshgrid(*[_axis_values(p) for p in axes], indexing="ij")
            reps = self.samples if randoms else 1
            for p, m in zip(axes, mesh):
                cols[p.name] = np.repeat(m.ravel(), reps)
        n_axes = int(np.prod([len(_axis_values(p)) for p in axes])) if axes else 1
        for r in randoms:
            cols[r.name] = np.tile(r.draw(_stream(self.seed, r.name), self.samples), n_axes)
        n = n_axes * (self.samples if randoms else 1)
        values = np.column_stack([cols[nm] for nm in names]) if names else np.zeros((1, 0))
        _check_values(self, names, values)
        h = study_hash(self)
        keys = tuple(_point_key(h, names, row) for row in values)
        return PointSet(names, values.reshape(n, len(names)), keys, self.grid_shape())

    def replace(self, **changes: Any) -> Study:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)


def _stream(seed: int, name: str) -> np.random.Generator:
    """The random stream of one parameter: a function of (seed, name) only.

    So adding a parameter leaves the others' draws as they were, and raising ``samples``
    keeps the first draws (numpy fills arrays in stream order): both reuse cached points.
    """
    tag = int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")
    return np.random.default_rng([seed, tag])


def _axis_values(p: Grid | Values) -> NDArray[np.float64]:
    return p.values()


def _check_values(study: Study, names: Sequence[str], values: NDArray[np.float64]) -> None:
    car = study.base_car()
    for j, name in enumerate(names):
        col = values[:, j]
        for v in (float(np.min(col)), float(np.max(col))) if col.size else ():
            if name == "road.speed":
                if not (math.isfinite(v) and v > 0):
                    raise ParameterError(f"parameters.{name}", v, "a finite number > 0 m/s")
                continue
            try:
                apply_parameters(car, {name: v})
            except ParameterError as err:
                msg = f"a value the suspension accepts ({err.name} must be {err.allowed})"
                raise ParameterError(f"parameters.{name}", v, msg) from err


@dataclass(frozen=True, eq=False)
class PointSet:
    """The points of a study: ``values[i, j]`` is parameter ``names[j]`` at point ``i``."""

    names: tuple[str, ...]
    values: NDArray[np.float64]
    keys: tuple[str, ...]
    shape: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.keys)


def _canonical(obj: Any) -> str:
    # json writes floats with repr, which round-trips exactly: equal numbers, equal text.
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _fingerprint(obj: Any) -> Any:
    """An exact, JSON-able description of a suspension (floats as hex, no labels of the car)."""
    if isinstance(obj, QuarterCar):
        fields = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.init and f.name != "name"}
        return {"QuarterCar": _fingerprint(fields)}
    if isinstance(obj, (MechatronicInerter, FOTF, Network)) and dataclasses.is_dataclass(obj):
        return {type(obj).__name__: _fingerprint({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})}
    if isinstance(obj, np.ndarray):
        return [_fingerprint(float(x)) for x in obj.ravel()]
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, (int, float, np.floating, np.integer)):
        return float(obj).hex()
    if isinstance(obj, Mapping):
        return {str(k): _fingerprint(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_fingerprint(v) for v in obj]
    return repr(obj)


def study_hash(study: Study) -> str:
    """Hash of what decides a point's result besides its parameters: suspension, road, objectives.

    The parameter ranges are not part of it, so studies over the same suspension share points.

    Returns
    -------
    str
        16 hex digits.
    """
    doc = {
        "format": FORMAT_VERSION,
        "car": _fingerprint(study.base_car()),
        "road": [study.road_class, float(study.speed).hex()],
        "objectives": [o.as_dict() for o in study.objectives],
    }
    return hashlib.sha256(_canonical(doc).encode()).hexdigest()[:16]


def _point_key(h: str, names: Sequence[str], row: NDArray[np.float64]) -> str:
    text = h + "|" + ",".join(f"{n}={float(v).hex()}" for n, v in sorted(zip(names, row)))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------- parsing
_STUDY_KEYS = [
    "name",
    "description",
    "base",
    "road",
    "parameters",
    "objectives",
    "samples",
    "seed",
    "chunk_size",
    "optimize",
    "tolerance",
]


def _num(where: str, v: Any) -> float:
    # Study files are read with YAML 1.2 numbers (1e-3 is a float): a text is never a number.
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(where, v, "a number")
    return float(v)


def _int(where: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise ParameterError(where, v, f"an integer >= {lo}")
    return v


def _mapping(where: str, v: Any) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise ParameterError(where, v, "a mapping")
    return v


def _keys(where: str, d: Mapping[str, Any], allowed: Sequence[str]) -> None:
    for k in d:
        if k not in allowed:
            raise UnknownKeyError(where, str(k), list(allowed))


def _scale(where: str, d: Mapping[str, Any]) -> Literal["lin", "log"]:
    s = d.get("scale", "lin")
    if s not in ("lin", "log"):
        raise ParameterError(f"{where}.scale", s, "'lin' or 'log'")
    return "log" if s == "log" else "lin"


def _range(where: str, d: Mapping[str, Any], *, log: bool) -> tuple[float, float]:
    for k in ("lo", "hi"):
        if k not in d:
            raise ParameterError(f"{where}.{k}", None, "given")
    lo, hi = _num(f"{where}.lo", d["lo"]), _num(f"{where}.hi", d["hi"])
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ParameterError(f"{where} (lo, hi)", (lo, hi), "finite numbers")
    if log:
        for k, v in (("lo", lo), ("hi", hi)):
            if v <= 0:
                raise ParameterError(f"{where}.{k}", v, "> 0 for a log scale")
    if not lo < hi:
        raise ParameterError(f"{where} (lo, hi)", (lo, hi), "lo < hi: the range is empty")
    return lo, hi


def _parse_parameter(name: str, d: Any, car: QuarterCar, speed: float) -> Parameter:
    where = f"parameters.{name}"
    d = _mapping(where, d)
    if "values" in d:
        _keys(where, d, ["values"])
        vs = d["values"]
        if not isinstance(vs, list) or not vs:
            raise ParameterError(f"{where}.values", vs, "a non-empty list of numbers")
        values = tuple(_num(f"{where}.values[{i}]", v) for i, v in enumerate(vs))
        if len(set(values)) != len(values):
            raise ParameterError(f"{where}.values", list(values), "distinct numbers (a point is computed once)")
        return Values(name, values)
    if "random" in d:
        return _parse_random(where, name, d, car, speed)
    scale = _scale(where, d)
    if "num" in d:
        _keys(where, d, ["lo", "hi", "num", "scale"])
        lo, hi = _range(where, d, log=scale == "log")
        return Grid(name, lo, hi, _int(f"{where}.num", d["num"], 2), scale)
    _keys(where, d, ["lo", "hi", "num", "scale", "values", "random"])
    lo, hi = _range(where, d, log=scale == "log")
    return Bounds(name, lo, hi, scale)


def _parse_random(where: str, name: str, d: Mapping[str, Any], car: QuarterCar, speed: float) -> Random:
    dist = d["random"]
    if dist not in ("uniform", "loguniform", "normal"):
        raise ParameterError(f"{where}.random", dist, "one of 'uniform', 'loguniform', 'normal'")
    if "tol" in d:
        _keys(where, d, ["random", "tol"] + (["mean"] if dist == "normal" else []))
        tol = _num(f"{where}.tol", d["tol"])
        if not (0 < tol < 1):
            raise ParameterError(f"{where}.tol", tol, "a relative tolerance in (0, 1), e.g. 0.01 for +-1 %")
        nominal = parameter_value(car, name, speed=speed)
        if dist == "uniform":
            return Random(name, "uniform", lo=nominal * (1 - tol), hi=nominal * (1 + tol), tol=tol)
        if dist == "normal":
            mean = _num(f"{where}.mean", d["mean"]) if "mean" in d else nominal
            return Random(name, "normal", mean=mean, std=abs(nominal) * tol / 3.0, tol=tol)
        raise ParameterError(f"{where}.tol", tol, "used with random: uniform or normal (loguniform takes lo, hi)")
    if dist == "normal":
        _keys(where, d, ["random", "mean", "std"])
        if "std" not in d:
            raise ParameterError(f"{where}.std", None, "given (or tol, relative to the nominal value)")
        std = _num(f"{where}.std", d["std"])
        if not (math.isfinite(std) and std > 0):
            raise ParameterError(f"{where}.std", std, "a finite number > 0")
        mean = _num(f"{where}.mean", d["mean"]) if "mean" in d else parameter_value(car, name, speed=speed)
        return Random(name, "normal", mean=mean, std=std)
    _keys(where, d, ["random", "lo", "hi"])
    lo, hi = _range(where, d, log=dist == "loguniform")
    return Random(name, "uniform" if dist == "uniform" else "loguniform", lo=lo, hi=hi)


def _parse_objective(i: int, d: Any) -> Objective:
    where = f"objectives[{i}]"
    if isinstance(d, str):
        d = {"name": d}
    d = _mapping(where, d)
    if "name" not in d:
        raise ParameterError(f"{where}.name", None, "given: one of " + ", ".join(available_objectives()))
    name = d["name"]
    if name not in available_objectives():
        raise UnknownKeyError("study objectives", str(name), available_objectives())
    kind = OBJECTIVES[name]
    _keys(where, d, ["name", "indices", *kind.options])
    indices: tuple[str, ...] = INDICES
    if "indices" in d:
        raw = d["indices"]
        raw = [raw] if isinstance(raw, str) else raw
        if not isinstance(raw, list) or not raw:
            raise ParameterError(f"{where}.indices", raw, "a non-empty list of " + ", ".join(INDICES))
        for idx in raw:
            if idx not in INDICES:
                raise UnknownKeyError(f"{where}.indices", str(idx), list(INDICES))
        indices = tuple(idx for idx in INDICES if idx in raw)
    opts: dict[str, float | int | str] = {}
    for k, typ in kind.options.items():
        if k not in d:
            continue
        v = d[k]
        if typ is str:
            if not isinstance(v, str):
                raise ParameterError(f"{where}.{k}", v, "a string")
            opts[k] = v
        elif typ is int:
            opts[k] = _int(f"{where}.{k}", v, 0)
        else:
            opts[k] = _num(f"{where}.{k}", v)
    return Objective(str(name), indices, tuple(sorted(opts.items())))


def _parse_base(d: Any, base_dir: Path | None) -> Mapping[str, Any]:
    if isinstance(d, str):
        if d in quarter_car.PRESETS:
            return {"preset": d}
        path = Path(d) if base_dir is None else base_dir / d
        if path.suffix in (".yaml", ".yml"):
            data = _read_yaml(path, "suspension parameters (ms, mu, kt, k, c, ...)")
            return {"name": path.stem, **data}
        raise ParameterError("base", d, "a preset (" + ", ".join(sorted(quarter_car.PRESETS)) + ") or a .yaml file")
    return dict(_mapping("base", d))


def study_from_dict(
    d: Mapping[str, Any], *, base_dir: Path | None = None, purpose: Purpose = "sweep", source: Path | None = None
) -> Study:
    """Build a :class:`Study` from a mapping (a parsed study file), checking everything.

    Parameters
    ----------
    d : mapping
        Keys as in the module docstring.
    base_dir : Path or None
        Directory that relative suspension files are read from (the study file's).
    purpose : {"sweep", "optimize", "tolerance"}
        What the study is for: a sweep needs points (grids, lists, draws), ``optimize`` takes
        bounds (``lo``/``hi``) and ``tolerance`` only random parameters.
    source : Path or None
        Recorded on the study.

    Returns
    -------
    Study

    Raises
    ------
    UnknownKeyError
        For an unknown key, parameter name or objective (listing the known ones).
    ParameterError
        For a value that is not allowed: an empty or reversed range, log bounds <= 0, a
        value the suspension refuses, ...
    """
    d = _mapping("study", d)
    _keys("study", d, _STUDY_KEYS)
    if "base" not in d:
        raise ParameterError("base", None, "given: a preset (" + ", ".join(sorted(quarter_car.PRESETS)) + ") or file")
    base = _parse_base(d["base"], base_dir)
    try:
        car = quarter_car.from_dict(base)
    except (ParameterError, UnknownKeyError) as err:
        msg = f"base suspension: {err}"
        raise ParameterError("base", base.get("name", d["base"]), msg) from err
    road = _mapping("road", d.get("road", {}))
    _keys("road", road, ["class", "speed"])
    road_class = str(road.get("class", "C")).strip().upper()
    iso_level(road_class)
    speed = _num("road.speed", road.get("speed", 20.0))
    if not (math.isfinite(speed) and speed > 0):
        raise ParameterError("road.speed", speed, "a finite number > 0 m/s")
    raw_params = _mapping("parameters", d.get("parameters", {}))
    known = known_parameters(car)
    params: list[Parameter] = []
    targets: dict[tuple[str, str], str] = {}
    net = _network(car)
    paths = _network_paths(net) if net is not None else {}
    for name, spec in raw_params.items():
        if name not in known:
            raise UnknownKeyError("study parameters", str(name), known)
        target = paths[name][:2] if name in paths else (str(name), "")
        if target in targets:
            msg = f"a different value than {targets[target]} (both name the same element value)"
            raise ParameterError(f"parameters.{name}", str(name), msg)
        targets[target] = str(name)
        params.append(_parse_parameter(str(name), spec, car, speed))
    _check_purpose(params, purpose)
    raw_obj = d.get("objectives", ["rms_exact"])
    raw_obj = [raw_obj] if isinstance(raw_obj, (str, Mapping)) else raw_obj
    if not isinstance(raw_obj, list) or not raw_obj:
        raise ParameterError("objectives", raw_obj, "a non-empty list of " + ", ".join(available_objectives()))
    objectives = tuple(_parse_objective(i, o) for i, o in enumerate(raw_obj))
    names = [o.name for o in objectives]
    if len(set(names)) != len(names):
        raise ParameterError("objectives", names, "each objective at most once")
    randoms = any(isinstance(p, Random) for p in params)
    samples = _int("samples", d["samples"], 1) if "samples" in d else 0
    if randoms and samples == 0:
        raise ParameterError("samples", None, "given (>= 1): the study has random parameters")
    seed = _int("seed", d.get("seed", 0), 0)
    chunk = _int("chunk_size", d["chunk_size"], 1) if d.get("chunk_size") is not None else None
    name = str(d.get("name", source.stem if source is not None else "study"))
    sections = {k: d[k] for k in ("optimize", "tolerance") if k in d}
    study = Study(
        name=name,
        base=base,
        road_class=road_class,
        speed=speed,
        parameters=tuple(params),
        objectives=objectives,
        samples=samples if randoms else 0,
        seed=seed,
        chunk_size=chunk,
        sections=sections,
        source=source,
        description=str(d.get("description", "")),
    )
    if purpose != "optimize":
        for p in params:
            if isinstance(p, (Grid, Values)):
                _check_values(study, [p.name], p.values()[:, None])
            elif isinstance(p, Random) and p.dist != "normal":
                _check_values(study, [p.name], np.array([[p.lo], [p.hi]]))
    else:
        for p in params:
            if isinstance(p, (Grid, Bounds)):
                _check_values(study, [p.name], np.array([[p.lo], [p.hi]]))
    return study


def _check_purpose(params: Sequence[Parameter], purpose: Purpose) -> None:
    for p in params:
        where = f"parameters.{p.name}"
        if purpose == "sweep" and isinstance(p, Bounds):
            raise ParameterError(f"{where}.num", None, _BOUNDS_ONLY)
        if purpose == "optimize" and isinstance(p, (Values, Random)):
            raise ParameterError(where, p.name, "a range (lo, hi, optional scale) for `fosusp optimize`")
        if purpose == "tolerance" and not isinstance(p, Random):
            raise ParameterError(where, p.name, "a random draw (random: uniform/normal, tol) for a tolerance study")
    if purpose in ("optimize", "tolerance") and not params:
        raise ParameterError("parameters", {}, f"at least one parameter for a {purpose} study")


def _read_yaml(path: Path, what: str) -> Any:
    from fosusp_core.yaml_files import load_yaml_file  # PyYAML is imported when a file is read

    return load_yaml_file(path, mapping_of=what)


def load_study(path: str | os.PathLike[str], *, purpose: Purpose = "sweep") -> Study:
    """Read a study YAML file and check it; see :func:`study_from_dict`.

    The file (and a suspension file named by ``base``) is read by
    :func:`fosusp_core.yaml_files.load_yaml_file`: duplicate keys are refused, ``1e-3`` is a
    number.

    Raises
    ------
    YamlError
        ``FILE:LINE: problem`` if the study file or its base file cannot be read as YAML (or
        holds no mapping).
    ParameterError, UnknownKeyError
        One-line messages naming the key, the value and what is allowed.
    """
    p = Path(path)
    data = _read_yaml(p, "study settings (base, road, parameters, objectives)")
    return study_from_dict(data, base_dir=p.parent, purpose=purpose, source=p)


# ---------------------------------------------------------------------------- evaluation
@dataclass(frozen=True, eq=False)
class ChunkTask:
    """One task: the evaluation spec (JSON) and a block of points, as plain data."""

    spec: str
    names: tuple[str, ...]
    values: NDArray[np.float64]


def _evaluate(car: QuarterCar, road_class: str, speed: float, objectives: Sequence[Mapping[str, Any]]) -> list[float]:
    out: list[float] = []
    for o in objectives:
        name, idx, opts = o["name"], o["indices"], dict(o["options"])
        wanted = [i for i in INDICES if i in idx]
        if name == "rms_exact":
            r = simulate.rms_exact(car, road_class, speed, **opts)
            out += [r[i] for i in wanted]
        elif name == "peaks":
            pk = quarter_car.peak_gains(car, **opts)
            for i in wanted:
                g = pk[i]
                out += [g.lf_gain, g.lf_hz, g.hf_gain, g.hf_hz]
        elif name == "rms_time":
            from fosusp_core.road import iso_road

            o2 = {**_RMS_TIME_DEFAULTS, **opts}
            kw: dict[str, Any] = {"method": str(o2["road_method"])} if "road_method" in o2 else {}
            road = iso_road(road_class, speed, float(o2["duration"]), fs=float(o2["fs"]), seed=int(o2["seed"]), **kw)
            sim_kw = {"method": o2["method"]} if "method" in o2 else {}
            r = simulate.rms_time(car, road, discard=float(o2["discard"]), **sim_kw)
            out += [r[i] for i in wanted]
        elif name == "bump_ptp":
            r = simulate.bump_ptp(car, **opts)
            out += [r[i] for i in wanted]
        else:
            raise UnknownKeyError("study objectives", str(name), available_objectives())
    return out


def evaluate_chunk(task: ChunkTask) -> NDArray[np.float64]:
    """Evaluate a block of points; row ``i`` holds the objective columns of point ``i``.

    A module-level function of plain data, so every executor (thread, process, Dask worker on
    another machine) runs the same code on the same numbers.
    """
    spec = json.loads(task.spec)
    base = quarter_car.from_dict(spec["base"])
    road_class, speed = spec["road"]["class"], float(spec["road"]["speed"])
    rows = []
    for row in task.values:
        changes = dict(zip(task.names, (float(v) for v in row)))
        car = apply_parameters(base, changes)
        rows.append(_evaluate(car, road_class, changes.get("road.speed", speed), spec["objectives"]))
    return np.asarray(rows, dtype=float).reshape(len(task.values), -1)


def evaluate_point(study: Study, changes: Mapping[str, float] | None = None) -> dict[str, float]:
    """Objective columns of one point (the baseline when ``changes`` is empty).

    Examples
    --------
    >>> s = study_from_dict({"base": "passive", "objectives": [{"name": "rms_exact", "indices": ["body_acc"]}]})
    >>> list(evaluate_point(s))
    ['body_acc_rms']
    """
    ch = dict(changes or {})
    names = tuple(ch)
    task = ChunkTask(_canonical(study.evaluation_spec()), names, np.asarray([[ch[n] for n in names]], dtype=float))
    row = evaluate_chunk(task)[0]
    return {c: float(v) for (c, _), v in zip(study.value_columns(), row)}


# ---------------------------------------------------------------------------- result tables
@dataclass(frozen=True, eq=False)
class ResultTable:
    """A tidy table: equal-length columns (``point``, ``point_key``, parameters, objectives, ``study_hash``).

    ``meta`` holds text metadata (study name, hash, units as JSON).
    """

    columns: Mapping[str, NDArray[Any]]
    meta: Mapping[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def column(self, name: str) -> NDArray[Any]:
        """One column.

        Raises
        ------
        UnknownKeyError
            If there is no such column.
        """
        if name not in self.columns:
            raise UnknownKeyError("results table", name, list(self.columns))
        return self.columns[name]


_KEY_COLS = ("point", "point_key")
_STR_COLS = ("point_key", "study_hash")


class ResultStore(Protocol):
    """Where a study's results live: read at start (the cache), written after chunks."""

    @property
    def path(self) -> Path | None: ...

    def load(self) -> ResultTable | None:
        """The stored table, or ``None`` if there is none yet."""
        ...

    def save(self, table: ResultTable) -> None:
        """Replace the stored table atomically (readers see the old or the new one)."""
        ...


class MemoryStore:
    """A store in memory (no file): for tests, benchmarks and the optimiser."""

    def __init__(self) -> None:
        self.table: ResultTable | None = None
        self.saves = 0

    @property
    def path(self) -> Path | None:
        return None

    def load(self) -> ResultTable | None:
        return self.table

    def save(self, table: ResultTable) -> None:
        self.table = table
        self.saves += 1


def _atomic_write(target: Path, write: Callable[[Path], object]) -> None:
    from fosusp_core.atomic_files import atomic_write_with

    atomic_write_with(target, write, parents=True)


def _pyarrow(module: str) -> Any:
    # Imported when a Parquet file is read or written: the core stays numpy/scipy at import time.
    return importlib.import_module(module)


class ParquetStore:
    """Results as Apache Parquet (pyarrow, imported when used); metadata in the schema."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._path = Path(path)

    @property
    def path(self) -> Path:
        return self._path

    def load(self) -> ResultTable | None:
        if not self._path.exists():
            return None
        pq = _pyarrow("pyarrow.parquet")
        try:
            t = pq.read_table(self._path)
        except (OSError, ValueError) as err:
            msg = f"a readable Parquet results file ({' '.join(str(err).split())}); delete it to start over"
            raise ParameterError("results", str(self._path), msg) from err
        meta = {k.decode(): v.decode() for k, v in (t.schema.metadata or {}).items() if k.startswith(b"fosusp.")}
        cols = {n: t.column(n).to_numpy(zero_copy_only=False) for n in t.column_names}
        return ResultTable(cols, meta)

    def save(self, table: ResultTable) -> None:
        pa, pq = _pyarrow("pyarrow"), _pyarrow("pyarrow.parquet")
        arrays = {n: pa.array(v.tolist() if n in _STR_COLS else v) for n, v in table.columns.items()}
        t = pa.table(arrays).replace_schema_metadata({k.encode(): v.encode() for k, v in table.meta.items()})
        _atomic_write(self._path, lambda tmp: pq.write_table(t, tmp))


class CsvStore:
    """Results as CSV (floats written with ``repr``, so they read back bit for bit)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._path = Path(path)

    @property
    def path(self) -> Path:
        return self._path

    def load(self) -> ResultTable | None:
        if not self._path.exists():
            return None
        with open(self._path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        if not rows:
            return None
        head, body = rows[0], rows[1:]
        cols: dict[str, NDArray[Any]] = {}
        try:
            for j, n in enumerate(head):
                raw = [r[j] for r in body]
                if n in _STR_COLS:
                    cols[n] = np.asarray(raw, dtype=object)
                elif n == "point":
                    cols[n] = np.asarray([int(x) for x in raw], dtype=np.int64)
                else:
                    cols[n] = np.asarray([float(x) for x in raw], dtype=float)
        except (IndexError, ValueError) as err:
            msg = "a results CSV written by fosusp (a row is short or not numeric); delete it to start over"
            raise ParameterError("results", str(self._path), msg) from err
        return ResultTable(cols, {})

    def save(self, table: ResultTable) -> None:
        names = list(table.columns)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(names)
        cols = [table.columns[n] for n in names]
        for i in range(len(table)):
            w.writerow([_cell(c[i]) for c in cols])
        text = buf.getvalue()

        _atomic_write(self._path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _cell(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return str(v)


def store_for(path: str | os.PathLike[str]) -> ResultStore:
    """A :class:`ParquetStore` for ``*.parquet``, a :class:`CsvStore` for ``*.csv``.

    Raises
    ------
    ParameterError
        For any other suffix.

    Examples
    --------
    >>> type(store_for("results/k_c_grid.results.csv")).__name__
    'CsvStore'
    """
    p = Path(path)
    if p.suffix == ".parquet":
        return ParquetStore(p)
    if p.suffix == ".csv":
        return CsvStore(p)
    raise ParameterError("results file", str(p), "a path ending in .parquet or .csv")


# ---------------------------------------------------------------------------- running
class Progress(Protocol):
    """Called after every finished chunk with points done (cached ones included) and total."""

    def __call__(self, done: int, total: int) -> None: ...


@dataclass(frozen=True, eq=False)
class SweepResult:
    """The outcome of :func:`run_study`.

    Attributes
    ----------
    table : ResultTable
        One row per point, in study order.
    n_points, n_cached, n_computed : int
        Points in the study, taken from the results file, computed by this run.
    study_hash : str
        :func:`study_hash` of the study.
    shape : tuple of int
        :meth:`Study.grid_shape`, to reshape a column of a grid study.
    path : Path or None
        The results file.
    seconds : float
        Wall time of the run [s].
    """

    table: ResultTable
    n_points: int
    n_cached: int
    n_computed: int
    study_hash: str
    shape: tuple[int, ...]
    path: Path | None
    seconds: float

    def column(self, name: str) -> NDArray[Any]:
        """One column of the table (see :meth:`ResultTable.column`)."""
        return self.table.column(name)

    def grid(self, name: str) -> NDArray[np.float64]:
        """A column reshaped to the study's grid (first parameter along axis 0)."""
        return np.asarray(self.column(name), dtype=float).reshape(self.shape)


def _auto_chunk(n: int, workers: int) -> int:
    # A few tasks per worker keeps them all busy to the end; 16..256 points per task keeps the
    # per-task overhead (pickling, scheduling: ~1 ms in a pool, a few ms on Dask) under 1 %.
    return max(16, min(256, math.ceil(n / max(1, 4 * workers))))


def _table(study: Study, h: str, pts: PointSet, results: NDArray[np.float64], done: NDArray[np.bool_]) -> ResultTable:
    idx = np.flatnonzero(done)
    cols: dict[str, NDArray[Any]] = {
        "point": idx.astype(np.int64),
        "point_key": np.asarray([pts.keys[i] for i in idx], dtype=object),
    }
    for j, n in enumerate(pts.names):
        cols[n] = pts.values[idx, j]
    for j, (n, _) in enumerate(study.value_columns()):
        cols[n] = results[idx, j]
    cols["study_hash"] = np.asarray([h] * idx.size, dtype=object)
    meta = {
        "fosusp.study": study.name,
        "fosusp.study_hash": h,
        "fosusp.units": _canonical(study.units()),
        "fosusp.format": str(FORMAT_VERSION),
    }
    return ResultTable(cols, meta)


def run_study(
    study: Study,
    *,
    executor: Executor | None = None,
    store: ResultStore | None = None,
    progress: Progress | None = None,
    chunk_size: int | None = None,
    flush_seconds: float = 1.0,
) -> SweepResult:
    """Compute every point of ``study`` not already in ``store``; save as chunks finish.

    Parameters
    ----------
    study : Study
        The study.
    executor : Executor or None
        Where chunks run; default a :class:`~fosusp_core.executors.ProcessPool` on all cores,
        closed at the end. An executor passed in is left open.
    store : ResultStore or None
        The results file: its rows with this study's point keys are reused, and it is
        rewritten atomically at most every ``flush_seconds`` and when the run ends, also by
        an exception or KeyboardInterrupt: an interrupted run loses at most the running chunks.
    progress : Progress or None
        Called with (points done, points total) after each chunk.
    chunk_size : int or None
        Points per task (default: the study's, else chosen from points and workers).
    flush_seconds : float
        Minimum time between two saves [s]; each save rewrites the whole table, so the interval
        also grows to 5x the last save's duration to keep saving a small part of the run.

    Returns
    -------
    SweepResult

    Raises
    ------
    ParameterError, UnknownKeyError
        If the study cannot be expanded.
    Exception
        Whatever a point raised, after the finished chunks were saved.

    Examples
    --------
    >>> from fosusp_core.executors import InProcessExecutor
    >>> s = study_from_dict({"base": "fo_isd", "parameters": {"inerter.b": {"values": [0.0, 20.0]}}})
    >>> store = MemoryStore()
    >>> run_study(s, executor=InProcessExecutor(), store=store).n_computed
    2
    >>> again = run_study(s, executor=InProcessExecutor(), store=store)
    >>> again.n_computed, again.n_cached
    (0, 2)
    """
    t0 = time.perf_counter()
    pts = study.points()
    h = study_hash(study)
    n, ncol = len(pts), len(study.value_columns())
    results = np.full((n, ncol), np.nan)
    done = np.zeros(n, dtype=bool)
    old = store.load() if store is not None else None
    if old is not None and len(old) and "point_key" in old.columns:
        pos = {k: i for i, k in enumerate(pts.keys)}
        old_keys = [str(k) for k in old.columns["point_key"]]
        have = [c for c, _ in study.value_columns() if c in old.columns]
        if len(have) == ncol:
            old_vals = np.column_stack([np.asarray(old.columns[c], dtype=float) for c, _ in study.value_columns()])
            for r, k in enumerate(old_keys):
                i = pos.get(k)
                if i is not None and not done[i]:
                    results[i], done[i] = old_vals[r], True
    n_cached = int(done.sum())
    todo = np.flatnonzero(~done)
    own = executor is None
    ex: Executor = ProcessPool() if executor is None else executor
    size = chunk_size or study.chunk_size or _auto_chunk(todo.size, ex.workers)
    chunks = [todo[i : i + size] for i in range(0, todo.size, size)]
    spec = _canonical(study.evaluation_spec())
    tasks = [ChunkTask(spec, pts.names, pts.values[c]) for c in chunks]
    if progress is not None:
        progress(n_cached, n)
    dirty = False
    last_save, interval = time.monotonic(), flush_seconds
    try:
        if tasks:
            for ci, out in ex.map_unordered(evaluate_chunk, tasks):
                idx = chunks[ci]
                if done[idx].all():
                    continue  # a resubmitted task reported twice: the first result stands
                results[idx], done[idx], dirty = out, True, True
                if progress is not None:
                    progress(int(done.sum()), n)
                if store is not None and time.monotonic() - last_save >= interval:
                    ts = time.monotonic()
                    store.save(_table(study, h, pts, results, done))
                    last_save, dirty = time.monotonic(), False
                    interval = max(flush_seconds, 5.0 * (last_save - ts))
    finally:
        if store is not None and (dirty or old is None or len(old) != int(done.sum())):
            store.save(_table(study, h, pts, results, done))
        if own:
            ex.close()
    return SweepResult(
        table=_table(study, h, pts, results, done),
        n_points=n,
        n_cached=n_cached,
        n_computed=n - n_cached,
        study_hash=h,
        shape=pts.shape,
        path=store.path if store is not None else None,
        seconds=time.perf_counter() - t0,
    )
