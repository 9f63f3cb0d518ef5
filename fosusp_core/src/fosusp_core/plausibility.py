"""Whether a suspension's masses and stiffnesses look like a road vehicle's: a check for units.

A suspension file in tonnes, or in N/mm, passes every range check (a quarter car of 0.675 kg
is a valid model) and gives results that are valid for that toy and wrong for the car meant.
What gives such a file away is its modes: a road vehicle's body mode lies near 1-1.5 Hz and
its wheel hop near 10-15 Hz, with the body several times heavier than the wheel. This module
says which of those a car misses, as warnings: a lab rig or a scaled model may mean it.

The modes are those of the springs alone (the undamped two-mass system with ``k`` in series
with ``kt`` for the body, ``k + kt`` for the wheel): enough to tell a unit mistake, which
moves them by a factor of 30 or 1000. A study's points are checked all at once
(:func:`implausible_points`): a range typed in tonnes or kN/m is the same mistake.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from fosusp_core.quarter_car import QuarterCar

__all__ = [
    "BODY_MODE_HZ",
    "WHEEL_HOP_HZ",
    "MIN_MASS_RATIO",
    "MODE_PARAMETERS",
    "Implausible",
    "implausible",
    "PointsPlausibility",
    "implausible_points",
]

BODY_MODE_HZ = (0.5, 3.0)
"""Where road vehicles' body modes lie [Hz], generously (passenger cars 1-1.5 Hz)."""
WHEEL_HOP_HZ = (5.0, 25.0)
"""Where their wheel-hop modes lie [Hz] (cars 10-15 Hz)."""
MIN_MASS_RATIO = 2.0
"""The least ``ms / mu`` of a road vehicle's quarter (cars 5-15)."""
MODE_PARAMETERS = ("ms", "mu", "k", "kt")
"""The parameters the check depends on: a study varying none of them has its base's verdict."""


def _modes(ms: Any, mu: Any, k: Any, kt: Any) -> tuple[Any, Any, Any]:
    """``ms / mu`` [-], body mode and wheel hop [Hz], of numbers or arrays alike."""
    body = np.sqrt(k * kt / (k + kt) / ms) / (2 * math.pi)
    return ms / mu, body, np.sqrt((k + kt) / mu) / (2 * math.pi)


@dataclass(frozen=True)
class Implausible:
    """One way a car misses a road vehicle's range.

    Attributes
    ----------
    what : str
        ``"masses"``, ``"body mode"`` or ``"wheel hop"``.
    value : float
        ``ms / mu`` [-] or the mode's frequency [Hz].
    message : str
        One line: the value, the usual range, and what to check.
    """

    what: str
    value: float
    message: str


def implausible(car: QuarterCar) -> tuple[Implausible, ...]:
    """The ways ``car`` is unlike a road vehicle (none for the paper's cars).

    Parameters
    ----------
    car : QuarterCar
        The suspension.

    Returns
    -------
    tuple of Implausible
        In the order masses, body mode, wheel hop; empty if all are in range.

    Examples
    --------
    >>> from fosusp_core.quarter_car import fo_isd
    >>> implausible(fo_isd())
    ()
    >>> [i.what for i in implausible(fo_isd().with_(ms=0.675))]  # tonnes typed as kg
    ['masses', 'body mode']
    >>> # N/mm typed as N/m:
    >>> print(implausible(fo_isd().with_(k=53.1, kt=290.0))[0].message)  # doctest: +NORMALIZE_WHITESPACE
    body mode 0.041 Hz (sqrt(k kt / (k + kt) / ms) / 2 pi) is outside the 0.5-3 Hz of road
    vehicles: check the units (ms [kg], k and kt [N/m])
    """
    out = []
    ratio, body, wheel = (float(v) for v in _modes(car.ms, car.mu, car.k, car.kt))
    if ratio < MIN_MASS_RATIO:
        out.append(
            Implausible(
                "masses",
                ratio,
                f"sprung mass ms = {car.ms:g} kg is {ratio:.3g} x the unsprung mass mu = {car.mu:g} kg: a road "
                f"vehicle's body outweighs its wheel at least {MIN_MASS_RATIO:g} times (cars 5-15): check the units "
                "(kg, not t)",
            )
        )
    for what, f, band, formula in (
        ("body mode", body, BODY_MODE_HZ, "sqrt(k kt / (k + kt) / ms) / 2 pi"),
        ("wheel hop", wheel, WHEEL_HOP_HZ, "sqrt((k + kt) / mu) / 2 pi"),
    ):
        if not band[0] <= f <= band[1]:
            message = (
                f"{what} {f:.2g} Hz ({formula}) is outside the {band[0]:g}-{band[1]:g} Hz of road vehicles: check "
                "the units (ms [kg], k and kt [N/m])"
            )
            out.append(Implausible(what, f, message))
    return tuple(out)


