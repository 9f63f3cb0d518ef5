"""A campaign's inputs checked before its graph comes up: a refusal starts nothing and writes nothing.

:func:`fosusp_core.campaign.load_campaign` checks the campaign file and each run's spec;
:func:`check_campaign` checks what depends on the bench, with the checks the nodes apply
themselves when they start, run here without starting them:

- each suspension YAML, as the rig and the circuit model read it
  (:func:`fosusp_bringup.fileio.load_suspension`: :func:`fosusp_core.quarter_car.from_dict`);
- every parameter each node of the simulated graph would be started with (the bench
  configuration, the campaign's ``bench.nodes`` overrides merged in): a name the node does not
  declare, a value of the wrong type or out of its range (:meth:`fosusp_core.contract.ParamSpec.refusal`
  on the node's tuple in :data:`fosusp_core.contract.PARAMS_BY_NODE`);
- a node's ``bench`` file (:func:`bench_nodes.backends.bench_file.load_bench`), the
  actuator's limits (:class:`fosusp_core.actuation.ActuatorLimits`);
- every run as the actuator plans it when asked to start it, with the same call
  (:meth:`fosusp_core.run_spec.RunSpec.plan`: the road at the bench rate, the ramps, the
  stroke, velocity, acceleration and e-stop travel against the limits the actuator will hold,
  its bench file's or its parameters with the campaign's overrides). A run that breaks a limit
  is refused here, naming the run, the quantity's peak, the limit and where it is set, and what
  to change: the profile is deterministic, so the actuator would refuse it when it came.
- every distinct run of a strut the graph emulates, forecast through the offline loop for the
  drive current it would ask (:mod:`fosusp_bringup.current_check`): a run the drive's current
  limit would clamp is warned of, not refused (:class:`CheckedCampaign` ``warnings``).

Every refusal is one :class:`~fosusp_core.campaign.CampaignError` line naming the file and line
of the value (the campaign file's, or the bench configuration's), the key, the value and what
is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fosusp_core.actuation import ActuatorLimits, CommandPlan, UnsafeProfileError
from fosusp_core.campaign import UNSAFE_EMULATION, Campaign, CampaignError, CampaignRun, dotted
from fosusp_core.contract import ACTUATOR_PARAMS, BENCH, RATE_HZ, ParamSpec
from fosusp_core.errors import FosuspError, ParameterError
from fosusp_core.quarter_car import preset_name
from fosusp_core.run_spec import run_spec_from_dict
from fosusp_core.yaml_files import YamlDocument

from fosusp_bringup.current_check import spec_key
from fosusp_bringup.fileio import ConfigError, load_suspension, read_yaml
from fosusp_bringup.graph_config import GRAPH_WIDE, NODES, GraphConfig, graph_wide_refusal, load_config
from fosusp_bringup.node_params import flat_parameters, has_path, in_config, parameters_problem

__all__ = ["CheckedCampaign", "check_campaign"]


@dataclass(frozen=True)
class CheckedCampaign:
    """A campaign that passed its checks: the graph's configuration and what to warn of.

    Attributes
    ----------
    config : GraphConfig
        The configuration the graph is started with: the bench configuration, the campaign's
        overrides, the first run's suspension.
    drive_current : dict
        Run id -> the drive current limit's forecast of the run, in the run summary's terms
        (:func:`fosusp_bringup.current_check.forecast_record`); empty when the graph emulates no
        network, and only runs of a strut with a network.
    warnings : tuple of str
        One line per distinct run the drive's limit would clamp
        (:func:`fosusp_bringup.current_check.clamp_warning`): the campaign still runs.
    """

    config: GraphConfig
    drive_current: dict[str, dict[str, Any]]
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class _Origin:
    """Where a node parameter's value was written: the campaign's overrides, else the bench configuration."""

    campaign: Campaign
    config: YamlDocument

    def of(self, node: str, name: str, key: bool = False) -> tuple[str, str]:
        """``(FILE:LINE, key as written there)`` of parameter ``name`` of ``node``."""
        ours = ("bench", "nodes", node, *name.split("."))
        if has_path(self.campaign.bench, ours[1:]):
            return self.campaign.where(ours, key=key), dotted(ours)
        return in_config(self.config)(node, name, key)


def _node_names(campaign: Campaign) -> None:
    known = [n for n, _ in NODES]
    for node, section in campaign.bench.get("nodes", {}).items():
        if node not in known:
            where = campaign.where(("bench", "nodes", node), key=True)
            raise CampaignError(f"{where}: unknown node {node!r} under bench.nodes; known: {', '.join(known)}")
        if isinstance(section, Mapping) and (problem := graph_wide_refusal(node, section, campaign.bench)):
            key = next(k for k in GRAPH_WIDE if k in section)
            raise CampaignError(f"{campaign.where(('bench', 'nodes', node, key), key=True)}: bench.{problem}")


def _suspensions(campaign: Campaign) -> None:
    for name, spec in campaign.suspensions.items():
        if preset_name(spec) is not None:
            continue  # the campaign's loader knows the presets
        try:
            load_suspension(spec)
        except ConfigError as e:
            raise CampaignError(f"{e} (suspension {name} of {campaign.where(('suspensions', name))})") from e


def _emulations(campaign: Campaign, merged: GraphConfig) -> None:
    """Each strut's emulation on the simulated rig against its delay margins
    (:func:`~fosusp_bringup.sim_emulation.check_simulated_emulation`), refused at its line."""
    from fosusp_bringup.emulation_gate import EmulationRefused
    from fosusp_bringup.sim_emulation import check_simulated_emulation

    for name, spec in campaign.suspensions.items():
        try:
            check_simulated_emulation(merged, suspension=spec)
        except EmulationRefused as e:
            raise CampaignError(f"{campaign.where(('suspensions', name))}: suspension {name}: {e}") from e


def _value(params: Mapping[str, Any], spec: ParamSpec) -> Any:
    return params.get(spec.name, spec.default)


def _bench_files(params: Mapping[str, Mapping[str, Any]], origin: _Origin) -> dict[str, Any]:
    """Each node's ``bench`` file, read and checked as the node reads it (at the node's rate)."""
    benches: dict[str, Any] = {}
    for node, values in params.items():
        path = str(_value(values, BENCH)).strip()
        if not path:
            continue
        from bench_nodes.backends.bench_file import BenchFileError, load_bench

        try:
            benches[node] = load_bench(path, rate_hz=float(_value(values, RATE_HZ)), who=f"the {node}")
        except BenchFileError as e:
            raise CampaignError(f"{origin.of(node, BENCH.name)[0]}: {e}") from e
    return benches


def _limits(params: Mapping[str, Any], bench: Any, origin: _Origin) -> ActuatorLimits:
    """The actuator's limits, as it takes them at configure: its bench file's, else its parameters."""
    if bench is not None:  # read once by the check, as the actuator reads it
        limits: ActuatorLimits = bench.limits
        return limits
    from fosusp_bringup.run_check import actuator_limits

    try:
        return actuator_limits(params)[0]  # params hold no bench file here: its limits.* parameters
    except FosuspError as e:
        raise CampaignError(f"{origin.of('actuator', 'limits.stroke')[0]}: the actuator's limits: {e}") from e


_LIMIT_OF = {"stroke": "stroke", "velocity": "velocity", "acceleration": "acceleration", "e-stop travel": "stroke"}
"""The limit each quantity of a refusal is held to (an e-stop must end within the stroke)."""
_TO_DO = {
    "stroke": "a lower road (a bump's height, a milder ISO class) or a larger limits.stroke",
    "e-stop travel": "a lower or slower road (height, class, speed, band_limit) or a larger limits.stroke",
    "velocity": "a lower speed or band_limit, a lower road, or a larger limits.velocity",
    "acceleration": "a lower band_limit or speed, or a larger limits.acceleration",
}


def _limit_source(quantity: str, bench: Any, origin: _Origin) -> str:
    """Where the limit a refusal names is set: the actuator's bench file, else its ``limits.*`` parameter."""
    if bench is not None:
        return f"the limits of bench file {bench.source}"
    where, key = origin.of("actuator", f"limits.{_LIMIT_OF[quantity]}")
    return f"{key}, {where}"


