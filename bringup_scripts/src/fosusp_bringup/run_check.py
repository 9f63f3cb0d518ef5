"""A run spec planned as the actuator plans it when asked to start it, without starting anything.

When the actuator (``bench_nodes.actuator_node``) is asked to start a run it builds the road
profile at its rate (:meth:`fosusp_core.run_spec.RunSpec.profile`: a CSV road is read then),
takes the spec's ramps or its own ``ramp_in`` / ``ramp_out``, and plans the run under its
limits (:func:`fosusp_core.actuation.plan_run`: the ramps within the road, stroke, velocity,
acceleration, e-stop travel), the limits being its bench file's or else its ``limits.*``
parameters. It refuses a run that does not plan, after the graph came up.
:func:`spec_refusal` makes the same plan from the parameters the actuator would be started
with (:meth:`fosusp_bringup.graph.Graph.parameters`) and says in one line, at the line of the
spec file (or of the bench configuration) that holds the value, why the run cannot be
played, so that ``fosusp up --run`` refuses it before any process starts.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from fosusp_core.actuation import ActuatorLimits, UnsafeProfileError
from fosusp_core.contract import ACTUATOR_PARAMS, BENCH, RATE_HZ
from fosusp_core.errors import FosuspError, ParameterError
from fosusp_core.run_spec import RunSpec, run_spec_from_dict

from fosusp_bringup.node_params import Locate, flat_parameters

if TYPE_CHECKING:
    from fosusp_core.yaml_files import YamlDocument

__all__ = ["actuator_limits", "actuator_setting", "limits_refusal", "spec_refusal"]

_SPECS = {s.name: s for s in ACTUATOR_PARAMS}
_LIMITS = ("stroke", "velocity", "acceleration", "stop_time")


def actuator_setting(flat: Mapping[str, Any], name: str) -> Any:
    """The actuator's parameter ``name`` from its flat parameters, else the contract's default."""
    return flat.get(name, _SPECS[name].default)


def actuator_limits(params: Mapping[str, Any]) -> tuple[ActuatorLimits, str]:
    """The actuator's limits as it takes them at configure, and where they come from.

    Parameters
    ----------
    params : mapping
        The actuator's parameters (nested sections allowed), as it is started with them.

    Returns
    -------
    limits : ActuatorLimits
        Its bench file's limits when it has a ``bench`` file, else its ``limits.*`` parameters.
    source : str
        ``bench file PATH``, or ``""`` for the ``limits.*`` parameters.

    Raises
    ------
    BenchFileError
        The bench file cannot be read or is wrong (:func:`bench_nodes.backends.bench_file.load_bench`).
    ParameterError
        The ``limits.*`` parameters are no limits (an e-stop from full velocity cannot end within ``stop_time``).

    Examples
    --------
    >>> limits, source = actuator_limits({"limits": {"stroke": 0.05}})
    >>> limits.stroke, source
    (0.05, '')
    """
    flat = flat_parameters(params)
    bench = str(actuator_setting(flat, BENCH.name)).strip()
    if bench:
        from bench_nodes.backends.bench_file import load_bench

        config = load_bench(bench, rate_hz=float(actuator_setting(flat, RATE_HZ.name)), who="the actuator")
        return config.limits, f"bench file {bench}"
    values = {n: float(actuator_setting(flat, f"limits.{n}")) for n in _LIMITS}
    return ActuatorLimits(**values), ""


def _length_key(road: Mapping[str, Any]) -> tuple[str, ...]:
    """The key of the spec that sets the road's length (its duration, or its CSV file)."""
    for key in ("duration", "path"):
        if key in road:
            return ("road", key)
    return ("road",)


def _ramps_from(spec: RunSpec, doc: YamlDocument, flat: Mapping[str, Any], locate: Locate) -> str:
    """Where each ramp the actuator takes is set: the spec's line, the configuration's, or its default."""
    parts = []
    for name, given in (("ramp_in", spec.ramp_in), ("ramp_out", spec.ramp_out)):
        if given is not None:
            parts.append(f"{name}: {doc.where((name,))}")
        elif name in flat:
            parts.append(f"{name}: {locate('actuator', name, False)[0]}")
        else:
            parts.append(f"{name}: the actuator's default")
    return ", ".join(parts)


