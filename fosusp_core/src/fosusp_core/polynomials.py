"""Real polynomials as coefficient arrays, highest power first, and the rational functions they form.

The arithmetic of passive network synthesis (:mod:`fosusp_core.positive_real`,
:mod:`fosusp_core.synthesis_procedures`): coefficient arrays are trimmed of exact leading zeros
(:func:`poly`), the zero polynomial is ``[0.]`` with degree -1, and a coefficient the caller has
cancelled exactly is dropped rather than left as round-off (:func:`drop_leading`,
:func:`drop_constant`). Roots are Newton-polished (:func:`roots`), so poles and zeros that
coincide to :data:`CANCEL_RTOL` cancel (:func:`cancel`).

Examples
--------
>>> deg(poly([0.0, 1.0, 2.0])), poly_str([1.0, -0.5, 2.0])
(1, '1 s^2 - 0.5 s + 2')
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CANCEL_RTOL",
    "poly",
    "is_zero",
    "deg",
    "pad",
    "reverse",
    "drop_leading",
    "drop_constant",
    "sub",
    "mul",
    "divide_exact",
    "roots",
    "coefficients",
    "cancel",
    "value",
    "poly_str",
]

CANCEL_RTOL = 1e-9  # pole and zero this close (relative) cancel (roots are Newton-polished)


def poly(c: ArrayLike) -> NDArray[np.float64]:
    """Coefficients, highest power first, exact leading zeros stripped; the zero polynomial is ``[0.]``."""
    p = np.atleast_1d(np.asarray(c, dtype=float))
    nz = np.flatnonzero(p != 0.0)
    return p[nz[0] :].copy() if nz.size else np.zeros(1)


def is_zero(p: NDArray[np.float64]) -> bool:
    """Whether ``p`` is the zero polynomial."""
    return bool(np.all(p == 0.0))


def deg(p: NDArray[np.float64]) -> int:
    """Degree of ``p`` (a trimmed :func:`poly`); -1 for the zero polynomial."""
    return -1 if is_zero(p) else int(p.size - 1)


def pad(p: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """``p`` with leading zeros up to ``n`` coefficients."""
    return np.concatenate([np.zeros(n - p.size), p]) if p.size < n else p


def reverse(num: NDArray[np.float64], den: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Coefficients of ``F(1/s)`` from those of ``F(s)``."""
    n = max(num.size, den.size)
    return poly(pad(num, n)[::-1]), poly(pad(den, n)[::-1])


def drop_leading(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """``p`` without its first coefficient, which the caller has cancelled exactly."""
    return poly(p[1:]) if p.size > 1 else np.zeros(1)


def drop_constant(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """``p / s`` for a ``p`` whose constant term the caller has cancelled exactly."""
    return poly(p[:-1]) if p.size > 1 else np.zeros(1)


def sub(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a - b`` (untrimmed: a cancelled leading coefficient stays as an exact zero)."""
    n = max(a.size, b.size)
    out: NDArray[np.float64] = pad(a, n) - pad(b, n)
    return out


def mul(a: NDArray[np.float64] | list[float], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a b``."""
    out: NDArray[np.float64] = np.convolve(np.asarray(a, dtype=np.float64), b)
    return out


def divide_exact(p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``p / q`` for a ``q`` known to divide ``p``; the (round-off) remainder is dropped."""
    quot, _ = np.polydiv(p, q)
    return poly(quot)


def roots(p: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Roots of ``p``, each polished by Newton steps.

    The companion-matrix roots of a polynomial with widely spread roots are accurate only in
    absolute terms (the small ones lose relative accuracy); a few Newton steps restore it.
    """
    if p.size < 2:
        return np.zeros(0, dtype=complex)
    found = np.roots(p).astype(complex)
    dp = np.polyder(p)
    best = found
    best_val = np.abs(np.polyval(p, found))
    x = found
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(3):
            x = x - np.polyval(p, x) / np.polyval(dp, x)
            val = np.abs(np.polyval(p, x))
            better = val < best_val
            best = np.where(better, x, best)
            best_val = np.where(better, val, best_val)
    out: NDArray[np.complex128] = best
    return out


def coefficients(num: ArrayLike, den: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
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
        out.append(poly(arr))
    if is_zero(out[1]):
        raise ParameterError("denominator coefficients", np.asarray(den, dtype=float).tolist(), "not all zero")
    return out[0], out[1]


def cancel(num: NDArray[np.float64], den: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Remove common roots of numerator and denominator (the function is unchanged)."""
    if num.size < 2 or den.size < 2:
        return num, den
    rn = list(roots(num))
    rd = list(roots(den))
    keep_n: list[complex] = []
    found = False
    for z in rn:
        match = None
        for j, p in enumerate(rd):
            scale = max(abs(z), abs(p))
            if abs(z - p) <= CANCEL_RTOL * scale or scale == 0.0:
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
    return poly(n), poly(d)


def value(num: NDArray[np.float64], den: NDArray[np.float64], s: ArrayLike) -> NDArray[np.complex128]:
    """``num(s) / den(s)`` at complex ``s`` (a pole gives inf or nan, without a warning)."""
    s_arr = np.asarray(s, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        out: NDArray[np.complex128] = np.asarray(np.polyval(num, s_arr) / np.polyval(den, s_arr), dtype=complex)
    return out


def poly_str(c: ArrayLike) -> str:
    """``c`` written as a polynomial in ``s`` for messages, e.g. ``1 s^2 + 0.5 s + 2``."""
    p = np.atleast_1d(np.asarray(c, dtype=float))
    terms = []
    for i, v in enumerate(p):
        power = p.size - 1 - i
        if v == 0 and p.size > 1:
            continue
        tail = "" if power == 0 else (" s" if power == 1 else f" s^{power}")
        terms.append(f"{v:.6g}{tail}")
    return " + ".join(terms).replace("+ -", "- ") if terms else "0"
