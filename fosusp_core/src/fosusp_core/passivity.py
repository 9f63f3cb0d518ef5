"""Delay margins of an emulated network: how late may the drive be before emulation hurts the bench?

In emulate mode (:mod:`fosusp_core.hil`, ``electrical="emulated"``) the motor drive applies the
current the circuit model computed from the measured relative velocity, late. The emulated
port's force per relative velocity [N s/m] is then::

    Ze(jw) = Ke Y(jw) L(jw),   L(jw) = H0(jw) e^(-jw tau) / (1 + jw / (2 pi fc))

with ``Ke Y`` the electrical part of the inerter's impedance (``Ke Ye / (1 + Rm Ye)``: the FO
network evaluated exactly, or the car's own integer-order approximation), ``H0 = (1 - e^(-jwT))
/ (jwT)`` the zero-order hold of the loop sampled at ``fs = 1/T``, ``tau`` [s] the declared
transport delay beyond that hold (the AO lead and the like, :class:`fosusp_core.hil.DriveDynamics`
``delay``) and ``fc`` [Hz] the drive's current-loop bandwidth (0: ideal). The inertance ``b s`` is
lossless, so the strut's damping is ``c + Re{Ze(jw)}`` [N s/m]; where it is negative the strut
delivers energy: it is not passive at that frequency.

- :func:`passivity_bands`: the bands [Hz] up to ``fs/2`` where ``c + Re{Ze} < 0`` (the strut) and
  where ``Re{Ze} < 0`` (the emulated network alone), edges refined by root finding.
- :func:`max_passive_delay`: the delay at which the strut first stops being passive somewhere in
  a band (default 0.5-20 Hz). Closed form per frequency: with ``W = Ke Y H0 / (1 + jw/wc) = |W|
  e^(j phi)`` the strut is passive while ``|W| cos(phi - w tau) >= -c``, so it fails first at
  ``tau(w) = (phi + arccos(-c/|W|)) / w`` (never where ``|W| <= c``); minimised over the band.
- :func:`max_stable_delay`: the largest delay for which the *sampled* loop with the quarter car is
  stable. :func:`emulated_loop` closes the rig (:func:`fosusp_core.hil.rig_model`, drive lag
  inside), the circuit model (:func:`fosusp_core.hil.circuit_model`, FO elements through the
  Oustaloup realisation with the :mod:`fosusp_core.simulate` defaults) and a line of ``d``
  delayed force commands: the current computed from ``v[k]`` acts over ``[k+d, k+d+1)``. The
  smallest ``d`` with spectral radius >= 1 is searched; stability need not be monotonic in ``d``,
  so every ``d`` up to :data:`DENSE_SCAN` is checked, beyond it steps of about ``d/16`` are
  refined by bisection. An open loop of gain < 0.95 all around the unit circle is stable at any
  delay (small gain).
- :func:`emulation_margin`: all of it for one declared delay, with a verdict and a one-line
  :meth:`EmulationMargin.describe` for refusal messages.

The paper's FO-ISD (Table 1, ``Ke`` = 6988 N s/m per S, ``c`` = 1000 N s/m) at 1 kHz with an ideal
drive: not passive from 1.91 Hz at 150 ms and from 5.35 Hz at 50 ms (issue 14: about 1.9 and
5.5 Hz without the hold); passive over 0.5-20 Hz up to 16.1 ms; stable up to 24 ms.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla  # type: ignore[import-untyped]
from scipy.optimize import brentq, minimize_scalar  # type: ignore[import-untyped]

from fosusp_core.errors import ParameterError
from fosusp_core.hil import RIG_OUTPUTS, DriveDynamics, circuit_model, circuit_start, rig_model, rig_start
from fosusp_core.lti import DiscreteStateSpace
from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS, approximation_for

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.fotf import FOTF
    from fosusp_core.hil import CircuitModel, RigModel
    from fosusp_core.quarter_car import QuarterCar

__all__ = [
    "DEFAULT_PASSIVE_BAND",
    "DENSE_SCAN",
    "MAX_EIG_SAMPLES",
    "loop_factor",
    "emulated_impedance",
    "strut_damping",
    "PassivityBands",
    "passivity_bands",
    "PassiveDelay",
    "max_passive_delay",
    "EmulatedLoop",
    "emulated_loop",
    "StableDelay",
    "max_stable_delay",
    "EmulationMargin",
    "emulation_margin",
    "format_delay",
]

DEFAULT_PASSIVE_BAND = (0.5, 20.0)
"""Band [Hz] over which :func:`max_passive_delay` keeps the strut passive: body and wheel-hop modes."""
DENSE_SCAN = 100
"""Loop delays [samples] up to which :func:`max_stable_delay` checks every whole sample."""
MAX_EIG_SAMPLES = 2000
"""Largest loop delay [samples] whose closed loop is built (a state matrix of about that size)."""

_F_MIN = 0.01  # [Hz] lower end of the passivity grid
_POINTS = 4000  # log-grid points of the passivity grid
_BAND_POINTS = 2000  # log-grid points of the passive-delay band
_REL_VELOCITY = RIG_OUTPUTS.index("rel_velocity")

Bands = tuple[tuple[float, float], ...]


# ---------------------------------------------------------------------------- checks
def _number(name: str, value: float, unit: str, *, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(name, value, f"a number [{unit}]")
    v = float(value)
    if not (math.isfinite(v) and (v > 0 if strict else v >= 0)):
        raise ParameterError(name, value, f"a finite number {'>' if strict else '>='} 0 {unit}")
    return v


def _band(band: tuple[float, float], fs: float) -> tuple[float, float]:
    try:
        lo, hi = float(band[0]), float(band[1])
        ok = len(band) == 2 and math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi <= fs / 2
    except (TypeError, ValueError, IndexError):
        ok = False
    if not ok:
        raise ParameterError("band", band, f"two frequencies 0 < F1 < F2 <= fs/2 = {fs / 2:g} Hz")
    return lo, hi


def _samples(name: str, seconds: float, fs: float, *, clamp: bool = False) -> int:
    """``seconds`` [s] in whole samples at ``fs`` [Hz], rounded up; at most :data:`MAX_EIG_SAMPLES`."""
    d = max(math.ceil(seconds * fs - 1e-6), 0)
    if clamp:
        return min(d, MAX_EIG_SAMPLES)
    if d > MAX_EIG_SAMPLES:
        raise ParameterError(name, seconds, f"<= {MAX_EIG_SAMPLES / fs:g} s ({MAX_EIG_SAMPLES} samples at {fs:g} Hz)")
    return d


def _electrical(car: QuarterCar) -> FOTF:
    """``Ke Ye / (1 + Rm Ye)`` [N s/m]: the exact FO network, or the car's own approximation."""
    approx = approximation_for(car) if car.approximation is not None else None
    z = car.inerter.electrical_impedance(approx) if car.inerter is not None else None
    if z is None:
        raise ParameterError("suspension", car.name, "a strut with an inerter loaded by a network (nothing to emulate)")
    return z


