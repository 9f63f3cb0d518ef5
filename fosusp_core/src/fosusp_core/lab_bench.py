"""The lab bench file: NI cDAQ chassis, C Series modules, channels, scales, rates and limits.

:func:`bench_from_mapping` checks a parsed bench YAML (``yaml.safe_load``) against the real
module types of :data:`MODULES` and :data:`CHASSIS` and returns a :class:`LabBench` from
which the NI-DAQmx backend builds its tasks without further decisions. Every refusal is one
line naming the key, the value and what is allowed (:class:`~fosusp_core.errors.ParameterError`,
:class:`~fosusp_core.errors.UnknownKeyError`). Pure: no file access, no NI-DAQmx.

The module catalogue (datasheet values):

===========  ===  ======  =========================  ==========================================
module       dir  ch      converter, range           sample rates
===========  ===  ======  =========================  ==========================================
NI 9234      AI   4       24-bit delta-sigma, ±5 V,  51.2 kS/s / n, n = 1..31 (1.652..51.2 kS/s);
                          IEPE 0 or 2 mA, AC or DC   input delay 38.4 / fs + 3.2 µs;
                          coupled                    AC coupling: high-pass, -3 dB at 0.5 Hz
NI 9215      AI   4       16-bit SAR, ±10 V          up to 100 kS/s/ch, simultaneous
NI 9263      AO   4       16-bit, ±10 V              up to 100 kS/s/ch
===========  ===  ======  =========================  ==========================================

Chassis: cDAQ-9188 (Ethernet, 8 slots, three AI timing engines, one AO timing engine).

Acquisition modes (``acquisition.mode``), because an NI 9234 cannot run at a 1 kHz bench rate:

- ``direct``: one AI task at the bench rate (only when every AI module can run it);
- ``resample``: one AI task at a legal module rate ``acquisition.rate_hz`` (e.g. 3.2 kS/s =
  51.2 kS/s / 16) with every channel, polyphase-resampled to the bench rate
  (:mod:`fosusp_core.resample`). The resampler delays every channel alike, but the channels are
  **not aligned**: the NI 9234's own filter delay (38.4 / fs + 3.2 µs, 12.0 ms at 3.2 kS/s) makes
  body_acc lag the NI 9215 channels. The backend reports each channel's delay (as NI-DAQmx reads
  it back) rather than delay the loop's signals by as much;
- ``split``: the SAR modules (NI 9215) in their own task at the bench rate (no resampling
  delay on the closed-loop signals), the delta-sigma modules in a second task at
  ``acquisition.rate_hz``, resampled; both start on the first task's start trigger. The second
  task runs on the delta-sigma module's own timebase, so the two drift apart (up to ~100 ppm);
  the backend reports it and does not correct it.

The AO task (NI 9263) always runs at the bench rate on the master AI task's start trigger. That
terminal is not a bench-file setting (``start_trigger:`` is refused): NI-DAQmx names it only after
reserving the master task, when the chassis has chosen its timing engine.

The load limit (``limits.load``, optional, shipped): the largest actuator force the lab's
second line of defence lets a run have, |static wheel load - dynamic tyre load| [N], the same
meaning as the simulated rig's ``load_limit`` (:func:`fosusp_core.rig_control.load_limit_reason`).
daq_node checks every sample of ``tyre_load`` against it (:mod:`fosusp_core.load_watch`); absent,
nothing in fosusp watches the load (the actuator controller's own limit detector still does).

Optional parts for emulate mode (:mod:`fosusp_core.emulation_config`): ``drive.bandwidth`` (the
motor drive's current loop [Hz]), an ``emulation:`` section (a hardware-timed single-point loop
on an X Series device), and the network port's inputs ``port_voltage`` [V] and
``port_current`` [A] (:data:`PORT_INPUTS`, voltage channels through a linear scale).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

from fosusp_core.actuation import ActuatorLimits
from fosusp_core.bench_reader import BenchReader
from fosusp_core.command_output import CommandOutput, CurrentScale, DisplacementScale
from fosusp_core.daq_hardware import CHASSIS, MODULES, ChassisType, LinearScale, ModuleType
from fosusp_core.emulation_config import (
    DEFAULT_DRIVE_BANDWIDTH,
    EmulationConfig,
    drive_from_reader,
    emulation_from_reader,
)
from fosusp_core.errors import ParameterError
from fosusp_core.resample import rational_ratio

__all__ = [
    "INPUT_CHANNELS",
    "INPUT_UNITS",
    "PORT_INPUTS",
    "OUTPUT_CHANNELS",
    "ACQUISITION_MODES",
    "G0",
    "LOAD_LIMIT_MAX",
    "ModuleType",
    "ChassisType",
    "MODULES",
    "CHASSIS",
    "Module",
    "LinearScale",
    "InputChannel",
    "OutputChannel",
    "AiTask",
    "LabBench",
    "bench_from_mapping",
]

INPUT_CHANNELS = ("body_acc", "working_space", "relative_velocity", "tyre_load", "actuator_disp")
"""The bench's acquired channels, in DaqSamples order (``bench_nodes.backends.protocol.CHANNELS``)."""
INPUT_UNITS: Mapping[str, str] = {
    "body_acc": "m/s^2",
    "working_space": "m",
    "relative_velocity": "m/s",
    "tyre_load": "N",
    "actuator_disp": "m",
    "port_voltage": "V",
    "port_current": "A",
}
"""SI unit of each input channel."""
PORT_INPUTS = ("port_voltage", "port_current")
"""Optional inputs: the motor's terminal voltage [V] and current [A] (the network port, measured)."""
OUTPUT_CHANNELS = ("displacement", "current")
"""AO channels: actuator controller external command, motor drive current command."""
ACQUISITION_MODES = ("direct", "resample", "split")
G0 = 9.80665
"""Standard gravity [m/s^2] (accelerometer sensitivities are in mV/g)."""


