"""The AO displacement command of the NI-DAQmx backend, as pure steps with explicit state.

An NI 9263 holds its last value while no task runs, and a new task starts from whatever it
holds. The actuator therefore sees one continuous command across every start, stop, e-stop,
deactivation and activation, and every step of it must stay within the actuator's velocity and
acceleration limits. The backend keeps it so with a :class:`Guard`: every sample it writes goes
through :func:`guard_step` (commands) or :func:`guard_extend` (its own holds and stops), which
knows the last two samples written:

- a command reachable from the last two within the limits is passed on unchanged (a checked
  plan's next sample always is);
- a stream that starts away from where the AO rests (a run from 0 m after a stop that came to
  rest elsewhere, or after a restart at rest away from zero) is led in by a rest-to-rest ramp
  (:func:`move_samples`) to its first command, within half of each limit;
- anything else (a jump while moving, a stream that does not start at rest, a command beyond the
  stroke) is refused: the backend stops smoothly and reports it.

Velocity and acceleration are the backward differences the actuator sees
(:func:`fosusp_core.actuation.finite_differences`).

The AO and the AI need not share a clock. With an NI 9234 in the AI task, its own timebase
(13.1072 MHz ±50 ppm) clocks the AI; 1 kHz cannot be divided from it, so the NI 9263 runs from
the chassis timebase, and the two drift apart by up to ~100 ppm. Counting samples, which assumes
one clock, lets that eat or grow the AO's lead (150 samples) in tens of minutes. So:

- :class:`Clocks` follows both counts as NI-DAQmx gives them (the master AI task's
  ``total_samp_per_chan_acquired``, in bench samples, and the AO's
  ``total_samp_per_chan_generated``) and measures the AO clock against the AI's
  (:attr:`Clocks.drift_ppm`), from the differences since its first reading, so a constant
  offset between the two reads cancels;
- the lead is what the AO holds written but not generated (``written - generated``), so holds at
  rest top it up on the AO's own clock;
- while commands stream, :func:`warp_step` resamples them (linear interpolation, one sample
  per ``step`` commands) onto the AO's clock: commands paced by the AI leave the AO as fast as
  they arrive, and the lead stays put. With equal clocks ``step`` is exactly 1 and the commands
  pass bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from fosusp_core.actuation import ActuatorLimits
    from numpy.typing import NDArray

__all__ = [
    "HOLD_FRACTION",
    "RAMP_SHARE",
    "MAX_WARP_PPM",
    "Guard",
    "guard_start",
    "is_moving",
    "move_samples",
    "guard_step",
    "guard_extend",
    "Clocks",
    "clocks_start",
    "clocks_observe",
    "Warp",
    "warp_start",
    "warp_step",
]

HOLD_FRACTION = 0.01
"""A command is at rest when its velocity step is at most this share of ``a_max dt`` (so holding
it adds at most 1 % of the acceleration limit)."""
RAMP_SHARE = 0.5
"""Share of the velocity and acceleration limits a lead-in ramp uses: it is a move nobody planned
(the actuator returns to where a run starts), so it stays well inside them."""
MAX_WARP_PPM = 500.0
"""Largest clock mismatch the AO stream is resampled for [ppm]: ten times the two clocks'
specified ±50 ppm; beyond it something else is wrong, and the lead shows it."""
_TOLERANCE = 1e-9  # relative slack for rounding in the limit checks


@dataclass(frozen=True)
class Guard:
    """The last two displacement samples written to the AO [m], and whether a ramp led in the stream.

    Attributes
    ----------
    z_prev, z_last : float
        The sample before the last one and the last one [m].
    ramped : bool
        A lead-in ramp was just played: the next command must follow it from rest.
    """

    z_prev: float
    z_last: float
    ramped: bool = False


def guard_start(z_held: float) -> Guard:
    """The guard of an AO at rest holding ``z_held`` [m]."""
    return Guard(float(z_held), float(z_held))


def is_moving(guard: Guard, fs: float, limits: ActuatorLimits) -> bool:
    """Whether the last samples move (holding them would step the acceleration noticeably)."""
    v = (guard.z_last - guard.z_prev) * fs
    return abs(v) * fs > HOLD_FRACTION * limits.acceleration


def move_samples(z0: float, z1: float, fs: float, limits: ActuatorLimits) -> NDArray[np.float64]:
    """A rest-to-rest move from ``z0`` to ``z1`` [m] at ``fs`` [Hz], ending on ``z1``.

    A raised cosine ``z0 + d (1 - cos(pi t / T)) / 2``: its peak velocity ``pi |d| / (2 T)`` and
    peak acceleration ``pi^2 |d| / (2 T^2)`` stay within :data:`RAMP_SHARE` of the limits, and so
    do its backward differences (each at most the peak it samples), from rest and into rest.
    """
    d = float(z1) - float(z0)
    v = RAMP_SHARE * limits.velocity
    a = RAMP_SHARE * limits.acceleration
    duration = max(math.pi * abs(d) / (2 * v), math.pi * math.sqrt(abs(d) / (2 * a)))
    n = max(1, math.ceil(duration * fs))
    k = np.arange(1, n + 1)
    out: NDArray[np.float64] = z0 + d * (1 - np.cos(np.pi * k / n)) / 2
    out[-1] = z1
    return out


def _first_unreachable(z_prev: float, z_last: float, z: NDArray[np.float64], fs: float, lim: ActuatorLimits) -> int:
    """Index of the first sample of ``z`` not reachable from the ones before, or ``z.size``."""
    zz = np.concatenate(([z_prev, z_last], z))
    v = np.diff(zz) * fs
    a = np.diff(v) * fs
    bad = (np.abs(v[1:]) > lim.velocity * (1 + _TOLERANCE)) | (np.abs(a) > lim.acceleration * (1 + _TOLERANCE))
    return int(np.argmax(bad)) if np.any(bad) else int(z.size)


def _as_output(z: NDArray[np.float64], last: float, stroke: float) -> NDArray[np.float64]:
    """What the output stage makes of ``z`` [m]: a non-finite sample holds the one before, clipped to the stroke."""
    raw = np.asarray(z, dtype=float)
    bad = ~np.isfinite(raw)
    out: NDArray[np.float64] = np.clip(raw, -stroke, stroke)
    if np.any(bad):
        for k in np.flatnonzero(bad):
            out[k] = out[k - 1] if k > 0 else last
    return out


def guard_step(
    guard: Guard, z: NDArray[np.float64], fs: float, limits: ActuatorLimits
) -> tuple[NDArray[np.float64], NDArray[np.int64], Guard, str]:
    """Pass commands on, lead a stream in from rest, or refuse (see the module notes).

    Parameters
    ----------
    guard : Guard
        From :func:`guard_start` or the previous step.
    z : ndarray
        Displacement commands [m], in order.
    fs : float
        AO rate [Hz].
    limits : ActuatorLimits
        The actuator's limits.

    Returns
    -------
    out : ndarray
        The samples to write [m]: the commands passed, each ramp before the command it leads to.
        Non-finite commands are passed as they are (the output stage holds the sample before and
        counts them); the guard follows what the output stage makes of them.
    source : ndarray of int
        For each sample of ``out``, the index in ``z`` of the command it is or leads to (so the
        drive current of that command goes with it); nondecreasing.
    guard : Guard
        After the samples of ``out``.
    refused : str
        Empty if every command was taken; else why the command at ``source[-1] + 1`` (or the
        first) was refused, one line. Nothing after it is taken.
    """
    raw = np.asarray(z, dtype=float)
    seen = _as_output(raw, guard.z_last, limits.stroke)
    outs: list[NDArray[np.float64]] = []
    sources: list[NDArray[np.int64]] = []
    k = 0
    while k < raw.size:
        n = _first_unreachable(guard.z_prev, guard.z_last, seen[k:], fs, limits)
        if n:
            outs.append(raw[k : k + n])
            sources.append(np.arange(k, k + n, dtype=np.int64))
            last2 = np.concatenate(([guard.z_prev, guard.z_last], seen[k : k + n]))[-2:]
            guard = Guard(float(last2[0]), float(last2[1]))
            k += n
        if k >= raw.size:
            break
        target = float(seen[k])  # finite: a non-finite command holds, which is always reachable
        if is_moving(guard, fs, limits) or guard.ramped:
            why = "right after a lead-in ramp" if guard.ramped else "while the actuator moved"
            return _done(outs, sources, guard, f"command {k} ({target:+.6g} m) jumps {why}: {_step(guard, target, fs)}")
        if abs(raw[k]) > limits.stroke:
            stroke = f"the stroke limit ±{limits.stroke:g} m"
            return _done(outs, sources, guard, f"command {k} ({raw[k]:+.6g} m) starts a stream beyond {stroke}")
        ramp = move_samples(guard.z_last, target, fs, limits)
        outs.append(ramp)
        sources.append(np.full(ramp.size, k, dtype=np.int64))
        # The ramp ends on the command, so the command is played; the next must follow from rest.
        guard = Guard(float(ramp[-2]) if ramp.size > 1 else guard.z_last, target, ramped=True)
        k += 1
    return _done(outs, sources, guard, "")


def _step(guard: Guard, target: float, fs: float) -> str:
    v = (target - guard.z_last) * fs
    a = (v - (guard.z_last - guard.z_prev) * fs) * fs
    return f"a step of {v:+.4g} m/s, {a:+.4g} m/s^2 from {guard.z_last:+.6g} m"


def _done(
    outs: list[NDArray[np.float64]], sources: list[NDArray[np.int64]], guard: Guard, refused: str
) -> tuple[NDArray[np.float64], NDArray[np.int64], Guard, str]:
    out = np.concatenate(outs) if outs else np.zeros(0)
    src = np.concatenate(sources) if sources else np.zeros(0, dtype=np.int64)
    return out, src, guard, refused


def guard_extend(guard: Guard, z: NDArray[np.float64]) -> Guard:
    """The guard after the backend's own samples ``z`` [m] (holds, stops), which need no check."""
    if z.size == 0:
        return guard
    last2 = np.concatenate(([guard.z_prev, guard.z_last], np.asarray(z, dtype=float)))[-2:]
    return Guard(float(last2[0]), float(last2[1]), guard.ramped)


