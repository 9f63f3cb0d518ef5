"""Autospecced nidaqmx for the NI-DAQmx backend's tests (no driver on this machine).

Shared by ``tests/unit/test_nidaqmx_backend.py`` (the backend alone) and
``tests/unit/test_daq_node_hardware.py`` (daq_node and the actuator on that backend). Every
nidaqmx object is a ``create_autospec(..., spec_set=True)`` of the real class, nested objects
included (a task's channel collections, timing, triggers, streams), as nidaqmx-python's own unit
tests do: a misspelled method, keyword or property fails. :class:`FakeRig` releases one block per
:meth:`FakeRig.step` (or runs free), so the producer thread is deterministic.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from unittest.mock import PropertyMock, create_autospec

import nidaqmx.constants as c
import numpy as np
import yaml
from bench_nodes.backends import nidaqmx_backend
from bench_nodes.backends.nidaqmx_api import NidaqmxApi
from bench_nodes.backends.nidaqmx_backend import NidaqmxBackend
from bench_nodes.backends.protocol import CHANNELS, DaqConfig
from nidaqmx.errors import DaqReadError, DaqWriteError
from nidaqmx.scale import Scale
from nidaqmx.stream_readers import AnalogMultiChannelReader, AnalogSingleChannelReader
from nidaqmx.stream_writers import AnalogMultiChannelWriter, AnalogSingleChannelWriter
from nidaqmx.system import Device, System
from nidaqmx.system._collections.device_collection import DeviceCollection
from nidaqmx.system._collections.physical_channel_collection import PhysicalChannelCollection
from nidaqmx.task import InStream, OutStream, Task, Timing
from nidaqmx.task.channels import AIChannel
from nidaqmx.task.collections import AIChannelCollection, AOChannelCollection
from nidaqmx.task.triggering import StartTrigger, Triggers
from nidaqmx.types import DriverVersion

__all__ = [
    "ROOT",
    "BENCH",
    "PATIENT",
    "patient_bench",
    "TRIGGER",
    "FS",
    "SIGNALS",
    "autospec_task",
    "autospec_device",
    "bench_devices",
    "FakeRig",
    "configured",
    "split_bench",
    "AI_SAMPLE_CLOCK",
    "emulation_devices",
    "FakeHwtsp",
]

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "config" / "bench_cdaq9188.yaml"
PATIENT = {"read_timeout": 30.0, "buffer_seconds": 40.0}
"""What a test's bench file changes of the sample one: the fake clock ticks when the test steps
it, and a loaded machine must not turn a pause of the test into a read timeout (the shipped 1 s)."""
TRIGGER = "/cDAQ1/ai/StartTrigger"
FS = 1000.0
COMMAND_VOLTS_PER_METRE = 200.0  # the sample bench file's outputs.displacement.scale [V/m]
LVDT_METRES_PER_VOLT = 0.005  # and its inputs.actuator_disp.scale.slope [m/V]


DSA_MODULES = ("cDAQ1Mod1",)  # the NI 9234 of bench_devices()


def patient_bench(folder: Path) -> Path:
    """The sample bench file with :data:`PATIENT`'s settings, written into ``folder``."""
    data = {**yaml.safe_load(BENCH.read_text(encoding="utf-8")), **PATIENT}
    path = folder / "bench_patient.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def dsa_filter_delay(rate: float) -> float:
    """The NI 9234's filter delay at ``rate`` [Hz] by its datasheet [s]."""
    return 38.4 / rate + 3.2e-6


