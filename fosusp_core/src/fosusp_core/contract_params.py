"""The bench nodes' parameters: name, type, default, range, unit and description, each written once.

Part of the wire contract (import these from :mod:`fosusp_core.contract`, which also holds the
parameters whose defaults are topic names, and every node's tuple). A node declares its tuple
through ``bench_nodes.params.Declarer.declare_all``; the launcher writes params files with the
same names. A parameter several nodes take (``rate_hz``, the Oustaloup band, ...) is one
:class:`ParamSpec` object listed in each of their tuples, so they cannot drift apart.

Examples
--------
>>> RATE_HZ.name, RATE_HZ.default, RATE_HZ.unit
('rate_hz', 1000.0, 'Hz')
>>> OUSTALOUP_CELLS.kind, OUSTALOUP_CELLS.lo <= OUSTALOUP_CELLS.default <= OUSTALOUP_CELLS.hi
('int', True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from fosusp_core.oustaloup import DEFAULT_BAND, DEFAULT_CELLS

__all__ = [
    "IDLE_STATUS_PERIOD_S",
    "ELECTRICAL",
    "ParamKind",
    "ParamSpec",
    "EXECUTOR",
    "LOOP_MODE",
    "RUN_DIR",
    "RATE_HZ",
    "SUSPENSION",
    "OUSTALOUP_CELLS",
    "OUSTALOUP_BAND_LOW",
    "OUSTALOUP_BAND_HIGH",
    "FORCE_PER_CURRENT",
    "BENCH",
    "SIM_RIG_OWN",
    "ACTUATOR_OWN",
    "CIRCUIT_MODEL_OWN",
    "DAQ_OWN",
    "RECORDER_OWN",
]

ParamKind = Literal["float", "int", "choice", "text", "bool"]
"""The parameter types: ROS double, integer, string from a fixed set, free string, bool."""

ParamValue = float | int | str | bool

_REL_TOL = 1e-6
"""rclpy's ``Node.PARAM_REL_TOL``: a float this close to an end of its range is in it."""


