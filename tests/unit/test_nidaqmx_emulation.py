"""The HWTSP emulation loop and the port channels of the cDAQ backend, against autospecs of nidaqmx.

Every nidaqmx object is a ``create_autospec(..., spec_set=True)`` of the real class (tasks,
channel collections, timing, single-channel reader and writer, system), and the wait for the
next sample clock an autospec of the real wait function: a misspelled method, keyword or
property fails here. The scripted sample clock is :class:`nidaqmx_fakes.FakeHwtsp`.
"""

from __future__ import annotations

import ctypes
import time
import types
from typing import Any
from unittest.mock import call, create_autospec

import nidaqmx.constants as c
import numpy as np
import pytest
from bench_examples import EMULATION, PORTS, shipped  # tests/bench_examples.py
from bench_nodes.backends.nidaqmx_emulation import (
    HwtspEmulation,
    LateSamples,
    ModelFault,
    real_emulation_api,
    wait_for_next_sample_clock,
)
from bench_nodes.backends.nidaqmx_errors import DeviceNotFound, DriverMissing, NidaqmxError
from bench_nodes.backends.protocol import CHANNELS, PORT_CHANNELS, BackendError
from fosusp_core.emulation_config import EmulationConfig
from fosusp_core.lab_bench import PORT_INPUTS, bench_from_mapping
from nidaqmx._library_interpreter import LibraryInterpreter
from nidaqmx.errors import DaqError, DaqNotFoundError, DaqReadError, DaqWriteError
from nidaqmx.stream_readers import AnalogSingleChannelReader
from nidaqmx.stream_writers import AnalogSingleChannelWriter
from nidaqmx_fakes import (  # tests/nidaqmx_fakes.py
    AI_SAMPLE_CLOCK,
    SIGNALS,
    FakeHwtsp,
    FakeRig,
    autospec_device,
    bench_devices,
    configured,
)

GAIN = 100.0  # the test model: current [A] = GAIN [A per m/s] x velocity


def _config(**changes: Any) -> EmulationConfig:
    d = shipped(*EMULATION)
    d["emulation"].update(changes)
    em = bench_from_mapping(d, source="bench.yaml").emulation
    assert em is not None
    return em


def _loop(fake: FakeHwtsp, step: Any = None, **kwargs: Any) -> HwtspEmulation:
    loop = HwtspEmulation(_config(), step or (lambda v: GAIN * v), api=fake.api, **kwargs)
    loop.open()
    loop.configure()
    return loop


# ---------------------------------------------------------------------------- the exact calls
def test_configure_makes_two_hwtsp_tasks_on_the_ai_sample_clock() -> None:
    fake = FakeHwtsp()
    loop = _loop(fake)
    assert loop.driver_version == "2025.3.0"
    assert fake.task_cls.call_args_list == [call("fosusp_emulation_ai"), call("fosusp_emulation_ao")]
    ai, ao = fake.tasks["fosusp_emulation_ai"], fake.tasks["fosusp_emulation_ao"]
    fake.scale_cls.create_lin_scale.assert_called_once_with(
        "fosusp_emulation_velocity", 0.1, y_intercept=0.0, pre_scaled_units=c.UnitsPreScaled.VOLTS, scaled_units="m/s"
    )
    ai.ai_channels.add_ai_voltage_chan.assert_called_once_with(
        "Dev1/ai0",
        name_to_assign_to_channel="relative_velocity",
        terminal_config=c.TerminalConfiguration.DIFF,
        min_val=-1.0,
        max_val=1.0,
        units=c.VoltageUnits.FROM_CUSTOM_SCALE,
        custom_scale_name="fosusp_emulation_velocity",
    )
    hwtsp = c.AcquisitionType.HW_TIMED_SINGLE_POINT
    ai.timing.cfg_samp_clk_timing.assert_called_once_with(1000.0, sample_mode=hwtsp)
    ao.ao_channels.add_ao_voltage_chan.assert_called_once_with(
        "Dev1/ao0", name_to_assign_to_channel="current", min_val=-10.0, max_val=10.0, units=c.VoltageUnits.VOLTS
    )
    ao.timing.cfg_samp_clk_timing.assert_called_once_with(1000.0, source=AI_SAMPLE_CLOCK, sample_mode=hwtsp)
    fake.reader_cls.assert_called_once_with(ai.in_stream)
    fake.writer_cls.assert_called_once_with(ao.out_stream, auto_start=False)
    assert loop.sample_clock == AI_SAMPLE_CLOCK
    ai.start.assert_not_called()
    ao.start.assert_not_called()
    assert not loop.running