# ---------------------------------------------------------------------------- frequency domain
def loop_factor(
    f_hz: ArrayLike, *, delay: float = 0.0, fs: float = 1000.0, drive_bandwidth: float = 0.0
) -> NDArray[np.complex128]:
    """The emulated port's loop factor ``L(jw)`` [-] at ``f_hz`` [Hz] (module notes).

    Parameters
    ----------
    f_hz : array_like
        Frequencies [Hz], >= 0.
    delay : float
        Transport delay beyond the sample hold [s], >= 0 (any value, not only whole samples).
    fs : float
        Loop sample rate [Hz], > 0: the zero-order hold ``(1 - e^(-jwT)) / (jwT)``, ``T = 1/fs``.
    drive_bandwidth : float
        The drive's current-loop bandwidth [Hz], >= 0 (0: ideal).
    """
    tau = _number("delay", delay, "s")
    rate = _number("fs (sample rate)", fs, "Hz", strict=True)
    fc = _number("drive bandwidth", drive_bandwidth, "Hz")
    w = 2 * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float))
    wt = w / rate
    hold = np.where(wt == 0.0, 1.0 + 0j, (1.0 - np.exp(-1j * wt)) / (1j * np.where(wt == 0.0, 1.0, wt)))
    lag = 1.0 / (1.0 + 1j * w / (2 * np.pi * fc)) if fc > 0 else 1.0
    out: NDArray[np.complex128] = hold * np.exp(-1j * w * tau) * lag
    return out


def emulated_impedance(
    car: QuarterCar, f_hz: ArrayLike, *, delay: float = 0.0, fs: float = 1000.0, drive_bandwidth: float = 0.0
) -> NDArray[np.complex128]:
    """``Ze = Ke Y L``: the emulated port's force per relative velocity [N s/m] at ``f_hz`` [Hz].

    Raises
    ------
    ParameterError
        If the car has no network to emulate, or a parameter is out of range.
    """
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    out: NDArray[np.complex128] = _electrical(car).freqresp(2 * np.pi * f) * loop_factor(
        f, delay=delay, fs=fs, drive_bandwidth=drive_bandwidth
    )
    return out


