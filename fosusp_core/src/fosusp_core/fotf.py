"""Fractional-order transfer functions.

A fractional-order transfer function (FOTF) is a ratio of two *fractional polynomials*,
each a finite sum ``sum_i c_i s**q_i`` with real coefficients ``c_i`` and real orders
``q_i``. Evaluation at ``s = j w`` is exact (principal branch, ``(j w)**q = w**q e^{j q pi/2}``
for ``w > 0``). Integer-order rational functions are the special case of non-negative
integer orders and convert to numpy polynomial coefficients.

Examples
--------
>>> from fosusp_core.fotf import fotf, s_pow
>>> half = s_pow(0.5)                     # s^0.5
>>> g = 1 / (1 + half)                    # 1 / (1 + s^0.5)
>>> round(float(abs(g.freqresp([1.0])[0])), 6)
0.541196
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["FOTF", "fotf", "s_pow", "constant", "from_rational", "bode", "Scalar"]

Scalar = int | float
_ORDER_DECIMALS = 12  # orders closer than 1e-12 are the same power of s


def _merge(coefs: Iterable[float], orders: Iterable[float]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Collect like powers, drop zero terms, sort by descending order."""
    acc: dict[float, float] = {}
    for c, q in zip(coefs, orders):
        key = round(float(q), _ORDER_DECIMALS) + 0.0
        acc[key] = acc.get(key, 0.0) + float(c)
    items = sorted(((q, c) for q, c in acc.items() if c != 0.0), reverse=True)
    if not items:
        return np.zeros(0), np.zeros(0)
    q_arr, c_arr = zip(*items)
    return np.asarray(c_arr, dtype=float), np.asarray(q_arr, dtype=float)


