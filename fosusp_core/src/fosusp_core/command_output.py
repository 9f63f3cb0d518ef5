"""Analogue command outputs: actuator displacement [m] and drive current [A] as AO volts.

On the lab bench an NI 9263 (±10 V) drives two inputs:

- the INSTRON 8800 controller's external command input: ``V = offset + scale z`` with the
  controller's scale [V/m] and offset [V] (``z`` about mid-stroke [m]);
- the motor drive's current command input: ``V = offset + i / scale`` with the drive's scale
  [A/V] and offset [V].

Safety is decided before anything is written, never by saturating. The actuator limits
(:class:`fosusp_core.actuation.ActuatorLimits`) refuse unsafe profiles at planning time, and
:class:`CommandOutput` refuses, at load time, any scale under which a displacement within the
stroke limit (or a current within the current limit) would need more than the module's range:
``|±stroke scale + offset| <= 10 V``. The runtime conversion :func:`output_step` still clamps
(to the stroke, the current limit and ±10 V) as a last line of defence, and counts every clamp
in its state, so a clamp that ever acts is visible in the run's diagnostics instead of silent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.actuation import ActuatorLimits
from fosusp_core.drive_limit import CurrentLimit, LimitState, limit_block
from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "AO_RANGE_V",
    "DisplacementScale",
    "CurrentScale",
    "CommandOutput",
    "OutputState",
    "output_start",
    "output_step",
]

AO_RANGE_V = 10.0
"""Output range of the NI 9263 [±V]."""


def _finite(name: str, value: float, allowed: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(name, value, allowed)
    return float(value)


@dataclass(frozen=True)
class DisplacementScale:
    """The actuator controller's external command input.

    Parameters
    ----------
    volts_per_metre : float
        Command scale [V/m], finite and non-zero (negative reverses the direction).
    offset : float
        Volts for ``z = 0`` (mid-stroke) [V].
    """

    volts_per_metre: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        s = _finite("outputs.displacement.scale", self.volts_per_metre, "a finite non-zero number V/m")
        if s == 0:
            raise ParameterError("outputs.displacement.scale", self.volts_per_metre, "a finite non-zero number V/m")
        _finite("outputs.displacement.offset", self.offset, "a finite number V")

    def volts(self, z: ArrayLike) -> NDArray[np.float64]:
        """Volts [V] for displacements ``z`` [m], unclamped."""
        out: NDArray[np.float64] = self.offset + self.volts_per_metre * np.asarray(z, dtype=float)
        return out

    def metres(self, volts: ArrayLike) -> NDArray[np.float64]:
        """The displacement [m] a voltage [V] commands (the inverse of :meth:`volts`)."""
        out: NDArray[np.float64] = (np.asarray(volts, dtype=float) - self.offset) / self.volts_per_metre
        return out


@dataclass(frozen=True)
class CurrentScale:
    """The motor drive's current command input.

    Parameters
    ----------
    amps_per_volt : float
        Drive scale [A/V], finite and non-zero.
    offset : float
        Volts for zero current [V].
    """

    amps_per_volt: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        s = _finite("outputs.current.scale", self.amps_per_volt, "a finite non-zero number A/V")
        if s == 0:
            raise ParameterError("outputs.current.scale", self.amps_per_volt, "a finite non-zero number A/V")
        _finite("outputs.current.offset", self.offset, "a finite number V")

    def volts(self, current: ArrayLike) -> NDArray[np.float64]:
        """Volts [V] for currents [A], unclamped."""
        out: NDArray[np.float64] = self.offset + np.asarray(current, dtype=float) / self.amps_per_volt
        return out

    def amps(self, volts: ArrayLike) -> NDArray[np.float64]:
        """The current [A] a voltage [V] commands."""
        out: NDArray[np.float64] = (np.asarray(volts, dtype=float) - self.offset) * self.amps_per_volt
        return out


@dataclass(frozen=True)
class CommandOutput:
    """Both command outputs with their limits, checked against the AO range at load time.

    Parameters
    ----------
    displacement : DisplacementScale
        Actuator command input.
    limits : ActuatorLimits
        Actuator limits; ``limits.stroke`` [m] must map inside ``±range_v``.
    current : CurrentScale, optional
        Drive current command input (``None``: no drive on this bench).
    current_limit : float
        Largest |current| the drive is commanded [A], > 0; must map inside ``±range_v``.
    range_v : float
        AO module range [±V], > 0 (NI 9263: 10 V).

    Raises
    ------
    ParameterError
        When ``±stroke`` (or ``±current_limit``) needs more than ``range_v`` through its scale
        and offset: the message gives the largest scale that fits.
    """

    displacement: DisplacementScale
    limits: ActuatorLimits
    current: CurrentScale | None = None
    current_limit: float = 1.0
    range_v: float = AO_RANGE_V

    def __post_init__(self) -> None:
        rng = _finite("AO range", self.range_v, "a finite number > 0 V")
        if rng <= 0:
            raise ParameterError("AO range", self.range_v, "a finite number > 0 V")
        d = self.displacement
        if abs(d.offset) >= rng:
            raise ParameterError("outputs.displacement.offset", d.offset, f"within ±{rng:g} V (the module's range)")
        worst = max(
            abs(d.offset + d.volts_per_metre * self.limits.stroke),
            abs(d.offset - d.volts_per_metre * self.limits.stroke),
        )
        if worst > rng:
            most = (rng - abs(d.offset)) / self.limits.stroke
            raise ParameterError(
                "outputs.displacement.scale",
                d.volts_per_metre,
                f"|scale| <= {most:.6g} V/m: the stroke limit ±{self.limits.stroke:g} m with offset "
                f"{d.offset:g} V needs {worst:.6g} V, beyond the module's ±{rng:g} V",
            )
        lim = _finite("outputs.current.limit", self.current_limit, "a finite number > 0 A")
        if lim <= 0:
            raise ParameterError("outputs.current.limit", self.current_limit, "a finite number > 0 A")
        c = self.current
        if c is not None:
            if abs(c.offset) >= rng:
                raise ParameterError("outputs.current.offset", c.offset, f"within ±{rng:g} V (the module's range)")
            worst_i = abs(c.offset) + lim / abs(c.amps_per_volt)
            if worst_i > rng:
                least = lim / (rng - abs(c.offset))
                raise ParameterError(
                    "outputs.current.scale",
                    c.amps_per_volt,
                    f"|scale| >= {least:.6g} A/V: the current limit ±{lim:g} A with offset {c.offset:g} V "
                    f"needs {worst_i:.6g} V, beyond the module's ±{rng:g} V",
                )

    @property
    def rest_volts(self) -> tuple[float, float]:
        """Volts of the rest command (0 m, 0 A) on the displacement and current outputs [V]."""
        return self.displacement.offset, (self.current.offset if self.current is not None else 0.0)


@dataclass(frozen=True)
class OutputState:
    """Counters of the runtime conversion and the last volts written.

    Attributes
    ----------
    samples : int
        Samples converted.
    stroke_clamps, volt_clamps : int
        Samples that a last-line clamp changed (beyond the stroke or ±10 V); 0 on a healthy
        bench, since plans and load-time checks come first.
    drive : LimitState
        The drive current's limit (:mod:`fosusp_core.drive_limit`, the simulated drive's too):
        its clamps (:attr:`current_clamps`) and the largest current asked [A]. Emulate mode's
        currents are not planned, so a run the drive cannot follow clamps here.
    nonfinite : int
        Non-finite inputs, replaced by the previous output.
    last : tuple of float
        Last volts on the displacement and current outputs [V].
    """

    samples: int = 0
    stroke_clamps: int = 0
    volt_clamps: int = 0
    nonfinite: int = 0
    last: tuple[float, float] = (0.0, 0.0)
    drive: LimitState = field(default_factory=LimitState)

    @property
    def current_clamps(self) -> int:
        """Current commands clamped to the current limit."""
        return self.drive.clamps

    @property
    def clamps(self) -> int:
        """All clamps together."""
        return self.stroke_clamps + self.current_clamps + self.volt_clamps + self.nonfinite


def output_start(out: CommandOutput) -> OutputState:
    """The state before the first sample: the outputs at rest."""
    return OutputState(last=out.rest_volts)


def output_step(
    out: CommandOutput, state: OutputState, z: ArrayLike, current: ArrayLike | None = None
) -> tuple[NDArray[np.float64], OutputState]:
    """Convert command samples to AO volts, clamping only as a counted last line.

    Parameters
    ----------
    out : CommandOutput
        Scales and limits.
    state : OutputState
        From :func:`output_start` or the previous step.
    z : array_like
        Displacement commands [m], shape ``(n,)``.
    current : array_like, optional
        Drive current commands [A], shape ``(n,)``; ``None`` means 0 A.

    Returns
    -------
    volts : ndarray
        Shape ``(2, n)``: displacement and current output [V], always within ``±range_v``.
    state : OutputState
    """
    zz = np.atleast_1d(np.asarray(z, dtype=float))
    ii = np.zeros_like(zz) if current is None else np.atleast_1d(np.asarray(current, dtype=float))
    if zz.ndim != 1 or ii.shape != zz.shape:
        raise ParameterError("command block shape", (zz.shape, ii.shape), "two 1-D arrays of one length")
    rng = out.range_v
    stroke = out.limits.stroke
    bad = ~np.isfinite(zz) | ~np.isfinite(ii)
    n_stroke = int(np.count_nonzero(np.abs(zz[~bad]) > stroke))
    volts = np.empty((2, zz.size))
    volts[0] = out.displacement.volts(np.clip(zz, -stroke, stroke))
    drive = state.drive
    if out.current is not None:  # the samples held below count no clamp
        amps, drive = limit_block(CurrentLimit(limit=out.current_limit), drive, np.where(bad, 0.0, ii))
        volts[1] = out.current.volts(amps)
    else:
        volts[1] = 0.0
    if np.any(bad):
        # Hold the previous output over non-finite inputs (forward fill from the state).
        for k in np.flatnonzero(bad):
            volts[:, k] = volts[:, k - 1] if k > 0 else state.last
    over = np.abs(volts) > rng
    n_volt = int(np.count_nonzero(np.any(over, axis=0)))
    if n_volt:
        np.clip(volts, -rng, rng, out=volts)
    last = (float(volts[0, -1]), float(volts[1, -1])) if zz.size else state.last
    new = replace(
        state,
        samples=state.samples + zz.size,
        stroke_clamps=state.stroke_clamps + n_stroke,
        drive=drive,
        volt_clamps=state.volt_clamps + n_volt,
        nonfinite=state.nonfinite + int(np.count_nonzero(bad)),
        last=last,
    )
    return volts, new
