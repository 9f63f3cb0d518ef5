"""The circuit model's answer at the strut's port, under the passivity guard, as a streaming element.

Each sample, the circuit model (:func:`fosusp_core.hil.circuit_step`) answers the measured
relative velocity with the network's terminal voltage, current and force. In emulate mode that
current is the drive's command, and a time-domain passivity observer
(:mod:`fosusp_core.passivity_observer`) counts the energy the port has delivered, from the force
commanded and the velocity it acts on. Once the observer has tripped, every later answer
commands 0 A and 0 N; the network itself steps on, so its voltage stays the model's. The sample
the observer trips at still commands the model's current: the trip is known only once that
sample's force is counted.

Without a guard (monitor mode: the built network is on the motor and the model predicts its
current) the same element answers and never trips.

:func:`guarded_step` is a pure ``step(config, state, velocity) -> (output, state)`` element, like
:func:`fosusp_core.hil.circuit_step`; :func:`trip_reason` says why it tripped, in one line.

Examples
--------
>>> from fosusp_core import hil
>>> from fosusp_core.passivity_observer import ObserverConfig
>>> from fosusp_core.quarter_car import preset
>>> model = hil.circuit_model(preset("integer_isd"), 1000.0)
>>> cfg = GuardedPortConfig(model=model, guard=ObserverConfig(fs=1000.0, energy_limit=1.0))
>>> out, state = guarded_step(cfg, guarded_start(cfg), 0.1)
>>> out.current == hil.circuit_step(model, hil.circuit_start(model), 0.1)[0].current
True
>>> out.tripped_now, out.observer.tripped
(False, False)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from fosusp_core import hil
from fosusp_core import passivity_observer as po
from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

__all__ = [
    "GuardedPortConfig",
    "GuardedPortState",
    "GuardedPortOutput",
    "guarded_start",
    "guarded_step",
    "trip_reason",
]

AT_REST = po.ObserverOutput(0.0, 0.0, False)
"""The observer before a run's first sample (and always, without a guard)."""


@dataclass(frozen=True, kw_only=True, eq=False)
class GuardedPortConfig:
    """The network and its guard.

    Parameters
    ----------
    model : CircuitModel
        The external network as a streaming model (:func:`fosusp_core.hil.circuit_model`).
    guard : ObserverConfig, optional
        The passivity observer on the commanded force, at the model's sample rate; None (monitor
        mode): no guard, never trips.

    Raises
    ------
    ParameterError
        If the guard's sample rate is not the model's.
    """

    model: hil.CircuitModel
    guard: po.ObserverConfig | None = None

    def __post_init__(self) -> None:
        if self.guard is not None and abs(self.guard.fs - self.model.fs) > 1e-9 * self.model.fs:
            raise ParameterError("guard fs", self.guard.fs, f"the circuit model's sample rate, {self.model.fs:g} Hz")


@dataclass(frozen=True, eq=False)
class GuardedPortState:
    """Where the element is.

    Attributes
    ----------
    circuit : ndarray
        The network's state (:func:`fosusp_core.hil.circuit_step`).
    observer : ObserverState or None
        The passivity observer's state; None without a guard.
    guard : ObserverOutput
        The observer up to the last sample (energies [J]; tripped: the next answer commands 0 A).
    """

    circuit: NDArray[np.float64]
    observer: po.ObserverState | None
    guard: po.ObserverOutput


@dataclass(frozen=True)
class GuardedPortOutput:
    """One sample's answer.

    Attributes
    ----------
    voltage : float
        The network's terminal voltage [V].
    current, force : float
        What is commanded [A], [N]: the network's, or 0 once the guard had tripped before this
        sample. Without a guard, the model's current: in monitor mode the prediction.
    guard : ObserverOutput
        The observer that decided this answer: up to the sample before (tripped: 0 A now).
    observer : ObserverOutput
        The observer with this sample's force counted.
    tripped_now : bool
        The observer tripped at this sample (the answers from the next one on command 0 A).
    """

    voltage: float
    current: float
    force: float
    guard: po.ObserverOutput
    observer: po.ObserverOutput
    tripped_now: bool


def guarded_start(config: GuardedPortConfig) -> GuardedPortState:
    """The network and the observer at rest, at the start of a run.

    Parameters
    ----------
    config : GuardedPortConfig
        The network and its guard.

    Returns
    -------
    GuardedPortState
        No stored energy, nothing counted, not tripped.
    """
    observer = po.observer_start(config.guard) if config.guard is not None else None
    return GuardedPortState(hil.circuit_start(config.model), observer, AT_REST)


def guarded_step(
    config: GuardedPortConfig, state: GuardedPortState, velocity: float
) -> tuple[GuardedPortOutput, GuardedPortState]:
    """The answer to the measured relative velocity of one sample, and the element's next state.

    A pure function: ``state`` is not modified.

    Parameters
    ----------
    config : GuardedPortConfig
        The network and its guard.
    state : GuardedPortState
        Where the element is (:func:`guarded_start` at a run's start).
    velocity : float
        Measured relative velocity [m/s] (tension positive).

    Returns
    -------
    output : GuardedPortOutput
        The voltage, the commanded current and force, the observer before and after this sample.
    state : GuardedPortState
        The state for the next sample.

    Examples
    --------
    >>> from fosusp_core import hil
    >>> from fosusp_core.quarter_car import preset
    >>> cfg = GuardedPortConfig(model=hil.circuit_model(preset("integer_isd"), 1000.0))
    >>> out, _ = guarded_step(cfg, guarded_start(cfg), 0.1)
    >>> out.guard == out.observer, out.tripped_now
    (True, False)
    """
    answer, circuit = hil.circuit_step(config.model, state.circuit, velocity)
    before = state.guard
    current, force = (0.0, 0.0) if before.tripped else (answer.current, answer.force)
    observer, after = state.observer, before
    if config.guard is not None and observer is not None:
        after, observer = po.observer_step(config.guard, observer, force=force, velocity=velocity)
    out = GuardedPortOutput(answer.voltage, current, force, before, after, after.tripped and not before.tripped)
    return out, GuardedPortState(circuit, observer, after)


def trip_reason(config: GuardedPortConfig, output: GuardedPortOutput, sample: int) -> str:
    """Why the guard tripped, in one line: the energy delivered, the limit, when, the loop delay.

    Parameters
    ----------
    config : GuardedPortConfig
        The network and its guard.
    output : GuardedPortOutput
        The answer of the sample the guard tripped at (its ``observer`` has the energies).
    sample : int
        That sample's number, counted from the run's start [-].

    Returns
    -------
    str
        The reason, as the circuit model reports it with FAULT.

    Raises
    ------
    ParameterError
        If ``config`` has no guard (nothing can trip).
    """
    guard = config.guard
    if guard is None:
        raise ParameterError("guard", None, "a passivity observer (emulate mode): without one nothing trips")
    delivered = max(output.observer.delivered_run, output.observer.delivered_window)
    return (
        f"passivity guard: the emulated port delivered {delivered:.3g} J "
        f"(limit {guard.energy_limit:g} J over the run or {guard.window:g} s) by sample {sample} "
        f"({sample / guard.fs:.3f} s) with a {guard.delay * 1e3:g} ms loop delay; "
        "drive current to zero, actuator to rest"
    )
