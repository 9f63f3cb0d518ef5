"""A run's tally of samples, as a streaming element: what a node took of one run, and when it is done.

A node that takes the bench's samples (the DAQ's acquisition, the circuit model's answers)
says after each run how many of the run's samples it had, how many it should have had, and
how many it missed. Its inputs come on separate topics in no guaranteed order: the sample
blocks, the actuator's run status (RUNNING, then the end with the number of commands sent) and
the rig's own count of the samples it made. This element holds the tally across them:

- the samples taken, as spans of equal consecutive blocks (:class:`Span`), with the sequence
  gaps and the samples missed in between. A block numbered 0 starts a new numbering (a new run,
  or a new acquisition): the tally starts afresh.
- the run whose tally it is. A backend that ``numbers_per_run`` (the simulated rig makes
  samples only in a run, from 0) may hand over a run's first blocks before its RUNNING status
  is seen: they are kept. One that numbers on across runs (a hardware acquisition, which
  samples between runs too) starts the run's tally at its RUNNING status.
- outside a run, only the newest ``idle_keep`` seconds of samples (whole blocks, never the
  newest one): the tally stays bounded while a continuous acquisition runs between runs.
- the end report, pending until every sample the run should have is in. The number to wait
  for is the rig's own count of the run, never less than the commands it was sent: samples
  may trail the end report (a node off the closed loop lags a lockstep run), and in realtime
  the rig may hold a few samples more than it was commanded. The rig's count is waited for up
  to ``rig_wait`` after the end report (without it, e.g. on the lab bench, where no rig reports
  one, the commanded count is what is waited for); once no sample has come for ``quiet`` the
  tally is settled with what it has.

Each input is one function, ``(config, state, ...) -> (tally or None, new state)``: pure, no
clock is read inside (``now``, where time matters, is the caller's monotonic time [s]); the settled
:class:`RunTally` comes out of whichever input completes it, or of :func:`tally_poll`, which a
caller runs on a timer so that a wait can end without a new input.

A settled tally counts a lost beginning of a run numbered per run (its first sample is not 0)
as one gap of that many samples; for a backend that numbers on across runs, the samples taken
after the run's last command are not the run's: the count is capped at the number expected.

Examples
--------
A simulated run of 4 samples, numbered from 0, one sample a block: the rig counts 4, the
actuator sent 4 commands.

>>> cfg = TallyConfig()
>>> state = tally_start(cfg)
>>> _, state = tally_begin(cfg, state, run_id="r1")
>>> for k in range(4):
...     _, state = tally_block(cfg, state, seq=k, size=1, period=1e-3, now=0.001 * k)
>>> _, state = tally_rig_count(cfg, state, run_id="r1", samples=4, now=0.005)
>>> tally, state = tally_end(cfg, state, run_id="r1", commanded=4, reason="", now=0.006)
>>> tally.samples, tally.expected, tally.gaps, tally.complete
(4, 4, 0, True)
>>> state.run_id, state.samples
('', 0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from fosusp_core.errors import ParameterError

__all__ = [
    "RIG_COUNTS_KEPT",
    "TallyConfig",
    "Span",
    "EndReport",
    "TallyState",
    "RunTally",
    "TallyStep",
    "tally_start",
    "tally_block",
    "tally_begin",
    "tally_end",
    "tally_rig_count",
    "tally_poll",
    "tally_count",
]

RIG_COUNTS_KEPT = 100
"""Runs whose rig count is kept (the newest): a count may come before or after the end report."""


def _seconds(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0:
        raise ParameterError(name, value, "a finite number >= 0 s")
    return v


@dataclass(frozen=True, kw_only=True)
class TallyConfig:
    """How a node tallies its runs.

    Parameters
    ----------
    numbers_per_run : bool
        True if the samples are numbered from 0 in each run (the simulated rig); False if they
        are numbered on across runs (a hardware acquisition).
    quiet : float
        Once no sample has come for this long after the end report, the tally is settled with
        what it has [s], >= 0.
    rig_wait : float
        How long after the end report the rig's own count is waited for, before the commanded
        count is taken as the one to reach [s], >= 0; 0 for a node that does not hear the rig.
    idle_keep : float
        Samples kept outside a run [s of samples], >= 0.
    """

    numbers_per_run: bool = True
    quiet: float = 3.0
    rig_wait: float = 3.0
    idle_keep: float = 60.0

    def __post_init__(self) -> None:
        _seconds("tally quiet", self.quiet)
        _seconds("tally rig_wait", self.rig_wait)
        _seconds("tally idle_keep", self.idle_keep)


@dataclass(frozen=True)
class Span:
    """``blocks`` consecutive blocks of ``size`` samples each, the first numbered ``first``."""

    first: int
    size: int
    blocks: int

    @property
    def end(self) -> int:
        """The number the next block has if none is missing."""
        return self.first + self.size * self.blocks


@dataclass(frozen=True)
class EndReport:
    """The actuator's end of the run: ``commanded`` samples sent, the run's ``reason``, seen ``at`` [s]."""

    run_id: str
    commanded: int
    reason: str
    at: float


@dataclass(frozen=True)
class TallyState:
    """Where the tally is (:func:`tally_start` makes the first).

    Attributes
    ----------
    run_id : str
        The run being tallied, from its RUNNING status until its tally is settled; ``""``
        between runs.
    spans : tuple of Span
        The samples taken, oldest first.
    gaps, missed : int
        Sequence gaps among them, and the samples those gaps missed.
    last_at : float
        When the newest block came [s, the caller's clock]; ``-inf`` before any.
    end : EndReport or None
        The run's end report, while its tally waits for its last samples.
    rig_counts : tuple of (str, int)
        The rig's count per run id, newest last (at most :data:`RIG_COUNTS_KEPT`).
    """

    run_id: str = ""
    spans: tuple[Span, ...] = ()
    gaps: int = 0
    missed: int = 0
    last_at: float = -math.inf
    end: EndReport | None = None
    rig_counts: tuple[tuple[str, int], ...] = ()

    @property
    def samples(self) -> int:
        """Samples taken."""
        return sum(s.size * s.blocks for s in self.spans)

    @property
    def blocks(self) -> int:
        """Blocks taken (a caller that keeps the blocks keeps the newest this many)."""
        return sum(s.blocks for s in self.spans)

    def rig_count(self, run_id: str) -> int | None:
        """The rig's count of run ``run_id``, ``None`` if it has not given one."""
        return next((n for rid, n in reversed(self.rig_counts) if rid == run_id), None)


@dataclass(frozen=True)
class RunTally:
    """A run's settled tally.

    Attributes
    ----------
    run_id : str
        The run.
    samples : int
        Samples taken of the run (capped at ``expected`` for a backend that numbers on across runs).
    expected : int
        Samples the run had: the rig's count, never less than ``commanded``.
    commanded : int
        Commands the actuator sent.
    gaps, missed : int
        Sequence gaps, and the samples they missed (a lost beginning counts as one).
    reason : str
        The run's end reason, as the actuator reported it.
    first : int
        The number of the run's first sample: 0 for a backend that numbers per run; for one
        that numbers on across runs, the first sample taken after the run's start. A record of
        the run that starts after it lost the run's beginning.
    """

    run_id: str
    samples: int
    expected: int
    commanded: int
    gaps: int
    missed: int
    reason: str
    first: int = 0

    @property
    def complete(self) -> bool:
        """Every expected sample was taken, with no gap."""
        return self.samples == self.expected and self.gaps == 0


TallyStep = tuple[RunTally | None, TallyState]
"""What every input gives: the tally it settled, if any, and the new state."""


def tally_start(config: TallyConfig) -> TallyState:
    """The tally before any sample or run.

    Parameters
    ----------
    config : TallyConfig
        The node's tally settings (the same for every call on this state).

    Returns
    -------
    TallyState
        No samples, no run.
    """
    return TallyState()


def tally_block(config: TallyConfig, state: TallyState, *, seq: int, size: int, period: float, now: float) -> TallyStep:
    """Count a block of ``size`` samples, the first numbered ``seq``, taken at ``now`` [s].

    Parameters
    ----------
    config : TallyConfig
        The node's tally settings.
    state : TallyState
        The tally so far (not modified).
    seq : int
        Number of the block's first sample; 0 starts a new numbering (the tally starts afresh).
    size : int
        Samples in the block, >= 0.
    period : float
        Time between samples [s] (what ``idle_keep`` is counted in).
    now : float
        The caller's monotonic time [s].

    Returns
    -------
    tally : RunTally or None
        The run's tally, if this block was the last it waited for.
    state : TallyState
        The new state.

    Raises
    ------
    ParameterError
        If ``size`` is negative.
    """
    if size < 0:
        raise ParameterError("block size", size, ">= 0 samples")
    # Built field by field, not with dataclasses.replace: this runs for every block (a sample
    # a block from the simulated rig).
    spans, gaps, missed = (state.spans, state.gaps, state.missed) if seq else ((), 0, 0)  # 0: numbers restart
    if not spans:
        spans = (Span(seq, size, 1),)
    else:
        last = spans[-1]
        end = last.first + last.size * last.blocks
        if seq != end:
            gaps, missed = gaps + 1, missed + max(0, seq - end)
            spans = (*spans, Span(seq, size, 1))
        elif size == last.size:
            spans = (*spans[:-1], Span(last.first, size, last.blocks + 1))
        else:
            spans = (*spans, Span(seq, size, 1))
        if not state.run_id:
            spans = _trim(spans, seq + size - int(config.idle_keep / max(period, 1e-9)))
    new = TallyState(
        run_id=state.run_id,
        spans=spans,
        gaps=gaps,
        missed=missed,
        last_at=now,
        end=state.end,
        rig_counts=state.rig_counts,
    )
    return (None, new) if new.end is None else _settle(config, new, now)


def _trim(spans: tuple[Span, ...], keep_from: int) -> tuple[Span, ...]:
    """Drop the oldest whole blocks that end at or before sample ``keep_from``, never the newest."""
    budget = sum(s.blocks for s in spans) - 1
    k = 0  # spans dropped whole
    while k < len(spans) and budget > 0:
        s = spans[k]
        ending = (keep_from - s.first) // s.size if s.size else (s.blocks if s.first <= keep_from else 0)
        n = max(0, min(ending, s.blocks, budget))
        if n < s.blocks:  # this span ends the drop: partly, or not at all
            return (Span(s.first + n * s.size, s.size, s.blocks - n), *spans[k + 1 :]) if n else spans[k:]
        budget -= n
        k += 1
    return spans[k:]


def tally_begin(config: TallyConfig, state: TallyState, *, run_id: str) -> TallyStep:
    """A run has started (its RUNNING status; a repeated one changes nothing).

    A backend that numbers per run starts the run's tally at its sample 0 (:func:`tally_block`);
    one that numbers on across runs starts it here. The actuator paces from the first block it
    sees after its start, which may be a block apart: the tally's counts are its gaps while the
    run plays, not the position of its first sample.

    Parameters
    ----------
    config : TallyConfig
        The node's tally settings.
    state : TallyState
        The tally so far (not modified).
    run_id : str
        The run that started.

    Returns
    -------
    tally : RunTally or None
        The previous run's tally, if its end report was still waiting for samples: a new run
        has started, so it is settled with what it has (its samples and the new run's would
        mix otherwise).
    state : TallyState
        The new state.
    """
    if run_id == state.run_id:
        return None, state
    previous = None
    if state.end is not None:
        previous, state = _settled(config, state)
    state = replace(state, run_id=run_id)
    if not config.numbers_per_run:  # what was sampled before the run is not the run's
        state = replace(state, spans=(), gaps=0, missed=0)
    return previous, state


def tally_end(
    config: TallyConfig, state: TallyState, *, run_id: str, commanded: int, reason: str, now: float
) -> TallyStep:
    """The actuator reports the run's end (the first report counts; a repeat changes nothing).

    Parameters
    ----------
    config : TallyConfig
        The node's tally settings.
    state : TallyState
        The tally so far (not modified).
    run_id : str
        The run that ended; a report of another run than the one tallied is ignored.
    commanded : int
        Commands the actuator sent in the run.
    reason : str
        The run's end reason (carried into the tally).
    now : float
        The caller's monotonic time [s].

    Returns
    -------
    tally : RunTally or None
        The run's tally, if every sample it waits for is already in.
    state : TallyState
        The new state.
    """
    if not run_id or run_id != state.run_id or state.end is not None:
        return None, state
    return _settle(config, replace(state, end=EndReport(run_id, int(commanded), reason, now)), now)


def tally_rig_count(config: TallyConfig, state: TallyState, *, run_id: str, samples: int, now: float) -> TallyStep:
    """The rig's count of the samples it made in run ``run_id`` (it only grows: the largest counts).

    Parameters
    ----------
    config : TallyConfig
        The node's tally settings.
    state : TallyState
        The tally so far (not modified).
    run_id : str
        The run counted; ``""`` is ignored.
    samples : int
        Samples the rig says it made (a fault is reported when detected and again at the end).
    now : float
        The caller's monotonic time [s].

    Returns
    -------
    tally : RunTally or None
        The run's tally, if it waited for this count only.
    state : TallyState
        The new state.
    """
    if not run_id:
        return None, state
    count = max(int(samples), state.rig_count(run_id) or 0)
    counts = (*(c for c in state.rig_counts if c[0] != run_id), (run_id, count))[-RIG_COUNTS_KEPT:]
    return _settle(config, replace(state, rig_counts=counts), now)


def tally_poll(config: TallyConfig, state: TallyState, *, now: float) -> TallyStep:
    """Settle the run's tally if its wait is over at ``now`` [s] (run it on a timer).

    Parameters
    ----------
    config : TallyConfig
        The node's tally settings.
    state : TallyState
        The tally so far (not modified).
    now : float
        The caller's monotonic time [s].

    Returns
    -------
    tally : RunTally or None
        The run's tally, if it is settled now.
    state : TallyState
        The new state.
    """
    return _settle(config, state, now)


def tally_count(config: TallyConfig, state: TallyState) -> int:
    """Samples of the run being tallied so far, as its settled tally would count them.

    What a node shows of a run while it plays (its status): the samples taken since the run's
    start, numbered per run or not; once the run's end is reported, a backend that numbers on
    across runs counts no more than the run had (the samples after its last command are not
    the run's). 0 between runs.

    Parameters
    ----------
    config : TallyConfig
        The node's tally settings.
    state : TallyState
        The tally so far.

    Returns
    -------
    int
        Samples of the run [samples].

    Examples
    --------
    >>> cfg = TallyConfig(numbers_per_run=False)
    >>> _, state = tally_begin(cfg, tally_start(cfg), run_id="r1")
    >>> _, state = tally_block(cfg, state, seq=5000, size=50, period=1e-3, now=0.0)
    >>> tally_count(cfg, state)
    50
    >>> _, state = tally_end(cfg, state, run_id="r1", commanded=30, reason="", now=0.1)
    >>> tally_count(cfg, state)
    30
    """
    if not state.run_id:
        return 0
    samples = state.samples
    end = state.end
    if end is not None and not config.numbers_per_run:  # as _settled caps it
        samples = min(samples, max(state.rig_count(end.run_id) or 0, end.commanded))
    return samples


def _settle(config: TallyConfig, state: TallyState, now: float) -> TallyStep:
    """The tally of the ended run, once it has every sample it waits for or the wait is over."""
    end = state.end
    if end is None:
        return None, state
    if now - state.last_at < config.quiet:  # samples are still coming
        rig = state.rig_count(end.run_id)
        if rig is None and now - end.at < config.rig_wait:
            return None, state
        if state.samples < max(rig or 0, end.commanded):
            return None, state
    return _settled(config, state)


def _settled(config: TallyConfig, state: TallyState) -> tuple[RunTally, TallyState]:
    """The ended run's tally now, and the state after it (no run, no samples)."""
    end = state.end
    assert end is not None
    expected = max(state.rig_count(end.run_id) or 0, end.commanded)
    gaps, missed = state.gaps, state.missed
    first = state.spans[0].first if state.spans else 0
    if config.numbers_per_run and first > 0:  # a run starts at sample 0: this one lost its beginning
        gaps, missed, first = gaps + 1, missed + first, 0
    samples = state.samples
    if not config.numbers_per_run:  # sampling goes on after the run's last command
        samples = min(samples, expected)
    tally = RunTally(end.run_id, samples, expected, end.commanded, gaps, missed, end.reason, first)
    return tally, replace(state, run_id="", spans=(), gaps=0, missed=0, end=None)
