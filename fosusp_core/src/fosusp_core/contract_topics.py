"""The bench graph's topics as one table: name, message type, QoS, who publishes, what and how often.

A client of the bench that reads the live streams (a live view bridging them to a WebSocket, a
drive iteration that watches the samples) needs, for each topic, its message type and the QoS
to subscribe with; the names and profiles are :mod:`fosusp_core.contract`'s, put together here
once (:data:`TOPICS`). ``fosusp topics`` prints it and docs/SESSION.md carries it, both from
:func:`topics_table`; a test checks each node's publishers against it.

Examples
--------
>>> spec = topic("/rig/daq/samples")
>>> spec.type, spec.profile.reliable, spec.profile.depth
('fosusp_interfaces/msg/DaqSamples', True, 2000)
"""

from __future__ import annotations

from dataclasses import dataclass

from fosusp_core.contract import (
    CIRCUIT_STATE_PROFILE,
    CIRCUIT_STATE_TOPIC,
    CIRCUIT_STATUS_TOPIC,
    COMMAND_PROFILE,
    COMMAND_TOPIC,
    DAQ_STATUS_TOPIC,
    DIAGNOSTICS_PROFILE,
    DIAGNOSTICS_TOPIC,
    IDLE_STATUS_PERIOD_S,
    PORT_TOPIC,
    RIG_STATUS_TOPIC,
    RUN_STATUS_TOPIC,
    SAMPLES_TOPIC,
    SENSOR_PROFILE,
    STATUS_PROFILE,
    SUMMARY_PROFILE,
    SUMMARY_TOPIC,
    QosSpec,
)

__all__ = ["TopicSpec", "TOPICS", "topic", "topics_table", "qos_text"]


@dataclass(frozen=True, kw_only=True)
class TopicSpec:
    """One topic of the bench graph.

    Attributes
    ----------
    name : str
        The topic (``/rig/...``).
    type : str
        Its message type, ``package/msg/Name``.
    profile : QosSpec
        The QoS its writers offer and its readers must request (:mod:`fosusp_core.contract`).
    publishers : tuple of str
        The nodes that publish it (``sim_rig`` on the simulated graph only).
    rate : str
        How often, in words with units.
    what : str
        What it carries, with units.
    """

    name: str
    type: str
    profile: QosSpec
    publishers: tuple[str, ...]
    rate: str
    what: str


_IF = "fosusp_interfaces/msg/"

TOPICS: tuple[TopicSpec, ...] = (
    TopicSpec(
        name=SAMPLES_TOPIC,
        type=_IF + "DaqSamples",
        profile=SENSOR_PROFILE,
        publishers=("daq", "sim_rig"),
        rate="1 kHz of samples, in blocks (one sample a block on the simulated graph)",
        what="body_acc [m/s^2], working_space [m], relative_velocity [m/s], tyre_load [N], actuator_disp [m]",
    ),
    TopicSpec(
        name=PORT_TOPIC,
        type=_IF + "PortSamples",
        profile=SENSOR_PROFILE,
        publishers=("daq", "sim_rig"),
        rate="with the samples, when the port is measured",
        what="the motor's terminal voltage [V] and current [A]",
    ),
    TopicSpec(
        name=CIRCUIT_STATE_TOPIC,
        type=_IF + "CircuitState",
        profile=CIRCUIT_STATE_PROFILE,
        publishers=("circuit_model",),
        rate="one answer per sample",
        what="the circuit model's current command [A] and force [N] for each sample",
    ),
    TopicSpec(
        name=COMMAND_TOPIC,
        type=_IF + "ActuatorCommand",
        profile=COMMAND_PROFILE,
        publishers=("actuator",),
        rate="1 kHz during a run",
        what="displacement [m], velocity [m/s], acceleration [m/s^2] and phase of each command",
    ),
    TopicSpec(
        name=RUN_STATUS_TOPIC,
        type=_IF + "RigStatus",
        profile=STATUS_PROFILE,
        publishers=("actuator",),
        rate=f"on changes, every status_period (0.2 s) during a run, every {IDLE_STATUS_PERIOD_S:g} s between runs",
        what="the run controller's state, run id, bench time [s], commands sent, cause",
    ),
    TopicSpec(
        name=RIG_STATUS_TOPIC,
        type=_IF + "RigStatus",
        profile=STATUS_PROFILE,
        publishers=("sim_rig",),
        rate="about ten a second",
        what="the simulated rig's state, run id, bench time [s], samples, cause",
    ),
    TopicSpec(
        name=DAQ_STATUS_TOPIC,
        type=_IF + "RigStatus",
        profile=STATUS_PROFILE,
        publishers=("daq",),
        rate="on changes and every status_period (0.2 s) during a run",
        what="the acquisition's state (ARMED: acquiring), samples, cause",
    ),
    TopicSpec(
        name=CIRCUIT_STATUS_TOPIC,
        type=_IF + "RigStatus",
        profile=STATUS_PROFILE,
        publishers=("circuit_model",),
        rate="on changes",
        what="the passivity guard's verdict (a trip: FAULT, cause GUARD_TRIP)",
    ),
    TopicSpec(
        name=SUMMARY_TOPIC,
        type=_IF + "RunSummary",
        profile=SUMMARY_PROFILE,
        publishers=("sim_rig", "daq", "circuit_model", "actuator"),
        rate="once per node at each run's end",
        what="each node's summary of the run (JSON: counts, latencies, cause)",
    ),
    TopicSpec(
        name=DIAGNOSTICS_TOPIC,
        type="diagnostic_msgs/msg/DiagnosticArray",
        profile=DIAGNOSTICS_PROFILE,
        publishers=("sim_rig", "daq", "circuit_model", "actuator", "recorder"),
        rate="once a second",
        what="each node's health (REP 107 diagnostics)",
    ),
)
"""Every topic of the bench graph (the recorder records all of them)."""


def topic(name: str) -> TopicSpec:
    """The :class:`TopicSpec` of topic ``name``.

    Raises
    ------
    KeyError
        For a topic the graph does not have (the message lists those it has).
    """
    for spec in TOPICS:
        if spec.name == name:
            return spec
    raise KeyError(f"no topic {name!r} on the bench graph; its topics: {', '.join(t.name for t in TOPICS)}")


def qos_text(profile: QosSpec) -> str:
    """A profile in words: ``reliable, keep last 2000, volatile`` (plus a liveliness lease)."""
    parts = [
        "reliable" if profile.reliable else "best effort",
        f"keep last {profile.depth}",
        "transient local" if profile.transient_local else "volatile",
    ]
    if profile.liveliness_lease is not None:
        parts.append(f"liveliness lease {profile.liveliness_lease * 1000:g} ms")
    return ", ".join(parts)


def topics_table() -> str:
    """:data:`TOPICS` as a Markdown table (what ``fosusp topics`` prints and docs/SESSION.md holds)."""
    rows = ["| topic | type | QoS | published by | how often | what |", "|---|---|---|---|---|---|"]
    for t in TOPICS:
        rows.append(
            f"| `{t.name}` | `{t.type}` | {qos_text(t.profile)} | {', '.join(t.publishers)} | {t.rate} | {t.what} |"
        )
    return "\n".join(rows)
