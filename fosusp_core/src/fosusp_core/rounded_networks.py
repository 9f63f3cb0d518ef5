"""Realised networks with every element rounded to a preferred-number series: what gets built.

:func:`round_network` rounds each element value to the nearest value of an E series
(:func:`fosusp_core.preferred_values.nearest_preferred`); :func:`round_to_series` does that to a
:class:`~fosusp_core.synthesis.Realisation` and reports the immittance error the rounding makes
against the target over the band the realisation was checked over (its ``verify_band``; the
caller may give another). :func:`build_notes` says
which resistors no built network can have: those below :data:`WIRING_RESISTANCE`.

Examples
--------
>>> from fosusp_core.synthesis import synthesize
>>> rr = round_to_series(synthesize([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])[0], "E24")
>>> rr.series, rr.max_rel_error < 0.05, rr.band
('E24', True, (0.001, 1000.0))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.networks import (
    Element,
    Network,
    Resistor,
    admittance_at,
    element_value,
    impedance_at,
    replace_elements,
    with_value,
)
from fosusp_core.polynomials import value
from fosusp_core.preferred_values import nearest_preferred
from fosusp_core.synthesis import Realisation, band_text, check_grid, check_points

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "RoundedRealisation",
    "round_to_series",
    "round_network",
    "WIRING_RESISTANCE",
    "BuildNote",
    "build_notes",
]

WIRING_RESISTANCE = 0.010
"""[ohm] What a built network has in any branch anyway: leads, contacts, solder joints, an
inductor's own winding. A synthesised resistor below it cannot be fitted as a part."""


@dataclass(frozen=True, eq=False)
class RoundedRealisation:
    """A realisation with every element rounded to a preferred-number series: what gets built.

    Attributes
    ----------
    source : Realisation
        The exact realisation.
    series : str
        ``"E24"``, ``"E96"``, ...
    network : Network
        Rounded values.
    max_rel_error : float
        Largest relative immittance error against the target over :attr:`band`.
    max_db, max_deg : float
        Largest magnitude [dB] and phase [deg] error there.
    band : tuple of float
        ``(w_lo, w_hi)`` [rad/s] the errors are taken over.
    """

    source: Realisation
    series: str
    network: Network
    max_rel_error: float
    max_db: float
    max_deg: float
    band: tuple[float, float]

    def describe(self) -> str:
        """Values and the resulting error."""
        values = ", ".join(e.value_str() for e in self.network.elements())
        return (
            f"{self.source.name} rounded to {self.series}: {values}\n"
            f"    immittance error vs target: max {100 * self.max_rel_error:.3g} % "
            f"({self.max_db:.3g} dB, {self.max_deg:.3g} deg) over {band_text(self.band)}"
        )


def round_network(network: Network, series: str = "E24") -> Network:
    """``network`` with every element value rounded to the nearest value of an E series.

    Fractional elements keep their order; only the coefficient is rounded.

    Raises
    ------
    ParameterError
        For an unknown series.

    Examples
    --------
    >>> from fosusp_core.networks import Resistor
    >>> round_network(Resistor(246.86, "R3"), "E96").describe()
    'R3  [R3=249 ohm]'
    """

    def leaf(e: Element) -> Network:
        return with_value(e, nearest_preferred(element_value(e), series))

    return replace_elements(network, leaf)


def _errors(got: NDArray[np.complex128], want: NDArray[np.complex128]) -> tuple[float, float, float]:
    ratio = got / want
    rel = float(np.max(np.abs(got - want) / np.abs(want)))
    return rel, float(np.max(np.abs(20 * np.log10(np.abs(ratio))))), float(np.max(np.abs(np.degrees(np.angle(ratio)))))


def round_to_series(
    realisation: Realisation, series: str = "E24", *, band: tuple[float, float] | None = None
) -> RoundedRealisation:
    """Round every element of ``realisation`` to the nearest value of an E series and report the error.

    Parameters
    ----------
    realisation : Realisation
        An exact realisation.
    series : str
        ``"E6"``, ``"E12"``, ``"E24"``, ``"E48"``, ``"E96"`` or ``"E192"``.
    band : tuple of float, optional
        ``(w_lo, w_hi)`` [rad/s] of the error, at
        :func:`~fosusp_core.synthesis.check_points` frequencies; default the band
        ``realisation`` was checked over (``realisation.verify_band``).

    Returns
    -------
    RoundedRealisation
        The rounded network and its immittance error against the target.

    Raises
    ------
    ParameterError
        For an unknown series or a bad band.

    Examples
    --------
    >>> from fosusp_core.synthesis import synthesize
    >>> r = synthesize([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])[0]
    >>> rr = round_to_series(r, "E96")
    >>> rr.max_rel_error < 0.02
    True
    """
    net = round_network(realisation.network, series)
    checked = realisation.verify_band if band is None else band
    w = check_grid(checked, check_points(checked))
    s = 1j * w
    got = admittance_at(net, s) if realisation.kind == "admittance" else impedance_at(net, s)
    want = value(realisation.num, realisation.den, s)
    rel, db, deg = _errors(got, want)
    return RoundedRealisation(realisation, series, net, rel, db, deg, band=(float(checked[0]), float(checked[1])))


@dataclass(frozen=True)
class BuildNote:
    """A remark on one element of a network to be built.

    Attributes
    ----------
    element : str
        The element's name.
    value : float
        Its value [ohm].
    text : str
        The remark, one line.
    """

    element: str
    value: float
    text: str


def build_notes(network: Network, *, below: float = WIRING_RESISTANCE) -> tuple[BuildNote, ...]:
    """A note for every resistor of ``network`` below ``below`` [ohm] (default :data:`WIRING_RESISTANCE`).

    Examples
    --------
    >>> from fosusp_core.networks import Resistor, Series
    >>> [n.element for n in build_notes(Series((Resistor(0.00064, "Lb.R1"), Resistor(4.69, "R1"))))]
    ['Lb.R1']
    """
    out = []
    for e in network.elements():
        if isinstance(e, Resistor) and e.R < below:
            text = (
                f"{e.name} = {e.R * 1e3:.3g} mohm is below the {below * 1e3:g} mohm of wiring, contacts and an "
                "inductor's own winding: no part to fit; the built branch has at least that much, so measure it "
                "and check the admittance"
            )
            out.append(BuildNote(e.name, float(e.R), text))
    return tuple(out)
