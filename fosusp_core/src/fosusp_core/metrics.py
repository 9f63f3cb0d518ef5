"""Performance metrics of measured or simulated signals.

Time-domain indices (:func:`rms`, :func:`peak_to_peak`), one-sided spectra (:func:`welch_psd`),
H1 transmissibility with coherence (:func:`transmissibility_h1`), octave-band comparison of a
spectrum with a target (:func:`octave_band_ratio`) and percentage improvement of suspensions
over a reference (:func:`improvement`, :class:`ImprovementTable`).

Spectra are one-sided densities [unit^2/Hz]: the variance of a signal is the integral of its
PSD from 0 to ``fs / 2``. A record with holes gives its spectra over the contiguous stretches
between them (``stretches=``, :func:`fosusp_core.stretches.contiguous_stretches`): each segment
lies within one stretch, and the segments of all stretches average as one record's would.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.stretches import Stretches

__all__ = [
    "rms",
    "peak_to_peak",
    "default_nperseg",
    "spectral_stretches",
    "welch_psd",
    "Transmissibility",
    "transmissibility_h1",
    "octave_band_ratio",
    "improvement",
    "ImprovementTable",
]


def _signal(name: str, x: ArrayLike, *, min_len: int = 1) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ParameterError(name, f"array of shape {a.shape}", "a 1-D array")
    if a.size < min_len:
        raise ParameterError(name, f"{a.size} sample(s)", f"at least {min_len} samples")
    if not np.all(np.isfinite(a)):
        bad = int(np.flatnonzero(~np.isfinite(a))[0])
        raise ParameterError(f"{name}[{bad}]", float(a[bad]), "finite")
    return a


def _rate(fs: float) -> float:
    if not (isinstance(fs, (int, float, np.integer, np.floating)) and math.isfinite(fs) and fs > 0):
        raise ParameterError("fs", fs, "a finite number > 0 Hz")
    return float(fs)


def rms(x: ArrayLike) -> float:
    """Root mean square of a 1-D signal, in the signal's unit.

    Examples
    --------
    >>> t = np.arange(1000) / 1000.0
    >>> round(rms(2.0 * np.sin(2 * np.pi * 5 * t)), 6)  # A / sqrt(2)
    1.414214
    """
    a = _signal("x", x)
    return float(np.sqrt(np.mean(a * a)))


def peak_to_peak(x: ArrayLike) -> float:
    """Largest minus smallest value of a 1-D signal, in the signal's unit.

    Examples
    --------
    >>> peak_to_peak([0.0, 0.3, -0.2, 0.1])
    0.5
    """
    a = _signal("x", x)
    return float(a.max() - a.min())


def default_nperseg(n: int, fs: float) -> int:
    """Welch segment length used when none is given [samples].

    A power of two of about 32 s of data (0.03 Hz resolution, enough for the road band that
    starts near 0.5 Hz), shortened so that at least ~16 segments average, never below 256
    samples (or ``n``, for a shorter record). A short record that holds at least four half-
    overlapping segments of 2 s gets those (0.5 Hz bins): 16 segments of one 6 s run would be
    4 Hz bins, which hide the body mode near 1 Hz.

    Examples
    --------
    >>> default_nperseg(1_200_000, 1000.0), default_nperseg(60_000, 1000.0), default_nperseg(100, 1000.0)
    (16384, 2048, 100)
    >>> default_nperseg(6000, 1000.0), default_nperseg(4000, 1000.0)
    (2048, 256)
    """
    target = min(n / 16.0, 32.0 * fs)
    seg = 2 ** math.floor(math.log2(target)) if target >= 1 else 1
    fine = 2 ** math.ceil(math.log2(fs / FINE_RESOLUTION_HZ)) if fs > 0 else 0
    if seg < fine and n >= 2.5 * fine:  # four segments at 50 % overlap
        seg = fine
    return int(min(n, max(seg, 256)))


FINE_RESOLUTION_HZ = 0.5
"""The bin width :func:`default_nperseg` gives a short record that holds four such segments [Hz]."""


def _nperseg(nperseg: int | None, n: int, fs: float) -> int:
    if nperseg is None:
        return default_nperseg(n, fs)
    if isinstance(nperseg, bool) or not isinstance(nperseg, (int, np.integer)) or not 2 <= nperseg <= n:
        raise ParameterError("nperseg", nperseg, f"an integer in 2 .. {n} (the record length)")
    return int(nperseg)


def spectral_stretches(stretches: Stretches, fs: float, *, nperseg: int | None = None) -> tuple[int, Stretches]:
    """The segment length and the stretches that Welch's method over a record with holes uses.

    The segments are those the record would get whole (:func:`default_nperseg` of its span,
    unless given); a stretch shorter than one segment is left out.

    Parameters
    ----------
    stretches : Stretches
        The record's contiguous stretches (:func:`fosusp_core.stretches.contiguous_stretches`).
    fs : float
        Sampling rate [Hz], > 0.
    nperseg : int or None
        Segment length [samples], 2 .. the record's span; ``None`` uses :func:`default_nperseg`
        of the span.

    Returns
    -------
    nperseg : int
        Segment length [samples].
    used : Stretches
        The stretches that hold one segment or more.

    Raises
    ------
    ParameterError
        For a bad rate or segment length, or when no stretch holds a segment.

    Examples
    --------
    >>> from fosusp_core.stretches import contiguous_stretches
    >>> t = np.delete(np.arange(6000) / 1000.0, np.r_[1000:1010, 3500:3600])  # two holes
    >>> seg, used = spectral_stretches(contiguous_stretches(t, 1000.0), 1000.0)
    >>> seg, used.bounds  # the first second is shorter than a segment
    (2048, ((1000, 3490), (3490, 5890)))
    """
    rate = _rate(fs)
    if stretches.span < 2:
        raise ParameterError("stretches", f"a span of {stretches.span} sample(s)", "a record of 2 samples or more")
    seg = _nperseg(nperseg, stretches.span, rate)
    used = stretches.at_least(seg)
    if not used.bounds:
        longest = max((stop - start for start, stop in stretches.bounds), default=0)
        raise ParameterError(
            "stretches",
            f"{len(stretches.bounds)} stretch(es), the longest of {longest} samples",
            f"at least one stretch of one Welch segment (nperseg = {seg} samples) or more",
        )
    return seg, used


def _of_record(stretches: Stretches, n: int) -> Stretches:
    if stretches.size != n:
        raise ParameterError("stretches", f"stretches of a {stretches.size}-sample record", f"those of x ({n} samples)")
    return stretches


def _over_stretches(
    used: Stretches, seg: int, spectra: Callable[[slice], tuple[NDArray[Any], ...]]
) -> list[NDArray[Any]]:
    """``[f, *spectra]`` of each stretch, averaged with each weighted by its count of segments: the
    mean of every segment's periodogram, as Welch's method takes it within one record."""
    counts = [(stop - start - seg // 2) // (seg - seg // 2) for start, stop in used.bounds]  # as scipy takes them
    out: list[NDArray[Any]] = []
    for (start, stop), k in zip(used.bounds, counts):
        f, *parts = (np.asarray(p) for p in spectra(slice(start, stop)))
        w = k / sum(counts)  # 1.0 for one stretch: the result is that of a contiguous record
        out = [f, *(w * p for p in parts)] if not out else [f, *(o + w * p for o, p in zip(out[1:], parts))]
    return out


def welch_psd(
    x: ArrayLike,
    fs: float,
    *,
    nperseg: int | None = None,
    window: str = "hann",
    detrend: str = "constant",
    stretches: Stretches | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-sided PSD by Welch's method (50 % overlap).

    Parameters
    ----------
    x : array_like
        Signal, 1-D, uniformly sampled.
    fs : float
        Sampling rate [Hz], > 0.
    nperseg : int or None
        Segment length [samples]; ``None`` uses :func:`default_nperseg` (of the record's span,
        with ``stretches``).
    window : str
        Window name for :func:`scipy.signal.get_window`.
    detrend : str
        ``"constant"`` (remove each segment's mean), ``"linear"`` or ``"none"``.
    stretches : Stretches or None
        The contiguous stretches of ``x`` (:func:`fosusp_core.stretches.contiguous_stretches`):
        the segments of every stretch that holds one (:func:`spectral_stretches`) average,
        none across a hole. ``None``: ``x`` is one contiguous record.

    Returns
    -------
    f : ndarray
        Frequencies [Hz], 0 .. fs / 2.
    pxx : ndarray
        PSD [unit^2/Hz], one-sided: its integral over ``f`` is the variance.

    Raises
    ------
    ParameterError
        For a bad signal, rate or segment length, ``stretches`` of another record, or no
        stretch that holds a segment.

    Examples
    --------
    >>> x = np.random.default_rng(0).normal(0.0, 0.1, 200_000)
    >>> f, p = welch_psd(x, 1000.0)
    >>> round(float(np.mean(p[1:-1])) * 1000.0 / 2.0, 3)  # white: level = 2 sigma^2 / fs
    0.01
    """
    a = _signal("x", x, min_len=2)
    rate = _rate(fs)
    from scipy import signal  # type: ignore[import-untyped]  # imported when used: 1 s

    trend = False if detrend == "none" else detrend
    if stretches is None:
        seg = _nperseg(nperseg, a.size, rate)
        f, p = signal.welch(a, rate, window=window, nperseg=seg, detrend=trend)
    else:
        seg, used = spectral_stretches(_of_record(stretches, a.size), rate, nperseg=nperseg)
        f, p = _over_stretches(used, seg, lambda s: signal.welch(a[s], rate, window=window, nperseg=seg, detrend=trend))
    return np.asarray(f, dtype=float), np.asarray(p, dtype=float)


