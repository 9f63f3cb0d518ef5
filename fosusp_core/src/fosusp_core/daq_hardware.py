"""The NI hardware a bench file may name: C Series module types, CompactDAQ chassis, linear scales.

What each can do, as NI documents it: channels, ranges, the sample rates a delta-sigma module
can run (51.2 kS/s / n), its input delay and AC-coupling corner, the chassis' slots and timing
engines; and the NI-DAQmx custom linear scale a voltage input is read through.
:mod:`fosusp_core.lab_bench` checks a bench file against these.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

from fosusp_core.errors import ParameterError

__all__ = ["ModuleType", "ChassisType", "MODULES", "CHASSIS", "LinearScale"]


@dataclass(frozen=True)
class ModuleType:
    """A C Series module type.

    Parameters
    ----------
    product : str
        NI product type as NI-DAQmx reports it (``Device.product_type``), e.g. ``"NI 9234"``.
    direction : {"ai", "ao"}
        Analogue input or output.
    channels : int
        Channels per module.
    range_v : float
        Input or output range [±V].
    max_rate_hz : float
        Largest sample rate per channel [Hz].
    converter : str
        Converter type, for messages and reports.
    dsa_base_hz : float
        Delta-sigma modules only: rates are ``dsa_base_hz / n`` [Hz]; 0 for others.
    dsa_divisors : int
        Delta-sigma modules only: ``n = 1 .. dsa_divisors``.
    iepe_excitation : tuple of float
        IEPE excitation currents the module can source [A] (empty: no IEPE).
    delay_samples, delay_seconds : float
        Delta-sigma input delay ``delay_samples / fs + delay_seconds`` [samples, s].
    ac_cutoff_hz : float
        The -3 dB corner of the module's AC coupling, a first-order high-pass [Hz] (datasheet,
        typical); 0 for a module without AC coupling.
    """

    product: str
    direction: Literal["ai", "ao"]
    channels: int
    range_v: float
    max_rate_hz: float
    converter: str
    dsa_base_hz: float = 0.0
    dsa_divisors: int = 0
    iepe_excitation: tuple[float, ...] = ()
    delay_samples: float = 0.0
    delay_seconds: float = 0.0
    ac_cutoff_hz: float = 0.0

    @property
    def is_dsa(self) -> bool:
        """True for delta-sigma modules (discrete rates only)."""
        return self.dsa_divisors > 0

    def rates(self) -> tuple[Fraction, ...]:
        """Every rate a delta-sigma module can run [Hz], fastest first; empty for others."""
        base = Fraction(self.dsa_base_hz)
        return tuple(base / n for n in range(1, self.dsa_divisors + 1))

    def allowed_rates(self) -> str:
        """The allowed rates in words, for messages."""
        if self.is_dsa:
            listed = ", ".join(f"{float(r):.6g}" for r in self.rates())
            return f"{self.dsa_base_hz:g}/n Hz for n = 1..{self.dsa_divisors}: {listed} Hz"
        return f"> 0 and <= {self.max_rate_hz:g} Hz"

    def check_rate(self, rate_hz: float, where: str) -> Fraction:
        """The exact rate [Hz] this module runs ``rate_hz`` at, or a refusal.

        Raises
        ------
        ParameterError
            For a rate the module cannot run; the message lists the allowed rates and, for
            delta-sigma modules, the nearest legal one.
        """
        if self.is_dsa:
            for r in self.rates():
                if abs(float(r) - rate_hz) <= 1e-9 * float(r):
                    return r
            nearest = min(range(1, self.dsa_divisors + 1), key=lambda n: abs(self.dsa_base_hz / n - rate_hz))
            raise ParameterError(
                where,
                rate_hz,
                f"one of the {self.product} rates {self.allowed_rates()} "
                f"(nearest: {self.dsa_base_hz / nearest:.6g} Hz, n = {nearest})",
            )
        if not (0 < rate_hz <= self.max_rate_hz):
            raise ParameterError(where, rate_hz, f"a {self.product} rate {self.allowed_rates()}")
        return Fraction(rate_hz)

    def input_delay(self, rate_hz: float) -> float:
        """The module's own input delay at ``rate_hz`` [s] (0 for SAR modules)."""
        return self.delay_samples / rate_hz + self.delay_seconds if self.is_dsa else 0.0


@dataclass(frozen=True)
class ChassisType:
    """A CompactDAQ chassis type: slots and timing engines."""

    product: str
    slots: int
    ai_timing_engines: int
    ao_timing_engines: int


MODULES: Mapping[str, ModuleType] = {
    "NI 9234": ModuleType(
        "NI 9234",
        "ai",
        4,
        5.0,
        51200.0,
        "24-bit delta-sigma, IEPE",
        dsa_base_hz=51200.0,
        dsa_divisors=31,
        iepe_excitation=(0.0, 0.002),
        delay_samples=38.4,
        delay_seconds=3.2e-6,
        ac_cutoff_hz=0.5,
    ),
    "NI 9215": ModuleType("NI 9215", "ai", 4, 10.0, 100000.0, "16-bit SAR, simultaneous"),
    "NI 9263": ModuleType("NI 9263", "ao", 4, 10.0, 100000.0, "16-bit DAC"),
}
"""The module types a bench file may use, by product type."""

CHASSIS: Mapping[str, ChassisType] = {"cDAQ-9188": ChassisType("cDAQ-9188", 8, 3, 1)}
"""The chassis types a bench file may use."""


@dataclass(frozen=True)
class LinearScale:
    """A DAQmx custom linear scale: ``value = slope V + intercept`` [unit]."""

    name: str
    slope: float
    intercept: float
    units: str

    def volts(self, value: float) -> float:
        """Volts [V] at the module for a scaled ``value`` [unit]."""
        return (value - self.intercept) / self.slope
