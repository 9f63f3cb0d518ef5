"""The drive current a run will ask, predicted before it is played: will the drive's limit clamp it?

An emulated network's current comes from the circuit model sample by sample, so the drive's
current limit (:mod:`fosusp_core.drive_limit`) cannot refuse it ahead of the run as the
actuator's limits refuse a profile; but the run is deterministic enough to predict it. The
planned commands (:meth:`fosusp_core.run_spec.RunSpec.plan`) drive the bench's sampled loop
offline (:func:`fosusp_core.offline_loop.sampled_loop`, the model-gap prediction's loop) with
no limit, and the currents it asks go through the drive's limit (:func:`~fosusp_core.drive_limit.limit_block`):
the state it ends in is the forecast, in the same terms as the run summary will count it
(:func:`~fosusp_core.drive_limit.limit_summary`).

How far to trust it
-------------------
Below the limit the forecast is the run: stepping the rig and the circuit model gives the same
currents to rounding when the loop is given the same servo and drive (``tests/unit/test_drive_limit.py``).
Beyond it the clamped run's strut moves otherwise than the unclamped model's: held less, it
moves more and asks more, so the run counts more clamps than the forecast and a higher peak.
Measured on the FO-ISD and the integer ISD on Class C at 20 m/s (with the simulated rig's servo
and a 2 ms drive delay, ``tests/unit/test_drive_limit.py``): 2-8 % more clamps for limits of
0.7 to 0.95 of the forecast peak, 12-14 % more at half of it, where the run's peak is 17 %
higher. On these runs the forecast is a floor, not an estimate on either side; its peak is the peak
asked of an unclamped drive: the margin to give the limit, or to take off the road.

Examples
--------
>>> import numpy as np
>>> from fosusp_core.drive_limit import CurrentLimit
>>> from fosusp_core.quarter_car import integer_isd
>>> t = np.arange(3000) / 1000.0
>>> z = 0.01 * np.sin(2 * np.pi * 2.0 * t) * np.sin(np.pi * t / 3.0) ** 2  # a ramped 2 Hz sine [m]
>>> f = forecast_clamps(integer_isd(), z, 1000.0, CurrentLimit(limit=1.0))
>>> f.samples, f.clamps > 0, f.peak > 1.0
(3000, True, True)
>>> forecast_clamps(integer_isd(), z, 1000.0, CurrentLimit(limit=2 * f.peak)).clamps
0
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.drive_limit import CurrentLimit, LimitState, limit_block, limit_start

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from fosusp_core.hil import ActuatorDynamics
    from fosusp_core.model_gap import BenchLoop
    from fosusp_core.quarter_car import QuarterCar

__all__ = ["forecast_clamps", "clamped_share"]


def forecast_clamps(
    car: QuarterCar,
    commands: ArrayLike,
    fs: float,
    limit: CurrentLimit,
    *,
    loop: BenchLoop | None = None,
    actuator: ActuatorDynamics | None = None,
    force_per_current: float | None = None,
) -> LimitState:
    """The drive current limit's state at the end of a run, predicted from its planned commands.

    Parameters
    ----------
    car : QuarterCar
        The suspension on the rig; its network is the one emulated (none: no current).
    commands : array_like
        The actuator's planned displacement commands [m] at ``fs`` (a
        :class:`fosusp_core.actuation.CommandPlan`'s ``z``).
    fs : float
        Sample rate [Hz].
    limit : CurrentLimit
        The drive's current limit.
    loop : BenchLoop, optional
        How the loop is closed (default emulated, ideal drive); ``electrical="built"`` commands
        no drive: nothing is asked, nothing is clamped.
    actuator : ActuatorDynamics, optional
        The servo (default ideal).
    force_per_current : float, optional
        Motor force constant [N/A] (default ``sqrt(Ke)``, as the rig's).

    Returns
    -------
    LimitState
        ``samples`` (one per command), ``clamps`` (the samples whose asked current is beyond
        the limit) and ``peak`` (the largest |current| asked [A]), of the loop without a limit:
        see the module notes for how close the clamped run comes.

    Raises
    ------
    ParameterError
        For commands that are not a 1-D array of finite displacements, or a loop the rig model
        does not take (:func:`fosusp_core.hil.rig_model`).
    """
    from fosusp_core.model_gap import BenchLoop
    from fosusp_core.offline_loop import sampled_loop

    how = loop if loop is not None else BenchLoop()
    z = np.asarray(commands, dtype=float)
    if how.electrical == "built" or car.inerter is None or car.inerter.network is None:
        _, state = limit_block(limit, limit_start(), np.zeros(z.size))
        return state
    run = sampled_loop(
        car,
        z,
        fs,
        actuator=actuator,
        electrical="emulated",
        cells=how.cells,
        band=how.band,
        force_per_current=force_per_current,
        drive=how.drive,
    )
    _, state = limit_block(limit, limit_start(), run.current)
    return state


def clamped_share(state: LimitState) -> float:
    """The share of a run's samples whose current is clamped [-] (0 for a run of no samples).

    Examples
    --------
    >>> clamped_share(LimitState(samples=8000, clamps=200, peak=12.0))
    0.025
    """
    return state.clamps / state.samples if state.samples else 0.0