def strut_damping(
    car: QuarterCar, f_hz: ArrayLike, *, delay: float = 0.0, fs: float = 1000.0, drive_bandwidth: float = 0.0
) -> NDArray[np.float64]:
    """The strut's damping ``c + Re{Ze}`` [N s/m] at ``f_hz`` [Hz]; negative: not passive there."""
    ze = emulated_impedance(car, f_hz, delay=delay, fs=fs, drive_bandwidth=drive_bandwidth)
    out: NDArray[np.float64] = car.c + ze.real
    return out


@dataclass(frozen=True)
class PassivityBands:
    """Where the emulated port is not passive at one loop delay, over ``f_min_hz .. f_max_hz``.

    Attributes
    ----------
    delay : float
        Transport delay beyond the sample hold [s].
    f_min_hz, f_max_hz : float
        The frequencies examined [Hz] (``f_max_hz = fs/2``).
    strut_bands : tuple of (float, float)
        Bands [Hz] where the strut's damping ``c + Re{Ze}`` is negative, in order.
    network_bands : tuple of (float, float)
        Bands [Hz] where the emulated network alone, ``Re{Ze}``, is negative.
    """

    delay: float
    f_min_hz: float
    f_max_hz: float
    strut_bands: Bands
    network_bands: Bands

    @property
    def nonpassive_from_hz(self) -> float | None:
        """Lowest frequency [Hz] where the strut is not passive; ``None``: passive throughout."""
        return self.strut_bands[0][0] if self.strut_bands else None

    @property
    def network_nonpassive_from_hz(self) -> float | None:
        """Lowest frequency [Hz] where the emulated network alone is not passive, or ``None``."""
        return self.network_bands[0][0] if self.network_bands else None


def _grid(f_min: float, f_max: float, points: int, delay: float) -> NDArray[np.float64]:
    """A log grid, joined by a linear one resolving the delay's ripple (16 points per 1/tau)."""
    f = np.logspace(math.log10(f_min), math.log10(f_max), points)
    f[0], f[-1] = f_min, f_max
    if delay > 0:
        n_lin = min(int((f_max - f_min) * 16.0 * delay) + 2, 400_000)
        f = np.union1d(f, np.linspace(f_min, f_max, n_lin))
    return f


def _negative_bands(g: NDArray[np.float64], f: NDArray[np.float64], fun: Callable[[float], float]) -> Bands:
    """The bands where ``g`` (sampled on ``f``) is negative, inner edges refined on ``fun``."""
    neg = g < 0
    starts = [float(f[0])] if neg[0] else []
    ends: list[float] = []
    for i in np.nonzero(np.diff(neg.astype(np.int8)))[0]:
        edge = float(brentq(fun, f[i], f[i + 1], xtol=1e-9 * f[i + 1], rtol=1e-12))
        (starts if neg[i + 1] else ends).append(edge)
    if neg[-1]:
        ends.append(float(f[-1]))
    return tuple(zip(starts, ends))


def passivity_bands(
    car: QuarterCar,
    *,
    delay: float,
    fs: float = 1000.0,
    drive_bandwidth: float = 0.0,
    f_min: float = _F_MIN,
    points: int = _POINTS,
) -> PassivityBands:
    """The bands where the emulated port is not passive at ``delay`` [s] (see the module notes).

    Parameters
    ----------
    car : QuarterCar
        The suspension whose network is emulated.
    delay : float
        Transport delay beyond the sample hold [s], >= 0.
    fs : float
        Loop sample rate [Hz], > 0; frequencies are examined up to ``fs/2``.
    drive_bandwidth : float
        The drive's current-loop bandwidth [Hz], >= 0 (0: ideal).
    f_min : float
        Lowest frequency examined [Hz], in ``(0, fs/2)``.
    points : int
        Log-grid points, >= 16 (a linear grid resolving the delay's ripple is added).
    """
    rate = _number("fs (sample rate)", fs, "Hz", strict=True)
    tau = _number("delay", delay, "s")
    fc = _number("drive bandwidth", drive_bandwidth, "Hz")
    lo = _number("f_min", f_min, "Hz", strict=True)
    if not lo < rate / 2:
        raise ParameterError("f_min", f_min, f"below fs/2 = {rate / 2:g} Hz")
    if isinstance(points, bool) or not isinstance(points, int) or points < 16:
        raise ParameterError("points", points, "an integer >= 16")
    el = _electrical(car)

    def network(f: ArrayLike) -> NDArray[np.float64]:
        f_arr = np.atleast_1d(np.asarray(f, dtype=float))
        ze = el.freqresp(2 * np.pi * f_arr) * loop_factor(f_arr, delay=tau, fs=rate, drive_bandwidth=fc)
        out: NDArray[np.float64] = ze.real
        return out

    f = _grid(lo, rate / 2, points, tau)
    re = network(f)
    strut = _negative_bands(car.c + re, f, lambda x: car.c + float(network(x)[0]))
    net = _negative_bands(re, f, lambda x: float(network(x)[0]))
    return PassivityBands(tau, lo, rate / 2, strut, net)


