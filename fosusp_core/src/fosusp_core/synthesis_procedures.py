"""The synthesis procedures: Foster, Cauer, the five-element networks and Bott-Duffin.

Each procedure takes an impedance ``Z = num/den`` (coefficients highest power first) and builds
a :data:`Node`, a network or an open or short circuit; an element whose value comes out zero or
infinite (a boundary case such as ``lambda_Z = 0``) is shorted or opened, which gives the
reduced-element variants. A procedure whose conditions fail for the target raises
:class:`NotRealisable` with the reason. Which procedures apply to a target, their quartet mates
(dual, frequency inverse) and the check of every network against its target are
:mod:`fosusp_core.synthesis`'s.

Examples
--------
>>> import numpy as np
>>> foster1_rc(np.array([1.0, 2.0]), np.array([1.0, 1.0])).describe()   # Z = (s + 2) / (s + 1)
'R + (R∥C)  [R=1 ohm, R=1 ohm, C=1 F]'
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.networks import Capacitor, Inductor, Network, Parallel, Resistor, Series, dual
from fosusp_core.polynomials import (
    CANCEL_RTOL,
    cancel,
    deg,
    divide_exact,
    drop_constant,
    drop_leading,
    is_zero,
    mul,
    poly,
    roots,
    sub,
    value,
)
from fosusp_core.positive_real import axis_roots, min_real_part

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "Sentinel",
    "Node",
    "NotRealisable",
    "StepCounter",
    "dual_node",
    "interlaced_type",
    "foster1_rc",
    "foster2_rc",
    "cauer1_rc",
    "cauer2_rc",
    "js_a",
    "js_b",
    "paper_topology",
    "realise_general",
]

_REAL_RTOL = 1e-8  # a root with |Im| this small (relative) is real, for the RC/RL test
_SNAP_RTOL = 1e-10  # a computed quantity this small against its scale is zero


class Sentinel:
    """An open or short circuit: what a network reduces to when an element value is 0 or infinite."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __repr__(self) -> str:
        return self.name


_OPEN = Sentinel("OPEN")
_SHORT = Sentinel("SHORT")
Node = Network | Sentinel


def _res(r: float) -> Node:
    if r == 0.0:
        return _SHORT
    if math.isinf(r):
        return _OPEN
    return Resistor(r)


def _cap(c: float) -> Node:
    if c == 0.0:
        return _OPEN
    if math.isinf(c):
        return _SHORT
    return Capacitor(c)


def _ind(inductance: float) -> Node:
    if inductance == 0.0:
        return _SHORT
    if math.isinf(inductance):
        return _OPEN
    return Inductor(inductance)


def _ser(*parts: Node) -> Node:
    if any(p is _OPEN for p in parts):
        return _OPEN
    nets = [p for p in parts if isinstance(p, Network)]
    if not nets:
        return _SHORT
    return nets[0] if len(nets) == 1 else Series(tuple(nets))


def _par(*parts: Node) -> Node:
    if any(p is _SHORT for p in parts):
        return _SHORT
    nets = [p for p in parts if isinstance(p, Network)]
    if not nets:
        return _OPEN
    return nets[0] if len(nets) == 1 else Parallel(tuple(nets))


def dual_node(n: Node) -> Node:
    """The dual network (open and short swap)."""
    if n is _OPEN:
        return _SHORT
    if n is _SHORT:
        return _OPEN
    assert isinstance(n, Network)
    return dual(n)


class NotRealisable(Exception):
    """A procedure's conditions fail for this target (the message says which)."""


def _nonneg(name: str, value: float, scale: float) -> float:
    """``value`` snapped to 0 when negligible against ``scale``; NotRealisable if negative."""
    if abs(value) <= _SNAP_RTOL * abs(scale):
        return 0.0
    if value < 0:
        raise NotRealisable(f"{name} = {value:.6g} < 0")
    return value


