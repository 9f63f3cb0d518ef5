"""The bench session's status stream as pure steps: what changed, the one cause, a run's progress.

Three topics report the bench's state (:attr:`SessionStatus.source`): ``rig`` (``/rig/status``,
about ten times a second from the simulated rig; the lab's graph has none), ``daq``
(``/rig/daq/status``, on changes and every ``status_period``, 0.2 s, during a run, with the
samples it acquired in the run) and ``run`` (the run controller, ``/rig/actuator/status``, on
changes and twice a second). :func:`stream_step` folds each message into the stream's state
(:class:`StreamState`) and says what the session tells its clients (:class:`StreamEvent`):

- the status with one cause. The run controller decides why a run stopped: once its status
  gives a cause, every status about that run carries it (an e-stop is ``ESTOP`` on the rig's
  FINISHED too, whose own status only saw the actuator come to rest); before that, a node's
  own (a guard trip the rig saw first). The state is the node's own, as reported. IDLE and
  ARMED say nothing about a run's stop and keep their own cause;
- whether it is a change: state, cause or run id differ from the last status of its source
  (the repeats of an unchanged state are not);
- the progress of the run the session plays (:class:`RunProgress`, once :func:`stream_planned`
  named it): bench time, commands sent, samples the rig produced (on a graph with no rig
  status, the samples the DAQ acquired), of those planned, and why it stopped;
  :func:`progress_due` throttles a listener to the period it chose, :func:`progress_text` says
  it in a line.

Everything here is a pure function of its arguments, clocks included (``now``, monotonic [s]).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import KW_ONLY, dataclass, field, replace

from fosusp_core.contract import RunState, StopCause

__all__ = [
    "RIG_GRACE_S",
    "PlannedRun",
    "ProgressTick",
    "RunProgress",
    "SessionStatus",
    "StreamEvent",
    "StreamState",
    "progress_due",
    "progress_text",
    "samples_text",
    "stream_over",
    "stream_planned",
    "stream_start",
    "stream_step",
]

RIG_GRACE_S = 1.0
"""After the run controller's final status, the longest wait for the last sample count (the rig's,
or the DAQ's on a graph without a rig status) before a run's progress is over [s]: a node that is
gone sends none."""

_NO_STOP_STATES = frozenset({RunState.IDLE, RunState.ARMED})


@dataclass(frozen=True)
class SessionStatus:
    """The state of one node, as the session tells it (the status stream).

    Attributes
    ----------
    source : str
        ``rig`` (``/rig/status``), ``daq`` (``/rig/daq/status``) or ``run`` (the run controller).
    state : RunState
        The node's state, as it reports it.
    run_id, reason : str
        The run it concerns and why (FAULT, ESTOP, FINISHED), as reported.
    bench_time : float
        Bench time of the run [s].
    samples : int
        Samples (the rig's, the DAQ's) or commands (the run controller's) of the run so far.
    cause : StopCause
        Why the run stopped or the node faulted (:class:`fosusp_core.contract.StopCause`;
        decide on this, not on ``reason``): the run controller's cause of the run once it has one.
    """

    source: str
    state: RunState
    run_id: str
    reason: str
    bench_time: float
    samples: int
    cause: StopCause = StopCause.NONE


@dataclass(frozen=True)
class RunProgress:
    """Where a run is.

    Attributes
    ----------
    run_id : str
        The run.
    state : RunState
        The run controller's state of it.
    bench_time : float
        Bench time of the run so far [s], at most ``duration``.
    duration : float
        Planned length of the run, ramps included [s of bench time].
    commands : int
        Commands the run controller has sent (the actuator plays them a few samples ahead of
        the rig's samples); at the run's end, the commands it played.
    samples : int or None
        Samples the rig has produced in the run (what the DAQ records); on a graph without a
        rig status (the lab's), the samples the DAQ has acquired in the run. None until the
        rig (the DAQ) reports on the run.
    planned : int
        Samples (and commands) the run plans: a run that ends as planned plays them all.
    cause : StopCause
        Why the run stops: ``NONE`` while it goes on as planned and when it ran to its end.
    """

    run_id: str
    state: RunState
    bench_time: float
    duration: float
    _: KW_ONLY
    commands: int = 0
    samples: int | None = None
    planned: int = 0
    cause: StopCause = StopCause.NONE


@dataclass(frozen=True, kw_only=True)
class PlannedRun:
    """The run the session plays: its id, planned length [s] and planned samples."""

    run_id: str
    duration: float
    samples: int


@dataclass(frozen=True, kw_only=True)
class StreamState:
    """The status stream's state (:func:`stream_start`; new ones from :func:`stream_step`).

    Attributes
    ----------
    told : mapping
        Source -> its last status, as told.
    run_cause : tuple
        The run controller's latest run and its cause so far (``NONE``: none yet).
    run : PlannedRun or None
        The run the session plays (:func:`stream_planned`).
    progress : RunProgress or None
        That run's latest progress.
    final_at : float or None
        When the run controller's final status of it came (monotonic [s]).
    ended : bool
        Its last progress has been given.
    """

    told: Mapping[str, SessionStatus] = field(default_factory=dict)
    run_cause: tuple[str, StopCause] = ("", StopCause.NONE)
    run: PlannedRun | None = None
    progress: RunProgress | None = None
    final_at: float | None = None
    ended: bool = False


@dataclass(frozen=True)
class StreamEvent:
    """What one status message makes the session tell.

    Attributes
    ----------
    status : SessionStatus
        The status as told (its cause the run's, see the module notes).
    changed : bool
        Its state, cause or run id differ from the last status of its source.
    progress : RunProgress or None
        The planned run's progress after it; None with no run to tell of (none planned, none
        of its statuses yet, or its last progress given already).
    last : bool
        ``progress`` is the run's last.
    """

    status: SessionStatus
    changed: bool
    progress: RunProgress | None = None
    last: bool = False


@dataclass(frozen=True, kw_only=True)
class ProgressTick:
    """A progress listener's last progress: when [s, monotonic], of which run, in which state."""

    at: float | None = None
    run_id: str = ""
    state: RunState | None = None


def stream_start() -> StreamState:
    """The state of a stream that has seen nothing.

    Examples
    --------
    >>> stream_start().told
    {}
    """
    return StreamState()


def stream_planned(state: StreamState, run: PlannedRun) -> StreamState:
    """``state`` with ``run`` as the run the session plays (its progress starts over).

    Examples
    --------
    >>> stream_planned(stream_start(), PlannedRun(run_id="a", duration=2.0, samples=2000)).run.samples
    2000
    """
    return replace(state, run=run, progress=None, final_at=None, ended=False)


def stream_step(state: StreamState, status: SessionStatus, *, now: float) -> tuple[StreamEvent, StreamState]:
    """Fold one status message (``status``, its cause as the node reported it) into the stream.

    Parameters
    ----------
    state : StreamState
        The stream so far.
    status : SessionStatus
        The message, as received.
    now : float
        When it came (monotonic) [s].

    Returns
    -------
    StreamEvent
        The status as told, whether it changed, and the planned run's progress.
    StreamState
        The new state.

    Examples
    --------
    >>> s = stream_start()
    >>> estop = SessionStatus("run", RunState.RAMPING_DOWN, "a", "e-stop", 1.0, 900, StopCause.ESTOP)
    >>> e, s = stream_step(s, estop, now=0.0)
    >>> e, s = stream_step(s, SessionStatus("rig", RunState.FINISHED, "a", "finished", 1.5, 1400), now=0.1)
    >>> e.status.state.label, e.status.cause.label, e.changed
    ('finished', 'estop', True)
    >>> stream_step(s, SessionStatus("rig", RunState.FINISHED, "a", "finished", 1.5, 1400), now=0.2)[0].changed
    False
    """
    run_cause = _run_cause(state.run_cause, status)
    told = replace(status, cause=_told_cause(status, run_cause))
    last = state.told.get(status.source)
    changed = last is None or (last.state, last.cause, last.run_id) != (told.state, told.cause, told.run_id)
    new = replace(state, told={**state.told, status.source: told}, run_cause=run_cause)
    progress, new = _progress(new, now)
    return StreamEvent(told, changed, progress, progress is not None and new.ended), new


def stream_over(state: StreamState, now: float) -> bool:
    """The planned run's progress is over at ``now``: its last progress was given, or the run
    controller's final status came :data:`RIG_GRACE_S` ago (no rig status will complete it).

    Examples
    --------
    >>> stream_over(stream_start(), 0.0)
    False
    """
    return state.ended or (state.final_at is not None and now - state.final_at >= RIG_GRACE_S)


def progress_due(tick: ProgressTick, event: StreamEvent, *, now: float, period: float) -> tuple[bool, ProgressTick]:
    """Whether a progress listener that wants one every ``period`` [s] gets ``event``'s progress.

    It does when ``period`` has passed since its last one, and always for a new run, a new
    state of the run and the run's last progress.

    Returns
    -------
    bool
        Tell it.
    ProgressTick
        The listener's new tick (unchanged when not told).

    Examples
    --------
    >>> status = SessionStatus("run", RunState.RUNNING, "a", "", 0.1, 100)
    >>> event = StreamEvent(status, False, RunProgress("a", RunState.RUNNING, 0.1, 2.0))
    >>> due, tick = progress_due(ProgressTick(), event, now=0.0, period=0.5)
    >>> due, progress_due(tick, event, now=0.2, period=0.5)[0], progress_due(tick, event, now=0.5, period=0.5)[0]
    (True, False, True)
    """
    p = event.progress
    if p is None:
        return False, tick
    due = tick.at is None or event.last or (p.run_id, p.state) != (tick.run_id, tick.state) or now - tick.at >= period
    return due, (ProgressTick(at=now, run_id=p.run_id, state=p.state) if due else tick)


def progress_text(progress: RunProgress) -> str:
    """A run's progress in a line, units in the text: its bench time of its duration and its samples.

    Parameters
    ----------
    progress : RunProgress
        The run's progress.

    Returns
    -------
    str
        ``"12.3 s of 20.0 s, 12300/20000 samples"``; without a sample count yet, the samples
        are said to be not reported.

    Examples
    --------
    >>> p = RunProgress("a", RunState.RUNNING, 12.3, 20.0, samples=12300, planned=20000)
    >>> progress_text(p)
    '12.3 s of 20.0 s, 12300/20000 samples'
    >>> progress_text(replace(p, samples=None))
    '12.3 s of 20.0 s, samples not reported yet'
    """
    return f"{progress.bench_time:.1f} s of {progress.duration:.1f} s, {samples_text(progress)}"


def samples_text(progress: RunProgress) -> str:
    """A run's samples of those planned, in words (:func:`progress_text` without the bench time).

    Examples
    --------
    >>> samples_text(RunProgress("a", RunState.RUNNING, 1.2, 2.0, samples=1200, planned=2000))
    '1200/2000 samples'
    """
    if progress.samples is None:
        return "samples not reported yet"
    return f"{progress.samples}/{progress.planned} samples"


def _run_cause(known: tuple[str, StopCause], status: SessionStatus) -> tuple[str, StopCause]:
    """The run controller's latest run and its cause, after ``status``."""
    if status.source != "run" or not status.run_id:
        return known
    cause = StopCause.of_run(status.state, status.cause)
    if status.run_id != known[0] or cause is not StopCause.NONE:
        return status.run_id, cause
    return known


def _told_cause(status: SessionStatus, run_cause: tuple[str, StopCause]) -> StopCause:
    """The one cause a status is told with (see the module notes)."""
    run_id, cause = run_cause
    if status.state in _NO_STOP_STATES or status.run_id != run_id or cause is StopCause.NONE:
        return status.cause
    return cause


def _progress(state: StreamState, now: float) -> tuple[RunProgress | None, StreamState]:
    """The planned run's progress from the last statuses told, and the state that keeps it."""
    plan = state.run
    if plan is None or state.ended:
        return None, state
    of_run = {src: s for src, s in state.told.items() if s.run_id == plan.run_id}
    run = of_run.get("run")
    if run is None:
        return None, state
    # Whose count the samples are: the rig's where the graph has a rig status, else the DAQ's.
    counter = of_run.get("rig") if "rig" in state.told else of_run.get("daq")
    cause = run.cause
    if cause is StopCause.NONE:  # a fault another node saw first, before the run controller stops for it
        cause = next((s.cause for s in of_run.values() if s.state is RunState.FAULT), StopCause.NONE)
    progress = RunProgress(
        plan.run_id,
        run.state,
        min(max(s.bench_time for s in (run, counter) if s is not None), plan.duration),
        plan.duration,
        commands=run.samples,
        samples=counter.samples if counter is not None else None,
        planned=plan.samples,
        cause=cause,
    )
    final_at = state.final_at if state.final_at is not None or not run.state.final else now
    new = replace(state, progress=progress, final_at=final_at)
    # The rig's own end (a count of its samples as full as the commands) completes the run's
    # progress; a FAULT it reports on detection does not, and a rig gone sends nothing more.
    # The DAQ stays ARMED: its count as full as the commands completes it.
    counted = counter is None or (counter.samples >= run.samples and (counter.source == "daq" or counter.state.final))
    ended = run.state.final and (counted or stream_over(new, now))
    return progress, replace(new, ended=ended)