def autospec_task(
    chans: dict[str, Any] | None = None, filter_delay: Any = dsa_filter_delay, *, reuse_channels: bool = False
) -> Any:
    """A Task autospec with every nested object the backend uses autospecced too.

    Each ``add_ai_*_chan`` returns an ``AIChannel`` autospec (kept in ``chans`` by the name
    assigned), so a property the backend sets or reads on a channel is checked too. A channel of
    a delta-sigma module reads ``ai_filter_delay`` as ``filter_delay(rate)`` [s] at the rate the
    task's timing was configured with. With ``reuse_channels``, a channel added again (same
    physical channel and name) is the autospec made the first time, its calls kept: an
    ``AIChannel`` autospec is the dearest part of a configure (its hundreds of properties).
    """
    t = create_autospec(Task, instance=True, spec_set=True)
    t.ai_channels = create_autospec(AIChannelCollection, instance=True, spec_set=True)
    kept = chans if chans is not None else {}
    made: dict[tuple[str, str], Any] = {}

    def new_channel(physical_channel: str, name_to_assign_to_channel: str = "", **kwargs: Any) -> Any:
        key = (physical_channel, name_to_assign_to_channel)
        if reuse_channels and key in made:
            kept[name_to_assign_to_channel or physical_channel] = made[key]
            return made[key]
        chan = create_autospec(AIChannel, instance=True, spec_set=True)
        made[key] = chan
        kept[name_to_assign_to_channel or physical_channel] = chan
        if physical_channel.split("/", maxsplit=1)[0] in DSA_MODULES:

            def delay() -> float:
                return float(filter_delay(float(t.timing.cfg_samp_clk_timing.call_args.args[0])))

            type(chan).ai_filter_delay = PropertyMock(side_effect=delay)
        return chan

    t.ai_channels.add_ai_accel_chan.side_effect = new_channel
    t.ai_channels.add_ai_voltage_chan.side_effect = new_channel
    t.ao_channels = create_autospec(AOChannelCollection, instance=True, spec_set=True)
    t.timing = create_autospec(Timing, instance=True, spec_set=True)
    t.triggers = create_autospec(Triggers, instance=True, spec_set=True)
    t.triggers.start_trigger = create_autospec(StartTrigger, instance=True, spec_set=True)
    t.triggers.start_trigger.term = TRIGGER
    t.in_stream = create_autospec(InStream, instance=True, spec_set=True)
    t.out_stream = create_autospec(OutStream, instance=True, spec_set=True)
    return t


def autospec_device(name: str, product: str, slot: int | None, ai: int = 0, ao: int = 0) -> Any:
    d = create_autospec(Device, instance=True, spec_set=True)
    d.name, d.product_type, d.serial_num, d.is_simulated = name, product, 0x01ABCDEF, False  # an int, as NI's
    d.compact_daq_slot_num = slot
    d.ai_physical_chans = create_autospec(PhysicalChannelCollection, instance=True, spec_set=True)
    d.ai_physical_chans.channel_names = [f"{name}/ai{k}" for k in range(ai)]
    d.ao_physical_chans = create_autospec(PhysicalChannelCollection, instance=True, spec_set=True)
    d.ao_physical_chans.channel_names = [f"{name}/ao{k}" for k in range(ao)]
    return d


def bench_devices() -> list[Any]:
    return [
        autospec_device("cDAQ1", "cDAQ-9188", None),
        autospec_device("cDAQ1Mod1", "NI 9234", 1, ai=4),
        autospec_device("cDAQ1Mod2", "NI 9215", 2, ai=4),
        autospec_device("cDAQ1Mod3", "NI 9263", 3, ao=4),
    ]


SIGNALS = {  # what the sensors read [SI]: the custom scales are applied by DAQmx, so reads are SI
    "body_acc": lambda t: 2.0 * np.sin(2 * np.pi * 5.0 * t),
    "working_space": lambda t: 0.002 + 0.001 * np.sin(2 * np.pi * 2.0 * t),
    "tyre_load": lambda t: 3000.0 + 100.0 * np.sin(2 * np.pi * 3.0 * t),
    "actuator_disp": lambda t: 0.01 * np.sin(2 * np.pi * 1.0 * t),
}


REGEN_STOPPED = (
    "The generation has stopped to prevent the regeneration of old samples. Your application was unable to "
    "write samples to the background buffer fast enough to prevent old samples from being regenerated."
)
"""NI-DAQmx's text of -200290 (GEN_STOPPED_TO_PREVENT_REGEN_OF_OLD_SAMPLES)."""


