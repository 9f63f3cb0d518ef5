"""A campaign folder read into numbers: every completed run's indices and models, and the campaign's.

:func:`fosusp_bringup.campaign_report.load_campaign_results` builds a :class:`CampaignResults`;
the report's tables (:mod:`fosusp_bringup.campaign_tables`), figures and ``results.json`` are
made from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from fosusp_core.model_gap import RunPrediction
    from fosusp_core.quarter_car import QuarterCar

__all__ = ["STOPPED", "ReportedRun", "CampaignResults"]

STOPPED = "stopped"
"""The campaign index's status of a run the operator stopped (``fosusp campaign run``, Ctrl-C)."""


@dataclass(frozen=True)
class ReportedRun:
    """The indices of one completed run.

    Attributes
    ----------
    run_id, suspension, road : str
        Run, suspension and road names.
    speed : float
        Vehicle speed [m/s].
    repetition : int
        Repetition index.
    bag : Path
        The run's bag folder.
    discard : (float, float)
        Ramp-in and ramp-out left out [s].
    window : (float, float)
        Evaluated window [s from the first sample].
    samples : int
        Samples in the window.
    seed : int or None
        The road seed the run played (ISO 8608 roads: the road's seed plus the repetition);
        ``None`` for other roads.
    samples_missing : int
        Samples the record lost (gaps in its sequence): the indices are over those held,
        and no model is computed (its drive would not be continuous).
    fs : float
        Sample rate [Hz].
    rms : dict
        RMS per index in SI units (body acc [m/s^2], working space [m], tyre load [N]).
    ptp : dict
        Peak-to-peak per index over the whole record (bump roads; empty otherwise).
    manifest : dict
        The run manifest.
    model : RunPrediction or None
        The models of the run (:func:`fosusp_core.model_gap.predict_run`); ``None`` when they
        could not be computed, ``model_note`` says why.
    car : QuarterCar or None
        The strut the bag's manifest keeps, that the models are of; ``None`` when it cannot
        be loaded.
    current_clamps : int
        Drive current commands clamped at the drive's limit, as the run's summaries count them
        (:func:`fosusp_core.records.drive_clamps`); ``clamp_note`` says it in one line
        (:func:`fosusp_core.records.clamp_note`), ``""`` when there were none.
    predicted_clamps : int or None
        The clamps the campaign's check forecast for the run before it was played
        (``campaign.json`` ``predicted_drive_current``, :mod:`fosusp_bringup.current_check`);
        ``None`` when none was forecast (no emulated network, or an index from before).
    """

    run_id: str
    suspension: str
    road: str
    speed: float
    repetition: int
    bag: Path
    discard: tuple[float, float]
    window: tuple[float, float]
    samples: int
    fs: float
    rms: dict[str, float]
    ptp: dict[str, float]
    manifest: dict[str, Any]
    model: RunPrediction | None = None
    model_note: str = ""
    samples_missing: int = 0
    seed: int | None = None
    car: QuarterCar | None = None
    current_clamps: int = 0
    clamp_note: str = ""
    predicted_clamps: int | None = None


@dataclass
class CampaignResults:
    """A campaign folder read into numbers, plus the arrays the figures need.

    ``roads`` maps road names to their specs, in campaign order. ``traces`` hold the
    representative run (lowest repetition) of every road, suspension and speed:
    ``{(road, suspension, speed): {"t", "actuator_disp", <indices>, "mask"}}``.
    """

    folder: Path
    name: str
    reference: str
    suspensions: list[str]
    speeds: list[float]
    has_bump: bool
    roads: dict[str, dict[str, Any]]
    runs: list[ReportedRun]
    failed: list[dict[str, Any]]
    missing: list[str]
    traces: dict[tuple[str, str, float], dict[str, Any]] = field(default_factory=dict)
    replayed: dict[str, int] = field(default_factory=dict)
    """Runs played again by ``--resume``, by how their attempt before the last ended (its status)."""

    @property
    def stopped(self) -> int:
        """How many of the runs not reported the operator stopped (the others failed)."""
        return sum(1 for f in self.failed if f.get("status") == STOPPED)

    def tally(self) -> str:
        """The runs counted as ``fosusp campaign run`` counts them, with those not run.

        Examples
        --------
        >>> stopped = [{"status": "stopped"}]
        >>> res = CampaignResults(Path("c"), "c", "p", ["p"], [10.0], False, {}, [], stopped, ["a", "b"])
        >>> res.tally()
        '0 completed run(s), 0 failed, 1 stopped, 2 not run'
        """
        failed = len(self.failed) - self.stopped
        return (
            f"{len(self.runs)} completed run(s), {failed} failed, {self.stopped} stopped, {len(self.missing)} not run"
        )

    def replays(self) -> str:
        """The runs played again, in words; ``""`` without any.

        Examples
        --------
        >>> res = CampaignResults(Path("c"), "c", "p", ["p"], [10.0], False, {}, [], [], [])
        >>> res.replayed = {"stopped": 2, "failed": 1}
        >>> res.replays()
        '2 runs were played again after a stop and 1 after a failure (each attempt is in campaign.json)'
        """
        words = {STOPPED: "a stop", "failed": "a failure"}
        parts = [(n, words.get(status, f"an end as {status}")) for status, n in self.replayed.items() if n]
        if not parts:
            return ""
        (n0, how0), *rest = parts
        text = f"{n0} run{'s were' if n0 != 1 else ' was'} played again after {how0}"
        text += "".join(f" and {n} after {how}" for n, how in rest)
        return text + " (each attempt is in campaign.json)"

    def is_bump(self, road: str) -> bool:
        return self.roads.get(road, {}).get("type") == "bump"
