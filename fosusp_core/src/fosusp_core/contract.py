"""The bench graph's contract: topic and service names, QoS, run states, refusal codes, node parameters.

Everything that crosses a process boundary is named here once, so that the nodes, the
launcher, the recorder, replay and the reports agree by construction and none of them decides
anything on the text of a message. Importable without rclpy (records and reports run without a
ROS runtime); ``fosusp_interfaces`` holds the same numbers as message constants, and a test
checks that the two agree.

Topics (SI units throughout, REP 103)
-------------------------------------
``/rig/daq/samples`` the bench's synchronised samples; ``/rig/daq/port`` the motor's measured
terminal voltage and current; ``/rig/daq/status`` the acquisition's state; ``/rig/circuit/state``
the circuit model's answer to each sample; ``/rig/circuit/status`` its passivity guard's
verdict; ``/rig/actuator/command`` the displacement commands; ``/rig/actuator/status`` the run
controller's state; ``/rig/status`` the (simulated) rig's state; ``/rig/run/summary`` every
node's summary of a run that has ended.

QoS profiles
------------
The profiles every reader and writer of a topic use, as plain data (:class:`QosSpec`);
``bench_nodes.qos`` turns them into rclpy profiles. Sensor streams (``/rig/daq/samples``,
``/rig/circuit/state``) are RELIABLE with a deep KEEP_LAST queue rather than the best-effort
``qos_profile_sensor_data`` (depth 5): the lockstep loop needs every sample (a dropped one stalls
the step it belongs to, and the rig would report it as a missing input), and a realtime run must
lose none. Best effort would lose a sample as soon as a subscriber stalls for 5 ms; measured here,
a reliable writer costs ~40 us more per publish and ~15 % more CPU per delivered message on
loopback, a price worth paying. The depth (:data:`STALL_BUDGET_S` at 1 kHz, ~0.4 MB a reader)
absorbs the ~130 ms stalls measured on this machine (docs/ROS.md, "Timing") with margin, and lets
an off-loop reader (the DAQ's record) trail a lockstep run that goes faster than real time.
Commands are RELIABLE too: a lost command is a lost step. Status and diagnostics are small and
slow; status is TRANSIENT_LOCAL so a late joiner sees the rig's current state.

Parameters
----------
Every node parameter's name, type, default, range, unit and description is a
:class:`ParamSpec` (:mod:`fosusp_core.contract_params`, re-exported here), declared once and
listed in each node's tuple (``SIM_RIG_PARAMS`` ... ; ``NODE_PARAMS`` for the ones every bench
node takes); a parameter several nodes take is one object in several tuples.
"""

from __future__ import annotations

import signal
from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum
from types import MappingProxyType
from typing import Self

from fosusp_core.contract_params import (
    ACTUATOR_OWN,
    BENCH,
    CIRCUIT_MODEL_OWN,
    DAQ_OWN,
    ELECTRICAL,
    EXECUTOR,
    FORCE_PER_CURRENT,
    IDLE_STATUS_PERIOD_S,
    LOOP_MODE,
    OUSTALOUP_BAND_HIGH,
    OUSTALOUP_BAND_LOW,
    OUSTALOUP_CELLS,
    RATE_HZ,
    RECORDER_OWN,
    RUN_DIR,
    SIM_RIG_OWN,
    SUSPENSION,
    ParamKind,
    ParamSpec,
)