@dataclass(frozen=True, eq=False)
class Transmissibility:
    """An estimated frequency response output/input with its coherence.

    Parameters
    ----------
    f : ndarray
        Frequencies [Hz].
    h : ndarray
        Complex response [output unit per input unit].
    coherence : ndarray
        Magnitude-squared coherence, 0 .. 1: where it is near 1 the output is linear in the
        input and ``h`` is trustworthy.
    """

    f: NDArray[np.float64]
    h: NDArray[np.complex128]
    coherence: NDArray[np.float64]

    @property
    def gain(self) -> NDArray[np.float64]:
        """``|h|`` [output unit per input unit]."""
        out: NDArray[np.float64] = np.abs(self.h)
        return out

    @property
    def phase(self) -> NDArray[np.float64]:
        """Phase of ``h`` [rad], unwrapped along ``f``."""
        out: NDArray[np.float64] = np.unwrap(np.angle(self.h))
        return out


def transmissibility_h1(
    x: ArrayLike,
    y: ArrayLike,
    fs: float,
    *,
    nperseg: int | None = None,
    window: str = "hann",
    stretches: Stretches | None = None,
) -> Transmissibility:
    """H1 estimate ``H = Pxy / Pxx`` of the response from input ``x`` to output ``y``.

    H1 is unbiased by noise on the output; noise on the input biases it low (then the
    coherence drops too).

    Parameters
    ----------
    x, y : array_like
        Input and output, 1-D, same length, sampled together at ``fs``.
    fs : float
        Sampling rate [Hz], > 0.
    nperseg : int or None
        Segment length [samples]; ``None`` uses :func:`default_nperseg` (of the record's span,
        with ``stretches``).
    window : str
        Window name for :func:`scipy.signal.get_window`.
    stretches : Stretches or None
        The contiguous stretches of the record (as for :func:`welch_psd`): the three spectra
        average over the segments of every stretch that holds one. ``None``: one contiguous
        record.

    Returns
    -------
    Transmissibility
        ``f`` [Hz], complex ``h``, coherence ``|Pxy|^2 / (Pxx Pyy)``. Bins where the input has
        no power give ``h = nan`` and coherence 0.

    Raises
    ------
    ParameterError
        For bad signals (or of unequal length), rate or segment length, ``stretches`` of another
        record, or no stretch that holds a segment.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> x = rng.standard_normal(100_000)
    >>> tr = transmissibility_h1(x, 3.0 * x, 1000.0)
    >>> round(float(np.median(tr.gain)), 6), round(float(np.min(tr.coherence[1:])), 6)
    (3.0, 1.0)
    """
    a = _signal("x", x, min_len=2)
    b = _signal("y", y, min_len=2)
    if a.size != b.size:
        raise ParameterError("y", f"{b.size} samples", f"as many samples as x ({a.size})")
    rate = _rate(fs)
    from scipy import signal  # imported when used

    def spectra(s: slice, seg: int) -> tuple[NDArray[Any], ...]:
        kw = {"fs": rate, "window": window, "nperseg": seg}
        f, pxx = signal.welch(a[s], **kw)
        _, pyy = signal.welch(b[s], **kw)
        _, pxy = signal.csd(a[s], b[s], **kw)  # conj(X) Y
        return f, pxx, pyy, pxy

    if stretches is None:
        f, pxx, pyy, pxy = spectra(slice(None), _nperseg(nperseg, a.size, rate))
    else:
        seg, used = spectral_stretches(_of_record(stretches, a.size), rate, nperseg=nperseg)
        f, pxx, pyy, pxy = _over_stretches(used, seg, lambda s: spectra(s, seg))
    # The same estimator as scipy.signal.coherence, sharing the three spectra instead of
    # recomputing them.
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.where(pxx > 0, pxy / pxx, np.nan)
        coh = np.where((pxx > 0) & (pyy > 0), np.abs(pxy) ** 2 / (pxx * pyy), 0.0)
    return Transmissibility(np.asarray(f, dtype=float), np.asarray(h, dtype=complex), np.asarray(coh, dtype=float))


