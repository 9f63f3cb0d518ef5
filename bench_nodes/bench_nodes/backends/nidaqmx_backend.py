"""The lab hardware backend of daq_node: an NI cDAQ-9188 through nidaqmx-python.

Configured entirely by a bench file (``config/bench_cdaq9188.yaml``, checked by
:func:`fosusp_core.lab_bench.bench_from_mapping` against the real module types). What it
does with the chassis:

- AI: one hardware-timed continuous task per rate (``acquisition.mode``: ``direct``,
  ``resample`` or ``split``; see :mod:`fosusp_core.lab_bench`): IEPE accelerometers on the
  NI 9234 (``add_ai_accel_chan``), voltages with custom linear scales on the NI 9215
  (``Scale.create_lin_scale`` + ``add_ai_voltage_chan``). A task at a module rate other than
  the bench rate is resampled polyphase (:mod:`fosusp_core.resample`), seamlessly across blocks.
- Channel delays: the channels of a block are **not aligned** in time. The NI 9234's own
  filter delay (``ai_filter_delay``, read back from NI-DAQmx at configure: about 12 ms at
  3.2 kS/s) makes body_acc lag the NI 9215 channels; the backend does not shift the other
  channels by as much (that would delay the loop's own signals) and reports every channel's
  lag behind the block stamps in :attr:`NidaqmxBackend.channel_delays` and the run record.
- AO: one hardware-timed continuous task at the bench rate on the NI 9263 (actuator controller
  external command, motor drive current command), regeneration off, started on the master AI
  task's start trigger: every other task is started (armed) first, the master last.
- A producer thread reads every AI task into preallocated arrays
  (``AnalogMultiChannelReader.read_many_sample``), subtracts the calibration offsets, derives
  the relative velocity when the bench file says so, resamples, and puts each
  :class:`~bench_nodes.backends.protocol.SampleBlock` in a bounded queue (full: the block is
  dropped and counted, the thread never blocks). The node takes blocks on its executor with
  :meth:`NidaqmxBackend.pump` (calls the ``on_block`` given to :meth:`start`; ``notify`` tells it
  when) or :meth:`NidaqmxBackend.read_block`; ``deliver="thread"`` calls ``on_block`` from the
  producer thread instead.
- The same thread keeps the AO fed (:class:`~bench_nodes.backends.nidaqmx_ao.AoFeeder`).
  :meth:`NidaqmxBackend.write` only queues an :class:`~bench_nodes.backends.protocol.OutputSample`;
  after each AI block the thread passes the queued commands through the
  :mod:`~bench_nodes.backends.ao_stream` guard, converts them to volts
  (:func:`fosusp_core.command_output.output_step`) and writes them
  (``AnalogMultiChannelWriter.write_many_sample``), keeping the AO ``ao_lead_blocks`` blocks ahead
  of the AI on the AO's own clock: the AI and AO clocks may differ (the NI 9234's timebase and the
  chassis'), so their drift is measured from the tasks' sample counts (``ao_drift_ppm``) and the
  commands are resampled onto the AO clock. At rest it holds the last command when none is
  queued; if commands stop arriving while the actuator moves, it plays a smooth stop
  (:func:`fosusp_core.actuation.stop_samples` with the bench file's limits) and fails with
  :class:`CommandUnderrun`. :meth:`stop` also
  brings a moving command to rest and lets the AO play it out before stopping the tasks.
- The AO never jumps. A stopped NI 9263 holds its last value and a new task starts from it, so
  every start prefills the value the AO holds: the last sample it generated, or, for a backend
  that has not written it, where the actuator is (its LVDT read back at configure; beyond the
  stroke limit: :class:`UnsafeStart`). A run that starts elsewhere (plans start at 0 m, a stop
  ends at ``z0 + v0 T / 2``) is led in by a ramp within half of each limit; a command that cannot
  be reached otherwise stops the actuator smoothly (:class:`CommandJump`).

Latency: a command written after block ``k`` leaves the AO about ``ao_lead_blocks`` block periods
later (150 ms with the sample bench file). For the displacement profile that only delays an
e-stop's start (the samples already queued are checked plan samples, so no limit is crossed);
the drive current of emulate mode is delayed as much: buffered AO on an Ethernet chassis does not
close a per-sample loop. A smaller ``block_size`` shortens both.

Errors (all :class:`~bench_nodes.backends.protocol.BackendError`, one line, with a stable
``kind`` the node can map to a lifecycle error transition; the NI-DAQmx codes behind each are in
:mod:`bench_nodes.backends.nidaqmx_errors`): :class:`DriverMissing`, :class:`DeviceNotFound`,
the network chassis' :class:`ChassisNotReserved`, :class:`ReservedByAnotherHost`,
:class:`ConnectionLost` and :class:`ResourceReserved`, :class:`BufferOverrun` and
:class:`IntermediateOverrun`, :class:`OutputUnderflow` and :class:`IntermediateUnderflow`,
:class:`WriteTimeout`, :class:`ReadTimeout`, :class:`CommandUnderrun`, :class:`BenchFileError`,
:class:`CommandJump`, :class:`UnsafeStart`, :class:`NidaqmxError` for the rest. At configure the
backend reserves the chassis for this host, as the preflight does. A failure in the producer
thread is latched once and the thread ends: it is raised by the next
:meth:`~NidaqmxBackend.pump`, :meth:`~NidaqmxBackend.read_block` or
:meth:`~NidaqmxBackend.write`, reported once through ``on_error``, and never logged in a loop.

nidaqmx is reached only through :class:`NidaqmxApi` (the classes it calls), so tests pass
``unittest.mock.create_autospec`` versions of them.
"""

