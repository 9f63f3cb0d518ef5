"""The AI tasks of the NI-DAQmx backend: made from the bench file, read block by block.

:func:`create_ai_task` makes one task of the bench file's plan (:class:`fosusp_core.lab_bench.AiTask`):
IEPE accelerometers (``add_ai_accel_chan``, the coupling set as the bench file says and read
back) and voltages through custom linear scales (``add_ai_voltage_chan``), continuous sample
clock timing, the delta-sigma channels' filter delays read back from NI-DAQmx, the input buffer
size set and read back, a reader, a preallocated buffer and the stream states. :func:`acquire`
reads one bench block from it: calibration offsets subtracted, derived channels computed,
resampled to the bench rate (:mod:`fosusp_core.resample`), seamlessly across blocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from bench_nodes.backends.nidaqmx_errors import BenchFileError, NidaqmxError, ReadTimeout
from fosusp_core import lab_bench as bc
from fosusp_core import resample as rs

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["AiStream", "create_ai_task", "acquire", "read_back_buffer", "task_rate"]


@dataclass
class AiStream:
    """One AI task at run time: its plan, task, reader, preallocated buffer and stream states.

    ``buffer`` is the input buffer NI-DAQmx reads back [samples per channel]; ``filter_delays``
    the delta-sigma channels' filter delays it reads back [s], by channel name.
    """

    plan: bc.AiTask
    task: Any
    reader: Any = None
    buf: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    offsets: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 1)))
    sources: tuple[int, ...] = ()
    buffer: int = 0
    filter_delays: dict[str, float] = field(default_factory=dict)
    design: rs.Resampler | None = None
    resampler: rs.ResampleState | None = None
    difference: rs.DifferenceState | None = None

    def reset(self) -> None:
        """A new run: the resampler and the difference start afresh."""
        self.resampler = None
        self.difference = rs.difference_start(float(self.plan.rate)) if self.sources else None


def create_ai_task(api: Any, bench: bc.LabBench, plan: bc.AiTask, scales: list[Any]) -> AiStream:
    """The task of ``plan`` (``api`` is a ``NidaqmxApi``); the custom scales it makes go to ``scales``.

    A failure closes the task before it is raised.
    """
    task = api.task(plan.name)
    try:
        return _configure(api, bench, plan, scales, task)
    except BaseException:
        task.close()
        raise


def _configure(api: Any, bench: bc.LabBench, plan: bc.AiTask, scales: list[Any], task: Any) -> AiStream:
    c = api.constants
    stream = AiStream(plan, task)
    dsa = {name: chan for name in plan.channels if (chan := _add_channel(api, bench, task, name, scales)) is not None}
    rate = float(plan.rate)
    task.timing.cfg_samp_clk_timing(
        rate, sample_mode=c.AcquisitionType.CONTINUOUS, samps_per_chan=bench.buffer_samples(rate)
    )
    for name, chan in dsa.items():
        stream.filter_delays[name] = _read_filter_delay(name, chan, rate, c)
    # NI-DAQmx sizes a continuous AI's buffer as the larger of samps_per_chan and its own default
    # for the rate (10 kS per channel from 101 S/s to 10 kS/s, the bench's rates): set it outright.
    task.in_stream.input_buf_size = bench.buffer_samples(rate)
    stream.buffer = read_back_buffer(
        task.in_stream.input_buf_size, bench.read_timeout * rate + 2 * plan.raw_block, f"AI task {plan.name}"
    )
    stream.reader = api.reader(task.in_stream)
    stream.buf = np.zeros((len(plan.channels), plan.raw_block))
    stream.offsets = np.array([[bench.inputs[n].offset] for n in plan.channels], dtype=float)
    stream.sources = tuple(plan.channels.index(src) for _, src in plan.derived)
    if plan.resample is not None:
        stream.design = rs.design_resampler(plan.rate, bench.rate_hz)
    if len(plan.rows) != len(plan.channels) + len(plan.derived):
        raise BenchFileError(f"task {plan.name}: rows {plan.rows} do not match its channels")
    return stream


def _add_channel(api: Any, bench: bc.LabBench, task: Any, name: str, scales: list[Any]) -> Any:
    """Add input ``name`` to ``task``; returns the channel if its module is delta-sigma, else None."""
    c = api.constants
    ch = bench.inputs[name]
    if ch.kind == "accel":
        chan = task.ai_channels.add_ai_accel_chan(
            ch.physical,
            name_to_assign_to_channel=name,
            terminal_config=c.TerminalConfiguration.DEFAULT,
            min_val=ch.min_value,
            max_val=ch.max_value,
            units=c.AccelUnits.METERS_PER_SECOND_SQUARED,
            sensitivity=ch.sensitivity,
            sensitivity_units=c.AccelSensitivityUnits.MILLIVOLTS_PER_G,
            current_excit_source=c.ExcitationSource.INTERNAL if ch.excitation > 0 else c.ExcitationSource.NONE,
            current_excit_val=ch.excitation,
        )
        _set_coupling(name, chan, ch, c)
    else:
        scale = ch.scale
        if scale is None:
            raise BenchFileError(f"inputs.{name}: a voltage channel without a scale")
        scales.append(
            api.scale.create_lin_scale(
                scale.name,
                scale.slope,
                y_intercept=scale.intercept,
                pre_scaled_units=c.UnitsPreScaled.VOLTS,
                scaled_units=scale.units,
            )
        )
        chan = task.ai_channels.add_ai_voltage_chan(
            ch.physical,
            name_to_assign_to_channel=name,
            terminal_config=c.TerminalConfiguration.DEFAULT,
            min_val=ch.min_value,
            max_val=ch.max_value,
            units=c.VoltageUnits.FROM_CUSTOM_SCALE,
            custom_scale_name=scale.name,
        )
    return chan if bench.module(ch.slot).type.is_dsa else None


def acquire(stream: AiStream, bench: bc.LabBench) -> dict[str, NDArray[np.float64]]:
    """Read one bench block from ``stream``'s task: its rows by channel name, in SI units, at the bench rate."""
    data: dict[str, NDArray[np.float64]] = {}
    n = stream.reader.read_many_sample(
        stream.buf, number_of_samples_per_channel=stream.plan.raw_block, timeout=bench.read_timeout
    )
    if int(n) != stream.plan.raw_block:
        raise ReadTimeout(f"task {stream.plan.name} read {n} of {stream.plan.raw_block} samples per channel")
    x = stream.buf - stream.offsets
    if stream.sources:
        if stream.difference is None:
            stream.difference = rs.difference_start(float(stream.plan.rate))
        d, stream.difference = rs.difference_step(stream.difference, x[list(stream.sources)])
        x = np.vstack((x, d))
    if stream.design is not None:
        if stream.resampler is None:
            stream.resampler = rs.resample_start(stream.design, x.shape[0], initial=x[:, 0])
        x, stream.resampler = rs.resample_step(stream.resampler, x)
    if x.shape[1] != bench.block_size:
        raise NidaqmxError(f"task {stream.plan.name} gave {x.shape[1]} samples, expected {bench.block_size}")
    for k, name in enumerate(stream.plan.rows):
        data[name] = x[k]
    return data


