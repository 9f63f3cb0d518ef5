"""Actuator command planning and safety: limits, cosine ramps, e-stop and watchdog stops.

The actuator is only ever given a *plan* that passed :func:`plan_run`: the road profile
multiplied by a cosine ramp-in and ramp-out window, checked sample by sample against the
stroke, velocity and acceleration limits exactly as it will be emitted (finite differences
of the command samples), and checked again for the worst case of an emergency stop from any
sample. An unsafe profile is refused with the first offending time and value and the peak of
that quantity; nothing is clipped. While the plan streams, :func:`next_command` is a pure ``step(state, event)`` that
switches to a smooth stop when an e-stop or a watchdog event arrives.

The stop is a raised-cosine velocity decay ``v(t) = v0 (1 + cos(pi t / T)) / 2``: velocity is
continuous, the acceleration peaks at ``pi |v0| / (2 T)`` and the travel is ``v0 T / 2``. ``T``
is the shortest time that keeps the acceleration within its limit, never longer than the
configured stop time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import FosuspError, ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ActuatorLimits",
    "UnsafeProfileError",
    "CommandPlan",
    "Command",
    "StreamState",
    "PHASE_IDLE",
    "PHASE_RAMP_IN",
    "PHASE_PROFILE",
    "PHASE_RAMP_OUT",
    "PHASE_STOPPING",
    "PHASE_DONE",
    "cosine_window",
    "finite_differences",
    "check_command",
    "plan_run",
    "stop_duration",
    "stop_samples",
    "limit_margins",
    "start_stream",
    "next_command",
]

PHASE_IDLE, PHASE_RAMP_IN, PHASE_PROFILE, PHASE_RAMP_OUT, PHASE_STOPPING, PHASE_DONE = range(6)
_PHASE_NAMES = ("idle", "ramp-in", "profile", "ramp-out", "stopping", "done")
_MARGIN = 0.98  # plans use 98 % of each limit so finite-difference rounding never crosses one


class UnsafeProfileError(FosuspError, ValueError):
    """A command profile would exceed an actuator limit; nothing was sent.

    The message gives the first offending sample and the peak of the same quantity: the first
    sample over a limit can be a filter's pre-ringing just beyond it while the peak, a unit
    mistake's (a bump of 30 m), is hundreds of times the limit.

    Attributes
    ----------
    quantity : str
        ``"stroke"``, ``"velocity"``, ``"acceleration"`` or ``"e-stop travel"``.
    time : float
        First offending time [s] from the start of the plan.
    value : float
        The offending value [m, m/s or m/s^2].
    limit : float
        The limit it exceeds, same unit.
    unit : str
        ``"m"``, ``"m/s"`` or ``"m/s^2"``.
    peak : float
        The value of largest magnitude of the same quantity over the plan, same unit
        (``value`` when that is not finite; the message then gives no peak).
    peak_time : float
        Its time [s] from the start of the plan.
    """

    def __init__(
        self,
        quantity: str,
        time: float,
        value: float,
        limit: float,
        unit: str,
        *,
        peak: float | None = None,
        peak_time: float | None = None,
    ) -> None:
        self.quantity, self.time, self.value, self.limit, self.unit = quantity, time, value, limit, unit
        self.peak = value if peak is None else peak
        self.peak_time = time if peak_time is None else peak_time
        peaks = f" and peaks at {self.peak:+.6g} {unit} at t = {self.peak_time:.4f} s" if math.isfinite(value) else ""
        super().__init__(
            f"unsafe actuator profile refused: {quantity} {value:+.6g} {unit} at t = {time:.4f} s "
            f"exceeds the limit of ±{limit:.6g} {unit}{peaks}; nothing was sent"
        )


def _refusal(
    quantity: str, values: NDArray[np.float64], k: int, fs: float, limit: float, unit: str, t0: float = 0.0
) -> UnsafeProfileError:
    """The refusal of sample ``k`` of ``values``, with the peak of ``values``."""
    peak = int(np.argmax(np.abs(values)))
    return UnsafeProfileError(
        quantity, t0 + k / fs, float(values[k]), limit, unit, peak=float(values[peak]), peak_time=t0 + peak / fs
    )


@dataclass(frozen=True, kw_only=True)
class ActuatorLimits:
    """Symmetric actuator limits about the mid-stroke rest position.

    Parameters
    ----------
    stroke : float
        Largest allowed |displacement| [m], > 0.
    velocity : float
        Largest allowed |velocity| [m/s], > 0.
    acceleration : float
        Largest allowed |acceleration| [m/s^2], > 0.
    stop_time : float
        Time within which an e-stop or watchdog stop reaches rest [s], > 0.

    Raises
    ------
    ParameterError
        For a non-positive limit, or limits under which a stop from full velocity cannot finish
        within ``stop_time`` (needs ``acceleration >= pi velocity / (2 stop_time)``).
    """

    stroke: float = 0.1
    velocity: float = 0.5
    acceleration: float = 20.0
    stop_time: float = 0.5

    def __post_init__(self) -> None:
        for name, unit in (("stroke", "m"), ("velocity", "m/s"), ("acceleration", "m/s^2"), ("stop_time", "s")):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"actuator limit {name}", v, f"a finite number > 0 {unit}")
        need = math.pi * self.velocity / (2 * self.stop_time * _MARGIN)
        if self.acceleration < need:
            raise ParameterError(
                "actuator limit acceleration",
                self.acceleration,
                f">= {need:.6g} m/s^2 so a stop from {self.velocity:g} m/s ends within {self.stop_time:g} s",
            )


@dataclass(frozen=True, eq=False)
class CommandPlan:
    """A checked command stream: samples at ``fs`` with their derivatives and phases."""

    z: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    phase: NDArray[np.int8]
    fs: float
    limits: ActuatorLimits

    @property
    def duration(self) -> float:
        """Planned length [s]."""
        return self.z.size / self.fs

    def __len__(self) -> int:
        return int(self.z.size)


def cosine_window(n: int, ramp_in: int, ramp_out: int) -> NDArray[np.float64]:
    """Raised-cosine ramp from 0 to 1 over ``ramp_in`` samples and back over ``ramp_out``."""
    w = np.ones(n)
    if ramp_in > 0:
        w[:ramp_in] = 0.5 * (1 - np.cos(np.pi * np.arange(ramp_in) / ramp_in))
    if ramp_out > 0:
        w[n - ramp_out :] = 0.5 * (1 + np.cos(np.pi * (np.arange(1, ramp_out + 1)) / ramp_out))
    return w


def finite_differences(z: ArrayLike, fs: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Velocity and acceleration of a command stream as the actuator sees it.

    Backward differences from rest before the first sample, so the step into the first command
    counts: ``v[k] = (z[k] - z[k-1]) fs``, ``a[k] = (v[k] - v[k-1]) fs``, with ``z[-1] = v[-1] = 0``.
    """
    zz = np.asarray(z, dtype=float)
    v = np.diff(zz, prepend=0.0) * fs
    a = np.diff(v, prepend=0.0) * fs
    return v, a


