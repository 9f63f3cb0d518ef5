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

    from fosusp_bringup.graph_config import GraphConfig

__all__ = [
    "DriveSetup",
    "simulated_drive",
    "spec_key",
    "forecast_runs",
    "clamp_warning",
    "forecast_record",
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
        state = forecast_clamps(
            car,
            plans[key].z,
            drive.fs,
            drive.limit,
            loop=drive.loop,
            actuator=drive.actuator,
            force_per_current=drive.force_per_current,
        )
        out.append((members, state))
    return out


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
