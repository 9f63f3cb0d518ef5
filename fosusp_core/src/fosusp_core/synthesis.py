"""Passive network synthesis of integer-order immittances.

A rational admittance or impedance is realised by a two-terminal network of positive
resistors, capacitors and inductors only if it is positive real (PR). This module tests that
(:func:`positive_real`, with the reason when it fails), classifies biquadratics by the
quantities of Jiang & Smith (2011) (:func:`jiang_smith`), and synthesises networks
(:func:`synthesize`). Every network returned has been checked against its target.

Canonical form and quantities
-----------------------------
A biquadratic impedance ``Z(s) = (a2 s^2 + a1 s + a0) / (b2 s^2 + b1 s + b0)`` with all six
coefficients > 0 is, after scaling frequency by ``Omega = (a0 b0 / (a2 b2))^(1/4)`` and impedance
by ``k``, the canonical form of Jiang & Smith::

    Z_c(s) = (s^2 + 2 U sqrt(W) s + W) / (W s^2 + 2 V sqrt(W) s + 1)

``U`` and ``V`` are the damping ratios of the zeros and the poles, ``W = w_zeros / w_poles`` the
ratio of their natural frequencies. Derived here (the network quartets below map ``W`` to ``1/W``
under duality and frequency inversion, and swap ``U`` and ``V`` under duality):

- ``Kc = (1 - W^2)^2 + 4 W (U W - V)(U - V W)``, the resultant of the canonical numerator and
  denominator. ``Kc <= 0`` exactly when poles and zeros are real and interlace, i.e. ``Z`` is an
  RC impedance (``W >= 1``) or an RL impedance (``W <= 1``).
- ``lambda_Z`` >= 0 exactly when ``min Re Z(jw)`` is attained at ``w = 0`` or ``w = inf``::

      lambda_Z = 4 V (U W - V) - (W^2 - 1)          (W >= 1)
      lambda_Z = 4 V W (U - V W) - (1 - W^2)        (W <= 1)

  and ``lambda_Y`` is the same for the admittance ``1/Z`` (``U <-> V``, ``W -> 1/W``).
  ``lambda_c = max(lambda_Z, lambda_Y) >= 0`` is regularity in Jiang & Smith's sense.

The conditions of the paper's Table 2 follow: ``Kc <= 0`` (W >= 1 or W <= 1) is realised by the
RC or RL Foster and Cauer networks, two reactive elements of one kind and three resistors;
``Kc >= 0, lambda_c >= 0`` (W >= 1 or W <= 1) by the quartets of five-element networks with one
capacitor and one inductor built below, each network with its own sign condition on
``lambda_Z`` or ``lambda_Y``. A PR biquadratic with ``Kc > 0`` and ``lambda_c < 0`` is not
regular: no series-parallel network with two reactive elements realises it, and the general
Bott-Duffin procedure is used.

Networks
--------
Each base procedure realises the impedance ``Z`` directly; its quartet mates come from the
transforms of :mod:`fosusp_core.networks`: the dual (realises ``1/Z`` of the base target) and the
frequency inverse (``Z(1/s)``).

- ``Foster I``, ``Foster II``, ``Cauer I``, ``Cauer II``: RC impedances (RL by frequency
  inversion) of any degree; for a biquadratic, three resistors and two reactive elements.
- ``JS-A``: ``R1 + (C∥R2∥(R3 + L))`` and ``JS-B``: ``R1 + (C∥(R2 + (R3∥L)))``: remove
  ``R1 = Z(inf)``, then the capacitor of the pole at infinity of ``1/(Z - R1)``, then the
  first-order RL remainder; realisable iff ``Kc >= 0``, ``W >= 1``, ``lambda_Z >= 0``.
- ``paper``: ``(C∥R3) + (R1∥(R2 + L))``, the topology of docs/PHYSICS.md §3.2, eq. (10) with integer-order
  elements: partial fractions of ``Z`` with one positive and one negative residue.
- ``Bott-Duffin``: any PR function. Poles and zeros on the imaginary axis are removed (Foster
  preamble), then the minimum of ``Re Z`` or ``Re Y`` as a resistor; a minimum function left
  with ``Z(j w0) = j X`` is split by Richards' theorem,
  ``Z = [Z(k) R(s) ∥ C] + [Z(k)/R(s) ∥ L]`` with ``Z(k)/k = X/w0``, ``C = 1/(k Z(k))``,
  ``L = Z(k)/k``, and ``R(s) = (k Z(s) - s Z(k)) / (k Z(k) - s Z(s))``.

An element whose value comes out zero or infinite (a boundary case such as ``lambda_Z = 0``)
is shorted or opened, which gives the reduced-element variants (four elements, or three for a
first-order function).

Examples
--------
>>> from fosusp_core.synthesis import synthesize
>>> best = synthesize([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])[0]   # paper Eq. 7
>>> best.name, best.resistors, best.reactive
('Foster I (RC)', 3, 2)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from fosusp_core.errors import NotPositiveRealError, ParameterError, RealisationError
from fosusp_core.fotf import FOTF, from_rational
from fosusp_core.networks import (
    Capacitor,
    Element,
    FracCapacitor,
    FracInductor,
    Inductor,
    Network,
    Parallel,
    Resistor,
    Series,
    admittance_at,
    dual,
    element_value,
    frequency_inverse,
    impedance_at,
    is_fractional,
    renumbered,
    replace_elements,
    with_value,
)
from fosusp_core.oustaloup import OustaloupApprox, approximate
from fosusp_core.preferred_values import nearest_preferred

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Kind",
    "VERIFY_BAND",
    "VERIFY_RTOL",
    "PositiveRealReport",
    "positive_real",
    "require_positive_real",
    "JiangSmithQuantities",
    "jiang_smith",
    "Realisation",
    "Synthesis",
    "synthesize",
    "bott_duffin",
    "verify",
    "RoundedRealisation",
    "round_to_series",
    "round_network",
    "ElementRealisation",
    "IntegerOrderNetwork",
    "approximate_element",
    "integer_order_network",
]

Kind = Literal["admittance", "impedance"]
VERIFY_BAND: tuple[float, float] = (1e-3, 1e3)
"""Band [rad/s] over which every realisation is checked against its target."""
VERIFY_RTOL = 1e-6
"""Largest relative difference between a realisation's immittance and its target."""

_ROOT_RTOL = 1e-11  # a root this close to the imaginary axis (relative) is on it
_REAL_RTOL = 1e-8  # a root with |Im| this small (relative) is real, for the RC/RL test
_CANCEL_RTOL = 1e-9  # pole and zero this close (relative) cancel (roots are Newton-polished)
_SNAP_RTOL = 1e-10  # a computed quantity this small against its scale is zero


# ============================================================================ polynomials
def _poly(c: ArrayLike) -> NDArray[np.float64]:
    """Coefficients, highest power first, exact leading zeros stripped; the zero polynomial is ``[0.]``."""
    p = np.atleast_1d(np.asarray(c, dtype=float))
    nz = np.flatnonzero(p != 0.0)
    return p[nz[0] :].copy() if nz.size else np.zeros(1)


def _is_zero(p: NDArray[np.float64]) -> bool:
    return bool(np.all(p == 0.0))


def _deg(p: NDArray[np.float64]) -> int:
    return -1 if _is_zero(p) else int(p.size - 1)