# ---------------------------------------------------------------------------- RC / RL (Foster, Cauer)
def interlaced_type(num: NDArray[np.float64], den: NDArray[np.float64]) -> str | None:
    """``"rc"`` or ``"rl"`` if ``num/den`` is an RC or RL impedance (real, interlaced, <= 0), else None."""
    dn, dd = deg(num), deg(den)
    if dn < 0 or num[0] / den[0] <= 0 or abs(dn - dd) > 1:
        return None
    if dn == 0 and dd == 0:
        return "rc"
    crit: list[tuple[float, str]] = []
    for label, p in (("zero", num), ("pole", den)):
        if p.size < 2:
            continue
        for r in roots(p):
            if abs(r.imag) > _REAL_RTOL * max(abs(r), 1e-300) or r.real > _REAL_RTOL * abs(r):
                return None
            crit.append((abs(float(r.real)), label))
    crit.sort()
    for (a, la), (b, lb) in itertools.pairwise(crit):
        if la == lb or b - a <= CANCEL_RTOL * b:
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
        return np.concatenate([[0.0], _real_roots(drop_constant(p))])
    return np.minimum(np.real(roots(p)), 0.0)


def foster1_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> Node:
    """``R_inf + C0 + sum (R_i ∥ C_i)``: partial fractions of the RC impedance."""
    parts: list[Node] = []
    if deg(num) == deg(den):
        parts.append(_res(num[0] / den[0]))
    dder = np.polyder(den)
    for p in _real_roots(den):
        residue = float(np.polyval(num, p) / np.polyval(dder, p))
        if not residue > 0:
            raise NotRealisable(f"residue {residue:.6g} at s = {p:.6g} is not > 0")
        if p == 0.0:
            parts.append(_cap(1.0 / residue))
        else:
            parts.append(_par(_res(residue / -p), _cap(1.0 / residue)))
    return _ser(*parts)


def foster2_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> Node:
    """``C_inf ∥ R0 ∥ (R_i + C_i) ...``: partial fractions of ``Y(s)/s`` of the RC impedance's admittance."""
    y_num, y_den = den, num  # Y = den/num, an RC admittance
    parts: list[Node] = []
    if deg(y_num) == deg(y_den) + 1:
        parts.append(_cap(y_num[0] / y_den[0]))
    zeros = _real_roots(y_den)
    if not np.any(zeros == 0.0):
        parts.append(_res(float(y_den[-1] / y_num[-1])) if y_num[-1] != 0 else _OPEN)
    yder = np.polyder(y_den)
    for z in zeros:
        if z == 0.0:
            raise NotRealisable("an RC admittance has no pole at s = 0")
        k = float(np.polyval(y_num, z) / (z * np.polyval(yder, z)))
        if not k > 0:
            raise NotRealisable(f"residue {k:.6g} of Y/s at s = {z:.6g} is not > 0")
        parts.append(_ser(_res(1.0 / k), _cap(k / -z)))
    return _par(*parts)


def _ladder(steps: Sequence[tuple[str, Node]]) -> Node:
    """``s1 + (p1 ∥ (s2 + (p2 ∥ ...)))`` from ("series" | "shunt", element) steps in order."""
    acc: Node | None = None
    for role, elem in reversed(steps):
        if acc is None:
            acc = elem
        elif role == "series":
            acc = _ser(elem, acc)
        else:
            acc = _par(elem, acc)
    return _SHORT if acc is None else acc


def cauer1_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> Node:
    """Continued fraction at infinity: ``R1 + (C1 ∥ (R2 + (C2 ∥ ...)))``."""
    n, d = num.copy(), den.copy()
    steps: list[tuple[str, Node]] = []
    for _ in range(2 * (den.size + num.size)):
        if deg(n) == deg(d):
            r = n[0] / d[0]
            if not r > 0:
                raise NotRealisable(f"Cauer I resistor {r:.6g} is not > 0")
            steps.append(("series", _res(r)))
            n = drop_leading(sub(n, r * d))
        if is_zero(n):
            return _ladder(steps)
        if deg(d) != deg(n) + 1:
            raise NotRealisable("Cauer I expansion does not alternate")
        c = d[0] / n[0]
        if not c > 0:
            raise NotRealisable(f"Cauer I capacitor {c:.6g} is not > 0")
        steps.append(("shunt", _cap(c)))
        d = drop_leading(sub(d, c * mul([1.0, 0.0], n)))
        if is_zero(d):
            return _ladder(steps)
    raise NotRealisable("Cauer I expansion did not terminate")