@dataclass(frozen=True, kw_only=True)
class ParamSpec:
    """One node parameter.

    Build one with :meth:`real`, :meth:`integer`, :meth:`choice`, :meth:`text` or :meth:`flag`.

    Attributes
    ----------
    name : str
        The ROS parameter name (dotted for a nested params-file section, e.g. ``oustaloup.cells``).
    kind : {"float", "int", "choice", "text", "bool"}
        Its type.
    default : float, int, str or bool
        The value when nothing sets it.
    description : str
        What it does (without the unit; the declarer adds it).
    lo, hi : float or None
        The closed range of a float or int parameter; None for the other kinds.
    unit : str
        SI unit of a float parameter (``"-"`` when dimensionless); empty for the other kinds.
    choices : tuple of str
        The allowed values of a choice parameter; empty for the other kinds.

    Raises
    ------
    ValueError
        The spec contradicts itself: a default out of its range or choices, a float without a
        unit, a range on a text parameter, a default of the wrong type.
    """

    name: str
    kind: ParamKind
    default: ParamValue
    description: str
    lo: float | None = None
    hi: float | None = None
    unit: str = ""
    choices: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        problem = self.problem()
        if problem:
            raise ValueError(f"parameter {self.name}: {problem}")

    def allowed(self) -> str:
        """What a value may be, as the node's refusal says it (``0.0001 .. 20 m/s``, ``one of a, b``)."""
        if self.kind == "float":
            return f"{self.lo:g} .. {self.hi:g} {self.unit}"
        if self.kind == "int":
            return f"{self.lo:g} .. {self.hi:g}"
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        return "true or false" if self.kind == "bool" else "text"

    def refusal(self, value: object) -> str:
        """Why a node that declares this parameter refuses ``value`` at start-up, or ``""``.

        The node's own check, applied without starting it: the type (a params file's ``1`` is an
        integer, refused for a float), the closed range with the middleware's relative
        tolerance of 1e-6 at its ends, the choices. ``bench_nodes.params.Declarer`` declares the
        same spec, and a test holds the two to the same answers.

        Examples
        --------
        >>> RATE_HZ.refusal(1000.0), RATE_HZ.refusal(50.0)
        ('', 'must be 100 .. 10000 Hz')
        >>> RATE_HZ.refusal(1000)
        'must be a float (100 .. 10000 Hz); write floats with a dot, e.g. 1000.0'
        >>> RATE_HZ.refusal(20000)  # with a dot it would still be refused: no hint to write it so
        'must be a float (100 .. 10000 Hz)'
        """
        kinds: dict[str, type] = {"float": float, "int": int, "choice": str, "text": str, "bool": bool}
        if isinstance(value, bool) != (self.kind == "bool") or not isinstance(value, kinds[self.kind]):
            hint = ""
            if self.kind == "float" and isinstance(value, int) and not isinstance(value, bool):
                # The dot is the fix only where the value as a float would be allowed.
                hint = "" if self.refusal(float(value)) else f"; write floats with a dot, e.g. {float(value)!r}"
            return f"must be a{'n' if self.kind == 'int' else ''} {self.kind} ({self.allowed()}){hint}"
        if self.kind == "int" and not self.lo <= value <= self.hi:  # type: ignore[operator]
            return f"must be {self.allowed()}"
        if self.kind == "float":
            assert self.lo is not None and self.hi is not None  # __post_init__: numbers have a range
            v = float(value)  # type: ignore[arg-type]
            edge = math.isclose(v, self.lo, rel_tol=_REL_TOL) or math.isclose(v, self.hi, rel_tol=_REL_TOL)
            if not edge and not self.lo < v < self.hi:
                return f"must be {self.allowed()}"
        if self.kind == "choice" and value not in self.choices:
            return f"must be {self.allowed()}"
        return ""

    def problem(self) -> str:
        """What is wrong with this spec, or ``""`` (the check :meth:`__post_init__` applies)."""
        if not self.name or not self.description:
            return "a name and a description are required"
        numeric = self.kind in ("float", "int")
        if numeric != (self.lo is not None and self.hi is not None):
            return "a float or int parameter, and only one, has a range lo .. hi"
        types: dict[str, type | tuple[type, ...]] = {"float": float, "int": int, "choice": str, "text": str}
        wanted = types.get(self.kind, bool)
        if isinstance(self.default, bool) != (self.kind == "bool") or not isinstance(self.default, wanted):
            return f"default {self.default!r} is not a {self.kind}"
        if numeric and not (self.lo <= self.default <= self.hi):  # type: ignore[operator]
            return f"default {self.default!r} is outside {self.lo} .. {self.hi}"
        if (self.kind == "float") != bool(self.unit):
            return "a float parameter, and only one, has a unit"
        if (self.kind == "choice") != bool(self.choices) or (self.choices and self.default not in self.choices):
            return f"default {self.default!r} must be one of the choices {self.choices}"
        return ""

    @classmethod
    def real(cls, name: str, default: float, *, lo: float, hi: float, unit: str, description: str) -> ParamSpec:
        """A float parameter in ``[lo, hi]`` [``unit``]."""
        return cls(name=name, kind="float", default=float(default), lo=lo, hi=hi, unit=unit, description=description)

    @classmethod
    def integer(cls, name: str, default: int, *, lo: int, hi: int, description: str) -> ParamSpec:
        """An integer parameter in ``[lo, hi]``."""
        return cls(name=name, kind="int", default=default, lo=lo, hi=hi, description=description)

    @classmethod
    def choice(cls, name: str, default: str, *, choices: tuple[str, ...], description: str) -> ParamSpec:
        """A text parameter that must be one of ``choices``."""
        return cls(name=name, kind="choice", default=default, choices=choices, description=description)

    @classmethod
    def text(cls, name: str, default: str, *, description: str) -> ParamSpec:
        """A free text parameter (a path, an identifier, a comma-separated list)."""
        return cls(name=name, kind="text", default=default, description=description)

    @classmethod
    def flag(cls, name: str, default: bool, *, description: str) -> ParamSpec:
        """A bool parameter."""
        return cls(name=name, kind="bool", default=default, description=description)