def test_each_sample_waits_reads_steps_and_writes_the_current_one_sample_later() -> None:
    fake = FakeHwtsp()
    seen: list[float] = []

    def step(v: float) -> float:
        seen.append(v)
        return GAIN * v

    loop = _loop(fake, step)
    loop.start(thread=False)
    # The AO armed on the AI's clock, 0 A written (DAQmx takes no HWTSP write before start), then
    # the AI starts them both: 0 A is the first output.
    assert fake.events == ["start fosusp_emulation_ao", "write 0", "start fosusp_emulation_ai"]
    assert loop.run(4) == 4
    assert fake.events[3:] == [
        "wait", "read", "write 0", "wait", "read", "write 0.5", "wait", "read", "write 1", "wait", "read", "write 1.5"
    ]  # fmt: skip
    np.testing.assert_allclose(seen, [0.0, 0.01, 0.02, 0.03])
    # write k goes out at clock k + 1: the current of clock k is 2 A/V x volts = GAIN x v[k].
    np.testing.assert_allclose(np.array(fake.writes[1:]) * 2.0, GAIN * np.array(seen))
    for w in fake.wait.call_args_list:
        assert w == call(fake.tasks["fosusp_emulation_ai"], 1.0)
    st = loop.stats()
    assert (st["samples"], st["late_samples"], st["current_clamps"], st["error"]) == (4, 0, 0, "")
    assert st["current"] == pytest.approx(3.0)


def test_stop_puts_zero_amps_out_on_one_more_clock_before_the_tasks_stop() -> None:
    fake = FakeHwtsp()
    loop = _loop(fake)
    loop.start(thread=False)
    loop.run(12)
    del fake.events[:]
    loop.stop()
    assert fake.events == ["write 0", "wait", "stop fosusp_emulation_ai", "stop fosusp_emulation_ao"]
    assert not loop.running and loop.current == 0.0 and loop.error is None
    loop.stop()  # stopping twice does nothing more
    assert len(fake.events) == 4
    loop.close()
    fake.tasks["fosusp_emulation_ai"].close.assert_called_once_with()
    fake.tasks["fosusp_emulation_ao"].close.assert_called_once_with()


def test_volts_follow_the_drive_scale_and_offset_and_the_limit_clamps() -> None:
    d = shipped(*EMULATION)
    d["emulation"]["current"].update(scale=4.0, offset=0.5, limit=5.5)
    d["emulation"]["velocity"]["offset"] = 0.02
    em = bench_from_mapping(d).emulation
    assert em is not None
    fake = FakeHwtsp()
    loop = HwtspEmulation(em, lambda v: GAIN * v, api=fake.api)
    loop.configure()
    loop.start(thread=False)
    loop.run(12)
    assert fake.writes[0] == 0.5  # 0 A is the offset
    currents = np.clip(GAIN * (0.01 * np.arange(12) - 0.02), -5.5, 5.5)
    np.testing.assert_allclose(fake.writes[1:], 0.5 + currents / 4.0)
    assert loop.stats()["current_clamps"] == 4  # 6, 7, 8 and 9 A were clamped to 5.5 A
    loop.stop()
    assert fake.writes[-1] == 0.5