__all__ = [
    "run_id_problem",
    "RIG_PREFIX",
    "SAMPLES_TOPIC",
    "PORT_TOPIC",
    "DAQ_STATUS_TOPIC",
    "CIRCUIT_STATE_TOPIC",
    "CIRCUIT_STATUS_TOPIC",
    "COMMAND_TOPIC",
    "RUN_SEQUENCE_TOPICS",
    "RUN_STATUS_TOPIC",
    "RIG_STATUS_TOPIC",
    "SUMMARY_TOPIC",
    "SUMMARY_NODES",
    "ELECTRICAL",
    "ELECTRICAL_KEY",
    "DRIVE_LIMIT_KEY",
    "DEFAULT_RAMPS_KEY",
    "DIAGNOSTICS_TOPIC",
    "START_RUN_SERVICE",
    "STOP_RUN_SERVICE",
    "ESTOP_SERVICE",
    "RECORDER_START_SERVICE",
    "RECORDER_STOP_SERVICE",
    "RunState",
    "FINAL_STATES",
    "RIG_READY_STATES",
    "StopCause",
    "Refusal",
    "TRANSIENT_REFUSALS",
    "QosSpec",
    "STALL_BUDGET_S",
    "WRITER_HEARTBEAT_S",
    "SENSOR_PROFILE",
    "COMMAND_PROFILE",
    "CIRCUIT_LEASE_S",
    "CIRCUIT_STATE_PROFILE",
    "STATUS_PROFILE",
    "SUMMARY_PROFILE",
    "DIAGNOSTICS_PROFILE",
    "ParamKind",
    "ParamSpec",
    "EXECUTOR",
    "LOOP_MODE",
    "RUN_DIR",
    "RATE_HZ",
    "IDLE_STATUS_PERIOD_S",
    "SUSPENSION",
    "OUSTALOUP_CELLS",
    "OUSTALOUP_BAND_LOW",
    "OUSTALOUP_BAND_HIGH",
    "FORCE_PER_CURRENT",
    "LIVELINESS_LEASE",
    "BENCH",
    "RIG_STATUS_TOPIC_PARAM",
    "SAMPLES_TOPIC_PARAM",
    "RECORDER_REQUIRED_TOPICS",
    "REQUIRED_TOPICS_PARAM",
    "NODE_PARAMS",
    "SIM_RIG_PARAMS",
    "ACTUATOR_PARAMS",
    "CIRCUIT_MODEL_PARAMS",
    "DAQ_PARAMS",
    "RECORDER_PARAMS",
    "PARAMS_BY_NODE",
]

RIG_PREFIX = "/rig/"
"""Every bench topic lives under this prefix (the recorder takes all of them)."""

SAMPLES_TOPIC = "/rig/daq/samples"
PORT_TOPIC = "/rig/daq/port"
DAQ_STATUS_TOPIC = "/rig/daq/status"
CIRCUIT_STATE_TOPIC = "/rig/circuit/state"
CIRCUIT_STATUS_TOPIC = "/rig/circuit/status"
COMMAND_TOPIC = "/rig/actuator/command"
RUN_STATUS_TOPIC = "/rig/actuator/status"
RIG_STATUS_TOPIC = "/rig/status"
RUN_SEQUENCE_TOPICS = (COMMAND_TOPIC,)
"""The streams whose ``seq`` counts from 0 at the start of every run, on every graph: the
actuator's commands. A record of one that begins later has lost its head. The DAQ's samples,
and the port blocks and circuit states that carry their numbers, count from 0 per run only on the
simulated rig: a hardware acquisition numbers on from its activation, so their head cannot be
judged from the numbers. The status topics count on across runs."""
SUMMARY_TOPIC = "/rig/run/summary"
"""Each node's summary of a run once it has ended (RunSummary: JSON), recorded in the run's bag."""
SUMMARY_NODES = ("sim_rig", "daq", "circuit_model", "actuator")
"""The nodes that summarise every run of the simulated graph (the lab's has no sim_rig)."""
ELECTRICAL_KEY = "electrical"
"""The run summary's key that records how the network acted on the rig (one of
:data:`ELECTRICAL`), in the summary of the node that drives the motor: the simulated rig's
(its ``electrical`` parameter) or, on the lab's graph, the DAQ's (whose output drives the motor
drive: ``emulated`` when the circuit model's states were in emulate mode, the drive following
them through this output or the hardware-timed loop; ``built`` when they only predicted)."""
DRIVE_LIMIT_KEY = "drive_current_limit"
"""The run summary's key for the motor drive's current limit over the run
(:func:`fosusp_core.drive_limit.limit_summary`: ``limit_A``, ``clamps``, ``samples``, ``peak_A``),
in the summary of the node that clamps the current: the simulated rig's, on the lab's graph the
DAQ's (the cDAQ's current output) or the circuit model's (the hardware-timed emulation loop)."""
DEFAULT_RAMPS_KEY = "default_ramps_s"
"""The actuator's run summary's key for its own ramp-in and ramp-out ``[in, out]`` [s] (its
``ramp_in`` / ``ramp_out``), which it plays for a run spec that gives none: what a reader of the
record leaves out of such a run."""
DIAGNOSTICS_TOPIC = "/diagnostics"

