"""Model beside measurement: the predictions of a bench run and the split of its gap to the design.

A bench run is compared with two predictions (docs/PHYSICS.md §9.1):

- **(a) the model on the measured drive**: the bench's sampled loop
  (:func:`fosusp_core.offline_loop.sampled_loop`) driven by the actuator displacement the rig's LVDT
  read, one sample per DAQ sample, so it is sampled as the rig samples it. It says what the
  strut should have done with what the rig actually played.
- **(b) the exact model on the requested road**: what the design promised. For an ISO 8608
  road the stationary RMS by PSD integration (:func:`fosusp_core.simulate.rms_exact`, an
  infinitely long window); for a bump or a road file the exact (fractional, FFT) response to
  the requested profile, RMS over the same window and peak-to-peak over the whole record.

The gap ``measured / (b)`` is split into factors that multiply back to it::

    measured / exact = (measured / on_drive)                    strut (the remainder)
                     x (on_drive / commanded)                   tracking error of the servo
                     x (commanded / ramped)                     band limit
                     x (ramped / requested)                     the actuator's cosine ramps
                     x (requested / exact)                      the finite window

with every intermediate the same sampled loop, ideal actuator, driven by: the commands the
actuator was sent (``commanded``, from the record), the requested profile with the actuator's
ramps but not band-limited (``ramped``), and the requested profile as it is (``requested``).
The three middle factors are the road actually played. The window factor is what one finite
stretch of a random road gives against its expectation; :func:`window_cov` is the spread to
expect of it. For a deterministic road (a bump) the window has no statistics (expected spread
0) and that factor holds the sampled loop's difference from the exact response.

Spread of an RMS over a finite window
-------------------------------------
For ``N`` samples ``y_k`` of a zero-mean stationary Gaussian process with autocovariance
``R_l = E[y_k y_{k+l}]``, the mean-square estimate ``m = (1/N) sum y_k^2`` has ``E[m] = R_0``
and, since ``cov(y_i^2, y_j^2) = 2 R_{i-j}^2`` (Isserlis)::

    var(m) = (2 / N) sum_{|l| < N} (1 - |l| / N) R_l^2                      (docs/PHYSICS.md (23))

``R_l`` comes from the one-sided PSD ``G(f)`` of the process: ``R_l = integral_0^{fs/2} G(f)
cos(2 pi f l / fs) df``, taken on a uniform grid by an inverse real FFT. For a window much
longer than the correlation time this is ``var(m) ~ (1/T) integral G^2 df``, ``T = N / fs``.
The RMS ``sqrt(m)`` has, to first order in ``CoV(m)`` (the delta method)::

    CoV(rms) = CoV(m) / 2 = sqrt(var(m)) / (2 R_0)                          (docs/PHYSICS.md (24))

which is what the report gives as the window's expected spread. Checked against a Monte-Carlo
of quarter-car responses to filtered-white-noise roads (``tests/unit/test_model_gap.py``):
``CoV(m)`` of (23) within 1 % for windows of 0.5 to 6 s; (24) overstates the RMS spread of
short windows a little (the mean square of a short window is skewed, and the square root
shrinks its upper tail): by 2-5 % at 0.5 s (CoV 0.15-0.37), by 1-2 % at 6 s.

Spread of a change over a finite window
---------------------------------------
A change against a reference strut is a ratio of two RMS over the same window of the same
road: ``rms_b / rms_a``. The two responses are linear in one Gaussian road, so they are jointly
Gaussian, and Isserlis gives ``cov(a_i^2, b_j^2) = 2 R_ab(j - i)^2`` with the cross-covariance
``R_ab(l) = E[a_k b_{k+l}]``, from the cross PSD ``conj(H_a) H_b Gq``::

    cov(m_a, m_b) = (2 / N) sum_{|l| < N} (1 - |l| / N) R_ab(l)^2             (docs/PHYSICS.md (25))

(both signs of the lag: ``R_ab`` is not even). To first order in the CoVs (delta method on
``ln``)::

    CoV(rms_b / rms_a)^2 = (CoV(m_a)^2 + CoV(m_b)^2 - 2 cov(m_a, m_b) / (R_a0 R_b0)) / 4   (26)

The two struts' responses to one road are strongly correlated (0.75-0.85 for the mean squares
on Class C), so the change scatters far less than either RMS, but far more than two road seeds
may suggest: for the integer ISD against the passive strut over 6 s, (26) gives 10.4 % for the
working space, 5.6 % for the body acceleration, 3.0 % for the tyre load. A Monte-Carlo of ~1000
windows of both struts on the same roads (``tests/unit/test_model_gap.py``) gives 9.5, 5.4 and
2.9 %: (26) errs on the wide side, by 4-9 %. Its neglected terms (third cumulants, order
``1/N^2``) do not cancel as the first-order ones do; with them (Szegő's approximation) the body
acceleration and tyre load come within 1 % but the working space undershoots by 13 %, so the
first order is kept. The mean change over those windows is the exact model's within 0.4 %: the
window spreads a change, it hardly biases it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Literal

import numpy as np

from fosusp_core.errors import ParameterError
from fosusp_core.quarter_car import INDICES, QuarterCar, frequency_response
from fosusp_core.road import road_psd
from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS, Indices, LiftOff, lift_off, rms_exact, time_response

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.hil import DriveDynamics
    from fosusp_core.run_spec import RunSpec

__all__ = [
    "PREDICTIONS",
    "FACTORS",
    "STATIONARY_ROADS",
    "window_grid",
    "window_cov",
    "road_window_cov",
    "window_ratio_cov",
    "road_change_cov",
    "BenchLoop",
    "RunPrediction",
    "predict_run",
    "GapSplit",
    "split_gap",
]

STATIONARY_ROADS = frozenset({"iso8608"})
"""Road kinds with window statistics (a random road's finite stretch against its expectation).
On the others (bump, sine, drive file: deterministic) the window factor is the sampled loop's
difference from the exact response to the same profile (docs/PHYSICS.md §9.1)."""

PREDICTIONS = ("on_drive", "commanded", "ramped", "requested", "exact")
"""The model runs of a bench run, from the measured drive to the design (see the module notes)."""
FACTORS = ("strut", "tracking", "band_limit", "ramps", "window")
"""The factors of :class:`GapSplit`, in the order they multiply from the measurement to the design."""

_MIN_PERIOD_S = 64.0  # [s] the FFT grid's period: autocovariances of the indices die out well within it
_F_LO = 1e-3  # [Hz] below this the PSD of every index is taken as zero (they vanish at DC)


# ---------------------------------------------------------------------------- window spread
def window_grid(samples: int, fs: float) -> NDArray[np.float64]:
    """The uniform frequency grid [Hz], 0 .. fs/2, on which :func:`window_cov` wants the PSD.

    Its spacing ``fs / M`` has ``M`` a power of two of at least ``4 samples`` and ``64 s`` of
    data, so the autocovariance it gives (periodic in ``M / fs``) is free of wrap-around over
    the window.
    """
    n, rate = _window_args(samples, fs)
    m = 1 << max(1, math.ceil(math.log2(max(4 * n, _MIN_PERIOD_S * rate))))
    return np.arange(m // 2 + 1, dtype=float) * (rate / m)


def _window_args(samples: int, fs: float) -> tuple[int, float]:
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ParameterError("window samples", samples, "an integer >= 1")
    if not (isinstance(fs, (int, float, np.integer, np.floating)) and math.isfinite(fs) and fs > 0):
        raise ParameterError("fs", fs, "a finite number > 0 Hz")
    return int(samples), float(fs)


def _psd_arg(name: str, psd: ArrayLike, grid: NDArray[np.float64], *, complex_ok: bool = False) -> NDArray[np.generic]:
    g = np.asarray(psd, dtype=complex if complex_ok else float)
    if g.shape != grid.shape:
        raise ParameterError(name, f"{g.size} values", f"one per frequency of window_grid ({grid.size})")
    if not (np.all(np.isfinite(g)) and (complex_ok or np.all(g.real >= 0))):
        raise ParameterError(name, "negative or non-finite values", "finite numbers >= 0 [unit^2/Hz]")
    return g


def _lag_covariance(g: NDArray[np.generic], n: int, rate: float) -> NDArray[np.float64]:
    """``R(l) = integral_0^{fs/2} Re(G(f) e^{j 2 pi f l / fs}) df`` for lags ``-(n-1) .. n-1``.

    irfft weights the end bins once and the others twice: the trapezoid rule of the integral over
    0 .. fs/2 with ``df = fs / m``, times ``m / 2``; its period ``m >= 4 n`` keeps both signs apart.
    """
    m = 2 * (g.size - 1)
    r = np.fft.irfft(g, m) * (rate / 2.0)
    out: NDArray[np.float64] = np.concatenate([r[m - n + 1 :], r[:n]])
    return out


def _ms_covariance(r: NDArray[np.float64], n: int) -> float:
    """(23) / (25): the covariance of two windows' mean squares from the lags of :func:`_lag_covariance`."""
    lag = np.arange(-(n - 1), n)
    return 2.0 / n * float(np.sum((1.0 - np.abs(lag) / n) * r**2))


def window_cov(psd: ArrayLike, samples: int, fs: float) -> float:
    """Expected coefficient of variation of the RMS of ``samples`` samples of a Gaussian process.

    Parameters
    ----------
    psd : array_like
        One-sided PSD [unit^2/Hz] of the zero-mean stationary process on :func:`window_grid`
        ``(samples, fs)``, finite and >= 0.
    samples : int
        Samples in the window, >= 1.
    fs : float
        Sample rate [Hz], > 0.

    Returns
    -------
    float
        Standard deviation of the RMS estimate over its mean [-] (see the module notes, (23)
        and (24)); nan for a process without power. Twice this is the CoV of the mean square.

    Raises
    ------
    ParameterError
        If the PSD is not one non-negative finite value per frequency of the grid.

    Examples
    --------
    >>> f = window_grid(10_000, 1000.0)
    >>> g = np.where((f >= 10.0) & (f < 20.0), 1.0, 0.0)  # 10 Hz of band-limited white noise
    >>> round(window_cov(g, 10_000, 1000.0), 3)  # ~ 1 / (2 sqrt(B T)) = 1 / (2 sqrt(100))
    0.05
    """
    n, rate = _window_args(samples, fs)
    g = _psd_arg("psd", psd, window_grid(n, rate))
    r = _lag_covariance(g, n, rate)
    r0 = float(r[n - 1])
    if not r0 > 0:
        return math.nan
    return math.sqrt(max(_ms_covariance(r, n), 0.0)) / (2.0 * r0)


def window_ratio_cov(psd_a: ArrayLike, psd_b: ArrayLike, cross_psd: ArrayLike, samples: int, fs: float) -> float:
    """Expected CoV of ``rms_b / rms_a``, two jointly Gaussian processes' RMS over the same window.

    Parameters
    ----------
    psd_a, psd_b : array_like
        One-sided PSDs [unit^2/Hz] of the two zero-mean stationary processes on
        :func:`window_grid` ``(samples, fs)``, finite and >= 0.
    cross_psd : array_like of complex
        Their one-sided cross PSD on the same grid: ``conj(H_a) H_b Gq`` for two linear
        responses ``H_a``, ``H_b`` to one input of PSD ``Gq``.
    samples : int
        Samples in the window, >= 1.
    fs : float
        Sample rate [Hz], > 0.

    Returns
    -------
    float
        Standard deviation of the ratio over its mean [-] (the module notes, (23), (25) and
        (26)); nan when either process has no power.

    Raises
    ------
    ParameterError
        If a PSD is not one finite value per frequency of the grid (the two PSDs >= 0).

    Examples
    --------
    >>> f = window_grid(10_000, 1000.0)
    >>> g = np.where((f >= 10.0) & (f < 20.0), 1.0, 0.0)
    >>> round(window_ratio_cov(g, 4.0 * g, 2.0 * g, 10_000, 1000.0), 6)  # b = 2 a: the ratio is exact
    0.0
    >>> round(window_ratio_cov(g, g, 0.0 * g, 10_000, 1000.0), 3)  # independent: ~ sqrt(2) x 0.05
    0.07
    """
    n, rate = _window_args(samples, fs)
    grid = window_grid(n, rate)
    ga, gb = _psd_arg("psd_a", psd_a, grid), _psd_arg("psd_b", psd_b, grid)
    r_a, r_b = _lag_covariance(ga, n, rate), _lag_covariance(gb, n, rate)
    r_ab = _lag_covariance(_psd_arg("cross_psd", cross_psd, grid, complex_ok=True), n, rate)
    a0, b0 = float(r_a[n - 1]), float(r_b[n - 1])
    if not (a0 > 0 and b0 > 0):
        return math.nan
    var = (_ms_covariance(r_a, n) / a0**2 + _ms_covariance(r_b, n) / b0**2) / 4.0
    var -= _ms_covariance(r_ab, n) / (2.0 * a0 * b0)
    return math.sqrt(max(var, 0.0))


def _road_spectra(
    car: QuarterCar, road_class: str, speed: float, grid: NDArray[np.float64]
) -> dict[str, NDArray[np.complex128]]:
    """Each index's response times the road's amplitude density, ``H_i(j 2 pi f) sqrt(Gq(f))``,
    on ``grid`` (fractional elements exact; zero below 1 mHz, where every index vanishes)."""
    on = grid >= _F_LO
    r = frequency_response(car, grid[on])
    amp = np.sqrt(road_psd(grid[on], road_class, speed))
    out = {}
    for k in INDICES:
        h = np.zeros(grid.size, dtype=complex)
        h[on] = r[k] * amp
        out[k] = h
    return out


def road_window_cov(car: QuarterCar, road_class: str, speed: float, samples: int, fs: float) -> Indices:
    """:func:`window_cov` of each index of ``car`` on an ISO 8608 road.

    The PSD of index ``i`` is the model's, ``|H_i(j 2 pi f)|^2 Gq(f)`` (fractional elements
    exact), evaluated on :func:`window_grid` (zero below 1 mHz, where every index vanishes).

    Examples
    --------
    >>> from fosusp_core.quarter_car import passive_reference
    >>> cov = road_window_cov(passive_reference(), "C", 20.0, 10_000, 1000.0)
    >>> 0.02 < cov.body_acc < 0.2
    True
    """
    n, rate = _window_args(samples, fs)
    h = _road_spectra(car, road_class, speed, window_grid(n, rate))
    return Indices(**{k: window_cov(np.abs(h[k]) ** 2, n, rate) for k in INDICES})


def road_change_cov(
    car: QuarterCar, reference: QuarterCar, road_class: str, speed: float, samples: int, fs: float
) -> Indices:
    """:func:`window_ratio_cov` of each index of ``car`` against ``reference`` on one ISO 8608 road.

    The expected spread of a change against a reference strut measured over one window of the
    same road (both struts driven by it), as a CoV of ``rms_car / rms_reference`` [-]; a mean
    over ``n`` distinct road seeds has it divided by ``sqrt(n)``.

    Parameters
    ----------
    car, reference : QuarterCar
        The suspension and the reference it is compared with.
    road_class : str
        ISO 8608 class ``"A"`` .. ``"H"``.
    speed : float
        Vehicle speed [m/s], > 0.
    samples : int
        Samples in the window, >= 1.
    fs : float
        Sample rate [Hz], > 0.

    Returns
    -------
    Indices
        CoV of the ratio per index [-]; 0 (to rounding) for a car the same as the reference.

    Examples
    --------
    >>> from fosusp_core.quarter_car import integer_isd, passive_reference
    >>> cov = road_change_cov(integer_isd(), passive_reference(), "C", 10.0, 6000, 1000.0)
    >>> 0.05 < cov.working_space < 0.12
    True
    """
    n, rate = _window_args(samples, fs)
    grid = window_grid(n, rate)
    h, h_ref = _road_spectra(car, road_class, speed, grid), _road_spectra(reference, road_class, speed, grid)
    out = {
        k: window_ratio_cov(np.abs(h_ref[k]) ** 2, np.abs(h[k]) ** 2, np.conj(h_ref[k]) * h[k], n, rate)
        for k in INDICES
    }
    return Indices(**out)


# ---------------------------------------------------------------------------- predictions of a run
@dataclass(frozen=True)
class BenchLoop:
    """How the bench's sampled loop is closed, for the models of its runs.

    Parameters
    ----------
    electrical : {"emulated", "built"}
        The rig's ``electrical`` setting (:func:`fosusp_core.offline_loop.sampled_loop`).
    drive : DriveDynamics or None
        The emulated drive's delay and lag (``None``: ideal).
    cells : int
        Oustaloup cells per fractional element.
    band : (float, float)
        Oustaloup band [rad/s].
    """

    electrical: Literal["emulated", "built"] = "emulated"
    drive: DriveDynamics | None = None
    cells: int = DEFAULT_CELLS
    band: tuple[float, float] = DEFAULT_BAND


@dataclass(frozen=True)
class RunPrediction:
    """The model runs of one bench run (see the module notes).

    Attributes
    ----------
    rms : dict of str to Indices
        :data:`PREDICTIONS` name -> RMS over the evaluated window [m/s^2, m, N]; ``commanded``
        missing when the record holds no commands.
    ptp : dict of str to Indices
        The same names -> peak-to-peak over the whole record; empty for random roads.
    window_cov : Indices
        Expected CoV of an RMS over the window [-] (:func:`road_window_cov`); 0 for a
        deterministic road.
    lift_off : dict of str to LiftOff
        The predictions whose tyre would leave the road (:func:`fosusp_core.simulate.lift_off`):
        the linear model keeps it pulling on the road, so their values after that moment do
        not hold. Empty when none lifts (the PSD method's RMS has no time history to tell).
    on_drive : dict of str to ndarray
        The time history of (a), the sampled loop on the measured drive: each index per DAQ
        sample [m/s^2, m, N], to draw beside the record's.
    """

    rms: dict[str, Indices]
    ptp: dict[str, Indices] = field(default_factory=dict)
    window_cov: Indices = field(default_factory=lambda: Indices(0.0, 0.0, 0.0))
    lift_off: dict[str, LiftOff] = field(default_factory=dict)
    on_drive: dict[str, NDArray[np.float64]] = field(default_factory=dict)


def _drive(name: str, x: ArrayLike, n: int) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < n or not np.all(np.isfinite(a[:n])):
        raise ParameterError(name, f"{a.size} samples", f"at least the window's record of {n} finite samples [m]")
    out: NDArray[np.float64] = a[:n]
    return out


def predict_run(
    car: QuarterCar,
    spec: RunSpec,
    *,
    drive: ArrayLike,
    window: ArrayLike,
    fs: float,
    ramps: tuple[float, float],
    commanded: ArrayLike | None = None,
    loop: BenchLoop | None = None,
    drive_file: bytes | None = None,
) -> RunPrediction:
    """Every prediction of a bench run (see the module notes).

    Parameters
    ----------
    car : QuarterCar
        The suspension on the rig.
    spec : RunSpec
        The run's spec (its road and band limit).
    drive : array_like
        The actuator displacement the rig read [m], one per DAQ sample from the run's start.
    window : array_like of bool
        The evaluated window, one flag per DAQ sample.
    fs : float
        The DAQ's sample rate [Hz].
    ramps : (float, float)
        The actuator's cosine ramp-in and ramp-out [s].
    commanded : array_like, optional
        The commands the actuator was sent [m], one per DAQ sample; ``None`` leaves out the
        ``commanded`` run (tracking and band limit then are not split).
    loop : BenchLoop, optional
        How the bench's loop is closed (default: emulated, ideal drive).
    drive_file : bytes, optional
        A file road's drive file as the run played it (the copy its bag keeps,
        :func:`fosusp_core.records.drive_for`), instead of the file at ``road.path``.

    Raises
    ------
    ParameterError
        If a drive is shorter than the record, the window is empty, or the spec's road does not
        give as many samples as the record (or its drive file is not the one ``road.sha256``
        names).
    """
    mask = np.asarray(window, dtype=bool)
    n = mask.size
    if n < 2 or not mask.any():
        raise ParameterError("window", f"{int(mask.sum())} of {n} samples", "a window of at least one sample")
    drives = _drives(spec, drive, commanded, n=n, fs=fs, ramps=ramps, drive_file=drive_file)
    deterministic = spec.kind not in STATIONARY_ROADS
    rms, ptp, lifts, history = _loop_runs(
        car, drives, mask, fs=fs, loop=loop or BenchLoop(), deterministic=deterministic
    )
    cov = Indices(0.0, 0.0, 0.0)
    if deterministic:
        t = np.arange(n) / fs
        exact = time_response(car, (t, drives["requested"]), method="fft")
        rms["exact"] = Indices(**{k: float(np.sqrt(np.mean(exact[k][mask] ** 2))) for k in INDICES})
        ptp["exact"] = exact.ptp()
        lifts["exact"] = lift_off(t, exact["tyre_load"], car.static_wheel_load)
    else:
        road_class, speed = str(spec.road["class"]), float(spec.road["speed"])
        rms["exact"] = rms_exact(car, road_class, speed)
        cov = road_window_cov(car, road_class, speed, int(mask.sum()), fs)
    return RunPrediction(rms, ptp, cov, {k: v for k, v in lifts.items() if v.lifts}, history)


def _drives(
    spec: RunSpec,
    drive: ArrayLike,
    commanded: ArrayLike | None,
    *,
    n: int,
    fs: float,
    ramps: tuple[float, float],
    drive_file: bytes | None,
) -> dict[str, NDArray[np.float64]]:
    """The loop's drives by prediction name: the measured one, the commanded, the ramped and the requested road."""
    from fosusp_core.actuation import cosine_window

    requested = replace(spec, band_limit=None).profile(fs, drive=drive_file).z
    if requested.size < n:
        raise ParameterError("requested road", f"{requested.size} samples", f"the record's {n} samples")
    requested = requested[:n]
    ramped = requested * cosine_window(n, round(ramps[0] * fs), round(ramps[1] * fs))
    drives = {"on_drive": _drive("drive", drive, n), "ramped": ramped, "requested": requested}
    if commanded is not None:
        drives["commanded"] = _drive("commanded", commanded, n)
    return drives


def _loop_runs(
    car: QuarterCar,
    drives: dict[str, NDArray[np.float64]],
    mask: NDArray[np.bool_],
    *,
    fs: float,
    loop: BenchLoop,
    deterministic: bool,
) -> tuple[dict[str, Indices], dict[str, Indices], dict[str, LiftOff], dict[str, NDArray[np.float64]]]:
    """The bench's sampled loop on each drive: RMS over the window, peak-to-peak (a deterministic
    road), where its tyre would leave the road, and the time history on the measured drive."""
    from fosusp_core.offline_loop import sampled_loop

    rms: dict[str, Indices] = {}
    ptp: dict[str, Indices] = {}
    lifts: dict[str, LiftOff] = {}
    history: dict[str, NDArray[np.float64]] = {}
    t = np.arange(mask.size) / fs
    for name in PREDICTIONS[:-1]:
        if name not in drives:
            continue
        run = sampled_loop(
            car, drives[name], fs, electrical=loop.electrical, drive=loop.drive, cells=loop.cells, band=loop.band
        )
        rms[name] = Indices(**{k: float(np.sqrt(np.mean(run[k][mask] ** 2))) for k in INDICES})
        lifts[name] = lift_off(t, run["tyre_load"], car.static_wheel_load)
        if deterministic:
            ptp[name] = Indices(**{k: float(np.ptp(run[k])) for k in INDICES})
        if name == "on_drive":
            history = {k: np.asarray(run[k], dtype=np.float64) for k in INDICES}
    return rms, ptp, lifts, history


# ---------------------------------------------------------------------------- the split
@dataclass(frozen=True)
class GapSplit:
    """The gap between a measured value and the design's, split into factors (module notes).

    Every attribute is a value of one index in its unit, or a fraction [-]; the factors are
    fractions ``x - 1`` of ratios that multiply back to the gap:
    ``1 + gap = (1 + strut)(1 + tracking)(1 + band_limit)(1 + ramps)(1 + window)``.

    Attributes
    ----------
    measured : float
        The bench's value.
    on_drive, commanded, ramped, requested, exact : float
        The predictions (:data:`PREDICTIONS`); ``commanded`` nan when not known.
    expected_spread : float
        Expected CoV of the window factor [-] (0 for a deterministic road).
    """

    measured: float
    on_drive: float
    commanded: float
    ramped: float
    requested: float
    exact: float
    expected_spread: float = 0.0

    @staticmethod
    def _ratio(a: float, b: float) -> float:
        return a / b - 1.0 if b != 0 and math.isfinite(a) and math.isfinite(b) else math.nan

    @property
    def gap(self) -> float:
        """Measured against the exact design model: ``measured / exact - 1``."""
        return self._ratio(self.measured, self.exact)

    @property
    def strut(self) -> float:
        """The remainder, measured against the model on the measured drive."""
        return self._ratio(self.measured, self.on_drive)

    @property
    def tracking(self) -> float:
        """The servo's tracking error: on the measured drive against on the commands."""
        return self._ratio(self.on_drive, self.commanded)

    @property
    def band_limit(self) -> float:
        """The band limit: on the commands against on the ramped requested road."""
        return self._ratio(self.commanded, self.ramped)

    @property
    def ramps(self) -> float:
        """The actuator's ramps: on the ramped requested road against on it as requested."""
        return self._ratio(self.ramped, self.requested)

    @property
    def road(self) -> float:
        """The road actually played, all three: on the measured drive against on the requested road."""
        return self._ratio(self.on_drive, self.requested)

    @property
    def window(self) -> float:
        """The finite window: on the requested road over the window against the exact design value."""
        return self._ratio(self.requested, self.exact)

    def factors(self) -> dict[str, float]:
        """:data:`FACTORS` -> fraction [-]."""
        return {name: float(getattr(self, name)) for name in FACTORS}


def split_gap(measured: float, predicted: dict[str, float], *, expected_spread: float = 0.0) -> GapSplit:
    """:class:`GapSplit` of a measured value and its predictions.

    Parameters
    ----------
    measured : float
        The bench's value (one index, its unit).
    predicted : dict
        :data:`PREDICTIONS` name -> the model's value of the same index; ``commanded`` may be
        missing.
    expected_spread : float
        Expected CoV of the window factor [-].

    Examples
    --------
    >>> s = split_gap(0.9, {"on_drive": 0.9, "commanded": 0.9, "ramped": 0.95, "requested": 0.95, "exact": 1.0})
    >>> round(s.gap, 3), round(s.band_limit, 4), round(s.window, 3), s.strut
    (-0.1, -0.0526, -0.05, 0.0)
    """
    for name in ("on_drive", "ramped", "requested", "exact"):
        if name not in predicted:
            raise ParameterError("predicted", sorted(predicted), f"a value for {name!r}")
    return GapSplit(
        float(measured),
        float(predicted["on_drive"]),
        float(predicted.get("commanded", math.nan)),
        float(predicted["ramped"]),
        float(predicted["requested"]),
        float(predicted["exact"]),
        float(expected_spread),
    )
