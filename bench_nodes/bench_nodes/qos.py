"""The bench graph's QoS profiles as rclpy objects.

The profiles themselves, and why each is what it is, are data in :mod:`fosusp_core.contract`
(``*_PROFILE``); this module turns them into ``QoSProfile`` objects and is the only place one is
built, so every node, the launcher and replay offer and ask for the same thing.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from fosusp_core.contract import (
    CIRCUIT_LEASE_S,
    CIRCUIT_STATE_PROFILE,
    COMMAND_PROFILE,
    DIAGNOSTICS_PROFILE,
    SENSOR_PROFILE,
    STALL_BUDGET_S,
    STATUS_PROFILE,
    SUMMARY_PROFILE,
    QosSpec,
)
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

__all__ = [
    "STALL_BUDGET_S",
    "CIRCUIT_LEASE_S",
    "to_qos",
    "SENSOR",
    "COMMAND",
    "STATUS",
    "SUMMARY",
    "DIAGNOSTICS",
    "circuit_state_qos",
    "matching",
    "recorded_qos",
]


def to_qos(spec: QosSpec) -> QoSProfile:
    """The rclpy profile of ``spec`` (KEEP_LAST ``spec.depth``).

    Parameters
    ----------
    spec : QosSpec
        The profile as data.

    Returns
    -------
    QoSProfile
        Reliability, durability and, with a lease, AUTOMATIC liveliness as ``spec`` says.
    """
    profile = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else DurabilityPolicy.VOLATILE,
    )
    if spec.liveliness_lease is not None:
        profile.liveliness = LivelinessPolicy.AUTOMATIC
        profile.liveliness_lease_duration = Duration(seconds=spec.liveliness_lease)
    return profile


SENSOR = to_qos(SENSOR_PROFILE)
COMMAND = to_qos(COMMAND_PROFILE)
STATUS = to_qos(STATUS_PROFILE)
SUMMARY = to_qos(SUMMARY_PROFILE)
DIAGNOSTICS = to_qos(DIAGNOSTICS_PROFILE)


def circuit_state_qos(lease: float = CIRCUIT_LEASE_S) -> QoSProfile:
    """The circuit model's answers' profile with a liveliness lease of ``lease`` [s].

    Writer and reader must use the same lease (a writer offering a longer one does not match).
    """
    return to_qos(dataclasses.replace(CIRCUIT_STATE_PROFILE, liveliness_lease=lease))


def matching(offered: QoSProfile) -> QoSProfile:
    """A reader's profile that matches a writer offering ``offered`` (the sensor depth).

    Reliable only if the writer is, transient local only if the writer is (a reader asking for
    more than a writer offers does not match).
    """
    return to_qos(
        QosSpec(
            depth=SENSOR_PROFILE.depth,
            reliable=offered.reliability == ReliabilityPolicy.RELIABLE,
            transient_local=offered.durability == DurabilityPolicy.TRANSIENT_LOCAL,
        )
    )


def recorded_qos(q: Any) -> QoSProfile:
    """The rclpy profile equal to one a bag recorded (a rosbags ``Qos``, numbered as rmw's policies).

    History, depth, reliability and durability are taken over, and so are the deadline, lifespan
    and liveliness lease unless infinite, and a MANUAL_BY_TOPIC liveliness.
    """

    def code(policy: Any) -> int:  # rosbags' Qos* enums, numbered as rmw's policies
        return int(getattr(policy, "value", policy))

    profile = QoSProfile(
        history=HistoryPolicy.KEEP_ALL if code(q.history) == 2 else HistoryPolicy.KEEP_LAST,
        depth=max(1, int(q.depth)),
        reliability=ReliabilityPolicy.BEST_EFFORT if code(q.reliability) == 2 else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if code(q.durability) == 1 else DurabilityPolicy.VOLATILE,
    )
    for name in ("deadline", "lifespan", "liveliness_lease_duration"):
        t = getattr(q, name)
        if int(t.sec) < 2**31:  # rosbag2 writes "infinite" as sec = 9223372036 (or 2147483647)
            setattr(profile, name, Duration(seconds=int(t.sec), nanoseconds=int(t.nsec)))
    if code(q.liveliness) == 3:
        profile.liveliness = LivelinessPolicy.MANUAL_BY_TOPIC
    return profile
