"""The run controller's interlock: whether a run may start, and which status stops the run in progress.

Pure decisions on plain facts (states as :class:`~fosusp_core.contract.RunState` numbers, the
reasons that go with them, reader counts, run ids): the actuator node gathers the facts from its
subscriptions and publishers and acts on the answer. Every decision is on a code, never on the
words of a reason.

Starting (:func:`start_refusal`), checked in this order, the first failing check answers:

1. the run controller is active;
2. no run is in progress;
3. the DAQ reports ARMED (acquiring): its samples pace the run and are the watchdog's feedback;
   once samples have come, they come at the rate the run is planned at (:func:`rate_mismatch`);
4. the rig is ready (:data:`RIG_READY_STATES`);
5. something listens to the commands;
6. the run id is a plain name (:func:`~fosusp_core.contract.run_id_problem`).

The rig is ready when it reports ARMED (its loop wired, no run since it armed) or the outcome of
its last run, FINISHED or FAULT: the rig shows that outcome until the next run's first command
reaches it, and only while its loop stays wired (:func:`fosusp_core.rig_control.arming`). A
campaign plays run after run on one graph and goes on after a failed one, so a faulted run does
not keep the next one from starting; the faulted run's record says why it failed. The rig is not
ready while IDLE (not active, or its loop is not wired), RUNNING or RAMPING_DOWN (a run still on
it), or ESTOP (an e-stop of the rig's own is reset by a person, not by the next run).

Stopping (:func:`status_stop`): a FAULT on the rig's or the circuit model's status stops the run
only when it names this run (both repeat their last run's outcome between runs); the DAQ leaving
ARMED stops any run, whatever it says, since without its samples nothing paces or watches the run.
One DAQ FAULT is not the acquisition's: the lab's load limit (cause in :data:`ACQUIRING_FAULTS`)
faults the run it names while the DAQ goes on acquiring and its AO plays the stop, as a rig's
fault does; the DAQ shows it until the next run starts, and a run may start meanwhile
(:func:`daq_acquiring`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from fosusp_core.contract import COMMAND_TOPIC, RIG_READY_STATES, Refusal, RunState, StopCause, run_id_problem
from fosusp_core.errors import ParameterError

__all__ = [
    "ACQUIRING_FAULTS",
    "daq_acquiring",
    "RATE_TOLERANCE",
    "RIG_READY_STATES",
    "StatusSource",
    "StopOrder",
    "rate_mismatch",
    "start_refusal",
    "status_stop",
]


ACQUIRING_FAULTS = frozenset({StopCause.LOAD_LIMIT})
"""Causes of a DAQ FAULT that faults a run while the DAQ goes on acquiring (the lab's load limit)."""


def daq_acquiring(state: int, cause: int) -> bool:
    """The DAQ acquires: it reports ARMED, or the FAULT of a run it acquired on through (:data:`ACQUIRING_FAULTS`).

    Examples
    --------
    >>> daq_acquiring(RunState.FAULT, StopCause.LOAD_LIMIT), daq_acquiring(RunState.FAULT, StopCause.DAQ_FAULT)
    (True, False)
    """
    return state == RunState.ARMED or (state == RunState.FAULT and cause in ACQUIRING_FAULTS)


StatusSource = Literal["rig", "circuit", "daq"]
"""Whose status it is: the rig's (``rig_status_topic``), the circuit model's, the DAQ's."""


@dataclass(frozen=True)
class StopOrder:
    """Stop the run in progress, smoothly.

    Attributes
    ----------
    reason : str
        Why, in words (the run's reason from now on).
    outcome : RunState
        The state the run ends in.
    cause : StopCause
        Why, as a code.
    """

    reason: str
    outcome: RunState
    cause: StopCause


def start_refusal(
    *,
    lifecycle: str,
    run_in_progress: str | None,
    daq_state: int,
    daq_reason: str,
    rig_state: int,
    rig_reason: str,
    command_readers: int,
    run_id: str,
    sample_period: float | None = None,
    rate_hz: float | None = None,
    daq_cause: int = StopCause.NONE,
) -> tuple[Refusal, str] | None:
    """Why no run can start now, as a code and one line, or None when it can.

    Parameters
    ----------
    lifecycle : str
        The run controller's lifecycle state (``"active"`` to run).
    run_in_progress : str or None
        The id of the run in progress, None when there is none.
    daq_state, rig_state : int
        The last :class:`~fosusp_core.contract.RunState` the DAQ and the rig reported.
    daq_reason, rig_reason : str
        The reasons that came with them ("" for none).
    command_readers : int
        Readers matched to the command topic.
    run_id : str
        The id the run would have.
    sample_period : float or None
        The sample period of the DAQ's last samples [s]; None before any came.
    rate_hz : float or None
        The rate runs are planned at [Hz]; None: not checked.
    daq_cause : int
        The :class:`~fosusp_core.contract.StopCause` of the DAQ's last status (:func:`daq_acquiring`).

    Returns
    -------
    tuple of (Refusal, str) or None
        The first check that fails (see the module notes), with its message.

    Examples
    --------
    >>> ready = dict(lifecycle="active", run_in_progress=None, daq_state=RunState.ARMED, daq_reason="",
    ...              rig_reason="", command_readers=1, run_id="r1")
    >>> start_refusal(rig_state=RunState.FAULT, **ready) is None  # the last run faulted: go on
    True
    >>> start_refusal(rig_state=RunState.IDLE, **ready)
    (<Refusal.RIG_NOT_ARMED: 4>, 'refused: the rig is not armed (state 0: no status)')
    """
    if lifecycle != "active":
        return Refusal.NOT_ACTIVE, f"refused: the actuator node is {lifecycle}, not active"
    if run_in_progress is not None:
        return Refusal.BUSY, f"refused: run {run_in_progress!r} is in progress"
    if not daq_acquiring(daq_state, daq_cause):
        why = f"state {daq_state}: {daq_reason or 'no reason given'}"
        return Refusal.DAQ_NOT_ACQUIRING, f"refused: the DAQ is not acquiring ({why})"
    if sample_period is not None and rate_hz is not None and (mismatch := rate_mismatch(sample_period, rate_hz)):
        return Refusal.RATE_MISMATCH, f"refused: {mismatch}"
    if rig_state not in RIG_READY_STATES:
        why = f"state {rig_state}: {rig_reason or 'no status'}"
        return Refusal.RIG_NOT_ARMED, f"refused: the rig is not armed ({why})"
    if command_readers <= 0:
        return Refusal.NO_RIG, f"refused: no rig is listening on {COMMAND_TOPIC}"
    bad_id = run_id_problem(run_id)
    if bad_id is not None:
        return Refusal.BAD_RUN_ID, f"refused: {bad_id}"
    return None


RATE_TOLERANCE = 1e-6
"""Relative difference between the samples' rate and the planned rate that is still the same rate."""


def rate_mismatch(sample_period: float, rate_hz: float) -> str | None:
    """Why samples ``sample_period`` apart cannot pace a run planned at ``rate_hz``, or None.

    The run controller checks a run's commands against the actuator's limits at its own rate,
    and the rig plays one command per sample: at another rate the same commands would be
    played faster or slower than checked (250 Hz planned and 1 kHz played: 4x the velocity,
    16x the acceleration).

    Examples
    --------
    >>> rate_mismatch(1e-3, 1000.0) is None
    True
    >>> rate_mismatch(5e-4, 1000.0)[:80]
    'the DAQ samples at 2000 Hz (sample period 0.0005 s) but runs are planned at 1000'
    """
    if math.isfinite(sample_period) and sample_period > 0 and abs(sample_period * rate_hz - 1.0) <= RATE_TOLERANCE:
        return None
    rate = f"{1.0 / sample_period:g} Hz" if math.isfinite(sample_period) and sample_period > 0 else "no rate"
    return (
        f"the DAQ samples at {rate} (sample period {sample_period:g} s) but runs are planned at {rate_hz:g} Hz: "
        "every node must run at the graph's rate_hz"
    )


def status_stop(
    source: StatusSource, *, state: int, reason: str, cause: int, run_id: str, current_run: str | None
) -> StopOrder | None:
    """The stop a status calls for, or None.

    Parameters
    ----------
    source : {"rig", "circuit", "daq"}
        Whose status it is.
    state : int
        Its :class:`~fosusp_core.contract.RunState`.
    reason : str
        Its reason ("" for none).
    cause : int
        Its :class:`~fosusp_core.contract.StopCause` (a code this version does not know, or
        ``NONE``, counts as the source's own: ``RIG_FAULT``, ``CIRCUIT_ERROR``).
    run_id : str
        The run it names.
    current_run : str or None
        The id of the run in progress, None when there is none.

    Returns
    -------
    StopOrder or None
        A rig FAULT naming this run: FAULT with the rig's cause; a circuit-model FAULT naming this
        run: FAULT with its cause (``GUARD_TRIP`` for the passivity guard); a DAQ FAULT of
        :data:`ACQUIRING_FAULTS` naming this run: FAULT with its cause, as the rig's (another
        run's: None); the DAQ in any other state but ARMED: FAULT, ``DAQ_FAULT``. None for
        anything else, and when no run is in progress.

    Examples
    --------
    >>> status_stop("circuit", state=RunState.FAULT, reason="guard", cause=StopCause.GUARD_TRIP,
    ...             run_id="r1", current_run="r1").cause
    <StopCause.GUARD_TRIP: 11>
    >>> status_stop("rig", state=RunState.FAULT, reason="x", cause=0, run_id="r0", current_run="r1") is None
    True
    >>> status_stop("daq", state=RunState.FAULT, reason="load limit: ...", cause=StopCause.LOAD_LIMIT,
    ...             run_id="r1", current_run="r1").cause
    <StopCause.LOAD_LIMIT: 14>
    """
    if current_run is None:
        return None
    if source == "daq":
        if state == RunState.FAULT and cause in ACQUIRING_FAULTS:  # a run's fault; the acquisition goes on
            if run_id != current_run:
                return None  # the last run's, shown until the next run starts
            return StopOrder(f"rig fault: {reason}", RunState.FAULT, StopCause(cause))
        if state == RunState.ARMED:
            return None
        why = f"the DAQ stopped acquiring: {reason or 'no reason given'}"
        return StopOrder(why, RunState.FAULT, StopCause.DAQ_FAULT)
    if state != RunState.FAULT or run_id != current_run:
        return None  # a status of another run, or its outcome repeated between runs
    if source == "rig":
        return StopOrder(f"rig fault: {reason}", RunState.FAULT, StopCause.received(cause, StopCause.RIG_FAULT))
    if source == "circuit":
        cause_of = StopCause.received(cause, StopCause.CIRCUIT_ERROR)
        return StopOrder(f"circuit model: {reason}", RunState.FAULT, cause_of)
    raise ParameterError("status source", source, "'rig', 'circuit' or 'daq'")