# ---------------------------------------------------------------------------- late samples and faults
def test_late_samples_are_counted_and_late_limit_in_a_row_faults_at_zero_amps() -> None:
    fake = FakeHwtsp()
    errors: list[NidaqmxError] = []
    loop = _loop(fake, on_error=errors.append)
    fake.late = [False, True, True, False, True, False, True, True, True, False]
    loop.start(thread=False)
    with pytest.raises(LateSamples) as err:
        loop.run(20)
    msg = str(err.value)
    assert "3 late samples in a row at 1000 Hz (late_limit = 3)" in msg and "0 A" in msg and "\n" not in msg
    assert err.value.kind == "late-samples" and errors == [err.value]
    st = loop.stats()
    assert (st["samples"], st["late_samples"], st["longest_late_run"], st["error"]) == (9, 6, 3, "late-samples")
    # the faulting sample writes 0 A, one more clock lets it out, both tasks stop
    assert fake.events[-6:] == [
        "read", "write 0", "write 0", "wait", "stop fosusp_emulation_ai", "stop fosusp_emulation_ao"
    ]  # fmt: skip
    assert not loop.running
    with pytest.raises(LateSamples):
        loop.run(1)  # the fault again, nothing more is written
    assert fake.events[-1] == "stop fosusp_emulation_ao"
    with pytest.raises(BackendError, match="start while stopped"):
        loop.start(thread=False)


def test_late_samples_below_the_limit_keep_the_loop_running() -> None:
    fake = FakeHwtsp()
    loop = _loop(fake)
    fake.late = [True, True, False] * 5
    loop.start(thread=False)
    assert loop.run(15) == 15
    st = loop.stats()
    assert (st["late_samples"], st["longest_late_run"], st["error"]) == (10, 2, "")
    assert loop.running


def test_a_read_or_write_that_misses_its_clock_counts_as_late() -> None:
    fake = FakeHwtsp()
    loop = _loop(fake)
    late_read = DaqReadError("DAQmx Read did not complete before the arrival of the next sample clock.", -209800, 0)
    late_write = DaqWriteError("DAQmx Write did not complete before the arrival of the next sample clock.", -209801, 0)
    fake.fail_read = [None, None, late_read]
    fake.fail_write = [None, None, None, late_write]  # the first write is the 0 A before start
    loop.start(thread=False)
    loop.run(6)
    st = loop.stats()
    assert (st["late_samples"], st["longest_late_run"], st["error"]) == (2, 2, "")
    # the late read held the previous velocity (0.01 m/s): sample 2 wrote the current of sample 1 again
    assert fake.writes[2] == fake.writes[3] == pytest.approx(GAIN * 0.01 / 2.0)


def test_a_model_that_raises_or_gives_nan_faults_at_zero_amps() -> None:
    for step, text, stepped in (
        (lambda v: 1.0 / 0.0 if v > 0.015 else GAIN * v, "step raised ZeroDivisionError", 2),
        (lambda v: float("nan") if v > 0.015 else GAIN * v, "non-finite current (nan A)", 3),
    ):
        fake = FakeHwtsp()
        loop = _loop(fake, step)
        loop.start(thread=False)
        with pytest.raises(ModelFault) as err:
            loop.run(10)
        assert text in str(err.value) and err.value.kind == "model-fault"
        assert loop.stats()["samples"] == stepped  # the third sample (0.02 m/s) faulted
        assert fake.writes[-1] == 0.0
        assert fake.events[-3:] == ["wait", "stop fosusp_emulation_ai", "stop fosusp_emulation_ao"]


def test_three_missed_clocks_in_one_wait_fault_at_once_and_daqmx_errors_are_translated() -> None:
    fake = FakeHwtsp()
    loop = _loop(fake)
    loop.start(thread=False)
    loop.run(3)
    fake.fail_wait = LateSamples("three or more missed clocks", daqmx_code=-209803)
    with pytest.raises(LateSamples):
        loop.run(3)
    assert fake.writes[-1] == 0.0  # 0 A written even though the clock could not be waited for
    assert fake.events[-2:] == ["stop fosusp_emulation_ai", "stop fosusp_emulation_ao"]

    fake = FakeHwtsp()
    loop = _loop(fake)
    fake.fail_read = [DaqReadError("Onboard device memory overflow.", -200361, 0)]
    loop.start(thread=False)
    with pytest.raises(NidaqmxError) as err:
        loop.run(3)
    assert err.value.kind == "buffer-overrun" and err.value.daqmx_code == -200361
    assert "running the emulation loop" in str(err.value)
    assert fake.writes[-1] == 0.0 and not loop.running