START_RUN_SERVICE = "/rig/actuator/start_run"
STOP_RUN_SERVICE = "/rig/actuator/stop_run"
ESTOP_SERVICE = "/rig/actuator/estop"
RECORDER_START_SERVICE = "/recorder/start"
RECORDER_STOP_SERVICE = "/recorder/stop"

STACKS_SIGNAL = signal.SIGUSR1
"""The signal that asks a node process to write where each of its threads is into its log: the
launcher sends it to a node that did not stop on SIGINT, before it kills it."""


class _Labelled(IntEnum):
    """A code that is also written as a word (summaries, manifests, reports): its name in lower case."""

    @property
    def label(self) -> str:
        """The code as a word: its name in lower case (``StopCause.GUARD_TRIP.label == "guard_trip"``)."""
        return self.name.lower()

    @classmethod
    def from_label(cls, label: object, default: Self) -> Self:
        """The code a word names (:attr:`label`); ``default`` for a word this version does not know.

        Examples
        --------
        >>> RunState.from_label("fault", RunState.IDLE) is RunState.FAULT
        True
        >>> StopCause.from_label("a cause from a newer fosusp", StopCause.RIG_FAULT) is StopCause.RIG_FAULT
        True
        """
        member = cls.__members__.get(str(label).upper())
        return member if member is not None and member.label == label else default


class RunState(_Labelled):
    """``RigStatus.state``: the rig's, the DAQ's and the run controller's state."""

    IDLE = 0
    ARMED = 1
    RUNNING = 2
    RAMPING_DOWN = 3
    FINISHED = 4
    FAULT = 5
    ESTOP = 6

    @property
    def final(self) -> bool:
        """The state ends a run."""
        return self in FINAL_STATES


FINAL_STATES = frozenset({RunState.FINISHED, RunState.FAULT, RunState.ESTOP})
"""States that end a run (on ``/rig/actuator/status``)."""

RIG_READY_STATES = frozenset({RunState.ARMED, RunState.FINISHED, RunState.FAULT})
"""The rig states (``/rig/status``) a run may start in: ARMED, or the last run's outcome, which the
rig shows until the next run's first command while its loop stays wired. Not ESTOP: a rig's own
e-stop is reset by a person, not by the next run."""


