"""The indices of a suspension for one study (road class, speeds, bump), and their JSON form.

Only glue: every number comes from ``fosusp_core`` (``simulate.rms_exact``,
``quarter_car.peak_gains``, ``simulate.bump_response``, ``simulate.lift_off``, ``metrics.improvement``).
The JSON keys spell their units out (``body_acc_rms_m_s2``) so a results file reads without this code.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from fosusp_core.errors import ParameterError
from fosusp_core.network_passivity import PassivityVerdict, check_car
from fosusp_core.quarter_car import (
    GAIN_UNITS,
    INDICES,
    UNIT_SUFFIX,
    UNITS,
    PeakGains,
    QuarterCar,
    peak_gains,
)
from fosusp_core.road import iso_level
from fosusp_core.simulate import BUMP_LEAD_IN, Indices, LiftOff, bump_response, lift_off, rms_exact

if TYPE_CHECKING:
    from fosusp_core.simulate import Method

__all__ = [
    "Bump",
    "Scenario",
    "SuspensionResult",
    "evaluate",
    "BUMP_METHOD",
    "index_key",
    "lift_off_json",
    "lift_off_line",
    "ROAD_LIFT_RATIO",
    "road_lift_off",
    "road_lift_off_line",
    "peak_cell",
    "peaks_json",
    "result_json",
    "results_json",
    "study_json",
    "UNIT_SUFFIX",
    "GAIN_SUFFIX",
]

BUMP_METHOD: Method = "fft"
"""How :func:`evaluate` computes the bump: the exact response, fractional elements exact.

Like the exact RMS it needs no state space, so every network with a frequency response has a
bump too (a coefficient form with non-commensurate orders, whose Oustaloup state space is out
of reach of double precision, included). At 1 kHz it is within 0.04 % of the same response at
8 kHz for the shipped suspensions, against 0.13 % for the first-order-hold state space, and
takes no longer (0.01-0.05 s).
"""

GAIN_SUFFIX: Mapping[str, str] = {"body_acc": "m_s2_per_m", "working_space": "m_per_m", "tyre_load": "N_per_m"}
"""JSON key suffix of each index's gain per metre of road displacement."""


@dataclass(frozen=True)
class Bump:
    """The 1 - cos bump of the peak-to-peak test.

    Parameters
    ----------
    height : float
        Bump height [m], finite and non-zero (negative: a pothole).
    length : float
        Bump length along the road [m], > 0.
    speed : float
        Vehicle speed over the bump [m/s], > 0.
    """

    height: float = 0.05
    length: float = 0.3
    speed: float = 10.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.height) and self.height != 0):
            raise ParameterError("bump height", self.height, "a finite non-zero number [m]")
        for name, value, unit in (("length", self.length, "m"), ("speed", self.speed, "m/s")):
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"bump {name}", value, f"a finite number > 0 {unit}")


@dataclass(frozen=True)
class Scenario:
    """What is computed for every suspension.

    Parameters
    ----------
    road_class : str
        ISO 8608 class ``"A"`` .. ``"H"`` of the random road.
    speeds : sequence of float
        Vehicle speeds for the RMS indices [m/s], each > 0.
    bump : Bump
        The bump for the peak-to-peak indices.
    """

    road_class: str = "C"
    speeds: tuple[float, ...] = (10.0, 20.0, 30.0)
    bump: Bump = field(default_factory=Bump)

    def __post_init__(self) -> None:
        object.__setattr__(self, "road_class", str(self.road_class).strip().upper())
        iso_level(self.road_class)  # raises ParameterError naming the allowed classes
        if not self.speeds:
            raise ParameterError("speeds", list(self.speeds), "at least one speed > 0 m/s")
        for v in self.speeds:
            if not (math.isfinite(v) and v > 0):
                raise ParameterError("speed", v, "a finite number > 0 m/s")
        if len(set(self.speeds)) != len(self.speeds):
            raise ParameterError("speeds", list(self.speeds), "distinct speeds [m/s]")