# ---------------------------------------------------------------------------- the two clocks
@dataclass(frozen=True)
class Clocks:
    """Two sample counts of one instant, followed over a run: the AI's and the AO's.

    Attributes
    ----------
    span : float
        Bench samples between the first reading and the last before :attr:`ratio` is trusted.
    a0, g0 : float
        AI [bench samples] and AO [samples] counts at the first reading (NaN before it).
    a, g : float
        The same at the last reading.
    """

    span: float
    a0: float = math.nan
    g0: float = math.nan
    a: float = 0.0
    g: float = 0.0

    @property
    def measured(self) -> bool:
        """Whether the counts span enough to measure the ratio."""
        return self.a - self.a0 >= self.span

    @property
    def ratio(self) -> float:
        """AO samples per AI sample (1 until measured)."""
        if not self.measured or self.a <= self.a0:
            return 1.0
        return (self.g - self.g0) / (self.a - self.a0)

    @property
    def drift_ppm(self) -> float:
        """How much faster the AO clock runs than the AI's [ppm]; NaN until measured."""
        return (self.ratio - 1.0) * 1e6 if self.measured else math.nan

    @property
    def step(self) -> float:
        """Commands per AO sample for :func:`warp_step`: ``1 / ratio``, within :data:`MAX_WARP_PPM`."""
        limit = MAX_WARP_PPM * 1e-6
        return 1.0 / min(max(self.ratio, 1.0 - limit), 1.0 + limit)