@dataclass(frozen=True)
class PassiveDelay:
    """The largest loop delay keeping the strut passive over a band.

    Attributes
    ----------
    delay : float
        The delay [s] at which the strut first stops being passive somewhere in ``band_hz``
        (every smaller delay keeps it passive there); ``inf``: no delay does; 0: not passive
        even without delay.
    at_hz : float or None
        The frequency [Hz] where it fails first (``None`` with ``delay = inf``).
    band_hz : (float, float)
        The band [Hz].
    """

    delay: float
    at_hz: float | None
    band_hz: tuple[float, float]


def _failure_delay(f_hz: NDArray[np.float64], w: NDArray[np.complex128], c: float) -> NDArray[np.float64]:
    """Per frequency: the least delay [s] making ``c + Re{W e^(-jw tau)}`` negative (inf: none)."""
    mag, phi = np.abs(w), np.angle(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.arccos(np.clip(-c / mag, -1.0, 1.0))
    tau = np.where(mag <= c, np.inf, (phi + alpha) / (2 * np.pi * f_hz))
    # |phi| > alpha: c + Re{W} < 0 already without delay.
    out: NDArray[np.float64] = np.where((mag > c) & (np.abs(phi) > alpha), 0.0, tau)
    return out


def max_passive_delay(
    car: QuarterCar,
    *,
    band: tuple[float, float] = DEFAULT_PASSIVE_BAND,
    fs: float = 1000.0,
    drive_bandwidth: float = 0.0,
    points: int = _BAND_POINTS,
) -> PassiveDelay:
    """The largest delay [s] for which the strut stays passive over ``band`` [Hz] (module notes).

    Parameters
    ----------
    car : QuarterCar
        The suspension whose network is emulated.
    band : (float, float)
        Frequency band [Hz], ``0 < F1 < F2 <= fs/2``.
    fs : float
        Loop sample rate [Hz] (its zero-order hold is part of the loop at every delay).
    drive_bandwidth : float
        The drive's current-loop bandwidth [Hz], >= 0 (0: ideal).
    points : int
        Log-grid points over the band; the grid's minimum is refined by a bounded search.
    """
    rate = _number("fs (sample rate)", fs, "Hz", strict=True)
    fc = _number("drive bandwidth", drive_bandwidth, "Hz")
    lo, hi = _band(band, rate)
    el = _electrical(car)

    def fail(f: ArrayLike) -> NDArray[np.float64]:
        f_arr = np.atleast_1d(np.asarray(f, dtype=float))
        w = el.freqresp(2 * np.pi * f_arr) * loop_factor(f_arr, fs=rate, drive_bandwidth=fc)
        return _failure_delay(f_arr, w, car.c)

    f = np.logspace(math.log10(lo), math.log10(hi), max(int(points), 16))
    f[0], f[-1] = lo, hi  # exactly the band's edges
    tau = fail(f)
    i = int(np.argmin(tau))
    if not math.isfinite(float(tau[i])):
        return PassiveDelay(math.inf, None, (lo, hi))
    best_f, best = float(f[i]), float(tau[i])
    if 0 < i < f.size - 1 and best > 0:
        bounds = (float(f[i - 1]), float(f[i + 1]))
        res = minimize_scalar(lambda x: float(fail(x)[0]), bounds=bounds, method="bounded", options={"xatol": 1e-9})
        if float(res.fun) < best:
            best_f, best = float(res.x), float(res.fun)
    return PassiveDelay(best, best_f, (lo, hi))


# ---------------------------------------------------------------------------- the sampled loop
@dataclass(frozen=True, eq=False)
class EmulatedLoop:
    """The sampled emulate-mode loop, the drive ``delay_samples`` late.

    ``model``: acting actuator command [m] -> :data:`fosusp_core.hil.RIG_OUTPUTS`, then the
    commanded current [A]. State ``[xi, xn, q_1 .. q_d, f_prev]``: the rig's causal state (drive
    lag inside), the circuit model's, the force commands of the last ``d`` samples (``q_j = Kf
    i[k-j]`` [N]) and the force the drive held over the previous sample [N].

    Attributes
    ----------
    model : DiscreteStateSpace
        The closed loop.
    delay_samples : int
        ``d``: the current computed from ``v[k]`` acts over ``[k+d, k+d+1)``.
    rig, circuit : RigModel, CircuitModel
        Its parts (the rig with the drive lag, without delay: the delay line is in ``model``).
    """

    model: DiscreteStateSpace
    delay_samples: int
    rig: RigModel
    circuit: CircuitModel

    def start(self, z0: float = 0.0) -> NDArray[np.float64]:
        """The loop at rest on the acting command ``z0`` [m]: no current, empty delay line."""
        xi = rig_start(self.rig, z0).xi
        out: NDArray[np.float64] = np.concatenate([xi, circuit_start(self.circuit), np.zeros(self.delay_samples + 1)])
        return out

    def poles(self) -> NDArray[np.complex128]:
        """The closed-loop poles (eigenvalues of the state matrix), z-plane."""
        out: NDArray[np.complex128] = sla.eigvals(self.model.Ad, check_finite=False)
        return out

    def pole_radius(self) -> float:
        """The largest closed-loop pole radius [-]; the loop is stable below 1."""
        return float(np.max(np.abs(self.poles())))


def _parts(
    car: QuarterCar, fs: float, fc: float, cells: int, oustaloup: tuple[float, float], kf: float | None
) -> tuple[RigModel, CircuitModel]:
    _electrical(car)
    drive = DriveDynamics(bandwidth=fc)
    rig = rig_model(car, fs, electrical="emulated", cells=cells, band=oustaloup, force_per_current=kf, drive=drive)
    return rig, circuit_model(car, fs, cells=cells, band=oustaloup, force_per_current=kf)


def _assemble(rig: RigModel, circ: CircuitModel, d: int) -> DiscreteStateSpace:
    """The closed loop of rig, circuit and a ``d``-sample line of force commands (see EmulatedLoop)."""
    n, m = rig.n_states, circ.n_states
    q, size = n + m, n + m + d + 1  # q: first delay-line state
    cv, dcv = rig.C[_REL_VELOCITY], float(rig.Dc[_REL_VELOCITY])
    # Current commanded at k: i[k] = Cn xn + Dn (cv xi + dcv c).
    i_x = np.zeros(size)
    i_x[:n], i_x[n:q] = circ.D * cv, circ.C
    i_c = circ.D * dcv
    # The force the drive applies over [k, k+1): the command of d samples before.
    fa_x, fa_c = (rig.Kf * i_x, rig.Kf * i_c) if d == 0 else (np.eye(size)[q + d - 1], 0.0)
    a = np.zeros((size, size))
    b = np.zeros(size)
    a[:n, :n] = rig.Ad + np.outer(rig.Bf, fa_x[:n])
    a[:n, n:] = np.outer(rig.Bf, fa_x[n:])
    b[:n] = rig.Bc + rig.Bf * fa_c
    a[n:q, :n], a[n:q, n:q], b[n:q] = np.outer(circ.Bd, cv), circ.Ad, circ.Bd * dcv
    if d:
        a[q], b[q] = rig.Kf * i_x, rig.Kf * i_c
        a[q + 1 : q + d, q : q + d - 1] = np.eye(d - 1)
    a[size - 1], b[size - 1] = fa_x, fa_c
    c = np.zeros((len(RIG_OUTPUTS) + 1, size))
    dd = np.zeros((len(RIG_OUTPUTS) + 1, 1))
    c[:-1, :n], c[:-1, size - 1], dd[:-1, 0] = rig.C, rig.Df, rig.Dc
    c[-1], dd[-1, 0] = i_x, i_c
    outputs = (*RIG_OUTPUTS, "current")
    return DiscreteStateSpace(a, b[:, None], c, dd, 1.0 / rig.fs, inputs=("command",), outputs=outputs)


def emulated_loop(
    car: QuarterCar,
    delay_samples: int,
    fs: float = 1000.0,
    *,
    drive_bandwidth: float = 0.0,
    cells: int = DEFAULT_CELLS,
    oustaloup_band: tuple[float, float] = DEFAULT_BAND,
    force_per_current: float | None = None,
) -> EmulatedLoop:
    """The sampled emulate-mode loop with the drive ``delay_samples`` late (see :class:`EmulatedLoop`).

    Parameters
    ----------
    car : QuarterCar
        The suspension on the rig (ideal actuator).
    delay_samples : int
        Drive delay beyond the one-sample hold [samples], in ``[0, MAX_EIG_SAMPLES]``.
    fs : float
        Loop sample rate [Hz], > 0.
    drive_bandwidth : float
        The drive's current-loop bandwidth [Hz], >= 0 (0: ideal).
    cells, oustaloup_band : int, (float, float)
        Oustaloup cells and band [rad/s] of the FO elements, as the circuit model realises them.
    force_per_current : float, optional
        Motor ``Kf`` [N/A] (:func:`fosusp_core.hil.motor_constants`).
    """
    d = delay_samples
    if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or not 0 <= d <= MAX_EIG_SAMPLES:
        raise ParameterError("delay_samples", d, f"an integer in [0, {MAX_EIG_SAMPLES}] samples")
    rate = _number("fs (sample rate)", fs, "Hz", strict=True)
    fc = _number("drive bandwidth", drive_bandwidth, "Hz")
    rig, circ = _parts(car, rate, fc, cells, oustaloup_band, force_per_current)
    return EmulatedLoop(_assemble(rig, circ, int(d)), int(d), rig, circ)


@dataclass(frozen=True)
class StableDelay:
    """The largest loop delay for which the sampled closed loop is stable.

    Attributes
    ----------
    delay : float
        ``samples / fs`` [s]: every delay of ``0 .. samples`` whole samples is stable. ``inf``:
        any delay is (``small_gain``); ``nan``: unstable even without delay; with ``limited``
        the scan limit (a lower bound).
    samples : int
        The largest stable delay [samples] (-1: unstable without delay; 0 with ``small_gain``).
    unstable_from : int or None
        The smallest unstable delay found [samples].
    radius_unstable : float or None
        The largest closed-loop pole radius at ``unstable_from`` [-].
    small_gain : bool
        The open loop's gain is below 0.95 all around the unit circle: stable at any delay.
    limited : bool
        No unstable delay up to the scan limit.
    """

    delay: float
    samples: int
    unstable_from: int | None
    radius_unstable: float | None
    small_gain: bool
    limited: bool


def _small_gain(rig: RigModel, circ: CircuitModel, points: int = 3000) -> bool:
    """True if the open loop (applied force -> force command [N/N]) is stable with gain < 0.95."""
    n, m = rig.n_states, circ.n_states
    cv = rig.C[_REL_VELOCITY]
    a = np.zeros((n + m, n + m))
    a[:n, :n], a[n:, :n], a[n:, n:] = rig.Ad, np.outer(circ.Bd, cv), circ.Ad
    if not float(np.max(np.abs(sla.eigvals(a)))) < 1.0:
        return False
    b = np.concatenate([rig.Bf, np.zeros(m)])
    c = rig.Kf * np.concatenate([circ.D * cv, circ.C])
    theta = np.concatenate([[0.0], 2 * np.pi * np.logspace(-4, math.log10(rig.fs / 2), points) / rig.fs])
    z = np.exp(1j * theta)[:, None, None]
    x = np.linalg.solve(z * np.eye(n + m) - a, np.broadcast_to(b[:, None], (theta.size, n + m, 1)))
    return bool(np.max(np.abs(x[:, :, 0] @ c)) < 0.95)


def _first_unstable(rig: RigModel, circ: CircuitModel, limit: int) -> tuple[int | None, float | None]:
    """The smallest delay [samples] <= ``limit`` with spectral radius >= 1, and that radius."""

    def radius(d: int) -> float:
        return float(np.max(np.abs(sla.eigvals(_assemble(rig, circ, d).Ad, check_finite=False))))

    stable, d = -1, 0
    while (r := radius(d)) < 1.0:
        stable = d
        if d >= limit:
            return None, None
        d = min(limit, d + 1 if d < DENSE_SCAN else d + max(1, d // 16))
    while d - stable > 1:  # bisection inside a coarse step: stable at `stable`, unstable at d
        mid = (stable + d) // 2
        if (r_mid := radius(mid)) >= 1.0:
            d, r = mid, r_mid
        else:
            stable = mid
    return d, r


def _stable_delay(rig: RigModel, circ: CircuitModel, limit: int) -> StableDelay:
    if _small_gain(rig, circ):
        return StableDelay(math.inf, 0, None, None, True, False)
    first, r = _first_unstable(rig, circ, max(limit, 1))
    if first is None:
        return StableDelay(max(limit, 1) / rig.fs, max(limit, 1), None, None, False, True)
    return StableDelay((first - 1) / rig.fs if first > 0 else math.nan, first - 1, first, r, False, False)


def max_stable_delay(
    car: QuarterCar,
    *,
    fs: float = 1000.0,
    drive_bandwidth: float = 0.0,
    cells: int = DEFAULT_CELLS,
    oustaloup_band: tuple[float, float] = DEFAULT_BAND,
    max_delay: float = 1.0,
    force_per_current: float | None = None,
) -> StableDelay:
    """The largest delay [s] for which the sampled loop with the quarter car is stable (module notes).

    ``fs`` [Hz], ``drive_bandwidth`` [Hz], ``cells``, ``oustaloup_band`` [rad/s] and
    ``force_per_current`` [N/A] as for :func:`emulated_loop`; ``max_delay`` [s], > 0, is the scan
    limit (clamped to :data:`MAX_EIG_SAMPLES` samples).
    """
    rate = _number("fs (sample rate)", fs, "Hz", strict=True)
    fc = _number("drive bandwidth", drive_bandwidth, "Hz")
    limit = _samples("max_delay", _number("max_delay", max_delay, "s", strict=True), rate, clamp=True)
    return _stable_delay(*_parts(car, rate, fc, cells, oustaloup_band, force_per_current), limit)


# ---------------------------------------------------------------------------- summary
def format_delay(seconds: float) -> str:
    """A delay [s] as text in ms (``"unlimited"`` for inf, ``"none"`` for nan)."""
    if not math.isfinite(seconds):
        return "none" if math.isnan(seconds) else "unlimited"
    return f"{seconds * 1e3:.1f} ms" if seconds >= 1e-3 or seconds == 0 else f"{seconds * 1e3:.3f} ms"


def _finite(x: float | None) -> float | None:
    return x if x is not None and math.isfinite(x) else None


@dataclass(frozen=True, eq=False)
class EmulationMargin:
    """How far a declared loop delay is from hurting the bench (see :func:`emulation_margin`).

    Attributes
    ----------
    suspension : str
        The car's name.
    delay : float
        The declared loop delay beyond the sample hold [s].
    delay_samples : int
        That delay in whole samples at ``fs`` (rounded up off the sample grid).
    fs, drive_bandwidth : float
        Loop sample rate and the drive's current-loop bandwidth [Hz].
    band_hz : (float, float)
        The band [Hz] of the passive-delay margin.
    nonpassive_from_hz : float or None
        Lowest frequency [Hz] (up to ``fs/2``) where the strut is not passive at ``delay``.
    strut_bands, network_bands : tuple of (float, float)
        Bands [Hz] where the strut (``c + Re{Ze} < 0``) and the network alone (``Re{Ze} < 0``)
        are not passive at ``delay``.
    max_passive_delay : float
        Largest delay [s] keeping the strut passive over ``band_hz`` (``inf``: any).
    passive_lost_at_hz : float or None
        Where [Hz] passivity is lost first beyond ``max_passive_delay``.
    max_stable_delay : float
        Largest delay [s] with a stable sampled loop (``inf``: any; ``nan``: none; a lower bound
        when ``stable_delay_limited``).
    stable_delay_limited : bool
        No unstable delay was found up to the scan limit.
    pole_radius : float
        Largest closed-loop pole radius at ``delay_samples`` [-] (stable below 1).
    poles : ndarray
        The closed-loop poles at ``delay_samples`` (z-plane).
    safe : bool
        ``delay <= max_passive_delay``, ``delay <= max_stable_delay`` and ``pole_radius < 1``.
    """

    suspension: str
    delay: float
    delay_samples: int
    fs: float
    drive_bandwidth: float
    band_hz: tuple[float, float]
    nonpassive_from_hz: float | None
    strut_bands: Bands
    network_bands: Bands
    max_passive_delay: float
    passive_lost_at_hz: float | None
    max_stable_delay: float
    stable_delay_limited: bool
    pole_radius: float
    poles: NDArray[np.complex128]
    safe: bool

    @property
    def stable_delay_ratio(self) -> float:
        """``max_stable_delay / delay`` [-] (``inf`` at zero delay); the loop is stable above 1."""
        if self.delay > 0 or math.isnan(self.max_stable_delay):
            return self.max_stable_delay / self.delay if self.delay > 0 else math.nan
        return math.inf if self.max_stable_delay > 0 else 1.0

    def describe(self) -> str:
        """One line with units, fit for a refusal message."""
        drive = f", drive bandwidth {self.drive_bandwidth:g} Hz" if self.drive_bandwidth > 0 else ""
        lo, hi = self.band_hz
        if self.nonpassive_from_hz is None:
            onset = f"strut passive up to {self.fs / 2:g} Hz"
        elif self.nonpassive_from_hz > hi:  # above the band that counts: said as such, not as a flaw
            onset = f"strut passive over {lo:g}-{hi:g} Hz (not from {self.nonpassive_from_hz:.3g} Hz, above it)"
        else:
            onset = f"strut not passive from {self.nonpassive_from_hz:.3g} Hz"
        stable = ("at least " if self.stable_delay_limited else "") + format_delay(self.max_stable_delay)
        return (
            f"loop delay {format_delay(self.delay)} at {self.fs:g} Hz{drive}: {onset}; largest passive delay over "
            f"{lo:g}-{hi:g} Hz {format_delay(self.max_passive_delay)}, largest stable delay {stable} "
            f"(pole radius {self.pole_radius:.5f}): {'safe' if self.safe else 'not safe'}"
        )

    def as_dict(self) -> dict[str, object]:
        """Plain data, units in the keys; a delay that is unlimited or none is ``None`` (see the flags)."""
        return {
            "suspension": self.suspension,
            "delay_s": self.delay,
            "delay_samples": self.delay_samples,
            "rate_hz": self.fs,
            "drive_bandwidth_hz": self.drive_bandwidth,
            "band_hz": list(self.band_hz),
            "nonpassive_from_hz": self.nonpassive_from_hz,
            "strut_nonpassive_bands_hz": [list(b) for b in self.strut_bands],
            "network_nonpassive_from_hz": self.network_bands[0][0] if self.network_bands else None,
            "network_nonpassive_bands_hz": [list(b) for b in self.network_bands],
            "max_passive_delay_s": _finite(self.max_passive_delay),
            "passive_at_any_delay": math.isinf(self.max_passive_delay),
            "passive_lost_at_hz": self.passive_lost_at_hz,
            "max_stable_delay_s": _finite(self.max_stable_delay),
            "stable_at_any_delay": math.isinf(self.max_stable_delay),
            "stable_delay_is_lower_bound": self.stable_delay_limited,
            "stable_delay_ratio": _finite(self.stable_delay_ratio),
            "pole_radius": self.pole_radius,
            "safe": self.safe,
            "summary": self.describe(),
        }


def emulation_margin(
    car: QuarterCar,
    *,
    delay: float,
    fs: float = 1000.0,
    band: tuple[float, float] = DEFAULT_PASSIVE_BAND,
    drive_bandwidth: float = 0.0,
    cells: int = DEFAULT_CELLS,
    oustaloup_band: tuple[float, float] = DEFAULT_BAND,
    max_delay: float = 1.0,
    force_per_current: float | None = None,
) -> EmulationMargin:
    """The delay margins of emulating ``car``'s network with the drive ``delay`` [s] late.

    Parameters
    ----------
    car : QuarterCar
        The suspension on the rig; its inerter's network is what is emulated.
    delay : float
        Declared transport delay beyond the sample hold [s], >= 0 (the AO lead and the like:
        :class:`fosusp_core.hil.DriveDynamics` ``delay``); rounded up to whole samples for the
        closed loop, at most :data:`MAX_EIG_SAMPLES` samples.
    fs : float
        Loop sample rate [Hz], > 0.
    band : (float, float)
        Band [Hz] over which the strut must stay passive (default 0.5-20 Hz).
    drive_bandwidth : float
        The drive's current-loop bandwidth [Hz], >= 0 (0: ideal).
    cells, oustaloup_band : int, (float, float)
        Oustaloup cells and band [rad/s] of the circuit model's FO elements.
    max_delay : float
        The stable-delay scan goes this far [s] (and at least to ``delay``).
    force_per_current : float, optional
        Motor ``Kf`` [N/A].

    Raises
    ------
    ParameterError
        For a car without a network, a bad band, a negative or too long delay.
    """
    rate = _number("fs (sample rate)", fs, "Hz", strict=True)
    tau = _number("delay", delay, "s")
    d = _samples("delay", tau, rate)
    fc = _number("drive bandwidth", drive_bandwidth, "Hz")
    scan = max(_samples("max_delay", _number("max_delay", max_delay, "s", strict=True), rate, clamp=True), d)
    bands = passivity_bands(car, delay=tau, fs=rate, drive_bandwidth=fc)
    passive = max_passive_delay(car, band=band, fs=rate, drive_bandwidth=fc)
    rig, circ = _parts(car, rate, fc, cells, oustaloup_band, force_per_current)
    stable = _stable_delay(rig, circ, scan)
    poles = EmulatedLoop(_assemble(rig, circ, d), d, rig, circ).poles()
    radius = float(np.max(np.abs(poles)))
    return EmulationMargin(
        suspension=car.name,
        delay=tau,
        delay_samples=d,
        fs=rate,
        drive_bandwidth=fc,
        band_hz=passive.band_hz,
        nonpassive_from_hz=bands.nonpassive_from_hz,
        strut_bands=bands.strut_bands,
        network_bands=bands.network_bands,
        max_passive_delay=passive.delay,
        passive_lost_at_hz=passive.at_hz,
        max_stable_delay=stable.delay,
        stable_delay_limited=stable.limited,
        pole_radius=radius,
        poles=poles,
        safe=bool(tau <= passive.delay and tau <= stable.delay and radius < 1.0),
    )