@dataclass(frozen=True)
class Module:
    """One module in a chassis slot; ``device`` is its NI-DAQmx name (``cDAQ1Mod1``)."""

    slot: int
    product: str
    device: str

    @property
    def type(self) -> ModuleType:
        return MODULES[self.product]


@dataclass(frozen=True)
class InputChannel:
    """One acquired channel.

    Attributes
    ----------
    name : str
        One of :data:`INPUT_CHANNELS`.
    kind : {"accel", "voltage", "derived"}
        IEPE accelerometer, voltage through a linear scale, or the backward difference of
        another channel (``derive_from``) at the acquisition rate.
    slot, channel : int
        Module slot and channel index (``-1`` for derived channels).
    physical : str
        NI-DAQmx physical channel, e.g. ``cDAQ1Mod2/ai0`` (empty for derived channels).
    min_value, max_value : float
        Expected range [SI unit of the channel]; sets the module's gain.
    offset : float
        Calibration offset subtracted from every sample [SI unit].
    sensitivity : float
        Accelerometers: sensitivity [mV/g].
    excitation : float
        Accelerometers: IEPE excitation current [A].
    scale : LinearScale or None
        Voltage channels: the custom scale.
    derive_from : str
        Derived channels: the source channel.
    coupling : {"AC", "DC", ""}
        Accelerometers: the input coupling (IEPE needs AC); empty for the others (SAR: DC only).
    highpass_hz : float
        AC-coupled channels: the coupling's -3 dB high-pass corner [Hz]; 0 otherwise.
    """

    name: str
    kind: Literal["accel", "voltage", "derived"]
    slot: int = -1
    channel: int = -1
    physical: str = ""
    min_value: float = 0.0
    max_value: float = 0.0
    offset: float = 0.0
    sensitivity: float = 0.0
    excitation: float = 0.0
    scale: LinearScale | None = None
    derive_from: str = ""
    coupling: Literal["AC", "DC", ""] = ""
    highpass_hz: float = 0.0


@dataclass(frozen=True)
class OutputChannel:
    """One AO channel: ``name`` in :data:`OUTPUT_CHANNELS`, its slot, index and physical name."""

    name: str
    slot: int
    channel: int
    physical: str


