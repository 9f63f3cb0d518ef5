"""The emulation loop that can close: hardware-timed single point on an NI X Series device.

The cDAQ's buffered AO writes the drive current ``ao_lead_blocks`` blocks after the samples it
was computed from (150 ms with the sample bench file), which no emulated network survives
(issue 14). A device with hardware-timed single-point (HWTSP) sampling closes the loop per
sample instead. :class:`HwtspEmulation` runs it from the bench file's ``emulation:`` section
(:class:`fosusp_core.emulation_config.EmulationConfig`):

- one AI task (the relative velocity, a custom linear scale [m/s per V]) and one AO task (the
  drive current command, volts) with ``AcquisitionType.HW_TIMED_SINGLE_POINT``, the AO clocked
  by the AI task's sample clock terminal (``timing.samp_clk_term``), so both run on one clock;
- per sample clock ``k``: wait for it (``DAQmxWaitForNextSampleClock``, which says whether the
  clock was missed), read ``v[k]`` (``AnalogSingleChannelReader.read_one_sample``), call the
  injected ``step(v[k]) -> i[k]`` (the circuit model's step), and write ``i[k]``
  (``AnalogSingleChannelWriter.write_one_sample``): it leaves the AO at clock ``k + 1``, one
  sample of transport delay (:func:`fosusp_core.emulation_io.declared_loop_delay`);
- the decisions are :func:`fosusp_core.emulation_io.loop_step`: late samples are counted, and
  ``late_limit`` in a row, a non-finite current or any error fault the loop: 0 A is written,
  one more sample clock lets it out, and both tasks stop (an AO that stops holds its last value);
- :meth:`HwtspEmulation.stop` does the same: 0 A out before the tasks stop.

nidaqmx-python (1.7.0, and its master) does not wrap ``DAQmxWaitForNextSampleClock`` (its code
generator lists it among the functions it skips), so :func:`wait_for_next_sample_clock` calls
the NI-DAQmx C function through nidaqmx's own library loader, with the task's handle. A missed
clock comes back as ``isLate`` or as DAQmx code -209802 (+209802, its warning form, with the
task's ConvertLateErrorsToWarnings set, which this loop leaves off); three or more missed clocks
in one wait (error -209803, which has no warning form: +209803 is another warning) fault the loop
at once. A read or write that misses its clock (-209800, -209801) counts as late too: nidaqmx
raises only for negative codes, and turns positive ones into a ``DaqWarning``.

nidaqmx is reached only through :class:`EmulationApi`, so the tests pass
``unittest.mock.create_autospec`` versions of its classes, as for the cDAQ backend
(:mod:`bench_nodes.backends.nidaqmx_backend`).
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

from fosusp_core.emulation_config import EmulationConfig
from fosusp_core.emulation_io import LoopCommand, LoopState, loop_start, loop_step

from bench_nodes.backends.nidaqmx_api import driver_version
from bench_nodes.backends.nidaqmx_errors import (
    DeviceNotFound,
    DriverMissing,
    NidaqmxError,
    raise_translated,
    translate_error,
)
from bench_nodes.backends.protocol import BackendError

_LOG = logging.getLogger(__name__)

__all__ = [
    "LATE_CODES",
    "LOST_CODES",
    "LateSamples",
    "ModelFault",
    "EmulationApi",
    "wait_for_next_sample_clock",
    "real_emulation_api",
    "HwtspEmulation",
]

LATE_CODES = frozenset({-209802, 209802, -209800, 209800, -209801, 209801})
"""A sample clock was missed: by the wait (WAIT_FOR_NEXT_SAMP_CLK_DETECTED_MISSED_SAMP_CLK), a read
(READ_NOT_COMPLETE_BEFORE_SAMP_CLK) or a write (WRITE_NOT_COMPLETE_BEFORE_SAMP_CLK). The positive
codes are the warning forms: the raw C wait returns them; nidaqmx's read and write do not raise them."""
LOST_CODES = frozenset({-209803, -201027})
"""Three or more sample clocks missed in one wait: the loop has lost the clock (a fault at once)."""


