"""Short-memory Grunwald-Letnikov reference simulation of fractional-order quarter cars.

No Oustaloup approximation: the fractional elements are simulated exactly as fractional
derivatives, so this is the reference the integer-order approximations are checked against.

Fractional derivatives
----------------------
On a grid of step ``h`` a derivative of order ``q >= 0`` is a convolution with the past::

    D^q x(t_k) ~ h^-q sum_{j=0..L} w_j x_{k-j}

The weights are the power-series coefficients of ``delta(z)^q`` for a generating function
``delta`` (Lubich's convolution quadrature):

- ``scheme="gl"``: ``delta = 1 - z``, the classical Grunwald-Letnikov binomial weights
  ``w_j = w_{j-1} (1 - (q + 1) / j)``; first order in ``h`` (backward Euler for ``q = 1``).
- ``scheme="bdf2"`` (default): ``delta = (1 - z)(3 - z) / 2``, so ``w = (3/2)^q (b^(q) * c)``
  with ``b^(q)`` the binomial weights above and ``c_j = 3^-j b_j^(q)``; second order in ``h``
  (BDF2 for ``q = 1``).

Every operator of the model (the integer-order derivatives of the mechanics included) uses the
same ``delta``, so with full memory the discrete model is exactly the exact transfer function
evaluated at ``s = delta(z) / h``. Because ``delta`` maps the unit disc into the right
half-plane (both schemes are A-stable), that discrete model is stable whenever the continuous
one is, at any step.

Short memory
------------
Only the last ``L = memory / h`` samples are kept (Podlubny's short-memory principle). All the
fractional terms act on the strut's relative velocity and force, whose history is zero-mean, so
the truncation error is small for memories of a few seconds (default 10 s: well beyond the
slowest body mode of interest).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from fosusp_core.errors import ParameterError
from fosusp_core.quarter_car import QuarterCar

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.fotf import FOTF

__all__ = ["Scheme", "DEFAULT_MEMORY", "gl_weights", "gl_derivative", "GLRun", "quarter_car_gl", "symbol"]

Scheme = Literal["gl", "bdf2"]

DEFAULT_MEMORY = 10.0
"""Default short-memory length [s]."""

_GEOMETRIC_TERMS = 40  # 3^-40 < 1e-19: the (1 - z/3)^q factor needs no more terms


def _binomial(q: float, n: int) -> NDArray[np.float64]:
    """Coefficients of ``(1 - z)^q`` up to ``z^n``: ``w_j = w_{j-1} (1 - (q + 1) / j)``."""
    j = np.arange(1, n + 1, dtype=float)
    w = np.empty(n + 1)
    w[0] = 1.0
    w[1:] = np.cumprod(1.0 - (q + 1.0) / j) + 0.0  # + 0.0: a terminated integer series ends in 0, not -0
    return w


def gl_weights(order: float, n: int, *, scheme: Scheme = "bdf2") -> NDArray[np.float64]:
    """Weights ``w_0 .. w_n`` of the order-``order`` derivative (multiply by ``h^-order``).

    Parameters
    ----------
    order : float
        Derivative order ``q >= 0`` (integers included: ``q = 0`` gives ``[1, 0, ...]``).
    n : int
        Highest weight index (the memory length in samples).
    scheme : {"bdf2", "gl"}
        Generating function, see the module notes.

    Examples
    --------
    >>> gl_weights(1.0, 3, scheme="gl").tolist()
    [1.0, -1.0, 0.0, 0.0]
    >>> gl_weights(1.0, 3).tolist()
    [1.5, -2.0, 0.5, 0.0]
    """
    if not (np.isfinite(order) and order >= 0):
        raise ParameterError("derivative order", order, "a finite number >= 0")
    if int(n) != n or n < 0:
        raise ParameterError("weight count n", n, "an integer >= 0")
    b = _binomial(order, int(n))
    if scheme == "gl":
        return b
    if scheme != "bdf2":
        raise ParameterError("scheme", scheme, "'gl' or 'bdf2'")
    m = min(int(n), _GEOMETRIC_TERMS)
    c = b[: m + 1] * (1.0 / 3.0) ** np.arange(m + 1)
    out: NDArray[np.float64] = 1.5**order * np.convolve(b, c)[: int(n) + 1]
    return out


def symbol(z: ArrayLike, *, scheme: Scheme = "bdf2") -> NDArray[np.complex128]:
    """The generating function ``delta(z)`` (``s ~ delta(exp(-j w h)) / h``)."""
    zz = np.asarray(z, dtype=complex)
    if scheme == "gl":
        out: NDArray[np.complex128] = (1.0 - zz).astype(complex)
    elif scheme == "bdf2":
        out = ((1.0 - zz) * (3.0 - zz) / 2.0).astype(complex)
    else:
        raise ParameterError("scheme", scheme, "'gl' or 'bdf2'")
    return out


def _memory_samples(memory: float | None, h: float, n: int) -> int:
    if memory is None:
        return max(n, 1)
    if not (np.isfinite(memory) and memory > 0):
        raise ParameterError("memory", memory, "a finite length > 0 s (or None for the full history)")
    return max(1, min(n, int(round(memory / h))))


def gl_derivative(
    x: ArrayLike, order: float, dt: float, *, memory: float | None = None, scheme: Scheme = "gl"
) -> NDArray[np.float64]:
    """Fractional derivative of a sampled signal (zero before the first sample).

    Parameters
    ----------
    x : array_like
        Samples ``x_0 .. x_{N-1}`` at interval ``dt``.
    order : float
        Order ``q >= 0``.
    dt : float
        Sample interval [s].
    memory : float, optional
        Short-memory length [s]; ``None`` keeps the full history.
    scheme : {"gl", "bdf2"}
        ``"gl"`` (default here) is the textbook Grunwald-Letnikov formula.

    Returns
    -------
    ndarray
        ``D^q x`` at every sample, in [unit of x] / s^q.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ParameterError("dt (sample interval)", dt, "a finite number > 0 s")
    xs = np.asarray(x, dtype=float)
    n = xs.size
    w = gl_weights(order, _memory_samples(memory, dt, n), scheme=scheme)
    from scipy.signal import oaconvolve  # type: ignore[import-untyped]  # 1 s to import: only when used

    out: NDArray[np.float64] = oaconvolve(xs, w)[:n] * dt**-order
    return out