@dataclass(frozen=True)
class AiTask:
    """One NI-DAQmx AI task the backend creates.

    Attributes
    ----------
    name : str
        Task name.
    role : {"master", "slave"}
        The master is started last and its start trigger starts every other task.
    rate : Fraction
        Sample clock [Hz], exact.
    channels : tuple of str
        Input channels (:data:`INPUT_CHANNELS` names) in task order: the order of the rows read.
    physical : tuple of str
        Their NI-DAQmx physical channels, same order.
    derived : tuple of (str, str)
        ``(name, source)`` pairs computed in this task's stream before resampling.
    resample : tuple of int or None
        ``(up, down)`` from ``rate`` to the bench rate, ``None`` when ``rate`` is the bench rate.
    raw_block : int
        Samples per channel per read: one bench block.
    input_delay : float
        Largest module input delay of the task's channels [s] (NI 9234 filter).
    """

    name: str
    role: Literal["master", "slave"]
    rate: Fraction
    channels: tuple[str, ...]
    physical: tuple[str, ...]
    derived: tuple[tuple[str, str], ...]
    resample: tuple[int, int] | None
    raw_block: int
    input_delay: float

    @property
    def rows(self) -> tuple[str, ...]:
        """Channel names of the processed stream: physical channels, then derived ones."""
        return self.channels + tuple(name for name, _ in self.derived)


@dataclass(frozen=True)
class LabBench:
    """A checked bench file (see :func:`bench_from_mapping` and the module notes)."""

    source: str
    chassis_name: str
    chassis: ChassisType
    modules: tuple[Module, ...]
    rate_hz: float
    block_size: int
    mode: Literal["direct", "resample", "split"]
    acquire_rate_hz: float
    buffer_seconds: float
    read_timeout: float
    queue_blocks: int
    ao_lead_blocks: int
    inputs: Mapping[str, InputChannel]
    outputs: Mapping[str, OutputChannel]
    output: CommandOutput
    limits: ActuatorLimits
    ai_tasks: tuple[AiTask, ...]
    drive_bandwidth: float = DEFAULT_DRIVE_BANDWIDTH
    emulation: EmulationConfig | None = None
    load_limit: float | None = None
    """``limits.load``: the largest |actuator force| a run may have [N]; None: not watched."""

    @property
    def block_period(self) -> float:
        """Time per block [s]."""
        return self.block_size / self.rate_hz

    def module(self, slot: int) -> Module:
        """The module in ``slot``."""
        for m in self.modules:
            if m.slot == slot:
                return m
        raise ParameterError("slot", slot, "a slot with a module: " + ", ".join(str(m.slot) for m in self.modules))

    @property
    def tyre_load_reads(self) -> tuple[float, float]:
        """The lowest and highest ``tyre_load`` the channel can give [N]: its range less its offset."""
        ch = self.inputs["tyre_load"]
        return ch.min_value - ch.offset, ch.max_value - ch.offset

    def buffer_samples(self, rate: float) -> int:
        """DAQmx buffer per channel [samples] for a task at ``rate`` [Hz]."""
        return max(int(math.ceil(self.buffer_seconds * rate)), 1)


_TOP_REQUIRED = ("chassis", "rate_hz", "block_size", "acquisition", "modules", "inputs", "outputs", "limits")
_TOP_OPTIONAL = (
    "buffer_seconds",
    "read_timeout",
    "queue_blocks",
    "ao_lead_blocks",
    "description",
    "drive",
    "emulation",
)
_NO_START_TRIGGER = (
    "absent: every task starts on the master AI task's own start trigger, whose terminal NI-DAQmx names only "
    "once it has reserved that task and chosen its timing engine; a fixed terminal works only if NI-DAQmx "
    "happens to pick that engine, else the AO (or the split mode's second AI task) never starts. Delete the key"
)