class LateSamples(NidaqmxError):
    """The loop did not keep up with its sample clock (``late_limit`` late samples in a row)."""

    kind = "late-samples"


class ModelFault(NidaqmxError):
    """The circuit model's step raised or gave a non-finite current."""

    kind = "model-fault"


@dataclass(frozen=True)
class EmulationApi:
    """The nidaqmx pieces the loop calls (tests pass autospecs of them).

    Attributes
    ----------
    task : callable
        ``nidaqmx.Task``: ``task(new_task_name)``.
    reader : callable
        ``nidaqmx.stream_readers.AnalogSingleChannelReader``: ``reader(task.in_stream)``.
    writer : callable
        ``nidaqmx.stream_writers.AnalogSingleChannelWriter``: ``writer(task.out_stream, auto_start=False)``.
    scale : type
        ``nidaqmx.scale.Scale`` (its ``create_lin_scale``).
    system : type
        ``nidaqmx.system.System`` (its ``local()``).
    constants : module
        ``nidaqmx.constants``.
    wait : callable
        ``wait(task, timeout) -> bool``: wait for the task's next sample clock [s]; True if it
        was missed (:func:`wait_for_next_sample_clock`).
    """

    task: Callable[..., Any]
    reader: Callable[..., Any]
    writer: Callable[..., Any]
    scale: Any
    system: Any
    constants: Any
    wait: Callable[[Any, float], bool]


def wait_for_next_sample_clock(task: Any, timeout: float, *, c_func: Any = None) -> bool:
    """``DAQmxWaitForNextSampleClock`` on an nidaqmx ``Task``: True if the sample clock was missed.

    Parameters
    ----------
    task : nidaqmx.Task
        A running hardware-timed single-point task of the NI-DAQmx C library (not a gRPC session).
    timeout : float
        Longest wait [s].
    c_func : ctypes function, optional
        The C function (default: from nidaqmx's library loader).

    Raises
    ------
    LateSamples
        For three or more missed sample clocks (:data:`LOST_CODES`).
    nidaqmx.errors.DaqError
        For any other DAQmx error (raised by the task's interpreter).
    """
    import ctypes

    from nidaqmx._lib import c_bool32, lib_importer  # type: ignore[import-untyped]
    from nidaqmx._library_interpreter import LibraryInterpreter  # type: ignore[import-untyped]

    interpreter = getattr(task, "_interpreter", None)
    if not isinstance(interpreter, LibraryInterpreter):
        raise NidaqmxError("waiting for the next sample clock needs the NI-DAQmx C library (not a gRPC session)")
    if c_func is None:
        c_func = lib_importer.windll.DAQmxWaitForNextSampleClock
    if c_func.argtypes is None:
        with c_func.arg_lock:
            if c_func.argtypes is None:
                c_func.argtypes = [lib_importer.task_handle, ctypes.c_double, ctypes.POINTER(c_bool32)]
    is_late = c_bool32()
    code = int(c_func(task._handle, timeout, ctypes.byref(is_late)))
    if code in LOST_CODES:
        raise LateSamples(
            f"the wait for the next sample clock found three or more missed clocks (NI-DAQmx {code})",
            daqmx_code=code,
        )
    if code in LATE_CODES:
        return True
    interpreter.check_for_error(code)
    return bool(is_late.value)


def real_emulation_api() -> EmulationApi:
    """The real nidaqmx classes; :class:`DriverMissing` if the nidaqmx package is not installed."""
    try:
        import nidaqmx  # type: ignore[import-untyped]
        import nidaqmx.constants  # type: ignore[import-untyped]
        import nidaqmx.scale  # type: ignore[import-untyped]
        import nidaqmx.stream_readers  # type: ignore[import-untyped]
        import nidaqmx.stream_writers  # type: ignore[import-untyped]
        import nidaqmx.system  # type: ignore[import-untyped]
    except ImportError as err:
        raise DriverMissing(f"the nidaqmx Python package is not installed ({err}); pip install nidaqmx") from err
    return EmulationApi(
        task=nidaqmx.Task,
        reader=nidaqmx.stream_readers.AnalogSingleChannelReader,
        writer=nidaqmx.stream_writers.AnalogSingleChannelWriter,
        scale=nidaqmx.scale.Scale,
        system=nidaqmx.system.System,
        constants=nidaqmx.constants,
        wait=wait_for_next_sample_clock,
    )


