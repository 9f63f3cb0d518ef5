"""Run control of the simulated rig: lockstep stepping, the realtime tick, fault watchdogs, statistics.

The simulated rig plays sample ``k`` of a run from command ``k`` and steps ``k -> k+1`` with
the drive current the circuit model answered sample ``k`` with. :class:`RigRun` decides, for
one run, *when* to step and *with what*; it never reads a clock, sleeps or touches the model.
Every method takes the current time ``now`` (monotonic seconds, one clock for the whole run)
and the inputs that arrived, and returns a decision the caller acts on:

- :meth:`RigRun.step` (``lockstep``): the next :class:`Step` once the circuit state answering
  sample ``k`` and command ``k + 1`` are both there, else None (wait);
- :meth:`RigRun.tick` (``realtime``): the :class:`Step` of the tick at :attr:`RigRun.deadline`
  with whatever has arrived; a missing input is a deadline miss (the last value is held), and
  ``missing_limit`` consecutive missing circuit states raise a :class:`Fault`;
- :meth:`RigRun.watch` (``lockstep``): an :class:`Alarm` when a circuit state or a command is
  overdue (``circuit_timeout`` with the circuit model not alive, ``stall_timeout`` in any case,
  ``command_timeout``).

Once faulted the drive is off: every later step applies no current, whatever the circuit model
says, and the rig keeps stepping on the actuator's commands while the actuator ramps to rest.
The run's statistics (latency from publishing a sample to its circuit state, deadline misses
and when they came, the fault and when it was detected) come from :meth:`RigRun.summary`. Wall
times in it are the run's monotonic times shifted by its start (``wall0 - t0``).

A run starts on command 0 (:func:`starts_run`); command 0 of another run while one is on the
rig ends that one as a fault of the rig's own (:meth:`RigRun.superseded`). How a run ended, its
final state, reason and cause, is a :class:`RunEnd` (:meth:`RigRun.end`). Between runs,
:func:`arming` decides what the rig shows: ARMED once its loop is wired, the last run's outcome
while it stays wired, IDLE with what it waits for when it is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from fosusp_core.actuation import PHASE_DONE, PHASE_PROFILE, PHASE_STOPPING
from fosusp_core.contract import CIRCUIT_STATE_TOPIC, SAMPLES_TOPIC, RunState, StopCause
from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from collections.abc import Collection, Sequence

    from numpy.typing import NDArray

__all__ = [
    "RigMode",
    "RigTiming",
    "Fault",
    "Step",
    "Alarm",
    "RunEnd",
    "RigRun",
    "starts_run",
    "arming",
    "load_limit_reason",
    "latency_summary",
    "misses_per_second",
]

RigMode = Literal["lockstep", "realtime"]
"""The loop pacing: deterministic and as fast as the graph allows, or on the wall clock."""


@dataclass(frozen=True)
class RigTiming:
    """The rig's loop timing and fault limits (the sim_rig node's parameters of the same names).

    Attributes
    ----------
    dt : float
        Sample period [s].
    circuit_timeout : float
        Lockstep: a circuit state this late, from a circuit model that is not alive, is missing [s].
    stall_timeout : float
        Lockstep: a circuit state this late is missing, alive or not [s].
    command_timeout : float
        Time an actuator command may take before the run ends [s].
    missing_limit : int
        Realtime: consecutive cycles without circuit state before FAULT.
    deadline_tolerance : float
        Realtime: a sample published later than this after its tick misses its deadline [s].
    spin_margin : float
        Realtime: the caller polls (does not block) this long before each tick [s].
    """

    dt: float
    circuit_timeout: float = 0.03
    stall_timeout: float = 5.0
    command_timeout: float = 2.0
    missing_limit: int = 20
    deadline_tolerance: float = 5e-4
    spin_margin: float = 2e-4

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ParameterError("dt", self.dt, "a finite sample period > 0 s")
        for name in ("circuit_timeout", "stall_timeout", "command_timeout"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(name, value, "a finite time > 0 s")
        for name in ("deadline_tolerance", "spin_margin"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(name, value, "a finite time >= 0 s")
        if self.missing_limit < 1:
            raise ParameterError("missing_limit", self.missing_limit, "at least 1 cycle")


@dataclass(frozen=True)
class Fault:
    """A fault raised now: report it, switch the drive off (its pending commands too).

    Attributes
    ----------
    kind : StopCause
        What happened: one of the rig's causes (``CIRCUIT_NOT_ALIVE``, ``CIRCUIT_STALLED``,
        ``CIRCUIT_MISSING``, ``COMMAND_TIMEOUT``), or the circuit model's own fault
        (``GUARD_TRIP``, ``CIRCUIT_ERROR``). Decide on this, not on :attr:`reason`.
    reason : str
        One line for the status and the log.
    due : float
        When the input that is missing was due (monotonic) [s].
    at : float
        When the fault was detected (monotonic) [s].
    """

    kind: StopCause
    reason: str
    due: float
    at: float

    @property
    def ends_run(self) -> bool:
        """The run ends with this fault (no command came); else it goes on, drive off."""
        return self.kind is StopCause.COMMAND_TIMEOUT


@dataclass(frozen=True)
class Step:
    """Step the rig ``k -> k+1``, then produce sample ``k + 1`` unless the run is done.

    Attributes
    ----------
    k : int
        The sample the step leaves.
    current : float
        Drive current to apply over the step [A] (0 once the run has faulted).
    command : float
        Servo command of sample ``k + 1`` [m] (the held one when it is missing).
    phase : int
        Its phase (:mod:`fosusp_core.actuation` ``PHASE_*``).
    done : bool
        The run ends after the step: no sample ``k + 1``.
    ramping_down : bool
        The actuator began its stop with this command (report RAMPING_DOWN, unless faulted).
    fault : Fault or None
        A fault this step raised: report it and switch the drive off before stepping
        (``current`` is what the drive applies over the step).
    """

    k: int
    current: float
    command: float
    phase: int
    done: bool = False
    ramping_down: bool = False
    fault: Fault | None = None


@dataclass(frozen=True)
class Alarm:
    """What the lockstep watchdog found.

    Attributes
    ----------
    fault : Fault or None
        A fault raised now (None when the run had faulted already).
    end : bool
        The run ends now (no command came in time); else step on (the drive is off).
    """

    fault: Fault | None
    end: bool


@dataclass(frozen=True)
class RunEnd:
    """How a run on the rig ended (its summary and its last status).

    Attributes
    ----------
    state : RunState
        FAULT when the run faulted or the rig abandoned it, else FINISHED.
    reason : str
        Why: the fault's reason, the rig's own when it abandoned the run, "" for a run that
        ran to the actuator's DONE command.
    cause : StopCause
        The fault's kind; ``RIG_FAULT`` for a run the rig abandoned unfaulted; ``NONE`` else.
    """

    state: RunState
    reason: str
    cause: StopCause

    @property
    def outcome(self) -> str:
        """``"fault"`` or ``"finished"`` (the summary's ``outcome``: the label of :attr:`state`)."""
        return self.state.label


def load_limit_reason(tyre_load: float, static_load: float, limit: float) -> str | None:
    """Why the rig's load limit detector trips on this sample, or None.

    The load cell under the tyre carries the static wheel load less the dynamic tyre load
    ``kt (zu - zr)`` (positive while the tyre extends): that is the force the actuator pushes
    with. Like the servo controller's limit detector on its load channel, the rig faults the run
    when its magnitude exceeds ``limit``, and the run controller ramps to rest.

    Parameters
    ----------
    tyre_load : float
        Dynamic tyre load [N].
    static_load : float
        Static wheel load ``(ms + mu) g`` [N].
    limit : float
        Load limit [N], > 0.

    Examples
    --------
    >>> load_limit_reason(-12000.0, 7232.0, 25000.0) is None
    True
    >>> load_limit_reason(-20000.0, 7232.0, 25000.0)[:73]
    'load limit: the actuator pushes 27232 N (static 7232 N, dynamic tyre load'
    """
    force = static_load - tyre_load
    if abs(force) <= limit:
        return None
    return (
        f"load limit: the actuator pushes {force:.0f} N (static {static_load:.0f} N, dynamic tyre load "
        f"{tyre_load:+.0f} N), beyond its limit of {limit:g} N"
    )


def starts_run(seq: int, phase: int) -> bool:
    """Command ``seq`` of ``phase`` starts a run: command 0 of a stream that has something to play.

    Examples
    --------
    >>> starts_run(0, PHASE_PROFILE), starts_run(0, PHASE_DONE), starts_run(1, PHASE_PROFILE)
    (True, False, False)
    """
    return seq == 0 and phase != PHASE_DONE


def arming(
    status: int,
    *,
    expected_readers: Collection[str],
    readers: Sequence[str],
    matched: int,
    command_writers: int,
    circuit_writers: int,
) -> tuple[RunState, str] | None:
    """What the rig shows between runs: ARMED only once its loop is wired.

    Wired: every reader of the samples the graph is meant to have is discovered and every
    discovered one is matched (a sample sent before a reader is matched never reaches it), and
    the actuator's and the circuit model's writers are matched. Called between runs only.

    Parameters
    ----------
    status : int
        The :class:`~fosusp_core.contract.RunState` the rig shows now.
    expected_readers : collection of str
        The nodes that must read the samples (parameter ``expected_readers``).
    readers : sequence of str
        The node of each discovered reader of the samples (this node's view of the graph may
        lag the launcher's, hence ``expected_readers``).
    matched : int
        Readers matched to the samples' writer.
    command_writers, circuit_writers : int
        Writers of the actuator's commands and of the circuit states matched to the rig's readers.

    Returns
    -------
    tuple of (RunState, str) or None
        ``(IDLE, "waiting for ...")`` while the loop is not wired; ``(ARMED, "")`` once it is,
        from IDLE or ARMED; None to keep showing the last run's outcome (FINISHED, FAULT) while
        the loop stays wired, until the next run starts.

    Examples
    --------
    >>> wired = dict(expected_readers={"daq"}, readers=["daq"], matched=1, command_writers=1, circuit_writers=1)
    >>> arming(RunState.IDLE, **wired)
    (<RunState.ARMED: 1>, '')
    >>> arming(RunState.FAULT, **wired) is None
    True
    >>> arming(RunState.FAULT, **{**wired, "circuit_writers": 0})
    (<RunState.IDLE: 0>, 'waiting for circuit state writer')
    """
    missing = []
    absent = sorted(set(expected_readers) - set(readers))
    if absent:
        missing.append(f"{SAMPLES_TOPIC} readers {', '.join(absent)}")
    if not readers or matched < len(readers):
        missing.append(f"{SAMPLES_TOPIC} readers ({matched} of {len(readers)} matched)")
    for writers, what in ((command_writers, "actuator command"), (circuit_writers, "circuit state")):
        if writers <= 0:
            missing.append(f"{what} writer")
    if missing:
        return RunState.IDLE, "waiting for " + ", ".join(missing)
    if status in (RunState.IDLE, RunState.ARMED):
        return RunState.ARMED, ""
    return None


class _Buffer:
    """A growing float array, amortised O(1) append."""

    def __init__(self) -> None:
        self.data: NDArray[np.float64] = np.empty(4096)
        self.n = 0

    def append(self, x: float) -> None:
        if self.n == self.data.size:
            self.data = np.concatenate([self.data, np.empty(self.data.size)])
        self.data[self.n] = x
        self.n += 1

    def values(self) -> NDArray[np.float64]:
        return self.data[: self.n]


def latency_summary(latency: NDArray[np.float64]) -> dict[str, float | int]:
    """Count, median, 99th percentile and maximum of latencies [s] (NaN when there are none).

    Examples
    --------
    >>> latency_summary(np.array([1e-3, 2e-3, 3e-3]))["p50"]
    0.002
    """
    lat = np.asarray(latency, dtype=float)
    if not lat.size:
        return {"count": 0, "p50": math.nan, "p99": math.nan, "max": math.nan}
    return {
        "count": int(lat.size),
        "p50": float(np.percentile(lat, 50)),
        "p99": float(np.percentile(lat, 99)),
        "max": float(lat.max()),
    }


def misses_per_second(missed: NDArray[np.float64], samples: int, dt: float) -> list[int]:
    """Deadline misses per second of bench time: one count per second the run lasted.

    Parameters
    ----------
    missed : ndarray
        The cycles ``k`` that missed.
    samples : int
        Samples produced (the run's length).
    dt : float
        Sample period [s].

    Examples
    --------
    >>> misses_per_second(np.array([0.0, 999.0, 1000.0]), 2500, 1e-3)
    [2, 1, 0]
    """
    seconds = (np.asarray(missed, dtype=float) * dt).astype(int)
    return [int(n) for n in np.bincount(seconds, minlength=int(math.ceil(samples * dt)))]


@dataclass
class _Tally:
    """The counts a run reports (see :meth:`RigRun.summary`)."""

    produced: int = 0
    late_circuit: int = 0
    late_command: int = 0
    missing_circuit: int = 0
    missing_command: int = 0
    late_publish: int = 0
    deadline_misses: int = 0
    missing_run: int = 0
    max_missing_run: int = 0
    max_write: float = 0.0
    latency: _Buffer = field(default_factory=_Buffer)
    missed_at: _Buffer = field(default_factory=_Buffer)


class RigRun:
    """One run of the simulated rig: what to step with and when (see the module notes).

    Parameters
    ----------
    timing : RigTiming
        The loop timing and fault limits.
    mode : {"lockstep", "realtime"}
        The loop pacing.
    now : float
        When command 0 arrived and the run started (monotonic) [s]; tick ``k`` is at
        ``now + k dt``.
    wall : float
        The wall-clock time at ``now`` [s, Unix], for the stamps and the summary's wall times.
    z0 : float
        Command 0 [m]; sample 0 is produced from it.

    Notes
    -----
    The caller produces sample 0 at once and tells :meth:`published` every time a sample goes
    out; then it feeds :meth:`command` and :meth:`circuit` as inputs arrive and acts on
    :meth:`step` (lockstep), :meth:`tick` (realtime) and :meth:`watch`.

    Examples
    --------
    >>> run = RigRun(RigTiming(1e-3), "lockstep", now=0.0, wall=0.0, z0=0.0)
    >>> run.published(0.0)
    >>> run.command(1, 0.001, 1, now=0.0005)
    >>> run.step() is None  # the circuit state answering sample 0 is not there yet
    True
    >>> run.circuit(0, 0.5, now=0.0008)
    >>> run.step()
    Step(k=0, current=0.5, command=0.001, phase=1, done=False, ramping_down=False, fault=None)
    """

    def __init__(self, timing: RigTiming, mode: RigMode, *, now: float, wall: float, z0: float) -> None:
        if mode not in ("lockstep", "realtime"):
            raise ParameterError("mode", mode, "'lockstep' or 'realtime'")
        self.timing = timing
        self.mode: RigMode = mode
        self.t0 = now
        self.wall0 = wall
        self.k = 0
        """The current sample (the last one produced)."""
        self.active = True
        """False once the run has ended (:meth:`end`)."""
        self.fault: Fault | None = None
        """The run's fault (the first one raised), or None."""
        self.stopping = False
        self.done_seq: int | None = None  # sequence number of the actuator's DONE command, once seen
        self.t_pub = now  # when the current sample went out
        self.last_command = z0
        self.last_command_at = now
        self.last_current = 0.0
        self.last_circuit_at: float | None = None
        self.commands: dict[int, tuple[float, int]] = {}  # seq -> (z, phase), not yet played
        self.currents: dict[int, float] = {}  # answered sample -> current [A], not yet applied
        self._sent: dict[int, float] = {}  # sample -> publish time, until its circuit state comes
        self._deadline: float | None = None  # realtime: the tick whose sample is being produced
        self._missed = False
        self.tally = _Tally()

    # ------------------------------------------------------------------ inputs
    def published(self, now: float) -> None:
        """Sample :attr:`k` went out at ``now``; in realtime this closes its tick's accounting."""
        self.t_pub = now
        self._sent[self.k] = now
        self.tally.produced += 1
        deadline, self._deadline = self._deadline, None
        if deadline is None:
            return
        missed = self._missed
        if now - deadline > self.timing.deadline_tolerance:
            self.tally.late_publish += 1
            missed = True
        if missed:
            self.tally.deadline_misses += 1
            self.tally.missed_at.append(self.k - 1)

    def wrote(self, seconds: float) -> None:
        """Writing the current sample out took ``seconds`` [s]: a write held up shows in the summary."""
        self.tally.max_write = max(self.tally.max_write, seconds)

    def command(self, seq: int, z: float, phase: int, *, now: float) -> None:
        """Command ``seq`` (displacement ``z`` [m], ``phase``) arrived at ``now``."""
        self.last_command_at = now
        if phase == PHASE_DONE:
            self.done_seq = seq  # the end of the stream counts even when it comes late
        if seq <= self.k:
            self.tally.late_command += 1  # its tick has passed (realtime); the held value was used
            return
        self.commands[seq] = (float(z), int(phase))

    def circuit(self, seq: int, current: float, *, now: float) -> None:
        """The circuit state answering sample ``seq`` (drive current [A]) arrived at ``now``."""
        sent = self._sent.pop(seq, None)
        if sent is not None:
            self.tally.latency.append(now - sent)
        self.last_circuit_at = now
        if seq != self.k:
            self.tally.late_circuit += 1  # realtime: the tick that needed it has passed
            return
        self.currents[seq] = float(current)

    def raise_fault(self, kind: StopCause, reason: str, *, now: float, due: float | None = None) -> Fault | None:
        """Fault the run now (the first fault counts); returns it, or None if the run had faulted."""
        if self.fault is not None or not self.active:
            return None
        self.fault = Fault(kind, reason, now if due is None else due, now)
        return self.fault

    # ------------------------------------------------------------------ lockstep
    def step(self) -> Step | None:
        """Lockstep: the next step once its inputs are there, else None (wait for them)."""
        if not self.active:
            return None
        k = self.k
        if self.fault is None and k not in self.currents:
            return None
        nxt = self.commands.pop(k + 1, None)
        if nxt is None:
            return None
        return self._advance(k, self._current(self.currents.pop(k, 0.0)), nxt, None)

    def watch(self, now: float, *, circuit_alive: bool, lost_at: float) -> Alarm | None:
        """Lockstep input watchdog: an :class:`Alarm` when an input is overdue at ``now``.

        Parameters
        ----------
        now : float
            The current time (monotonic) [s].
        circuit_alive : bool
            The circuit model's writer is alive (DDS liveliness).
        lost_at : float
            When its liveliness was last lost (monotonic) [s], for the reason.
        """
        if not self.active or self.mode != "lockstep":
            return None
        t = self.timing
        waited = now - self.t_pub
        k = self.k
        if self.fault is None and k not in self.currents:
            gone = waited > t.circuit_timeout and not circuit_alive
            if not (gone or waited > t.stall_timeout):
                return None
            why = (
                f"the circuit model is not alive (liveliness lost {1e3 * (now - lost_at):.0f} ms ago)"
                if gone
                else f"the circuit model is stalled ({waited:.1f} s)"
            )
            kind = StopCause.CIRCUIT_NOT_ALIVE if gone else StopCause.CIRCUIT_STALLED
            reason = (
                f"circuit model input missing: no {CIRCUIT_STATE_TOPIC} for sample {k} after "
                f"{waited * 1e3:.0f} ms, {why}; drive switched off, actuator to rest"
            )
            return Alarm(self.raise_fault(kind, reason, now=now, due=self.t_pub), end=False)
        if (k + 1) not in self.commands and waited > t.command_timeout:
            return Alarm(self._command_timeout(k, now, due=self.t_pub), end=True)
        return None

    # ------------------------------------------------------------------ realtime
    @property
    def deadline(self) -> float:
        """Realtime: the next tick, when sample ``k + 1`` is due (monotonic) [s]."""
        return self.t0 + (self.k + 1) * self.timing.dt

    def blocking_wait(self, now: float) -> float:
        """Realtime: how long the caller may block before it polls to the tick [s] (<= 0: poll now)."""
        return self.deadline - self.timing.spin_margin - now

    def tick(self, now: float) -> Step | None:
        """Realtime: the step of the tick at :attr:`deadline`, with whatever has arrived by ``now``."""
        if not self.active:
            return None
        k = self.k
        self._deadline = self.deadline
        self._missed = False
        tl = self.tally
        fault = None
        current = self.currents.pop(k, None)
        if current is None:
            self._missed = True
            tl.missing_circuit += 1
            tl.missing_run += 1
            tl.max_missing_run = max(tl.max_missing_run, tl.missing_run)
            current = self.last_current  # the drive holds its last command
            if tl.missing_run >= self.timing.missing_limit:
                run = tl.missing_run
                reason = (
                    f"circuit model input missing: no {CIRCUIT_STATE_TOPIC} for {run} consecutive "
                    f"cycles (samples {k - run + 1}..{k}); drive switched off, actuator to rest"
                )
                # The first missing state (answering sample k - run + 1) was due one tick later.
                due = self.t0 + (k - run + 2) * self.timing.dt
                fault = self.raise_fault(StopCause.CIRCUIT_MISSING, reason, now=now, due=due)
        else:
            tl.missing_run = 0
            self.last_current = current
        applied = self._current(current)  # before a command timeout: the step itself is not faulted
        if self.done_seq is not None and k + 1 >= self.done_seq:
            return self._finish(k, applied, fault)
        nxt = self.commands.pop(k + 1, None)
        if nxt is None:
            self._missed = True
            tl.missing_command += 1
            if now - self.last_command_at > self.timing.command_timeout:
                timeout = self._command_timeout(k, now, due=now)
                return self._finish(k, applied, fault or timeout)
            nxt = (self.last_command, PHASE_PROFILE)  # the servo holds
        return self._advance(k, applied, nxt, fault)

    # ------------------------------------------------------------------ the end
    def end(self) -> RunEnd:
        """The run has ended, on the actuator's DONE or on a fault: nothing steps any more.

        Returns
        -------
        RunEnd
            FAULT with the fault's reason and kind if the run faulted, else FINISHED.
        """
        self.active = False
        f = self.fault
        if f is not None:
            return RunEnd(RunState.FAULT, f.reason, f.kind)
        return RunEnd(RunState.FINISHED, "", StopCause.NONE)

    def superseded(self) -> RunEnd:
        """Command 0 of a new run came during this one: this run ends now, as a fault.

        A rig plays one run at a time; the run it was playing is cut short, so it failed
        (``RIG_FAULT``, or the cause of the fault it had already).
        """
        return self._abandon(f"a new run started at sample {self.k}")

    def deactivated(self) -> RunEnd:
        """The rig was deactivated during the run: it ends now, as a fault (see :meth:`superseded`)."""
        return self._abandon(f"rig deactivated during the run at sample {self.k}")

    def summary(self, now: float) -> dict[str, object]:
        """The run's statistics at ``now``: counts, latency, deadline misses, the fault.

        Returns
        -------
        dict
            ``samples``, ``bench_time_s``, ``wall_time_s``, ``realtime_factor``,
            ``deadline_misses``, ``deadline_misses_per_s`` (one count per second of bench time),
            ``late_publish``, ``late_circuit``, ``late_command``, ``missing_circuit``,
            ``missing_command``, ``max_consecutive_missing_circuit``, ``max_write_s`` (the
            longest a sample's publishing took: a DDS write held up by a dead reader, say),
            ``latency_s`` (:func:`latency_summary`) and ``fault`` (``reason``,
            ``detected_wall_time``, ``input_due_wall_time``, ``last_circuit_wall_time``,
            ``detection_latency_s``; wall times 0 and the latency NaN where there was none).
        """
        tl, dt = self.tally, self.timing.dt
        wall = now - self.t0
        samples = tl.produced
        f, heard = self.fault, self.last_circuit_at
        return {
            "samples": samples,
            "bench_time_s": samples * dt,
            "wall_time_s": wall,
            "realtime_factor": samples * dt / wall if wall > 0 else math.nan,
            "deadline_misses": tl.deadline_misses,
            "deadline_misses_per_s": misses_per_second(tl.missed_at.values(), samples, dt),
            "late_publish": tl.late_publish,
            "late_circuit": tl.late_circuit,
            "late_command": tl.late_command,
            "missing_circuit": tl.missing_circuit,
            "missing_command": tl.missing_command,
            "max_consecutive_missing_circuit": tl.max_missing_run,
            "max_write_s": tl.max_write,
            "latency_s": latency_summary(tl.latency.values()),
            "fault": {
                "reason": f.reason if f else "",
                "detected_wall_time": self.to_wall(f.at) if f else 0.0,
                "input_due_wall_time": self.to_wall(f.due) if f else 0.0,
                "last_circuit_wall_time": self.to_wall(heard) if heard is not None else 0.0,
                "detection_latency_s": f.at - f.due if f else math.nan,
            },
        }

    def to_wall(self, t: float) -> float:
        """The wall-clock time [s, Unix] of the run's monotonic time ``t``."""
        return self.wall0 + (t - self.t0)

    # ------------------------------------------------------------------ internals
    def _abandon(self, reason: str) -> RunEnd:
        end = self.end()
        return end if end.state is RunState.FAULT else RunEnd(RunState.FAULT, reason, StopCause.RIG_FAULT)

    def _command_timeout(self, k: int, now: float, *, due: float) -> Fault | None:
        reason = f"no actuator command {k + 1} within {self.timing.command_timeout:g} s"
        return self.raise_fault(StopCause.COMMAND_TIMEOUT, reason, now=now, due=due)

    def _current(self, current: float) -> float:
        return 0.0 if self.fault is not None else current  # a faulted drive is switched off

    def _finish(self, k: int, applied: float, fault: Fault | None) -> Step:
        self.k = k + 1
        self._deadline = None
        self.active = False
        return Step(k, applied, self.last_command, PHASE_DONE, done=True, fault=fault)

    def _advance(self, k: int, applied: float, nxt: tuple[float, int], fault: Fault | None) -> Step:
        z, phase = nxt
        if phase == PHASE_DONE:
            return self._finish(k, applied, fault)
        self.k = k + 1
        ramping = phase == PHASE_STOPPING and not self.stopping
        self.stopping = self.stopping or ramping
        self.last_command = z
        return Step(k, applied, z, phase, ramping_down=ramping and self.fault is None, fault=fault)