class StopCause(_Labelled):
    """``RigStatus.cause``: why a run stopped, or why a node faulted. Decide on this, never on
    ``reason`` (the same in words, for people).

    ``NONE`` while a run goes on and when it ran to its planned end. The run controller's final
    status (``/rig/actuator/status``) carries the cause of its stop; a stop it made for another
    node's fault carries that node's cause, so a guard trip seen by the rig first is still
    ``GUARD_TRIP``.
    """

    NONE = 0
    STOP_REQUEST = 1
    """A stop was asked for (``/rig/actuator/stop_run``): the run ends FINISHED, early."""
    ESTOP = 2
    """An e-stop (``/rig/actuator/estop``)."""
    DEACTIVATED = 3
    """The run controller was deactivated during the run."""
    FEEDBACK_LOST = 4
    """No samples on ``/rig/daq/samples`` for the run controller's ``watchdog_timeout``."""
    DAQ_FAULT = 5
    """The DAQ stopped acquiring (a driver or device fault, or its deactivation)."""
    RIG_FAULT = 6
    """The rig faulted or ended the run for a reason of its own (deactivated, a new run)."""
    CIRCUIT_NOT_ALIVE = 7
    """Lockstep: the circuit state is ``circuit_timeout`` late and the circuit model's liveliness is lost."""
    CIRCUIT_STALLED = 8
    """Lockstep: the circuit state is ``stall_timeout`` late."""
    CIRCUIT_MISSING = 9
    """Realtime: ``missing_limit`` consecutive cycles without circuit state."""
    COMMAND_TIMEOUT = 10
    """The rig had no actuator command within ``command_timeout``."""
    GUARD_TRIP = 11
    """The circuit model's passivity guard tripped (energy into the strut beyond its threshold)."""
    CIRCUIT_ERROR = 12
    """The circuit model faulted otherwise (an error in its loop or its hardware-timed emulation)."""
    RATE_MISMATCH = 13
    """The DAQ's samples came at another rate than the run controller planned the run at."""
    LOAD_LIMIT = 14
    """The actuator's force went beyond the rig's load limit (its limit detector on the load channel):
    the simulated rig's ``load_limit``, or on the lab the bench file's ``limits.load``, checked by the DAQ."""

    @classmethod
    def received(cls, code: int, default: StopCause) -> StopCause:
        """The cause a status gave; ``default`` for ``NONE`` or a code this version does not know."""
        try:
            cause = cls(int(code))
        except ValueError:
            return default
        return default if cause is cls.NONE else cause

    @classmethod
    def of_run(cls, state: int, code: int) -> StopCause:
        """The cause of a run that a run controller's status in ``state`` gives: its ``code``; for a
        final state without one (a node that sets none, an older one), the state's own.

        Examples
        --------
        >>> StopCause.of_run(RunState.RAMPING_DOWN, StopCause.GUARD_TRIP) is StopCause.GUARD_TRIP
        True
        >>> [StopCause.of_run(s, StopCause.NONE).label for s in (RunState.FINISHED, RunState.ESTOP, RunState.FAULT)]
        ['none', 'estop', 'rig_fault']
        """
        fallback = {RunState.ESTOP: cls.ESTOP, RunState.FAULT: cls.RIG_FAULT}.get(RunState(int(state)), cls.NONE)
        return cls.received(code, fallback)


class Refusal(IntEnum):
    """``StartRun.Response.code``: why a run (or a recording) was not started; 0 when it was."""

    ACCEPTED = 0
    NOT_ACTIVE = 1
    """The node is not in its active lifecycle state."""
    BUSY = 2
    """A run is already in progress (or being recorded)."""
    DAQ_NOT_ACQUIRING = 3
    """The interlock: the DAQ does not report ARMED."""
    RIG_NOT_ARMED = 4
    """The rig is not ready: its state is not one of :data:`RIG_READY_STATES`."""
    NO_RIG = 5
    """Nobody listens to the commands."""
    BAD_RUN_ID = 6
    """The run id is not a plain name."""
    UNSAFE_PROFILE = 7
    """The planned commands break a limit of the actuator (stroke, velocity, acceleration)."""
    BAD_SPEC = 8
    """The run spec cannot be read or is out of range."""
    NOT_READY = 9
    """The recorder has not matched every publisher it needs yet."""
    RATE_MISMATCH = 10
    """The DAQ's samples come at another rate than the run controller plans runs at."""


def run_id_problem(run_id: str) -> str | None:
    """Why ``run_id`` cannot name a run (it names the run's bag folder), or None.

    A plain name: not empty, no ``/``, not starting with ``.``.

    Examples
    --------
    >>> run_id_problem("class-c-20") is None
    True
    >>> run_id_problem("../x")
    "run id '../x' must be a plain name (not empty, no '/', not starting with '.')"
    """
    if run_id and "/" not in run_id and not run_id.startswith("."):
        return None
    return f"run id {run_id!r} must be a plain name (not empty, no '/', not starting with '.')"


