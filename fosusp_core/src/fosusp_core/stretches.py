"""The contiguous stretches of a sampled record: where its samples follow each other at its rate.

A record that lost samples (a bag recovered from a damaged chunk, a lost DAQ block) keeps its
time stamps: where they jump, the samples each side of the jump are no neighbours. A spectrum,
a filter or a model run across the jump treats them as neighbours and comes out wrong with
nothing to show it; :func:`contiguous_stretches` finds the stretches between the jumps, so that
such a computation runs over each stretch on its own (:func:`fosusp_core.metrics.welch_psd`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["STEP_PERIODS", "Stretches", "contiguous_stretches"]

STEP_PERIODS = (0.5, 1.5)
"""Steps between neighbouring stamps that continue a stretch [sample periods]: a longer one is
a hole (samples lost), a shorter one a repeat or a step back (a block written twice)."""


@dataclass(frozen=True)
class Stretches:
    """The contiguous stretches of a sampled record.

    Attributes
    ----------
    bounds : tuple of (int, int)
        ``(start, stop)`` of each stretch, in order: indices into the record's arrays, ``stop``
        exclusive.
    size : int
        Samples in the record: the length of the arrays ``bounds`` index.
    span : int
        Samples the record would hold from the first sample of its first stretch to the last of
        its last one had it lost none (0 without a stretch).
    """

    bounds: tuple[tuple[int, int], ...]
    size: int
    span: int

    @property
    def held(self) -> int:
        """Samples in the stretches."""
        return sum(stop - start for start, stop in self.bounds)

    def at_least(self, n: int) -> Stretches:
        """The stretches that hold ``n`` samples or more (``size`` and ``span`` unchanged)."""
        return Stretches(tuple(b for b in self.bounds if b[1] - b[0] >= n), self.size, self.span)


def contiguous_stretches(t: ArrayLike, fs: float, *, mask: ArrayLike | None = None) -> Stretches:
    """The stretches of a record where each sample follows the one before by one sample period.

    A step between neighbouring stamps outside :data:`STEP_PERIODS` (a hole, or a repeat) ends a
    stretch; so does a sample left out by ``mask``.

    Parameters
    ----------
    t : array_like
        Time stamp of each sample [s], 1-D.
    fs : float
        Sampling rate [Hz], finite, > 0.
    mask : array_like of bool or None
        Which samples to take (e.g. the evaluated window, ramps left out), as long as ``t``;
        ``None`` takes every sample.

    Returns
    -------
    Stretches
        The stretches in order; none when ``mask`` takes no sample. ``span`` counts from the
        first sample taken to the last one.

    Raises
    ------
    ParameterError
        For ``t`` not 1-D or not finite, a bad ``fs``, or a ``mask`` of another length.

    Examples
    --------
    >>> t = np.delete(np.arange(10) / 100.0, [4, 5])  # samples 4 and 5 lost
    >>> s = contiguous_stretches(t, 100.0)
    >>> s.bounds, s.held, s.span
    (((0, 4), (4, 8)), 8, 10)
    >>> contiguous_stretches(t, 100.0, mask=t < 0.085).bounds  # the last sample left out
    ((0, 4), (4, 7))
    """
    stamps = np.asarray(t, dtype=float)
    if stamps.ndim != 1 or not np.all(np.isfinite(stamps)):
        raise ParameterError("t", f"an array of shape {stamps.shape}", "a 1-D array of finite stamps [s]")
    if not (isinstance(fs, (int, float, np.integer, np.floating)) and math.isfinite(fs) and fs > 0):
        raise ParameterError("fs", fs, "a finite number > 0 Hz")
    take = np.ones(stamps.size, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    if take.shape != stamps.shape:
        raise ParameterError("mask", f"{take.size} values", f"one per stamp of t ({stamps.size})")
    step = np.diff(stamps) * float(fs)
    joined = take[:-1] & take[1:] & (step > STEP_PERIODS[0]) & (step < STEP_PERIODS[1])
    edges = np.diff(np.concatenate([[False], take, [False]]).astype(np.int8))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    breaks = np.flatnonzero(take[:-1] & take[1:] & ~joined) + 1  # within a run of taken samples
    starts = np.sort(np.concatenate([starts, breaks]))
    stops = np.sort(np.concatenate([stops, breaks]))
    bounds = tuple((int(a), int(b)) for a, b in zip(starts, stops))
    span = round((stamps[stops[-1] - 1] - stamps[starts[0]]) * float(fs)) + 1 if bounds else 0
    return Stretches(bounds, int(stamps.size), int(span))