class FakeRig:
    """Autospecced nidaqmx classes plus a stepped hardware clock for the reads.

    The AO is modelled as the hardware runs it: it generates from the common start trigger at
    its own clock, ``ao_ppm`` [ppm] off the master AI task's clock (``ai_ppm`` off nominal), so
    ``out_stream.total_samp_per_chan_generated`` follows the master's
    ``in_stream.total_samp_per_chan_acquired``; it holds only what its buffer holds (the
    ``output_buf_size`` set before the first write, else what was written before start, as
    NI-DAQmx sizes it); a write with no room is a write timeout (-200292), and running dry an
    underflow (-200290) at the next write. What it generated, activation by activation, is the
    physical command (:meth:`physical`); a stopped AO holds its last generated sample.
    """

    def __init__(self, devices: list[Any] | None = None, *, reuse_tasks: bool = False) -> None:
        # Hand the same autospecs (tasks, their channels, readers) out again at every configure, with
        # the calls of the configures before (resetting them costs as much as the rest of a configure):
        # fast, for a test that does not assert on the calls.
        self.reuse_tasks = reuse_tasks
        self._pool: dict[str, Any] = {}
        self._reader_pool: dict[str, Any] = {}
        self.tasks: dict[str, Any] = {}
        self.chans: dict[str, Any] = {}  # the AI channels the backend created, by the name it gave them
        self.readers: dict[str, Any] = {}
        self.order: list[str] = []
        self.writes: list[np.ndarray] = []
        self.read_buffers: list[np.ndarray] = []
        self.clock = threading.Semaphore(0)
        self.free = False
        self.fail_read: Exception | None = None
        self.fail_write_after: int | None = None
        self.ai_ppm = 0.0  # master AI clock off nominal [ppm]
        self.ao_ppm = 0.0  # AO clock off nominal [ppm]
        self.task_ppm: dict[str, float] = {}  # another AI task's clock off the master's [ppm] (split mode)
        self.acquired: dict[str, int] = {}  # per AI task, since its start [samples]
        self.buffer_requests: dict[str, int] = {}  # the buffer size set per task [samples]
        self.coerce_buffer: dict[str, int] = {}  # what NI-DAQmx makes of it, where it differs
        self.ao_run: list[np.ndarray] = []  # written since the AO started (volts, 2 x n each)
        self.ao_written = 0
        self.ao_capacity: int | None = None
        self.ao_running = False
        self.ao_dry = False
        self.segments: list[np.ndarray] = []  # generated per activation (volts, 2 x n)
        self.held = np.zeros(2)  # what the AO holds while not generating [V]
        self.task_cls = create_autospec(Task, spec_set=True)
        self.task_cls.side_effect = self._new_task
        self.reader_cls = create_autospec(AnalogMultiChannelReader, spec_set=True)
        self.reader_cls.side_effect = self._new_reader
        self.writer_cls = create_autospec(AnalogMultiChannelWriter, spec_set=True)
        self.writer = create_autospec(AnalogMultiChannelWriter, instance=True, spec_set=True)
        self.writer.write_many_sample.side_effect = self._write
        self.writer_cls.return_value = self.writer
        self.scale_cls = create_autospec(Scale, spec_set=True)
        self.system_cls = create_autospec(System, spec_set=True)
        self.system = create_autospec(System, instance=True, spec_set=True)
        self.system.driver_version = DriverVersion(2025, 3, 0)
        self.system.devices = create_autospec(DeviceCollection, instance=True, spec_set=True)
        devs = bench_devices() if devices is None else devices
        self.devices = devs
        self.system.devices.__iter__.side_effect = lambda: iter(devs)
        self.system_cls.local.return_value = self.system
        self.api = NidaqmxApi(self.task_cls, self.reader_cls, self.writer_cls, self.scale_cls, self.system_cls, c)
        self.rates: dict[str, float] = {}
        self.channels: dict[str, tuple[str, ...]] = {}
        self.ao_rate = FS
        self.filter_delay = dsa_filter_delay  # what the NI 9234 reads back at a rate [s]

    # ------------------------------------------------------------------ tasks
    def _new_task(self, new_task_name: str = "") -> Any:
        if self.reuse_tasks and new_task_name in self._pool:
            t = self._pool[new_task_name]
            self.tasks[new_task_name] = t
            return t
        t = autospec_task(self.chans, self._filter_delay, reuse_channels=self.reuse_tasks)
        self._pool[new_task_name] = t
        t.start.side_effect = lambda: self._started(new_task_name)
        t.stop.side_effect = lambda: self._stopped(new_task_name)
        self.tasks[new_task_name] = t
        name = new_task_name
        if name == "fosusp_ai_probe":
            t.read.side_effect = self._read_position
        type(t.in_stream).total_samp_per_chan_acquired = PropertyMock(side_effect=lambda: self._acquired_now(name))
        type(t.in_stream).input_buf_size = PropertyMock(side_effect=lambda *v: self._buffer(name, *v))
        type(t.out_stream).output_buf_size = PropertyMock(side_effect=lambda *v: self._buffer(name, *v))
        type(t.out_stream).total_samp_per_chan_generated = PropertyMock(side_effect=self.generated)
        return t

    def actuator_position(self) -> float:
        """Where the actuator is [m]: it follows what the AO holds (the bench file's 200 V/m)."""
        return float(self.held[0]) / COMMAND_VOLTS_PER_METRE

    def _read_position(self, number_of_samples_per_channel: int = 1, timeout: float = 10.0) -> list[float]:
        """An on-demand read of the actuator's LVDT (the bench file's 0.005 m/V)."""
        self.order.append("read actuator position")
        return [self.actuator_position() / LVDT_METRES_PER_VOLT] * number_of_samples_per_channel

    def _filter_delay(self, rate: float) -> float:
        return float(self.filter_delay(rate))  # looked up at each read: a test may swap it

    def use_task(self, name: str, task: Any) -> None:
        """Hand out ``task`` as the task called ``name`` (the others as usual)."""

        def new(new_task_name: str = "") -> Any:
            if new_task_name != name:
                return self._new_task(new_task_name)
            self.tasks[name] = task
            return task

        self.task_cls.side_effect = new

    def _buffer(self, name: str, *value: int) -> int | None:
        if value:  # set
            self.buffer_requests[name] = int(value[0])
            return None
        asked = self.buffer_requests.get(name)
        if asked is None:
            return 10000 if name != "fosusp_ao" else max(self.ao_written, 1)  # NI-DAQmx's own choice
        return self.coerce_buffer.get(name, asked)

    def _started(self, name: str) -> None:
        self.order.append(f"start {name}")
        if name == "fosusp_ao":
            asked = self.buffer_requests.get(name)
            self.ao_capacity = self.coerce_buffer.get(name, asked) if asked is not None else self.ao_written
            self.ao_running, self.ao_dry = True, False
        else:
            self.acquired[name] = 0

    def _stopped(self, name: str) -> None:
        self.order.append(f"stop {name}")
        if name == "fosusp_ao" and self.ao_running:
            n = self.generated()
            run = np.concatenate(self.ao_run, axis=1) if self.ao_run else np.zeros((2, 0))
            self.segments.append(run[:, :n])
            if n:
                self.held = run[:, n - 1].copy()
            self.ao_running = False
            self.ao_run, self.ao_written, self.ao_capacity = [], 0, None

    def _acquired_now(self, name: str) -> int:
        """``total_samp_per_chan_acquired``: what the task has acquired, read or not, at the master's time."""
        ppm = self.task_ppm.get(name)
        master = self.rates.get("fosusp_ai")
        if ppm is None or not master:
            return self.acquired.get(name, 0)
        t = self.acquired.get("fosusp_ai", 0) / (master * (1 + self.ai_ppm * 1e-6))
        return int(np.floor(t * self.rates[name] * (1 + (self.ai_ppm + ppm) * 1e-6) + 1e-9))

    def _ao_clock(self) -> int:
        """AO samples due since the trigger, at the time the master AI task has reached."""
        master = self.rates.get("fosusp_ai")
        if not self.ao_running or not master:
            return 0
        t = self.acquired.get("fosusp_ai", 0) / (master * (1 + self.ai_ppm * 1e-6))
        return int(np.floor(t * self.ao_rate * (1 + self.ao_ppm * 1e-6) + 1e-9))

    def generated(self) -> int:
        """``total_samp_per_chan_generated``: what the AO has put out since its start."""
        due = self._ao_clock()
        if due > self.ao_written:
            self.ao_dry = True  # ran out: NI-DAQmx stops it and reports it at the next write
        return min(due, self.ao_written)

    def backlog(self) -> int:
        """Samples written but not yet generated."""
        return self.ao_written - self.generated()

    # ------------------------------------------------------------------ reads and writes
    def _new_reader(self, in_stream: Any) -> Any:
        name = next(n for n, t in self.tasks.items() if t.in_stream is in_stream)
        if self.reuse_tasks and name in self._reader_pool:
            self.readers[name] = self._reader_pool[name]
            return self.readers[name]
        reader = create_autospec(AnalogMultiChannelReader, instance=True, spec_set=True)
        self._reader_pool[name] = reader
        self.readers[name] = reader
        state = {"k": 0}

        def read(data: np.ndarray, number_of_samples_per_channel: int = -1, timeout: float = 10.0) -> int:
            assert data.dtype == np.float64 and data.flags.c_contiguous  # what nidaqmx's _verify_array needs
            self.read_buffers.append(data)
            deadline = time.monotonic() + timeout
            while not self.free and not self.clock.acquire(timeout=0.005):
                if time.monotonic() > deadline:
                    raise DaqReadError("Some or all of the samples requested have not yet been acquired.", -200284, 0)
            if self.free:
                time.sleep(2e-4)  # a free-running clock, 250 times faster than the bench
            if self.fail_read is not None:
                raise self.fail_read
            rate = self.rates[name]
            t = (state["k"] + np.arange(number_of_samples_per_channel)) / rate
            for row, ch in enumerate(self.channels[name]):
                data[row] = SIGNALS[ch](t)
            state["k"] += number_of_samples_per_channel
            self.acquired[name] = self.acquired.get(name, 0) + number_of_samples_per_channel
            return number_of_samples_per_channel

        reader.read_many_sample.side_effect = read
        return reader

    def _write(self, data: np.ndarray, timeout: float = 10.0) -> int:
        assert data.dtype == np.float64 and data.flags.c_contiguous and data.shape[0] == 2
        if self.fail_write_after is not None and len(self.writes) >= self.fail_write_after:
            raise DaqWriteError(REGEN_STOPPED, -200290, 0)
        if self.ao_running:
            self.generated()
            if self.ao_dry:
                raise DaqWriteError(REGEN_STOPPED, -200290, 0)
            assert self.ao_capacity is not None
            room = self.ao_capacity - self.backlog()
            if data.shape[1] > room:
                raise DaqWriteError(f"Samples can not yet be written ({data.shape[1]} > room {room}).", -200292, 0)
        self.order.append(f"write {data.shape[1]}")
        self.writes.append(data.copy())
        self.ao_run.append(data.copy())
        self.ao_written += int(data.shape[1])
        return int(data.shape[1])

    def plan(self, backend: NidaqmxBackend) -> None:
        b = backend.bench
        assert b is not None
        self.rates = {t.name: float(t.rate) for t in b.ai_tasks}
        self.channels = {t.name: t.channels for t in b.ai_tasks}
        self.ao_rate = b.rate_hz

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            for _ in self.rates:
                self.clock.release()

    def ao(self) -> np.ndarray:
        """Every sample written, in order (volts, 2 x n)."""
        return np.concatenate(self.writes, axis=1)

    def renew(self, held: np.ndarray) -> None:
        """Forget every run: the AO holds ``held`` [V] (displacement, current) and nothing was written."""
        self.held = np.asarray(held, dtype=float).copy()
        self.segments, self.writes, self.order, self.read_buffers = [], [], [], []
        self.ao_run, self.ao_written, self.ao_capacity, self.ao_running, self.ao_dry = [], 0, None, False, False
        self.acquired = {}
        self.free = False
        while self.clock.acquire(blocking=False):
            continue

    def physical(self) -> np.ndarray:
        """What the AO generated over every finished activation, in order (volts, 2 x n)."""
        return np.concatenate(self.segments, axis=1) if self.segments else np.zeros((2, 0))