def _polymul(
    c1: NDArray[np.float64], q1: NDArray[np.float64], c2: NDArray[np.float64], q2: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return _merge(np.outer(c1, c2).ravel(), np.add.outer(q1, q2).ravel())


def _polyadd(
    c1: NDArray[np.float64], q1: NDArray[np.float64], c2: NDArray[np.float64], q2: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return _merge(np.concatenate([c1, c2]), np.concatenate([q1, q2]))


def _eval_jw(c: NDArray[np.float64], q: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.complex128]:
    # (j w)^q = |w|^q e^{+-j q pi / 2} (the sign of w): real powers are cheaper and exact on the
    # branch we want, and the sum splits into two real matrix-vector products (its real part and
    # its imaginary part, the latter's sign flipped for w < 0), far cheaper than a complex one.
    with np.errstate(divide="ignore", invalid="ignore"):
        mag = np.where(q[None, :] == 0.0, 1.0, np.abs(w)[:, None] ** q[None, :])
    half = np.pi / 2 * q
    im = mag @ (c * np.sin(half))
    out: NDArray[np.complex128] = mag @ (c * np.cos(half)) + 1j * np.where(w < 0, -im, im)
    return out


@dataclass(frozen=True, eq=False)
class FOTF:
    """Fractional-order transfer function ``sum(num * s**num_orders) / sum(den * s**den_orders)``.

    Parameters
    ----------
    num, num_orders : ndarray
        Numerator coefficients and their (real) orders of s.
    den, den_orders : ndarray
        Denominator coefficients and orders. Must not be all zero.

    Notes
    -----
    Use :func:`fotf`, :func:`s_pow`, :func:`constant` or :func:`from_rational` to build one;
    the constructor stores what it is given after collecting like powers.
    """

    num: NDArray[np.float64]
    num_orders: NDArray[np.float64]
    den: NDArray[np.float64]
    den_orders: NDArray[np.float64]

    def __post_init__(self) -> None:
        n, nq = _merge(self.num, self.num_orders)
        d, dq = _merge(self.den, self.den_orders)
        if d.size == 0:
            raise ParameterError("FOTF denominator", list(self.den), "not all zero")
        object.__setattr__(self, "num", n)
        object.__setattr__(self, "num_orders", nq)
        object.__setattr__(self, "den", d)
        object.__setattr__(self, "den_orders", dq)

    # ------------------------------------------------------------------ evaluation
    def __call__(self, s: ArrayLike) -> NDArray[np.complex128]:
        """Evaluate at arbitrary complex ``s`` (principal branch of ``s**q``)."""
        s_arr = np.atleast_1d(np.asarray(s, dtype=complex))
        with np.errstate(divide="ignore", invalid="ignore"):
            pn: NDArray[np.complex128] = (
                (s_arr[:, None] ** self.num_orders[None, :]) @ self.num.astype(complex)
                if self.num.size
                else np.zeros(s_arr.shape, complex)
            )
            pd = (s_arr[:, None] ** self.den_orders[None, :]) @ self.den
        out: NDArray[np.complex128] = pn / pd
        return out

    def freqresp(self, w: ArrayLike) -> NDArray[np.complex128]:
        """Exact frequency response at angular frequencies ``w`` [rad/s]."""
        w_arr = np.atleast_1d(np.asarray(w, dtype=float))
        if self.num.size == 0:
            return np.zeros(w_arr.shape, dtype=complex)
        out: NDArray[np.complex128] = _eval_jw(self.num, self.num_orders, w_arr) / _eval_jw(
            self.den, self.den_orders, w_arr
        )
        return out

    def bode(self, w: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Magnitude [dB] and unwrapped phase [deg] at ``w`` [rad/s]."""
        return bode(self, w)

    # ------------------------------------------------------------------ arithmetic
    def __neg__(self) -> FOTF:
        return FOTF(-self.num, self.num_orders, self.den, self.den_orders)

    def __add__(self, other: FOTF | Scalar) -> FOTF:
        o = _as_fotf(other)
        if _same_poly(self.den, self.den_orders, o.den, o.den_orders):
            n, nq = _polyadd(self.num, self.num_orders, o.num, o.num_orders)
            return FOTF(n, nq, self.den, self.den_orders)
        a, aq = _polymul(self.num, self.num_orders, o.den, o.den_orders)
        b, bq = _polymul(o.num, o.num_orders, self.den, self.den_orders)
        n, nq = _polyadd(a, aq, b, bq)
        d, dq = _polymul(self.den, self.den_orders, o.den, o.den_orders)
        return FOTF(n, nq, d, dq)

    __radd__ = __add__

    def __sub__(self, other: FOTF | Scalar) -> FOTF:
        return self + (-_as_fotf(other))

    def __rsub__(self, other: FOTF | Scalar) -> FOTF:
        return _as_fotf(other) + (-self)

    def __mul__(self, other: FOTF | Scalar) -> FOTF:
        o = _as_fotf(other)
        n, nq = _polymul(self.num, self.num_orders, o.num, o.num_orders)
        d, dq = _polymul(self.den, self.den_orders, o.den, o.den_orders)
        return FOTF(n, nq, d, dq)

    __rmul__ = __mul__

    def inv(self) -> FOTF:
        """Reciprocal ``1 / G``."""
        if self.num.size == 0:
            raise ZeroDivisionError("cannot invert a zero transfer function")
        return FOTF(self.den, self.den_orders, self.num, self.num_orders)

    def __truediv__(self, other: FOTF | Scalar) -> FOTF:
        return self * _as_fotf(other).inv()

    def __rtruediv__(self, other: FOTF | Scalar) -> FOTF:
        return _as_fotf(other) * self.inv()

    def series(self, other: FOTF | Scalar) -> FOTF:
        """Series connection (product) ``self * other``."""
        return self * other

    def parallel(self, other: FOTF | Scalar) -> FOTF:
        """Parallel connection (sum) ``self + other``."""
        return self + other

    def feedback(self, other: FOTF | Scalar = 1.0, sign: int = -1) -> FOTF:
        """Closed loop ``G / (1 - sign * G * H)`` (negative feedback by default)."""
        h = _as_fotf(other)
        # Written on the polynomials directly so no common factor is introduced.
        gn, gnq, gd, gdq = self.num, self.num_orders, self.den, self.den_orders
        hn, hnq, hd, hdq = h.num, h.num_orders, h.den, h.den_orders
        n, nq = _polymul(gn, gnq, hd, hdq)
        a, aq = _polymul(gd, gdq, hd, hdq)
        b, bq = _polymul(gn, gnq, hn, hnq)
        d, dq = _polyadd(a, aq, -float(sign) * b, bq)
        return FOTF(n, nq, d, dq)

    def substitute(self, approx: Callable[[float], FOTF]) -> FOTF:
        """Replace every non-integer power ``s**q`` by ``approx(q)`` (an integer-order FOTF)."""

        def poly(c: NDArray[np.float64], q: NDArray[np.float64]) -> FOTF:
            total: FOTF = constant(0.0)
            for ci, qi in zip(c, q):
                term = s_pow(qi, ci) if _is_int(qi) else ci * approx(float(qi))
                total = total + term
            return total

        return poly(self.num, self.num_orders) / poly(self.den, self.den_orders)

    def scaled(self, w0: float) -> FOTF:
        """The same function of the normalised variable ``x = s / w0``: ``G(w0 x)``."""
        return FOTF(self.num * w0**self.num_orders, self.num_orders, self.den * w0**self.den_orders, self.den_orders)

    # ------------------------------------------------------------------ inspection
    @property
    def is_rational(self) -> bool:
        """True when every order is a non-negative integer."""
        orders = np.concatenate([self.num_orders, self.den_orders])
        return bool(np.all([_is_int(q) and q >= 0 for q in orders]))

    def to_rational(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Numerator and denominator polynomial coefficients, highest power first.

        Raises
        ------
        ParameterError
            If any order is not a non-negative integer (call :meth:`substitute` first).
        """
        if not self.is_rational:
            bad = [float(q) for q in np.concatenate([self.num_orders, self.den_orders]) if not (_is_int(q) and q >= 0)]
            raise ParameterError("FOTF orders", bad, "non-negative integers for a rational function")
        return _dense(self.num, self.num_orders), _dense(self.den, self.den_orders)

    def terms(self) -> tuple[dict[float, float], dict[float, float]]:
        """Numerator and denominator as ``{order: coefficient}`` mappings."""
        return (
            dict(zip(map(float, self.num_orders), map(float, self.num))),
            dict(zip(map(float, self.den_orders), map(float, self.den))),
        )

    def normalised(self) -> FOTF:
        """Scale numerator and denominator so the highest-order denominator coefficient is 1."""
        lead = float(self.den[0])
        return FOTF(self.num / lead, self.num_orders, self.den / lead, self.den_orders)

    def __str__(self) -> str:
        return f"({_poly_str(self.num, self.num_orders)}) / ({_poly_str(self.den, self.den_orders)})"

    def __repr__(self) -> str:
        return f"FOTF({self})"


def _is_int(q: float) -> bool:
    return abs(q - round(q)) < 10.0**-_ORDER_DECIMALS


def _same_poly(
    c1: NDArray[np.float64], q1: NDArray[np.float64], c2: NDArray[np.float64], q2: NDArray[np.float64]
) -> bool:
    return c1.shape == c2.shape and bool(np.array_equal(q1, q2)) and bool(np.array_equal(c1, c2))


def _dense(c: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    if c.size == 0:
        return np.zeros(1)
    deg = int(round(float(q.max())))
    out = np.zeros(deg + 1)
    for ci, qi in zip(c, q):
        out[deg - int(round(float(qi)))] += ci
    return out


def _poly_str(c: NDArray[np.float64], q: NDArray[np.float64]) -> str:
    if c.size == 0:
        return "0"
    parts = []
    for ci, qi in zip(c, q):
        if qi == 0:
            parts.append(f"{ci:.6g}")
        elif qi == 1:
            parts.append(f"{ci:.6g} s")
        else:
            parts.append(f"{ci:.6g} s^{qi:.6g}")
    return " + ".join(parts).replace("+ -", "- ")


def _as_fotf(x: FOTF | Scalar) -> FOTF:
    if isinstance(x, FOTF):
        return x
    return constant(float(x))


def fotf(num: Sequence[float], num_orders: Sequence[float], den: Sequence[float], den_orders: Sequence[float]) -> FOTF:
    """Build ``sum(num_i s^num_orders_i) / sum(den_i s^den_orders_i)``.

    Raises
    ------
    ParameterError
        If a coefficient list and its order list differ in length, or the denominator is zero.

    Examples
    --------
    >>> g = fotf([1.0], [0.0], [1.0, 1.0], [0.5, 0.0])    # 1 / (s^0.5 + 1)
    """
    if len(num) != len(num_orders):
        raise ParameterError("numerator orders", len(num_orders), f"one per coefficient ({len(num)})")
    if len(den) != len(den_orders):
        raise ParameterError("denominator orders", len(den_orders), f"one per coefficient ({len(den)})")
    return FOTF(
        np.asarray(num, float), np.asarray(num_orders, float), np.asarray(den, float), np.asarray(den_orders, float)
    )


def s_pow(q: float, c: float = 1.0) -> FOTF:
    """The single term ``c * s**q`` (negative ``q`` is kept as ``c / s**-q``)."""
    if q >= 0:
        return fotf([c], [q], [1.0], [0.0])
    return fotf([c], [0.0], [1.0], [-q])


def constant(c: float) -> FOTF:
    """The constant transfer function ``c``."""
    return fotf([c], [0.0], [1.0], [0.0])


def from_rational(num: ArrayLike, den: ArrayLike) -> FOTF:
    """From polynomial coefficients, highest power first (numpy/scipy convention)."""
    n = np.atleast_1d(np.asarray(num, dtype=float))
    d = np.atleast_1d(np.asarray(den, dtype=float))
    return FOTF(n, np.arange(n.size - 1, -1, -1, dtype=float), d, np.arange(d.size - 1, -1, -1, dtype=float))


def bode(
    g: FOTF | Callable[[NDArray[np.float64]], NDArray[np.complex128]], w: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bode data of ``g`` at angular frequencies ``w`` [rad/s].

    Returns
    -------
    mag_db : ndarray
        ``20 log10 |g(jw)|`` [dB].
    phase_deg : ndarray
        Unwrapped phase [deg].
    """
    w_arr = np.atleast_1d(np.asarray(w, dtype=float))
    h = g.freqresp(w_arr) if isinstance(g, FOTF) else g(w_arr)
    mag = 20.0 * np.log10(np.abs(h))
    phase = np.degrees(np.unwrap(np.angle(h)))
    return mag, phase