TRANSIENT_REFUSALS = frozenset({Refusal.DAQ_NOT_ACQUIRING, Refusal.RIG_NOT_ARMED, Refusal.NO_RIG, Refusal.NOT_READY})
"""Refusals that clear by themselves right after a bring-up (each reader matches on its own
time): a caller may retry these, and only these, for a few seconds."""


# ---------------------------------------------------------------------------- QoS profiles
@dataclass(frozen=True, kw_only=True)
class QosSpec:
    """A QoS profile as plain data (KEEP_LAST history always; see the module notes).

    Attributes
    ----------
    depth : int
        KEEP_LAST queue depth [messages].
    reliable : bool
        RELIABLE (True) or BEST_EFFORT.
    transient_local : bool
        TRANSIENT_LOCAL (a late joiner gets the last ``depth`` messages) or VOLATILE.
    liveliness_lease : float or None
        AUTOMATIC liveliness with this lease [s]; None: the middleware's default (infinite).
    """

    depth: int
    reliable: bool = True
    transient_local: bool = False
    liveliness_lease: float | None = None

    def __post_init__(self) -> None:
        if self.depth < 1:
            raise ValueError(f"QoS depth must be at least 1, not {self.depth}")
        if self.liveliness_lease is not None and not self.liveliness_lease > 0:
            raise ValueError(f"liveliness lease must be > 0 s, not {self.liveliness_lease}")


STALL_BUDGET_S = 2.0
"""Seconds of 1 kHz traffic a queue can hold before a subscriber falls behind."""

WRITER_HEARTBEAT_S = 0.05
"""Heartbeat period of every bench writer [s] (``bench_nodes/fastdds_profiles.xml``).

A reliable message lost in transport is resent once the reader has seen a heartbeat; the last
messages of a stream wait for the periodic one. It must be well inside the recorder's
``drain_quiet``, or a bag can close before a stream's tail is repaired (Fast DDS's default is 3 s).
"""

SENSOR_PROFILE = QosSpec(depth=int(1000 * STALL_BUDGET_S))
"""``/rig/daq/samples`` and ``/rig/daq/port``: reliable, :data:`STALL_BUDGET_S` deep, volatile."""
COMMAND_PROFILE = QosSpec(depth=int(1000 * STALL_BUDGET_S))
"""``/rig/actuator/command``: as the samples (a lost command is a lost step)."""

CIRCUIT_LEASE_S = 0.03
"""Default liveliness lease of ``/rig/circuit/state`` [s] (parameter ``liveliness_lease``).

The rig must tell a circuit model that is gone (killed, crashed) from one that is only slow: in
lockstep a slow answer costs nothing but wall time, while a missing one must stop the run within
50 ms. Fast DDS asserts AUTOMATIC liveliness for a live process; measured here, a SIGKILLed
writer is reported not alive one lease after its last message. A machine so loaded that a live
process gets no CPU for a lease is reported the same way: raise the lease there.
"""
CIRCUIT_STATE_PROFILE = QosSpec(depth=int(1000 * STALL_BUDGET_S), liveliness_lease=CIRCUIT_LEASE_S)
"""``/rig/circuit/state``: the sensor profile with a liveliness lease (replace it with the
``liveliness_lease`` parameter's value; writer and reader must use the same lease, since a writer
offering a longer one does not match)."""
STATUS_PROFILE = QosSpec(depth=10, transient_local=True)
"""The ``RigStatus`` topics: reliable, and the last ones kept for a late joiner."""
SUMMARY_PROFILE = QosSpec(depth=32, transient_local=True)
"""Run summaries: reliable, and kept for a reader that joins after the run (eight runs of four nodes)."""
DIAGNOSTICS_PROFILE = QosSpec(depth=50)
"""``/diagnostics``: reliable, volatile."""


