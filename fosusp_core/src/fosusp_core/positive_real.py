"""Positive realness of rational immittances: the test, with the reason when it fails.

A rational admittance or impedance is realised by a two-terminal network of positive
resistors, capacitors and inductors only if it is positive real (PR): no poles or zeros in the
right half-plane, those on the jω axis (0 and infinity included) simple with real positive
residues, and ``Re F(jw) >= 0`` at every frequency. :func:`positive_real` tests that and names
the first condition that fails; :func:`require_positive_real` raises with it.
:mod:`fosusp_core.synthesis` builds the networks.

Examples
--------
>>> positive_real([1.0, -1.0], [1.0, 2.0]).reason
'zero in the right half-plane at s = 1'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import NotPositiveRealError, ParameterError
from fosusp_core.polynomials import (
    cancel,
    coefficients,
    deg,
    divide_exact,
    drop_constant,
    drop_leading,
    is_zero,
    mul,
    poly,
    poly_str,
    roots,
    sub,
    value,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PositiveRealReport",
    "positive_real",
    "require_positive_real",
    "check_kind",
    "axis_roots",
    "min_real_part",
]

_ROOT_RTOL = 1e-11  # a root this close to the imaginary axis (relative) is on it


@dataclass(frozen=True)
class PositiveRealReport:
    """Outcome of :func:`positive_real`.

    Attributes
    ----------
    positive_real : bool
        Whether the function is PR (truthiness of the report).
    reason : str
        Empty if PR, else why not (e.g. ``"pole in the right half-plane at s = 0.5"``).
    kind : str
        ``"admittance"`` or ``"impedance"`` (only used in the wording and units).
    """

    positive_real: bool
    reason: str
    kind: str

    def __bool__(self) -> bool:
        return self.positive_real


def _symbol(kind: str) -> tuple[str, str]:
    return ("Y", "S") if kind == "admittance" else ("Z", "ohm")


def check_kind(kind: str) -> None:
    """Refuse a ``kind`` other than ``"admittance"`` or ``"impedance"`` (ParameterError)."""
    if kind not in ("admittance", "impedance"):
        raise ParameterError("kind", kind, "'admittance' or 'impedance'")


def _fmt_s(r: complex) -> str:
    if abs(r.imag) <= 1e-12 * max(1.0, abs(r)):
        return f"{r.real:.6g}"
    return f"{r.real:.6g} {'+' if r.imag >= 0 else '-'} {abs(r.imag):.6g}j"


def axis_roots(roots: NDArray[np.complex128]) -> tuple[list[complex], list[complex]]:
    """Split roots into (right half-plane, on the imaginary axis with Im >= 0)."""
    rhp, axis = [], []
    for r in roots:
        mag = abs(r)
        if mag == 0.0 or abs(r.real) <= _ROOT_RTOL * mag:
            if r.imag >= -_ROOT_RTOL * mag:
                axis.append(complex(0.0, abs(r.imag)))
        elif r.real > 0:
            rhp.append(complex(r))
    return rhp, axis


def _axis_reason(label: str, num: NDArray[np.float64], den: NDArray[np.float64], symbol: str) -> str:
    """Why the poles of ``num/den`` on the imaginary axis (finite) disqualify it, or ``""``."""
    den_roots = roots(den)
    rhp, axis = axis_roots(den_roots)
    if rhp:
        r = max(rhp, key=lambda x: x.real)
        return f"{label} in the right half-plane at s = {_fmt_s(r)}"
    for r in axis:
        near = [q for q in den_roots if abs(q - r) <= 1e-6 * max(abs(r), 1e-300) or (r == 0 and abs(q) <= 1e-9)]
        if len(near) > 1:
            where = "s = 0" if r == 0 else f"s = ±{r.imag:.6g}j"
            return f"non-simple {label} (multiplicity {len(near)}) on the jω axis at {where}"
        residue = complex(np.polyval(num, r) / np.polyval(np.polyder(den), r))
        ok = residue.real > 0 and abs(residue.imag) <= 1e-6 * abs(residue)
        if r != 0:
            # A conjugate pair contributes 2 K s / (s^2 + w^2): K = residue must be real and > 0.
            ok = residue.real > 0 and abs(residue.imag) <= 1e-6 * abs(residue)
        if not ok:
            where = "s = 0" if r == 0 else f"s = ±{r.imag:.6g}j"
            other = "1/" + symbol if label == "zero" else symbol
            return f"{label} on the jω axis at {where} has residue {_fmt_s(residue)} in {other} (must be real and > 0)"
    return ""


def _remove_axis_poles(
    num: NDArray[np.float64], den: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``num/den`` less its (simple) poles at 0, infinity and on the imaginary axis."""
    n, d = num, den
    if deg(n) == deg(d) + 1:
        n = drop_leading(sub(n, (n[0] / d[0]) * mul([1.0, 0.0], d)))
    _, axis = axis_roots(roots(d))
    for r in axis:
        if r == 0:
            d1 = poly(d[:-1])
            k0 = n[-1] / d1[-1]
            n, d = drop_constant(sub(n, k0 * d1)), d1
        else:
            w2 = r.imag**2
            q = np.array([1.0, 0.0, w2])
            d2 = divide_exact(d, q)
            two_k = float(np.real(np.polyval(n, r) / (r * np.polyval(d2, r))))
            n, d = divide_exact(sub(n, two_k * mul([1.0, 0.0], d2)), q), d2
    return n, d


