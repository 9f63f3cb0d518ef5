"""Pacing of the actuator's command stream on the rig's samples, and the feedback watchdog.

The run controller streams a checked plan (:func:`fosusp_core.actuation.plan_run`) one
command at a time (:func:`fosusp_core.actuation.next_command`). What it sends *when* is
decided here, by :class:`CommandPacer`, which never reads a clock: every method takes the
current time ``now`` (monotonic seconds) and the input that arrived, and returns the commands
to send now, in order.

- At the start, command 0 and ``lead`` more go out (:meth:`CommandPacer.start`): the rig then
  waits for the circuit model only, and in realtime a command is there before its tick even
  when the sender is a little late.
- Sample ``k`` of the run arriving releases commands up to ``k + 1 + lead``
  (:meth:`CommandPacer.on_samples`, catching up when samples were skipped). ``k`` counts from
  the run's first sample: a continuous acquisition (the cDAQ numbers its samples on from
  activation) paces the same way.
- A stop (e-stop, stop request, rig fault, lost feedback; :meth:`CommandPacer.request_stop`)
  starts at the first command not yet sent, so it reaches the rig at most ``lead`` samples later.
- No sample for ``watchdog_timeout`` (:meth:`CommandPacer.watchdog`) stops the run as a FAULT;
  nothing paces the stream any more, so the caller then plays the stop on its own clock, one
  :meth:`CommandPacer.next` per sample period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fosusp_core.actuation import PHASE_DONE, Command, StreamState, next_command, start_stream
from fosusp_core.contract import SAMPLES_TOPIC, RunState, StopCause
from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from fosusp_core.actuation import CommandPlan

__all__ = ["Trip", "CommandPacer"]


@dataclass(frozen=True)
class Trip:
    """The feedback watchdog tripped.

    Attributes
    ----------
    reason : str
        Why (the stop reason when this trip started the stop).
    stopping : bool
        This trip started the stop; False when a stop was under way already.
    """

    reason: str
    stopping: bool


class CommandPacer:
    """What to send, and when, for one run (see the module notes).

    Parameters
    ----------
    plan : CommandPlan
        The run's checked commands.
    lead : int
        Commands sent ahead of the last sample received (>= 0).
    watchdog_timeout : float
        Time without feedback samples before a stop [s] (> 0).
    now : float
        When the run starts (monotonic) [s]; the watchdog counts from here until the first sample.
    wall : float
        The wall-clock time at ``now`` [s, Unix] (command stamps, the stop's time in the summary).

    Attributes
    ----------
    state : StreamState
        Where the stream is (``state.index``: the next command to send).
    stop_reason : str
        Why the run is stopping ("" while it is not).
    outcome : RunState
        How the run ends once it stops (FINISHED unless a stop said otherwise).
    cause : StopCause
        Why it stops (``NONE`` while it is not stopping, and when it runs to its end).
    seq0 : int or None
        The sequence number of the run's first sample, once one has arrived.
    self_paced : bool
        The watchdog tripped: the samples no longer pace the stream, :meth:`next` does.
    peaks : list of float
        Largest ``|z|`` [m], ``|v|`` [m/s], ``|a|`` [m/s^2] sent so far.

    Examples
    --------
    >>> import numpy as np
    >>> from fosusp_core.actuation import ActuatorLimits, plan_run
    >>> limits = ActuatorLimits(stroke=0.1, velocity=1.0, acceleration=100.0)
    >>> plan = plan_run(np.zeros(100), 1000.0, limits, ramp_in=0.0, ramp_out=0.0)
    >>> pacer = CommandPacer(plan, lead=3, watchdog_timeout=0.5, now=0.0, wall=0.0)
    >>> [c.index for c in pacer.start()]
    [0, 1, 2, 3]
    >>> [c.index for c in pacer.on_samples(0, 2, now=0.002)]  # samples 0 and 1: up to 1 + 1 + 3
    [4, 5]
    """

    def __init__(self, plan: CommandPlan, *, lead: int, watchdog_timeout: float, now: float, wall: float) -> None:
        if lead < 0:
            raise ParameterError("lead", lead, "0 or more commands")
        if not (math.isfinite(watchdog_timeout) and watchdog_timeout > 0):
            raise ParameterError("watchdog_timeout", watchdog_timeout, "a finite time > 0 s")
        self.plan = plan
        self.lead = int(lead)
        self.watchdog_timeout = float(watchdog_timeout)
        self.t0 = now
        self.wall0 = wall
        self.state: StreamState = start_stream()
        self.last_feedback = now
        self.stop_reason = ""
        self.outcome = RunState.FINISHED
        self.cause = StopCause.NONE
        self.stop_index = -1
        self.stop_at: float | None = None
        self.self_paced = False
        self.peaks = [0.0, 0.0, 0.0]
        self.seq0: int | None = None
        self.done_index: int | None = None
        """The index of the DONE command, once sent: the run has ended."""

    @property
    def ended(self) -> bool:
        """The DONE command has been sent."""
        return self.done_index is not None

    # ------------------------------------------------------------------ the stream
    def start(self) -> list[Command]:
        """The commands to send when the run starts: command 0 (the rig starts on it) and the lead."""
        return self._send_through(self.lead)

    def on_samples(self, first: int, count: int, *, now: float) -> list[Command]:
        """Samples ``first .. first + count - 1`` arrived at ``now``: the commands they release.

        They are also the watchdog's feedback. Once the watchdog has tripped, samples are
        ignored (the stop plays on the caller's clock).
        """
        if self.ended or self.self_paced:
            return []
        self.last_feedback = now
        # The simulated rig numbers each run from 0 and makes sample k only from command k, so its
        # numbers never reach the commands sent. A continuous hardware acquisition numbers on from
        # activation: a first number at or beyond the commands sent is that clock (pacing on 123450
        # would send the whole run at once), and the run is paced from it. A number below the base
        # is a restarted sequence.
        if self.seq0 is None:
            self.seq0 = first if first >= self.state.index else 0
        elif first < self.seq0:
            self.seq0 = 0
        last = first + count - 1 - self.seq0
        return self._send_through(last + 1 + self.lead)  # sample k answers command k

    def next(self) -> Command | None:
        """One more command (self-paced, or to drain the stream); None once the run has ended."""
        return None if self.ended else self._emit()

    def drain(self) -> list[Command]:
        """Every command left, to the end (a stop requested first makes them a smooth stop)."""
        out = []
        while (cmd := self.next()) is not None:
            out.append(cmd)
        return out

    def due_wall(self, index: int) -> float:
        """When command ``index`` is due on the bench's wall clock [s, Unix] (its stamp)."""
        return self.wall0 + index / self.plan.fs

    # ------------------------------------------------------------------ stops
    def request_stop(self, reason: str, outcome: int, *, cause: int, now: float) -> bool:
        """Stop smoothly from the next command sent; True if this started the stop.

        Parameters
        ----------
        reason : str
            Why (non-empty); the run's reason from now on.
        outcome : int
            The :class:`~fosusp_core.contract.RunState` the run ends in (FINISHED, ESTOP, FAULT).
        cause : int
            The :class:`~fosusp_core.contract.StopCause` (not ``NONE``): why, as a code.
        now : float
            The current time (monotonic) [s].
        """
        if self.ended or self.stop_reason:
            return False
        if not reason:
            raise ParameterError("reason", reason, "a non-empty stop reason")
        if StopCause(cause) is StopCause.NONE:
            raise ParameterError("cause", "NONE", "the StopCause of the stop")
        self.stop_reason, self.outcome, self.cause = reason, RunState(outcome), StopCause(cause)
        self.stop_index, self.stop_at = self.state.index, now
        return True

    def quiet(self, now: float) -> float:
        """Time since the last feedback sample [s]."""
        return now - self.last_feedback

    def watchdog(self, now: float) -> Trip | None:
        """A :class:`Trip` when no feedback came for ``watchdog_timeout`` (once), else None.

        A trip stops the run as a FAULT (unless it is stopping already) and makes the stream
        self-paced: the caller then sends :meth:`next` once per sample period.
        """
        if self.ended or self.self_paced:
            return None
        quiet = self.quiet(now)
        if not quiet > self.watchdog_timeout:
            return None
        reason = f"no feedback on {SAMPLES_TOPIC} for {quiet:.3f} s (watchdog {self.watchdog_timeout:g} s)"
        stopping = self.request_stop(reason, RunState.FAULT, cause=StopCause.FEEDBACK_LOST, now=now)
        self.self_paced = True
        return Trip(reason, stopping)

    # ------------------------------------------------------------------ the end
    @property
    def final_state(self) -> RunState:
        """The state the run ends (or would end) in."""
        return self.outcome if self.stop_reason else RunState.FINISHED

    def summary(self, now: float) -> dict[str, object]:
        """The pacing part of the run's summary at ``now``.

        Returns
        -------
        dict
            ``outcome`` (``finished``, ``estop`` or ``fault``), ``reason``, ``cause`` (the
            :class:`~fosusp_core.contract.StopCause`'s name, ``none`` for a run to its end),
            ``commands`` (the
            DONE command's index: the commands played), ``planned_samples``,
            ``planned_duration_s``, ``stop_index`` (-1: no stop), ``stop_wall_time`` (0: no
            stop) and ``wall_time_s``.
        """
        return {
            "outcome": self.final_state.label,
            "reason": self.stop_reason or "finished",
            "cause": self.cause.label,
            "commands": self.done_index if self.done_index is not None else self.state.index,
            "planned_samples": len(self.plan),
            "planned_duration_s": self.plan.duration,
            "stop_index": self.stop_index,
            "stop_wall_time": self.wall0 + (self.stop_at - self.t0) if self.stop_at is not None else 0.0,
            "wall_time_s": now - self.t0,
        }

    # ------------------------------------------------------------------ internals
    def _send_through(self, limit: int) -> list[Command]:
        out = []
        while not self.ended and self.state.index <= limit:
            out.append(self._emit())
        return out

    def _emit(self) -> Command:
        cmd, self.state = next_command(self.plan, self.state, stop=self.stop_reason)
        pk = self.peaks
        pk[0], pk[1], pk[2] = max(pk[0], abs(cmd.z)), max(pk[1], abs(cmd.v)), max(pk[2], abs(cmd.a))
        if cmd.phase == PHASE_DONE:
            self.done_index = cmd.index
        return cmd