def check_command(z: ArrayLike, fs: float, limits: ActuatorLimits, *, t0: float = 0.0) -> None:
    """Raise :class:`UnsafeProfileError` at the first sample beyond a limit (with the quantity's peak).

    Parameters
    ----------
    z : array_like
        Command samples [m], starting from rest (a previous sample of 0 m).
    fs : float
        Command rate [Hz].
    limits : ActuatorLimits
        The limits to hold.
    t0 : float
        Time of the first sample [s], for the message.
    """
    zz = np.asarray(z, dtype=float)
    if not np.all(np.isfinite(zz)):
        k = int(np.argmax(~np.isfinite(zz)))
        raise UnsafeProfileError("stroke", t0 + k / fs, float(zz[k]), limits.stroke, "m")  # no peak to give
    v, a = finite_differences(zz, fs)
    for quantity, values, limit, unit in (
        ("stroke", zz, limits.stroke, "m"),
        ("velocity", v, limits.velocity, "m/s"),
        ("acceleration", a, limits.acceleration, "m/s^2"),
    ):
        over = np.abs(values) > limit
        if np.any(over):
            raise _refusal(quantity, values, int(np.argmax(over)), fs, limit, unit, t0)


def stop_duration(v0: float, limits: ActuatorLimits) -> float:
    """Length [s] of the raised-cosine stop from velocity ``v0`` [m/s]."""
    return min(limits.stop_time, max(math.pi * abs(v0) / (2 * limits.acceleration * _MARGIN), 0.02))