def _unsafe(campaign: Campaign, run: CampaignRun, e: UnsafeProfileError, source: str, refused: int) -> str:
    """The pre-check's line for a run the actuator would refuse: the run, the peak, the limit, what to do."""
    q, u = e.quantity, e.unit
    others = f"{refused} of the {len(campaign.runs)} runs would be refused" if refused > 1 else "it would be refused"
    where = campaign.where(campaign.road_path(run.road), key=True)
    return (
        f"{where}: run {run.run_id} (road {run.road} at {run.speed:g} m/s) "
        f"breaks an actuator limit: {q} peaks at {e.peak:+.4g} {u} at t = {e.peak_time:.3f} s; the limit is "
        f"±{e.limit:g} {u} ({source}), first crossed at t = {e.time:.3f} s ({e.value:+.4g} {u}); {others}: "
        f"give {_drive_to_do(e) if run.spec['road']['type'] == 'file' else _TO_DO[q]}"
    )


def _drive_to_do(e: UnsafeProfileError) -> str:
    """What to change for a drive file: its own displacement (in metres: see ``looks_like_mm``)."""
    from fosusp_bringup.run_check import MM_HINT, looks_like_mm

    units = f" ({MM_HINT})" if looks_like_mm(e) else ""
    return f"a drive within the limit{units}, or a larger limits.{_LIMIT_OF[e.quantity]}"


