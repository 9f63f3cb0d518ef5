"""What a bench session hands back: a run's record (:class:`RunRecord`), or its refusal (:class:`RunRefused`).

Import them from :mod:`fosusp_bringup.session`, which gives both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import Refusal, StopCause

from fosusp_bringup.graph import RunOutcome, RunResult
from fosusp_bringup.graph_error import GraphError, GraphFailure

if TYPE_CHECKING:
    from fosusp_core.records import RunData

__all__ = ["RunRecord", "RunRefused"]


class RunRefused(GraphError):
    """The bench refused a run: :attr:`code` says why (decide on it), ``str()`` in one line."""

    failure = GraphFailure.RUN_REFUSED

    def __init__(self, code: Refusal, message: str, bag: Path | None = None) -> None:
        super().__init__(message)
        self.code = code
        self.bag = bag
        """The (empty) bag the refused run left, with the refusal in its manifest."""

    def __reduce__(self) -> tuple[Any, ...]:  # pickle and copy: the arguments are not BaseException's
        return (type(self), (self.code, str(self), self.bag), self.__dict__)


@dataclass(frozen=True, eq=False)
class RunRecord:
    """A run played on the bench, and its one record: the bag.

    Attributes
    ----------
    run_id : str
        The run's id (its bag folder's name).
    outcome : RunOutcome
        ``FINISHED``, ``FAULT``, ``ESTOP`` or ``TIMEOUT`` (:class:`fosusp_bringup.graph.RunOutcome`).
    reason : str
        Why it ended so.
    bag : Path
        The run's bag folder (rosbag2 MCAP).
    duration : float
        Planned length of the run, ramps included [s of bench time].
    wall_time : float
        Wall time from the start request to the end of the run [s].
    planned : int
        Samples the plan has at the graph's rate, ramps included (``RunProgress.planned``).
    """

    run_id: str
    outcome: RunOutcome
    reason: str
    bag: Path
    duration: float
    wall_time: float
    result: RunResult = field(repr=False)
    planned: int = field(kw_only=True)

    @property
    def commands(self) -> int | None:
        """Commands the run controller sent (its summary's count); None without its summary."""
        return _count(self.result.summaries, "actuator", "commands")

    @property
    def samples(self) -> int | None:
        """Samples acquired in the run: the simulated rig's, else the DAQ's; None without either summary."""
        rig = _count(self.result.summaries, "sim_rig", "samples")
        return rig if rig is not None else _count(self.result.summaries, "daq", "samples")

    @property
    def failed(self) -> bool:
        return self.outcome is not RunOutcome.FINISHED

    @property
    def cause(self) -> StopCause:
        """Why the run stopped before its planned end (``NONE``: it did not); decide on this, not on ``reason``."""
        return self.result.cause

    @cached_property
    def data(self) -> RunData:
        """The bag read into arrays (:func:`fosusp_core.records.read_run`)."""
        from fosusp_core.records import read_run

        return read_run(self.bag)

    @cached_property
    def summaries(self) -> dict[str, dict[str, Any]]:
        """Every node's summary of the run, as recorded in the bag."""
        from fosusp_core.records import run_summaries

        return run_summaries(self.data, self.run_id)


def _count(summaries: dict[str, dict[str, Any]], node: str, key: str) -> int | None:
    value = summaries.get(node, {}).get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return None
    return int(value)