from __future__ import annotations

import collections
import logging
import math
import queue
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from fosusp_core.drive_limit import CurrentLimit, LimitState
from fosusp_core.load_watch import BenchLoadLimit

from bench_nodes.backends import ao_stream
from bench_nodes.backends.bench_file import load_bench
from bench_nodes.backends.nidaqmx_ai import AiStream, acquire, create_ai_task, task_rate
from bench_nodes.backends.nidaqmx_ao import (
    DRIFT_SPAN_S,
    AoFeeder,
    AoTask,
    Counters,
    create_ao_task,
    read_actuator_position,
)
from bench_nodes.backends.nidaqmx_api import NidaqmxApi, driver_version, real_api
from bench_nodes.backends.nidaqmx_errors import (
    BenchFileError,
    DriverMissing,
    NidaqmxError,
    UnsafeStart,
    raise_translated,
    translate_error,
)
from bench_nodes.backends.nidaqmx_preflight import inventory, reserve_chassis
from bench_nodes.backends.protocol import CHANNELS, PORT_CHANNELS, BackendError, DaqConfig, OutputSample, SampleBlock
from fosusp_core import command_output as co
from fosusp_core import lab_bench as bc

_LOG = logging.getLogger(__name__)

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["NidaqmxBackend"]


def _drift_span(bench: bc.LabBench | None) -> float:
    """Bench samples two clocks are followed before their drift is trusted (:data:`DRIFT_SPAN_S`)."""
    return DRIFT_SPAN_S * (bench.rate_hz if bench is not None else 1000.0)