def bench_from_mapping(data: object, *, source: str = "") -> LabBench:
    """Check a parsed bench file and build its :class:`LabBench`.

    Parameters
    ----------
    data : mapping
        The bench file as ``yaml.safe_load`` returns it (see ``config/bench_cdaq9188.yaml``).
    source : str
        File name for the messages.

    Raises
    ------
    UnknownKeyError
        For a key the bench file does not have (at any level), with the allowed keys.
    ParameterError
        For anything else: an unknown chassis or module, a slot out of range or used twice, a
        missing or duplicated channel, a channel on the wrong module or beyond its channel count,
        a scale with zero slope, a range beyond the module's volts, a rate a module cannot run
        (with the rates it can), an output scale under which the stroke limit needs more than
        ±10 V, bad limits, a ``start_trigger`` (no longer a setting; the message says why).
    """
    top = BenchReader(data, "", source)
    if top.has("start_trigger"):
        raise ParameterError(top.name("start_trigger"), top.raw("start_trigger"), _NO_START_TRIGGER)
    top.keys(_TOP_REQUIRED, _TOP_OPTIONAL)
    chassis_name, chassis = _chassis(top)
    timing = _timing(top)
    modules = _modules(top, chassis_name, chassis)
    by_slot = {m.slot: m for m in modules}
    limits = _limits(top)
    load_limit = _load_limit(top)
    inputs = _inputs(top, by_slot)
    outputs, output = _outputs(top, by_slot, limits, timing.rate_hz)
    _check_physical_unique(top, inputs, outputs)
    acq = top.sub("acquisition")
    acq.keys(("mode",), ("rate_hz",))
    mode = acq.text("mode", choices=ACQUISITION_MODES)
    tasks, acquire_rate = _plan_tasks(acq, mode, inputs, by_slot, timing.rate_hz, timing.block_size)
    drive_bandwidth = drive_from_reader(top)
    emulation = emulation_from_reader(top, (chassis_name, *(m.device for m in modules)))
    return LabBench(
        source=source,
        chassis_name=chassis_name,
        chassis=chassis,
        modules=modules,
        rate_hz=timing.rate_hz,
        block_size=timing.block_size,
        mode=mode,  # type: ignore[arg-type]
        acquire_rate_hz=acquire_rate,
        buffer_seconds=timing.buffer_seconds,
        read_timeout=timing.read_timeout,
        queue_blocks=timing.queue_blocks,
        ao_lead_blocks=timing.ao_lead_blocks,
        inputs=inputs,
        outputs=outputs,
        output=output,
        limits=limits,
        ai_tasks=tasks,
        drive_bandwidth=drive_bandwidth,
        emulation=emulation,
        load_limit=load_limit,
    )


@dataclass(frozen=True)
class _Timing:
    """The bench file's top-level rate, block and buffering settings, checked together."""

    rate_hz: float
    block_size: int
    buffer_seconds: float
    read_timeout: float
    queue_blocks: int
    ao_lead_blocks: int


def _chassis(top: BenchReader) -> tuple[str, ChassisType]:
    """The ``chassis`` section: its NI-DAQmx name and its known product type."""
    ch = top.sub("chassis")
    ch.keys(("name", "product"))
    chassis_name = ch.text("name")
    product = ch.text("product")
    if product not in CHASSIS:
        raise ParameterError(ch.name("product"), product, "a known chassis: " + ", ".join(sorted(CHASSIS)))
    return chassis_name, CHASSIS[product]


def _timing(top: BenchReader) -> _Timing:
    """The bench rate, block size and buffering, with the buffer and timeout checked against a block."""
    rate_hz = top.number("rate_hz", "Hz", lo=0.0)
    block_size = top.integer("block_size", lo=1, hi=100000)
    buffer_seconds = top.number("buffer_seconds", "s", default=4.0, lo=0.0)
    read_timeout = top.number("read_timeout", "s", default=1.0, lo=0.0)
    queue_blocks = top.integer("queue_blocks", default=8, lo=1, hi=10000)
    ao_lead_blocks = top.integer("ao_lead_blocks", default=3, lo=2, hi=1000)
    if buffer_seconds * rate_hz < (ao_lead_blocks + 2) * block_size:
        raise ParameterError(
            top.name("buffer_seconds"),
            buffer_seconds,
            f">= {(ao_lead_blocks + 2) * block_size / rate_hz:g} s: room for ao_lead_blocks + 2 blocks",
        )
    if read_timeout < 2 * block_size / rate_hz:
        raise ParameterError(top.name("read_timeout"), read_timeout, f">= {2 * block_size / rate_hz:g} s (two blocks)")
    return _Timing(rate_hz, block_size, buffer_seconds, read_timeout, queue_blocks, ao_lead_blocks)