# ---------------------------------------------------------------------------- shared by several nodes
EXECUTOR = ParamSpec.choice(
    "executor", "events", choices=("events", "single_threaded"), description="rclpy executor this node's process spins"
)
LOOP_MODE = ParamSpec.choice("mode", "lockstep", choices=("lockstep", "realtime"), description="loop pacing")
"""The bench's loop pacing: the rig's ``mode``, and the top-level ``mode`` of a bench YAML."""
RUN_DIR = ParamSpec.text(
    "run_dir", "out/runs", description="the session's folder: the recorder's bags/ (unless bag_dir) and the node logs"
)
RATE_HZ = ParamSpec.real(
    "rate_hz",
    1000.0,
    lo=100.0,
    hi=10000.0,
    unit="Hz",
    description="the bench rate: samples, commands and the rate the network is discretised at",
)
SUSPENSION = ParamSpec.text(
    "suspension", "preset:fo_isd", description="strut on the rig and modelled: preset:NAME or a suspension YAML path"
)
OUSTALOUP_CELLS = ParamSpec.integer(
    "oustaloup.cells", DEFAULT_CELLS, lo=1, hi=60, description="Oustaloup cells per fractional element"
)
OUSTALOUP_BAND_LOW = ParamSpec.real(
    "oustaloup.band_low", DEFAULT_BAND[0], lo=1e-6, hi=1e3, unit="rad/s", description="Oustaloup band lower edge"
)
OUSTALOUP_BAND_HIGH = ParamSpec.real(
    "oustaloup.band_high", DEFAULT_BAND[1], lo=1.0, hi=1e7, unit="rad/s", description="Oustaloup band upper edge"
)
FORCE_PER_CURRENT = ParamSpec.real(
    "force_per_current", 0.0, lo=0.0, hi=1e5, unit="N/A", description="motor force constant Kf (0: sqrt(Ke))"
)
BENCH = ParamSpec.text(
    "bench",
    "",
    description="the lab's bench file (empty: the simulated bench): the actuator's limits, the nidaqmx "
    "backend's chassis, modules, channels, scales and limits, io hwtsp's emulation: section",
)

ELECTRICAL = ("emulated", "built")
"""How the strut's network acts on the rig: ``emulated``, the motor drive follows the circuit
model's current; ``built``, the network is on the motor's terminals and nothing drives them."""


# ---------------------------------------------------------------------------- one node's own
IDLE_STATUS_PERIOD_S = 0.5
"""How often the run controller's status repeats between runs [s] (during a run: its ``status_period``)."""


def _status_period(topic: str, carrying: str, idle: str = "") -> ParamSpec:
    """A node's ``status_period``: how often its status on ``topic`` repeats during a run."""
    return ParamSpec.real(
        "status_period",
        0.2,
        lo=0.1,
        hi=0.5,
        unit="s",
        description=f"how often {topic} repeats during a run, with {carrying} (it also goes out on every change{idle})",
    )


