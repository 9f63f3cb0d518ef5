"""Study files: the YAML form of a parameter study, read and checked into a :class:`~fosusp_core.study.Study`.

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

Parameter names are dotted paths into the suspension
(:func:`fosusp_core.parameter_paths.known_parameters`): ``ms``, ``mu``, ``kt``, ``k``, ``c``,
``inerter.b``, ``inerter.Ke``, ``inerter.Rm``, ``network.<element>`` for each element of the
network (``network.R1``, ``network.Ca``, ...), ``network.a`` and ``network.b`` for the orders of
the fractional capacitor and inductor, and ``road.speed``.

Random parameters: ``uniform`` (``lo``/``hi``, or ``tol``: nominal x (1 +- tol)),
``loguniform`` (``lo``/``hi`` > 0) and ``normal`` (``mean``, default the nominal value, and
``std``, or ``tol`` = 3 sigma relative to the nominal value); how they are drawn is in
:mod:`fosusp_core.study`.

Objectives (:data:`fosusp_core.study.OBJECTIVES`): ``rms_exact`` (RMS by exact PSD
integration), ``peaks`` (LF/HF gain peaks), ``rms_time`` (RMS of a time-domain run on a seeded
road) and ``bump_ptp`` (peak-to-peak over a 1 - cos bump), each for any of the three indices.

Examples
--------
>>> study = study_from_dict({"base": "fo_isd", "parameters": {"k": {"lo": 4e4, "hi": 6e4, "num": 3}}})
>>> study.names(), study.grid_shape()
(('k',), (3,))
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from fosusp_core import quarter_car
from fosusp_core.errors import ParameterError, UnknownKeyError, YamlError
from fosusp_core.parameter_paths import known_parameters, network_parameter_paths, parameter_value
from fosusp_core.quarter_car import INDICES, QuarterCar
from fosusp_core.road import iso_level
from fosusp_core.run_spec import MAX_SPEED
from fosusp_core.study import (
    BOUNDS_ONLY,
    OBJECTIVES,
    TOLERANCE_DRAW,
    Bounds,
    Grid,
    Objective,
    Parameter,
    Purpose,
    Random,
    Study,
    Values,
    available_objectives,
    check_values,
)

if TYPE_CHECKING:
    from fosusp_core.yaml_files import YamlDocument

__all__ = [
    "MAX_POINTS",
    "study_from_dict",
    "load_study",
]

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
            raise ParameterError(f"{where}.{k}", None, f"given, with {'hi' if k == 'lo' else 'lo'}: the range's ends")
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


_RANGE_KEYS = ["lo", "hi", "scale"]
"""What an optimiser's range takes: its ends and scale (a ``num`` of points is a sweep's)."""


def _parse_parameter(name: str, d: Any, car: QuarterCar, speed: float, purpose: Purpose) -> Parameter:
    where = f"parameters.{name}"
    d = _mapping(where, d)
    if purpose == "optimize" and "values" not in d and "random" not in d:
        _keys(where, d, _RANGE_KEYS)  # num: 5 would be a grid the optimiser never looks at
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
    if dist == "uniform" and "lo" not in d and "hi" not in d:
        raise ParameterError(
            f"{where}.tol", None, "given (a relative tolerance, e.g. tol: 0.01 for +-1 %), or lo and hi"
        )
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


def _parse_base(d: Any, base_dir: Path | None) -> tuple[Mapping[str, Any], YamlDocument | None]:
    """The ``base`` as a suspension mapping, and the file it was read from (``None``: a preset or a mapping)."""
    if isinstance(d, str):
        if d in quarter_car.PRESETS:
            return {"preset": d}, None
        path = Path(d) if base_dir is None else base_dir / d
        if path.suffix in (".yaml", ".yml"):
            if not path.is_file():  # named at the study's line, not as a file of its own
                where = "the working directory" if base_dir is None else f"the study's folder {base_dir.resolve()}"
                raise ParameterError(
                    "base", d, f"a readable suspension file ({path.resolve()} is none: a relative path is from {where})"
                )
            doc = _read_yaml(path, "suspension parameters (ms, mu, kt, k, c, ...)")
            return {"name": path.stem, **doc.data}, doc
        raise ParameterError("base", d, "a preset (" + ", ".join(sorted(quarter_car.PRESETS)) + ") or a .yaml file")
    return dict(_mapping("base", d)), None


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
    base, car = _base_car(d, base_dir, source)
    road_class, speed, road_defaults = _road(d)
    params = _parameters(d, car, speed, purpose)
    _check_purpose(params, purpose)
    objectives = _objectives(d)
    randoms = any(isinstance(p, Random) for p in params)
    samples = _int("samples", d["samples"], 1) if "samples" in d else 0
    if randoms and samples == 0:
        raise ParameterError("samples", None, "given (>= 1): the study has random parameters")
    _check_size(params, samples if randoms else 0)
    seed = _int("seed", d.get("seed", 0), 0)
    chunk = _int("chunk_size", d["chunk_size"], 1) if d.get("chunk_size") is not None else None
    name = str(d.get("name", source.stem if source is not None else "study"))
    sections = {k: d[k] for k in ("optimize", "tolerance") if k in d}
    study = Study(
        name=name,
        base=base,
        road_class=road_class,
        speed=speed,
        road_defaults=road_defaults,
        parameters=tuple(params),
        objectives=objectives,
        samples=samples if randoms else 0,
        seed=seed,
        chunk_size=chunk,
        sections=sections,
        source=source,
        description=str(d.get("description", "")),
    )
    _check_parameter_values(study, params, purpose)
    return study


MAX_POINTS = 1_000_000
"""Most points a sweep may have: about 10 to 15 min at the 1,100-2,200 points/s two cores give
(docs/PERFORMANCE.md). A larger one is refused before its grid is built (the points and their
keys alone would take gigabytes): split it, or coarsen the grid."""


def _check_size(params: Sequence[Any], samples: int) -> None:
    """Refuse a study of more than :data:`MAX_POINTS` points, from the axis lengths alone."""
    sizes = [
        (p.name, p.num if isinstance(p, Grid) else len(p.values_)) for p in params if isinstance(p, (Grid, Values))
    ]
    if samples:
        sizes.append(("samples", samples))
    n = math.prod(k for _, k in sizes)
    if n > MAX_POINTS:
        shape = " x ".join(f"{k:,} ({name})" for name, k in sizes)
        raise ParameterError("points", n, f"<= {MAX_POINTS:,}; this study has {shape}: split it or coarsen it")


def _base_car(d: Mapping[str, Any], base_dir: Path | None, source: Path | None) -> tuple[Mapping[str, Any], QuarterCar]:
    """The required ``base`` as a suspension mapping and the quarter car it builds.

    A value the suspension refuses is named where it is: at its line of the base file (a
    :class:`YamlError` of that file), or under ``base.`` in the study's own mapping.
    """
    if "base" not in d:
        raise ParameterError("base", None, "given: a preset (" + ", ".join(sorted(quarter_car.PRESETS)) + ") or file")
    base, doc = _parse_base(d["base"], base_dir)
    try:
        car = quarter_car.from_dict(base)
    except UnknownKeyError as err:
        if doc is None:
            where = "base" if err.where == "suspension" else f"base.{err.where}"
            raise UnknownKeyError(where, err.key, err.allowed) from err
        keys = [] if err.where == "suspension" else err.where.split(".")
        raise YamlError(doc.source, doc.line([*keys, err.key], key=True), _of_study(str(err), source)) from err
    except ParameterError as err:
        if doc is None:
            raise ParameterError(f"base.{err.name}", err.value, err.allowed) from err
        line, text = doc.place(err)
        raise YamlError(doc.source, line, _of_study(text, source)) from err
    return base, car


def _of_study(problem: str, source: Path | None) -> str:
    return f"{problem} (the base suspension of {'the study' if source is None else f'study {source}'})"


def _road(d: Mapping[str, Any]) -> tuple[str, float, tuple[str, ...]]:
    """The ``road`` section: ISO 8608 class (default C), speed [m/s] (default 20), and the keys left out."""
    road = _mapping("road", d.get("road", {}))
    _keys("road", road, ["class", "speed"])
    road_class = str(road.get("class", "C")).strip().upper()
    iso_level(road_class)
    speed = _num("road.speed", road.get("speed", 20.0))
    if not (math.isfinite(speed) and 0 < speed <= MAX_SPEED):
        raise ParameterError("road.speed", speed, f"a finite number > 0 m/s and <= {MAX_SPEED:g} m/s")
    return road_class, speed, tuple(k for k in ("class", "speed") if k not in road)


def _parameters(d: Mapping[str, Any], car: QuarterCar, speed: float, purpose: Purpose) -> list[Parameter]:
    """The ``parameters`` section in file order, each a known name and no two naming one element value."""
    raw_params = _mapping("parameters", d.get("parameters", {}))
    known = known_parameters(car)
    params: list[Parameter] = []
    targets: dict[tuple[str, str], str] = {}
    paths = network_parameter_paths(car)
    for name, spec in raw_params.items():
        if name not in known:
            raise UnknownKeyError("study parameters", str(name), known)
        target = paths[name][:2] if name in paths else (str(name), "")
        if target in targets:
            msg = f"a different value than {targets[target]} (both name the same element value)"
            raise ParameterError(f"parameters.{name}", str(name), msg)
        targets[target] = str(name)
        params.append(_parse_parameter(str(name), spec, car, speed, purpose))
    return params


def _objectives(d: Mapping[str, Any]) -> tuple[Objective, ...]:
    """The ``objectives`` (default ``rms_exact``; one name or mapping is a list of one), each at most once."""
    raw_obj = d.get("objectives", ["rms_exact"])
    raw_obj = [raw_obj] if isinstance(raw_obj, (str, Mapping)) else raw_obj
    if not isinstance(raw_obj, list) or not raw_obj:
        raise ParameterError("objectives", raw_obj, "a non-empty list of " + ", ".join(available_objectives()))
    objectives = tuple(_parse_objective(i, o) for i, o in enumerate(raw_obj))
    names = [o.name for o in objectives]
    if len(set(names)) != len(names):
        raise ParameterError("objectives", names, "each objective at most once")
    return objectives


def _check_parameter_values(study: Study, params: Sequence[Parameter], purpose: Purpose) -> None:
    """Refuse a parameter whose grid or list points, or range ends, the suspension refuses."""
    if purpose != "optimize":
        for p in params:
            if isinstance(p, (Grid, Values)):
                check_values(study, [p.name], p.values()[:, None])
            elif isinstance(p, Random) and p.dist != "normal":
                check_values(study, [p.name], np.array([[p.lo], [p.hi]]))
            elif isinstance(p, Random):
                _check_normal_spread(study, p)
    else:
        for p in params:
            if isinstance(p, (Grid, Bounds)):
                check_values(study, [p.name], np.array([[p.lo], [p.hi]]))


NORMAL_SPAN_SIGMAS = 5.0
"""How far a normal draw is checked to stay allowed [std]: beyond 5 sigma lies 5.7e-7 of each
draw, about one in a thousand studies of 2,000 draws."""


def _check_normal_spread(study: Study, p: Random) -> None:
    """Refuse a normal whose likely draws the suspension refuses (a resistance below 0, say): the
    draw would stop the study mid-way, with a value nobody wrote."""
    lo, hi = p.mean - NORMAL_SPAN_SIGMAS * p.std, p.mean + NORMAL_SPAN_SIGMAS * p.std
    try:
        check_values(study, [p.name], np.array([[lo], [hi]]))
    except ParameterError as err:
        key, value = ("tol", p.tol) if p.tol is not None else ("std", p.std)
        raise ParameterError(
            f"parameters.{p.name}.{key}",
            value,
            f"small enough that the normal draws' {NORMAL_SPAN_SIGMAS:g}-sigma range {lo:.6g} .. {hi:.6g} stays "
            f"allowed ({err.allowed}); or random: uniform",
        ) from err


def _check_purpose(params: Sequence[Parameter], purpose: Purpose) -> None:
    for p in params:
        where = f"parameters.{p.name}"
        if purpose == "sweep" and isinstance(p, Bounds):
            raise ParameterError(f"{where}.num", None, BOUNDS_ONLY)
        if purpose == "optimize" and isinstance(p, (Values, Random)):
            raise ParameterError(
                where, p.describe(), "a range (lo, hi, optional scale) for `fosusp optimize`: a search box, no num"
            )
        if purpose == "tolerance" and not isinstance(p, Random):
            raise ParameterError(where, p.describe(), TOLERANCE_DRAW)
    if purpose in ("optimize", "tolerance") and not params:
        raise ParameterError("parameters", {}, f"at least one parameter for a {purpose} study")


def _read_yaml(path: Path, what: str) -> YamlDocument:
    from fosusp_core.yaml_files import read_yaml_file  # PyYAML is imported when a file is read

    return read_yaml_file(path, mapping_of=what)


def load_study(path: str | os.PathLike[str], *, purpose: Purpose = "sweep", samples: int | None = None) -> Study:
    """Read a study YAML file and check it; see :func:`study_from_dict`.

    ``samples``, when given, replaces the file's ``samples`` before the check (a command
    line's ``--samples``), so a file without the key is complete with it.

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
    data = _read_yaml(p, "study settings (base, road, parameters, objectives)").data
    if samples is not None:
        data = {**data, "samples": samples}
    return study_from_dict(data, base_dir=p.parent, purpose=purpose, source=p)