def limit_margins(peak_z: float, peak_v: float, peak_a: float, limits: ActuatorLimits) -> dict[str, float]:
    """How much of each limit the commands so far left unused: ``1 - peak / limit``.

    Parameters
    ----------
    peak_z, peak_v, peak_a : float
        Largest |displacement| [m], |velocity| [m/s] and |acceleration| [m/s^2] commanded.
    limits : ActuatorLimits
        The limits the commands were checked against.

    Returns
    -------
    dict
        ``stroke``, ``velocity``, ``acceleration``: 1.0 at rest, 0.0 at the limit (a plan stays at
        or above ``1 - 0.98 = 0.02``: it uses 98 % of a limit at most); negative would mean a
        crossed limit.

    Raises
    ------
    ParameterError
        For a peak that is negative or not finite (peaks are magnitudes).
    """
    peaks = {"stroke": peak_z, "velocity": peak_v, "acceleration": peak_a}
    caps = {"stroke": limits.stroke, "velocity": limits.velocity, "acceleration": limits.acceleration}
    out: dict[str, float] = {}
    for name, peak in peaks.items():
        if not (math.isfinite(peak) and peak >= 0):
            raise ParameterError(f"peak {name}", peak, "a finite magnitude >= 0")
        out[name] = 1.0 - peak / caps[name]
    return out


def stop_samples(z0: float, v0: float, fs: float, limits: ActuatorLimits) -> NDArray[np.float64]:
    """Command samples of a stop from position ``z0`` [m] moving at ``v0`` [m/s], ending at rest."""
    T = stop_duration(v0, limits)
    n = max(1, int(math.ceil(T * fs)))
    t = np.arange(1, n + 1) / fs
    tau = np.minimum(t / T, 1.0)
    # Position is the integral of v0 (1 + cos(pi tau)) / 2 over [0, t].
    out: NDArray[np.float64] = z0 + v0 * (t + T / np.pi * np.sin(np.pi * tau)) / 2
    out[t >= T] = z0 + v0 * T / 2
    return out


