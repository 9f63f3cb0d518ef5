"""The emulate-mode sections of a bench file: ``drive:`` and ``emulation:``, checked.

``drive.bandwidth`` is the motor drive's current-loop bandwidth [Hz] (:data:`DEFAULT_DRIVE_BANDWIDTH`
without the section). An ``emulation:`` section declares the loop that can close: a device with
hardware-timed single-point sampling (:data:`HWTSP_DEVICES`, NI X Series boards) that reads the
relative velocity at a sample clock and writes the drive current at the next one. What the
sections mean for the loop (its declared delay, the per-sample logic) is
:mod:`fosusp_core.emulation_io`.

Parsed by :func:`fosusp_core.lab_bench.bench_from_mapping` (same checks and messages as the rest
of the file)::

    drive:
      bandwidth: 2000.0        # current-loop -3 dB bandwidth of the motor drive [Hz]
    emulation:                 # optional: the loop that can close
      device: Dev1             # NI-DAQmx device name
      product: PCIe-6343       # a device with hardware-timed single-point sampling
      rate_hz: 1000.0          # loop rate [Hz]
      late_limit: 3            # consecutive late samples before a fault [-]
      velocity: {channel: 0, terminal: diff, scale: {slope: 0.1, intercept: 0.0}, min: -1.0, max: 1.0}
      current: {channel: 0, scale: 2.0, offset: 0.0, limit: 10.0}

Pure: no rclpy, no NI-DAQmx.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass

from fosusp_core.bench_reader import BenchReader
from fosusp_core.command_output import CurrentScale
from fosusp_core.daq_hardware import CHASSIS, MODULES, LinearScale
from fosusp_core.errors import ParameterError

__all__ = [
    "DEFAULT_DRIVE_BANDWIDTH",
    "TERMINALS",
    "HwtspDevice",
    "HWTSP_DEVICES",
    "EmulationInput",
    "EmulationOutput",
    "EmulationConfig",
    "drive_from_reader",
    "emulation_from_reader",
]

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


# ---------------------------------------------------------------------------- the bench file sections
def drive_from_reader(top: BenchReader) -> float:
    """The ``drive:`` section of a bench file: the drive's current-loop bandwidth [Hz]."""
    if not top.has("drive"):
        return DEFAULT_DRIVE_BANDWIDTH
    dr = top.sub("drive")
    dr.keys((), ("bandwidth",))
    return dr.number("bandwidth", "Hz", default=DEFAULT_DRIVE_BANDWIDTH, lo=0.0, hi=1e6)


def emulation_from_reader(top: BenchReader, cdaq_devices: Collection[str]) -> EmulationConfig | None:
    """The ``emulation:`` section of a bench file, checked; ``None`` when there is none.

    Parameters
    ----------
    top : BenchReader
        The bench file's top-level mapping.
    cdaq_devices : collection of str
        The NI-DAQmx names the cDAQ uses (chassis and modules): the device must have another.

    Returns
    -------
    EmulationConfig or None
        The loop's device, rate, late limit, velocity input and current output.

    Raises
    ------
    UnknownKeyError
        For a key the section does not have.
    ParameterError
        For a product without hardware-timed single-point sampling (a C Series module, a cDAQ
        chassis, a USB device: with the reason), a device name the cDAQ uses, a rate, channel,
        scale, range or limit out of range.
    """
    if not top.has("emulation"):
        return None
    em = top.sub("emulation")
    em.keys(("device", "product", "rate_hz", "late_limit", "velocity", "current"))
    product = em.text("product")
    dev = _hwtsp_device(em, product)
    device = em.text("device")
    taken = set(cdaq_devices)
    if device in taken:
        raise ParameterError(
            em.name("device"), device, f"the name of the {product}, not one the cDAQ uses ({', '.join(sorted(taken))})"
        )
    rate = em.number("rate_hz", "Hz", lo=0.0, hi=dev.max_rate_hz)
    late_limit = em.integer("late_limit", lo=1, hi=_LATE_LIMIT_MAX)
    velocity = _velocity_input(em.sub("velocity"), dev, device, product)
    current = _current_output(em.sub("current"), dev, device, product)
    return EmulationConfig(device, product, rate, late_limit, velocity, current)


def _hwtsp_device(em: BenchReader, product: str) -> HwtspDevice:
    """The device ``product`` names, if it has hardware-timed single point; else why not."""
    if product in HWTSP_DEVICES:
        return HWTSP_DEVICES[product]
    known = ", ".join(sorted(HWTSP_DEVICES))
    if product in MODULES or product in CHASSIS or product.lower().startswith("cdaq"):
        why = "a cDAQ-9188 (Ethernet) chassis times its output only buffered: no hardware-timed single point"
    elif product.upper().startswith("USB"):
        why = "USB devices have no hardware-timed single-point mode"
    else:
        why = "not a known device with hardware-timed single-point sampling"
    raise ParameterError(em.name("product"), product, f"one of {known} ({product}: {why})")


def _velocity_input(v: BenchReader, dev: HwtspDevice, device: str, product: str) -> EmulationInput:
    """The ``emulation.velocity`` section: the AI channel, its scale, and a range the device can read."""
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
    return EmulationInput(f"{device}/ai{index}", terminal, scale, lo, hi, v.number("offset", "m/s", default=0.0))


def _current_output(c: BenchReader, dev: HwtspDevice, device: str, product: str) -> EmulationOutput:
    """The ``emulation.current`` section: the AO channel, its scale, and a limit the device can put out."""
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
    return EmulationOutput(f"{device}/ao{ao}", CurrentScale(amps_per_volt, offset), limit, dev.ao_range_v)
