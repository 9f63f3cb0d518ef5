"""The network port measured: the model's current against the measured one, and the built admittance.

When the bench measures the motor's terminal voltage and current (an NI 9215 input beside a
shunt or a current transducer), two checks become possible:

- Live, in monitor mode: the circuit model predicts the current the built network should
  carry for the measured velocity. :func:`error_step` keeps the prediction error over a
  sliding window as a streaming element (``step(state, input) -> (output, state)``) and gives it
  in % RMS of the measured current. Predictions and measurements come in separate blocks:
  :func:`pairing_predict` and :func:`pairing_measure` pair them by sample number and feed
  :func:`error_step`; the circuit model node puts the error on ``/diagnostics``.
- From a record: :func:`port_admittance` estimates the built network's admittance from
  terminal voltage to current (the local polynomial method, which also removes the run's
  transient), with a coherence per bin, and :func:`compare_admittance` holds it against the
  design (the FO network, or its integer-order approximation).

Examples
--------
>>> cfg = ErrorConfig(fs=1000.0, window=0.002)
>>> out, state = error_step(cfg, error_start(cfg), predicted=1.01, measured=1.0)
>>> round(out, 3)
1.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.fotf import FOTF

__all__ = [
    "ErrorConfig",
    "ErrorState",
    "error_start",
    "error_step",
    "PairingState",
    "pairing_start",
    "pairing_predict",
    "pairing_measure",
    "prediction_error",
    "PortAdmittance",
    "port_admittance",
    "AdmittanceComparison",
    "compare_admittance",
    "PortCheck",
    "check_port",
]


@dataclass(frozen=True)
class ErrorConfig:
    """The live prediction check: sample rate [Hz] and window [s] (> 0 each)."""

    fs: float
    window: float = 1.0

    def __post_init__(self) -> None:
        for name, v, unit in (("fs", self.fs, "Hz"), ("window", self.window, "s")):
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"prediction error {name}", v, f"a finite number > 0 {unit}")

    @property
    def samples(self) -> int:
        return max(1, round(self.window * self.fs))


@dataclass(frozen=True, eq=False)
class ErrorState:
    """Rings of the window's squared errors and squared measurements [A^2], their sums, the count."""

    errors: NDArray[np.float64]
    measured: NDArray[np.float64]
    sum_errors: float
    sum_measured: float
    k: int


def error_start(config: ErrorConfig) -> ErrorState:
    """An empty window."""
    n = config.samples
    return ErrorState(np.zeros(n), np.zeros(n), 0.0, 0.0, 0)


def error_step(
    config: ErrorConfig, state: ErrorState, *, predicted: float, measured: float
) -> tuple[float, ErrorState]:
    """Add one sample [A]; the window's error in % RMS of the measured current (nan before any current)."""
    slot = state.k % state.errors.size
    e2 = (float(predicted) - float(measured)) ** 2
    m2 = float(measured) ** 2
    errors, meas = state.errors.copy(), state.measured.copy()
    se = state.sum_errors + e2 - errors[slot]
    sm = state.sum_measured + m2 - meas[slot]
    errors[slot], meas[slot] = e2, m2
    # The running sums drift by rounding; they are rebuilt once per window.
    if slot == errors.size - 1:
        se, sm = float(errors.sum()), float(meas.sum())
    pct = 100.0 * math.sqrt(max(se, 0.0) / sm) if sm > 0 else math.nan
    return pct, ErrorState(errors, meas, se, sm, state.k + 1)


KEEP_WINDOWS = 4
"""Predictions nobody measured: once a new block takes more than this many windows of them
waiting, only the newest window's are kept (a port that lags more is not paired; without a
port they do not pile up)."""


@dataclass(frozen=True, eq=False)
class PairingState:
    """Predictions waiting for their measurement, and the error of those paired so far.

    Attributes
    ----------
    seqs : ndarray
        Sample numbers of the waiting predictions, ascending, each once [-].
    predicted : ndarray
        Their predicted currents [A].
    error : ErrorState
        The window of paired samples (:func:`error_step`).
    pct : float
        The window's error after the latest pair [% RMS of the measured], nan before one.
    """

    seqs: NDArray[np.int64]
    predicted: NDArray[np.float64]
    error: ErrorState
    pct: float