def test_the_loop_runs_in_its_own_thread_until_stopped() -> None:
    fake = FakeHwtsp(period=1e-3)
    loop = _loop(fake)
    with pytest.raises(BackendError, match="run while configured"):
        loop.run(1)
    loop.start()
    with pytest.raises(BackendError, match="own thread"):
        loop.run(1)
    deadline = time.monotonic() + 5.0
    while loop.stats()["samples"] < 20 and time.monotonic() < deadline:
        time.sleep(0.005)
    loop.stop()
    n = loop.stats()["samples"]
    assert isinstance(n, int) and n >= 20
    assert fake.writes[-1] == 0.0 and loop.error is None and not loop.running
    assert fake.events[-4:] == ["write 0", "wait", "stop fosusp_emulation_ai", "stop fosusp_emulation_ao"]
    assert fake.events.count("read") == n


# ---------------------------------------------------------------------------- the device
def test_a_missing_or_other_device_is_refused_in_one_line() -> None:
    fake = FakeHwtsp(devices=bench_devices())
    with pytest.raises(DeviceNotFound, match=r"emulation device Dev1 \(PCIe-6343\) not found; NI-DAQmx sees cDAQ1"):
        _loop(fake)
    fake = FakeHwtsp(devices=[autospec_device("Dev1", "PCIe-6321", None, ai=16, ao=2)])
    with pytest.raises(DeviceNotFound, match="Dev1 is a PCIe-6321, the bench file says PCIe-6343"):
        _loop(fake)
    fake = FakeHwtsp(devices=[autospec_device("Dev1", "PCIe-6343", None, ai=32, ao=0)])
    with pytest.raises(DeviceNotFound, match="has no channel Dev1/ao0"):
        _loop(fake)
    assert fake.task_cls.call_count == 0  # nothing was created


def test_no_driver_is_driver_missing() -> None:
    fake = FakeHwtsp()
    fake.system_cls.local.side_effect = DaqNotFoundError("Could not find an installation of NI-DAQmx.")
    loop = HwtspEmulation(_config(), lambda v: 0.0, api=fake.api)
    with pytest.raises(DriverMissing, match="NI-DAQmx is not available"):
        loop.open()
    with pytest.raises(BackendError, match="timeout"):
        HwtspEmulation(_config(), lambda v: 0.0, api=fake.api, timeout=0.0)


def test_the_real_api_is_nidaqmx_with_the_c_wait() -> None:
    api = real_emulation_api()
    assert api.reader is AnalogSingleChannelReader and api.writer is AnalogSingleChannelWriter
    assert api.wait is wait_for_next_sample_clock
    assert api.constants.AcquisitionType.HW_TIMED_SINGLE_POINT.value == 12522


class _CFunc:
    """Stands in for the ctypes function DAQmxWaitForNextSampleClock: sets isLate, returns a status."""

    def __init__(self, code: int, late: bool) -> None:
        self.argtypes: list[Any] | None = None
        self.arg_lock = __import__("threading").Lock()
        self.code, self.late = code, late
        self.calls: list[tuple[Any, float]] = []

    def __call__(self, handle: Any, timeout: float, is_late: Any) -> int:
        self.calls.append((handle, timeout))
        is_late._obj.value = int(self.late)  # ctypes.byref(c_bool32)
        return self.code