SIM_RIG_OWN: tuple[ParamSpec, ...] = (
    LOOP_MODE,
    ParamSpec.choice(
        "electrical",
        "emulated",
        choices=ELECTRICAL,
        description="motor drive follows the circuit model's current (emulated) or the network is on the motor (built)",
    ),
    ParamSpec.real(
        "actuator.natural_frequency",
        0.0,
        lo=0.0,
        hi=2000.0,
        unit="Hz",
        description="servo natural frequency (0: ideal actuator)",
    ),
    ParamSpec.real("actuator.damping", 0.7, lo=0.05, hi=10.0, unit="-", description="servo damping ratio"),
    ParamSpec.real("actuator.delay", 0.0, lo=0.0, hi=0.1, unit="s", description="servo transport delay, whole samples"),
    ParamSpec.real(
        "drive.delay",
        0.0,
        lo=0.0,
        hi=1.0,
        unit="s",
        description="emulated drive: loop delay of each current command, whole samples",
    ),
    ParamSpec.real(
        "drive.bandwidth",
        0.0,
        lo=0.0,
        hi=1e5,
        unit="Hz",
        description="emulated drive: current-loop bandwidth (0: ideal)",
    ),
    ParamSpec.real(
        "drive.current_limit",
        30.0,
        lo=1e-3,
        hi=1e4,
        unit="A",
        description="emulated drive: largest |current| commanded; a larger one is clamped and counted in the run "
        "summary (as the lab bench file's outputs.current.limit)",
    ),
    ParamSpec.real(
        "load_limit",
        25000.0,
        lo=1.0,
        hi=1e6,
        unit="N",
        description="load limit detector: largest |actuator force| (static wheel load less the dynamic tyre load)",
    ),
    ParamSpec.real("sensors.accel_noise", 0.0, lo=0.0, hi=100.0, unit="m/s^2", description="accelerometer noise RMS"),
    ParamSpec.real(
        "sensors.laser_resolution",
        0.0,
        lo=0.0,
        hi=1e-2,
        unit="m",
        description="laser displacement quantisation step (0: none)",
    ),
    ParamSpec.real("sensors.load_noise", 0.0, lo=0.0, hi=1e4, unit="N", description="load-cell noise RMS"),
    ParamSpec.real(
        "sensors.port_voltage_noise",
        0.0,
        lo=0.0,
        hi=10.0,
        unit="V",
        description="built network: noise RMS of the measured port (motor terminal) voltage",
    ),
    ParamSpec.real(
        "sensors.port_current_noise",
        0.0,
        lo=0.0,
        hi=10.0,
        unit="A",
        description="built network: noise RMS of the measured port current",
    ),
    ParamSpec.integer("sensors.seed", 0, lo=0, hi=2**31 - 1, description="seed of the sensor noise (the same per run)"),
    ParamSpec.real(
        "circuit_timeout",
        0.03,
        lo=0.001,
        hi=60.0,
        unit="s",
        description="lockstep: a circuit state this late from a circuit model that is not alive is missing",
    ),
    ParamSpec.real(
        "stall_timeout", 5.0, lo=0.01, hi=600.0, unit="s", description="lockstep: a circuit state this late is missing"
    ),
    ParamSpec.real(
        "command_timeout",
        2.0,
        lo=0.01,
        hi=600.0,
        unit="s",
        description="wall time an actuator command may take before the run ends",
    ),
    ParamSpec.integer(
        "missing_limit",
        20,
        lo=1,
        hi=100000,
        description="realtime: consecutive cycles without circuit state before FAULT",
    ),
    ParamSpec.real(
        "deadline_tolerance",
        5e-4,
        lo=0.0,
        hi=0.1,
        unit="s",
        description="realtime: a sample later than this after its tick misses",
    ),
    ParamSpec.real(
        "spin_margin",
        2e-4,
        lo=0.0,
        hi=0.01,
        unit="s",
        description="realtime: poll (not wait) this long before each tick",
    ),
    ParamSpec.text(
        "expected_readers",
        "circuit_model,actuator",
        description="nodes that must read /rig/daq/samples before the rig is ARMED (comma-separated)",
    ),
)
"""The simulated rig's own parameters (the shared ones are added in :mod:`fosusp_core.contract`)."""

ACTUATOR_OWN: tuple[ParamSpec, ...] = (
    ParamSpec.real(
        "limits.stroke", 0.1, lo=1e-4, hi=1.0, unit="m", description="largest |displacement| about mid-stroke"
    ),
    ParamSpec.real("limits.velocity", 1.2, lo=1e-4, hi=20.0, unit="m/s", description="largest |velocity|"),
    ParamSpec.real(
        "limits.acceleration", 150.0, lo=1e-3, hi=2000.0, unit="m/s^2", description="largest |acceleration|"
    ),
    ParamSpec.real(
        "limits.stop_time", 0.5, lo=0.02, hi=10.0, unit="s", description="an e-stop reaches rest within this time"
    ),
    ParamSpec.real("ramp_in", 1.0, lo=0.0, hi=60.0, unit="s", description="default cosine ramp-in"),
    ParamSpec.real("ramp_out", 1.0, lo=0.0, hi=60.0, unit="s", description="default cosine ramp-out"),
    ParamSpec.real(
        "watchdog_timeout",
        0.5,
        lo=0.005,
        hi=60.0,
        unit="s",
        description="wall time without feedback samples before a stop",
    ),
    ParamSpec.integer("lead", 10, lo=0, hi=500, description="commands sent ahead of the last sample received"),
    ParamSpec.real(
        "poll_period",
        0.002,
        lo=0.0005,
        hi=0.05,
        unit="s",
        description="how often the samples received are taken off (pacing)",
    ),
    _status_period(
        "/rig/actuator/status", "the commands sent so far", f"; between runs every {IDLE_STATUS_PERIOD_S:g} s"
    ),
)
"""The actuator's own parameters (with ``rig_status_topic``: :mod:`fosusp_core.contract`)."""