def _limits(top: BenchReader) -> ActuatorLimits:
    """The ``limits`` section, with the limits' own refusals named by their bench-file key."""
    limits_r = top.sub("limits")
    limits_r.keys(("stroke", "velocity", "acceleration", "stop_time"), ("load",))
    stroke = limits_r.number("stroke", "m", lo=0.0)  # their refusals already name the file and key
    velocity = limits_r.number("velocity", "m/s", lo=0.0)
    acceleration = limits_r.number("acceleration", "m/s^2", lo=0.0)
    stop_time = limits_r.number("stop_time", "s", lo=0.0)
    try:
        return ActuatorLimits(stroke=stroke, velocity=velocity, acceleration=acceleration, stop_time=stop_time)
    except ParameterError as err:
        raise ParameterError(limits_r.name(err.name.removeprefix("actuator limit ")), err.value, err.allowed) from err


LOAD_LIMIT_MAX = 1e6
"""The largest load limit a bench file may give [N] (the simulated rig's ``load_limit`` has the same)."""


def _load_limit(top: BenchReader) -> float | None:
    """``limits.load`` [N], > 0 and <= :data:`LOAD_LIMIT_MAX`; None when the file gives none."""
    limits_r = top.sub("limits")
    if not limits_r.has("load"):
        return None
    return limits_r.number("load", "N", lo=0.0, hi=LOAD_LIMIT_MAX)


def _check_physical_unique(
    top: BenchReader, inputs: Mapping[str, InputChannel], outputs: Mapping[str, OutputChannel]
) -> None:
    """Refuse a physical channel that two inputs or outputs name (inputs checked before outputs)."""
    used: dict[str, str] = {}
    for group, physical in (
        ("inputs", [(n, c.physical) for n, c in inputs.items()]),
        ("outputs", [(n, c.physical) for n, c in outputs.items()]),
    ):
        for name, phys in physical:
            if not phys:  # derived channels use none
                continue
            if phys in used:
                raise ParameterError(
                    top.name(f"{group}.{name}"), phys, f"a physical channel no other channel uses ({used[phys]} has it)"
                )
            used[phys] = name


def _modules(top: BenchReader, chassis_name: str, chassis: ChassisType) -> tuple[Module, ...]:
    raw = top.raw("modules")
    if not isinstance(raw, list) or not raw:
        raise ParameterError(top.name("modules"), raw, "a non-empty list of {slot, product} mappings")
    modules: list[Module] = []
    for k, item in enumerate(raw):
        r = BenchReader(item, f"modules[{k}]", top.source)
        r.keys(("slot", "product"), ("device",))
        slot = r.integer("slot", lo=1, hi=chassis.slots)
        product = r.text("product")
        if product not in MODULES:
            raise ParameterError(
                r.name("product"), product, f"a known module ({', '.join(sorted(MODULES))}) in slot {slot}"
            )
        if any(m.slot == slot for m in modules):
            raise ParameterError(r.name("slot"), slot, "a slot no other module is in")
        device = r.text("device", default=f"{chassis_name}Mod{slot}")
        modules.append(Module(slot, product, device))
    return tuple(modules)