def _plans(campaign: Campaign, params: Mapping[str, Any], bench: Any, origin: _Origin) -> dict[str, CommandPlan]:
    """Plan every run as the actuator will (once per distinct spec), its limits included.

    A run whose plan breaks a limit is refused here, before any process starts, naming the first
    such run and how many there are; a road that cannot be played is refused with its length.
    Returns each distinct spec's plan (:func:`~fosusp_bringup.current_check.spec_key`).
    """
    limits = _limits(params, bench, origin)
    specs = {s.name: s for s in ACTUATOR_PARAMS}
    fs = float(_value(params, RATE_HZ))
    ramps = float(_value(params, specs["ramp_in"])), float(_value(params, specs["ramp_out"]))
    planned: dict[str, CommandPlan | UnsafeProfileError] = {}
    first: tuple[CampaignRun, UnsafeProfileError] | None = None
    for run in campaign.runs:
        key = spec_key(run.spec)
        if key not in planned:
            planned[key] = _plan(campaign, run, fs, limits, ramps)
        unsafe = planned[key]
        if isinstance(unsafe, UnsafeProfileError) and first is None:
            first = (run, unsafe)
    if first is not None:
        refused = sum(1 for run in campaign.runs if isinstance(planned[spec_key(run.spec)], UnsafeProfileError))
        source = _limit_source(first[1].quantity, bench, origin)
        raise CampaignError(_unsafe(campaign, first[0], first[1], source, refused)) from first[1]
    return {k: p for k, p in planned.items() if not isinstance(p, UnsafeProfileError)}


def _plan(
    campaign: Campaign, run: CampaignRun, fs: float, limits: ActuatorLimits, ramps: tuple[float, float]
) -> CommandPlan | UnsafeProfileError:
    """Plan ``run`` with the actuator's own call: its plan, or why the actuator would refuse it."""
    try:
        return run_spec_from_dict(run.spec).plan(fs, limits, ramp_in=ramps[0], ramp_out=ramps[1])[1]
    except UnsafeProfileError as e:
        return e.with_traceback(None)  # kept for the message: not the frames, which hold the whole plan
    except (FosuspError, ValueError) as e:
        if isinstance(e, ParameterError) and e.name.startswith("band limit") and campaign.band_limit is not None:
            # Below the Nyquist frequency of the bench's rate, which the campaign file cannot know.
            at = ("band_limit",)
            problem = f"band_limit = {e.value!r} is not allowed: must be {e.allowed} at the bench's {fs:g} Hz"
            raise CampaignError(f"{campaign.where(at)}: {problem}") from e
        # What the plan refuses here follows from the road's length (ramps, samples, the whole bump).
        key = "path" if run.spec["road"]["type"] == "file" else "duration"
        path = (*campaign.road_path(run.road), key)
        problem = f"{dotted(path)} = {run.spec['road'][key]!r}: run {run.run_id} cannot be played: {e}"
        raise CampaignError(f"{campaign.where(path)}: {problem}") from e


