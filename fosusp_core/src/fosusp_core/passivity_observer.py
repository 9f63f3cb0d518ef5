"""A time-domain passivity observer on the emulated port, as a streaming element.

In emulate mode the motor drive makes the strut's motor behave as a virtual network. A
passive network only ever absorbs energy from the strut (less what it stored); a virtual one
behind a late I/O path can deliver energy instead (:mod:`fosusp_core.passivity`). The
observer, after Ryu and Hannaford's time-domain passivity observer, counts the energy the port
has absorbed,

    E[k] = dt * sum_j F[j - d] v[j],

from the force the circuit model commanded ``d`` samples before (the drive applies it that
late: the declared loop delay) and the measured relative velocity ``v`` [m/s] (tension
positive, like ``k (zs - zu)``: a damper absorbs ``c v^2``). It keeps that sum over the run and
over a sliding window. The port has *delivered* ``-E``; once either exceeds the configured
energy the observer trips, and stays tripped until the run restarts: the caller stops the run
and switches the drive off.

Over the run, a passive port never delivers (``E >= 0`` from rest). Within a window it may give
back what it stored before the window: the energy limit must stay above what the network can
store in the run's motion. On the paper's bump at 10 m/s the integer-order ISD gives back
0.014 J within a second (0.018 J within 0.1 s), so the default 1 J leaves a margin of 50.

:func:`observer_step` is a pure ``step(state, input) -> (output, state)`` element, like
:func:`fosusp_core.hil.circuit_step`; :func:`observe` runs a whole record at once and gives the
same numbers.

Examples
--------
>>> cfg = ObserverConfig(fs=1000.0, energy_limit=1.0)
>>> out, state = observer_step(cfg, observer_start(cfg), force=10.0, velocity=-0.5)
>>> round(out.delivered_run, 6)
0.005
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ObserverConfig",
    "ObserverState",
    "ObserverOutput",
    "ObserverTrace",
    "observer_start",
    "observer_step",
    "observe",
]


def _positive(name: str, value: float, unit: str, *, zero_ok: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not zero_ok):
        raise ParameterError(name, value, f"a finite number {'>=' if zero_ok else '>'} 0 {unit}")
    return v


@dataclass(frozen=True, kw_only=True)
class ObserverConfig:
    """What the observer watches and when it trips (given by name: two of them are seconds).

    Parameters
    ----------
    fs : float
        Sample rate [Hz], > 0.
    energy_limit : float
        Energy the port may deliver, over the run or within one window, before the observer
        trips [J], > 0.
    window : float
        Length of the sliding window [s], > 0 (rounded to whole samples, at least one).
    delay : float
        The loop's declared delay between a force command and its action [s], >= 0, whole
        samples: the force of sample ``k - d`` acts with the velocity of sample ``k``.
    """

    fs: float
    energy_limit: float
    window: float = 1.0
    delay: float = 0.0

    def __post_init__(self) -> None:
        _positive("observer fs", self.fs, "Hz")
        _positive("energy_limit", self.energy_limit, "J")
        _positive("observer window", self.window, "s")
        _positive("observer delay", self.delay, "s", zero_ok=True)
        d = self.delay * self.fs
        if abs(d - round(d)) > 1e-6:
            raise ParameterError("observer delay", self.delay, f"a whole number of sample periods (1 / {self.fs:g} Hz)")

    @property
    def delay_samples(self) -> int:
        return round(self.delay * self.fs)

    @property
    def window_samples(self) -> int:
        return max(1, round(self.window * self.fs))


@dataclass(frozen=True, eq=False)
class ObserverState:
    """Where the observer is.

    Attributes
    ----------
    forces : ndarray
        The last ``d`` commanded forces, oldest first [N] (the ones not yet acting).
    powers : ndarray
        Ring of the last window's absorbed energies per sample [J].
    absorbed_run, absorbed_window : float
        Energy absorbed since the start and within the window [J].
    k : int
        Samples seen.
    tripped_at : int
        Sample at which the observer tripped, -1 while it has not.
    """

    forces: NDArray[np.float64]
    powers: NDArray[np.float64]
    absorbed_run: float
    absorbed_window: float
    k: int
    tripped_at: int


@dataclass(frozen=True)
class ObserverOutput:
    """One sample's verdict: energy delivered by the port over the run and the window [J]."""

    delivered_run: float
    delivered_window: float
    tripped: bool


@dataclass(frozen=True, eq=False)
class ObserverTrace:
    """A whole record through the observer: per sample delivered energies [J], the trip sample."""

    delivered_run: NDArray[np.float64]
    delivered_window: NDArray[np.float64]
    tripped_at: int


def observer_start(config: ObserverConfig) -> ObserverState:
    """The observer at the start of a run: no energy, no commands pending."""
    return ObserverState(
        forces=np.zeros(config.delay_samples),
        powers=np.zeros(config.window_samples),
        absorbed_run=0.0,
        absorbed_window=0.0,
        k=0,
        tripped_at=-1,
    )


def observer_step(
    config: ObserverConfig, state: ObserverState, *, force: float, velocity: float
) -> tuple[ObserverOutput, ObserverState]:
    """Account for sample ``k``: the force commanded at ``k`` [N] and the velocity measured at ``k`` [m/s].

    A pure function: ``state`` is not modified.
    """
    d = config.delay_samples
    if d:
        acting = float(state.forces[0])
        forces = np.empty(d)
        forces[:-1], forces[-1] = state.forces[1:], float(force)
    else:
        acting, forces = float(force), state.forces
    e = acting * float(velocity) / config.fs
    slot = state.k % state.powers.size
    powers = state.powers.copy()
    window = state.absorbed_window + e - float(powers[slot])
    powers[slot] = e
    run = state.absorbed_run + e
    tripped_at = state.tripped_at
    if tripped_at < 0 and max(-run, -window) > config.energy_limit:
        tripped_at = state.k
    new = ObserverState(forces, powers, run, window, state.k + 1, tripped_at)
    return ObserverOutput(-run, -window, tripped_at >= 0), new


def observe(config: ObserverConfig, forces: ArrayLike, velocities: ArrayLike) -> ObserverTrace:
    """:func:`observer_step` over a whole record at once (the same numbers, to rounding).

    Parameters
    ----------
    config : ObserverConfig
        The observer.
    forces, velocities : array_like
        Commanded force [N] and measured relative velocity [m/s] per sample, equal lengths.
    """
    f = np.asarray(forces, dtype=float)
    v = np.asarray(velocities, dtype=float)
    if f.ndim != 1 or f.shape != v.shape:
        raise ParameterError("forces, velocities", f"shapes {f.shape}, {v.shape}", "two 1-D arrays of equal length")
    d = config.delay_samples
    acting = np.concatenate([np.zeros(d), f])[: f.size]
    e = acting * v / config.fs
    run = np.cumsum(e)
    w = config.window_samples
    before = np.concatenate([np.zeros(w), run])[: run.size]
    window = run - before
    over = np.flatnonzero(np.maximum(-run, -window) > config.energy_limit)
    return ObserverTrace(-run, -window, int(over[0]) if over.size else -1)