CIRCUIT_MODEL_OWN: tuple[ParamSpec, ...] = (
    ParamSpec.choice(
        "mode",
        "emulate",
        choices=("monitor", "emulate"),
        description="predict (monitor) or command the drive (emulate)",
    ),
    ParamSpec.choice(
        "network",
        "suspension",
        choices=("suspension", "none"),
        description="the suspension's network, or none (no current)",
    ),
    ParamSpec.real(
        "guard.energy_limit",
        1.0,
        lo=1e-6,
        hi=1e6,
        unit="J",
        description="emulate: energy the port may deliver before the run stops",
    ),
    ParamSpec.real(
        "guard.window",
        1.0,
        lo=0.001,
        hi=600.0,
        unit="s",
        description="emulate: sliding window of the passivity observer",
    ),
    ParamSpec.real(
        "guard.loop_delay",
        0.0,
        lo=0.0,
        hi=1.0,
        unit="s",
        description="emulate: the I/O path's declared delay, whole samples",
    ),
    ParamSpec.real(
        "port.error_window",
        1.0,
        lo=0.01,
        hi=60.0,
        unit="s",
        description="monitor: window of the predicted vs measured current",
    ),
    ParamSpec.choice(
        "io",
        "topic",
        choices=("topic", "hwtsp"),
        description="step on /rig/daq/samples (topic), or close the loop on the bench file's hardware-timed "
        "single-point emulation device (hwtsp, emulate mode)",
    ),
)
"""The circuit model's own parameters."""

DAQ_OWN: tuple[ParamSpec, ...] = (
    ParamSpec.choice("backend", "sim", choices=("sim", "nidaqmx"), description="acquisition backend"),
    ParamSpec.real(
        "poll_period",
        0.005,
        lo=0.001,
        hi=0.1,
        unit="s",
        description="how often blocks queued by a driver thread are taken off",
    ),
    _status_period("/rig/daq/status", "the run's samples so far"),
    ParamSpec.flag(
        "drive_current",
        True,
        description="output backend: drive the motor drive's current from /rig/circuit/state in emulate mode; "
        "false holds the current output at 0 A (a hardware-timed single-point device drives it)",
    ),
)
"""The acquisition node's own parameters (with ``samples_topic``: :mod:`fosusp_core.contract`)."""

RECORDER_OWN: tuple[ParamSpec, ...] = (
    ParamSpec.text("bag_dir", "", description="folder of the bags, one <run_id>/ folder each (empty: <run_dir>/bags)"),
    ParamSpec.real(
        "max_loss_s", 1.0, lo=0.05, hi=10.0, unit="s", description="most data a crash of the recorder may lose"
    ),
    ParamSpec.real(
        "discovery_period", 0.5, lo=0.05, hi=10.0, unit="s", description="how often new /rig topics are looked for"
    ),
    ParamSpec.real(
        "drain_quiet",
        0.3,
        lo=0.02,
        hi=10.0,
        unit="s",
        description="data topics quiet this long after a stop: all is in",
    ),
    ParamSpec.real(
        "drain_timeout",
        5.0,
        lo=0.1,
        hi=60.0,
        unit="s",
        description="longest wait for the last messages after a stop",
    ),
    ParamSpec.real(
        "poll_period",
        0.02,
        lo=0.001,
        hi=0.5,
        unit="s",
        description="how often the data topics' queued messages are taken",
    ),
)
"""The recorder's own parameters (with ``required_topics``: :mod:`fosusp_core.contract`)."""
