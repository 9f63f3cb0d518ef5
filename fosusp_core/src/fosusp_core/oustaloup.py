"""Integer-order approximations of the fractional operator ``s**mu``.

Three methods, each giving an :class:`OustaloupApprox` (a zero/pole/gain record of the method,
band and order). Orders outside (-1, 1) are split into an integer power of s times a fractional
remainder ``frac = mu - n`` (``n`` rounds towards zero), and only the remainder is approximated.

Oustaloup (``method="oustaloup"``)
    ``M`` zero/pole pairs placed geometrically over the band ``[wb, wh]`` [rad/s]::

        s^frac ~ K prod_{i=1..M} (s + wz_i) / (s + wp_i),   K = wh^frac
        wz_i = wb (wh/wb)^((i - 1/2 - frac/2) / M),   wp_i = wb (wh/wb)^((i - 1/2 + frac/2) / M)

    The classical form is ``M = 2N + 1`` (``k = -N..N``); any ``M >= 1`` works, even ``M``
    included (``M = 2`` over ``[1e-3, 1e3]`` rad/s is the paper's Eq. 7/8).

Refined Oustaloup (``method="refined"``, Xue & Chen)
    Over the band, ``s^a = wl^a K(s) C(s)`` exactly, with ``K(s) = ((1 + s/wl)/(1 + s/wu))^a``
    on the widened band ``wl = d wb / b``, ``wu = b wh / d`` and the correction
    ``C(s) = ((1 + s/wu)/(1 + wl/s))^a``. ``C`` is replaced by the rational function that
    matches its first-order expansion in ``s/wu`` and ``wl/s``, and ``K`` by an Oustaloup filter
    on ``[wl, wu]``::

        s^a ~ wu^a prod_{i=1..M} (s + wz_i)/(s + wp_i) * (d s^2 + b wh s) / (d (1 - a) s^2 + b wh s + d a wb wh)

    for ``0 < a < 1`` (zeros/poles of the product over ``[wl, wu]``). With ``wb wh = 1`` the
    correction is the one printed in the literature; the gain printed there as
    ``(d wh / b)^a`` (with the product on ``[wb, wh]``) is off by ``(d/b)^a`` in the middle of
    the band (-0.75 dB at ``a = 0.82``), whereas ``wu^a`` follows from the identity above.
    A negative remainder ``-a`` is approximated by the reciprocal of the approximation of
    ``s^a``, because the correction's constant term ``d a wb wh`` would otherwise be negative
    (a right-half-plane pole). The result has a zero (or, for ``-a``, a pole) at ``s = 0``.

Matsuda (``method="matsuda"``)
    The continued fraction (Thiele) that interpolates ``x^frac`` at ``2M + 1`` points spaced
    geometrically over ``[wb, wh]`` on the positive real axis (the gain ``|(jw)^frac| = w^frac``
    of Matsuda & Fujii), evaluated at ``s``: a rational function of order ``M``. Its zeros and
    poles are real, negative and interlaced, as for the Oustaloup filter.

Examples
--------
>>> import numpy as np
>>> from fosusp_core.oustaloup import oustaloup
>>> ap = oustaloup(0.82, 1e-3, 1e3, 2)
>>> np.round(0.08 * ap.tf()[0], 3).tolist()  # Eq. 7: 23.07 s^2 + 43.00 s + 0.08
[23.072, 43.006, 0.08]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np

from fosusp_core.errors import ApproximationError
from fosusp_core.fotf import FOTF, from_rational, s_pow

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.networks import Approximation

__all__ = [
    "BAND_RANGE",
    "MAX_CELLS",
    "OustaloupApprox",
    "ErrorReport",
    "Method",
    "METHODS",
    "oustaloup",
    "refined_oustaloup",
    "matsuda",
    "approximate",
    "approximation",
    "oustaloup_approximation",
    "DEFAULT_CELLS",
    "DEFAULT_BAND",
]

Method = Literal["oustaloup", "refined", "matsuda"]
METHODS: tuple[str, ...] = get_args(Method)
"""The approximation methods, by the name :func:`approximate` takes."""


DEFAULT_CELLS = 10
"""Oustaloup cells per fractional element for time-domain runs of a fractional car.