def _even_odd_at_jw(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``e(x), o(x)`` with ``p(jw) = e(w^2) + j w o(w^2)``, as polynomials in ``x = w^2``."""
    asc = p[::-1]
    e = asc[0::2] * (-1.0) ** np.arange(asc[0::2].size)
    o = asc[1::2] * (-1.0) ** np.arange(asc[1::2].size)
    return poly(e[::-1]), poly(o[::-1]) if o.size else np.zeros(1)


def min_real_part(num: NDArray[np.float64], den: NDArray[np.float64]) -> tuple[float, float, float]:
    """``(min Re F(jw), w at the minimum [rad/s], |F(jw)| there)`` for ``F = num/den``.

    ``F`` must have no poles on the imaginary axis. ``w`` is ``inf`` when the infimum is the
    limit at infinity.
    """
    ne, no = _even_odd_at_jw(num)
    de, do = _even_odd_at_jw(den)
    x = np.array([1.0, 0.0])
    e_poly = -sub(-mul(ne, de), mul(x, mul(no, do)))
    q_poly = -sub(-mul(de, de), mul(x, mul(do, do)))
    de_dx = np.asarray(np.polyder(e_poly), dtype=np.float64)
    dq_dx = np.asarray(np.polyder(q_poly), dtype=np.float64)
    crit = sub(mul(de_dx, q_poly), mul(e_poly, dq_dx))
    cand = [0.0]
    if deg(poly(crit)) >= 1:
        for r in np.roots(poly(crit)):
            if abs(r.imag) <= 1e-7 * max(abs(r), 1e-300) and r.real > 0:
                cand.append(float(math.sqrt(r.real)))
    all_roots = np.concatenate([np.roots(num) if num.size > 1 else [], np.roots(den) if den.size > 1 else []])
    mags = np.abs(all_roots[np.abs(all_roots) > 0])
    lo, hi = (float(mags.min()), float(mags.max())) if mags.size else (1.0, 1.0)
    cand.extend(np.logspace(np.log10(lo) - 3, np.log10(hi) + 3, 121).tolist())
    w = np.array(cand)
    f = value(num, den, 1j * w)
    i = int(np.argmin(f.real))
    best = (float(f.real[i]), float(w[i]), float(abs(f[i])))
    if deg(num) == deg(den):
        lim = float(num[0] / den[0])
    else:
        lim = 0.0
    at_zero = float(np.real(f[0]))
    # The ends are exact (no root finding) and a first-order function is monotonic there:
    # prefer an end unless the interior is lower by more than round-off.
    ends = min((at_zero, 0.0, float(abs(f[0]))), (lim, math.inf, abs(lim)))
    if max(deg(num), deg(den)) <= 1 or best[0] >= ends[0] - 1e-12 * max(best[2], ends[2]):
        return ends
    return best


def positive_real(num: ArrayLike, den: ArrayLike, *, kind: str = "admittance") -> PositiveRealReport:
    """Test whether the rational ``num/den`` (coefficients highest power first) is positive real.

    Parameters
    ----------
    num, den : array_like
        Polynomial coefficients, highest power first.
    kind : {"admittance", "impedance"}
        What the function is; PR is the same for both, only the wording and units differ.

    Returns
    -------
    PositiveRealReport
        Truthy if PR; otherwise ``reason`` names the first failed condition: a right-half-plane
        pole or zero, a non-simple or negative-residue pole or zero on the jω axis (infinity
        and 0 included), degrees differing by more than one, or a negative real part at some
        frequency.

    Raises
    ------
    ParameterError
        For malformed coefficients (not finite, empty, zero denominator).

    Examples
    --------
    >>> positive_real([1.0, 1.0], [1.0, 2.0]).positive_real
    True
    >>> positive_real([1.0, -1.0], [1.0, 2.0]).reason
    'zero in the right half-plane at s = 1'
    """
    check_kind(kind)
    n, d = coefficients(num, den)
    symbol, unit = _symbol(kind)

    def no(reason: str) -> PositiveRealReport:
        return PositiveRealReport(False, reason, kind)

    if is_zero(n):
        return no(f"{symbol}(s) is identically zero")
    n, d = cancel(n, d)
    dn, dd = deg(n), deg(d)
    if abs(dn - dd) > 1:
        return no(f"numerator degree {dn} and denominator degree {dd} differ by more than 1")
    if dn == dd + 1 and n[0] / d[0] < 0:
        return no(f"pole at infinity with negative residue {n[0] / d[0]:.6g}")
    if dd == dn + 1 and d[0] / n[0] < 0:
        return no(f"zero at infinity with negative residue {d[0] / n[0]:.6g} in 1/{symbol}")
    for label, a, b in (("pole", n, d), ("zero", d, n)):
        reason = _axis_reason(label, a, b, symbol)
        if reason:
            return no(reason)
    rn, rd = _remove_axis_poles(n, d)
    if is_zero(rn):
        return PositiveRealReport(True, "", kind)
    m, w, mag = min_real_part(rn, rd)
    if m < -1e-9 * max(mag, 1e-300):
        where = "w -> infinity" if math.isinf(w) else f"w = {w:.6g} rad/s"
        return no(f"negative real part Re {symbol}(jw) = {m:.6g} {unit} at {where}")
    return PositiveRealReport(True, "", kind)


def require_positive_real(num: ArrayLike, den: ArrayLike, *, kind: str = "admittance") -> None:
    """Raise :class:`~fosusp_core.errors.NotPositiveRealError` with the reason unless PR.

    Examples
    --------
    >>> require_positive_real([1.0, 2.0], [1.0, 1.0], kind="impedance")
    """
    report = positive_real(num, den, kind=kind)
    if not report:
        symbol, _ = _symbol(kind)
        msg = f"{kind} {symbol}(s) = ({poly_str(num)}) / ({poly_str(den)}) is not positive real: {report.reason}"
        raise NotPositiveRealError(msg)