def cauer2_rc(num: NDArray[np.float64], den: NDArray[np.float64]) -> Node:
    """Continued fraction at zero: ``R1 ∥ (C1 + (R2 ∥ (C2 + ...)))`` (a leading series C for a pole at 0)."""
    n, d = num.copy(), den.copy()
    steps: list[tuple[str, Node]] = []
    for _ in range(2 * (den.size + num.size)):
        if d[-1] == 0.0:  # pole of Z at 0: series capacitor
            d1 = drop_constant(d)
            k = n[-1] / d1[-1]
            if not k > 0:
                raise NotRealisable(f"Cauer II capacitor 1/{k:.6g} is not > 0")
            steps.append(("series", _cap(1.0 / k)))
            n, d = drop_constant(sub(n, k * d1)), d1
            if is_zero(n):
                return _ladder(steps)
        g = d[-1] / n[-1]  # Y(0): shunt resistor
        if g < 0:
            raise NotRealisable(f"Cauer II conductance {g:.6g} is not >= 0")
        steps.append(("shunt", _res(1.0 / g) if g > 0 else _OPEN))
        d = sub(d, g * n)
        d[-1] = 0.0
        d = poly(d)
        if is_zero(d):
            return _ladder(steps)
    raise NotRealisable("Cauer II expansion did not terminate")


# ---------------------------------------------------------------------------- five-element (one L, one C)
def _js_remainder(
    num: NDArray[np.float64], den: NDArray[np.float64]
) -> tuple[float, float, float, float, float, float, float]:
    """``Z = R1 + 1/(C s + (p s + q)/(alpha s + beta))``: returns R1, C, p, q, alpha, beta, Delta."""
    if num.size != 3 or den.size != 3:
        raise NotRealisable("not a biquadratic")
    a2, a1, a0 = num
    b2, b1, b0 = den
    r1 = a2 / b2
    alpha = a1 - r1 * b1
    beta = _nonneg("Z(0) - Z(inf) (W >= 1 needed)", a0 - r1 * b0, a0)
    if not alpha > _SNAP_RTOL * abs(a1):
        raise NotRealisable("Z - Z(inf) has no first-order numerator (lambda_Z < 0)")
    c = b2 / alpha
    p = _nonneg("lambda_Z (shunt conductance at infinity)", b1 - b2 * beta / alpha, b1)
    q = float(b0)
    delta = alpha * q - p * beta
    if not delta > _SNAP_RTOL * alpha * q:
        raise NotRealisable("the first-order remainder is RC, not RL (Kc < 0)")
    return float(r1), float(c), p, q, float(alpha), beta, float(delta)


def js_a(num: NDArray[np.float64], den: NDArray[np.float64]) -> Node:
    """``R1 + (C ∥ R2 ∥ (R3 + L))``."""
    r1, c, p, _, alpha, beta, delta = _js_remainder(num, den)
    g2 = p / alpha
    branch = _ser(_res(alpha * beta / delta), _ind(alpha * alpha / delta))
    return _ser(_res(r1), _par(_cap(c), _res(1.0 / g2) if g2 > 0 else _OPEN, branch))


def js_b(num: NDArray[np.float64], den: NDArray[np.float64]) -> Node:
    """``R1 + (C ∥ (R2 + (R3 ∥ L)))``."""
    r1, c, p, q, _, beta, delta = _js_remainder(num, den)
    r3 = _OPEN if p == 0.0 else _res(delta / (q * p))
    inner = _ser(_res(beta / q), _par(r3, _ind(delta / (q * q))))
    return _ser(_res(r1), _par(_cap(c), inner))


def paper_topology(num: NDArray[np.float64], den: NDArray[np.float64]) -> Node:
    """``(C ∥ R3) + (R1 ∥ (R2 + L))`` from partial fractions with residues of opposite sign."""
    if num.size != 3 or den.size != 3:
        raise NotRealisable("not a biquadratic")
    disc = den[1] ** 2 - 4 * den[0] * den[2]
    if not disc > 0:
        raise NotRealisable("poles of Z are not real and distinct (V <= 1)")
    poles = np.real(roots(den))
    if np.any(poles >= 0):
        raise NotRealisable("a pole of Z is not in the left half-plane")
    k = num[0] / den[0]
    dder = np.polyder(den)
    res = [float(np.polyval(num, p) / np.polyval(dder, p)) for p in poles]
    pos = [i for i in range(2) if res[i] > 0]
    if len(pos) != 1:
        raise NotRealisable("the residues of Z are not of opposite sign")
    i, j = pos[0], 1 - pos[0]
    ru, sig_u = res[i], -float(poles[i])
    rn, sig_n = -res[j], -float(poles[j])
    inductance = k * k / rn
    r2 = _nonneg("R2", sig_n * inductance - k, k)
    return _ser(_par(_cap(1.0 / ru), _res(ru / sig_u)), _par(_res(float(k)), _ser(_res(r2), _ind(float(inductance)))))


