"""The lab's load limit detector: every acquired tyre load sample of a run against the load limit.

On the simulated graph the rig checks each sample it produces
(:func:`fosusp_core.rig_control.load_limit_reason`) and faults its own run. On the lab the
actuator controller has a limit detector of its own; fosusp's second line of defence is here,
stepped by daq_node on every block the cDAQ acquires, with the same function and the same
meaning: the actuator pushes the static wheel load less the dynamic tyre load, and beyond
``limit`` the run faults (``StopCause.LOAD_LIMIT``).

A limit the load channel cannot show is refused (:func:`watch_for_bench`): the channel reads
``tyre_load`` within its range less its offset, so the force it shows is bounded, and a limit
at or beyond that bound would never trip, a second line of defence in name only.

A streaming element with explicit state (:class:`LoadWatch` config, :class:`LoadWatchState`):
:func:`watch_begin` at a run's start, :func:`watch_block` on every block (the first crossing of
the run is a :class:`LoadTrip`, reported once), :func:`watch_end` at the run's end. Outside a
run nothing is checked: the cDAQ acquires between runs, with the actuator at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from fosusp_core.errors import ParameterError
from fosusp_core.rig_control import load_limit_reason

if TYPE_CHECKING:
    from collections.abc import Iterable

__all__ = [
    "BenchLoadLimit",
    "LoadWatch",
    "LoadWatchState",
    "LoadTrip",
    "watch_for_bench",
    "watch_begin",
    "watch_end",
    "watch_block",
]


@dataclass(frozen=True)
class BenchLoadLimit:
    """A bench file's load limit and what its load channel can read.

    Attributes
    ----------
    limit : float
        ``limits.load`` [N].
    reads : tuple of float
        The lowest and highest ``tyre_load`` the channel can give [N]: its ``min`` and ``max``
        less its ``offset``.
    source : str
        The bench file, for messages.
    """

    limit: float
    reads: tuple[float, float]
    source: str


@dataclass(frozen=True)
class LoadWatch:
    """What the detector checks against.

    Attributes
    ----------
    limit : float
        Load limit [N], > 0: the largest |static wheel load - dynamic tyre load|.
    static_load : float
        Static wheel load ``(ms + mu) g`` of the quarter car on the rig [N], finite.
    """

    limit: float
    static_load: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.limit) and self.limit > 0):
            raise ParameterError("load limit", self.limit, "a finite force > 0 N")
        if not math.isfinite(self.static_load):
            raise ParameterError("static wheel load", self.static_load, "a finite force [N]")


@dataclass(frozen=True)
class LoadWatchState:
    """Between blocks: the run watched (``""``: none) and whether it has tripped already."""

    run_id: str = ""
    tripped: bool = False


@dataclass(frozen=True)
class LoadTrip:
    """The run's load went beyond the limit: fault it (``StopCause.LOAD_LIMIT``).

    Attributes
    ----------
    run_id : str
        The run that faults.
    seq : int
        The sample that crossed (the acquisition's sample number).
    reason : str
        One line, from :func:`~fosusp_core.rig_control.load_limit_reason`.
    """

    run_id: str
    seq: int
    reason: str


def watch_for_bench(bench: BenchLoadLimit, static_load: float) -> LoadWatch:
    """The detector for a bench's load limit, refused if its load channel cannot show that force.

    Parameters
    ----------
    bench : BenchLoadLimit
        The bench file's limit and load channel.
    static_load : float
        Static wheel load of the quarter car on the rig [N].

    Raises
    ------
    ParameterError
        ``SOURCE: limits.load``: the limit is not below the largest force the channel shows,
        ``max |static_load - reads|``, with that force and the channel's range.

    Examples
    --------
    >>> watch_for_bench(BenchLoadLimit(15000.0, (-10000.0, 10000.0), "b.yaml"), 7232.0).limit
    15000.0
    >>> watch_for_bench(BenchLoadLimit(25000.0, (-10000.0, 10000.0), "b.yaml"), 7232.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    fosusp_core.errors.ParameterError: b.yaml: limits.load = 25000.0 is not allowed: must be < 17232 N: ...
    """
    lo, hi = bench.reads
    shown = max(abs(static_load - lo), abs(static_load - hi))
    if bench.limit >= shown:
        raise ParameterError(
            f"{bench.source}: limits.load",
            bench.limit,
            f"< {shown:.0f} N: tyre_load reads {lo:g} .. {hi:g} N (its min and max less its offset), so with the "
            f"static wheel load {static_load:.0f} N the force it shows stays within {static_load - hi:.0f} .. "
            f"{static_load - lo:.0f} N and this limit would never trip; lower it or widen the channel",
        )
    return LoadWatch(limit=bench.limit, static_load=static_load)


def watch_begin(state: LoadWatchState, run_id: str) -> LoadWatchState:
    """Run ``run_id`` started: watch it from the next block (a run already watched goes on).

    Examples
    --------
    >>> watch_begin(LoadWatchState(), "r1")
    LoadWatchState(run_id='r1', tripped=False)
    """
    if run_id == state.run_id:
        return state  # the run's RUNNING status, repeated
    return LoadWatchState(run_id=run_id)


def watch_end(state: LoadWatchState, run_id: str) -> LoadWatchState:
    """Run ``run_id`` ended: nothing is watched until the next run (another run's end changes nothing)."""
    return LoadWatchState() if run_id == state.run_id else state


def watch_block(
    config: LoadWatch, state: LoadWatchState, tyre_load: Iterable[float], *, seq: int
) -> tuple[LoadTrip | None, LoadWatchState]:
    """Check one block's dynamic tyre load [N], sample by sample.

    Parameters
    ----------
    config : LoadWatch
        Limit and static wheel load.
    state : LoadWatchState
        From the last call (or :func:`watch_begin`).
    tyre_load : iterable of float
        The block's ``tyre_load`` samples [N] (static load subtracted).
    seq : int
        Sample number of the block's first sample.

    Returns
    -------
    trip : LoadTrip or None
        The run's first crossing, if it is in this block; None otherwise (no run, no crossing,
        or the run tripped already).
    state : LoadWatchState
        The new state.

    Examples
    --------
    >>> cfg = LoadWatch(limit=9000.0, static_load=7232.0)
    >>> trip, s = watch_block(cfg, watch_begin(LoadWatchState(), "r1"), [0.0, -1800.0, -1900.0], seq=100)
    >>> trip.seq, s.tripped
    (101, True)
    >>> watch_block(cfg, s, [-5000.0], seq=103)[0] is None  # reported once
    True
    """
    if not state.run_id or state.tripped:
        return None, state
    for k, load in enumerate(tyre_load):
        reason = load_limit_reason(float(load), config.static_load, config.limit)
        if reason is not None:
            return LoadTrip(state.run_id, seq + k, reason), replace(state, tripped=True)
    return None, state
