"""Streaming elements of the acquisition path: polyphase resampling and a backward difference.

An NI 9234 (delta-sigma) samples only at 51.2 kS/s / n, n = 1..31, so a bench running at
1 kHz acquires at a legal module rate (3.2 kS/s = 51.2 kS/s / 16, say) and resamples to the
bench rate. :func:`design_resampler` gives a rational ``up / down`` polyphase FIR design (a
Kaiser-windowed sinc, the same design as :func:`scipy.signal.resample_poly` uses by default);
:func:`resample_step` applies it block by block as a pure ``step(state, block) -> (out, state)``
whose concatenated output equals one-shot :func:`scipy.signal.upfirdn` over the whole record,
so block boundaries are seamless.

The filter is causal, so the stream lags :func:`scipy.signal.resample_poly` (zero phase) by
exactly :attr:`Resampler.delay` output samples (the filter's half length is a whole number of
output samples by design): ``stream[m] == resample_poly(x)[m - delay]`` away from the edges.

:func:`difference_step` is the backward difference ``(x[k] - x[k-1]) fs`` with its state, used
to derive a velocity [m/s] from a displacement [m] before resampling (the resampling low-pass
then band-limits the derivative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Resampler",
    "ResampleState",
    "rational_ratio",
    "design_resampler",
    "resample_start",
    "resample_step",
    "DifferenceState",
    "difference_start",
    "difference_step",
]

MAX_FACTOR = 1000
"""Largest ``up`` or ``down`` accepted (beyond it the filter gets impractically long)."""


def rational_ratio(fs_in: float | Fraction, fs_out: float | Fraction, *, max_factor: int = MAX_FACTOR) -> Fraction:
    """``fs_out / fs_in`` as an exact fraction ``up / down`` with both terms <= ``max_factor``.

    Parameters
    ----------
    fs_in, fs_out : float or Fraction
        Input and output rates [Hz], > 0.
    max_factor : int
        Largest allowed numerator or denominator.

    Raises
    ------
    ParameterError
        For non-positive rates or a ratio that is not ``p / q`` with small ``p``, ``q``.
    """
    for name, value in (("input rate", fs_in), ("output rate", fs_out)):
        if not (math.isfinite(float(value)) and float(value) > 0):
            raise ParameterError(f"resampler {name}", value, "a finite number > 0 Hz")
    ratio = Fraction(fs_out) / Fraction(fs_in)
    close = ratio.limit_denominator(max_factor)
    if close.numerator > max_factor or abs(float(close - ratio)) > 1e-12 * float(ratio):
        raise ParameterError(
            "resampling ratio output/input rate",
            f"{float(fs_out):g}/{float(fs_in):g}",
            f"a ratio up/down of integers <= {max_factor} (e.g. 1000 Hz from 3200 Hz = 5/16)",
        )
    return close


@dataclass(frozen=True, eq=False)
class Resampler:
    """A rational polyphase resampler: ``fs_out = fs_in up / down``.

    Attributes
    ----------
    up, down : int
        Interpolation and decimation factors (coprime).
    h : ndarray
        Low-pass FIR at the interpolated rate ``fs_in up`` with unit DC gain, length
        ``2 delay down + 1`` (odd, linear phase).
    delay : int
        Lag of the causal stream behind the zero-phase result [output samples].
    phases : ndarray
        Polyphase matrix ``(up, K)``: ``phases[r, j] = up h[r + j up]`` (zero-padded).
    """

    up: int
    down: int
    h: NDArray[np.float64]
    delay: int
    phases: NDArray[np.float64]

    @property
    def taps_per_phase(self) -> int:
        """Input samples each output sample depends on (``K``)."""
        return int(self.phases.shape[1])

    def delay_seconds(self, fs_out: float) -> float:
        """The stream's lag [s] at output rate ``fs_out`` [Hz]."""
        return self.delay / fs_out

    def outputs_for(self, n_in: int) -> int:
        """Output samples available once ``n_in`` input samples have been stepped."""
        return -(-n_in * self.up // self.down)


def design_resampler(
    fs_in: float | Fraction, fs_out: float | Fraction, *, delay: int | None = None, beta: float = 5.0
) -> Resampler:
    """Design the polyphase resampler from ``fs_in`` to ``fs_out`` [Hz].

    Parameters
    ----------
    fs_in, fs_out : float or Fraction
        Input and output rates [Hz]; ``fs_out / fs_in`` must be a ratio of small integers.
    delay : int, optional
        Half length of the filter [output samples], >= 1. The default,
        ``ceil(10 max(up, down) / down)``, gives the filter of :func:`scipy.signal.resample_poly`
        whenever ``down`` divides ``10 max(up, down)`` (always when decimating).
    beta : float
        Kaiser window parameter (``resample_poly`` uses 5.0).

    Examples
    --------
    >>> r = design_resampler(3200.0, 1000.0)
    >>> r.up, r.down, r.delay, r.h.size
    (5, 16, 10, 321)
    """
    ratio = rational_ratio(fs_in, fs_out)
    up, down = ratio.numerator, ratio.denominator
    if delay is None:
        delay = -(-10 * max(up, down) // down)
    if not (isinstance(delay, int) and delay >= 1):
        raise ParameterError("resampler delay", delay, "an integer >= 1 output samples")
    if not (math.isfinite(beta) and beta >= 0):
        raise ParameterError("resampler Kaiser beta", beta, "a finite number >= 0")
    from scipy import signal  # type: ignore[import-untyped]  # here: the bench file checks need no scipy

    half_len = delay * down
    if up == down == 1:
        h = np.zeros(2 * half_len + 1)
        h[half_len] = 1.0
    else:
        h = np.asarray(signal.firwin(2 * half_len + 1, 1.0 / max(up, down), window=("kaiser", beta)), dtype=float)
    k = -(-h.size // up)
    padded = np.zeros(k * up)
    padded[: h.size] = up * h
    phases = np.ascontiguousarray(padded.reshape(k, up).T)
    h.setflags(write=False)
    phases.setflags(write=False)
    return Resampler(up, down, h, delay, phases)


@dataclass(frozen=True, eq=False)
class ResampleState:
    """Where a resampled stream is.

    Attributes
    ----------
    design : Resampler
        The filter.
    history : ndarray
        The last ``K - 1`` input samples per channel, shape ``(channels, K - 1)``.
    n_in, n_out : int
        Input samples stepped and output samples emitted so far.
    """

    design: Resampler
    history: NDArray[np.float64]
    n_in: int = 0
    n_out: int = 0

    @property
    def channels(self) -> int:
        return int(self.history.shape[0])


def resample_start(design: Resampler, channels: int, initial: ArrayLike | None = None) -> ResampleState:
    """The state before the first block.

    Parameters
    ----------
    design : Resampler
        The filter.
    channels : int
        Number of channels stepped together, >= 1.
    initial : array_like, optional
        Value per channel [its unit] the signal had before the first sample. The default, 0,
        matches one-shot :func:`scipy.signal.upfirdn`; the first value of a signal with an
        offset (a preloaded load cell) avoids a start-up transient from zero. A constant input
        then comes out constant to within the Kaiser design's per-phase passband ripple
        (< 1e-4 relative for the default design).
    """
    if not (isinstance(channels, int) and channels >= 1):
        raise ParameterError("resampler channels", channels, "an integer >= 1")
    hist = np.zeros((channels, design.taps_per_phase - 1))
    if initial is not None:
        init = np.asarray(initial, dtype=float).reshape(-1)
        if init.size not in (1, channels) or not np.all(np.isfinite(init)):
            raise ParameterError("resampler initial value", init.tolist(), f"{channels} finite values (or one)")
        hist[:] = init[:, None] if init.size == channels else init[0]
    hist.setflags(write=False)
    return ResampleState(design, hist)


def resample_step(state: ResampleState, block: ArrayLike) -> tuple[NDArray[np.float64], ResampleState]:
    """Resample the next block of input samples.

    Parameters
    ----------
    state : ResampleState
        From :func:`resample_start` or the previous step.
    block : array_like
        Input samples, shape ``(channels, n)`` (or ``(n,)`` for one channel), ``n >= 0``.

    Returns
    -------
    out : ndarray
        Shape ``(channels, m)``: every output sample whose newest input is in this block, so
        ``m = outputs_for(n_in + n) - outputs_for(n_in)`` (exactly ``n up / down`` when that is
        a whole number and the stream started on a block boundary).
    state : ResampleState
        The state after this block.
    """
    d = state.design
    x = np.asarray(block, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[0] != state.channels:
        raise ParameterError("resampler block shape", x.shape, f"({state.channels}, n)")
    n = x.shape[1]
    k = d.taps_per_phase
    xx = np.concatenate((state.history, x), axis=1)  # xx[:, 0] is input state.n_in - (K - 1)
    n_in = state.n_in + n
    m_end = d.outputs_for(n_in)
    m = np.arange(state.n_out, m_end, dtype=np.int64)
    out: NDArray[np.float64] = np.zeros((state.channels, 0))
    if m.size:
        # Output m is inputs i - K + 1 .. i (i = m down // up) against its phase's taps, newest
        # first: the window of xx that starts at i - state.n_in, against the taps reversed.
        windows = sliding_window_view(xx, k, axis=1)[:, (m * d.down) // d.up - state.n_in]
        out = np.einsum("cmk,mk->cm", windows, d.phases[(m * d.down) % d.up, ::-1])
    hist = np.ascontiguousarray(xx[:, xx.shape[1] - (k - 1) :]) if k > 1 else np.zeros((state.channels, 0))
    hist.setflags(write=False)
    return out, replace(state, history=hist, n_in=n_in, n_out=m_end)


@dataclass(frozen=True, eq=False)
class DifferenceState:
    """The previous sample per channel of a backward difference at rate ``fs`` [Hz]."""

    last: NDArray[np.float64] | None
    fs: float


def difference_start(fs: float) -> DifferenceState:
    """The state before the first block; the first output is 0 (the signal starts at rest)."""
    if not (math.isfinite(fs) and fs > 0):
        raise ParameterError("difference rate fs", fs, "a finite number > 0 Hz")
    return DifferenceState(None, float(fs))


def difference_step(state: DifferenceState, block: ArrayLike) -> tuple[NDArray[np.float64], DifferenceState]:
    """``out[k] = (x[k] - x[k-1]) fs`` across blocks (the first sample of a stream gives 0).

    Parameters
    ----------
    state : DifferenceState
        From :func:`difference_start` or the previous step.
    block : array_like
        Samples, shape ``(channels, n)`` or ``(n,)`` [unit]; ``n >= 1``.

    Returns
    -------
    out : ndarray
        The derivative, same shape as ``block`` [unit/s]; half a sample late (backward).
    state : DifferenceState
    """
    x = np.asarray(block, dtype=float)
    if x.shape[-1] == 0:
        return x.copy(), state
    prev = x[..., :1] if state.last is None else state.last
    if prev.shape != x[..., :1].shape:
        raise ParameterError("difference block shape", x.shape, f"{prev.shape[:-1]} channels, like the first block")
    out: NDArray[np.float64] = np.diff(x, axis=-1, prepend=prev) * state.fs
    last = x[..., -1:].copy()
    last.setflags(write=False)
    return out, replace(state, last=last)