# ---------------------------------------------------------------------------- general (Bott-Duffin)
@dataclass
class StepCounter:
    """How many Bott-Duffin steps :func:`realise_general` took (0: the function was regular)."""

    bott_duffin_steps: int = 0


def realise_general(num: NDArray[np.float64], den: NDArray[np.float64], count: StepCounter, depth: int = 0) -> Node:
    """Realise the PR impedance ``num/den`` (Foster preamble, resistance removal, Bott-Duffin)."""
    if depth > 40:
        raise NotRealisable("the general procedure did not terminate")
    n, d = cancel(poly(num), poly(den))
    if is_zero(n):
        return _SHORT
    if deg(n) == 0 and deg(d) == 0:
        r = n[0] / d[0]
        if not r > 0:
            raise NotRealisable(f"resistance {r:.6g} is not > 0")
        return _res(float(r))
    parts: list[Node] = []
    # Poles of Z on the jω axis, infinity and 0 included: series L, C and L∥C tanks.
    if deg(n) == deg(d) + 1:
        inductance = n[0] / d[0]
        parts.append(_ind(float(inductance)))
        n = drop_leading(sub(n, inductance * mul([1.0, 0.0], d)))
    if d.size > 1 and d[-1] == 0.0:
        d1 = drop_constant(d)
        k0 = n[-1] / d1[-1]
        parts.append(_cap(float(1.0 / k0)))
        n, d = drop_constant(sub(n, k0 * d1)), d1
    if d.size > 2:
        _, axis = axis_roots(roots(d))
        for r in (x for x in axis if x != 0):
            w2 = r.imag**2
            quad = np.array([1.0, 0.0, w2])
            d2 = divide_exact(d, quad)
            two_k = float(np.real(np.polyval(n, r) / (r * np.polyval(d2, r))))
            parts.append(_par(_cap(1.0 / two_k), _ind(two_k / w2)))
            n, d = divide_exact(sub(n, two_k * mul([1.0, 0.0], d2)), quad), d2
    if parts:
        return _ser(*parts, realise_general(n, d, count, depth + 1))
    # Zeros of Z there are poles of Y: realise Y the same way and take the dual network.
    has_axis_zero = deg(d) == deg(n) + 1 or (n.size > 1 and n[-1] == 0.0)
    if not has_axis_zero and n.size > 2:
        has_axis_zero = any(x != 0 for x in axis_roots(roots(n))[1])
    if has_axis_zero:
        return dual_node(realise_general(d, n, count, depth + 1))
    m_z, w_z, mag_z = min_real_part(n, d)
    if m_z > 1e-12 * mag_z:
        rem = _remainder(n, d, m_z, w_z)
        rest = (
            realise_general(rem, d, count, depth + 1) if _at_end(w_z) else _minimum_function(rem, d, w_z, count, depth)
        )
        return _ser(_res(m_z), rest)
    m_y, w_y, mag_y = min_real_part(d, n)
    if m_y > 1e-12 * mag_y:
        rem = _remainder(d, n, m_y, w_y)
        rest = (
            realise_general(rem, n, count, depth + 1) if _at_end(w_y) else _minimum_function(rem, n, w_y, count, depth)
        )
        return _par(_res(1.0 / m_y), dual_node(rest))
    return _minimum_function(n, d, w_z, count, depth)


def _at_end(w: float) -> bool:
    return w == 0.0 or math.isinf(w)


