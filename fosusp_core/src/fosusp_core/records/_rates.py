"""A topic's message rate from its log times, where it has one.

Status topics publish on a change of state: at start-up a node configures and activates and
its status topic gets two or three messages within microseconds, then nothing more. A rate over
that span (3 messages 23 us apart: 85 kHz) is no rate: extrapolated over a crashed writer's
half second, it bounds the loss of a topic of 3 messages at 42,746. A rate is estimated over a
log-time span of :data:`MIN_RATE_SPAN_S` at least; messages that came within less are a burst.
"""

from __future__ import annotations

__all__ = ["MIN_RATE_SPAN_S", "message_rate_hz"]

MIN_RATE_SPAN_S = 1.0
"""The least log-time span a topic's message rate is estimated over [s]."""


def message_rate_hz(count: int, first_ns: int, last_ns: int) -> float | None:
    """Mean message rate of ``count`` messages logged from ``first_ns`` to ``last_ns`` [Hz].

    Parameters
    ----------
    count : int
        Messages of the topic.
    first_ns, last_ns : int
        Log times of its first and last message [ns].

    Returns
    -------
    float or None
        ``(count - 1) / span``; ``None`` (no rate) when the span is shorter than
        :data:`MIN_RATE_SPAN_S`, as for a single message.

    Examples
    --------
    >>> message_rate_hz(1001, 0, 1_000_000_000)
    1000.0
    >>> message_rate_hz(3, 0, 23_000) is None  # a burst at start-up
    True
    """
    span_s = (last_ns - first_ns) / 1e9
    if count < 2 or span_s < MIN_RATE_SPAN_S:
        return None
    return (count - 1) / span_s
