"""The AO task of the NI-DAQmx backend: made from the bench file, fed ahead of the AI at run time.

- :func:`create_ao_task` makes the NI 9263 task: the bench file's channels at the bench rate,
  regeneration off, its buffer size set and read back, armed on the master AI task's start
  trigger.
- :func:`read_actuator_position` reads where the actuator is (its LVDT, the bench file's
  ``actuator_disp`` channel, on demand) before any task runs: what the AO holds is taken from it
  when the backend has not written it itself.
- :class:`AoFeeder` is the AO while the tasks run. The producer thread calls
  :meth:`AoFeeder.service` after every AI block: it writes the queued commands through the
  :mod:`~bench_nodes.backends.ao_stream` guard (so the command never jumps: it starts from the
  value the AO holds and a stream that starts elsewhere is ramped to within the limits), holds
  the last command at rest, plays a smooth stop when commands stop arriving while the actuator
  moves (:class:`~bench_nodes.backends.nidaqmx_errors.CommandUnderrun`) or when one cannot be
  reached (:class:`~bench_nodes.backends.nidaqmx_errors.CommandJump`), and keeps the AO
  ``ao_lead_blocks`` blocks ahead of the AI on the AO's own clock: the lead is what is written
  but not yet generated, and the commands are resampled onto the AO clock by the drift measured
  between the two counts (:class:`~bench_nodes.backends.ao_stream.Clocks`).
  :meth:`AoFeeder.held_after` says what the AO holds once stopped.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from bench_nodes.backends import ao_stream
from bench_nodes.backends.nidaqmx_ai import read_back_buffer
from bench_nodes.backends.nidaqmx_errors import BenchFileError, CommandJump, CommandUnderrun, NidaqmxError
from bench_nodes.backends.protocol import OutputSample
from fosusp_core import actuation
from fosusp_core import command_output as co
from fosusp_core import lab_bench as bc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "PROBE_SAMPLES",
    "Counters",
    "AoTask",
    "ramp_room",
    "create_ao_task",
    "read_actuator_position",
    "AoFeeder",
]

PROBE_SAMPLES = 20
"""Samples averaged when the actuator position is read on demand [-]."""
DRIFT_SPAN_S = 20.0
"""Time the two clocks are followed before their drift is trusted and corrected for [s]."""


@dataclass
class Counters:
    """What the producer thread counts, for the diagnostics (``NidaqmxBackend.stats``)."""

    blocks: int = 0
    dropped_blocks: int = 0
    commands: int = 0
    command_gaps: int = 0
    discarded_commands: int = 0
    ao_samples: int = 0
    ao_held: int = 0
    ao_stop_samples: int = 0
    ao_ramp_samples: int = 0


@dataclass(frozen=True)
class AoTask:
    """The AO task, its writer, its number of channels and the buffer NI-DAQmx reads back [samples]."""

    task: Any
    writer: Any
    rows: int
    buffer: int


def ramp_room(bench: bc.LabBench) -> int:
    """AO samples kept free for a lead-in ramp across the whole stroke, so one never overfills the buffer."""
    lim = bench.limits
    return int(ao_stream.move_samples(-lim.stroke, lim.stroke, bench.rate_hz, lim).size)


def create_ao_task(api: Any, bench: bc.LabBench, trigger: str) -> AoTask:
    """The bench file's AO task, armed on ``trigger`` (``api`` is a ``NidaqmxApi``)."""
    c = api.constants
    ao = bench.outputs
    task = api.task("fosusp_ao")
    for name in bc.OUTPUT_CHANNELS:
        if name in ao:
            task.ao_channels.add_ao_voltage_chan(
                ao[name].physical,
                name_to_assign_to_channel=name,
                min_val=-bench.output.range_v,
                max_val=bench.output.range_v,
                units=c.VoltageUnits.VOLTS,
            )
    task.timing.cfg_samp_clk_timing(
        bench.rate_hz, sample_mode=c.AcquisitionType.CONTINUOUS, samps_per_chan=bench.buffer_samples(bench.rate_hz)
    )
    task.out_stream.regen_mode = c.RegenerationMode.DONT_ALLOW_REGENERATION
    # Unset, NI-DAQmx sizes the AO buffer by what is written before the start (the prefill).
    task.out_stream.output_buf_size = bench.buffer_samples(bench.rate_hz)
    try:
        # The lead, two blocks of commands and a lead-in ramp across the whole stroke.
        need = (bench.ao_lead_blocks + 2) * bench.block_size + ramp_room(bench)
        buffer = read_back_buffer(task.out_stream.output_buf_size, need, "the AO task")
        task.triggers.start_trigger.cfg_dig_edge_start_trig(trigger, trigger_edge=c.Edge.RISING)
        writer = api.writer(task.out_stream, auto_start=False)
    except BaseException:
        task.close()
        raise
    return AoTask(task, writer, len([n for n in bc.OUTPUT_CHANNELS if n in ao]), buffer)