def _minimum_function(
    n: NDArray[np.float64], d: NDArray[np.float64], w0: float, count: StepCounter, depth: int
) -> Node:
    """Realise ``Z = n/d`` with ``Re Z(j w0) = 0`` at a finite ``w0 > 0``."""
    if not (0 < w0 < math.inf):
        raise NotRealisable(f"minimum function with its zero of Re at w = {w0}")
    z0 = complex(value(n, d, 1j * w0))
    scale = max(abs(z0), float(np.max(np.abs(value(n, d, 1j * w0 * np.array([0.1, 1.0, 10.0]))))))
    if abs(z0.imag) <= 1e-13 * scale:
        # Z(j w0) = 0: a zero pair on the axis, i.e. a pole pair of Y: a series-LC shunt branch.
        quad = np.array([1.0, 0.0, w0 * w0])
        n2 = divide_exact(n, quad)
        s1 = np.array([1.0, 0.0])
        two_k = float(np.real(np.polyval(d, 1j * w0) / (np.polyval(n2, 1j * w0) * 1j * w0)))
        if not two_k > 0:
            raise NotRealisable("axis zero with a non-positive residue")
        rest = divide_exact(sub(d, two_k * mul(s1, n2)), quad)
        branch = _par(_cap(1.0 / two_k), _ind(two_k / (w0 * w0)))
        return dual_node(_ser(branch, realise_general(rest, n2, count, depth + 1)))
    return _bott_duffin_step(n, d, w0, count, depth)


def _remainder(n: NDArray[np.float64], d: NDArray[np.float64], m: float, w: float) -> NDArray[np.float64]:
    """Numerator of ``n/d - m``, with the zero it gets at ``w = 0`` or infinity made exact."""
    out = sub(n, m * d)
    if w == 0.0:
        out[-1] = 0.0
    elif math.isinf(w):
        out[0] = 0.0
    return poly(out)


def _bott_duffin_step(
    n: NDArray[np.float64], d: NDArray[np.float64], w0: float, count: StepCounter, depth: int
) -> Node:
    if not (0 < w0 < math.inf):
        raise NotRealisable(f"minimum function with its zero of Re at w = {w0}")
    z0 = complex(value(n, d, 1j * w0))
    x = z0.imag
    if x < 0:
        # Y(j w0) = j (-1/X) has a positive imaginary part: apply the step to Y and take the dual.
        return dual_node(_bott_duffin_step(d, n, w0, count, depth))
    if x == 0:
        raise NotRealisable("minimum function with Z(j w0) = 0 (a zero on the jω axis)")
    count.bott_duffin_steps += 1
    target = x / w0

    def g(k: float) -> float:
        return float(np.real(value(n, d, k))) / k - target

    k = _bracket_root(g, w0)
    zk = float(np.real(value(n, d, k)))
    # R(s) = (k Z(s) - s Z(k)) / (k Z(k) - s Z(s)) = P / Q, both vanishing at s = k.
    s = np.array([1.0, 0.0])
    p = sub(k * n, zk * mul(s, d))
    q = sub(k * zk * d, mul(s, n))
    root = np.array([1.0, -k])
    p, q = divide_exact(p, root), divide_exact(q, root)
    quad = np.array([1.0, 0.0, w0 * w0])
    if deg(p) < 2:
        raise NotRealisable("Bott-Duffin: Richards' function has no zero pair at ±j w0")
    p2 = divide_exact(p, quad)
    # Z1 = Z(k) R = Z(k) quad p2 / q: zeros at ±j w0, so its admittance has a series-LC branch.
    y1_num = q
    two_k1 = float(np.real(np.polyval(q, 1j * w0) / (zk * np.polyval(p2, 1j * w0) * 1j * w0)))
    y1_rest = divide_exact(sub(y1_num, two_k1 * mul(s, zk * p2)), quad)
    branch1 = _ser(_ind(1.0 / two_k1), _cap(two_k1 / (w0 * w0)))
    sub1 = _par(branch1, dual_node(realise_general(y1_rest, zk * p2, count, depth + 1)))
    # Z2 = Z(k) / R = Z(k) q / (quad p2): poles at ±j w0, a series L∥C tank.
    two_k2 = float(np.real(zk * np.polyval(q, 1j * w0) / (np.polyval(p2, 1j * w0) * 1j * w0)))
    z2_rest = divide_exact(sub(zk * q, two_k2 * mul(s, p2)), quad)
    tank = _par(_cap(1.0 / two_k2), _ind(two_k2 / (w0 * w0)))
    sub2 = _ser(tank, realise_general(z2_rest, p2, count, depth + 1))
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
        raise NotRealisable("Bott-Duffin: no k > 0 with Z(k)/k = X/w0")
    return float(brentq(g, lo, hi, xtol=1e-300, rtol=1e-15, maxiter=500))