With :data:`DEFAULT_BAND` the approximated responses of the paper's FO-ISD are within 0.4 % of
the exact ones over 0.1..50 Hz and its Class C RMS indices within 0.03 %; more cells no longer
help (the error left is the band-edge roll-off), fewer cost accuracy (6 cells: 2.4 %).
"""
DEFAULT_BAND = (2 * math.pi * 1e-3, 2 * math.pi * 1e3)
"""Oustaloup band [rad/s] for time-domain runs: 1 mHz .. 1 kHz.

Two decades beyond the vehicle band (0.1..50 Hz) on each side, so the approximation's edge
roll-off stays out of it. Poles above the 500 Hz Nyquist frequency are harmless: the hold
discretisations map every pole exactly to ``exp(p dt)``.
"""


@dataclass(frozen=True)
class ErrorReport:
    """Error of an approximation against the exact ``s**mu`` over a band.

    Attributes
    ----------
    band : tuple of float
        ``(w_lo, w_hi)`` [rad/s] the error was taken over.
    max_db, rms_db : float
        Largest and RMS magnitude error [dB] (log-spaced frequencies).
    max_deg, rms_deg : float
        Largest and RMS phase error [deg].
    """

    band: tuple[float, float]
    max_db: float
    rms_db: float
    max_deg: float
    rms_deg: float

    def __str__(self) -> str:
        return (
            f"over {self.band[0]:g}..{self.band[1]:g} rad/s: max {self.max_db:.3g} dB, rms {self.rms_db:.3g} dB; "
            f"max {self.max_deg:.3g} deg, rms {self.rms_deg:.3g} deg"
        )


@dataclass(frozen=True, eq=False)
class OustaloupApprox:
    """An integer-order approximation of ``s**mu``: ``s**n * gain * prod(s - z) / prod(s - p)``.

    Every method returns this record (the name is kept from the first method).

    Attributes
    ----------
    method : str
        ``"oustaloup"``, ``"refined"`` or ``"matsuda"``.
    mu : float
        The approximated order.
    band : tuple of float
        ``(wb, wh)`` [rad/s].
    cells : int
        The method's size parameter ``M`` (zero/pole pairs for Oustaloup, the Oustaloup cells of
        the refined method, ``(2M + 1)`` interpolation points for Matsuda).
    zeros, poles : ndarray
        Of the fractional part [rad/s].
    gain : float
        Leading coefficient ratio of the fractional part.
    integer_power : int
        ``n``, the integer part split off when ``|mu| >= 1``.
    parameters : tuple of (str, float)
        Method parameters beyond the band and cells (``b`` and ``d`` of the refined method).
    """

    method: str
    mu: float
    band: tuple[float, float]
    cells: int
    zeros: NDArray[np.float64]
    poles: NDArray[np.float64]
    gain: float
    integer_power: int
    parameters: tuple[tuple[str, float], ...] = ()

    @property
    def order(self) -> int:
        """Order of the rational approximation of the fractional part (number of poles)."""
        return int(self.poles.size)

    def zpk(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Zeros [rad/s], poles [rad/s] and gain of the whole approximation, integer power included."""
        n = self.integer_power
        zeros = np.concatenate([self.zeros, np.zeros(max(n, 0))])
        poles = np.concatenate([self.poles, np.zeros(max(-n, 0))])
        return zeros, poles, self.gain

    def tf(self, *, whole: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Numerator and denominator coefficients (highest power first).

        Parameters
        ----------
        whole : bool
            Include the integer power ``s**n`` (default: the fractional part only).
        """
        zeros, poles, gain = self.zpk() if whole else (self.zeros, self.poles, self.gain)
        num: NDArray[np.float64] = np.atleast_1d(gain * np.real(np.poly(zeros)))
        den: NDArray[np.float64] = np.atleast_1d(np.real(np.poly(poles)))
        return num, den

    def fotf(self) -> FOTF:
        """The whole approximation, integer power included, as an FOTF."""
        num, den = self.tf()
        g = from_rational(num, den)
        return g if self.integer_power == 0 else g * s_pow(float(self.integer_power))

    def freqresp(self, w: ArrayLike) -> NDArray[np.complex128]:
        """Frequency response at ``w`` [rad/s], evaluated from zeros and poles."""
        s = 1j * np.atleast_1d(np.asarray(w, dtype=float))
        h = (
            self.gain
            * np.prod(s[:, None] - self.zeros[None, :], axis=1)
            / np.prod(s[:, None] - self.poles[None, :], axis=1)
        )
        out: NDArray[np.complex128] = h * s**self.integer_power
        return out

    def error_report(self, band: tuple[float, float] | None = None, points: int = 400) -> ErrorReport:
        """Magnitude and phase error against the exact ``(jw)**mu`` over ``band`` [rad/s].

        Parameters
        ----------
        band : tuple of float, optional
            ``(w_lo, w_hi)`` [rad/s]; default the approximation's own band.
        points : int
            Log-spaced frequencies.

        Returns
        -------
        ErrorReport
            Max and RMS error in dB and degrees.
        """
        wb, wh = band if band is not None else self.band
        w = np.logspace(np.log10(wb), np.log10(wh), points)
        exact = s_pow(self.mu).freqresp(w)
        ratio = self.freqresp(w) / exact
        ddb = 20 * np.log10(np.abs(ratio))
        ddeg = np.degrees(np.angle(ratio))
        return ErrorReport(
            (wb, wh),
            float(np.max(np.abs(ddb))),
            float(np.sqrt(np.mean(ddb**2))),
            float(np.max(np.abs(ddeg))),
            float(np.sqrt(np.mean(ddeg**2))),
        )

    def describe(self) -> str:
        """One line: method, order, band and parameters."""
        extra = "".join(f", {k}={v:g}" for k, v in self.parameters)
        return (
            f"{self.method} approximation of s^{self.mu:g}: order {self.order}, {self.cells} cells, "
            f"band [{self.band[0]:g}, {self.band[1]:g}] rad/s{extra}"
        )


BAND_RANGE = (1e-9, 1e9)
"""Band edges an approximation accepts [rad/s]: the polynomial of ``cells`` factors
``(s + w)`` overflows a float beyond ``1e9 ** 20``, and nothing physical lies outside."""
MAX_CELLS = 20
"""Most cells (order) of an approximation: see :data:`BAND_RANGE`."""


def _check(mu: float, wb: float, wh: float, cells: int) -> tuple[int, float]:
    """Validate the settings; return the integer power and the fractional remainder of ``mu``."""
    if not (np.isfinite(wb) and np.isfinite(wh) and 0 < wb < wh):
        raise ApproximationError(f"band [{wb}, {wh}] rad/s is not allowed: need 0 < wb < wh, both finite")
    if not (BAND_RANGE[0] <= wb and wh <= BAND_RANGE[1]):
        raise ApproximationError(
            f"band [{wb:g}, {wh:g}] rad/s is not allowed: must lie in {BAND_RANGE[0]:g} .. {BAND_RANGE[1]:g} rad/s"
        )
    if isinstance(cells, bool) or int(cells) != cells or not 1 <= cells <= MAX_CELLS:
        raise ApproximationError(f"cells = {cells!r} is not allowed: must be an integer in 1 .. {MAX_CELLS}")
    if not np.isfinite(mu):
        raise ApproximationError(f"order mu = {mu!r} is not allowed: must be finite")
    n = int(np.floor(mu)) if mu >= 0 else int(np.ceil(mu))
    return n, float(mu - n)


def _oustaloup_cells(frac: float, wb: float, wh: float, cells: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    i = np.arange(1, cells + 1)
    ratio = wh / wb
    wz = wb * ratio ** ((i - 0.5 - frac / 2) / cells)
    wp = wb * ratio ** ((i - 0.5 + frac / 2) / cells)
    return -wz, -wp


def oustaloup(mu: float, wb: float = 1e-3, wh: float = 1e3, cells: int = 5) -> OustaloupApprox:
    """Oustaloup approximation of ``s**mu`` over ``[wb, wh]`` rad/s with ``cells`` zero/pole pairs.

    Parameters
    ----------
    mu : float
        Any real order; negative for integrators (fractional inductors).
    wb, wh : float
        Band edges [rad/s], ``0 < wb < wh``.
    cells : int
        Number of zero/pole pairs ``M >= 1`` (odd ``M = 2N + 1`` is the classical form).

    Returns
    -------
    OustaloupApprox
        With real negative zeros and poles.

    Raises
    ------
    ApproximationError
        For a bad band, cell count or order.

    Examples
    --------
    >>> ap = oustaloup(-0.88, 1e-3, 1e3, 2)
    >>> np.round(ap.tf()[1], 4).tolist()
    [1.0, 1.5151, 0.0023]
    """
    n, frac = _check(mu, wb, wh, cells)
    z, p = _oustaloup_cells(frac, wb, wh, int(cells))
    return OustaloupApprox("oustaloup", float(mu), (float(wb), float(wh)), int(cells), z, p, float(wh**frac), n)


def refined_oustaloup(
    mu: float, wb: float = 1e-3, wh: float = 1e3, cells: int = 5, *, b: float = 10.0, d: float = 9.0
) -> OustaloupApprox:
    """Refined (Xue-Chen) Oustaloup approximation of ``s**mu`` (see the module notes).

    Parameters
    ----------
    mu : float
        Any real order.
    wb, wh : float
        Band edges [rad/s], ``0 < wb < wh``.
    cells : int
        Oustaloup cells ``M >= 1`` on the widened band ``[d wb / b, b wh / d]``; the order is
        ``M + 2``.
    b, d : float
        The method's weights, ``b > 0``, ``d > 0`` (the recommended ``b = 10``, ``d = 9``).

    Returns
    -------
    OustaloupApprox
        ``method="refined"``, ``parameters=(("b", b), ("d", d))``.

    Raises
    ------
    ApproximationError
        For a bad band, cell count, order or weights.

    Examples
    --------
    >>> ap = refined_oustaloup(0.5, 1e-2, 1e2, 3)
    >>> ap.order, round(ap.error_report((1e-1, 1e1)).max_db, 2)
    (5, 0.75)
    """
    n, frac = _check(mu, wb, wh, cells)
    for name, v in (("b", b), ("d", d)):
        if not (np.isfinite(v) and v > 0):
            raise ApproximationError(f"refined Oustaloup weight {name} = {v!r} is not allowed: must be finite and > 0")
    params = (("b", float(b)), ("d", float(d)))
    band = (float(wb), float(wh))
    if frac == 0.0:
        empty = np.zeros(0)
        return OustaloupApprox("refined", float(mu), band, int(cells), empty, empty, 1.0, n, params)
    a = abs(frac)
    wl, wu = d * wb / b, b * wh / d
    z, p = _oustaloup_cells(a, wl, wu, int(cells))
    # The correction factor (d s^2 + b wh s) / (d (1 - a) s^2 + b wh s + d a wb wh).
    cz = np.array([0.0, -b * wh / d])
    cp = np.roots([d * (1.0 - a), b * wh, d * a * wb * wh])
    if np.max(np.abs(np.imag(cp))) > 0.0:
        raise ApproximationError(
            f"band [{wb:g}, {wh:g}] rad/s is too narrow for the refined method at order {mu:g}: "
            "its correction factor has complex poles; widen the band"
        )
    zeros = np.concatenate([z, cz])
    poles = np.concatenate([p, np.real(cp)])
    gain = wu**a / (1.0 - a)
    if frac < 0:
        zeros, poles, gain = poles, zeros, 1.0 / gain
    return OustaloupApprox("refined", float(mu), band, int(cells), zeros, poles, float(gain), n, params)


def matsuda(mu: float, wb: float = 1e-3, wh: float = 1e3, cells: int = 5) -> OustaloupApprox:
    """Matsuda (continued-fraction interpolation) approximation of ``s**mu``, order ``cells``.

    Parameters
    ----------
    mu : float
        Any real order.
    wb, wh : float
        Band edges [rad/s], ``0 < wb < wh``: the first and last interpolation points.
    cells : int
        Order ``M >= 1``; ``2M + 1`` points, geometrically spaced.

    Returns
    -------
    OustaloupApprox
        ``method="matsuda"``; exact (``w**frac``) at the interpolation points on the real axis.

    Raises
    ------
    ApproximationError
        For a bad band, cell count or order, or if the interpolation breaks down.

    Examples
    --------
    >>> ap = matsuda(0.5, 1e-2, 1e2, 2)
    >>> bool(np.all(ap.zeros < 0) and np.all(ap.poles < 0))
    True
    """
    n, frac = _check(mu, wb, wh, cells)
    band = (float(wb), float(wh))
    if frac == 0.0:
        empty = np.zeros(0)
        return OustaloupApprox("matsuda", float(mu), band, int(cells), empty, empty, 1.0, n)
    m = int(cells)
    x = np.logspace(np.log10(wb), np.log10(wh), 2 * m + 1)
    # Inverse differences: d_{k+1}(x) = (x - x_k) / (d_k(x) - d_k(x_k)), coefficient a_k = d_k(x_k).
    values = x**frac
    coef = [float(values[0])]
    for k in range(2 * m):
        diff = values[k + 1 :] - coef[k]
        if np.any(np.abs(diff) <= 1e-300):
            raise ApproximationError(f"Matsuda interpolation of s^{mu:g} broke down: use fewer cells or a wider band")
        values = np.concatenate([np.full(k + 1, np.nan), (x[k + 1 :] - x[k]) / diff])
        coef.append(float(values[k + 1]))
    num = np.array([coef[-1]])
    den = np.array([1.0])
    for k in range(2 * m - 1, -1, -1):
        num, den = np.polyadd(coef[k] * num, np.polymul([1.0, -x[k]], den)), num
    zeros = np.roots(num)
    poles = np.roots(den)
    if np.max(np.abs(np.imag(np.concatenate([zeros, poles])))) > 1e-9 * np.max(np.abs(poles)):
        raise ApproximationError(f"Matsuda approximation of s^{mu:g} has complex roots: use fewer cells")
    gain = float(num[0] / den[0])
    return OustaloupApprox("matsuda", float(mu), band, m, np.sort(np.real(zeros)), np.sort(np.real(poles)), gain, n)


def approximate(
    mu: float,
    *,
    method: str = "oustaloup",
    wb: float = 1e-3,
    wh: float = 1e3,
    cells: int = 5,
    b: float = 10.0,
    d: float = 9.0,
) -> OustaloupApprox:
    """Approximate ``s**mu`` by the named method (see :data:`METHODS`).

    Parameters
    ----------
    mu : float
        Any real order.
    method : str
        ``"oustaloup"``, ``"refined"`` or ``"matsuda"``.
    wb, wh : float
        Band [rad/s].
    cells : int
        The method's size ``M``.
    b, d : float
        Weights of the refined method (ignored by the others).

    Raises
    ------
    ApproximationError
        For an unknown method or bad settings.

    Examples
    --------
    >>> approximate(0.82, method="matsuda", cells=2).order
    2
    """
    if method == "oustaloup":
        return oustaloup(mu, wb, wh, cells)
    if method == "refined":
        return refined_oustaloup(mu, wb, wh, cells, b=b, d=d)
    if method == "matsuda":
        return matsuda(mu, wb, wh, cells)
    raise ApproximationError(f"method = {method!r} is not allowed: must be one of {', '.join(METHODS)}")


def approximation(
    method: str = "oustaloup",
    *,
    wb: float = 1e-3,
    wh: float = 1e3,
    cells: int = 5,
    b: float = 10.0,
    d: float = 9.0,
) -> Approximation:
    """A function ``mu -> FOTF`` for :meth:`Network.admittance` and :meth:`FOTF.substitute`.

    Parameters
    ----------
    method : str
        See :func:`approximate`; the other parameters are its settings.

    Raises
    ------
    ApproximationError
        For an unknown method or bad settings (checked once, up front).

    Examples
    --------
    >>> approx = approximation("refined", cells=3)
    >>> approx(0.82).is_rational
    True
    """
    approximate(0.5, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d)

    def approx(mu: float) -> FOTF:
        return approximate(mu, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d).fotf()

    return approx


def oustaloup_approximation(wb: float = 1e-3, wh: float = 1e3, cells: int = 5) -> Approximation:
    """A function ``mu -> FOTF`` for :meth:`Network.admittance` and :meth:`FOTF.substitute`."""
    oustaloup(0.5, wb, wh, cells)  # validate the settings once, up front

    def approx(mu: float) -> FOTF:
        return oustaloup(mu, wb, wh, cells).fotf()

    return approx