def _module_at(r: BenchReader, by_slot: Mapping[int, Module], direction: str) -> tuple[Module, int]:
    slot = r.integer("slot", lo=1)
    if slot not in by_slot:
        raise ParameterError(
            r.name("slot"), slot, "a slot listed under modules: " + ", ".join(map(str, sorted(by_slot)))
        )
    m = by_slot[slot]
    if m.type.direction != direction:
        kind = "an analogue input" if direction == "ai" else "an analogue output"
        raise ParameterError(
            r.name("slot"), slot, f"{kind} module ({m.product} in slot {slot} is {m.type.direction.upper()})"
        )
    index = r.integer("channel", lo=0, hi=m.type.channels - 1)
    return m, index


def _inputs(top: BenchReader, by_slot: Mapping[int, Module]) -> dict[str, InputChannel]:
    """The ``inputs`` section: every bench channel, then the port inputs given, in that order."""
    ins = top.sub("inputs")
    ins.keys(INPUT_CHANNELS, PORT_INPUTS)
    out: dict[str, InputChannel] = {}
    for name in INPUT_CHANNELS + tuple(p for p in PORT_INPUTS if ins.has(p)):
        out[name] = _input(ins.sub(name), name, by_slot)
    return out


def _input(r: BenchReader, name: str, by_slot: Mapping[int, Module]) -> InputChannel:
    """One input channel: derived, or acquired on an AI module; the range and offset are read here,
    what its kind adds by :func:`_accelerometer` or :func:`_voltage_scale`."""
    if r.has("derive"):
        return _derived_input(r, name)
    unit = INPUT_UNITS[name]
    kind = r.text("kind", choices=("voltage",) if name in PORT_INPUTS else ("accel", "voltage"))
    if kind == "accel":
        optional = ("excitation", "offset", "coupling", "highpass_hz")
        r.keys(("slot", "channel", "kind", "sensitivity", "min", "max"), optional)
    else:
        r.keys(("slot", "channel", "kind", "scale", "min", "max"), ("offset",))
    m, index = _module_at(r, by_slot, "ai")
    lo, hi = r.number("min", unit), r.number("max", unit)
    if not lo < hi:
        raise ParameterError(r.name("max"), hi, f"> min = {lo:g} {unit}")
    offset = r.number("offset", unit, default=0.0)
    physical = f"{m.device}/ai{index}"
    if kind == "accel":
        sens, exc = _accelerometer(r, m, lo, hi, unit)
        coupling, corner = _coupling(r, m, exc)
        return InputChannel(
            name, "accel", m.slot, index, physical, lo, hi, offset, sens, exc, coupling=coupling, highpass_hz=corner
        )
    scale = _voltage_scale(r, m, name, unit, lo, hi)
    return InputChannel(name, "voltage", m.slot, index, physical, lo, hi, offset, scale=scale)


def _derived_input(r: BenchReader, name: str) -> InputChannel:
    """A channel computed from another: only relative_velocity, the backward difference of working_space."""
    r.keys(("derive",))
    src = r.text("derive")
    if (name, src) != ("relative_velocity", "working_space"):
        raise ParameterError(r.name("derive"), src, "working_space (only relative_velocity is derived)")
    return InputChannel(name, "derived", derive_from=src)


def _accelerometer(r: BenchReader, m: Module, lo: float, hi: float, unit: str) -> tuple[float, float]:
    """An IEPE accelerometer's sensitivity [mV/g] and excitation [A], checked against the module:
    it has IEPE, the excitation is one it supplies, and the range ``lo``..``hi`` fits its volts."""
    mt = m.type
    if not mt.iepe_excitation:
        raise ParameterError(
            r.name("kind"), "accel", f"voltage: the {m.product} in slot {m.slot} has no IEPE excitation"
        )
    sens = r.number("sensitivity", "mV/g", lo=0.0)
    exc = r.number("excitation", "A", default=max(mt.iepe_excitation), lo=0.0, strict_lo=False)
    if not any(abs(exc - e) < 1e-12 for e in mt.iepe_excitation):
        allowed = " or ".join(f"{e:g}" for e in mt.iepe_excitation)
        raise ParameterError(r.name("excitation"), exc, f"{allowed} A (the {m.product}'s IEPE currents)")
    volts = max(abs(lo), abs(hi)) / G0 * sens / 1000.0
    if volts > mt.range_v:
        most = mt.range_v * 1000.0 / sens * G0
        raise ParameterError(
            r.name("max"),
            max(abs(lo), abs(hi)),
            f"within ±{most:.6g} {unit}: at {sens:g} mV/g it needs {volts:.4g} V, "
            f"beyond the {m.product}'s ±{mt.range_v:g} V",
        )
    return sens, exc


