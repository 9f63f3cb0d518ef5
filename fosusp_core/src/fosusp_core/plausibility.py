"""Whether a suspension's masses and stiffnesses look like a road vehicle's: a check for units.

A suspension file in tonnes, or in N/mm, passes every range check (a quarter car of 0.675 kg
is a valid model) and gives results that are valid for that toy and wrong for the car meant.
What gives such a file away is its modes: a road vehicle's body mode lies near 1-1.5 Hz and
its wheel hop near 10-15 Hz, with the body several times heavier than the wheel. This module
says which of those a car misses, as warnings: a lab rig or a scaled model may mean it.

The modes are those of the springs alone (the undamped two-mass system with ``k`` in series
with ``kt`` for the body, ``k + kt`` for the wheel): enough to tell a unit mistake, which
moves them by a factor of 30 or 1000.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fosusp_core.quarter_car import QuarterCar

__all__ = ["BODY_MODE_HZ", "WHEEL_HOP_HZ", "MIN_MASS_RATIO", "Implausible", "implausible"]

BODY_MODE_HZ = (0.5, 3.0)
"""Where road vehicles' body modes lie [Hz], generously (passenger cars 1-1.5 Hz)."""
WHEEL_HOP_HZ = (5.0, 25.0)
"""Where their wheel-hop modes lie [Hz] (cars 10-15 Hz)."""
MIN_MASS_RATIO = 2.0
"""The least ``ms / mu`` of a road vehicle's quarter (cars 5-15)."""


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
    ratio = car.ms / car.mu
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
    body = math.sqrt(car.k * car.kt / (car.k + car.kt) / car.ms) / (2 * math.pi)
    wheel = math.sqrt((car.k + car.kt) / car.mu) / (2 * math.pi)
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