def _kernel(
    poly_c: NDArray[np.float64], poly_q: NDArray[np.float64], h: float, n: int, scheme: Scheme
) -> NDArray[np.float64]:
    """Weights of ``sum_i c_i D^{q_i}``: one convolution kernel for a whole fractional polynomial."""
    k = np.zeros(n + 1)
    for c, q in zip(poly_c, poly_q):
        k += c * h ** (-float(q)) * gl_weights(float(q), n, scheme=scheme)
    return k


@dataclass(frozen=True, eq=False)
class GLRun:
    """Outputs of :func:`quarter_car_gl` at the input samples."""

    body_acc: NDArray[np.float64]
    working_space: NDArray[np.float64]
    tyre_load: NDArray[np.float64]
    strut_force: NDArray[np.float64]


def _fine_road(zr: ArrayLike, dt: float, substeps: int) -> tuple[NDArray[np.float64], float]:
    """The road's deviation from ``zr[0]`` at the internal step, and that step [s]; settings checked."""
    if not (np.isfinite(dt) and dt > 0):
        raise ParameterError("dt (sample interval)", dt, "a finite number > 0 s")
    if int(substeps) != substeps or substeps < 1:
        raise ParameterError("substeps", substeps, "an integer >= 1")
    road = np.asarray(zr, dtype=float)
    if road.ndim != 1 or road.size < 2:
        raise ParameterError("road samples", road.shape, "a 1-D record of at least 2 samples")
    m = int(substeps)
    dev = road - road[0]  # deviations from the static equilibrium on zr[0]: zero history is consistent
    fine = np.interp(np.arange((road.size - 1) * m + 1) / m, np.arange(road.size), dev) if m > 1 else dev
    return fine, dt / m


def _step_matrix(car: QuarterCar, b: float, a0: float, num0: float, den0: float) -> NDArray[np.float64]:
    """The equations of one step in the unknowns ``[zs, vs, zu, vu, F]``, one row each.

    ``a0`` is the current sample's weight of the first derivative, ``num0`` and ``den0`` those
    of the network's operators; the history goes on the right-hand side.
    """
    ms, mu, kt, k, c = car.ms, car.mu, car.kt, car.k, car.c
    return np.array(
        [
            [a0, -1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, a0, -1.0, 0.0],
            [k, (ms + b) * a0 + c, -k, -b * a0 - c, 1.0],
            [-k, -b * a0 - c, k + kt, (mu + b) * a0 + c, -1.0],
            [0.0, -num0, 0.0, num0, den0],
        ]
    )