# ---------------------------------------------------------------------------- node parameters
LIVELINESS_LEASE = ParamSpec.real(
    "liveliness_lease",
    CIRCUIT_LEASE_S,
    lo=0.005,
    hi=60.0,
    unit="s",
    description="liveliness lease of /rig/circuit/state",
)
RIG_STATUS_TOPIC_PARAM = ParamSpec.text(
    "rig_status_topic",
    RIG_STATUS_TOPIC,
    description="where the rig reports whether it is ready (the lab: the DAQ's status topic)",
)
SAMPLES_TOPIC_PARAM = ParamSpec.text(
    "samples_topic", SAMPLES_TOPIC, description="sim backend: topic the simulated rig publishes its samples on"
)
RECORDER_REQUIRED_TOPICS = (SAMPLES_TOPIC, COMMAND_TOPIC, CIRCUIT_STATE_TOPIC)
"""The topics the recorder needs a matched publisher of before it starts a run (by default)."""
REQUIRED_TOPICS_PARAM = ParamSpec.text(
    "required_topics",
    ",".join(RECORDER_REQUIRED_TOPICS),
    description="comma-separated topics a run is not started without a matched publisher of (empty: none)",
)

NODE_PARAMS: tuple[ParamSpec, ...] = (EXECUTOR, RUN_DIR)
"""What every bench node takes (``bench_nodes.runtime.BenchNode``)."""
SIM_RIG_PARAMS: tuple[ParamSpec, ...] = (
    RATE_HZ,
    SUSPENSION,
    OUSTALOUP_CELLS,
    OUSTALOUP_BAND_LOW,
    OUSTALOUP_BAND_HIGH,
    FORCE_PER_CURRENT,
    LIVELINESS_LEASE,
    *SIM_RIG_OWN,
)
"""``sim_rig``: the simulated rig's (besides :data:`NODE_PARAMS`)."""
ACTUATOR_PARAMS: tuple[ParamSpec, ...] = (RATE_HZ, *ACTUATOR_OWN, BENCH, RIG_STATUS_TOPIC_PARAM)
"""``actuator``: the run controller's (besides :data:`NODE_PARAMS`)."""
CIRCUIT_MODEL_PARAMS: tuple[ParamSpec, ...] = (
    RATE_HZ,
    SUSPENSION,
    OUSTALOUP_CELLS,
    OUSTALOUP_BAND_LOW,
    OUSTALOUP_BAND_HIGH,
    FORCE_PER_CURRENT,
    LIVELINESS_LEASE,
    *CIRCUIT_MODEL_OWN,
    BENCH,
)
"""``circuit_model``: the circuit model's (besides :data:`NODE_PARAMS`)."""
DAQ_PARAMS: tuple[ParamSpec, ...] = (RATE_HZ, SAMPLES_TOPIC_PARAM, BENCH, LIVELINESS_LEASE, SUSPENSION, *DAQ_OWN)
"""``daq``: the acquisition's (besides :data:`NODE_PARAMS`); ``suspension`` gives the static wheel load
that a bench file's load limit is checked with."""
RECORDER_PARAMS: tuple[ParamSpec, ...] = (*RECORDER_OWN, REQUIRED_TOPICS_PARAM)
"""``recorder``: the recorder's (besides :data:`NODE_PARAMS`)."""

PARAMS_BY_NODE: Mapping[str, tuple[ParamSpec, ...]] = MappingProxyType(
    {
        "sim_rig": NODE_PARAMS + SIM_RIG_PARAMS,
        "actuator": NODE_PARAMS + ACTUATOR_PARAMS,
        "circuit_model": NODE_PARAMS + CIRCUIT_MODEL_PARAMS,
        "daq": NODE_PARAMS + DAQ_PARAMS,
        "recorder": NODE_PARAMS + RECORDER_PARAMS,
    }
)
"""Every parameter each node declares, by node name."""