def plan_run(
    profile: ArrayLike, fs: float, limits: ActuatorLimits, *, ramp_in: float = 1.0, ramp_out: float = 1.0
) -> CommandPlan:
    """Window a displacement profile with cosine ramps and check it, e-stops included.

    Parameters
    ----------
    profile : array_like
        Road displacement samples [m] at ``fs``.
    fs : float
        Sample rate [Hz], > 0.
    limits : ActuatorLimits
        Actuator limits.
    ramp_in, ramp_out : float
        Cosine ramp lengths [s], >= 0; together no longer than the profile.

    Returns
    -------
    CommandPlan
        The exact samples the actuator will be sent.

    Raises
    ------
    UnsafeProfileError
        With the first offending time and value and the quantity's peak, if the windowed profile
        exceeds a limit or if an e-stop from some sample would travel beyond the stroke.
    ParameterError
        For bad rates or ramp lengths.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 5, 1e-3)
    >>> plan = plan_run(0.01 * np.sin(2 * np.pi * t), 1000.0, ActuatorLimits())
    >>> round(plan.duration, 3), bool(plan.z[0] == 0.0)
    (5.0, True)
    """
    if not (math.isfinite(fs) and fs > 0):
        raise ParameterError("command rate fs", fs, "a finite number > 0 Hz")
    z = np.asarray(profile, dtype=float)
    if z.ndim != 1 or z.size < 2:
        raise ParameterError("profile length", z.size, "a 1-D array of at least 2 samples")
    n_in, n_out = round(ramp_in * fs), round(ramp_out * fs)
    if ramp_in < 0 or ramp_out < 0 or n_in + n_out > z.size:
        raise ParameterError("ramps (in, out)", (ramp_in, ramp_out), f">= 0 s and together <= {z.size / fs:g} s")
    zc = z * cosine_window(z.size, n_in, n_out)
    check_command(zc, fs, limits)
    v, a = finite_differences(zc, fs)
    # Worst e-stop from each sample: it travels v T(v) / 2 further in the direction of motion.
    T = np.minimum(limits.stop_time, np.maximum(np.pi * np.abs(v) / (2 * limits.acceleration * _MARGIN), 0.02))
    reach = zc + v * T / 2
    over = np.abs(reach) > limits.stroke
    if np.any(over):
        raise _refusal("e-stop travel", reach, int(np.argmax(over)), fs, limits.stroke, "m")
    phase = np.full(z.size, PHASE_PROFILE, dtype=np.int8)
    phase[:n_in] = PHASE_RAMP_IN
    if n_out:
        phase[z.size - n_out :] = PHASE_RAMP_OUT
    return CommandPlan(zc, v, a, phase, float(fs), limits)


@dataclass(frozen=True)
class Command:
    """One emitted command: displacement [m], velocity [m/s], acceleration [m/s^2], phase."""

    index: int
    z: float
    v: float
    a: float
    phase: int

    @property
    def phase_name(self) -> str:
        return _PHASE_NAMES[self.phase]


@dataclass(frozen=True)
class StreamState:
    """Where a stream is: next plan index, or the stop being executed."""

    index: int = 0
    z: float = 0.0
    v: float = 0.0
    stopping: bool = False
    stop_index: int = 0
    stop_z0: float = 0.0
    stop_v0: float = 0.0
    done: bool = False
    reason: str = ""


def start_stream() -> StreamState:
    """The state before the first command."""
    return StreamState()


def next_command(plan: CommandPlan, state: StreamState, *, stop: str = "") -> tuple[Command, StreamState]:
    """Emit the next command; a non-empty ``stop`` reason starts a smooth stop (e-stop, watchdog).

    A pure function of the plan and the state, so the node, a replay and a test all produce the
    same stream.
    """
    dt = 1.0 / plan.fs
    if state.done:
        return Command(state.index, state.z, 0.0, 0.0, PHASE_DONE), state
    if stop and not state.stopping:
        state = replace(state, stopping=True, stop_index=0, stop_z0=state.z, stop_v0=state.v, reason=stop)
    if state.stopping:
        samples = stop_samples(state.stop_z0, state.stop_v0, plan.fs, plan.limits)
        k = state.stop_index
        z = float(samples[min(k, samples.size - 1)])
        v = (z - state.z) / dt
        a = (v - state.v) / dt
        done = k >= samples.size - 1
        new = replace(state, index=state.index + 1, z=z, v=v, stop_index=k + 1, done=done)
        return Command(state.index, z, v, a, PHASE_STOPPING), new
    i = state.index
    if i >= len(plan):
        finished = replace(state, done=True, v=0.0, reason=state.reason or "finished")
        return Command(i, state.z, 0.0, 0.0, PHASE_DONE), finished
    z = float(plan.z[i])
    v = (z - state.z) / dt
    a = (v - state.v) / dt
    return Command(i, z, v, a, int(plan.phase[i])), replace(state, index=i + 1, z=z, v=v)