@dataclass(frozen=True)
class SuspensionResult:
    """The indices of one suspension in one study (SI units).

    Attributes
    ----------
    name : str
        The suspension's label.
    source : str
        Where it came from (a file path or ``preset:NAME``).
    rms : dict of float to Indices
        Speed [m/s] -> exact RMS (PSD method) [m/s^2, m, N].
    peaks : dict of str to PeakGains
        Index -> LF/HF peak gains [GAIN_UNITS] and frequencies [Hz].
    bump_ptp : Indices
        Peak-to-peak over the bump [m/s^2, m, N] (:data:`BUMP_METHOD`).
    lift_off : LiftOff or None
        Whether the bump lifts the tyre off the road (times [s] from the record's start, the
        bump starting at ``simulate.BUMP_LEAD_IN``); ``None`` if not computed.
    passivity : PassivityVerdict or None
        Whether the strut's network is passive (:mod:`fosusp_core.network_passivity`);
        ``None`` without a network or when not computed.
    """

    name: str
    source: str
    rms: dict[float, Indices]
    peaks: dict[str, PeakGains]
    bump_ptp: Indices
    lift_off: LiftOff | None = None
    passivity: PassivityVerdict | None = None


def evaluate(car: QuarterCar, study: Scenario, *, source: str = "") -> SuspensionResult:
    """Every index of ``car`` for ``study``, computed by the core from exact frequency responses."""
    rms = {v: rms_exact(car, study.road_class, v) for v in study.speeds}
    peaks = peak_gains(car)
    b = study.bump
    history = bump_response(car, height=b.height, length=b.length, speed=b.speed, method=BUMP_METHOD)
    lift = lift_off(history.t, history.tyre_load, car.static_wheel_load)
    return SuspensionResult(car.name, source, rms, peaks, history.ptp(), lift, check_car(car))


def index_key(index: str, what: str) -> str:
    """JSON key of one index value, e.g. ``index_key("body_acc", "rms") == "body_acc_rms_m_s2"``."""
    return f"{index}_{what}_{UNIT_SUFFIX[index]}"


def study_json(study: Scenario) -> dict[str, Any]:
    """The study's settings, keys with units."""
    return {
        "road_class": study.road_class,
        "road_level_Gd_n0_m3": iso_level(study.road_class),
        "rms_method": "exact PSD integration of the frequency response",
        "speeds_m_s": list(study.speeds),
        "bump": {
            "shape": "1 - cos",
            "height_m": study.bump.height,
            "length_m": study.bump.length,
            "speed_m_s": study.bump.speed,
        },
    }


def _indices_json(values: Indices, what: str) -> dict[str, float]:
    return {index_key(i, what): values[i] for i in INDICES}


def peaks_json(peaks: Mapping[str, PeakGains]) -> dict[str, dict[str, float | bool]]:
    """Index -> LF/HF peak gain and frequency, keys with units.

    ``lf_at_edge`` / ``hf_at_edge`` say the largest gain lies at an end of its band (still
    rising or falling there), so the gain and frequency are the band edge's, not a peak's.
    """
    out: dict[str, dict[str, float | bool]] = {}
    for i in INDICES:
        p = peaks[i]
        unit = GAIN_SUFFIX[i]
        out[i] = {
            f"lf_gain_{unit}": p.lf_gain,
            "lf_freq_hz": p.lf_hz,
            f"hf_gain_{unit}": p.hf_gain,
            "hf_freq_hz": p.hf_hz,
            "lf_at_edge": p.lf_at_edge,
            "hf_at_edge": p.hf_at_edge,
        }
    return out


def peak_cell(peak: PeakGains, band: str, num: Callable[[float], str]) -> str:
    """A peak as table text: ``"gain @ f Hz"``, or ``"no peak below 4 Hz (rising to the edge)"``.

    ``band`` is ``"lf"`` or ``"hf"``; ``num`` formats the gain.
    """
    edge = peak.edge(band)
    lo, hi = (peak.f_min_hz, peak.split_hz) if band == "lf" else (peak.split_hz, peak.f_max_hz)
    if edge == "upper":
        return f"no peak below {hi:g} Hz (rising to the edge)"
    if edge == "lower":
        return f"no peak above {lo:g} Hz (falling from the edge)"
    gain, hz = (peak.lf_gain, peak.lf_hz) if band == "lf" else (peak.hf_gain, peak.hf_hz)
    return f"{num(gain)} @ {hz:.2f} Hz"