def clocks_start(span: float) -> Clocks:
    """Clocks before the first reading; ``span`` as in :class:`Clocks` [bench samples]."""
    return Clocks(float(span))


def clocks_observe(clocks: Clocks, acquired: float, generated: float) -> Clocks:
    """Take one reading: AI ``acquired`` [bench samples] and AO ``generated`` [samples] since the start."""
    if math.isnan(clocks.a0):
        return Clocks(clocks.span, float(acquired), float(generated), float(acquired), float(generated))
    return Clocks(clocks.span, clocks.a0, clocks.g0, float(acquired), float(generated))


# ---------------------------------------------------------------------------- onto the AO clock
@dataclass(frozen=True)
class Warp:
    """Where the next AO sample falls among the commands.

    Attributes
    ----------
    prev : tuple of float
        The last command taken (displacement [m], current [A]): position 0.
    pos : float
        Position of the next AO sample after ``prev`` [commands], in ``(0, 1 + MAX_WARP_PPM 1e-6]``.
    """

    prev: tuple[float, float]
    pos: float = 1.0


def warp_start(z: float, current: float = 0.0) -> Warp:
    """Before the first command: the AO holds ``z`` [m] at ``current`` [A]."""
    return Warp((float(z), float(current)))


def warp_step(warp: Warp, x: NDArray[np.float64], step: float) -> tuple[NDArray[np.float64], Warp]:
    """The AO samples of commands ``x`` (shape ``(2, n)``: displacement, current), ``step`` commands apart.

    Linear interpolation between consecutive commands; a sample that falls exactly on a command
    is that command, so with ``step == 1`` the output is ``x`` itself. Continuous across calls.
    """
    n = x.shape[1]
    if n == 0:
        return np.zeros((2, 0)), warp
    s = np.concatenate((np.array(warp.prev, dtype=float)[:, None], x), axis=1)
    count = int(math.floor((n - warp.pos) / step + 1e-12)) + 1 if warp.pos <= n else 0
    q = warp.pos + step * np.arange(count)
    i = np.minimum(np.floor(q).astype(np.int64), n)
    f = q - i
    nxt = np.minimum(i + 1, n)
    out: NDArray[np.float64] = s[:, i] + f * (s[:, nxt] - s[:, i])
    last = s[:, n]
    return out, Warp((float(last[0]), float(last[1])), float(warp.pos + step * count - n))
