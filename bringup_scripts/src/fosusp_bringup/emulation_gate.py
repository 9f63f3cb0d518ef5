"""Whether the lab's graph may emulate the network: the bench's loop delay against the strut's margins.

The lab's default is the paper's set-up: the built network is on the motor and the circuit
model only predicts (monitor mode). Emulate mode makes the motor drive follow the model's
current, and that current is late by the bench's I/O path (:func:`fosusp_core.emulation_io.
declared_loop_delay`): on the cDAQ's buffered AO, 150 ms and more. An emulated network that late
is not passive and can pump energy into the strut through the servo-hydraulic rig
(:mod:`fosusp_core.passivity`). So emulate on the hardware is refused unless the declared delay
is within both margins of the suspension on the rig: the largest delay for which the strut
stays passive over the band, and the largest for which the sampled loop stays stable.

The simulated graph emulates through its simulated drive and is held to the same margins
(:mod:`fosusp_bringup.sim_emulation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from fosusp_bringup.graph_error import GraphError, GraphFailure

if TYPE_CHECKING:
    from fosusp_core.emulation_io import LoopDelay
    from fosusp_core.passivity import EmulationMargin
    from fosusp_core.quarter_car import QuarterCar

__all__ = ["EmulationRefused", "EmulationPlan", "plan_emulation"]


class EmulationRefused(GraphError):
    """Emulate mode cannot run on this bench for this strut; ``str()`` is one line with the numbers."""

    failure = GraphFailure.EMULATION_REFUSED


@dataclass(frozen=True)
class EmulationPlan:
    """An emulation the bench can close: its declared loop delay and the strut's margins.

    Attributes
    ----------
    delay : LoopDelay
        The bench file's declared loop delay.
    margin : EmulationMargin
        The strut's margins at that delay.
    guard_delay : float
        The delay the passivity guard pairs commands with, in whole samples [s].
    """

    delay: LoopDelay
    margin: EmulationMargin
    guard_delay: float

    @property
    def hw_timed(self) -> bool:
        """The loop runs on a hardware-timed single-point device (the bench file's ``emulation:``)."""
        return self.delay.path == "hw-timed-single-point"


def plan_emulation(car: QuarterCar, bench: Path, *, cells: int, band: tuple[float, float]) -> EmulationPlan:
    """Check that the bench can emulate ``car``'s network; the plan, or :class:`EmulationRefused`.

    Parameters
    ----------
    car : QuarterCar
        The suspension on the rig.
    bench : Path
        The lab bench file.
    cells, band : int, (float, float)
        The circuit model's Oustaloup cells and band [rad/s].

    Raises
    ------
    EmulationRefused
        One line: the declared delay and its parts, the margins and why it is refused.
    """
    from bench_nodes.backends.bench_file import load_bench
    from bench_nodes.backends.nidaqmx_errors import NidaqmxError
    from fosusp_core.emulation_io import declared_loop_delay
    from fosusp_core.passivity import emulation_margin

    try:
        bench_file = load_bench(bench)
    except NidaqmxError as err:
        raise EmulationRefused(str(err)) from err
    delay = declared_loop_delay(bench_file)
    rate = bench_file.rate_hz
    samples = math.ceil(delay.total * rate - 1e-9)
    margin = emulation_margin(
        car, delay=delay.total, fs=rate, drive_bandwidth=delay.drive_bandwidth, cells=cells, oustaloup_band=band
    )
    if not margin.safe:
        why = (
            "buffered AO over Ethernet cannot close a per-sample loop (a cDAQ chassis has no hardware-timed "
            "single point); run monitor mode (the default) or add an X Series device under emulation: in the bench file"
            if delay.path == "cdaq-buffered"
            else "the loop is too slow for this strut"
        )
        refused = f"emulate refused for {car.name} on {bench}: {delay.describe()}; {margin.describe()}; {why}"
        raise EmulationRefused(refused)
    return EmulationPlan(delay, margin, samples / rate)
