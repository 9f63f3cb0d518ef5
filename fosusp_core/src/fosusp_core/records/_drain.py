"""When a stopped recording has all its messages: the recorder's drain, as a streaming element.

A stop does not close the bag at once: the data topics' last messages are still in flight
(queued in the readers, or lost in transport and resent within the writers' heartbeat period,
:data:`fosusp_core.contract.WRITER_HEARTBEAT_S`). The recorder ticks after the stop, takes what
its readers hold, and hands :func:`drain_step` the message counts per topic and the time. The
bag is complete once the data topics have been *quiet* for two ticks in a row: a quiet tick
counts no data message taken since the tick before, and comes at least ``quiet`` seconds after
the last data message (or after the stop). The bag is closed anyway ``timeout`` seconds after
the stop.

One quiet-looking tick proves nothing: after a stall of the recorder's process its timer can run
before the backlog of messages that arrived meanwhile is taken, and that tick sees nothing new.
The status topics and ``/diagnostics`` do not count: they never go quiet (``/rig/status`` comes
every 0.1 s, two ticks), so counting them made every stop wait the whole timeout.

:func:`drain_step` is a pure ``step(config, state, input) -> (output, state)`` element, like
:func:`fosusp_core.passivity_observer.observer_step`; it reads no clock. A data message is dated
by the tick that first counts it, so the quiet time runs from that tick (never earlier than the
message was taken).

Examples
--------
>>> cfg = DrainConfig(quiet=0.25, timeout=5.0, status_topics=frozenset({"/rig/status"}))
>>> state = drain_start(cfg, now=0.0, counts={"/rig/daq/samples": 90})
>>> for now, n in ((0.125, 100), (0.25, 100), (0.375, 100), (0.5, 100)):
...     decision, state = drain_step(cfg, state, now=now, counts={"/rig/daq/samples": n, "/rig/status": 4})
...     print(now, decision.name)
0.125 WAIT
0.25 WAIT
0.375 WAIT
0.5 QUIET
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum

from fosusp_core.errors import ParameterError

__all__ = ["DrainConfig", "DrainState", "DrainDecision", "drain_start", "drain_step"]


def _positive_seconds(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(name, value, "a finite number > 0 s")
    return v


@dataclass(frozen=True, kw_only=True)
class DrainConfig:
    """The drain's rule (the recorder's ``drain_quiet`` and ``drain_timeout``).

    Parameters
    ----------
    quiet : float
        How long the data topics must have been quiet after the last data message (or the
        stop) before the bag is closed [s].
    timeout : float
        Longest wait after the stop [s]: the bag is closed then, quiet or not.
    status_topics : frozenset of str
        Topics whose messages do not count (status topics, ``/diagnostics``): every other topic
        in the counts is a data topic.

    Raises
    ------
    ParameterError
        If ``quiet`` or ``timeout`` is not a finite number > 0 s.

    Examples
    --------
    >>> DrainConfig(quiet=0.3, timeout=5.0).status_topics
    frozenset()
    """

    quiet: float
    timeout: float
    status_topics: frozenset[str] = field(default_factory=frozenset)

    def __post_init__(self) -> None:
        object.__setattr__(self, "quiet", _positive_seconds("drain quiet", self.quiet))
        object.__setattr__(self, "timeout", _positive_seconds("drain timeout", self.timeout))
        object.__setattr__(self, "status_topics", frozenset(self.status_topics))

    def data_count(self, counts: Mapping[str, int]) -> int:
        """Data messages in ``counts`` (messages per topic): the status topics left out.

        Examples
        --------
        >>> DrainConfig(quiet=0.3, timeout=5.0, status_topics=frozenset({"/diagnostics"})).data_count(
        ...     {"/rig/daq/samples": 7, "/diagnostics": 3}
        ... )
        7
        """
        return sum(int(n) for topic, n in counts.items() if topic not in self.status_topics)


@dataclass(frozen=True)
class DrainState:
    """Where a drain is (made by :func:`drain_start`, advanced by :func:`drain_step`).

    Attributes
    ----------
    stopped_at : float
        Time of the stop [s], on the clock the caller's ``now`` is read from.
    last_data : float
        Time of the tick that last counted new data messages, or of the stop [s].
    seen : int
        Data messages counted at the last tick, or at the stop.
    ticks : int
        Ticks since the stop.
    quiet_ticks : int
        Quiet ticks in a row, up to the last one.
    """

    stopped_at: float
    last_data: float
    seen: int
    ticks: int = 0
    quiet_ticks: int = 0


class DrainDecision(Enum):
    """What a tick decided: wait on, or close the bag because the data went quiet or time ran out."""

    WAIT = "wait"
    QUIET = "quiet"
    TIMEOUT = "timeout"

    @property
    def close(self) -> bool:
        """The bag is to be closed now."""
        return self is not DrainDecision.WAIT


def drain_start(config: DrainConfig, *, now: float, counts: Mapping[str, int]) -> DrainState:
    """The drain at a stop.

    Parameters
    ----------
    config : DrainConfig
        The drain's rule.
    now : float
        Time of the stop [s] (a monotonic clock: the same one every later ``now`` is read from).
    counts : mapping of str to int
        Messages recorded so far, per topic.

    Returns
    -------
    DrainState
        Nothing ticked yet; the quiet time runs from the stop.

    Examples
    --------
    >>> drain_start(DrainConfig(quiet=0.3, timeout=5.0), now=12.0, counts={"/rig/daq/samples": 5})
    DrainState(stopped_at=12.0, last_data=12.0, seen=5, ticks=0, quiet_ticks=0)
    """
    t = float(now)
    return DrainState(stopped_at=t, last_data=t, seen=config.data_count(counts))


def drain_step(
    config: DrainConfig, state: DrainState, *, now: float, counts: Mapping[str, int], awaiting: int = 0
) -> tuple[DrainDecision, DrainState]:
    """One tick of the drain, once the recorder has taken every message its readers hold.

    A pure function: ``state`` is not modified and no clock is read.

    Parameters
    ----------
    config : DrainConfig
        The drain's rule.
    state : DrainState
        The drain after the previous tick (or :func:`drain_start`).
    now : float
        Time of this tick [s], on the clock of ``drain_start``'s ``now``.
    counts : mapping of str to int
        Messages recorded so far, per topic (the status topics are left out of the count).
    awaiting : int
        Messages the bag still waits for whatever the quiet (the run summaries of nodes that
        have not summarised the run yet): no ``QUIET`` close while any is awaited, only the
        ``TIMEOUT``. A node's summary can trail the data on a loaded machine.

    Returns
    -------
    decision : DrainDecision
        ``QUIET`` on the second quiet tick in a row with nothing awaited, else ``TIMEOUT`` once
        ``timeout`` has passed since the stop, else ``WAIT``.
    state : DrainState
        The drain after this tick.

    Examples
    --------
    >>> cfg = DrainConfig(quiet=0.25, timeout=1.0)
    >>> state = drain_start(cfg, now=0.0, counts={})
    >>> decision, state = drain_step(cfg, state, now=1.0, counts={"/rig/daq/samples": 3})
    >>> decision.name, decision.close
    ('TIMEOUT', True)
    """
    t = float(now)
    seen = config.data_count(counts)
    # The first tick has no tick before it: what it takes may have waited in the readers since
    # before the stop, so it cannot show the topics still.
    still = state.ticks > 0 and seen == state.seen
    last_data = state.last_data if seen == state.seen else t
    quiet = still and t - last_data >= config.quiet
    quiet_ticks = state.quiet_ticks + 1 if quiet else 0
    new = DrainState(
        stopped_at=state.stopped_at, last_data=last_data, seen=seen, ticks=state.ticks + 1, quiet_ticks=quiet_ticks
    )
    if quiet_ticks >= 2 and awaiting <= 0:
        return DrainDecision.QUIET, new
    if t - state.stopped_at >= config.timeout:
        return DrainDecision.TIMEOUT, new
    return DrainDecision.WAIT, new