def _network_kernels(
    car: QuarterCar, h: float, mem: int, scheme: Scheme
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weights of ``num(D)`` and ``den(D)`` of the network's impedance over ``mem`` steps (none: ``F = 0``)."""
    z_el: FOTF | None = car.inerter.electrical_impedance() if car.inerter is not None else None
    if z_el is None:
        return np.zeros(mem + 1), np.r_[1.0, np.zeros(mem)]
    return _kernel(z_el.num, z_el.num_orders, h, mem, scheme), _kernel(z_el.den, z_el.den_orders, h, mem, scheme)


def _march(
    car: QuarterCar,
    b: float,
    fine: NDArray[np.float64],
    a: tuple[float, ...],
    num_k: NDArray[np.float64],
    den_k: NDArray[np.float64],
    mem: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Step the five unknowns over the road ``fine``: body acceleration, working space, tyre load, force.

    ``a`` holds the first derivative's weights of the current and two past steps; the network's
    history enters as two dot products over ring buffers twice ``mem`` long (no copy per step).
    """
    ms, mu, kt = car.ms, car.mu, car.kt
    a0, a1, a2 = a
    inv = np.linalg.inv(_step_matrix(car, b, a0, num_k[0], den_k[0]))
    num_rev = np.ascontiguousarray(num_k[:0:-1])  # w_L .. w_1, matching the buffer's oldest..newest
    den_rev = np.ascontiguousarray(den_k[:0:-1])
    buf_v = np.zeros(2 * mem)
    buf_f = np.zeros(2 * mem)
    nsteps = fine.size
    acc, ws, tyre, force = (np.empty(nsteps) for _ in range(4))
    zs1 = zs2 = vs1 = vs2 = zu1 = zu2 = vu1 = vu2 = 0.0
    rhs = np.zeros(5)
    for i in range(nsteps):
        p = i % mem
        hist_v = float(np.dot(num_rev, buf_v[p : p + mem]))
        hist_f = float(np.dot(den_rev, buf_f[p : p + mem]))
        hvs = a1 * vs1 + a2 * vs2
        hvu = a1 * vu1 + a2 * vu2
        rhs[0] = -(a1 * zs1 + a2 * zs2)
        rhs[1] = -(a1 * zu1 + a2 * zu2)
        rhs[2] = -((ms + b) * hvs - b * hvu)
        rhs[3] = kt * fine[i] - (-b * hvs + (mu + b) * hvu)
        rhs[4] = hist_v - hist_f
        zs, vs, zu, vu, f = (inv @ rhs).tolist()
        acc[i] = a0 * vs + hvs
        ws[i] = zs - zu
        tyre[i] = kt * (zu - fine[i])
        force[i] = f
        v = vs - vu
        buf_v[p] = buf_v[p + mem] = v
        buf_f[p] = buf_f[p + mem] = f
        zs2, zs1, vs2, vs1 = zs1, zs, vs1, vs
        zu2, zu1, vu2, vu1 = zu1, zu, vu1, vu
    return acc, ws, tyre, force


def quarter_car_gl(
    car: QuarterCar,
    zr: ArrayLike,
    dt: float,
    *,
    memory: float | None = DEFAULT_MEMORY,
    scheme: Scheme = "bdf2",
    substeps: int = 1,
) -> GLRun:
    """Simulate the quarter car with its exact fractional network by Grunwald-Letnikov stepping.

    The network enters through its electrical impedance ``Z(s) = num(s) / den(s)`` (force per
    relative velocity, ``Ke Ye / (1 + Rm Ye)``, any fractional orders, element or coefficient
    form), as the fractional differential equation ``den(D) F = num(D) v`` between the relative
    velocity ``v`` and the electrical strut force ``F``. The mechanics are written in first-order
    form (states zs, zs', zu, zu') with the same operator ``D``. Each step solves the five
    unknowns ``zs, zs', zu, zu', F`` at once (the step is implicit in the current values, so no
    stability limit on ``h``); the history enters as two dot products over ring buffers.

    Parameters
    ----------
    car : QuarterCar
        The suspension; it must not carry an Oustaloup approximation (this simulator is the
        exact reference). A passive car (no network) is allowed.
    zr : array_like
        Road displacement [m] at interval ``dt``; the car starts at rest in static equilibrium
        on ``zr[0]``.
    dt : float
        Sample interval of ``zr`` and of the outputs [s].
    memory : float or None
        Short-memory length [s]; ``None`` keeps the whole history.
    scheme : {"bdf2", "gl"}
        Weights, see the module notes (``"gl"`` is first order: use a small ``dt``).
    substeps : int
        Internal steps per input sample (the road is interpolated linearly between samples).

    Returns
    -------
    GLRun
        Body acceleration [m/s^2], working space [m], dynamic tyre load [N] and the network's
        strut force [N], one value per input sample.

    Raises
    ------
    ParameterError
        For an approximated car or bad settings.
    """
    if car.approximation is not None:
        raise ParameterError(
            "car.approximation", dict(car.approximation), "None (the GL reference simulates the exact network)"
        )
    fine, h = _fine_road(zr, dt, substeps)
    m = int(substeps)
    nsteps = fine.size

    b = car.inerter.b if car.inerter is not None else 0.0
    w1 = gl_weights(1.0, 2, scheme=scheme)  # the first derivative of the mechanics
    a = tuple(float(v) / h for v in w1)
    mem = _memory_samples(memory, h, nsteps)
    num_k, den_k = _network_kernels(car, h, mem, scheme)
    acc, ws, tyre, force = _march(car, b, fine, a, num_k, den_k, mem)
    sl = slice(None, None, m)
    return GLRun(acc[sl].copy(), ws[sl].copy(), tyre[sl].copy(), force[sl].copy())