class NidaqmxBackend:
    """Acquisition and output on an NI cDAQ (see the module notes).

    Parameters
    ----------
    bench : path, mapping or LabBench, optional
        The bench file; if omitted, :meth:`configure` takes it from ``config.device["bench"]``.
    api : NidaqmxApi, optional
        The nidaqmx classes (default: :func:`real_api`, imported at :meth:`open`).
    deliver : {"executor", "thread"}
        Where ``on_block`` runs: from :meth:`pump` on the node's executor (default) or from the
        producer thread as soon as a block is complete.
    notify : callable, optional
        Called from the producer thread after a block is queued (e.g. an rclpy guard
        condition's ``trigger``, whose callback calls :meth:`pump`).
    on_error : callable, optional
        Called once, from the producer thread, with the error that ended the acquisition.
    clock_ns : callable
        Wall clock [ns] for block stamps (``time.time_ns``).
    """

    name = "nidaqmx"
    publishes = True  # daq_node publishes these blocks on /rig/daq/samples (protocol.AcquisitionBackend)
    numbers_per_run = False  # the task's sample numbers run on from its start, across runs

    def __init__(
        self,
        bench: str | Path | Mapping[str, Any] | bc.LabBench | None = None,
        *,
        api: NidaqmxApi | None = None,
        deliver: Literal["executor", "thread"] = "executor",
        notify: Callable[[], None] | None = None,
        on_error: Callable[[NidaqmxError], None] | None = None,
        clock_ns: Callable[[], int] = time.time_ns,
    ) -> None:
        if deliver not in ("executor", "thread"):
            raise BackendError(f"deliver = {deliver!r} is not allowed: must be executor or thread")
        self._bench_arg = bench
        self._api = api
        self._deliver = deliver
        self._notify = notify
        self._on_error = on_error
        self._clock_ns = clock_ns
        self.bench: bc.LabBench | None = None
        self.driver_version = ""
        self._channels: tuple[str, ...] = CHANNELS
        self._ai: list[AiStream] = []
        self._ao: AoTask | None = None
        self._feeder: AoFeeder | None = None
        self._held: float | None = None  # what the AO holds while no task runs [m]; None: not known yet
        self._scales: list[Any] = []
        self._thread: threading.Thread | None = None
        self._halt = threading.Event()
        self._stop_requested = threading.Event()
        self._blocks: queue.Queue[SampleBlock | None] = queue.Queue()  # None: the acquisition ended
        self._commands: collections.deque[OutputSample] = collections.deque()
        self._on_block: Callable[[SampleBlock], None] | None = None
        self._error: NidaqmxError | None = None
        self._running = False
        self._last_seq: int | None = None
        self.start_trigger = ""
        self.reservation = ""
        self.counters = Counters()
        self._reset_stream_state()

    # ------------------------------------------------------------------ protocol
    def open(self) -> None:
        """Check that nidaqmx and the NI-DAQmx driver are there (reads the driver version)."""
        api = self._api if self._api is not None else real_api()
        self._api = api
        self.driver_version = driver_version(api.system)

    def configure(self, config: DaqConfig) -> None:
        """Load and check the bench file, check the hardware, and create every task (not started)."""
        if self._api is None:
            self.open()
        api = self._api
        if api is None:
            raise DriverMissing("nidaqmx is not available (open was not called)")
        if self._ai or self._ao is not None:
            self.close()
        source = self._bench_arg if self._bench_arg is not None else config.device.get("bench")
        if source is None or (isinstance(source, str) and not source.strip()):
            raise BenchFileError(
                "no bench file: give daq_node's bench parameter (e.g. config/bench_cdaq9188.yaml), "
                "or pass one to NidaqmxBackend or as DaqConfig.device['bench']"
            )
        bench = load_bench(source, rate_hz=config.rate_hz)
        unknown = [c for c in config.channels if c not in CHANNELS]
        if unknown:
            raise BenchFileError(f"channel {unknown[0]!r} is not a bench channel: allowed are {', '.join(CHANNELS)}")
        if tuple(bc.INPUT_CHANNELS) != tuple(CHANNELS):
            raise BenchFileError(f"bench channels {bc.INPUT_CHANNELS} differ from DaqSamples channels {CHANNELS}")
        try:
            system = api.system.local()
            inventory(bench, system, driver_version=self.driver_version)
            # A daq_node started without the preflight must not find the chassis unreserved.
            self.reservation = reserve_chassis(bench, system)
        except NidaqmxError:
            raise
        except Exception as err:
            raise_translated(err, "listing the NI-DAQmx devices")
        if bench.outputs and self._held is None:
            self._held = self._actuator_position(bench, api)
        self.bench = bench
        self._channels = tuple(config.channels) + tuple(p for p in PORT_CHANNELS if p in bench.inputs)
        try:
            self._build(bench, api)
        except Exception as err:
            self._close_tasks()
            self.bench = None
            raise_translated(err, "configuring the tasks")
        self._reset_stream_state()

    def start(self, on_block: Callable[[SampleBlock], None]) -> None:
        """Arm the AO and the slave AI tasks, start the master AI task, start the producer thread."""
        if self.bench is None or not self._ai:
            raise BackendError("start before configure")
        if self._running:
            raise BackendError("start while running: stop first")
        self._on_block = on_block
        self._error = None
        self._halt.clear()
        self._stop_requested.clear()
        self._blocks = queue.Queue(maxsize=self.bench.queue_blocks)
        self._commands.clear()
        self.counters = Counters()
        self._reset_stream_state()
        for s in self._ai:
            s.reset()
        try:
            if self._ao is not None:
                held = self._held if self._held is not None else 0.0
                self._feeder = AoFeeder(self.bench, self._ao, held, self.counters)
                self._feeder.prefill()  # the value the AO holds, so its start moves nothing
                self._ao.task.start()
            for s in self._ai:
                if s.plan.role == "slave":
                    s.task.start()
            self._master.task.start()
        except Exception as err:
            try:
                self._stop_tasks()
            except NidaqmxError:
                pass  # the start failure is the error to report
            raise_translated(err, "starting the tasks")
        self._t0_ns = self._clock_ns()
        self._running = True
        self._thread = threading.Thread(target=self._run, name="nidaqmx-producer", daemon=True)
        self._thread.start()

    def read_block(self, timeout: float) -> SampleBlock | None:
        """The oldest queued block, waiting up to ``timeout`` [s]; raises the error that ended the run."""
        try:
            block = self._blocks.get(timeout=timeout) if timeout > 0 else self._blocks.get_nowait()
        except queue.Empty:
            block = None
            if self._error is None:
                return None
        if block is None:
            self._end_marker()
            if self._error is not None:
                raise self._error
        return block

    def _end_marker(self) -> None:
        """Put the end marker back, so every later read sees the end at once too."""
        try:
            self._blocks.put_nowait(None)
        except queue.Full:
            return

    def pump(self, max_blocks: int | None = None) -> int:
        """Hand every queued block (at most ``max_blocks``) to ``on_block``; call from the executor.

        Returns the number of blocks delivered; raises the error that ended the acquisition once
        the queue is empty.
        """
        n = 0
        while max_blocks is None or n < max_blocks:
            try:
                block = self._blocks.get_nowait()
            except queue.Empty:
                if n == 0 and self._error is not None:
                    raise self._error from None  # the stored error, with its own cause; not the empty queue's
                break
            if block is None:
                self._end_marker()
                if n == 0 and self._error is not None:
                    raise self._error
                break
            if self._on_block is not None:
                self._on_block(block)
            n += 1
        return n

    def write(self, sample: OutputSample) -> None:
        """Queue one output sample (displacement [m], current [A]); the producer thread writes it."""
        if self._error is not None:
            raise self._error
        if not self._running or self._feeder is None:
            raise BackendError("write while the AO is not running (configure with outputs, then start)")
        if self._stop_requested.is_set():
            self.counters.discarded_commands += 1
            return
        if self._last_seq is not None and sample.seq != self._last_seq + 1:
            self.counters.command_gaps += 1
        self._last_seq = sample.seq
        self.counters.commands += 1
        self._commands.append(sample)

    def _actuator_position(self, bench: bc.LabBench, api: NidaqmxApi) -> float:
        """What the AO holds before this backend wrote it: where the actuator is, read back [m]."""
        try:
            z = read_actuator_position(api, bench)
        except NidaqmxError:
            raise
        except Exception as err:
            raise_translated(err, "reading the actuator position")
        if not math.isfinite(z):
            raise NidaqmxError(f"the actuator position read back from inputs.actuator_disp is {z!r}, not a number")
        if abs(z) > bench.limits.stroke:
            raise UnsafeStart(
                f"the actuator is at {z * 1e3:+.4g} mm, beyond the bench file's stroke limit "
                f"±{bench.limits.stroke * 1e3:g} mm ({bench.source}): bring it within the stroke at the "
                f"controller, then configure again; nothing was started"
            )
        return z

    def stop(self) -> None:
        """Bring a moving command to rest, let the AO play it out, then stop every task."""
        if not self._running:
            return
        self._stop_requested.set()
        thread = self._thread
        if thread is not None:
            b = self.bench
            wait = (b.buffer_seconds + b.limits.stop_time + 2 * b.read_timeout + 1.0) if b else 5.0
            thread.join(wait)
            if thread.is_alive():
                self._halt.set()
                thread.join(2.0)
        self._thread = None
        self._running = False
        self._note_held()
        self._stop_tasks()

    def _note_held(self) -> None:
        """Keep what the AO will hold once stopped: the last sample it generated, not the last written."""
        feeder = self._feeder
        if feeder is None:
            return
        try:
            # Read just before the task stops: what it generates meanwhile are holds of that value.
            generated = int(feeder.ao.task.out_stream.total_samp_per_chan_generated)
        except Exception:  # the AO may be gone: then the last written sample is the best guess
            generated = feeder.written
        self._held = feeder.held_after(generated)

    def close(self) -> None:
        """Stop if running and release every task (even when stopping failed)."""
        try:
            self.stop()
        finally:
            self._close_tasks()
            self.bench = None

    # ------------------------------------------------------------------ extras for the node
    @property
    def load_limit(self) -> BenchLoadLimit | None:
        """The bench file's ``limits.load`` and its load channel (protocol.LoadLimitedBackend); None: none set."""
        b = self.bench
        if b is None or b.load_limit is None:
            return None
        return BenchLoadLimit(b.load_limit, b.tyre_load_reads, b.source)

    def drive_limit(self) -> tuple[CurrentLimit, LimitState] | None:
        """The current output's limit and its clamps since the AO started (protocol.DriveLimitedBackend)."""
        f = self._feeder
        if f is None or f.bench.output.current is None:
            return None
        return CurrentLimit(limit=f.bench.output.current_limit), f.out_state.drive

    @property
    def error(self) -> NidaqmxError | None:
        """The error that ended the acquisition, if any."""
        return self._error

    @property
    def filter_delays(self) -> Mapping[str, float]:
        """The delta-sigma channels' filter delays NI-DAQmx reads back [s], by channel."""
        return {name: d for s in self._ai for name, d in s.filter_delays.items()}

    @property
    def channel_delays(self) -> Mapping[str, float]:
        """Lag of each channel's samples behind the block stamps [s]: its task's resampler against the
        master's, plus the channel's own filter delay as NI-DAQmx reads it back (0 for SAR modules).

        The channels are not aligned: shifting every channel by the largest delay would delay the
        loop's own signals as much, so the delays are reported instead.
        """
        if self.bench is None:
            return {}
        out: dict[str, float] = {}
        master_delay = self._master.design.delay if self._master.design is not None else 0
        for s in self._ai:
            own = s.design.delay if s.design is not None else 0
            for name in s.plan.rows:
                ch = self.bench.inputs[name]
                src = ch.derive_from if ch.kind == "derived" else name
                out[name] = (own - master_delay) / self.bench.rate_hz + self.filter_delays.get(src, 0.0)
        return out

    def run_info(self) -> Mapping[str, Any]:
        """What the run record keeps of the acquisition: chassis, trigger, each channel's coupling and delay.

        ``channels`` maps every input to its physical channel, module, coupling (``AC`` with the
        high-pass corner ``highpass_hz`` [Hz], or ``DC``), IEPE excitation ``excitation_a`` [A]
        ``filter_delay_s`` [s] (read back from NI-DAQmx), its datasheet value
        ``datasheet_filter_delay_s`` [s] and ``delay_s`` [s] (:attr:`channel_delays`); ``aligned``
        is false and ``alignment`` says why.
        """
        b = self.bench
        if b is None:
            return {}
        delays = self.channel_delays
        channels: dict[str, dict[str, Any]] = {}
        for name, ch in b.inputs.items():
            src = b.inputs[ch.derive_from] if ch.kind == "derived" else ch
            channels[name] = {
                "physical": src.physical,
                "module": b.module(src.slot).product,
                "derived_from": ch.derive_from,
                "coupling": src.coupling or "DC",
                "highpass_hz": src.highpass_hz,
                "excitation_a": src.excitation,
                "filter_delay_s": self.filter_delays.get(ch.derive_from or name, 0.0),
                "datasheet_filter_delay_s": b.module(src.slot).type.input_delay(task_rate(b, src.name)),
                "delay_s": delays.get(name, 0.0),
            }
        return {
            "backend": self.name,
            "driver_version": self.driver_version,
            "chassis": f"{b.chassis_name} ({b.chassis.product})",
            "reservation": self.reservation,
            "start_trigger": self.start_trigger,
            "mode": b.mode,
            "clocks": {
                "ao_drift_ppm": self._feeder.clocks.drift_ppm if self._feeder is not None else math.nan,
                "ai_split_drift_ppm": self._split_clocks.drift_ppm,
                "ai_split_offset_samples": self._split_offset(),
                "corrected": "the AO stream is resampled onto the AO clock and its lead kept on it; "
                "split mode's two AI tasks are not corrected",
            },
            "aligned": False,
            "alignment": "not aligned: each channel lags the block stamps by its delay_s (the delta-sigma "
            "filter delay read back from NI-DAQmx, and its task's resampler); nothing is shifted",
            "channels": channels,
        }

    def stats(self) -> Mapping[str, int | float | str]:
        """Counters for diagnostics: blocks, drops, commands, AO holds and stops, clamps, the AO lead."""
        c = self.counters
        f = self._feeder
        o = f.out_state if f is not None else co.OutputState()
        return {
            "blocks": c.blocks,
            "dropped_blocks": c.dropped_blocks,
            "commands": c.commands,
            "command_gaps": c.command_gaps,
            "discarded_commands": c.discarded_commands,
            "ao_samples": c.ao_samples,
            "ao_held_samples": c.ao_held,
            "ao_stop_samples": c.ao_stop_samples,
            "ao_ramp_samples": c.ao_ramp_samples,
            "ao_lead_samples": f.lead if f is not None else 0,
            "ao_drift_ppm": f.clocks.drift_ppm if f is not None else math.nan,
            "ai_split_drift_ppm": self._split_clocks.drift_ppm,
            "ai_split_offset_samples": self._split_offset(),
            "ao_held_m": self._held if self._held is not None else float("nan"),
            "ao_buffer_samples": self._ao.buffer if self._ao is not None else 0,
            "ai_buffer_samples": min((s.buffer for s in self._ai), default=0),
            "stroke_clamps": o.stroke_clamps,
            "current_clamps": o.current_clamps,
            "volt_clamps": o.volt_clamps,
            "nonfinite_commands": o.nonfinite,
            "error": self._error.kind if self._error is not None else "",
            "driver_version": self.driver_version,
        }

    # ------------------------------------------------------------------ building the tasks
    @property
    def _master(self) -> AiStream:
        return next(s for s in self._ai if s.plan.role == "master")

    def _build(self, bench: bc.LabBench, api: NidaqmxApi) -> None:
        c = api.constants
        for plan in bench.ai_tasks:
            self._ai.append(create_ai_task(api, bench, plan, self._scales))
        master = self._master
        # The master's start trigger terminal exists only once its timing engine is chosen:
        # reserve the task, then ask (the cDAQ-9188 has three AI timing engines).
        master.task.control(c.TaskMode.TASK_RESERVE)
        trigger = str(master.task.triggers.start_trigger.term)
        self.start_trigger = trigger
        for s in self._ai:
            if s.plan.role == "slave":
                s.task.triggers.start_trigger.cfg_dig_edge_start_trig(trigger, trigger_edge=c.Edge.RISING)
        if bench.outputs:
            self._ao = create_ao_task(api, bench, trigger)

    def _stop_tasks(self) -> None:
        """Stop the AO first, then the AI master and slaves.

        The AO runs on its own clock once triggered: left running while the AI tasks stop over
        Ethernet, it plays out the few holds queued behind the drive and underflows. Stopped
        first, it holds its last sample, the rest value (:meth:`_note_held`)."""
        errors: list[NidaqmxError] = []
        tasks = [self._ao.task] if self._ao is not None else []
        tasks += [s.task for s in self._ai if s.plan.role == "master"]
        tasks += [s.task for s in self._ai if s.plan.role == "slave"]
        for task in tasks:
            try:
                task.stop()
            except Exception as err:
                errors.append(translate_error(err, "stopping a task"))
        if errors and self._error is None:
            raise errors[0]

    def _close_tasks(self) -> None:
        tasks = [s.task for s in self._ai] + ([self._ao.task] if self._ao is not None else [])
        self._ai = []
        self._ao = None
        self._feeder = None
        self._scales = []
        for task in tasks:
            try:
                task.close()
            except Exception:  # closing releases what it can; a dead chassis must not stop cleanup
                continue

    # ------------------------------------------------------------------ the producer thread
    def _reset_stream_state(self) -> None:
        self._n_ai = 0
        self._seq = 0
        self._t0_ns = 0
        self._last_seq = None
        # split mode: the delta-sigma task's count against the master's (reported, not corrected)
        self._split_clocks = ao_stream.clocks_start(_drift_span(self.bench))

    def _split_offset(self) -> float:
        """How far the split mode's delta-sigma task has run ahead of the master since the start [samples]."""
        c = self._split_clocks
        return (c.g - c.g0) - (c.a - c.a0) if not math.isnan(c.a0) else 0.0

    def _run(self) -> None:
        try:
            while not self._halt.is_set():
                block = self._acquire()
                self._service_ao()
                self._hand_over(block)
                if self._feeder is not None and self._feeder.drained():
                    break
        except Exception as err:
            self._fail(translate_error(err, "acquiring"))
            self._emergency_stop()
        finally:
            self._end_marker()  # wakes a waiting read_block at once

    def _acquire(self) -> SampleBlock:
        bench = self.bench
        if bench is None:
            raise BackendError("acquiring without a bench")
        data: dict[str, NDArray[np.float64]] = {}
        for s in self._ai:
            data.update(acquire(s, bench))
        master = self._master
        delay = master.design.delay if master.design is not None else 0
        period = 1.0 / bench.rate_hz
        stamp = self._t0_ns + round((self._seq - delay) * period * 1e9)
        block = SampleBlock(self._seq, stamp, period, {ch: data[ch] for ch in self._channels})
        self._seq += bench.block_size
        self._n_ai += bench.block_size
        self.counters.blocks += 1
        return block

    def _hand_over(self, block: SampleBlock) -> None:
        if self._deliver == "thread":
            if self._on_block is not None:
                try:
                    self._on_block(block)
                except Exception as err:
                    raise NidaqmxError(f"on_block raised {type(err).__name__}: {err}") from err
            return
        try:
            self._blocks.put_nowait(block)
        except queue.Full:
            self.counters.dropped_blocks += 1
            return
        if self._notify is not None:
            self._notify()

    def _service_ao(self) -> None:
        """Keep the AO ahead of the AI on the AO's clock (:meth:`AoFeeder.service`); latch what it reports."""
        feeder = self._feeder
        bench = self.bench
        if feeder is None or bench is None:
            return
        # The two counts back to back, so they describe one instant (their difference is the lead).
        master = self._master
        acquired = float(master.task.in_stream.total_samp_per_chan_acquired) * bench.rate_hz / float(master.plan.rate)
        generated = int(feeder.ao.task.out_stream.total_samp_per_chan_generated)
        for s in self._ai:
            if s.plan.role == "slave":
                slave = float(s.task.in_stream.total_samp_per_chan_acquired) * bench.rate_hz / float(s.plan.rate)
                self._split_clocks = ao_stream.clocks_observe(self._split_clocks, acquired, slave)
        error = feeder.service(self._commands, acquired, generated, self._stop_requested.is_set())
        if error is not None:
            self._fail(error)

    def _emergency_stop(self) -> None:
        """After an AI failure: if the command moves, write a smooth stop (best effort)."""
        try:
            if self._feeder is not None:
                self._feeder.emergency_stop()
        except Exception as err:  # the AO may be gone too; the first error is the one reported
            self._fail(translate_error(err, "writing the emergency stop"))

    def _fail(self, err: NidaqmxError) -> None:
        """Latch the first error (later ones are consequences) and report it once."""
        if self._error is not None:
            return
        self._error = err
        if self._feeder is not None:
            self._feeder.closed = True
        try:
            if self._on_error is not None:
                self._on_error(err)
        except Exception:  # a broken error callback must not hide the error itself
            _LOG.exception("the on_error callback raised while reporting: %s", err)
        finally:
            if self._notify is not None:
                self._notify()