def pairing_start(config: ErrorConfig) -> PairingState:
    """Nothing waiting, an empty window (a run's start).

    Parameters
    ----------
    config : ErrorConfig
        The live prediction check.

    Returns
    -------
    PairingState
        No prediction, no pair, the error nan.
    """
    return PairingState(np.zeros(0, dtype=np.int64), np.zeros(0), error_start(config), math.nan)


def _waiting(
    config: ErrorConfig, state: PairingState, seqs: NDArray[np.int64], values: NDArray[np.float64]
) -> PairingState:
    """``state`` with these predictions waiting: past ``KEEP_WINDOWS`` windows of them, the newest window's."""
    n = config.samples
    if seqs.size > KEEP_WINDOWS * n:
        seqs, values = seqs[-n:], values[-n:]
    return PairingState(seqs, values, state.error, state.pct)


def pairing_predict(config: ErrorConfig, state: PairingState, *, seq: int, predicted: ArrayLike) -> PairingState:
    """A block of predicted currents [A], the first of sample ``seq``, waits for its measurement.

    A prediction for a sample that already has one replaces it. A pure function: ``state`` is
    not modified.

    Parameters
    ----------
    config : ErrorConfig
        The live prediction check.
    state : PairingState
        What waits.
    seq : int
        Sample number of the block's first prediction [-]; the others follow it.
    predicted : array_like
        Predicted currents [A], 1-D.

    Returns
    -------
    PairingState
        The block waiting too (the oldest dropped past ``KEEP_WINDOWS`` windows).
    """
    values = np.asarray(predicted, dtype=float).reshape(-1)
    if not values.size:
        return state
    seqs = np.arange(int(seq), int(seq) + values.size, dtype=np.int64)
    if not state.seqs.size or seqs[0] > state.seqs[-1]:
        seqs, values = np.concatenate([state.seqs, seqs]), np.concatenate([state.predicted, values])
        return _waiting(config, state, seqs, values)
    # Out of order or repeated: merge, the new prediction of a sample over the old one.
    old = ~np.isin(state.seqs, seqs)
    all_seqs = np.concatenate([state.seqs[old], seqs])
    order = np.argsort(all_seqs, kind="stable")
    merged = np.concatenate([state.predicted[old], values])[order]
    return _waiting(config, state, all_seqs[order], merged)


def pairing_measure(
    config: ErrorConfig, state: PairingState, *, seq: int, measured: ArrayLike
) -> tuple[float, PairingState]:
    """A block of measured currents [A], the first of sample ``seq``: each paired with its prediction.

    Samples with no prediction waiting are passed over; the paired ones go through
    :func:`error_step` in the block's order and stop waiting. A pure function: ``state`` is not
    modified.

    Parameters
    ----------
    config : ErrorConfig
        The live prediction check.
    state : PairingState
        What waits.
    seq : int
        Sample number of the block's first measurement [-].
    measured : array_like
        Measured currents [A], 1-D.

    Returns
    -------
    pct : float
        The window's error after the block [% RMS] (the one before if nothing was paired).
    state : PairingState
        The pairs counted and no longer waiting.

    Examples
    --------
    >>> cfg = ErrorConfig(fs=1000.0)
    >>> state = pairing_predict(cfg, pairing_start(cfg), seq=10, predicted=[1.0, 2.0])
    >>> pct, state = pairing_measure(cfg, state, seq=11, measured=[2.0, 5.0])
    >>> pct, state.seqs.tolist()
    (0.0, [10])
    """
    values = np.asarray(measured, dtype=float).reshape(-1)
    if not state.seqs.size:
        return state.pct, state
    wanted = np.arange(int(seq), int(seq) + values.size, dtype=np.int64)
    at = np.minimum(np.searchsorted(state.seqs, wanted), state.seqs.size - 1)
    hit = state.seqs[at] == wanted
    pct, error = state.pct, state.error
    for j in np.flatnonzero(hit):
        pct, error = error_step(config, error, predicted=float(state.predicted[at[j]]), measured=float(values[j]))
    keep = np.ones(state.seqs.size, dtype=bool)
    keep[at[hit]] = False
    return pct, PairingState(state.seqs[keep], state.predicted[keep], error, pct)