def _code(err: BaseException) -> int | None:
    code = getattr(err, "error_code", None)
    return int(code) if isinstance(code, int) else None


class HwtspEmulation:
    """The emulation loop on a hardware-timed single-point device (see the module notes).

    Parameters
    ----------
    emulation : EmulationConfig
        The bench file's ``emulation:`` section (``LabBench.emulation``).
    step : callable
        ``step(velocity [m/s]) -> current [A]``: the circuit model's step at ``emulation.rate_hz``,
        called once per sample clock from the loop's thread.
    api : EmulationApi, optional
        The nidaqmx pieces (default: :func:`real_emulation_api`, imported at :meth:`open`).
    timeout : float
        Longest wait for a sample clock, a read or a write [s].
    on_error : callable, optional
        Called once, from the loop's thread, with the error that ended the loop.
    """

    name = "nidaqmx-hwtsp"

    def __init__(
        self,
        emulation: EmulationConfig,
        step: Callable[[float], float],
        *,
        api: EmulationApi | None = None,
        timeout: float = 1.0,
        on_error: Callable[[NidaqmxError], None] | None = None,
    ) -> None:
        if not (math.isfinite(timeout) and timeout > 0):
            raise BackendError(f"timeout = {timeout!r} is not allowed: must be a finite number > 0 s")
        self.config = emulation
        self._step = step
        self._api = api
        self.timeout = timeout
        self._on_error = on_error
        self.driver_version = ""
        self.sample_clock = ""
        self._ai: Any = None
        self._ao: Any = None
        self._reader: Any = None
        self._writer: Any = None
        self._scales: list[Any] = []
        self._state: Literal["idle", "configured", "running", "stopped"] = "idle"
        self._thread: threading.Thread | None = None
        self._halt = threading.Event()
        self._lock = threading.Lock()  # one of the loop and stop() touches the tasks at a time
        self._error: NidaqmxError | None = None
        self.watch: LoopState = loop_start()
        self.velocity = 0.0
        self.current = 0.0
        self._late_io = False

    # ------------------------------------------------------------------ lifecycle
    def open(self) -> None:
        """Check that nidaqmx and the NI-DAQmx driver are there (reads the driver version)."""
        api = self._api if self._api is not None else real_emulation_api()
        self._api = api
        self.driver_version = driver_version(api.system)

    def configure(self) -> None:
        """Check the device and its channels, create both tasks (not started)."""
        if self._api is None:
            self.open()
        api = self._api
        if api is None:
            raise DriverMissing("nidaqmx is not available (open was not called)")
        if self._ai is not None or self._ao is not None:
            self.close()
        try:
            self._check_device(api.system.local())
        except NidaqmxError:
            raise
        except Exception as err:
            raise_translated(err, "listing the NI-DAQmx devices")
        try:
            self._build(api)
        except Exception as err:
            self._close_tasks()
            raise_translated(err, "configuring the emulation tasks")
        self._state = "configured"

    def start(self, *, thread: bool = True) -> None:
        """Start the AO (armed on the AI's clock), write 0 A, then start the AI; run the loop in a thread.

        A hardware-timed single-point task takes no write before it starts (DAQmx error -200803
        with auto-start off); started, the AO waits for the AI's first clock, so the 0 A written
        then is its first output.

        With ``thread=False`` nothing runs yet: call :meth:`run` on the caller's thread.
        """
        if self._state != "configured":
            raise BackendError(f"start while {self._state}: configure first (and stop before starting again)")
        self._error = None
        self._halt.clear()
        self.watch = loop_start()
        self.velocity = self.current = 0.0
        self._late_io = False
        try:
            self._ao.start()
            self._writer.write_one_sample(self.config.current.rest_volts, timeout=self.timeout)
            self._ai.start()
        except Exception as err:
            self._stop_tasks()
            self._state = "stopped"
            raise_translated(err, "starting the emulation tasks")
        self._state = "running"
        if thread:
            self._thread = threading.Thread(target=self._run_guarded, name="nidaqmx-hwtsp", daemon=True)
            self._thread.start()

    def run(self, samples: int | None = None) -> int:
        """Run the loop on the caller's thread for ``samples`` sample clocks (None: until stopped).

        Returns the number of samples stepped; raises the error that ended the loop.
        """
        if self._state != "running":
            if self._error is not None:
                raise self._error
            raise BackendError(f"run while {self._state}: start(thread=False) first")
        if self._thread is not None:
            raise BackendError("run while the loop's own thread runs it: start(thread=False) for run")
        n = self._loop(samples)
        if self._error is not None:
            raise self._error
        return n

    def stop(self) -> None:
        """End the loop: 0 A out on the next sample clock, then both tasks stop."""
        self._halt.set()
        thread = self._thread
        if thread is not None:
            thread.join(self.timeout + 1.0)
        self._thread = None
        with self._lock:
            if self._state == "running":
                self._rest_and_stop()

    def close(self) -> None:
        """Stop if running and release both tasks."""
        try:
            self.stop()
        finally:
            self._close_tasks()
            self._state = "idle"

    # ------------------------------------------------------------------ status
    @property
    def error(self) -> NidaqmxError | None:
        """The error that ended the loop, if any."""
        return self._error

    @property
    def running(self) -> bool:
        """True while the tasks run."""
        return self._state == "running"

    def stats(self) -> Mapping[str, int | float | str]:
        """Counters for diagnostics: samples, late samples, longest late run, clamps, the fault."""
        w = self.watch
        return {
            "samples": w.samples,
            "late_samples": w.late,
            "longest_late_run": w.longest,
            "current_clamps": w.clamps,
            "velocity": self.velocity,
            "current": self.current,
            "sample_clock": self.sample_clock,
            "error": self._error.kind if self._error is not None else "",
            "driver_version": self.driver_version,
        }

    # ------------------------------------------------------------------ building
    def _check_device(self, system: Any) -> None:
        cfg = self.config
        devices = {str(d.name): d for d in system.devices}
        seen = ", ".join(f"{n} ({d.product_type})" for n, d in devices.items()) or "no devices"
        dev = devices.get(cfg.device)
        if dev is None:
            raise DeviceNotFound(f"emulation device {cfg.device} ({cfg.product}) not found; NI-DAQmx sees {seen}")
        if str(dev.product_type) != cfg.product:
            raise DeviceNotFound(
                f"emulation device {cfg.device} is a {dev.product_type}, the bench file says {cfg.product}"
            )
        missing = [
            p
            for p, have in (
                (cfg.velocity.physical, dev.ai_physical_chans.channel_names),
                (cfg.current.physical, dev.ao_physical_chans.channel_names),
            )
            if p not in list(have)
        ]
        if missing:
            raise DeviceNotFound(f"emulation device {cfg.device} ({cfg.product}) has no channel {', '.join(missing)}")

    def _build(self, api: EmulationApi) -> None:
        c, cfg = api.constants, self.config
        v, out = cfg.velocity, cfg.current
        terminal = {
            "default": c.TerminalConfiguration.DEFAULT,
            "diff": c.TerminalConfiguration.DIFF,
            "rse": c.TerminalConfiguration.RSE,
            "nrse": c.TerminalConfiguration.NRSE,
        }[v.terminal]
        hwtsp = c.AcquisitionType.HW_TIMED_SINGLE_POINT
        self._ai = api.task("fosusp_emulation_ai")
        self._scales.append(
            api.scale.create_lin_scale(
                v.scale.name,
                v.scale.slope,
                y_intercept=v.scale.intercept,
                pre_scaled_units=c.UnitsPreScaled.VOLTS,
                scaled_units=v.scale.units,
            )
        )
        self._ai.ai_channels.add_ai_voltage_chan(
            v.physical,
            name_to_assign_to_channel="relative_velocity",
            terminal_config=terminal,
            min_val=v.min_value,
            max_val=v.max_value,
            units=c.VoltageUnits.FROM_CUSTOM_SCALE,
            custom_scale_name=v.scale.name,
        )
        self._ai.timing.cfg_samp_clk_timing(cfg.rate_hz, sample_mode=hwtsp)
        self.sample_clock = str(self._ai.timing.samp_clk_term)
        self._reader = api.reader(self._ai.in_stream)
        self._ao = api.task("fosusp_emulation_ao")
        self._ao.ao_channels.add_ao_voltage_chan(
            out.physical,
            name_to_assign_to_channel="current",
            min_val=-out.range_v,
            max_val=out.range_v,
            units=c.VoltageUnits.VOLTS,
        )
        self._ao.timing.cfg_samp_clk_timing(cfg.rate_hz, source=self.sample_clock, sample_mode=hwtsp)
        self._writer = api.writer(self._ao.out_stream, auto_start=False)

    # ------------------------------------------------------------------ the loop
    def _run_guarded(self) -> None:
        self._loop(None)

    def _loop(self, samples: int | None) -> int:
        n = 0
        while not self._halt.is_set() and (samples is None or n < samples):
            with self._lock:
                if self._state != "running":
                    break
                try:
                    cmd = self._cycle()
                except Exception as err:
                    self._fault(translate_error(err, "running the emulation loop"))
                    break
                n += 1
                if cmd.fault:
                    kind = LateSamples if self.watch.fault == "late" else ModelFault
                    self._fault(kind(cmd.fault))
                    break
        return n

    def _cycle(self) -> LoopCommand:
        """One sample clock: wait, read the velocity, step the model, write the current."""
        api = self._api
        if api is None:
            raise BackendError("the loop runs without nidaqmx")
        late = api.wait(self._ai, self.timeout) or self._late_io
        self._late_io = False
        try:
            self.velocity = float(self._reader.read_one_sample(timeout=self.timeout)) - self.config.velocity.offset
        except Exception as err:
            if _code(err) not in LATE_CODES:
                raise
            late = True  # the read missed its clock: the last velocity is held
        try:
            current = float(self._step(self.velocity))
        except Exception as err:
            raise ModelFault(f"the circuit model's step raised {type(err).__name__}: {err}") from err
        cmd, self.watch = loop_step(self.config, self.watch, late=late, current=current)
        try:
            self._writer.write_one_sample(cmd.volts, timeout=self.timeout)
        except Exception as err:
            if _code(err) not in LATE_CODES:
                raise
            self._late_io = True  # written, but after its clock: the next sample counts as late
        self.current = cmd.current
        return cmd

    def _fault(self, err: NidaqmxError) -> None:
        """Latch the first error, put 0 A out and stop the tasks, report it once."""
        if self._error is None:
            self._error = err
        self._rest_and_stop()
        if self._on_error is not None and self._error is err:
            try:
                self._on_error(err)
            except Exception:  # a broken callback must not hide the fault itself
                _LOG.exception("the on_error callback raised while reporting: %s", err)

    def _rest_and_stop(self) -> None:
        """0 A on the AO, one sample clock to let it out, then stop both tasks (best effort)."""
        errors: list[NidaqmxError] = []
        api = self._api
        if self._state == "running" and api is not None:
            try:
                self._writer.write_one_sample(self.config.current.rest_volts, timeout=self.timeout)
                self.current = 0.0
                api.wait(self._ai, self.timeout)
            except Exception as err:
                errors.append(translate_error(err, "writing 0 A"))
        errors += self._stop_tasks()
        self._state = "stopped"
        if errors and self._error is None:
            self._error = errors[0]

    def _stop_tasks(self) -> list[NidaqmxError]:
        errors: list[NidaqmxError] = []
        for task in (self._ai, self._ao):
            if task is None:
                continue
            try:
                task.stop()
            except Exception as err:
                errors.append(translate_error(err, "stopping an emulation task"))
        return errors

    def _close_tasks(self) -> None:
        tasks = [t for t in (self._ai, self._ao) if t is not None]
        self._ai = self._ao = self._reader = self._writer = None
        self._scales = []
        for task in tasks:
            try:
                task.close()
            except Exception:  # closing releases what it can; a dead device must not stop cleanup
                continue