def _voltage_scale(r: BenchReader, m: Module, name: str, unit: str, lo: float, hi: float) -> LinearScale:
    """A voltage channel's ``scale`` section, checked so that the range ``lo``..``hi`` needs no
    more than the module's volts; a refusal names the end that needs the most."""
    mt = m.type
    s = r.sub("scale")
    s.keys(("slope",), ("intercept",))
    slope = s.number("slope", f"{unit}/V", nonzero=True)
    intercept = s.number("intercept", unit, default=0.0)
    scale = LinearScale(f"fosusp_{name}", slope, intercept, unit)
    volts = max(abs(scale.volts(lo)), abs(scale.volts(hi)))
    if volts > mt.range_v:
        raise ParameterError(
            r.name("max" if abs(scale.volts(hi)) >= abs(scale.volts(lo)) else "min"),
            hi if abs(scale.volts(hi)) >= abs(scale.volts(lo)) else lo,
            f"a value the {m.product} (±{mt.range_v:g} V) can read through slope {slope:g} {unit}/V "
            f"and intercept {intercept:g} {unit}: it needs {volts:.4g} V",
        )
    return scale


def _coupling(r: BenchReader, m: Module, excitation: float) -> tuple[Literal["AC", "DC"], float]:
    """An accelerometer's coupling (default AC with IEPE, else DC) and its high-pass corner [Hz]."""
    coupling = r.text("coupling", default="AC" if excitation > 0 else "DC", choices=("AC", "DC"))
    if coupling == "DC":
        if excitation > 0:
            why = f"AC with IEPE excitation ({excitation:g} A): NI-DAQmx refuses IEPE with DC coupling (error -201172)"
            raise ParameterError(r.name("coupling"), coupling, why)
        if r.has("highpass_hz"):
            raise ParameterError(r.name("highpass_hz"), r.raw("highpass_hz"), "absent with DC coupling (no high-pass)")
        return "DC", 0.0
    if m.type.ac_cutoff_hz <= 0:
        raise ParameterError(r.name("coupling"), coupling, f"DC: the {m.product} in slot {m.slot} has no AC coupling")
    return "AC", r.number("highpass_hz", "Hz", default=m.type.ac_cutoff_hz, lo=0.0)


def _outputs(
    top: BenchReader, by_slot: Mapping[int, Module], limits: ActuatorLimits, rate_hz: float
) -> tuple[dict[str, OutputChannel], CommandOutput]:
    outs = top.sub("outputs")
    outs.keys(("displacement",), ("current",))
    channels: dict[str, OutputChannel] = {}
    d = outs.sub("displacement")
    d.keys(("slot", "channel", "scale"), ("offset",))
    m, index = _module_at(d, by_slot, "ao")
    m.type.check_rate(rate_hz, top.name("rate_hz") + f" (AO, {m.product} in slot {m.slot})")
    channels["displacement"] = OutputChannel("displacement", m.slot, index, f"{m.device}/ao{index}")
    disp = DisplacementScale(d.number("scale", "V/m", nonzero=True), d.number("offset", "V", default=0.0))
    cur: CurrentScale | None = None
    limit = 1.0
    range_v = m.type.range_v
    if outs.has("current"):
        c = outs.sub("current")
        c.keys(("slot", "channel", "scale", "limit"), ("offset",))
        mc, ic = _module_at(c, by_slot, "ao")
        if mc.slot != m.slot:
            raise ParameterError(c.name("slot"), mc.slot, f"{m.slot}: both outputs on one AO module (one AO task)")
        channels["current"] = OutputChannel("current", mc.slot, ic, f"{mc.device}/ao{ic}")
        cur = CurrentScale(c.number("scale", "A/V", nonzero=True), c.number("offset", "V", default=0.0))
        limit = c.number("limit", "A", lo=0.0)
    try:
        output = CommandOutput(disp, limits, cur, limit, range_v)
    except ParameterError as err:
        raise ParameterError(top.name(err.name), err.value, err.allowed) from err
    return channels, output


