"""Before the graph comes up: would the drive's current limit clamp a run? A warning, not a refusal.

The motor drive is never commanded beyond its current limit (the simulated rig's
``drive.current_limit``; on the lab, the bench file's ``outputs.current.limit``): a larger
current is clamped and counted, and ``fosusp validate`` and the campaign report flag the run
afterwards (:func:`fosusp_core.records.clamp_note`). This module says it before: each distinct
run (its planned commands and its strut) is forecast with the offline loop
(:func:`fosusp_core.current_forecast.forecast_clamps`, with the simulated rig's servo and drive),
once, and a run whose forecast clamps gets one warning line: the runs, the peak current asked,
the limit and where it is set, the share of samples beyond it and what to do.

Why a warning and not a refusal
-------------------------------
An unsafe profile is refused because it would move the rig beyond what it can hold. A clamped
current is not that: the clamp is the drive's own last-line limit, it only ever makes the
motor's force smaller than the network asks, and the rig's safety is held elsewhere (the
actuator's limits, refused before this; the load limit and the passivity guard, during the run).
What the clamp costs is the test: over the clamped samples the rig did not emulate the designed
strut. Whether that is acceptable is the lab's call (a bump's few clamped samples may be), and
the forecast is a model's, not the run's. So the campaign still runs, after the warning, and
the forecast is kept in its index (``predicted_drive_current``) beside the counted clamps of
each run's summary.

``fosusp up --run`` warns alike (:func:`run_warning`): on the simulated graph with its rig's
drive; on the lab's emulating graph (``--hw --emulate``) with the bench file's limit (its
``emulation.current.limit`` on a hardware-timed loop, else ``outputs.current.limit``), the
declared loop delay and drive bandwidth, and an ideal servo.

Only an emulated network draws drive current: the simulated graph's emulation
(:func:`fosusp_bringup.sim_emulation.emulates`) of a strut with a network. A built network, a
monitored one or a passive strut is not forecast.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fosusp_core.current_forecast import clamped_share, forecast_clamps
from fosusp_core.drive_limit import CurrentLimit, LimitState, limit_summary

if TYPE_CHECKING:
    from fosusp_core.actuation import CommandPlan
    from fosusp_core.campaign import CampaignRun
    from fosusp_core.hil import ActuatorDynamics
    from fosusp_core.model_gap import BenchLoop
    from fosusp_core.quarter_car import QuarterCar

    from fosusp_bringup.graph import Graph
    from fosusp_bringup.graph_config import GraphConfig

__all__ = [
    "DriveSetup",
    "simulated_drive",
    "spec_key",
    "forecast_runs",
    "clamp_warning",
    "forecast_record",
    "graph_drive",
    "run_warning",
]

TO_DO = (
    "give the drive a larger limit if it allows it, play a lower road or speed, or play it "
    "knowing its report will flag the run"
)
"""What a clamp warning advises (the drive's limit, the road, or accepting it)."""


@dataclass(frozen=True, kw_only=True)
class DriveSetup:
    """The drive a run's current is forecast for: its limit, where it is set, and the loop.

    Parameters
    ----------
    limit : CurrentLimit
        The drive's current limit.
    source : str
        Where the limit is set, for the warning (``nodes.sim_rig.drive.current_limit, FILE:LINE``).
    fs : float
        The loop's rate [Hz].
    loop : BenchLoop
        The emulated drive's delay and lag, the Oustaloup realisation.
    actuator : ActuatorDynamics or None
        The servo (``None``: ideal).
    force_per_current : float or None
        Motor force constant [N/A] (``None``: ``sqrt(Ke)``).
    """

    limit: CurrentLimit
    source: str
    fs: float
    loop: BenchLoop
    actuator: ActuatorDynamics | None = None
    force_per_current: float | None = None


def simulated_drive(config: GraphConfig, source: str) -> DriveSetup | None:
    """The simulated rig's drive as ``config`` starts it; ``None`` when the graph does not emulate.

    Parameters
    ----------
    config : GraphConfig
        The simulated graph's settings (a campaign's overrides merged in).
    source : str
        Where ``drive.current_limit`` is set, for the warning.
    """
    from fosusp_core.model_gap import BenchLoop

    from fosusp_bringup.sim_emulation import emulates, setting
    from fosusp_core import hil

    if not emulates(config):
        return None

    def f(name: str) -> float:
        return float(setting(config, "sim_rig", name))

    kf = f("force_per_current")
    loop = BenchLoop(
        electrical="emulated",
        drive=hil.DriveDynamics(delay=f("drive.delay"), bandwidth=f("drive.bandwidth")),
        cells=int(setting(config, "sim_rig", "oustaloup.cells")),
        band=(f("oustaloup.band_low"), f("oustaloup.band_high")),
    )
    actuator = hil.ActuatorDynamics(
        natural_frequency=f("actuator.natural_frequency"), damping=f("actuator.damping"), delay=f("actuator.delay")
    )
    return DriveSetup(
        limit=CurrentLimit(limit=f("drive.current_limit")),
        source=source,
        fs=config.rate_hz,
        loop=loop,
        actuator=actuator,
        force_per_current=kf if kf > 0 else None,
    )


def spec_key(spec: Mapping[str, Any]) -> str:
    """One text per distinct run spec: runs with equal keys are planned alike."""
    return json.dumps(spec, sort_keys=True)


def forecast_runs(
    runs: Sequence[CampaignRun],
    plans: Mapping[str, CommandPlan],
    drive: DriveSetup,
    strut: Callable[[str], QuarterCar],
) -> list[tuple[list[CampaignRun], LimitState]]:
    """Each distinct run (spec and strut) forecast once: its runs and the limit's forecast state.

    Parameters
    ----------
    runs : sequence of CampaignRun
        The campaign's runs.
    plans : mapping
        :func:`spec_key` of a run's spec -> the actuator's plan of it.
    drive : DriveSetup
        The drive (:func:`simulated_drive`).
    strut : callable
        A suspension spec (``CampaignRun.suspension_spec``) -> the strut on the rig.

    Returns
    -------
    list of (list of CampaignRun, LimitState)
        In the order of the runs' first appearance (:func:`fosusp_core.current_forecast.forecast_clamps`);
        the runs of a strut without a network (it draws no current) are left out.
    """
    groups: dict[tuple[str, str], list[CampaignRun]] = {}
    for run in runs:
        groups.setdefault((spec_key(run.spec), run.suspension_spec), []).append(run)
    cars: dict[str, QuarterCar] = {}
    out = []
    for (key, sus), members in groups.items():
        car = cars[sus] if sus in cars else cars.setdefault(sus, strut(sus))
        if car.inerter is None or car.inerter.network is None:
            continue
        out.append((members, _forecast(car, plans[key].z, drive)))
    return out


def _forecast(car: QuarterCar, commands: Any, drive: DriveSetup) -> LimitState:
    """:func:`~fosusp_core.current_forecast.forecast_clamps` of ``commands`` [m] on ``drive``."""
    return forecast_clamps(
        car,
        commands,
        drive.fs,
        drive.limit,
        loop=drive.loop,
        actuator=drive.actuator,
        force_per_current=drive.force_per_current,
    )


def clamp_warning(what: str, state: LimitState, drive: DriveSetup) -> str:
    """The warning line for a run whose forecast clamps (``""`` when it does not).

    Examples
    --------
    >>> from fosusp_core.model_gap import BenchLoop
    >>> d = DriveSetup(limit=CurrentLimit(limit=10.0), source="drive.current_limit", fs=1e3, loop=BenchLoop())
    >>> line = clamp_warning("run a", LimitState(samples=8000, clamps=200, peak=18.3), d)
    >>> line[: line.index(" (forecast)")]
    'run a would ask the drive up to 18.3 A, beyond its limit of ±10 A (drive.current_limit) on 2.5 % of its samples'
    >>> clamp_warning("run a", LimitState(samples=8000, clamps=0, peak=9.0), d)
    ''
    """
    if state.clamps == 0:
        return ""
    return (
        f"{what} would ask the drive up to {state.peak:.3g} A, beyond its limit of ±{drive.limit.limit:g} A "
        f"({drive.source}) on {100 * clamped_share(state):.2g} % of its samples (forecast): clamped there, the "
        f"rig does not emulate the designed strut; {TO_DO}"
    )


def forecast_record(drive: DriveSetup, state: LimitState) -> dict[str, Any]:
    """A forecast as a run's index keeps it: the run summary's terms (:func:`~fosusp_core.drive_limit.limit_summary`).

    Examples
    --------
    >>> from fosusp_core.model_gap import BenchLoop
    >>> d = DriveSetup(limit=CurrentLimit(limit=10.0), source="", fs=1e3, loop=BenchLoop())
    >>> forecast_record(d, LimitState(samples=8000, clamps=200, peak=12.0))
    {'limit_A': 10.0, 'clamps': 200, 'samples': 8000, 'peak_A': 12.0}
    """
    return limit_summary(drive.limit, state)


def graph_drive(graph: Graph, source: str) -> DriveSetup | None:
    """The drive of the graph ``fosusp up`` brings up; ``None`` when it emulates no network.

    Parameters
    ----------
    graph : Graph
        The session's graph: simulated, or the lab's (its bench file and emulation plan).
    source : str
        Where the simulated rig's ``drive.current_limit`` is set, for the warning.
    """
    if graph.bench is None:
        return simulated_drive(graph.config, source)
    plan = graph.emulation
    if plan is None:  # monitor mode: the built network on the motor, no drive current
        return None
    from bench_nodes.backends.bench_file import load_bench
    from fosusp_core.model_gap import BenchLoop

    from fosusp_core import hil

    bench = load_bench(graph.bench)
    hw = plan.hw_timed and bench.emulation is not None
    limit = bench.emulation.current.limit if hw and bench.emulation is not None else bench.output.current_limit
    from fosusp_core.contract import PARAMS_BY_NODE

    from fosusp_bringup.node_params import flat_parameters

    given = flat_parameters(graph.parameters("circuit_model"))
    defaults = {p.name: p.default for p in PARAMS_BY_NODE["circuit_model"]}

    def f(name: str) -> float:
        return float(given.get(name, defaults[name]))

    kf = f("force_per_current")
    loop = BenchLoop(
        electrical="emulated",
        drive=hil.DriveDynamics(delay=plan.guard_delay, bandwidth=plan.delay.drive_bandwidth),
        cells=int(f("oustaloup.cells")),
        band=(f("oustaloup.band_low"), f("oustaloup.band_high")),
    )
    key = "emulation.current.limit" if hw else "outputs.current.limit"
    return DriveSetup(
        limit=CurrentLimit(limit=limit),
        source=f"{key} of bench file {bench.source}",
        fs=bench.rate_hz,
        loop=loop,
        force_per_current=kf if kf > 0 else None,
    )


def run_warning(spec: Mapping[str, Any], actuator: Mapping[str, Any], drive: DriveSetup, car: QuarterCar) -> str:
    """The clamp warning of one run spec the actuator would play (``""``: the limit holds it).

    Parameters
    ----------
    spec : mapping
        The run spec, one the actuator plays (:func:`fosusp_bringup.run_check.spec_refusal` says ``""``).
    actuator : mapping
        The actuator's parameters, as it is started with them (its limits, ramps and rate).
    drive : DriveSetup
        The drive (:func:`graph_drive`).
    car : QuarterCar
        The strut on the rig.
    """
    from fosusp_core.run_spec import run_spec_from_dict

    from fosusp_bringup.node_params import flat_parameters
    from fosusp_bringup.run_check import actuator_limits, actuator_setting

    if car.inerter is None or car.inerter.network is None:
        return ""
    flat = flat_parameters(actuator)
    fs = float(actuator_setting(flat, "rate_hz"))
    ramps = float(actuator_setting(flat, "ramp_in")), float(actuator_setting(flat, "ramp_out"))
    run = run_spec_from_dict(dict(spec))
    _, plan = run.plan(fs, actuator_limits(actuator)[0], ramp_in=ramps[0], ramp_out=ramps[1])
    return clamp_warning(f"the run ({car.name}, road {run.kind})", _forecast(car, plan.z, drive), drive)
