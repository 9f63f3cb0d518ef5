"""A parameter study as data: parameter specs, objectives, the study and its points.

A study names a base suspension, the parameters to vary (:class:`Grid`, :class:`Values`,
seeded :class:`Random` draws, or :class:`Bounds` for the optimiser), the road and the
objectives (:data:`OBJECTIVES`). :meth:`Study.points` expands it into points; each point is
keyed by a hash (:func:`study_hash` folded with the point's parameters), so a result does not
depend on which executor computed it, in which chunk or in which order, and a re-run or a finer
grid reuses every point it shares with an earlier one. Study files are read by
:mod:`fosusp_core.study_parse`; :mod:`fosusp_core.sweep` runs a study.

Random parameters: draws are made once, in the parent, each parameter from its own stream
``numpy.random.default_rng([seed, hash(name)])``: more ``samples`` keep the earlier draws, and
another parameter leaves them alone, so both reuse cached points. With grid parameters as well,
every grid point sees the same ``samples`` draws (common random numbers).

Examples
--------
>>> study = Study("k", {"preset": "fo_isd"}, parameters=(Grid("k", 4e4, 6e4, 3),))
>>> pts = study.points()
>>> len(pts), pts.values[:, 0].tolist()
(3, [40000.0, 50000.0, 60000.0])
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from fosusp_core import quarter_car, simulate
from fosusp_core.errors import ParameterError
from fosusp_core.fotf import FOTF
from fosusp_core.inerter import MechatronicInerter
from fosusp_core.networks import Network
from fosusp_core.parameter_paths import apply_parameters, parameter_unit, parameter_value
from fosusp_core.quarter_car import GAIN_UNITS, INDICES, UNITS, QuarterCar

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "FORMAT_VERSION",
    "FLAG_UNIT",
    "Purpose",
    "Grid",
    "Values",
    "Random",
    "Bounds",
    "Parameter",
    "TOLERANCE_DRAW",
    "Objective",
    "OBJECTIVES",
    "available_objectives",
    "Study",
    "PointSet",
    "study_hash",
    "canonical_json",
]

FORMAT_VERSION = 1
"""Version of the point-hash recipe; bumping it invalidates every cached result."""

FLAG_UNIT = "bool"
"""The unit of a flag column (``body_acc_lf_at_edge``): true or false, a boolean in the tables."""

Purpose = Literal["sweep", "optimize", "tolerance"]
BOUNDS_ONLY = "given (>= 2): a sweep grid needs a number of points; lo/hi alone are the bounds of `fosusp optimize`"
"""What a parameter given only bounds lacks where points are needed (the refusal's ``allowed``)."""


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

    def describe(self) -> str:
        """One-line summary, e.g. ``grid 12000..80000, 5 points``."""
        return f"grid {self.lo:g}..{self.hi:g}, {self.num} points" + (" (log)" if self.scale == "log" else "")


@dataclass(frozen=True)
class Values:
    """An explicit list of values."""

    name: str
    values_: tuple[float, ...]

    def values(self) -> NDArray[np.float64]:
        """The listed values, in the order given."""
        return np.asarray(self.values_, dtype=float)

    def describe(self) -> str:
        """One-line summary, e.g. ``list of 3 values``."""
        return f"list of {len(self.values_)} values"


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

    def describe(self) -> str:
        """One-line summary, e.g. ``range 0.01..1000 (log)``."""
        return f"range {self.lo:g}..{self.hi:g}" + (" (log)" if self.scale == "log" else "")


Parameter = Grid | Values | Random | Bounds

TOLERANCE_DRAW = (
    "a random draw for a tolerance study: {random: uniform, tol: 0.01} for +-1 %, {random: normal, tol: 0.05} "
    "for +-5 % at 3 sigma, or {random: uniform, lo: ..., hi: ...}; a grid or a list is for fosusp sweep"
)
"""What a tolerance study's parameter must be, with the forms it may take."""


# ---------------------------------------------------------------------------- objectives
@dataclass(frozen=True)
class _ObjectiveKind:
    columns: Callable[[str], tuple[tuple[str, str], ...]]  # index -> ((column, unit), ...)
    options: Mapping[str, type]
    needs: str | None  # a function of fosusp_core.simulate this objective calls, if any


def _rms_columns(index: str) -> tuple[tuple[str, str], ...]:
    return ((f"{index}_rms", UNITS[index]),)


def _peak_columns(index: str) -> tuple[tuple[str, str], ...]:
    # A band whose largest gain lies at its edge has no peak: its *_hz is NaN and *_at_edge true,
    # and its *_gain is the gain at that edge (quarter_car.PeakGains).
    g = GAIN_UNITS[index]
    return tuple(
        col
        for band in ("lf", "hf")
        for col in ((f"{index}_{band}_gain", g), (f"{index}_{band}_hz", "Hz"), (f"{index}_{band}_at_edge", FLAG_UNIT))
    )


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


@dataclass(frozen=True, eq=False)
class Study:
    """A parameter study: base suspension, parameters, road, objectives.

    Build one with :func:`~fosusp_core.study_parse.load_study` (a YAML file) or
    :func:`~fosusp_core.study_parse.study_from_dict`.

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
    road_defaults : tuple of str
        The road's keys (``class``, ``speed``) the study file left out, at their defaults
        (Class C, 20 m/s): said with every result (:meth:`road_text`, :meth:`road_meta`).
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
        Other top-level sections (``optimize``, ``tolerance``), as parsed, for
        :mod:`fosusp_core.design` and :mod:`fosusp_core.tolerance`.
    source : Path or None
        The study file, if it came from one.
    description : str
        Free text.
    """

    name: str
    base: Mapping[str, Any]
    road_class: str = "C"
    speed: float = 20.0
    road_defaults: tuple[str, ...] = ()
    parameters: tuple[Parameter, ...] = ()
    objectives: tuple[Objective, ...] = (Objective("rms_exact"),)
    samples: int = 0
    seed: int = 0
    chunk_size: int | None = None
    sections: Mapping[str, Any] = field(default_factory=dict)
    source: Path | None = None
    description: str = ""

    def road_text(self) -> str:
        """The road every point runs on, as a summary line says it (and whether it is the default).

        Examples
        --------
        >>> Study("s", {"preset": "passive"}, road_defaults=("class", "speed")).road_text()
        'ISO 8608 Class C road at 20 m/s (the default class and speed: the study gives no road:)'
        >>> Study("s", {"preset": "passive"}, road_class="D", road_defaults=("speed",)).road_text()
        'ISO 8608 Class D road at 20 m/s (the default speed: the study gives no road.speed)'
        """
        speed = "the points' road.speed" if "road.speed" in self.names() else f"{self.speed:g} m/s"
        text = f"ISO 8608 Class {self.road_class} road at {speed}"
        if not self.road_defaults:
            return text
        missing = "road:" if len(self.road_defaults) == 2 else f"road.{self.road_defaults[0]}"
        return f"{text} (the default {' and '.join(self.road_defaults)}: the study gives no {missing})"

    def road_meta(self) -> dict[str, Any]:
        """The road for an output's metadata: ``class``, ``speed_m_s`` and the ``defaults`` taken."""
        return {"class": self.road_class, "speed_m_s": self.speed, "defaults": list(self.road_defaults)}

    def base_car(self) -> QuarterCar:
        """The base suspension."""
        return quarter_car.from_dict(self.base)

    def names(self) -> tuple[str, ...]:
        """Parameter names, in table order."""
        return tuple(p.name for p in self.parameters)

    def value_columns(self) -> list[tuple[str, str]]:
        """Objective columns and their units, in table order."""
        return [c for o in self.objectives for c in o.columns()]

    def quantity_columns(self) -> list[str]:
        """The objective columns that are quantities to minimise: no flags, no peak frequencies.

        A peak frequency is NaN where its band has no peak (``*_at_edge``), a flag is true or
        false: neither is an objective of :func:`fosusp_core.design.optimize`.
        """
        return [c for c, u in self.value_columns() if u not in (FLAG_UNIT, "Hz")]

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
            raise ParameterError(f"parameters.{bounds[0].name}.num", None, BOUNDS_ONLY)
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
        check_values(self, names, values)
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


def check_values(study: Study, names: Sequence[str], values: NDArray[np.float64]) -> None:
    """Refuse a column of ``values`` (parameter ``names[j]``) whose extremes the suspension refuses.

    Raises
    ------
    ParameterError
        Named ``parameters.<name>``, with what the suspension accepts.
    """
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


def canonical_json(obj: Any) -> str:
    """``obj`` as canonical JSON text (sorted keys, no spaces): equal data, equal text.

    json writes floats with repr, which round-trips exactly: equal numbers, equal text.
    """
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
    return hashlib.sha256(canonical_json(doc).encode()).hexdigest()[:16]


def _point_key(h: str, names: Sequence[str], row: NDArray[np.float64]) -> str:
    text = h + "|" + ",".join(f"{n}={float(v).hex()}" for n, v in sorted(zip(names, row)))
    return hashlib.sha256(text.encode()).hexdigest()[:16]