def _currents(
    campaign: Campaign, merged: GraphConfig, plans: Mapping[str, CommandPlan], origin: _Origin
) -> CheckedCampaign:
    """Each distinct run's drive current forecast (:mod:`fosusp_bringup.current_check`) and its warnings."""
    from fosusp_bringup import project_root
    from fosusp_bringup.current_check import clamp_warning, forecast_record, forecast_runs, simulated_drive
    from fosusp_bringup.fileio import load_strut

    where, key = origin.of("sim_rig", "drive.current_limit")
    drive = simulated_drive(merged, f"{key}, {where}")
    if drive is None:
        return CheckedCampaign(merged, {})
    try:  # the rig's own model of the strut: what it refuses, the rig would refuse when it starts
        forecasts = forecast_runs(campaign.runs, plans, drive, lambda spec: load_strut(spec, base=project_root()))
    except (FosuspError, ConfigError) as e:
        at = campaign.where(("suspensions",))
        raise CampaignError(f"{at}: the drive current forecast of the campaign's struts failed: {e}") from e
    records, warnings = {}, []
    for runs, state in forecasts:
        records.update({r.run_id: forecast_record(drive, state) for r in runs})
        first = runs[0]
        ids = ", ".join(r.run_id for r in runs)
        what = f"run{'s' if len(runs) > 1 else ''} {ids} ({first.suspension}, road {first.road} at {first.speed:g} m/s)"
        if line := clamp_warning(what, state, drive):
            warnings.append(line)
    return CheckedCampaign(merged, records, tuple(warnings))


def check_campaign(campaign: Campaign, config: str | Path) -> CheckedCampaign:
    """Check every input of ``campaign`` on the bench configuration ``config``, starting nothing.

    Parameters
    ----------
    campaign : Campaign
        A loaded campaign (:func:`fosusp_core.campaign.load_campaign`).
    config : str or Path
        The bench configuration (``config/bench_sim.yaml``).

    Returns
    -------
    CheckedCampaign
        The configuration the graph is started with (``config``, the campaign's overrides, the
        first run's suspension), each run's drive current forecast and the runs the drive's
        current limit would clamp (warned of, not refused: :mod:`fosusp_bringup.current_check`).

    Raises
    ------
    CampaignError
        One line: ``FILE:LINE: KEY = VALUE is not allowed: must be ...`` (see the module notes).
    """
    try:
        cfg = load_config(config)
        _, doc = read_yaml(config)
        _node_names(campaign)
        nodes = campaign.bench.get("nodes") or {}
        unsafe = {UNSAFE_EMULATION: True} if campaign.bench.get(UNSAFE_EMULATION) else {}
        merged = cfg.with_(suspension=campaign.runs[0].suspension_spec, **({"nodes": nodes} if nodes else {}), **unsafe)
    except ConfigError as e:
        raise CampaignError(str(e)) from e
    _suspensions(campaign)
    _emulations(campaign, merged)
    origin = _Origin(campaign, doc)
    params = {node: flat_parameters(merged.node_parameters(node, Path("runs"))) for node, _ in NODES}
    for node, values in params.items():
        problem = parameters_problem(node, values, origin.of)
        if problem:
            raise CampaignError(problem)
    benches = _bench_files(params, origin)
    plans = _plans(campaign, params["actuator"], benches.get("actuator"), origin)
    return _currents(campaign, merged, plans, origin)