def _pad(p: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    return np.concatenate([np.zeros(n - p.size), p]) if p.size < n else p


def _reverse(num: NDArray[np.float64], den: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Coefficients of ``F(1/s)`` from those of ``F(s)``."""
    n = max(num.size, den.size)
    return _poly(_pad(num, n)[::-1]), _poly(_pad(den, n)[::-1])


def _drop_leading(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """``p`` without its first coefficient, which the caller has cancelled exactly."""
    return _poly(p[1:]) if p.size > 1 else np.zeros(1)


def _drop_constant(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """``p / s`` for a ``p`` whose constant term the caller has cancelled exactly."""
    return _poly(p[:-1]) if p.size > 1 else np.zeros(1)


def _sub(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    n = max(a.size, b.size)
    out: NDArray[np.float64] = _pad(a, n) - _pad(b, n)
    return out


def _mul(a: NDArray[np.float64] | list[float], b: NDArray[np.float64]) -> NDArray[np.float64]:
    out: NDArray[np.float64] = np.convolve(np.asarray(a, dtype=np.float64), b)
    return out


def _divide_exact(p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``p / q`` for a ``q`` known to divide ``p``; the (round-off) remainder is dropped."""
    quot, _ = np.polydiv(p, q)
    return _poly(quot)


def _roots(p: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Roots of ``p``, each polished by Newton steps.

    The companion-matrix roots of a polynomial with widely spread roots are accurate only in
    absolute terms (the small ones lose relative accuracy); a few Newton steps restore it.
    """
    if p.size < 2:
        return np.zeros(0, dtype=complex)
    roots = np.roots(p).astype(complex)
    dp = np.polyder(p)
    best = roots
    best_val = np.abs(np.polyval(p, roots))
    x = roots
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(3):
            x = x - np.polyval(p, x) / np.polyval(dp, x)
            val = np.abs(np.polyval(p, x))
            better = val < best_val
            best = np.where(better, x, best)
            best_val = np.where(better, val, best_val)
    out: NDArray[np.complex128] = best
    return out


def _coefficients(num: ArrayLike, den: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validated, trimmed coefficients; ParameterError for malformed input."""
    out = []
    for name, c in (("numerator", num), ("denominator", den)):
        try:
            arr = np.atleast_1d(np.asarray(c, dtype=float))
        except (TypeError, ValueError) as err:
            raise ParameterError(f"{name} coefficients", c, "real numbers, highest power first") from err
        if arr.ndim != 1 or arr.size == 0:
            raise ParameterError(f"{name} coefficients", c, "a non-empty list of numbers, highest power first")
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"{name} coefficients", arr.tolist(), "finite numbers")
        out.append(_poly(arr))
    if _is_zero(out[1]):
        raise ParameterError("denominator coefficients", np.asarray(den, dtype=float).tolist(), "not all zero")
    return out[0], out[1]


def _cancel(num: NDArray[np.float64], den: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Remove common roots of numerator and denominator (the function is unchanged)."""
    if num.size < 2 or den.size < 2:
        return num, den
    rn = list(_roots(num))
    rd = list(_roots(den))
    keep_n: list[complex] = []
    found = False
    for z in rn:
        match = None
        for j, p in enumerate(rd):
            scale = max(abs(z), abs(p))
            if abs(z - p) <= _CANCEL_RTOL * scale or scale == 0.0:
                match = j
                break
        if match is None:
            keep_n.append(z)
        else:
            rd.pop(match)
            found = True
    if not found:
        return num, den
    n = num[0] * np.real(np.poly(keep_n)) if keep_n else np.array([num[0]])
    d = den[0] * np.real(np.poly(rd)) if rd else np.array([den[0]])
    return _poly(n), _poly(d)


def _value(num: NDArray[np.float64], den: NDArray[np.float64], s: ArrayLike) -> NDArray[np.complex128]:
    s_arr = np.asarray(s, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        out: NDArray[np.complex128] = np.asarray(np.polyval(num, s_arr) / np.polyval(den, s_arr), dtype=complex)
    return out


# ============================================================================ positive realness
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


def _check_kind(kind: str) -> None:
    if kind not in ("admittance", "impedance"):
        raise ParameterError("kind", kind, "'admittance' or 'impedance'")


def _fmt_s(r: complex) -> str:
    if abs(r.imag) <= 1e-12 * max(1.0, abs(r)):
        return f"{r.real:.6g}"
    return f"{r.real:.6g} {'+' if r.imag >= 0 else '-'} {abs(r.imag):.6g}j"


def _axis_roots(roots: NDArray[np.complex128]) -> tuple[list[complex], list[complex]]:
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
    roots = _roots(den)
    rhp, axis = _axis_roots(roots)
    if rhp:
        r = max(rhp, key=lambda x: x.real)
        return f"{label} in the right half-plane at s = {_fmt_s(r)}"
    for r in axis:
        near = [q for q in roots if abs(q - r) <= 1e-6 * max(abs(r), 1e-300) or (r == 0 and abs(q) <= 1e-9)]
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
    if _deg(n) == _deg(d) + 1:
        n = _drop_leading(_sub(n, (n[0] / d[0]) * _mul([1.0, 0.0], d)))
    _, axis = _axis_roots(_roots(d))
    for r in axis:
        if r == 0:
            d1 = _poly(d[:-1])
            k0 = n[-1] / d1[-1]
            n, d = _drop_constant(_sub(n, k0 * d1)), d1
        else:
            w2 = r.imag**2
            q = np.array([1.0, 0.0, w2])
            d2 = _divide_exact(d, q)
            two_k = float(np.real(np.polyval(n, r) / (r * np.polyval(d2, r))))
            n, d = _divide_exact(_sub(n, two_k * _mul([1.0, 0.0], d2)), q), d2
    return n, d


def _even_odd_at_jw(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``e(x), o(x)`` with ``p(jw) = e(w^2) + j w o(w^2)``, as polynomials in ``x = w^2``."""
    asc = p[::-1]
    e = asc[0::2] * (-1.0) ** np.arange(asc[0::2].size)
    o = asc[1::2] * (-1.0) ** np.arange(asc[1::2].size)
    return _poly(e[::-1]), _poly(o[::-1]) if o.size else np.zeros(1)


def _min_real_part(num: NDArray[np.float64], den: NDArray[np.float64]) -> tuple[float, float, float]:
    """``(min Re F(jw), w at the minimum [rad/s], |F(jw)| there)`` for ``F = num/den``.

    ``F`` must have no poles on the imaginary axis. ``w`` is ``inf`` when the infimum is the
    limit at infinity.
    """
    ne, no = _even_odd_at_jw(num)
    de, do = _even_odd_at_jw(den)
    x = np.array([1.0, 0.0])
    e_poly = -_sub(-_mul(ne, de), _mul(x, _mul(no, do)))
    q_poly = -_sub(-_mul(de, de), _mul(x, _mul(do, do)))
    de_dx = np.asarray(np.polyder(e_poly), dtype=np.float64)
    dq_dx = np.asarray(np.polyder(q_poly), dtype=np.float64)
    crit = _sub(_mul(de_dx, q_poly), _mul(e_poly, dq_dx))
    cand = [0.0]
    if _deg(_poly(crit)) >= 1:
        for r in np.roots(_poly(crit)):
            if abs(r.imag) <= 1e-7 * max(abs(r), 1e-300) and r.real > 0:
                cand.append(float(math.sqrt(r.real)))
    roots = np.concatenate([np.roots(num) if num.size > 1 else [], np.roots(den) if den.size > 1 else []])
    mags = np.abs(roots[np.abs(roots) > 0])
    lo, hi = (float(mags.min()), float(mags.max())) if mags.size else (1.0, 1.0)
    cand.extend(np.logspace(np.log10(lo) - 3, np.log10(hi) + 3, 121).tolist())
    w = np.array(cand)
    f = _value(num, den, 1j * w)
    i = int(np.argmin(f.real))
    best = (float(f.real[i]), float(w[i]), float(abs(f[i])))
    if _deg(num) == _deg(den):
        lim = float(num[0] / den[0])
    else:
        lim = 0.0
    at_zero = float(np.real(f[0]))
    # The ends are exact (no root finding) and a first-order function is monotonic there:
    # prefer an end unless the interior is lower by more than round-off.
    ends = min((at_zero, 0.0, float(abs(f[0]))), (lim, math.inf, abs(lim)))
    if max(_deg(num), _deg(den)) <= 1 or best[0] >= ends[0] - 1e-12 * max(best[2], ends[2]):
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
    _check_kind(kind)
    n, d = _coefficients(num, den)
    symbol, unit = _symbol(kind)

    def no(reason: str) -> PositiveRealReport:
        return PositiveRealReport(False, reason, kind)

    if _is_zero(n):
        return no(f"{symbol}(s) is identically zero")
    n, d = _cancel(n, d)
    dn, dd = _deg(n), _deg(d)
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
    if _is_zero(rn):
        return PositiveRealReport(True, "", kind)
    m, w, mag = _min_real_part(rn, rd)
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
        msg = f"{kind} {symbol}(s) = ({_poly_str(num)}) / ({_poly_str(den)}) is not positive real: {report.reason}"
        raise NotPositiveRealError(msg)


def _poly_str(c: ArrayLike) -> str:
    p = np.atleast_1d(np.asarray(c, dtype=float))
    terms = []
    for i, v in enumerate(p):
        power = p.size - 1 - i
        if v == 0 and p.size > 1:
            continue
        tail = "" if power == 0 else (" s" if power == 1 else f" s^{power}")
        terms.append(f"{v:.6g}{tail}")
    return " + ".join(terms).replace("+ -", "- ") if terms else "0"


# ============================================================================ Jiang & Smith quantities
@dataclass(frozen=True)
class JiangSmithQuantities:
    """Canonical-form quantities of a biquadratic impedance (see the module notes).

    Attributes
    ----------
    k : float
        Impedance scale: ``Z(s) = k W Z_c(s / Omega)`` [ohm].
    omega : float
        Frequency scale ``Omega`` [rad/s].
    U, V, W : float
        Damping ratios of the zeros and poles of ``Z``, and ``W = w_zeros / w_poles``.
    Kc : float
        Resultant of the canonical numerator and denominator (<= 0: RC or RL type).
    lambda_z, lambda_y, lambda_c : float
        Regularity margins of ``Z``, of ``Y = 1/Z``, and their maximum.
    """

    k: float
    omega: float
    U: float
    V: float
    W: float
    Kc: float
    lambda_z: float
    lambda_y: float
    lambda_c: float

    @property
    def regular(self) -> bool:
        """Jiang & Smith regular (``Kc <= 0`` or ``lambda_c >= 0``)."""
        return self.Kc <= 0 or self.lambda_c >= 0

    @property
    def table2_row(self) -> str:
        """The realisation condition row of the paper's Table 2 the function falls into."""
        w = "W >= 1" if self.W >= 1 else "W <= 1"
        if self.Kc <= 0:
            return f"Kc <= 0, {w}"
        if self.lambda_c >= 0:
            return f"Kc >= 0, {w}, lambda_c >= 0"
        return f"Kc >= 0, {w}, lambda_c < 0: not regular (Bott-Duffin)"

    def __str__(self) -> str:
        return (
            f"U = {self.U:.6g}, V = {self.V:.6g}, W = {self.W:.6g}, Kc = {self.Kc:.6g}, "
            f"lambda_Z = {self.lambda_z:.6g}, lambda_Y = {self.lambda_y:.6g} -> {self.table2_row}"
        )


def _lambda(U: float, V: float, W: float) -> float:
    if W >= 1:
        return 4 * V * (U * W - V) - (W * W - 1)
    return 4 * V * W * (U - V * W) - (1 - W * W)


def jiang_smith(num: ArrayLike, den: ArrayLike, *, kind: str = "admittance") -> JiangSmithQuantities:
    """Jiang & Smith quantities of a biquadratic, taken for its impedance ``Z`` (``1/Y`` for admittances).

    Parameters
    ----------
    num, den : array_like
        Three coefficients each, highest power first, all > 0.
    kind : {"admittance", "impedance"}
        What ``num/den`` is.

    Returns
    -------
    JiangSmithQuantities
        ``U, V, W, Kc, lambda_Z, lambda_Y, lambda_c`` and the Table 2 row.

    Raises
    ------
    ParameterError
        Unless both polynomials are quadratics with positive coefficients (the canonical form
        needs all six; degenerate biquadratics are synthesised without it).

    Examples
    --------
    >>> q = jiang_smith([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])   # paper Eq. 7 (admittance)
    >>> q.table2_row
    'Kc <= 0, W >= 1'
    """
    _check_kind(kind)
    n, d = _coefficients(num, den)
    z_num, z_den = (d, n) if kind == "admittance" else (n, d)
    if z_num.size != 3 or z_den.size != 3 or np.any(z_num <= 0) or np.any(z_den <= 0):
        raise ParameterError(
            "biquadratic coefficients", [n.tolist(), d.tolist()], "two quadratics with all six coefficients > 0"
        )
    a2, a1, a0 = (float(v) for v in z_num)
    b2, b1, b0 = (float(v) for v in z_den)
    omega = (a0 * b0 / (a2 * b2)) ** 0.25
    W = math.sqrt(a0 * b2 / (a2 * b0))
    U = a1 / (2 * math.sqrt(a0 * a2))
    V = b1 / (2 * math.sqrt(b0 * b2))
    k = a2 / (b2 * W)
    Kc = (1 - W * W) ** 2 + 4 * W * (U * W - V) * (U - V * W)
    lz = _lambda(U, V, W)
    ly = _lambda(V, U, 1 / W)
    return JiangSmithQuantities(k, omega, U, V, W, Kc, lz, ly, max(lz, ly))


# ============================================================================ building networks
class _Sentinel:
    def __init__(self, name: str) -> None:
        self.name = name

    def __repr__(self) -> str:
        return self.name


_OPEN = _Sentinel("OPEN")
_SHORT = _Sentinel("SHORT")
_Node = Network | _Sentinel


def _res(r: float) -> _Node:
    if r == 0.0:
        return _SHORT
    if math.isinf(r):
        return _OPEN
    return Resistor(r)


def _cap(c: float) -> _Node:
    if c == 0.0:
        return _OPEN
    if math.isinf(c):
        return _SHORT
    return Capacitor(c)


def _ind(inductance: float) -> _Node:
    if inductance == 0.0:
        return _SHORT
    if math.isinf(inductance):
        return _OPEN
    return Inductor(inductance)


def _ser(*parts: _Node) -> _Node:
    if any(p is _OPEN for p in parts):
        return _OPEN
    nets = [p for p in parts if isinstance(p, Network)]
    if not nets:
        return _SHORT
    return nets[0] if len(nets) == 1 else Series(tuple(nets))


def _par(*parts: _Node) -> _Node:
    if any(p is _SHORT for p in parts):
        return _SHORT
    nets = [p for p in parts if isinstance(p, Network)]
    if not nets:
        return _OPEN
    return nets[0] if len(nets) == 1 else Parallel(tuple(nets))


def _dual_node(n: _Node) -> _Node:
    if n is _OPEN:
        return _SHORT
    if n is _SHORT:
        return _OPEN
    assert isinstance(n, Network)
    return dual(n)


class _NotRealisable(Exception):
    """A procedure's conditions fail for this target (the message says which)."""


def _nonneg(name: str, value: float, scale: float) -> float:
    """``value`` snapped to 0 when negligible against ``scale``; _NotRealisable if negative."""
    if abs(value) <= _SNAP_RTOL * abs(scale):
        return 0.0
    if value < 0:
        raise _NotRealisable(f"{name} = {value:.6g} < 0")
    return value


# ---------------------------------------------------------------------------- RC / RL (Foster, Cauer)
def _interlaced_type(num: NDArray[np.float64], den: NDArray[np.float64]) -> str | None:
    """``"rc"`` or ``"rl"`` if ``num/den`` is an RC or RL impedance (real, interlaced, <= 0), else None."""
    dn, dd = _deg(num), _deg(den)
    if dn < 0 or num[0] / den[0] <= 0 or abs(dn - dd) > 1:
        return None
    if dn == 0 and dd == 0:
        return "rc"
    crit: list[tuple[float, str]] = []
    for label, p in (("zero", num), ("pole", den)):
        if p.size < 2:
            continue
        for r in _roots(p):
            if abs(r.imag) > _REAL_RTOL * max(abs(r), 1e-300) or r.real > _REAL_RTOL * abs(r):
                return None
            crit.append((abs(float(r.real)), label))
    crit.sort()
    for (a, la), (b, lb) in itertools.pairwise(crit):
        if la == lb or b - a <= _CANCEL_RTOL * b:
            return None
    first = crit[0][1]
    if first == "pole" and dn in (dd - 1, dd):
        return "rc"
    if first == "zero" and dn in (dd, dd + 1):
        return "rl"
    return None


def _real_roots(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Roots of a polynomial known to have real non-positive roots; an exact zero constant gives 0."""
    if p.size < 2:
        return np.zeros(0)
    if p[-1] == 0.0:
        return np.concatenate([[0.0], _real_roots(_drop_constant(p))])
    return np.minimum(np.real(_roots(p)), 0.0)


def _foster1_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> _Node:
    """``R_inf + C0 + sum (R_i ∥ C_i)``: partial fractions of the RC impedance."""
    parts: list[_Node] = []
    if _deg(num) == _deg(den):
        parts.append(_res(num[0] / den[0]))
    dder = np.polyder(den)
    for p in _real_roots(den):
        residue = float(np.polyval(num, p) / np.polyval(dder, p))
        if not residue > 0:
            raise _NotRealisable(f"residue {residue:.6g} at s = {p:.6g} is not > 0")
        if p == 0.0:
            parts.append(_cap(1.0 / residue))
        else:
            parts.append(_par(_res(residue / -p), _cap(1.0 / residue)))
    return _ser(*parts)


def _foster2_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> _Node:
    """``C_inf ∥ R0 ∥ (R_i + C_i) ...``: partial fractions of ``Y(s)/s`` of the RC impedance's admittance."""
    y_num, y_den = den, num  # Y = den/num, an RC admittance
    parts: list[_Node] = []
    if _deg(y_num) == _deg(y_den) + 1:
        parts.append(_cap(y_num[0] / y_den[0]))
    zeros = _real_roots(y_den)
    if not np.any(zeros == 0.0):
        parts.append(_res(float(y_den[-1] / y_num[-1])) if y_num[-1] != 0 else _OPEN)
    yder = np.polyder(y_den)
    for z in zeros:
        if z == 0.0:
            raise _NotRealisable("an RC admittance has no pole at s = 0")
        k = float(np.polyval(y_num, z) / (z * np.polyval(yder, z)))
        if not k > 0:
            raise _NotRealisable(f"residue {k:.6g} of Y/s at s = {z:.6g} is not > 0")
        parts.append(_ser(_res(1.0 / k), _cap(k / -z)))
    return _par(*parts)


def _ladder(steps: Sequence[tuple[str, _Node]]) -> _Node:
    """``s1 + (p1 ∥ (s2 + (p2 ∥ ...)))`` from ("series" | "shunt", element) steps in order."""
    acc: _Node | None = None
    for role, elem in reversed(steps):
        if acc is None:
            acc = elem
        elif role == "series":
            acc = _ser(elem, acc)
        else:
            acc = _par(elem, acc)
    return _SHORT if acc is None else acc


def _cauer1_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> _Node:
    """Continued fraction at infinity: ``R1 + (C1 ∥ (R2 + (C2 ∥ ...)))``."""
    n, d = num.copy(), den.copy()
    steps: list[tuple[str, _Node]] = []
    for _ in range(2 * (den.size + num.size)):
        if _deg(n) == _deg(d):
            r = n[0] / d[0]
            if not r > 0:
                raise _NotRealisable(f"Cauer I resistor {r:.6g} is not > 0")
            steps.append(("series", _res(r)))
            n = _drop_leading(_sub(n, r * d))
        if _is_zero(n):
            return _ladder(steps)
        if _deg(d) != _deg(n) + 1:
            raise _NotRealisable("Cauer I expansion does not alternate")
        c = d[0] / n[0]
        if not c > 0:
            raise _NotRealisable(f"Cauer I capacitor {c:.6g} is not > 0")
        steps.append(("shunt", _cap(c)))
        d = _drop_leading(_sub(d, c * _mul([1.0, 0.0], n)))
        if _is_zero(d):
            return _ladder(steps)
    raise _NotRealisable("Cauer I expansion did not terminate")


def _cauer2_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> _Node:
    """Continued fraction at zero: ``R1 ∥ (C1 + (R2 ∥ (C2 + ...)))`` (a leading series C for a pole at 0)."""
    n, d = num.copy(), den.copy()
    steps: list[tuple[str, _Node]] = []
    for _ in range(2 * (den.size + num.size)):
        if d[-1] == 0.0:  # pole of Z at 0: series capacitor
            d1 = _drop_constant(d)
            k = n[-1] / d1[-1]
            if not k > 0:
                raise _NotRealisable(f"Cauer II capacitor 1/{k:.6g} is not > 0")
            steps.append(("series", _cap(1.0 / k)))
            n, d = _drop_constant(_sub(n, k * d1)), d1
            if _is_zero(n):
                return _ladder(steps)
        g = d[-1] / n[-1]  # Y(0): shunt resistor
        if g < 0:
            raise _NotRealisable(f"Cauer II conductance {g:.6g} is not >= 0")
        steps.append(("shunt", _res(1.0 / g) if g > 0 else _OPEN))
        d = _sub(d, g * n)
        d[-1] = 0.0
        d = _poly(d)
        if _is_zero(d):
            return _ladder(steps)
    raise _NotRealisable("Cauer II expansion did not terminate")


# ---------------------------------------------------------------------------- five-element (one L, one C)
def _js_remainder(
    num: NDArray[np.float64], den: NDArray[np.float64]
) -> tuple[float, float, float, float, float, float, float]:
    """``Z = R1 + 1/(C s + (p s + q)/(alpha s + beta))``: returns R1, C, p, q, alpha, beta, Delta."""
    if num.size != 3 or den.size != 3:
        raise _NotRealisable("not a biquadratic")
    a2, a1, a0 = num
    b2, b1, b0 = den
    r1 = a2 / b2
    alpha = a1 - r1 * b1
    beta = _nonneg("Z(0) - Z(inf) (W >= 1 needed)", a0 - r1 * b0, a0)
    if not alpha > _SNAP_RTOL * abs(a1):
        raise _NotRealisable("Z - Z(inf) has no first-order numerator (lambda_Z < 0)")
    c = b2 / alpha
    p = _nonneg("lambda_Z (shunt conductance at infinity)", b1 - b2 * beta / alpha, b1)
    q = float(b0)
    delta = alpha * q - p * beta
    if not delta > _SNAP_RTOL * alpha * q:
        raise _NotRealisable("the first-order remainder is RC, not RL (Kc < 0)")
    return float(r1), float(c), p, q, float(alpha), beta, float(delta)


def _js_a(num: NDArray[np.float64], den: NDArray[np.float64]) -> _Node:
    """``R1 + (C ∥ R2 ∥ (R3 + L))``."""
    r1, c, p, _, alpha, beta, delta = _js_remainder(num, den)
    g2 = p / alpha
    branch = _ser(_res(alpha * beta / delta), _ind(alpha * alpha / delta))
    return _ser(_res(r1), _par(_cap(c), _res(1.0 / g2) if g2 > 0 else _OPEN, branch))


def _js_b(num: NDArray[np.float64], den: NDArray[np.float64]) -> _Node:
    """``R1 + (C ∥ (R2 + (R3 ∥ L)))``."""
    r1, c, p, q, _, beta, delta = _js_remainder(num, den)
    r3 = _OPEN if p == 0.0 else _res(delta / (q * p))
    inner = _ser(_res(beta / q), _par(r3, _ind(delta / (q * q))))
    return _ser(_res(r1), _par(_cap(c), inner))


def _paper_topology(num: NDArray[np.float64], den: NDArray[np.float64]) -> _Node:
    """``(C ∥ R3) + (R1 ∥ (R2 + L))`` from partial fractions with residues of opposite sign."""
    if num.size != 3 or den.size != 3:
        raise _NotRealisable("not a biquadratic")
    disc = den[1] ** 2 - 4 * den[0] * den[2]
    if not disc > 0:
        raise _NotRealisable("poles of Z are not real and distinct (V <= 1)")
    poles = np.real(_roots(den))
    if np.any(poles >= 0):
        raise _NotRealisable("a pole of Z is not in the left half-plane")
    k = num[0] / den[0]
    dder = np.polyder(den)
    res = [float(np.polyval(num, p) / np.polyval(dder, p)) for p in poles]
    pos = [i for i in range(2) if res[i] > 0]
    if len(pos) != 1:
        raise _NotRealisable("the residues of Z are not of opposite sign")
    i, j = pos[0], 1 - pos[0]
    ru, sig_u = res[i], -float(poles[i])
    rn, sig_n = -res[j], -float(poles[j])
    inductance = k * k / rn
    r2 = _nonneg("R2", sig_n * inductance - k, k)
    return _ser(_par(_cap(1.0 / ru), _res(ru / sig_u)), _par(_res(float(k)), _ser(_res(r2), _ind(float(inductance)))))


# ---------------------------------------------------------------------------- general (Bott-Duffin)
@dataclass
class _Counter:
    bott_duffin_steps: int = 0


def _general(num: NDArray[np.float64], den: NDArray[np.float64], count: _Counter, depth: int = 0) -> _Node:
    """Realise the PR impedance ``num/den`` (Foster preamble, resistance removal, Bott-Duffin)."""
    if depth > 40:
        raise _NotRealisable("the general procedure did not terminate")
    n, d = _cancel(_poly(num), _poly(den))
    if _is_zero(n):
        return _SHORT
    if _deg(n) == 0 and _deg(d) == 0:
        r = n[0] / d[0]
        if not r > 0:
            raise _NotRealisable(f"resistance {r:.6g} is not > 0")
        return _res(float(r))
    parts: list[_Node] = []
    # Poles of Z on the jω axis, infinity and 0 included: series L, C and L∥C tanks.
    if _deg(n) == _deg(d) + 1:
        inductance = n[0] / d[0]
        parts.append(_ind(float(inductance)))
        n = _drop_leading(_sub(n, inductance * _mul([1.0, 0.0], d)))
    if d.size > 1 and d[-1] == 0.0:
        d1 = _drop_constant(d)
        k0 = n[-1] / d1[-1]
        parts.append(_cap(float(1.0 / k0)))
        n, d = _drop_constant(_sub(n, k0 * d1)), d1
    if d.size > 2:
        _, axis = _axis_roots(_roots(d))
        for r in (x for x in axis if x != 0):
            w2 = r.imag**2
            quad = np.array([1.0, 0.0, w2])
            d2 = _divide_exact(d, quad)
            two_k = float(np.real(np.polyval(n, r) / (r * np.polyval(d2, r))))
            parts.append(_par(_cap(1.0 / two_k), _ind(two_k / w2)))
            n, d = _divide_exact(_sub(n, two_k * _mul([1.0, 0.0], d2)), quad), d2
    if parts:
        return _ser(*parts, _general(n, d, count, depth + 1))
    # Zeros of Z there are poles of Y: realise Y the same way and take the dual network.
    has_axis_zero = _deg(d) == _deg(n) + 1 or (n.size > 1 and n[-1] == 0.0)
    if not has_axis_zero and n.size > 2:
        has_axis_zero = any(x != 0 for x in _axis_roots(_roots(n))[1])
    if has_axis_zero:
        return _dual_node(_general(d, n, count, depth + 1))
    m_z, w_z, mag_z = _min_real_part(n, d)
    if m_z > 1e-12 * mag_z:
        rem = _remainder(n, d, m_z, w_z)
        rest = _general(rem, d, count, depth + 1) if _at_end(w_z) else _minimum_function(rem, d, w_z, count, depth)
        return _ser(_res(m_z), rest)
    m_y, w_y, mag_y = _min_real_part(d, n)
    if m_y > 1e-12 * mag_y:
        rem = _remainder(d, n, m_y, w_y)
        rest = _general(rem, n, count, depth + 1) if _at_end(w_y) else _minimum_function(rem, n, w_y, count, depth)
        return _par(_res(1.0 / m_y), _dual_node(rest))
    return _minimum_function(n, d, w_z, count, depth)


def _at_end(w: float) -> bool:
    return w == 0.0 or math.isinf(w)


def _minimum_function(n: NDArray[np.float64], d: NDArray[np.float64], w0: float, count: _Counter, depth: int) -> _Node:
    """Realise ``Z = n/d`` with ``Re Z(j w0) = 0`` at a finite ``w0 > 0``."""
    if not (0 < w0 < math.inf):
        raise _NotRealisable(f"minimum function with its zero of Re at w = {w0}")
    z0 = complex(_value(n, d, 1j * w0))
    scale = max(abs(z0), float(np.max(np.abs(_value(n, d, 1j * w0 * np.array([0.1, 1.0, 10.0]))))))
    if abs(z0.imag) <= 1e-13 * scale:
        # Z(j w0) = 0: a zero pair on the axis, i.e. a pole pair of Y: a series-LC shunt branch.
        quad = np.array([1.0, 0.0, w0 * w0])
        n2 = _divide_exact(n, quad)
        s1 = np.array([1.0, 0.0])
        two_k = float(np.real(np.polyval(d, 1j * w0) / (np.polyval(n2, 1j * w0) * 1j * w0)))
        if not two_k > 0:
            raise _NotRealisable("axis zero with a non-positive residue")
        rest = _divide_exact(_sub(d, two_k * _mul(s1, n2)), quad)
        branch = _par(_cap(1.0 / two_k), _ind(two_k / (w0 * w0)))
        return _dual_node(_ser(branch, _general(rest, n2, count, depth + 1)))
    return _bott_duffin_step(n, d, w0, count, depth)


def _remainder(n: NDArray[np.float64], d: NDArray[np.float64], m: float, w: float) -> NDArray[np.float64]:
    """Numerator of ``n/d - m``, with the zero it gets at ``w = 0`` or infinity made exact."""
    out = _sub(n, m * d)
    if w == 0.0:
        out[-1] = 0.0
    elif math.isinf(w):
        out[0] = 0.0
    return _poly(out)


def _bott_duffin_step(n: NDArray[np.float64], d: NDArray[np.float64], w0: float, count: _Counter, depth: int) -> _Node:
    if not (0 < w0 < math.inf):
        raise _NotRealisable(f"minimum function with its zero of Re at w = {w0}")
    z0 = complex(_value(n, d, 1j * w0))
    x = z0.imag
    if x < 0:
        # Y(j w0) = j (-1/X) has a positive imaginary part: apply the step to Y and take the dual.
        return _dual_node(_bott_duffin_step(d, n, w0, count, depth))
    if x == 0:
        raise _NotRealisable("minimum function with Z(j w0) = 0 (a zero on the jω axis)")
    count.bott_duffin_steps += 1
    target = x / w0

    def g(k: float) -> float:
        return float(np.real(_value(n, d, k))) / k - target

    k = _bracket_root(g, w0)
    zk = float(np.real(_value(n, d, k)))
    # R(s) = (k Z(s) - s Z(k)) / (k Z(k) - s Z(s)) = P / Q, both vanishing at s = k.
    s = np.array([1.0, 0.0])
    p = _sub(k * n, zk * _mul(s, d))
    q = _sub(k * zk * d, _mul(s, n))
    root = np.array([1.0, -k])
    p, q = _divide_exact(p, root), _divide_exact(q, root)
    quad = np.array([1.0, 0.0, w0 * w0])
    if _deg(p) < 2:
        raise _NotRealisable("Bott-Duffin: Richards' function has no zero pair at ±j w0")
    p2 = _divide_exact(p, quad)
    # Z1 = Z(k) R = Z(k) quad p2 / q: zeros at ±j w0, so its admittance has a series-LC branch.
    y1_num = q
    two_k1 = float(np.real(np.polyval(q, 1j * w0) / (zk * np.polyval(p2, 1j * w0) * 1j * w0)))
    y1_rest = _divide_exact(_sub(y1_num, two_k1 * _mul(s, zk * p2)), quad)
    branch1 = _ser(_ind(1.0 / two_k1), _cap(two_k1 / (w0 * w0)))
    sub1 = _par(branch1, _dual_node(_general(y1_rest, zk * p2, count, depth + 1)))
    # Z2 = Z(k) / R = Z(k) q / (quad p2): poles at ±j w0, a series L∥C tank.
    two_k2 = float(np.real(zk * np.polyval(q, 1j * w0) / (np.polyval(p2, 1j * w0) * 1j * w0)))
    z2_rest = _divide_exact(_sub(zk * q, two_k2 * _mul(s, p2)), quad)
    tank = _par(_cap(1.0 / two_k2), _ind(two_k2 / (w0 * w0)))
    sub2 = _ser(tank, _general(z2_rest, p2, count, depth + 1))
    return _ser(_par(sub1, _cap(1.0 / (k * zk))), _par(sub2, _ind(zk / k)))


def _bracket_root(g: Callable[[float], float], start: float) -> float:
    """Root of the decreasing ``g`` on ``(0, inf)``, bracketed geometrically from ``start``."""
    from scipy.optimize import brentq  # type: ignore[import-untyped]

    lo = hi = start
    for _ in range(200):
        if g(lo) > 0:
            break
        lo /= 4.0
    for _ in range(200):
        if g(hi) < 0:
            break
        hi *= 4.0
    if not (g(lo) > 0 > g(hi)):
        raise _NotRealisable("Bott-Duffin: no k > 0 with Z(k)/k = X/w0")
    return float(brentq(g, lo, hi, xtol=1e-300, rtol=1e-15, maxiter=500))


# ============================================================================ realisations
@dataclass(frozen=True, eq=False)
class Realisation:
    """One verified network for a target immittance.

    Attributes
    ----------
    name : str
        E.g. ``"Foster I (RC)"``, ``"JS-A dual"``, ``"Bott-Duffin"``.
    family : str
        The class it belongs to (``"Kc <= 0"``, ``"Kc >= 0"``, ``"paper topology"``, ``"general"``).
    condition : str
        The realisability condition of this network.
    network : Network
        Elements named ``R1.., C1.., L1..``.
    kind : str
        ``"admittance"`` or ``"impedance"``: what the target is.
    num, den : ndarray
        The target's coefficients, highest power first.
    max_rel_error : float
        Largest ``|F_net - F| / |F|`` over :data:`VERIFY_BAND`.
    """

    name: str
    family: str
    condition: str
    network: Network
    kind: str
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    max_rel_error: float

    @property
    def topology(self) -> str:
        """The network's topology (``+`` series, ``∥`` parallel)."""
        return str(self.network)

    @property
    def element_count(self) -> int:
        """Number of elements."""
        return sum(1 for _ in self.network.elements())

    @property
    def resistors(self) -> int:
        """Number of resistors."""
        return sum(1 for e in self.network.elements() if isinstance(e, Resistor))

    @property
    def reactive(self) -> int:
        """Number of capacitors and inductors."""
        return self.element_count - self.resistors

    def values(self) -> dict[str, float]:
        """Element name -> value [ohm, F or H]."""
        return {e.name: element_value(e) for e in self.network.elements()}

    def describe(self) -> str:
        """Name, topology, element values and verification, one element per line."""
        lines = [
            f"{self.name}: {self.topology}  ({self.resistors} R + {self.reactive} reactive; {self.condition})",
        ]
        lines += [f"    {e.value_str()}" for e in self.network.elements()]
        band = f"{VERIFY_BAND[0]:g}..{VERIFY_BAND[1]:g} rad/s"
        lines.append(f"    verified: max relative error {self.max_rel_error:.2e} over {band}")
        return "\n".join(lines)


def _check_grid(band: tuple[float, float], points: int) -> NDArray[np.float64]:
    """Log-spaced check frequencies [rad/s]; the inner ones are moved off round numbers.

    A lossless sub-network (series LC, parallel LC tank) evaluated exactly at its resonance
    gives 0 * inf; round numbers such as 1 rad/s are where synthesised resonances fall.
    """
    x = np.linspace(math.log10(band[0]), math.log10(band[1]), points)
    x[1:-1] += 1e-3 * (math.sqrt(2.0) - 1.0) * (x[1] - x[0])
    out: NDArray[np.float64] = 10.0**x
    return out


def verify(
    network: Network,
    num: ArrayLike,
    den: ArrayLike,
    *,
    kind: str = "admittance",
    band: tuple[float, float] = VERIFY_BAND,
    points: int = 241,
) -> float:
    """Largest relative difference between ``network``'s immittance and ``num/den`` over ``band``.

    Parameters
    ----------
    network : Network
        Integer-order elements only.
    num, den : array_like
        Target coefficients, highest power first.
    kind : {"admittance", "impedance"}
        Compare the network's admittance or impedance.
    band : tuple of float
        ``(w_lo, w_hi)`` [rad/s], log-spaced ``points``.

    Returns
    -------
    float
        ``max |F_net(jw) - F(jw)| / |F(jw)|``.

    Raises
    ------
    RealisationError
        If an element value is not positive and finite or the network holds a fractional element.
    """
    _check_kind(kind)
    for e in network.elements():
        v = element_value(e)
        if not (math.isfinite(v) and v > 0) or isinstance(e, (FracCapacitor, FracInductor)):
            raise RealisationError(f"element {e.value_str()} is not a positive, finite R, L or C")
    w = _check_grid(band, points)
    s = 1j * w
    got = admittance_at(network, s) if kind == "admittance" else impedance_at(network, s)
    n, d = _coefficients(num, den)
    want = _value(n, d, s)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        err = np.abs(got - want) / np.abs(want)
    if not np.all(np.isfinite(err)):
        return math.inf
    return float(np.max(err))


if TYPE_CHECKING:
    _Procedure = Callable[[NDArray[np.float64], NDArray[np.float64]], _Node]
_Orientation = Literal["base", "inverse", "dual", "dual-inverse"]


def _oriented(
    proc: _Procedure, orientation: _Orientation, z_num: NDArray[np.float64], z_den: NDArray[np.float64]
) -> _Node:
    """Apply ``proc`` to the target its quartet mate needs and transform the network back."""
    if orientation == "base":
        return proc(z_num, z_den)
    if orientation == "inverse":
        n, d = _reverse(z_num, z_den)
        node = proc(n, d)
        return node if isinstance(node, _Sentinel) else frequency_inverse(node)
    if orientation == "dual":
        return _dual_node(proc(z_den, z_num))
    n, d = _reverse(z_den, z_num)
    node = proc(n, d)
    return _dual_node(node if isinstance(node, _Sentinel) else frequency_inverse(node))


_JS_CONDITIONS: dict[str, str] = {
    "base": "Kc >= 0, W >= 1, lambda_Z >= 0",
    "dual-inverse": "Kc >= 0, W >= 1, lambda_Y >= 0",
    "inverse": "Kc >= 0, W <= 1, lambda_Z >= 0",
    "dual": "Kc >= 0, W <= 1, lambda_Y >= 0",
}
_ORIENTATIONS: tuple[_Orientation, ...] = ("base", "dual-inverse", "inverse", "dual")


def _candidates(
    z_num: NDArray[np.float64], z_den: NDArray[np.float64]
) -> list[tuple[str, str, str, Callable[[], _Node]]]:
    """(name, family, condition, builder) for every procedure that applies to the impedance."""
    out: list[tuple[str, str, str, Callable[[], _Node]]] = []
    kind = _interlaced_type(z_num, z_den)
    biquad = z_num.size == 3 and z_den.size == 3 and bool(np.all(z_num > 0) and np.all(z_den > 0))
    if kind is not None:
        tag = "RC" if kind == "rc" else "RL"
        w = "W >= 1" if kind == "rc" else "W <= 1"
        cond = f"Kc <= 0, {w}" if biquad else f"{tag} impedance (real interlaced poles and zeros)"
        orient: _Orientation = "base" if kind == "rc" else "inverse"
        for name, proc in (
            ("Foster I", _foster1_rc),
            ("Foster II", _foster2_rc),
            ("Cauer I", _cauer1_rc),
            ("Cauer II", _cauer2_rc),
        ):
            out.append((f"{name} ({tag})", "Kc <= 0", cond, _bind(proc, orient, z_num, z_den)))
    if biquad:
        for label, proc in (("JS-A", _js_a), ("JS-B", _js_b)):
            for o in _ORIENTATIONS:
                name = label if o == "base" else f"{label} {o}"
                out.append((name, "Kc >= 0", _JS_CONDITIONS[o], _bind(proc, o, z_num, z_den)))
        for o in _ORIENTATIONS:
            name = "paper" if o == "base" else f"paper {o}"
            cond = "real poles of the target's quartet form, residues of opposite sign"
            out.append((name, "paper topology", cond, _bind(_paper_topology, o, z_num, z_den)))
    return out


def _bind(proc: _Procedure, o: _Orientation, n: NDArray[np.float64], d: NDArray[np.float64]) -> Callable[[], _Node]:
    def build() -> _Node:
        return _oriented(proc, o, n, d)

    return build


def _target(
    num: ArrayLike, den: ArrayLike, kind: str
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Validated target, PR-checked: (num, den) as given, and the reduced impedance (z_num, z_den)."""
    _check_kind(kind)
    n, d = _coefficients(num, den)
    require_positive_real(n, d, kind=kind)
    rn, rd = _cancel(n, d)
    z_num, z_den = (rd, rn) if kind == "admittance" else (rn, rd)
    return n, d, z_num, z_den


def _finish(
    name: str, family: str, condition: str, node: _Node, kind: str, n: NDArray[np.float64], d: NDArray[np.float64]
) -> Realisation:
    if isinstance(node, _Sentinel):
        raise _NotRealisable(f"the network reduces to a {node.name.lower()} circuit")
    net = renumbered(node)
    err = verify(net, n, d, kind=kind)
    if not err <= VERIFY_RTOL:
        msg = (
            f"{name} realisation {net.describe()} of {kind} ({_poly_str(n)}) / ({_poly_str(d)}) "
            f"differs from its target by {err:.3g} (relative) over {VERIFY_BAND[0]:g}..{VERIFY_BAND[1]:g} rad/s, "
            f"more than {VERIFY_RTOL:g}"
        )
        raise RealisationError(msg)
    return Realisation(name, family, condition, net, kind, n, d, err)


def bott_duffin(num: ArrayLike, den: ArrayLike, *, kind: str = "admittance") -> Realisation:
    """Realise any PR function by the general procedure (Foster preamble, resistance removal, Bott-Duffin).

    Parameters
    ----------
    num, den : array_like
        Coefficients, highest power first.
    kind : {"admittance", "impedance"}
        What the target is.

    Returns
    -------
    Realisation
        Named ``"Bott-Duffin"`` if a Bott-Duffin step was needed (a non-regular function), else
        ``"general (no Bott-Duffin step)"``.

    Raises
    ------
    NotPositiveRealError
        If the target is not PR (no network is built).
    RealisationError
        If the network fails its verification.

    Examples
    --------
    >>> r = bott_duffin([1.0, 1.0, 4.0], [1.0, 1.0, 1.0], kind="impedance")   # not regular
    >>> r.name, r.reactive
    ('Bott-Duffin', 6)
    """
    n, d, z_num, z_den = _target(num, den, kind)
    return _bott_duffin(n, d, z_num, z_den, kind)


def _bott_duffin(
    n: NDArray[np.float64], d: NDArray[np.float64], z_num: NDArray[np.float64], z_den: NDArray[np.float64], kind: str
) -> Realisation:
    count = _Counter()
    try:
        node = _general(z_num, z_den, count)
        name = "Bott-Duffin" if count.bott_duffin_steps else "general (no Bott-Duffin step)"
        return _finish(name, "general", "any positive-real function", node, kind, n, d)
    except _NotRealisable as err:
        msg = f"general synthesis of the PR {kind} ({_poly_str(n)}) / ({_poly_str(d)}) failed: {err}"
        raise RealisationError(msg) from err


@dataclass(frozen=True, eq=False)
class Synthesis:
    """Every verified realisation of one target, and the candidates that were refused.

    Iterating, indexing and ``len`` go over :attr:`realisations`.

    Attributes
    ----------
    kind : str
        ``"admittance"`` or ``"impedance"``.
    num, den : ndarray
        The target's coefficients, highest power first.
    realisations : tuple of Realisation
        Fewest elements first.
    rejected : tuple of (str, str)
        ``(name, reason)`` of every network whose conditions held but which failed its
        verification (ill-conditioned element values); never returned as a realisation.
    quantities : JiangSmithQuantities or None
        For a biquadratic with six positive coefficients.
    """

    kind: str
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    realisations: tuple[Realisation, ...]
    rejected: tuple[tuple[str, str], ...]
    quantities: JiangSmithQuantities | None

    def __iter__(self) -> Iterator[Realisation]:
        return iter(self.realisations)

    def __getitem__(self, i: int) -> Realisation:
        return self.realisations[i]

    def __len__(self) -> int:
        return len(self.realisations)

    def pick(self, name: str | None = None) -> Realisation:
        """The realisation called ``name`` (or whose name starts with it); default the first.

        Raises
        ------
        ParameterError
            If no realisation matches.
        """
        if name is None:
            return self.realisations[0]
        picks = [r for r in self.realisations if r.name == name] or [
            r for r in self.realisations if r.name.startswith(name)
        ]
        if not picks:
            raise ParameterError("realisation", name, "one of " + ", ".join(r.name for r in self.realisations))
        return picks[0]


def synthesize(num: ArrayLike, den: ArrayLike, *, kind: str = "admittance", general: bool = True) -> Synthesis:
    """Every network this module knows that realises the PR immittance ``num/den``, each verified.

    Parameters
    ----------
    num, den : array_like
        Coefficients, highest power first (any degree; the five-element families need a
        biquadratic).
    kind : {"admittance", "impedance"}
        What the target is.
    general : bool
        Include the general (Bott-Duffin) realisation, which exists for every PR function.

    Returns
    -------
    Synthesis
        The realisations, fewest elements first, then in the order Foster, Cauer,
        Jiang-Smith quartets, paper topology, general; networks identical to an earlier one
        are left out.

    Raises
    ------
    NotPositiveRealError
        If the target is not PR, with the reason; no network is built.
    ParameterError
        For malformed coefficients or kind.
    RealisationError
        If no network passes its verification (relative error at most :data:`VERIFY_RTOL`
        over :data:`VERIFY_BAND`).

    Examples
    --------
    >>> rs = synthesize([0.0082, 5.43, 3.57], [1.0, 1.52, 0.0023])   # paper Eq. 8
    >>> [r.name for r in rs][:4]
    ['Foster I (RL)', 'Foster II (RL)', 'Cauer I (RL)', 'Cauer II (RL)']
    """
    n, d, z_num, z_den = _target(num, den, kind)
    out: list[Realisation] = []
    rejected: list[tuple[str, str]] = []
    seen: set[str] = set()

    def add(r: Realisation) -> None:
        key = r.network.describe()
        if key not in seen:
            seen.add(key)
            out.append(r)

    for name, family, cond, build in _candidates(z_num, z_den):
        try:
            add(_finish(name, family, cond, build(), kind, n, d))
        except _NotRealisable:
            continue
        except RealisationError as err:
            rejected.append((name, str(err)))
    if general:
        try:
            add(_bott_duffin(n, d, z_num, z_den, kind))
        except RealisationError as err:
            rejected.append(("general", str(err)))
    if not out:
        reasons = "; ".join(f"{name}: {why}" for name, why in rejected)
        raise RealisationError(
            f"no network for the {kind} ({_poly_str(n)}) / ({_poly_str(d)}) passed its check: {reasons}"
        )
    order = {r.name: i for i, r in enumerate(out)}
    out.sort(key=lambda r: (r.element_count, order[r.name]))
    try:
        q: JiangSmithQuantities | None = jiang_smith(n, d, kind=kind)
    except ParameterError:
        q = None
    return Synthesis(kind, n, d, tuple(out), tuple(rejected), q)


# ============================================================================ preferred values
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
        Largest relative immittance error against the target over :data:`VERIFY_BAND`.
    max_db, max_deg : float
        Largest magnitude [dB] and phase [deg] error there.
    """

    source: Realisation
    series: str
    network: Network
    max_rel_error: float
    max_db: float
    max_deg: float

    def describe(self) -> str:
        """Values and the resulting error."""
        values = ", ".join(e.value_str() for e in self.network.elements())
        return (
            f"{self.source.name} rounded to {self.series}: {values}\n"
            f"    immittance error vs target: max {100 * self.max_rel_error:.3g} % "
            f"({self.max_db:.3g} dB, {self.max_deg:.3g} deg) over {VERIFY_BAND[0]:g}..{VERIFY_BAND[1]:g} rad/s"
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


def round_to_series(realisation: Realisation, series: str = "E24") -> RoundedRealisation:
    """Round every element of ``realisation`` to the nearest value of an E series and report the error.

    Parameters
    ----------
    realisation : Realisation
        An exact realisation.
    series : str
        ``"E6"``, ``"E12"``, ``"E24"``, ``"E48"``, ``"E96"`` or ``"E192"``.

    Returns
    -------
    RoundedRealisation
        The rounded network and its immittance error against the target.

    Raises
    ------
    ParameterError
        For an unknown series.

    Examples
    --------
    >>> r = synthesize([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])[0]
    >>> rr = round_to_series(r, "E96")
    >>> rr.max_rel_error < 0.02
    True
    """
    net = round_network(realisation.network, series)
    w = _check_grid(VERIFY_BAND, 241)
    s = 1j * w
    got = admittance_at(net, s) if realisation.kind == "admittance" else impedance_at(net, s)
    want = _value(realisation.num, realisation.den, s)
    rel, db, deg = _errors(got, want)
    return RoundedRealisation(realisation, series, net, rel, db, deg)


# ============================================================================ fractional networks
@dataclass(frozen=True, eq=False)
class ElementRealisation:
    """A fractional element, its integer-order approximation and the passive networks for it.

    Attributes
    ----------
    element : Element
        The fractional capacitor or inductor.
    approximation : OustaloupApprox
        Of ``s**order`` (capacitor) or ``s**-order`` (inductor).
    num, den : ndarray
        The approximated admittance of the element [S], highest power first.
    realisations : Synthesis
        Every verified network for that admittance.
    chosen : Realisation
        The one substituted into the topology.
    """

    element: Element
    approximation: OustaloupApprox
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    realisations: Synthesis
    chosen: Realisation

    def admittance(self) -> FOTF:
        """The approximated admittance [S] as an FOTF."""
        return from_rational(self.num, self.den)


@dataclass(frozen=True, eq=False)
class IntegerOrderNetwork:
    """A fractional network turned into an integer-order passive network.

    Attributes
    ----------
    fractional : Network
        The original network.
    elements : tuple of ElementRealisation
        One per fractional element, in the order of the tree.
    network : Network
        The topology with every fractional element replaced by its chosen sub-network; the
        sub-network's elements are named ``<element>.<R1|C1|...>``.
    max_rel_error : float
        Largest relative difference between ``network``'s admittance and the approximated
        admittance (fractional elements replaced by their approximations) over :data:`VERIFY_BAND`.
    """

    fractional: Network
    elements: tuple[ElementRealisation, ...]
    network: Network
    max_rel_error: float

    def approximated_admittance(self, w: ArrayLike) -> NDArray[np.complex128]:
        """Admittance [S] of the topology with each fractional element's approximated admittance, at ``w`` [rad/s]."""
        w_arr = np.atleast_1d(np.asarray(w, dtype=float))
        return _approximated(self.fractional, {er.element.name: er for er in self.elements}, w_arr)

    def approximated(self) -> FOTF:
        """The same as an FOTF (rational), for transfer-function work."""
        table = {er.element.name: er for er in self.elements}

        def leaf(e: Element) -> FOTF:
            if e.name in table:
                return table[e.name].admittance()
            return e.admittance()

        return _fotf_admittance(self.fractional, leaf)


def _fotf_admittance(net: Network, leaf: Callable[[Element], FOTF]) -> FOTF:
    if isinstance(net, Element):
        return leaf(net)
    if isinstance(net, Series):
        z = _fotf_admittance(net.parts[0], leaf).inv()
        for p in net.parts[1:]:
            z = z + _fotf_admittance(p, leaf).inv()
        return z.inv()
    if isinstance(net, Parallel):
        y = _fotf_admittance(net.parts[0], leaf)
        for p in net.parts[1:]:
            y = y + _fotf_admittance(p, leaf)
        return y
    raise ParameterError("network node", type(net).__name__, "an element or a series/parallel connection")


def approximate_element(
    element: Element,
    *,
    method: str = "oustaloup",
    wb: float = 1e-3,
    wh: float = 1e3,
    cells: int = 2,
    b: float = 10.0,
    d: float = 9.0,
    prefer: str | None = None,
) -> ElementRealisation:
    """Approximate one fractional element and synthesise its admittance.

    Parameters
    ----------
    element : FracCapacitor or FracInductor
        Admittance ``C s^a`` or ``1 / (L s^b)``.
    method, wb, wh, cells, b, d
        See :func:`fosusp_core.oustaloup.approximate`; the defaults are the paper's Eq. 7/8
        (Oustaloup, 2 cells, [1e-3, 1e3] rad/s).
    prefer : str, optional
        Name (or name prefix) of the realisation to choose, e.g. ``"Cauer I"``; default the first
        of :func:`synthesize` (fewest elements, Foster first).

    Returns
    -------
    ElementRealisation

    Raises
    ------
    ParameterError
        If ``element`` is not fractional, or ``prefer`` matches no realisation.
    NotPositiveRealError
        If the approximation is not PR (orders above 1 are not passive).

    Examples
    --------
    >>> er = approximate_element(FracCapacitor(0.08, 0.82, "Ca"))
    >>> np.round(er.num, 2).tolist()
    [23.07, 43.01, 0.08]
    """
    if isinstance(element, FracCapacitor):
        ap = approximate(element.order, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d)
        scale = element.C
    elif isinstance(element, FracInductor):
        ap = approximate(-element.order, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d)
        scale = 1.0 / element.L
    else:
        raise ParameterError("element to approximate", element.name, "a fractional capacitor or inductor")
    num, den = ap.tf(whole=True)
    num = scale * num / den[0]
    den = den / den[0]
    try:
        rs = synthesize(num, den, kind="admittance")
    except NotPositiveRealError as err:
        msg = f"the approximation of {element.value_str()} is not passive: {err}"
        raise NotPositiveRealError(msg) from err
    return ElementRealisation(element, ap, num, den, rs, rs.pick(prefer))


def _prefixed(network: Network, prefix: str) -> Network:
    from dataclasses import replace

    def leaf(e: Element) -> Network:
        renamed: Element = replace(e, name=f"{prefix}.{e.name}")  # type: ignore[type-var]
        return renamed

    return replace_elements(network, leaf)


def integer_order_network(
    network: Network,
    *,
    method: str = "oustaloup",
    wb: float = 1e-3,
    wh: float = 1e3,
    cells: int = 2,
    b: float = 10.0,
    d: float = 9.0,
    prefer: str | None = None,
) -> IntegerOrderNetwork:
    """Replace every fractional element by the passive network of its approximation.

    Each fractional element is approximated (:func:`approximate_element`), its admittance
    synthesised, and the chosen sub-network substituted into the topology. The result is
    checked against the approximated network.

    Parameters
    ----------
    network : Network
        E.g. :func:`fosusp_core.networks.paper_network`.
    method, wb, wh, cells, b, d, prefer
        See :func:`approximate_element`.

    Returns
    -------
    IntegerOrderNetwork

    Raises
    ------
    ParameterError
        If ``network`` has no fractional element.
    RealisationError
        If the substituted network differs from the approximated one by more than
        :data:`VERIFY_RTOL`.

    Examples
    --------
    >>> from fosusp_core.networks import paper_network
    >>> io = integer_order_network(paper_network())
    >>> io.max_rel_error < 1e-6, sum(1 for _ in io.network.elements())
    (True, 13)
    """
    if not is_fractional(network):
        raise ParameterError("network", str(network), "a network with at least one fractional element")
    ers = tuple(
        approximate_element(e, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d, prefer=prefer)
        for e in network.elements()
        if isinstance(e, (FracCapacitor, FracInductor))
    )
    subs = {er.element.name: _prefixed(er.chosen.network, er.element.name) for er in ers}
    names = [e.name for e in network.elements()]
    if len(set(names)) != len(names):
        raise ParameterError("element names", names, "distinct names (they key the substitution)")
    io_net = replace_elements(network, subs)
    w = _check_grid(VERIFY_BAND, 241)
    approx_y = _approximated(network, {er.element.name: er for er in ers}, w)
    got = admittance_at(io_net, 1j * w)
    err = float(np.max(np.abs(got - approx_y) / np.abs(approx_y)))
    if not err <= VERIFY_RTOL:
        msg = f"integer-order network {io_net} differs from the approximated network by {err:.3g} (relative)"
        raise RealisationError(msg)
    return IntegerOrderNetwork(network, ers, io_net, err)


def _approximated(
    network: Network, table: dict[str, ElementRealisation], w: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """Admittance of ``network`` with each fractional element replaced by its approximated admittance."""
    s = 1j * w

    def imp(net: Network) -> NDArray[np.complex128]:
        if isinstance(net, Element):
            if net.name in table:
                er = table[net.name]
                out: NDArray[np.complex128] = 1.0 / _value(er.num, er.den, s)
                return out
            return 1.0 / admittance_at(net, s)
        if isinstance(net, Series):
            total: NDArray[np.complex128] = np.sum([imp(p) for p in net.parts], axis=0)
            return total
        if isinstance(net, Parallel):
            par: NDArray[np.complex128] = 1.0 / np.sum([1.0 / imp(p) for p in net.parts], axis=0)
            return par
        raise ParameterError("network node", type(net).__name__, "an element or a series/parallel connection")

    y: NDArray[np.complex128] = 1.0 / imp(network)
    return y