def limits_refusal(params: Mapping[str, Any], locate: Locate) -> str:
    """Why the actuator would refuse its limits at configure, in one line; ``""`` if it takes them.

    Parameters
    ----------
    params : mapping
        The actuator's parameters, as it would be started with them.
    locate : Locate
        Where an actuator parameter was written (:func:`fosusp_bringup.node_params.in_config`).

    Returns
    -------
    str
        A bad bench file as ``[bench-file] ...``; limits that are none (an e-stop from full
        velocity cannot end within ``stop_time``) at the line of the offending limit.
    """
    from bench_nodes.backends.nidaqmx_errors import BenchFileError

    try:
        actuator_limits(params)
    except BenchFileError as e:
        return f"[{e.kind}] {e}"
    except ParameterError as e:  # a limit of the wrong sign, or too slow a stop for its velocity
        name = e.name.removeprefix("actuator limit ")
        where = locate("actuator", f"limits.{name if name in _LIMITS else 'acceleration'}", False)[0]
        return f"{where}: the actuator's limits: {e}"
    return ""


def spec_refusal(data: Mapping[str, Any], doc: YamlDocument, params: Mapping[str, Any], locate: Locate) -> str:
    """Why the actuator would refuse the run ``data``, in one line; ``""`` if it would play it.

    Parameters
    ----------
    data : mapping
        The run spec (a CSV road's ``path`` as the actuator will read it).
    doc : YamlDocument
        The spec file it was read from, for the line of a value.
    params : mapping
        The actuator's parameters, as it would be started with them.
    locate : Locate
        Where an actuator parameter was written (:func:`fosusp_bringup.node_params.in_config`).

    Returns
    -------
    str
        ``FILE:LINE: KEY = VALUE is not allowed: must be ...`` for a value of the spec (a CSV
        road that cannot be read, a band limit above the Nyquist frequency, ...); for a road
        shorter than its ramps, the road's length and where each ramp is set; for a limit, the
        first offending time and value and where that limit is set; else :func:`limits_refusal`'s.
    """
    problem = limits_refusal(params, locate)
    if problem:
        return problem
    flat = flat_parameters(params)
    fs = float(actuator_setting(flat, RATE_HZ.name))
    try:
        spec = run_spec_from_dict(dict(data))
        profile = spec.profile(fs)
    except ParameterError as e:
        return doc.located(e)
    except (FosuspError, ValueError) as e:
        return f"{doc.source}: the road does not build at the bench's {fs:g} Hz: {e}"
    limits, source = actuator_limits(params)
    try:  # the actuator's own call: its profile, the spec's ramps or its defaults, its limits
        spec.plan(
            fs,
            limits,
            ramp_in=float(actuator_setting(flat, "ramp_in")),
            ramp_out=float(actuator_setting(flat, "ramp_out")),
        )
    except UnsafeProfileError as e:
        if not source:  # the actuator's limits.* parameters: the one broken, where it is set
            name = f"limits.{'stroke' if e.quantity == 'e-stop travel' else e.quantity}"
            source = f"{name} = {e.limit:g} {e.unit}: {locate('actuator', name, False)[0]}"
        units = f" ({MM_HINT})" if spec.kind == "file" and looks_like_mm(e) else ""
        return f"{doc.where(('road',))}: the run breaks the actuator's limits ({source}): {e}{units}"
    except (FosuspError, ValueError) as e:  # what follows from the road's length: the ramps, its samples
        path = _length_key(spec.road)
        value = spec.road.get(path[-1]) if len(path) > 1 else spec.kind
        problem = f"{'.'.join(path)} = {value!r} (a {profile.z.size / fs:g} s road): the run cannot be played: {e}"
        return f"{doc.where(path)}: {problem} ({_ramps_from(spec, doc, flat, locate)})"
    return ""


MM_HINT = "a drive's displacement is in metres: this looks like millimetres"
"""Said of a drive file whose peak is :func:`looks_like_mm`."""


def looks_like_mm(e: UnsafeProfileError) -> bool:
    """A displacement 50 times its limit or more: what a drive file written in millimetres gives."""
    return e.quantity == "stroke" and abs(e.peak) >= 50.0 * e.limit
