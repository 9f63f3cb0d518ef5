"""The emulation I/O path of a bench file: its declared loop delay and the per-sample loop logic.

An emulated network is the circuit model's current command driving the motor drive. How late
that current is decides whether the emulated port is passive (issue 14), so every bench file
declares its loop delay (:func:`declared_loop_delay`), as parts the margin check takes as
parameters (:class:`LoopDelay`):

- ``cdaq-buffered`` (no ``emulation:`` section): the NI 9263 current leaves the AO
  ``ao_lead_blocks`` blocks after the samples it was computed from (150 ms with
  ``config/bench_cdaq9188.yaml``), and the relative velocity it was computed from is itself
  late by its acquisition: the resampling filter of its AI task (10 ms at 3200 -> 1000 Hz) and
  half a sample of the backward difference when it is derived from ``working_space``;
- ``hw-timed-single-point`` (an ``emulation:`` section): a device with hardware-timed
  single-point sampling (an NI X Series board) reads the velocity at a sample clock and writes
  the current at the next one: one sample of transport delay.

Both beyond the zero-order hold of the drive's current over one sample, which the sampled loop
has in any case. The drive's own current loop is a first-order lag of bandwidth
``drive.bandwidth`` [Hz], given apart.

The bench file sections parsed here (called from :func:`fosusp_core.lab_bench.bench_from_mapping`,
same checks and messages as the rest of the file)::

    drive:
      bandwidth: 2000.0        # current-loop -3 dB bandwidth of the motor drive [Hz]
    emulation:                 # optional: the loop that can close
      device: Dev1             # NI-DAQmx device name
      product: PCIe-6343       # a device with hardware-timed single-point sampling
      rate_hz: 1000.0          # loop rate [Hz]
      late_limit: 3            # consecutive late samples before a fault [-]
      velocity: {channel: 0, terminal: diff, scale: {slope: 0.1, intercept: 0.0}, min: -1.0, max: 1.0}
      current: {channel: 0, scale: 2.0, offset: 0.0, limit: 10.0}

The loop's decisions are one pure streaming element, :func:`loop_step` (``state, input ->
output, state`` as in :mod:`fosusp_core.hil`): late-sample counting and the fault after
``late_limit`` consecutive late ones, the current limit, a non-finite current, and the volts to
write (0 A once faulted). The NI-DAQmx side only does the I/O
(``bench_nodes.backends.nidaqmx_emulation``). Pure: no rclpy, no NI-DAQmx.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Literal

from fosusp_core.command_output import CurrentScale
from fosusp_core.errors import ParameterError
from fosusp_core.resample import design_resampler

if TYPE_CHECKING:
    from fosusp_core.lab_bench import LabBench, LinearScale, Module, _Reader

__all__ = [
    "LOOP_PATHS",
    "DEFAULT_DRIVE_BANDWIDTH",
    "TERMINALS",
    "HwtspDevice",
    "HWTSP_DEVICES",
    "EmulationInput",
    "EmulationOutput",
    "EmulationConfig",
    "LoopDelay",
    "declared_loop_delay",
    "LoopState",
    "LoopCommand",
    "loop_start",
    "loop_step",
    "drive_from_reader",
    "emulation_from_reader",
]

LoopPath = Literal["cdaq-buffered", "hw-timed-single-point"]
LOOP_PATHS: tuple[LoopPath, ...] = ("cdaq-buffered", "hw-timed-single-point")
DEFAULT_DRIVE_BANDWIDTH = 2000.0
"""Current-loop bandwidth of the motor drive when the bench file has no ``drive:`` section [Hz]."""
TERMINALS = ("default", "diff", "rse", "nrse")
"""AI terminal configurations of ``emulation.velocity.terminal`` (NI-DAQmx ``TerminalConfiguration``)."""
_LATE_LIMIT_MAX = 100


@dataclass(frozen=True)
class HwtspDevice:
    """A device type with hardware-timed single-point sampling (datasheet values).

    Parameters
    ----------
    product : str
        NI product type as NI-DAQmx reports it (``Device.product_type``).
    ai_channels, ao_channels : int
        Analogue input (single-ended) and output channels.
    ai_range_v, ao_range_v : float
        Largest AI and AO range [±V].
    max_rate_hz : float
        Largest single-channel AI sample rate [Hz].
    """

    product: str
    ai_channels: int
    ao_channels: int
    ai_range_v: float
    ao_range_v: float
    max_rate_hz: float


HWTSP_DEVICES: Mapping[str, HwtspDevice] = {
    d.product: d
    for d in (
        HwtspDevice("PCIe-6321", 16, 2, 10.0, 10.0, 250e3),
        HwtspDevice("PCIe-6323", 32, 4, 10.0, 10.0, 250e3),
        HwtspDevice("PCIe-6343", 32, 4, 10.0, 10.0, 500e3),
        HwtspDevice("PCIe-6363", 32, 4, 10.0, 10.0, 2e6),
        HwtspDevice("PXIe-6363", 32, 4, 10.0, 10.0, 2e6),
    )
}
"""The devices ``emulation.product`` may name: NI X Series boards (PCIe/PXIe, DMA and interrupts
on the PC's bus), which run hardware-timed single-point AI and AO."""


@dataclass(frozen=True)
class EmulationInput:
    """The relative velocity input of the emulation loop.

    Attributes
    ----------
    physical : str
        NI-DAQmx physical channel, e.g. ``Dev1/ai0``.
    terminal : {"default", "diff", "rse", "nrse"}
        Terminal configuration.
    scale : LinearScale
        Custom scale: velocity [m/s] = slope [m/s per V] x V + intercept [m/s].
    min_value, max_value : float
        Expected range [m/s]; sets the device's gain.
    offset : float
        Calibration offset subtracted from every sample [m/s].
    """

    physical: str
    terminal: str
    scale: LinearScale
    min_value: float
    max_value: float
    offset: float = 0.0


@dataclass(frozen=True)
class EmulationOutput:
    """The drive current output of the emulation loop.

    Attributes
    ----------
    physical : str
        NI-DAQmx physical channel, e.g. ``Dev1/ao0``.
    scale : CurrentScale
        Drive scale [A/V] and volts at 0 A [V].
    limit : float
        Largest |current| commanded [A]; larger ones are clamped and counted.
    range_v : float
        AO range [±V] (the AO channel's min and max).
    """

    physical: str
    scale: CurrentScale
    limit: float
    range_v: float

    def volts(self, current: float) -> float:
        """Volts [V] for a current [A] (not clamped: see :func:`loop_step`)."""
        return float(self.scale.volts(current))

    @property
    def rest_volts(self) -> float:
        """Volts for 0 A [V]."""
        return self.volts(0.0)


@dataclass(frozen=True)
class EmulationConfig:
    """A checked ``emulation:`` section: a hardware-timed single-point loop on one device.

    Attributes
    ----------
    device : str
        NI-DAQmx device name (``Dev1``).
    product : str
        Its product type, a key of :data:`HWTSP_DEVICES`.
    rate_hz : float
        Loop rate [Hz]: one velocity read and one current write per sample clock.
    late_limit : int
        Consecutive late samples after which the loop faults and sets the current to 0 A [-].
    velocity : EmulationInput
        Relative velocity input.
    current : EmulationOutput
        Drive current output.
    """

    device: str
    product: str
    rate_hz: float
    late_limit: int
    velocity: EmulationInput
    current: EmulationOutput

    @property
    def sample_period(self) -> float:
        """Time between sample clocks [s]."""
        return 1.0 / self.rate_hz


# ---------------------------------------------------------------------------- declared loop delay
@dataclass(frozen=True, kw_only=True)
class LoopDelay:
    """The loop delay of an emulation I/O path, in parts.

    Parameters
    ----------
    path : {"cdaq-buffered", "hw-timed-single-point"}
        The I/O path.
    sample_period : float
        Loop sample period [s]: the drive holds each current over one sample (zero-order hold).
    ao_lead : float
        Time from the sample a current is computed from to the sample clock it leaves the AO
        at, beyond the hold [s]: ``ao_lead_blocks x block_size / rate_hz`` on the cDAQ, one
        sample with hardware-timed single point.
    drive_bandwidth : float
        -3 dB bandwidth of the drive's current loop [Hz] (a first-order lag, apart from ``total``).
    input_delay : float
        Lag of the velocity samples behind the physical velocity [s]: resampling filter and
        half a sample of a backward difference (0 for a velocity read at the sample clock).
    detail : str
        How ``ao_lead`` and ``input_delay`` arise, for :meth:`describe`.
    """

    path: LoopPath
    sample_period: float
    ao_lead: float
    drive_bandwidth: float
    input_delay: float = 0.0
    detail: str = ""

    def __post_init__(self) -> None:
        if self.path not in LOOP_PATHS:
            raise ParameterError("loop delay path", self.path, "one of " + ", ".join(LOOP_PATHS))
        for name, value, strict in (
            ("sample_period", self.sample_period, True),
            ("ao_lead", self.ao_lead, False),
            ("input_delay", self.input_delay, False),
        ):
            if not (math.isfinite(value) and (value > 0 if strict else value >= 0)):
                raise ParameterError(f"loop delay {name}", value, f"a finite number {'>' if strict else '>='} 0 s")
        if not (math.isfinite(self.drive_bandwidth) and self.drive_bandwidth > 0):
            raise ParameterError("loop delay drive_bandwidth", self.drive_bandwidth, "a finite number > 0 Hz")

    @property
    def total(self) -> float:
        """Pure transport delay the loop adds beyond the one-sample zero-order hold [s]."""
        return self.ao_lead + self.input_delay

    def describe(self) -> str:
        """One line with units, e.g. ``cDAQ buffered AO: 160.2 ms transport (...), drive current loop 2000 Hz``."""
        name = "cDAQ buffered AO" if self.path == "cdaq-buffered" else "HW-timed single point"
        detail = f" ({self.detail})" if self.detail else ""
        return f"{name}: {self.total * 1e3:.1f} ms transport{detail}, drive current loop {self.drive_bandwidth:g} Hz"


def declared_loop_delay(bench: LabBench) -> LoopDelay:
    """The loop delay a bench file declares for emulate mode (see the module notes).

    Parameters
    ----------
    bench : LabBench
        A checked bench file.

    Returns
    -------
    LoopDelay
        From the ``emulation:`` section when there is one (hardware-timed single point), else
        the cDAQ's buffered AO with the velocity's acquisition delay.
    """
    em = bench.emulation
    if em is not None:
        return LoopDelay(
            path="hw-timed-single-point",
            sample_period=em.sample_period,
            ao_lead=em.sample_period,
            drive_bandwidth=bench.drive_bandwidth,
            detail=f"one sample at {em.rate_hz:g} Hz on {em.device}, {em.product}",
        )
    period = 1.0 / bench.rate_hz
    lead = bench.ao_lead_blocks * bench.block_size / bench.rate_hz
    input_delay, how = _velocity_delay(bench)
    blocks = f"{bench.ao_lead_blocks} blocks x {bench.block_size} samples at {bench.rate_hz:g} Hz"
    detail = f"AO lead {lead * 1e3:.1f} ms = {blocks}"
    if input_delay > 0:
        detail += f"; velocity acquisition {input_delay * 1e3:.1f} ms: {how}"
    return LoopDelay(
        path="cdaq-buffered",
        sample_period=period,
        ao_lead=lead,
        drive_bandwidth=bench.drive_bandwidth,
        input_delay=input_delay,
        detail=detail,
    )


def _velocity_delay(bench: LabBench) -> tuple[float, str]:
    """Lag of ``relative_velocity`` behind the physical velocity [s], and how it arises."""
    name = "relative_velocity"
    task = next((t for t in bench.ai_tasks if name in t.rows), None)
    if task is None:
        return 0.0, ""
    ch = bench.inputs[name]
    source = bench.inputs[ch.derive_from] if ch.kind == "derived" else ch
    rate = float(task.rate)
    parts: list[str] = []
    delay = bench.module(source.slot).type.input_delay(rate)
    if delay > 0:
        parts.append(f"{bench.module(source.slot).product} filter {delay * 1e3:.2f} ms")
    if task.resample is not None:
        filt = design_resampler(task.rate, bench.rate_hz).delay / bench.rate_hz
        delay += filt
        parts.append(f"resampling {rate:g} -> {bench.rate_hz:g} Hz {filt * 1e3:.2f} ms")
    if ch.kind == "derived":
        delay += 0.5 / rate
        parts.append(f"backward difference of {ch.derive_from} {0.5e3 / rate:.2f} ms")
    return delay, ", ".join(parts)


# ---------------------------------------------------------------------------- the loop's logic
@dataclass(frozen=True)
class LoopState:
    """State of :func:`loop_step`.

    Attributes
    ----------
    samples : int
        Samples stepped [-].
    late : int
        Late samples in all [-].
    consecutive : int
        Late samples in a row up to now [-].
    longest : int
        Longest run of late samples [-].
    clamps : int
        Currents clamped to the limit [-].
    fault : {"", "late", "nonfinite"}
        Latched fault: after it every output is 0 A.
    reason : str
        The fault in one line.
    """

    samples: int = 0
    late: int = 0
    consecutive: int = 0
    longest: int = 0
    clamps: int = 0
    fault: Literal["", "late", "nonfinite"] = ""
    reason: str = ""


@dataclass(frozen=True)
class LoopCommand:
    """What to write for one sample: ``volts`` [V] on the AO, the ``current`` [A] they command.

    ``fault`` is the latched fault's reason (empty while the loop runs); once it is set the
    loop must stop, after writing these volts (0 A).
    """

    volts: float
    current: float
    fault: str = ""


def loop_start() -> LoopState:
    """The state before the first sample."""
    return LoopState()


def loop_step(
    config: EmulationConfig, state: LoopState, *, late: bool, current: float
) -> tuple[LoopCommand, LoopState]:
    """One sample of the emulation loop: count a late sample, limit the current, the volts to write.

    Parameters
    ----------
    config : EmulationConfig
        The loop (rate, ``late_limit``, current scale and limit).
    state : LoopState
        From :func:`loop_start` or the previous call (not modified).
    late : bool
        This sample clock was missed (the wait for it returned late).
    current : float
        The circuit model's current for this sample [A].

    Returns
    -------
    command : LoopCommand
        Volts [V] and current [A] to write; 0 A with the reason once a fault is latched:
        ``late_limit`` late samples in a row, or a non-finite current.
    state : LoopState
        The next state.
    """
    out = config.current
    s = replace(state, samples=state.samples + 1)
    if s.fault:
        return LoopCommand(out.rest_volts, 0.0, s.reason), s
    if late:
        run = s.consecutive + 1
        s = replace(s, late=s.late + 1, consecutive=run, longest=max(s.longest, run))
        if run >= config.late_limit:
            reason = (
                f"{run} late samples in a row at {config.rate_hz:g} Hz (late_limit = {config.late_limit}): "
                f"the loop did not keep up with the sample clock; drive current set to 0 A"
            )
            s = replace(s, fault="late", reason=reason)
            return LoopCommand(out.rest_volts, 0.0, reason), s
    else:
        s = replace(s, consecutive=0)
    i = float(current)
    if not math.isfinite(i):
        reason = f"the circuit model gave a non-finite current ({i!r} A); drive current set to 0 A"
        s = replace(s, fault="nonfinite", reason=reason)
        return LoopCommand(out.rest_volts, 0.0, reason), s
    if abs(i) > out.limit:
        i = math.copysign(out.limit, i)
        s = replace(s, clamps=s.clamps + 1)
    return LoopCommand(out.volts(i), i), s


# ---------------------------------------------------------------------------- the bench file sections
def drive_from_reader(top: _Reader) -> float:
    """The ``drive:`` section of a bench file: the drive's current-loop bandwidth [Hz]."""
    if not top.has("drive"):
        return DEFAULT_DRIVE_BANDWIDTH
    dr = top.sub("drive")
    dr.keys((), ("bandwidth",))
    return dr.number("bandwidth", "Hz", default=DEFAULT_DRIVE_BANDWIDTH, lo=0.0, hi=1e6)


def emulation_from_reader(top: _Reader, modules: tuple[Module, ...], chassis_name: str) -> EmulationConfig | None:
    """The ``emulation:`` section of a bench file, checked; ``None`` when there is none.

    Raises
    ------
    UnknownKeyError
        For a key the section does not have.
    ParameterError
        For a product without hardware-timed single-point sampling (a C Series module, a cDAQ
        chassis, a USB device: with the reason), a device name the cDAQ uses, a rate, channel,
        scale, range or limit out of range.
    """
    from fosusp_core.lab_bench import CHASSIS, MODULES, LinearScale  # here: lab_bench imports this module

    if not top.has("emulation"):
        return None
    em = top.sub("emulation")
    em.keys(("device", "product", "rate_hz", "late_limit", "velocity", "current"))
    product = em.text("product")
    if product not in HWTSP_DEVICES:
        known = ", ".join(sorted(HWTSP_DEVICES))
        if product in MODULES or product in CHASSIS or product.lower().startswith("cdaq"):
            why = "C Series modules on a cDAQ-9188 (Ethernet) chassis have no hardware-timed single-point mode"
        elif product.upper().startswith("USB"):
            why = "USB devices have no hardware-timed single-point mode"
        else:
            why = "not a known device with hardware-timed single-point sampling"
        raise ParameterError(em.name("product"), product, f"one of {known} ({product}: {why})")
    dev = HWTSP_DEVICES[product]
    device = em.text("device")
    taken = {chassis_name, *(m.device for m in modules)}
    if device in taken:
        raise ParameterError(
            em.name("device"), device, f"the name of the {product}, not one the cDAQ uses ({', '.join(sorted(taken))})"
        )
    rate = em.number("rate_hz", "Hz", lo=0.0, hi=dev.max_rate_hz)
    late_limit = em.integer("late_limit", lo=1, hi=_LATE_LIMIT_MAX)

    v = em.sub("velocity")
    v.keys(("channel", "scale", "min", "max"), ("terminal", "offset"))
    index = v.integer("channel", lo=0, hi=dev.ai_channels - 1)
    terminal = v.text("terminal", default="default", choices=TERMINALS)
    lo, hi = v.number("min", "m/s"), v.number("max", "m/s")
    if not lo < hi:
        raise ParameterError(v.name("max"), hi, f"> min = {lo:g} m/s")
    s = v.sub("scale")
    s.keys(("slope",), ("intercept",))
    scale = LinearScale(
        "fosusp_emulation_velocity",
        s.number("slope", "m/s per V", nonzero=True),
        s.number("intercept", "m/s", default=0.0),
        "m/s",
    )
    volts = max(abs(scale.volts(lo)), abs(scale.volts(hi)))
    if volts > dev.ai_range_v:
        worst = "max" if abs(scale.volts(hi)) >= abs(scale.volts(lo)) else "min"
        raise ParameterError(
            v.name(worst),
            hi if worst == "max" else lo,
            f"a velocity the {product} (±{dev.ai_range_v:g} V) can read through slope {scale.slope:g} m/s per V "
            f"and intercept {scale.intercept:g} m/s: it needs {volts:.4g} V",
        )
    velocity = EmulationInput(f"{device}/ai{index}", terminal, scale, lo, hi, v.number("offset", "m/s", default=0.0))

    c = em.sub("current")
    c.keys(("channel", "scale", "limit"), ("offset",))
    ao = c.integer("channel", lo=0, hi=dev.ao_channels - 1)
    amps_per_volt = c.number("scale", "A/V", nonzero=True)
    offset = c.number("offset", "V", default=0.0)
    limit = c.number("limit", "A", lo=0.0)
    need = limit / abs(amps_per_volt) + abs(offset)
    if need > dev.ao_range_v:
        raise ParameterError(
            c.name("limit"),
            limit,
            f"<= {(dev.ao_range_v - abs(offset)) * abs(amps_per_volt):.6g} A: at {amps_per_volt:g} A/V and offset "
            f"{offset:g} V it needs {need:.4g} V, beyond the {product}'s ±{dev.ao_range_v:g} V",
        )
    current = EmulationOutput(f"{device}/ao{ao}", CurrentScale(amps_per_volt, offset), limit, dev.ao_range_v)
    return EmulationConfig(device, product, rate, late_limit, velocity, current)