@contextlib.contextmanager
def installed(monkeypatch: Any, devices: list[Any] | None = None) -> Iterator[FakeRig]:
    """A :class:`FakeRig` the nidaqmx backend takes for the driver (``real_api``) while it lasts.

    At its end the rig's clock runs free, so that a producer thread still waiting for it ends.
    """
    fake = FakeRig(devices)
    monkeypatch.setattr(nidaqmx_backend, "real_api", lambda: fake.api)
    try:
        yield fake
    finally:
        fake.free = True


def configured(rig: FakeRig, bench: Any = BENCH, **kwargs: Any) -> NidaqmxBackend:
    backend = NidaqmxBackend(bench, api=rig.api, **kwargs)
    backend.open()
    backend.configure(DaqConfig(FS, CHANNELS))
    rig.plan(backend)
    return backend


def split_bench() -> dict[str, Any]:
    import yaml

    d = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    d["acquisition"]["mode"] = "split"
    return d


# ---------------------------------------------------------------------------- hardware-timed single point
AI_SAMPLE_CLOCK = "/Dev1/ai/SampleClock"


def emulation_devices() -> list[Any]:
    """The cDAQ of the sample bench plus the emulation board (a PCIe-6343 named Dev1)."""
    return [*bench_devices(), autospec_device("Dev1", "PCIe-6343", None, ai=32, ao=4)]