def _plan_tasks(
    acq: BenchReader,
    mode: str,
    inputs: Mapping[str, InputChannel],
    by_slot: Mapping[int, Module],
    rate_hz: float,
    block_size: int,
) -> tuple[tuple[AiTask, ...], float]:
    physical = [c for c in inputs.values() if c.kind != "derived"]
    derived = tuple((c.name, c.derive_from) for c in inputs.values() if c.kind == "derived")
    if mode == "direct":
        if acq.has("rate_hz") and acq.number("rate_hz", "Hz") != rate_hz:
            raise ParameterError(
                acq.name("rate_hz"), acq.raw("rate_hz"), f"absent or the bench rate {rate_hz:g} Hz in direct mode"
            )
        return (_task(acq, "fosusp_ai", "master", physical, derived, by_slot, rate_hz, rate_hz, block_size),), rate_hz
    acquire = acq.number("rate_hz", "Hz", lo=0.0)
    if mode == "resample":
        return (_task(acq, "fosusp_ai", "master", physical, derived, by_slot, acquire, rate_hz, block_size),), acquire
    dsa = [c for c in physical if by_slot[c.slot].type.is_dsa]
    sar = [c for c in physical if not by_slot[c.slot].type.is_dsa]
    if not dsa or not sar:
        have = "no delta-sigma" if not dsa else "no SAR"
        raise ParameterError(
            acq.name("mode"), mode, f"direct or resample: the inputs use {have} modules, split needs both"
        )
    names_sar = {c.name for c in sar}
    d_sar = tuple(p for p in derived if p[1] in names_sar)
    d_dsa = tuple(p for p in derived if p[1] not in names_sar)
    master = _task(acq, "fosusp_ai", "master", sar, d_sar, by_slot, rate_hz, rate_hz, block_size)
    slave = _task(acq, "fosusp_ai_dsa", "slave", dsa, d_dsa, by_slot, acquire, rate_hz, block_size)
    return (master, slave), acquire


def _task(
    acq: BenchReader,
    name: str,
    role: Literal["master", "slave"],
    channels: list[InputChannel],
    derived: tuple[tuple[str, str], ...],
    by_slot: Mapping[int, Module],
    rate: float,
    bench_rate: float,
    block_size: int,
) -> AiTask:
    if not channels:
        raise ParameterError(acq.name("mode"), name, "a task with at least one physical input channel")
    exact = Fraction(rate)
    delay = 0.0
    for c in channels:
        m = by_slot[c.slot]
        where = acq.name("rate_hz") if acq.has("rate_hz") else acq.name("mode") + " (AI at the bench rate_hz)"
        r = m.type.check_rate(rate, f"{where} for {c.name} ({m.product} in slot {m.slot})")
        exact = r if m.type.is_dsa else exact
        delay = max(delay, m.type.input_delay(rate))
    resample: tuple[int, int] | None = None
    raw_block = block_size
    if abs(float(exact) - bench_rate) > 1e-9 * bench_rate:
        ratio = rational_ratio(exact, Fraction(bench_rate))
        resample = (ratio.numerator, ratio.denominator)
        raw = Fraction(block_size) / ratio
        if raw.denominator != 1:
            raise ParameterError(
                acq.name("rate_hz"),
                float(exact),
                f"a rate at which one block of {block_size} samples at {bench_rate:g} Hz is a whole number of samples "
                f"(here {float(raw):.6g}); change block_size to a multiple of {ratio.numerator}",
            )
        raw_block = int(raw)
    names = tuple(c.name for c in channels)
    return AiTask(name, role, exact, names, tuple(c.physical for c in channels), derived, resample, raw_block, delay)