def prediction_error(predicted: ArrayLike, measured: ArrayLike) -> float:
    """Error of a whole record in % RMS of the measured current."""
    p = np.asarray(predicted, dtype=float)
    m = np.asarray(measured, dtype=float)
    if p.shape != m.shape or p.ndim != 1 or p.size == 0:
        raise ParameterError("predicted, measured", f"shapes {p.shape}, {m.shape}", "two 1-D arrays of equal length")
    ref = float(np.sqrt(np.mean(m**2)))
    if ref == 0.0:
        raise ParameterError("measured current", 0.0, "a record that carries current (RMS > 0 A)")
    return 100.0 * float(np.sqrt(np.mean((p - m) ** 2))) / ref


@dataclass(frozen=True, eq=False)
class PortAdmittance:
    """The measured port admittance per frequency bin of the whole record.

    Attributes
    ----------
    f : ndarray
        Frequencies [Hz] (the record's DFT bins, ``1 / T`` apart).
    Y : ndarray
        Admittance estimate [S].
    coherence : ndarray
        Fraction of the current's local spectrum that the voltage (and the run's transient)
        explains, in [0, 1]: 1 for a noise-free linear network, lower with noise or a
        nonlinearity. It plays the part of the ordinary coherence.
    std : ndarray
        Standard deviation of ``Y`` from the local residuals [S].
    """

    f: NDArray[np.float64]
    Y: NDArray[np.complex128]
    coherence: NDArray[np.float64]
    std: NDArray[np.float64]