class FakeHwtsp:
    """Autospecced nidaqmx for the HWTSP emulation loop, with a scripted sample clock.

    ``late`` lists what successive waits for the sample clock return (then on time);
    ``velocity(k)`` is what the velocity input reads [m/s] at clock ``k``. Every call on the
    loop's path is logged in ``events`` (``wait``, ``read``, ``write <volts>``, ``start <task>``,
    ``stop <task>``). ``wait`` is an autospec of the real wait function, so its signature holds.
    """

    def __init__(self, devices: list[Any] | None = None, *, period: float = 0.0) -> None:
        from bench_nodes.backends.nidaqmx_emulation import EmulationApi, wait_for_next_sample_clock

        self.tasks: dict[str, Any] = {}
        self.events: list[str] = []
        self.running: set[str] = set()
        self.writes: list[float] = []
        self.late: list[bool] = []
        self.clock = 0
        self.period = period
        self.velocity = lambda k: 0.01 * k
        self.fail_wait: BaseException | None = None
        self.fail_read: list[BaseException | None] = []
        self.fail_write: list[BaseException | None] = []
        self.task_cls = create_autospec(Task, spec_set=True)
        self.task_cls.side_effect = self._new_task
        self.reader_cls = create_autospec(AnalogSingleChannelReader, spec_set=True)
        self.reader = create_autospec(AnalogSingleChannelReader, instance=True, spec_set=True)
        self.reader.read_one_sample.side_effect = self._read
        self.reader_cls.return_value = self.reader
        self.writer_cls = create_autospec(AnalogSingleChannelWriter, spec_set=True)
        self.writer = create_autospec(AnalogSingleChannelWriter, instance=True, spec_set=True)
        self.writer.write_one_sample.side_effect = self._write
        self.writer_cls.return_value = self.writer
        self.scale_cls = create_autospec(Scale, spec_set=True)
        self.system_cls = create_autospec(System, spec_set=True)
        self.system = create_autospec(System, instance=True, spec_set=True)
        self.system.driver_version = DriverVersion(2025, 3, 0)
        self.system.devices = create_autospec(DeviceCollection, instance=True, spec_set=True)
        devs = emulation_devices() if devices is None else devices
        self.system.devices.__iter__.side_effect = lambda: iter(devs)
        self.system_cls.local.return_value = self.system
        self.wait = create_autospec(wait_for_next_sample_clock, side_effect=self._wait)
        self.api = EmulationApi(
            self.task_cls, self.reader_cls, self.writer_cls, self.scale_cls, self.system_cls, c, self.wait
        )

    def _new_task(self, new_task_name: str = "") -> Any:
        t = autospec_task()
        t.timing.samp_clk_term = AI_SAMPLE_CLOCK
        t.start.side_effect = lambda: self._start(new_task_name)
        t.stop.side_effect = lambda: self._stop(new_task_name)
        self.tasks[new_task_name] = t
        return t

    def _start(self, name: str) -> None:
        self.events.append(f"start {name}")
        self.running.add(name)

    def _stop(self, name: str) -> None:
        self.events.append(f"stop {name}")
        self.running.discard(name)

    def _wait(self, task: Any, timeout: float) -> bool:
        assert task is self.tasks["fosusp_emulation_ai"]  # the AI task's clock paces the loop
        if self.period:
            time.sleep(self.period)
        if self.fail_wait is not None:
            raise self.fail_wait
        self.events.append("wait")
        self.clock += 1
        return self.late.pop(0) if self.late else False

    def _read(self, timeout: float = 10.0) -> float:
        self.events.append("read")
        if self.fail_read:
            err = self.fail_read.pop(0)
            if err is not None:
                raise err
        return float(self.velocity(self.clock - 1))

    def _write(self, data: float, timeout: float = 10.0) -> None:
        assert isinstance(data, float)
        if "fosusp_emulation_ao" not in self.running:  # as DAQmx: HWTSP with auto-start off
            raise DaqWriteError(
                "Write cannot be performed before you start the task for on demand or hardware-timed "
                "single-point operations.",
                -200803,
                0,
            )
        self.events.append(f"write {data:g}")
        self.writes.append(data)
        if self.fail_write:
            err = self.fail_write.pop(0)
            if err is not None:
                raise err