@dataclass(frozen=True)
class PointsPlausibility:
    """How many points of a study are unlike a road vehicle.

    Attributes
    ----------
    points : int
        Points examined.
    implausible : int
        Points unlike a road vehicle.
    example : mapping of str to float
        The varied :data:`MODE_PARAMETERS` of the first such point (empty if there is none).
    found : tuple of Implausible
        How that point misses (:func:`implausible`).
    """

    points: int
    implausible: int
    example: Mapping[str, float]
    found: tuple[Implausible, ...]

    def describe(self, what: str = "points") -> str:
        """One line: how many ``what`` (points), the first one and how it misses."""
        if not self.found:
            return f"all {self.points} {what} are like a road vehicle"
        at = ", ".join(f"{k} = {v:g}" for k, v in self.example.items())
        why = "; ".join(i.message for i in self.found)
        return f"{self.implausible} of {self.points} {what} are unlike a road vehicle, e.g. at {at}: {why}"


def implausible_points(car: QuarterCar, names: Sequence[str], values: NDArray[np.float64]) -> PointsPlausibility:
    """The check of :func:`implausible` on every point of a study, at once.

    Parameters
    ----------
    car : QuarterCar
        The study's base suspension.
    names : sequence of str
        Parameter names (``values[i, j]`` is ``names[j]`` at point ``i``).
    values : ndarray, shape (n, len(names))
        The points (accepted by the suspension: masses and springs > 0).

    Returns
    -------
    PointsPlausibility
        No implausible point when the study varies none of :data:`MODE_PARAMETERS` (the
        base's own check says it).

    Examples
    --------
    >>> from fosusp_core.quarter_car import fo_isd
    >>> r = implausible_points(fo_isd(), ["ms"], np.array([[0.5], [675.0]]))  # tonnes typed as kg
    >>> r.implausible, dict(r.example), [i.what for i in r.found]
    (1, {'ms': 0.5}, ['masses', 'body mode'])
    """
    rows = np.asarray(values, dtype=float).reshape(-1, len(names)) if names else np.zeros((1, 0))
    cols = {n: j for j, n in enumerate(names) if n in MODE_PARAMETERS}
    if not cols:
        return PointsPlausibility(len(rows), 0, {}, ())
    base = {n: float(getattr(car, n)) for n in MODE_PARAMETERS}
    at = {n: rows[:, cols[n]] if n in cols else np.full(len(rows), base[n]) for n in MODE_PARAMETERS}
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio, body, wheel = _modes(at["ms"], at["mu"], at["k"], at["kt"])
    bad = ratio < MIN_MASS_RATIO
    bad |= ~((body >= BODY_MODE_HZ[0]) & (body <= BODY_MODE_HZ[1]))
    bad |= ~((wheel >= WHEEL_HOP_HZ[0]) & (wheel <= WHEEL_HOP_HZ[1]))
    if not bad.any():
        return PointsPlausibility(len(rows), 0, {}, ())
    first = int(np.argmax(bad))
    example = {n: float(rows[first, j]) for n, j in cols.items()}
    return PointsPlausibility(len(rows), int(bad.sum()), example, implausible(car.with_(**example)))