def read_back_buffer(value: Any, need: float, task: str) -> int:
    """A buffer size NI-DAQmx reads back [samples per channel], refused if it cannot hold ``need``."""
    size = int(value)
    if size < need:
        raise BenchFileError(
            f"{task}: NI-DAQmx gives a buffer of {size} samples per channel, fewer than the {math.ceil(need)} "
            f"it needs: raise buffer_seconds"
        )
    return size


def _read_filter_delay(name: str, chan: Any, rate: float, c: Any) -> float:
    """A delta-sigma channel's filter delay at ``rate`` [Hz], as NI-DAQmx reads it back [s]."""
    chan.ai_filter_delay_units = c.DigitalWidthUnits.SECONDS
    delay = float(chan.ai_filter_delay)
    if not (math.isfinite(delay) and 0.0 <= delay < 1.0):
        raise NidaqmxError(f"inputs.{name}: NI-DAQmx reads a filter delay of {delay!r} s at {rate:g} Hz")
    return delay


def _set_coupling(name: str, chan: Any, ch: bc.InputChannel, c: Any) -> None:
    """Set an accelerometer channel's coupling as the bench file says, and check NI-DAQmx kept it.

    NI-DAQmx defaults an acceleration channel to AC, but the bench file, the run record and the
    preflight state the coupling, so it is set, never assumed.
    """
    want = c.Coupling.AC if ch.coupling == "AC" else c.Coupling.DC
    chan.ai_coupling = want
    got = chan.ai_coupling
    if got != want:
        raise NidaqmxError(
            f"inputs.{name} ({ch.physical}): NI-DAQmx reads the coupling back as {got}, not the {ch.coupling} "
            f"the bench file sets"
        )


def task_rate(bench: bc.LabBench, channel: str) -> float:
    """The rate of the AI task that acquires ``channel`` [Hz]."""
    return next(float(t.rate) for t in bench.ai_tasks if channel in t.channels)
