"""QoS profiles of the bench graph, in one place so every node agrees.

Sensor streams (``/rig/daq/samples``, ``/rig/circuit/state``) are RELIABLE with a deep
KEEP_LAST queue rather than the best-effort ``qos_profile_sensor_data`` (depth 5): the lockstep
loop needs every sample (a dropped one stalls the step it belongs to, and the rig would report
it as a missing input), and a realtime run must lose none. Best effort would lose a sample as
soon as a subscriber stalls for 5 ms; measured here, a reliable writer costs ~40 us more per
publish and ~15 % more CPU per delivered message on loopback, a price worth paying. The depth
(2 s at 1 kHz, ~0.4 MB a reader) absorbs the ~130 ms stalls measured on this machine
(docs/ROS.md, "Timing") with margin, and lets an off-loop reader (the DAQ's record) trail a lockstep
run that goes faster than real time. Commands are RELIABLE too: a lost command is a lost step.
Status and diagnostics are small and slow; status is TRANSIENT_LOCAL so a late joiner sees the
rig's current state.
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

STALL_BUDGET_S = 2.0
"""Seconds of 1 kHz traffic a queue can hold before a subscriber falls behind."""

SENSOR = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=int(1000 * STALL_BUDGET_S),
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
CIRCUIT_LEASE_S = 0.03
"""Default liveliness lease of ``/rig/circuit/state`` [s] (parameter ``liveliness_lease``).

The rig must tell a circuit model that is gone (killed, crashed) from one that is only slow: in
lockstep a slow answer costs nothing but wall time, while a missing one must stop the run within
50 ms. Fast DDS asserts AUTOMATIC liveliness for a live process; measured here, a SIGKILLed
writer is reported not alive one lease after its last message. A machine so loaded that a live
process gets no CPU for a lease is reported the same way: raise the lease there.
"""


def circuit_state_qos(lease: float = CIRCUIT_LEASE_S) -> QoSProfile:
    """The sensor profile with a liveliness lease of ``lease`` [s], for the circuit model's answers.

    Writer and reader must use the same lease (a writer offering a longer one does not match).
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=int(1000 * STALL_BUDGET_S),
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        liveliness=LivelinessPolicy.AUTOMATIC,
        liveliness_lease_duration=Duration(seconds=lease),
    )


COMMAND = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=int(1000 * STALL_BUDGET_S),
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
STATUS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
SUMMARY = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=32,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""Run summaries: reliable, and kept for a reader that joins after the run (eight runs of four nodes)."""
DIAGNOSTICS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=50,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
