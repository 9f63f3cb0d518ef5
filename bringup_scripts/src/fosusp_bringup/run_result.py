"""How a run played by the launcher ended: its outcome and every node's summary of it.

:class:`RunOutcome` is the label of the run's final state, or the launcher's own (refused, timed
out); :class:`RunResult` carries it with the refusal or stop cause as codes, the nodes' run
summaries and the timing. :meth:`fosusp_bringup.graph.Graph.run` returns one; the session's
record (:class:`fosusp_bringup.session.RunRecord`) holds one beside the bag.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from fosusp_core.contract import Refusal, RunState, StopCause

__all__ = ["RunOutcome", "RunResult"]


class RunOutcome(StrEnum):
    """How a run ended as the launcher saw it: the label of its final state
    (:attr:`fosusp_core.contract.RunState.label`), or that it was refused or timed out."""

    RUNNING = "running"
    """Started and not yet ended (the result of :meth:`Graph.start_run`)."""
    FINISHED = RunState.FINISHED.label
    FAULT = RunState.FAULT.label
    ESTOP = RunState.ESTOP.label
    REFUSED = "refused"
    """The actuator refused the start request: nothing moved."""
    TIMEOUT = "timeout"
    """No end of run within the wait."""

    @classmethod
    def of(cls, state: RunState) -> RunOutcome:
        """The outcome of a run that ended in the final ``state``."""
        return cls(state.label)


@dataclass(frozen=True, eq=False)
class RunResult:
    """How a run ended: its outcome and every node's summary (the data is in its bag: the session's record).

    Attributes
    ----------
    run_id : str
        The run's id (its bag's folder name).
    accepted : bool
        False if the actuator refused the run (``message`` says why: an unsafe profile names the
        first offending time and value); nothing moved then.
    outcome : RunOutcome
        ``FINISHED``, ``ESTOP``, ``FAULT``, ``REFUSED`` or ``TIMEOUT``.
    reason : str
        Why the run ended as it did (the fault's reason for a failed run).
    message : str
        The actuator's answer to the start request.
    summaries : dict
        Node name -> its run summary (from ``/rig/run/summary``), for the nodes that gave one.
    wall_time : float
        Wall time from the start request to the end of the run [s].
    duration : float
        Planned length of the run, ramps included [s of bench time].
    t_start : float
        ``time.perf_counter()`` at the start request (launcher process).
    """

    run_id: str
    accepted: bool
    outcome: RunOutcome
    reason: str
    message: str
    summaries: dict[str, dict[str, Any]] = field(default_factory=dict)
    wall_time: float = 0.0
    duration: float = 0.0
    t_start: float = 0.0
    refusal: Refusal = Refusal.ACCEPTED
    """Why the run was refused (:class:`fosusp_core.contract.Refusal`); ``ACCEPTED`` otherwise."""
    cause: StopCause = StopCause.NONE
    """Why an accepted run stopped before its planned end (:class:`fosusp_core.contract.StopCause`):
    decide on this, not on ``reason``. ``NONE`` for a run that ran to its end, and for a timeout."""

    @property
    def failed(self) -> bool:
        return self.outcome is not RunOutcome.FINISHED

    def sequence_gaps(self) -> dict[str, int]:
        """``node.stream`` -> sequence gaps seen by that node in this run."""
        out: dict[str, int] = {}
        for node, summary in self.summaries.items():
            for stream, n in summary.get("sequence_gaps", {}).items():
                out[f"{node}.{stream}"] = int(n)
        return out