def read_actuator_position(api: Any, bench: bc.LabBench) -> float:
    """Where the actuator is [m]: the ``actuator_disp`` channel read on demand, offset subtracted.

    A task of its own, closed again at once, so it runs before the bench's tasks reserve the
    module.
    """
    c = api.constants
    ch = bench.inputs["actuator_disp"]
    if ch.scale is None:
        raise BenchFileError("inputs.actuator_disp: the actuator position needs a voltage channel with a scale")
    rng = bench.module(ch.slot).type.range_v
    task = api.task("fosusp_ai_probe")
    try:
        task.ai_channels.add_ai_voltage_chan(
            ch.physical,
            name_to_assign_to_channel="actuator_position",
            terminal_config=c.TerminalConfiguration.DEFAULT,
            min_val=-rng,
            max_val=rng,
            units=c.VoltageUnits.VOLTS,
        )
        volts = task.read(number_of_samples_per_channel=PROBE_SAMPLES, timeout=bench.read_timeout)
    finally:
        task.close()
    v = float(np.mean(np.asarray(volts, dtype=float)))
    return ch.scale.slope * v + ch.scale.intercept - ch.offset


class AoFeeder:
    """The AO while the tasks run (see the module notes); one per start.

    Parameters
    ----------
    bench : LabBench
        The bench file.
    ao : AoTask
        The AO task.
    held : float
        What the AO holds when the task starts [m].
    counters : Counters
        Where the AO's counts go.
    """

    def __init__(self, bench: bc.LabBench, ao: AoTask, held: float, counters: Counters) -> None:
        self.bench = bench
        self.ao = ao
        self.counters = counters
        self.guard = ao_stream.guard_start(held)
        self.warp = ao_stream.warp_start(held)
        self.clocks = ao_stream.clocks_start(DRIFT_SPAN_S * bench.rate_hz)
        self.out_state = co.output_start(bench.output)
        self.written = 0  # samples written since the start
        self.generated = 0  # samples the AO had generated at the last reading
        self.closed = False  # no more commands are written (stop, or a failure)
        self.drain_until: int | None = None  # what matters is played once the AO has generated this many
        self._held0 = float(held)
        self._ring = np.full(ao.buffer + 1, float(held))  # the last samples written [m]
        self._ramp_room = ramp_room(bench)

    # ------------------------------------------------------------------ run time
    def prefill(self) -> None:
        """Before the start: ``ao_lead_blocks`` blocks holding the value the AO holds, at 0 A."""
        self._hold(self.bench.ao_lead_blocks * self.bench.block_size, counted=False)

    def moving(self) -> bool:
        """Whether the last samples written move."""
        return ao_stream.is_moving(self.guard, self.bench.rate_hz, self.bench.limits)

    @property
    def lead(self) -> int:
        """Samples written but not generated at the last reading: how far the AO is ahead."""
        return self.written - self.generated

    def service(
        self, commands: collections.deque[OutputSample], acquired: float, generated: int, stopping: bool
    ) -> NidaqmxError | None:
        """After an AI block: write, hold, or stop; returns an error to latch.

        Parameters
        ----------
        commands : deque of OutputSample
            The queued commands; those written are taken off.
        acquired : float
            What the master AI task had acquired at this reading [bench samples].
        generated : int
            What the AO had generated at the same reading [samples].
        stopping : bool
            :meth:`NidaqmxBackend.stop` asked for the end.
        """
        b = self.bench
        block = b.block_size
        self.clocks = ao_stream.clocks_observe(self.clocks, acquired, generated)
        self.generated = int(generated)
        room = self.ao.buffer - self.lead - self._ramp_room
        # Only the caller takes commands off (writers append), so the ones counted now are there.
        take = [commands.popleft() for _ in range(max(0, min(room, len(commands))))]
        error: NidaqmxError | None = None
        if take and self.closed:
            self.counters.discarded_commands += len(take)
        elif take:
            error = self._commands(take)
        if stopping and self.drain_until is None:
            # stop(): no more commands; a moving command is brought to rest, then played out.
            self.closed = True
            if self.moving():
                self._stop()
            self.drain_until = self.written
        if error is None and not self.closed and self.moving() and self.lead < block:
            short = block - self.lead
            self._stop()
            self.drain_until = self.written
            error = CommandUnderrun(
                f"actuator commands stopped arriving while it moved (the AO was {short} samples short of "
                f"the next block): the backend stopped the actuator smoothly; raise ao_lead_blocks "
                f"(now {b.ao_lead_blocks}) or find what delays the commands"
            )
        lead = b.ao_lead_blocks * block
        if not self.moving() and self.lead < lead:
            self._hold(lead - self.lead)  # on the AO's clock: this is where a drift is made up at rest
        return error

    def emergency_stop(self) -> None:
        """After a failure: if the command moves, write a smooth stop (best effort; may raise)."""
        if self.moving():
            self._stop()

    def drained(self) -> bool:
        """Whether the AO has generated the last sample that had to be played (a stop's end)."""
        return self.drain_until is not None and self.generated >= self.drain_until

    def held_after(self, generated: int) -> float:
        """What the AO holds once stopped after generating ``generated`` samples [m]."""
        if generated <= 0:
            return self._held0
        if self.written - generated >= self._ring.size:
            return self.guard.z_last  # cannot happen: the buffer holds less than the ring
        return float(self._ring[(generated - 1) % self._ring.size])

    # ------------------------------------------------------------------ writing
    def _commands(self, take: list[OutputSample]) -> NidaqmxError | None:
        b = self.bench
        z = np.array([s.displacement for s in take])
        current = np.array([s.current for s in take])
        out, source, self.guard, refused = ao_stream.guard_step(self.guard, z, b.rate_hz, b.limits)
        if out.size:
            self._emit(out, current[source])
        played = int(np.count_nonzero(np.diff(source))) + 1 if source.size else 0  # source is nondecreasing
        self.counters.ao_ramp_samples += int(out.size) - played
        if not refused:
            return None
        self.counters.discarded_commands += len(take) - played
        self.closed = True
        if self.moving():
            self._stop()
        self.drain_until = self.written
        return CommandJump(f"{refused}: the backend stopped the actuator smoothly and plays no later command")

    def _hold(self, n: int, *, counted: bool = True) -> None:
        z = np.full(n, self.guard.z_last)
        self._emit(z, np.zeros(n))
        self.guard = ao_stream.guard_extend(self.guard, z)
        if counted:
            self.counters.ao_held += n

    def _stop(self) -> None:
        b = self.bench
        g = self.guard
        samples = actuation.stop_samples(g.z_last, (g.z_last - g.z_prev) * b.rate_hz, b.rate_hz, b.limits)
        self._emit(samples, np.zeros(samples.size))
        self.guard = ao_stream.guard_extend(g, samples)
        self.counters.ao_stop_samples += samples.size

    def _emit(self, z: NDArray[np.float64], current: NDArray[np.float64]) -> None:
        """Commands [m, A] onto the AO's clock, then written."""
        out, self.warp = ao_stream.warp_step(self.warp, np.vstack((z, current)), self.clocks.step)
        if out.shape[1]:
            self._write(out[0], out[1])

    def _write(self, z: NDArray[np.float64], current: NDArray[np.float64]) -> None:
        b = self.bench
        volts, self.out_state = co.output_step(b.output, self.out_state, z, current)
        self.ao.writer.write_many_sample(np.ascontiguousarray(volts[: self.ao.rows]), timeout=b.read_timeout)
        index = (self.written + np.arange(z.size)) % self._ring.size
        self._ring[index] = b.output.displacement.metres(volts[0])
        self.written += z.size
        self.counters.ao_samples += z.size
