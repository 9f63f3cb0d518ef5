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

The bench file's ``drive:`` and ``emulation:`` sections are read by :mod:`fosusp_core.emulation_config`.

The loop's decisions are one pure streaming element, :func:`loop_step` (``state, input ->
output, state`` as in :mod:`fosusp_core.hil`): late-sample counting and the fault after
``late_limit`` consecutive late ones, the current limit, a non-finite current, and the volts to
write (0 A once faulted). The NI-DAQmx side only does the I/O
(``bench_nodes.backends.nidaqmx_emulation``). Pure: no rclpy, no NI-DAQmx.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

from fosusp_core.drive_limit import CurrentLimit, LimitState, limit_step
from fosusp_core.emulation_config import EmulationConfig
from fosusp_core.errors import ParameterError
from fosusp_core.lab_bench import LabBench
from fosusp_core.resample import design_resampler

__all__ = [
    "LOOP_PATHS",
    "LoopDelay",
    "declared_loop_delay",
    "LoopState",
    "LoopCommand",
    "loop_start",
    "loop_step",
]

LoopPath = Literal["cdaq-buffered", "hw-timed-single-point"]
LOOP_PATHS: tuple[LoopPath, ...] = ("cdaq-buffered", "hw-timed-single-point")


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
    limit : LimitState
        The current limit's state (:mod:`fosusp_core.drive_limit`): its clamps, the largest
        current asked [A].
    fault : {"", "late", "nonfinite"}
        Latched fault: after it every output is 0 A.
    reason : str
        The fault in one line.
    """

    samples: int = 0
    late: int = 0
    consecutive: int = 0
    longest: int = 0
    limit: LimitState = field(default_factory=LimitState)
    fault: Literal["", "late", "nonfinite"] = ""
    reason: str = ""

    @property
    def clamps(self) -> int:
        """Currents clamped to the limit [-]."""
        return self.limit.clamps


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
    i, limited = limit_step(CurrentLimit(limit=out.limit), s.limit, i)
    return LoopCommand(out.volts(i), i), replace(s, limit=limited)
