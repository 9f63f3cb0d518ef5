"""The motor drive's current limit: a streaming clamp that counts every sample it changes.

The drive is never commanded beyond its current limit [A] (the lab's bench file
``outputs.current.limit``, the simulated rig's ``drive.current_limit``). Emulate mode's
currents come from the circuit model sample by sample, so nothing can refuse them ahead of the
run as the actuator's limits refuse a profile (:mod:`fosusp_core.current_forecast` predicts
them from the planned commands, for a warning before the run): the clamp is the last line of
defence. It is counted, so a clamp that ever acts is visible in the run's summary
(:func:`limit_summary`) instead of silent; a run whose current was clamped did not emulate the
designed network over those samples, which ``fosusp validate`` and the campaign report say
(:func:`fosusp_core.records.clamp_note`).

The element is scipy-style: :func:`limit_step` (one sample) and :func:`limit_block` (a block)
take the limit and the state and return the limited current and the next state; both count
alike. A non-finite current is passed on unchanged and not counted: what to do with one is
the caller's (the lab's emulation loop faults, :func:`fosusp_core.emulation_io.loop_step`).

Examples
--------
>>> lim = CurrentLimit(limit=10.0)
>>> i, s = limit_step(lim, limit_start(), 12.5)
>>> i, s.clamps, s.peak
(10.0, 1, 12.5)
>>> i, s = limit_step(lim, s, -3.0)
>>> i, s.samples, s.clamps
(-3.0, 2, 1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CurrentLimit",
    "NO_LIMIT",
    "LimitState",
    "limit_start",
    "limit_step",
    "limit_block",
    "limit_since",
    "limit_summary",
]


@dataclass(frozen=True, kw_only=True)
class CurrentLimit:
    """The largest |current| the drive is commanded.

    Parameters
    ----------
    limit : float
        Current limit [A], > 0; ``math.inf`` is no limit (a drive that is not commanded).

    Raises
    ------
    ParameterError
        For a limit that is not a number > 0.
    """

    limit: float

    def __post_init__(self) -> None:
        v = self.limit
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v) or v <= 0:
            raise ParameterError("current limit", v, "a number > 0 A (inf: no limit)")


NO_LIMIT = CurrentLimit(limit=math.inf)
"""A drive that is not commanded (a built network): nothing is clamped."""


@dataclass(frozen=True)
class LimitState:
    """What the limit has seen so far.

    Attributes
    ----------
    samples : int
        Currents limited [-].
    clamps : int
        Of them, those beyond the limit, clamped to it [-]; 0 on a run the drive could follow.
    peak : float
        Largest finite |current| asked for [A] (before the clamp): the margin to the limit;
        NaN when not known (:func:`limit_since`).
    """

    samples: int = 0
    clamps: int = 0
    peak: float = 0.0


def limit_start() -> LimitState:
    """The state before the first sample."""
    return LimitState()


def limit_step(config: CurrentLimit, state: LimitState, current: float) -> tuple[float, LimitState]:
    """One current [A] through the limit.

    Parameters
    ----------
    config : CurrentLimit
        The limit.
    state : LimitState
        From :func:`limit_start` or the previous call (not modified).
    current : float
        The current asked for [A].

    Returns
    -------
    current : float
        Within ``±limit`` [A] (a non-finite one unchanged).
    state : LimitState
        The next state.
    """
    i = float(current)
    size = abs(i) if math.isfinite(i) else 0.0
    over = size > config.limit
    out = math.copysign(config.limit, i) if over else i
    return out, LimitState(state.samples + 1, state.clamps + int(over), max(state.peak, size))


def limit_block(config: CurrentLimit, state: LimitState, current: ArrayLike) -> tuple[NDArray[np.float64], LimitState]:
    """A block of currents [A] through the limit: :func:`limit_step` on each, at once.

    Parameters
    ----------
    config : CurrentLimit
        The limit.
    state : LimitState
        From :func:`limit_start` or the previous call (not modified).
    current : array_like
        The currents asked for [A], shape ``(n,)``.

    Returns
    -------
    current : ndarray
        Within ``±limit`` [A] (non-finite ones unchanged), shape ``(n,)``.
    state : LimitState
        The next state.
    """
    i = np.atleast_1d(np.asarray(current, dtype=float))
    size = np.abs(i[np.isfinite(i)])
    clamps = int(np.count_nonzero(size > config.limit))
    out: NDArray[np.float64] = np.clip(i, -config.limit, config.limit)
    peak = max(state.peak, float(size.max())) if size.size else state.peak
    return out, LimitState(state.samples + i.size, state.clamps + clamps, peak)


def limit_since(start: LimitState, now: LimitState) -> LimitState:
    """What a limit that runs on across runs (the lab's outputs) saw since ``start``.

    Parameters
    ----------
    start : LimitState
        The state when the run began.
    now : LimitState
        The state now (the same limit, stepped on).

    Returns
    -------
    LimitState
        Samples and clamps since ``start``; the largest current since then when it is known:
        ``now.peak`` when it grew past ``start.peak`` or ``start`` had seen nothing, else NaN.
        ``now`` itself when it has seen fewer samples than ``start`` (the limit was started again).

    Examples
    --------
    >>> limit_since(LimitState(10, 1, 12.0), LimitState(25, 4, 15.0))
    LimitState(samples=15, clamps=3, peak=15.0)
    >>> limit_since(LimitState(10, 1, 12.0), LimitState(25, 1, 12.0)).peak
    nan
    """
    if now.samples < start.samples:  # the limit started again (a new activation): all of it is new
        return now
    peak = now.peak if now.peak > start.peak or start.samples == 0 else math.nan
    return LimitState(now.samples - start.samples, now.clamps - start.clamps, peak)


def limit_summary(config: CurrentLimit, state: LimitState) -> dict[str, Any]:
    """The limit's part of a run summary (:data:`fosusp_core.contract.DRIVE_LIMIT_KEY`).

    Parameters
    ----------
    config : CurrentLimit
        The limit.
    state : LimitState
        Its state at the end of the run.

    Returns
    -------
    dict
        ``limit_A`` (``None`` for no limit), ``clamps``, ``samples`` and ``peak_A`` (``None``
        when not known).

    Examples
    --------
    >>> limit_summary(CurrentLimit(limit=10.0), LimitState(samples=5, clamps=2, peak=12.0))
    {'limit_A': 10.0, 'clamps': 2, 'samples': 5, 'peak_A': 12.0}
    """
    limit = config.limit if math.isfinite(config.limit) else None
    peak = state.peak if math.isfinite(state.peak) else None
    return {"limit_A": limit, "clamps": state.clamps, "samples": state.samples, "peak_A": peak}
