"""The bench graph's wire contract: topic and service names, run states and refusal codes.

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
"""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "RIG_PREFIX",
    "SAMPLES_TOPIC",
    "PORT_TOPIC",
    "DAQ_STATUS_TOPIC",
    "CIRCUIT_STATE_TOPIC",
    "CIRCUIT_STATUS_TOPIC",
    "COMMAND_TOPIC",
    "RUN_STATUS_TOPIC",
    "RIG_STATUS_TOPIC",
    "SUMMARY_TOPIC",
    "SUMMARY_NODES",
    "DIAGNOSTICS_TOPIC",
    "START_RUN_SERVICE",
    "STOP_RUN_SERVICE",
    "ESTOP_SERVICE",
    "RECORDER_START_SERVICE",
    "RECORDER_STOP_SERVICE",
    "RunState",
    "FINAL_STATES",
    "Refusal",
    "TRANSIENT_REFUSALS",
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
SUMMARY_TOPIC = "/rig/run/summary"
"""Each node's summary of a run once it has ended (RunSummary: JSON), recorded in the run's bag."""
SUMMARY_NODES = ("sim_rig", "daq", "circuit_model", "actuator")
"""The nodes that summarise every run of the simulated graph (the lab's has no sim_rig)."""
DIAGNOSTICS_TOPIC = "/diagnostics"

START_RUN_SERVICE = "/rig/actuator/start_run"
STOP_RUN_SERVICE = "/rig/actuator/stop_run"
ESTOP_SERVICE = "/rig/actuator/estop"
RECORDER_START_SERVICE = "/recorder/start"
RECORDER_STOP_SERVICE = "/recorder/stop"


class RunState(IntEnum):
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
    """The rig does not report ARMED."""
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


TRANSIENT_REFUSALS = frozenset({Refusal.DAQ_NOT_ACQUIRING, Refusal.RIG_NOT_ARMED, Refusal.NO_RIG, Refusal.NOT_READY})
"""Refusals that clear by themselves right after a bring-up (each reader matches on its own
time): a caller may retry these, and only these, for a few seconds."""