def lift_off_json(lift: LiftOff, *, start: float = 0.0) -> dict[str, Any]:
    """Whether the tyre leaves the road, keys with units; times also from ``start`` [s] (the bump's)."""
    return {
        "lifts": lift.lifts,
        "static_wheel_load_N": lift.static_load,
        "first_time_s": lift.time,
        "first_time_after_start_s": None if lift.time is None else lift.time - start,
        "max_exceedance_N": lift.exceedance,
        "time_off_road_s": lift.time_off,
    }


def lift_off_line(lift: LiftOff, *, start: float = 0.0, what: str = "the bump") -> str:
    """One line saying when and by how much the tyre would leave the road (``""`` if it stays)."""
    if lift.time is None:
        return ""
    return (
        f"tyre lift-off {lift.time - start:.3f} s after the start of {what}: the dynamic tyre load exceeds "
        f"the static wheel load {lift.static_load:.0f} N by up to {lift.exceedance:.0f} N (off the road for "
        f"{lift.time_off:.3f} s); the linear model keeps the tyre pulling on the road, so its results after "
        "that moment do not hold"
    )


ROAD_LIFT_RATIO = 1.0 / 3.0
"""RMS dynamic tyre load per static wheel load above which a random road lifts the tyre.

On a Gaussian road the linear model's dynamic tyre load is Gaussian with that RMS: from a third
of the static load on, it exceeds the static load (the real tyre leaves the road) more than
0.13 % of the time, about once a second at a body's 1-10 Hz, which the model cannot represent."""


def road_lift_off(result: SuspensionResult) -> dict[float, float]:
    """Speed [m/s] -> share of the time the tyre would leave the random road, where it is notable.

    Only the speeds whose RMS dynamic tyre load is above :data:`ROAD_LIFT_RATIO` of the static
    wheel load; the share is ``P(F > static)`` for a zero-mean Gaussian ``F`` of that RMS.
    """
    if result.lift_off is None:
        return {}
    static = result.lift_off.static_load
    out = {}
    for v, idx in result.rms.items():
        sigma = float(idx["tyre_load"])
        if sigma > ROAD_LIFT_RATIO * static:
            out[v] = 0.5 * math.erfc(static / (sigma * math.sqrt(2.0)))
    return out


def road_lift_off_line(result: SuspensionResult, speed: float, share: float, road_class: str) -> str:
    """One line: on this road and speed the tyre would leave the road ``share`` of the time."""
    sigma = float(result.rms[speed]["tyre_load"])
    static = result.lift_off.static_load if result.lift_off is not None else math.nan
    return (
        f"Class {road_class} at {speed:g} m/s: the RMS dynamic tyre load {sigma:.0f} N is {sigma / static:.2f} x the "
        f"static wheel load {static:.0f} N: the tyre would leave the road {100 * share:.2g} % of the time; the "
        "linear model keeps it on the road, so its values there do not hold"
    )


def result_json(result: SuspensionResult) -> dict[str, Any]:
    """One suspension's indices as plain JSON data, keys with units."""
    return {
        "name": result.name,
        "source": result.source,
        "rms": [{"speed_m_s": v, **_indices_json(r, "rms")} for v, r in result.rms.items()],
        "peaks": peaks_json(result.peaks),
        "bump_ptp": _indices_json(result.bump_ptp, "ptp"),
        "bump_lift_off": None if result.lift_off is None else lift_off_json(result.lift_off, start=BUMP_LEAD_IN),
        "road_lift_off": [{"speed_m_s": v, "time_share": share} for v, share in road_lift_off(result).items()],
        "network_passivity": None if result.passivity is None else result.passivity.as_dict(),
    }


def results_json(study: Scenario, results: Sequence[SuspensionResult]) -> dict[str, Any]:
    """A whole ``fosusp simulate`` run as JSON data."""
    return {
        "study": study_json(study),
        "units": dict(UNITS),
        "gain_units": dict(GAIN_UNITS),
        "suspensions": [result_json(r) for r in results],
    }