def test_wait_for_next_sample_clock_reads_is_late_and_the_late_codes() -> None:
    interpreter = create_autospec(LibraryInterpreter, instance=True, spec_set=True)
    task = types.SimpleNamespace(_handle="task-handle", _interpreter=interpreter)
    on_time, late = _CFunc(0, False), _CFunc(0, True)
    assert wait_for_next_sample_clock(task, 0.5, c_func=on_time) is False
    assert on_time.calls == [("task-handle", 0.5)] and on_time.argtypes is not None
    assert on_time.argtypes[1] is ctypes.c_double and len(on_time.argtypes) == 3
    assert wait_for_next_sample_clock(task, 0.5, c_func=late) is True
    assert wait_for_next_sample_clock(task, 0.5, c_func=_CFunc(-209802, False)) is True
    assert wait_for_next_sample_clock(task, 0.5, c_func=_CFunc(209802, False)) is True
    interpreter.check_for_error.assert_has_calls([call(0), call(0)])
    with pytest.raises(LateSamples, match="three or more missed clocks"):
        wait_for_next_sample_clock(task, 0.5, c_func=_CFunc(-209803, False))
    interpreter.check_for_error.side_effect = DaqError("The task is not running.", -200474)
    with pytest.raises(DaqError):
        wait_for_next_sample_clock(task, 0.5, c_func=_CFunc(-200474, False))
    grpc = types.SimpleNamespace(_handle="h", _interpreter=object())
    with pytest.raises(NidaqmxError, match="NI-DAQmx C library"):
        wait_for_next_sample_clock(grpc, 0.5, c_func=_CFunc(0, False))


# ---------------------------------------------------------------------------- port channels (cDAQ backend)
def test_the_cdaq_backend_acquires_the_port_channels_when_the_bench_has_them(monkeypatch: pytest.MonkeyPatch) -> None:
    assert PORT_CHANNELS == PORT_INPUTS
    monkeypatch.setitem(SIGNALS, "port_voltage", lambda t: 12.0 + np.sin(2 * np.pi * 4.0 * t))
    monkeypatch.setitem(SIGNALS, "port_current", lambda t: 0.5 * np.cos(2 * np.pi * 4.0 * t))
    rig = FakeRig(devices=[*bench_devices(), autospec_device("cDAQ1Mod4", "NI 9215", 4, ai=4)])
    backend = configured(rig, shipped(*PORTS))
    ai = rig.tasks["fosusp_ai"]
    port_calls = [k for k in ai.ai_channels.add_ai_voltage_chan.call_args_list if "cDAQ1Mod4" in k.args[0]]
    default, custom = c.TerminalConfiguration.DEFAULT, c.VoltageUnits.FROM_CUSTOM_SCALE
    assert port_calls == [
        call("cDAQ1Mod4/ai0", name_to_assign_to_channel="port_voltage", terminal_config=default, min_val=-40.0,
             max_val=40.0, units=custom, custom_scale_name="fosusp_port_voltage"),
        call("cDAQ1Mod4/ai1", name_to_assign_to_channel="port_current", terminal_config=default, min_val=-20.0,
             max_val=20.0, units=custom, custom_scale_name="fosusp_port_current"),
    ]  # fmt: skip
    blocks: list[Any] = []
    backend.start(blocks.append)
    try:
        rig.step(12)
        deadline = time.monotonic() + 5.0
        while len(blocks) < 3 and time.monotonic() < deadline:
            backend.pump()
            time.sleep(0.005)
    finally:
        backend.stop()
        backend.close()
    assert len(blocks) >= 3
    b = blocks[2]
    assert set(b.data) == {*CHANNELS, *PORT_CHANNELS}
    assert b.data["port_voltage"].shape == (50,)
    assert 10.5 < float(np.mean(b.data["port_voltage"])) < 13.5  # 12 V +- 1 V, through the resampler
    assert float(np.max(np.abs(b.data["port_current"]))) <= 0.55


def test_without_port_inputs_the_blocks_carry_only_the_bench_channels() -> None:
    rig = FakeRig()
    backend = configured(rig)
    blocks: list[Any] = []
    backend.start(blocks.append)
    try:
        rig.step(3)
        deadline = time.monotonic() + 5.0
        while not blocks and time.monotonic() < deadline:
            backend.pump()
            time.sleep(0.005)
    finally:
        backend.stop()
        backend.close()
    assert blocks and not set(PORT_CHANNELS) & set(blocks[0].data)