def port_admittance(
    voltage: ArrayLike,
    current: ArrayLike,
    fs: float,
    *,
    f_max: float | None = None,
    half_width: int = 6,
    degree: int = 2,
) -> PortAdmittance:
    """The built network's admittance from a record of its terminal voltage [V] and current [A].

    The local polynomial method (Pintelon and Schoukens): at each DFT bin ``k`` of the whole
    record, the current's spectrum over the bins ``k - n .. k + n`` is fitted as
    ``Y(k+r) U(k+r) + T(k+r)``, with the admittance ``Y`` and the transient ``T`` polynomials of
    ``degree`` in ``r``. The transient term takes up what a windowed (Welch) H1 estimate gets
    wrong on such a network: its memory outlasts any segment (an Oustaloup realisation reaches
    down to 1 mHz), so a segment's current owes much to the voltage before it, and the H1
    estimate is biased by ~1 dB and ~4 degrees around the body mode on a 60 s road run.

    Parameters
    ----------
    voltage, current : array_like
        Equal-length records [V], [A], at ``fs``.
    fs : float
        Sample rate [Hz], > 0.
    f_max : float, optional
        Highest frequency estimated [Hz] (default ``fs / 2``).
    half_width : int
        Bins each side of the local fit, ``n`` (>= degree + 2 for a noise estimate).
    degree : int
        Degree of the local polynomials, >= 0.

    Raises
    ------
    ParameterError
        For unequal or too short records, or settings out of range.
    """
    v = np.asarray(voltage, dtype=float)
    i = np.asarray(current, dtype=float)
    if v.shape != i.shape or v.ndim != 1:
        raise ParameterError("voltage, current", f"shapes {v.shape}, {i.shape}", "two 1-D arrays of equal length")
    if not (math.isfinite(fs) and fs > 0):
        raise ParameterError("fs", fs, "a finite number > 0 Hz")
    if degree < 0 or half_width < degree + 2:
        raise ParameterError("half_width, degree", (half_width, degree), "degree >= 0 and half_width >= degree + 2")
    if v.size < 8 * (2 * half_width + 1):
        raise ParameterError("port record", f"{v.size} samples", f"at least {8 * (2 * half_width + 1)} samples")
    u_f, y_f = np.fft.rfft(v - v.mean()), np.fft.rfft(i - i.mean())
    f = np.fft.rfftfreq(v.size, 1.0 / fs)
    top = f.size - half_width if f_max is None else min(f.size - half_width, int(np.searchsorted(f, f_max)) + 1)
    ks = np.arange(half_width + 1, top)
    r = np.arange(-half_width, half_width + 1)
    powers = np.vander(r, degree + 1, increasing=True).astype(complex)  # (2n+1, R+1): r^s
    u_loc, y_loc = u_f[ks[:, None] + r], y_f[ks[:, None] + r]  # (bins, 2n+1)
    k_mat = np.concatenate([u_loc[:, :, None] * powers, np.broadcast_to(powers, (*u_loc.shape, degree + 1))], axis=2)
    kh = np.conj(np.swapaxes(k_mat, 1, 2))
    theta = np.linalg.solve(kh @ k_mat, (kh @ y_loc[:, :, None]))[:, :, 0]
    res = y_loc - (k_mat @ theta[:, :, None])[:, :, 0]
    dof = r.size - 2 * (degree + 1)
    noise = np.sum(np.abs(res) ** 2, axis=1) / dof
    power = np.mean(np.abs(y_loc) ** 2, axis=1)
    cov00 = np.real(np.linalg.inv(kh @ k_mat)[:, 0, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        coherence = np.clip(np.where(power > 0, 1.0 - noise / power, 0.0), 0.0, 1.0)
    freqs: NDArray[np.float64] = np.asarray(f[ks], dtype=np.float64)
    return PortAdmittance(freqs, theta[:, 0].astype(np.complex128), coherence, np.sqrt(noise * cov00))


@dataclass(frozen=True, eq=False)
class AdmittanceComparison:
    """Measured against design where the coherence is high enough.

    Attributes
    ----------
    f : ndarray
        The frequencies compared [Hz].
    gain_db, phase_deg : ndarray
        Measured over design: gain [dB] and phase [deg].
    """

    f: NDArray[np.float64]
    gain_db: NDArray[np.float64]
    phase_deg: NDArray[np.float64]

    @property
    def worst_gain_db(self) -> float:
        return float(np.abs(self.gain_db).max()) if self.f.size else math.nan

    @property
    def worst_phase_deg(self) -> float:
        return float(np.abs(self.phase_deg).max()) if self.f.size else math.nan


def compare_admittance(
    measured: PortAdmittance, design: FOTF, *, min_coherence: float = 0.9, band: tuple[float, float] | None = None
) -> AdmittanceComparison:
    """Hold the measured admittance against ``design`` (an FOTF in ``s``, [S]) at the coherent bins.

    ``band`` [Hz] limits the comparison (default every bin above 0 Hz).
    """
    lo, hi = band if band is not None else (0.0, math.inf)
    keep = (measured.coherence >= min_coherence) & (measured.f > lo) & (measured.f <= hi)
    f = measured.f[keep]
    ratio = measured.Y[keep] / design(1j * 2 * np.pi * f)
    return AdmittanceComparison(f, 20 * np.log10(np.abs(ratio)), np.degrees(np.angle(ratio)))


@dataclass(frozen=True)
class PortCheck:
    """A record's port against its model and design.

    Attributes
    ----------
    current_error_pct : float
        The model's predicted current against the measured one [% RMS of the measured].
    bins : int
        Admittance bins compared (coherence high enough, within the band).
    gain_error_db, phase_error_deg : float
        Largest |measured / design| over those bins [dB], [deg].
    band_hz : (float, float)
        The band compared [Hz].
    """

    current_error_pct: float
    bins: int
    gain_error_db: float
    phase_error_deg: float
    band_hz: tuple[float, float]


def check_port(
    voltage: ArrayLike,
    current: ArrayLike,
    predicted: ArrayLike,
    fs: float,
    design: FOTF,
    *,
    band: tuple[float, float] = (0.5, 20.0),
    min_coherence: float = 0.9,
) -> PortCheck:
    """The measured port of a run: predicted against measured current, admittance against ``design`` [S]."""
    measured = port_admittance(voltage, current, fs, f_max=band[1])
    cmp = compare_admittance(measured, design, min_coherence=min_coherence, band=band)
    error = prediction_error(predicted, current)
    return PortCheck(error, int(cmp.f.size), cmp.worst_gain_db, cmp.worst_phase_deg, band)