def octave_band_ratio(
    f: ArrayLike,
    measured: ArrayLike,
    target_fn: Callable[[NDArray[np.float64]], ArrayLike],
    f_lo: float,
    f_hi: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Band-averaged ``measured / target`` per octave band from ``f_lo`` to ``f_hi``.

    Bands are ``[f_lo 2^k, f_lo 2^(k+1))``; the last one ends at ``f_hi`` (and includes it),
    so it may be narrower than an octave. In each band the ratio is that of the band powers,
    ``sum(measured df) / sum(target df)``, which averages out the scatter of single bins.

    Parameters
    ----------
    f : array_like
        Increasing frequencies [Hz] of ``measured``.
    measured : array_like
        A spectrum (e.g. a PSD from :func:`welch_psd`) at ``f``.
    target_fn : callable
        ``target_fn(f) -> target`` at the same frequencies, same unit as ``measured``.
    f_lo, f_hi : float
        Band limits [Hz], ``0 < f_lo < f_hi``.

    Returns
    -------
    centres : ndarray
        Geometric centre of each band [Hz].
    ratios : ndarray
        ``measured / target`` per band (1 = match).

    Raises
    ------
    ParameterError
        For bad limits or a band that holds no frequency of ``f`` (spectrum too coarse).

    Examples
    --------
    >>> f = np.linspace(0.0, 20.0, 2001)
    >>> c, r = octave_band_ratio(f, 2.0 / (1.0 + f**2), lambda g: 1.0 / (1.0 + g**2), 0.5, 15.0)
    >>> np.round(c, 2).tolist(), np.round(r, 6).tolist()
    ([0.71, 1.41, 2.83, 5.66, 10.95], [2.0, 2.0, 2.0, 2.0, 2.0])
    """
    fa = _signal("f", f, min_len=2)
    m = _signal("measured", measured, min_len=2)
    if m.size != fa.size:
        raise ParameterError("measured", f"{m.size} values", f"as many values as f ({fa.size})")
    if not np.all(np.diff(fa) > 0):
        raise ParameterError("f", "a non-increasing array", "strictly increasing frequencies [Hz]")
    lo, hi = float(f_lo), float(f_hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ParameterError("band", (f_lo, f_hi), "0 < f_lo < f_hi Hz, finite")
    octaves = math.log2(hi / lo)
    count = max(1, math.ceil(octaves - 1e-9))
    edges = lo * 2.0 ** np.arange(count + 1)
    edges[-1] = hi
    target = np.broadcast_to(np.asarray(target_fn(fa), dtype=float), fa.shape)
    width = np.gradient(fa)
    centres = np.sqrt(edges[:-1] * edges[1:])
    ratios = np.empty(count)
    for i in range(count):
        upper = fa <= edges[i + 1] if i == count - 1 else fa < edges[i + 1]
        sel = (fa >= edges[i]) & upper
        if not np.any(sel):
            raise ParameterError(
                "f", f"no frequency in [{edges[i]:g}, {edges[i + 1]:g}] Hz", "a finer spectrum (longer segments)"
            )
        ratios[i] = np.sum(m[sel] * width[sel]) / np.sum(target[sel] * width[sel])
    return centres, ratios


def _check_values(values: Mapping[str, Mapping[str, float]], reference: str) -> tuple[str, ...]:
    if reference not in values:
        raise ParameterError("reference", reference, "one of " + ", ".join(repr(k) for k in values))
    ref = values[reference]
    indices = tuple(ref)
    if not indices:
        raise ParameterError(f"values[{reference!r}]", dict(ref), "at least one index")
    for name, row in values.items():
        if set(row) != set(indices):
            raise ParameterError(f"values[{name!r}]", sorted(row), f"the indices of the reference: {sorted(indices)}")
        for index, v in row.items():
            if not math.isfinite(float(v)):
                raise ParameterError(f"values[{name!r}][{index!r}]", v, "finite")
    for index, v in ref.items():
        if not float(v) > 0:
            raise ParameterError(f"values[{reference!r}][{index!r}]", v, "> 0 (indices are magnitudes)")
    return indices


def improvement(values: Mapping[str, Mapping[str, float]], reference: str) -> dict[str, dict[str, float]]:
    """Percentage change of every index of every suspension against a reference.

    ``(x - ref) / ref * 100`` per index: negative means the index dropped, i.e. better for
    RMS and peak-to-peak indices.

    Parameters
    ----------
    values : mapping
        ``{suspension: {index: value}}``, every suspension with the same indices; the
        reference's values > 0.
    reference : str
        The suspension to compare against (e.g. the passive strut).

    Returns
    -------
    dict
        ``{suspension: {index: percent}}`` for every suspension except the reference.

    Examples
    --------
    >>> v = {"passive": {"body_acc": 1.0, "tyre_load": 800.0}, "ISD": {"body_acc": 0.75, "tyre_load": 840.0}}
    >>> improvement(v, "passive")
    {'ISD': {'body_acc': -25.0, 'tyre_load': 5.0}}
    """
    indices = _check_values(values, reference)
    ref = values[reference]
    return {
        name: {i: (float(row[i]) - float(ref[i])) / float(ref[i]) * 100.0 for i in indices}
        for name, row in values.items()
        if name != reference
    }


@dataclass(frozen=True, eq=False)
class ImprovementTable:
    """Values of each suspension with their percentage change against a reference.

    Parameters
    ----------
    reference : str
        Name of the reference suspension.
    indices : tuple of str
        Column order.
    values : mapping
        ``{suspension: {index: value}}`` including the reference.
    percent : mapping
        ``{suspension: {index: percent}}`` from :func:`improvement` (reference excluded).

    Examples
    --------
    >>> v = {"passive": {"body_acc": 1.25}, "ISD": {"body_acc": 1.0}}
    >>> print(ImprovementTable.from_values(v, "passive"))
    suspension  body_acc
    passive     1.25 (ref)
    ISD         1 (-20.0 %)
    """

    reference: str
    indices: tuple[str, ...]
    values: Mapping[str, Mapping[str, float]]
    percent: Mapping[str, Mapping[str, float]]

    @classmethod
    def from_values(cls, values: Mapping[str, Mapping[str, float]], reference: str) -> ImprovementTable:
        """Build the table from ``{suspension: {index: value}}`` (see :func:`improvement`)."""
        pct = improvement(values, reference)
        indices = tuple(values[reference])
        vals = {name: {i: float(row[i]) for i in indices} for name, row in values.items()}
        return cls(reference, indices, vals, pct)

    def rows(self, *, digits: int = 4) -> list[str]:
        """Text rows: a header, then one row per suspension (reference first).

        Cells are values with ``digits`` significant digits, followed by ``(ref)`` or the
        signed percentage change.
        """
        names = [self.reference, *(n for n in self.values if n != self.reference)]
        cells = [["suspension", *self.indices]]
        for name in names:
            row = [name]
            for i in self.indices:
                v = f"{self.values[name][i]:.{digits}g}"
                row.append(f"{v} (ref)" if name == self.reference else f"{v} ({self.percent[name][i]:+.1f} %)")
            cells.append(row)
        widths = [max(len(r[c]) for r in cells) for c in range(len(cells[0]))]
        return ["  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip() for r in cells]

    def __str__(self) -> str:
        return "\n".join(self.rows())
