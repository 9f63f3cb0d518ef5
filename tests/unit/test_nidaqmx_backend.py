"""The NI-DAQmx backend and preflight against autospecs of nidaqmx (no driver on this machine).

Every nidaqmx object the backend touches is a ``create_autospec(..., spec_set=True)`` of the
real class, nested objects included (a task's channel collections, timing, triggers, streams),
as nidaqmx-python's own unit tests do: a misspelled method, keyword or property fails here.
The autospecs and the stepped fake hardware are in ``tests/nidaqmx_fakes.py``.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any
from unittest.mock import PropertyMock, call, create_autospec

import nidaqmx.constants as c
import numpy as np
import pytest
from bench_nodes.backends import nidaqmx_preflight as preflight_module
from bench_nodes.backends.bench_file import load_bench
from bench_nodes.backends.nidaqmx_backend import NidaqmxBackend
from bench_nodes.backends.nidaqmx_errors import (
    BenchFileError,
    BufferOverrun,
    ChassisNotReserved,
    CommandUnderrun,
    ConnectionLost,
    DeviceNotFound,
    DriverMissing,
    DriverTooOld,
    HardwareUnavailable,
    IntermediateOverrun,
    IntermediateUnderflow,
    NidaqmxError,
    OutputUnderflow,
    ReadTimeout,
    ReservedByAnotherHost,
    ResourceReserved,
    WriteTimeout,
    translate_error,
)
from bench_nodes.backends.nidaqmx_preflight import main as preflight_main
from bench_nodes.backends.nidaqmx_preflight import preflight
from bench_nodes.backends.protocol import CHANNELS, AcquisitionBackend, DaqConfig, OutputBackend, OutputSample
from fosusp_core.actuation import ActuatorLimits, finite_differences, plan_run
from fosusp_core.lab_bench import INPUT_CHANNELS
from nidaqmx.errors import DaqError, DaqFunctionNotSupportedError, DaqNotFoundError, DaqReadError, DaqWriteError
from nidaqmx.scale import Scale
from nidaqmx.stream_readers import AnalogMultiChannelReader
from nidaqmx.stream_writers import AnalogMultiChannelWriter
from nidaqmx.task.channels import AIChannel
from nidaqmx_fakes import (  # tests/nidaqmx_fakes.py: shared with test_daq_node_hardware.py
    BENCH,
    FS,
    ROOT,
    SIGNALS,
    TRIGGER,
    FakeRig,
    autospec_device,
    autospec_task,
    bench_devices,
    configured,
    split_bench,
)


# ---------------------------------------------------------------------------- the exact calls
def test_the_sample_bench_makes_exactly_these_nidaqmx_calls() -> None:
    rig = FakeRig()
    backend = configured(rig)
    assert isinstance(backend, AcquisitionBackend) and isinstance(backend, OutputBackend)  # a DaqBackend
    assert backend.driver_version == "2025.3.0"
    assert rig.task_cls.call_args_list == [call("fosusp_ai_probe"), call("fosusp_ai"), call("fosusp_ao")]
    probe, ai, ao = rig.tasks["fosusp_ai_probe"], rig.tasks["fosusp_ai"], rig.tasks["fosusp_ao"]
    # first, before any task reserves the modules: where the actuator is (what the AO holds), on demand
    probe.ai_channels.add_ai_voltage_chan.assert_called_once_with(
        "cDAQ1Mod2/ai2", name_to_assign_to_channel="actuator_position", terminal_config=c.TerminalConfiguration.DEFAULT,
        min_val=-10.0, max_val=10.0, units=c.VoltageUnits.VOLTS,
    )  # fmt: skip
    probe.read.assert_called_once_with(number_of_samples_per_channel=20, timeout=1.0)
    probe.timing.cfg_samp_clk_timing.assert_not_called()
    probe.close.assert_called_once_with()
    assert ai.ai_channels.add_ai_accel_chan.call_args_list == [
        call(
            "cDAQ1Mod1/ai0",
            name_to_assign_to_channel="body_acc",
            terminal_config=c.TerminalConfiguration.DEFAULT,
            min_val=-200.0,
            max_val=200.0,
            units=c.AccelUnits.METERS_PER_SECOND_SQUARED,
            sensitivity=100.0,
            sensitivity_units=c.AccelSensitivityUnits.MILLIVOLTS_PER_G,
            current_excit_source=c.ExcitationSource.INTERNAL,
            current_excit_val=0.002,
        )
    ]
    volts = c.UnitsPreScaled.VOLTS
    assert rig.scale_cls.create_lin_scale.call_args_list == [
        call("fosusp_working_space", 0.005, y_intercept=0.0, pre_scaled_units=volts, scaled_units="m"),
        call("fosusp_tyre_load", 1000.0, y_intercept=0.0, pre_scaled_units=volts, scaled_units="N"),
        call("fosusp_actuator_disp", 0.005, y_intercept=0.0, pre_scaled_units=volts, scaled_units="m"),
    ]
    custom, default = c.VoltageUnits.FROM_CUSTOM_SCALE, c.TerminalConfiguration.DEFAULT
    assert ai.ai_channels.add_ai_voltage_chan.call_args_list == [
        call("cDAQ1Mod2/ai0", name_to_assign_to_channel="working_space", terminal_config=default, min_val=-0.045,
             max_val=0.045, units=custom, custom_scale_name="fosusp_working_space"),
        call("cDAQ1Mod2/ai1", name_to_assign_to_channel="tyre_load", terminal_config=default, min_val=-10000.0,
             max_val=10000.0, units=custom, custom_scale_name="fosusp_tyre_load"),
        call("cDAQ1Mod2/ai2", name_to_assign_to_channel="actuator_disp", terminal_config=default, min_val=-0.05,
             max_val=0.05, units=custom, custom_scale_name="fosusp_actuator_disp"),
    ]  # fmt: skip
    ai.timing.cfg_samp_clk_timing.assert_called_once_with(
        3200.0, sample_mode=c.AcquisitionType.CONTINUOUS, samps_per_chan=12800
    )
    ai.control.assert_called_once_with(c.TaskMode.TASK_RESERVE)  # then the trigger terminal is asked
    ai.triggers.start_trigger.cfg_dig_edge_start_trig.assert_not_called()  # the master is not triggered
    rig.reader_cls.assert_called_once_with(ai.in_stream)
    assert ao.ao_channels.add_ao_voltage_chan.call_args_list == [
        call("cDAQ1Mod3/ao0", name_to_assign_to_channel="displacement", min_val=-10.0, max_val=10.0,
             units=c.VoltageUnits.VOLTS),
        call("cDAQ1Mod3/ao1", name_to_assign_to_channel="current", min_val=-10.0, max_val=10.0,
             units=c.VoltageUnits.VOLTS),
    ]  # fmt: skip
    ao.timing.cfg_samp_clk_timing.assert_called_once_with(
        1000.0, sample_mode=c.AcquisitionType.CONTINUOUS, samps_per_chan=4000
    )
    assert ao.out_stream.regen_mode == c.RegenerationMode.DONT_ALLOW_REGENERATION
    assert rig.buffer_requests == {"fosusp_ai": 12800, "fosusp_ao": 4000}  # both set, never assumed
    ao.triggers.start_trigger.cfg_dig_edge_start_trig.assert_called_once_with(TRIGGER, trigger_edge=c.Edge.RISING)
    rig.writer_cls.assert_called_once_with(ao.out_stream, auto_start=False)
    assert backend.start_trigger == TRIGGER
    ai.start.assert_not_called()
    ao.start.assert_not_called()

    # start: the AO is prefilled at rest (0 m, 0 A = 0 V here) and armed before the AI starts.
    blocks = []
    backend.start(blocks.append)
    assert rig.order == ["read actuator position", "write 150", "start fosusp_ao", "start fosusp_ai"]
    np.testing.assert_array_equal(rig.writes[0], np.zeros((2, 150)))
    rig.step(3)
    got = [backend.read_block(2.0) for _ in range(3)]
    assert [blk.seq for blk in got if blk is not None] == [0, 50, 100]
    # reads: one preallocated (4 channels x 160 samples at 3.2 kHz) buffer, one block per read
    reader = rig.readers["fosusp_ai"]
    assert reader.read_many_sample.call_count >= 3  # (the fourth read is already waiting for the clock)
    for args, kwargs in reader.read_many_sample.call_args_list:
        assert args[0] is rig.read_buffers[0] and args[0].shape == (4, 160)
        assert kwargs == {"number_of_samples_per_channel": 160, "timeout": 1.0}
    backend.write(OutputSample(0, 2e-5, 2.0))  # a step from rest within the limits (20 m/s^2)
    rig.step()
    assert backend.read_block(2.0) is not None
    # writes: (2 channels, n) volts; the command lands after the prefill and three held blocks
    for args, kwargs in rig.writer.write_many_sample.call_args_list:
        assert args[0].shape[0] == 2 and kwargs == {"timeout": 1.0}
    np.testing.assert_allclose(rig.ao()[:, 300], [0.004, 1.0])  # 2e-5 m * 200 V/m, 2 A / (2 A/V)
    rig.free = True
    backend.stop()
    ai.stop.assert_called_once_with()
    ao.stop.assert_called_once_with()
    backend.close()
    ai.close.assert_called_once_with()
    ao.close.assert_called_once_with()
    assert blocks == []  # executor delivery: nothing was handed over without pump()


def test_the_accelerometer_coupling_is_set_explicitly_checked_and_reported() -> None:
    rig = FakeRig()
    backend = configured(rig)
    assert rig.chans["body_acc"].ai_coupling == c.Coupling.AC  # set, not left to NI-DAQmx's default
    for name in ("working_space", "tyre_load", "actuator_disp"):
        assert not isinstance(rig.chans[name].ai_coupling, c.Coupling)  # the NI 9215 has no coupling to set
    info = backend.run_info()["channels"]
    assert (info["body_acc"]["coupling"], info["body_acc"]["highpass_hz"]) == ("AC", 0.5)
    assert info["body_acc"]["excitation_a"] == 0.002 and info["tyre_load"]["coupling"] == "DC"
    assert info["relative_velocity"]["derived_from"] == "working_space"
    backend.close()
    import yaml

    d = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    d["inputs"]["body_acc"].update(excitation=0.0, coupling="DC")
    del d["inputs"]["body_acc"]["highpass_hz"]
    rig = FakeRig()
    configured(rig, d).close()
    assert rig.chans["body_acc"].ai_coupling == c.Coupling.DC
    rig = FakeRig()
    task = autospec_task()
    chan = create_autospec(AIChannel, instance=True, spec_set=True)
    type(chan).ai_coupling = PropertyMock(return_value=c.Coupling.DC)  # NI-DAQmx did not take AC
    task.ai_channels.add_ai_accel_chan.side_effect = None
    task.ai_channels.add_ai_accel_chan.return_value = chan
    rig.use_task("fosusp_ai", task)
    backend = NidaqmxBackend(BENCH, api=rig.api)
    backend.open()
    with pytest.raises(NidaqmxError, match=r"inputs.body_acc \(cDAQ1Mod1/ai0\): NI-DAQmx reads the coupling back as"):
        backend.configure(DaqConfig(FS, CHANNELS))
    task.close.assert_called_once_with()


def test_preflight_shows_each_inputs_coupling() -> None:
    text = str(preflight(BENCH, api=FakeRig().api)).splitlines()
    assert "  body_acc: cDAQ1Mod1/ai0 (NI 9234), IEPE 2 mA, AC coupled (high-pass, -3 dB at 0.5 Hz)" in text
    assert "  tyre_load: cDAQ1Mod2/ai1 (NI 9215), DC coupled" in text
    assert "  relative_velocity: derived from working_space" in text


def test_split_mode_arms_the_dsa_task_on_the_sar_tasks_trigger() -> None:
    rig = FakeRig()
    backend = configured(rig, split_bench())
    assert rig.task_cls.call_args_list == [
        call("fosusp_ai_probe"), call("fosusp_ai"), call("fosusp_ai_dsa"), call("fosusp_ao")
    ]  # fmt: skip
    sar, dsa, ao = (rig.tasks[n] for n in ("fosusp_ai", "fosusp_ai_dsa", "fosusp_ao"))
    sar.timing.cfg_samp_clk_timing.assert_called_once_with(
        1000.0, sample_mode=c.AcquisitionType.CONTINUOUS, samps_per_chan=4000
    )
    dsa.timing.cfg_samp_clk_timing.assert_called_once_with(
        3200.0, sample_mode=c.AcquisitionType.CONTINUOUS, samps_per_chan=12800
    )
    assert sar.ai_channels.add_ai_accel_chan.call_count == 0 and sar.ai_channels.add_ai_voltage_chan.call_count == 3
    assert dsa.ai_channels.add_ai_accel_chan.call_count == 1 and dsa.ai_channels.add_ai_voltage_chan.call_count == 0
    sar.control.assert_called_once_with(c.TaskMode.TASK_RESERVE)
    dsa.triggers.start_trigger.cfg_dig_edge_start_trig.assert_called_once_with(TRIGGER, trigger_edge=c.Edge.RISING)
    ao.triggers.start_trigger.cfg_dig_edge_start_trig.assert_called_once_with(TRIGGER, trigger_edge=c.Edge.RISING)
    assert rig.reader_cls.call_args_list == [call(sar.in_stream), call(dsa.in_stream)]
    backend.start(lambda b: None)
    assert rig.order[2:] == ["start fosusp_ao", "start fosusp_ai_dsa", "start fosusp_ai"]  # master last
    rig.step(4)
    blocks = [backend.read_block(2.0) for _ in range(4)]
    assert all(b is not None and set(b.data) == set(CHANNELS) for b in blocks)
    t = np.arange(200) / FS
    load = np.concatenate([b.data["tyre_load"] for b in blocks if b is not None])
    np.testing.assert_allclose(load, SIGNALS["tyre_load"](t), rtol=0, atol=1e-9)  # native rate: no delay
    delays = backend.channel_delays
    assert delays["tyre_load"] == 0.0 and delays["body_acc"] == pytest.approx(0.010 + 38.4 / 3200 + 3.2e-6)
    rig.free = True
    backend.close()
    for task in (sar, dsa, ao):
        task.stop.assert_called_once_with()
        task.close.assert_called_once_with()
    # The AO first: left running while the AI tasks stop, it would play out its queue and underflow.
    assert [e for e in rig.order if e.startswith("stop ")] == ["stop fosusp_ao", "stop fosusp_ai", "stop fosusp_ai_dsa"]


def test_a_start_trigger_in_the_bench_file_is_refused_and_the_master_is_always_reserved() -> None:
    import yaml

    d = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    d["start_trigger"] = "/cDAQ1/te0/StartTrigger"
    rig = FakeRig()
    with pytest.raises(BenchFileError, match=r"bench: start_trigger = '/cDAQ1/te0/StartTrigger' is not allowed"):
        configured(rig, d)
    rig.task_cls.assert_not_called()
    rig = FakeRig()

    def new_task(new_task_name: str) -> Any:
        t = rig._new_task(new_task_name)
        if new_task_name == "fosusp_ai":
            t.triggers.start_trigger.term = "/cDAQ1/te1/StartTrigger"  # the engine NI-DAQmx picked
        return t

    rig.task_cls.side_effect = new_task
    configured(rig, split_bench())
    rig.tasks["fosusp_ai"].control.assert_called_once_with(c.TaskMode.TASK_RESERVE)
    for name in ("fosusp_ai_dsa", "fosusp_ao"):  # both follow the terminal asked after the reservation
        rig.tasks[name].triggers.start_trigger.cfg_dig_edge_start_trig.assert_called_once_with(
            "/cDAQ1/te1/StartTrigger", trigger_edge=c.Edge.RISING
        )


def test_the_filter_delay_is_read_back_from_nidaqmx_and_the_channels_are_said_not_to_be_aligned() -> None:
    rig = FakeRig()
    rig.filter_delay = lambda rate: 0.0125  # what this module's firmware reports, not the datasheet's 12.0 ms
    backend = configured(rig)
    assert rig.chans["body_acc"].ai_filter_delay_units == c.DigitalWidthUnits.SECONDS  # set before it is read
    assert backend.filter_delays == {"body_acc": 0.0125}  # the NI 9215 channels have no filter to read
    delays = backend.channel_delays
    assert delays["body_acc"] == 0.0125 and delays["tyre_load"] == 0.0 and delays["relative_velocity"] == 0.0
    info = backend.run_info()
    assert info["aligned"] is False and "not aligned" in info["alignment"]
    acc = info["channels"]["body_acc"]
    assert acc["filter_delay_s"] == 0.0125 and acc["datasheet_filter_delay_s"] == pytest.approx(38.4 / 3200 + 3.2e-6)
    backend.close()
    rig = FakeRig()
    rig.filter_delay = lambda rate: 40.0 / rate
    backend = configured(rig, split_bench())  # the DSA task is resampled, the master is not
    assert backend.channel_delays["body_acc"] == pytest.approx(0.010 + 40.0 / 3200)
    backend.close()
    rig = FakeRig()
    rig.filter_delay = lambda rate: float("nan")
    with pytest.raises(NidaqmxError, match=r"inputs\.body_acc: NI-DAQmx reads a filter delay of nan s at 3200 Hz"):
        configured(rig)


def test_a_misspelled_nidaqmx_call_fails_against_the_autospecs() -> None:
    t = autospec_task()
    with pytest.raises(AttributeError):
        t.ai_channels.add_ai_acel_chan("cDAQ1Mod1/ai0")  # method name
    with pytest.raises(TypeError):
        t.ai_channels.add_ai_accel_chan("cDAQ1Mod1/ai0", sensitivity_unit=c.AccelSensitivityUnits.MILLIVOLTS_PER_G)
    with pytest.raises(TypeError):
        t.timing.cfg_samp_clk_timing(1000.0, sample_mod=c.AcquisitionType.CONTINUOUS)  # keyword
    with pytest.raises(AttributeError):
        t.out_stream.regen_mod = c.RegenerationMode.DONT_ALLOW_REGENERATION  # property (spec_set)
    with pytest.raises(AttributeError):
        t.triggers.start_trigger.cfg_digital_edge_start_trig(TRIGGER)
    with pytest.raises(TypeError):
        create_autospec(Scale, spec_set=True).create_lin_scale("s", 1.0, intercept=0.0)
    with pytest.raises(TypeError):
        create_autospec(AnalogMultiChannelWriter, spec_set=True)(t.out_stream, autostart=False)
    with pytest.raises(AttributeError):
        create_autospec(AnalogMultiChannelReader, instance=True, spec_set=True).read_many_samples(np.zeros((1, 1)))


# ---------------------------------------------------------------------------- the data path
def test_blocks_are_offset_corrected_derived_resampled_and_stamped() -> None:
    import yaml

    d = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    d["inputs"]["tyre_load"]["offset"] = 3000.0  # static load [N]
    rig = FakeRig()
    backend = configured(rig, d, clock_ns=lambda: 1_000_000_000_000)
    backend.start(lambda b: None)
    n = 20
    blocks = []
    for _ in range(n):  # one clock tick per read: 20 at once would overflow queue_blocks (8) and drop some
        rig.step()
        blocks.append(backend.read_block(2.0))
    assert backend.counters.dropped_blocks == 0
    assert all(b is not None for b in blocks)
    data = {ch: np.concatenate([b.data[ch] for b in blocks if b is not None]) for ch in CHANNELS}
    seqs = [b.seq for b in blocks if b is not None]
    assert seqs == list(range(0, 50 * n, 50)) and all(len(b) == 50 for b in blocks if b is not None)
    delay = 10  # resampler delay [samples at 1 kHz]: the stamps are the acquisition times
    assert [b.stamp_ns for b in blocks[:2] if b is not None] == [
        1_000_000_000_000 - 10_000_000,
        1_000_000_000_000 + 40_000_000,
    ]
    t = (np.arange(50 * n) - delay) / FS
    sl = slice(60, None)  # away from the filter start-up
    np.testing.assert_allclose(data["body_acc"][sl], SIGNALS["body_acc"](t)[sl], rtol=0, atol=2e-3)
    np.testing.assert_allclose(data["tyre_load"][sl], (SIGNALS["tyre_load"](t) - 3000.0)[sl], rtol=0, atol=0.5)
    v = 0.001 * 2 * np.pi * 2.0 * np.cos(2 * np.pi * 2.0 * (t - 0.5 / 3200))  # backward difference: half a sample late
    np.testing.assert_allclose(data["relative_velocity"][sl], v[sl], rtol=0, atol=1e-4)
    assert backend.channel_delays["body_acc"] == pytest.approx(38.4 / 3200 + 3.2e-6)
    assert backend.channel_delays["working_space"] == 0.0
    rig.free = True
    backend.close()


def test_executor_delivery_pump_and_a_full_queue_drops_and_counts() -> None:
    rig = FakeRig()
    notified = threading.Semaphore(0)
    got: list[int] = []
    backend = configured(rig, notify=notified.release)
    backend.start(lambda b: got.append(b.seq))
    rig.step(12)  # queue_blocks = 8: four blocks are dropped, the thread never waits
    deadline = time.monotonic() + 5.0
    # A block is counted when acquired and handed over after the AO is serviced: wait for the hand-over.
    while backend.counters.dropped_blocks < 4 and time.monotonic() < deadline:
        time.sleep(0.001)
    assert backend.counters.blocks == 12
    assert sum(notified.acquire(timeout=0) for _ in range(12)) == 8  # one notification per queued block
    assert backend.pump() == 8 and got == list(range(0, 400, 50))
    assert backend.counters.dropped_blocks == 4 and backend.stats()["dropped_blocks"] == 4
    assert backend.pump() == 0
    rig.free = True
    backend.close()


def test_thread_delivery_calls_on_block_from_the_producer() -> None:
    rig = FakeRig()
    seen: list[tuple[int, str]] = []
    done = threading.Event()

    def on_block(b: Any) -> None:
        seen.append((b.seq, threading.current_thread().name))
        if len(seen) == 3:
            done.set()

    backend = configured(rig, deliver="thread")
    backend.start(on_block)
    rig.step(3)
    assert done.wait(2.0)
    assert seen == [(0, "nidaqmx-producer"), (50, "nidaqmx-producer"), (100, "nidaqmx-producer")]
    rig.free = True
    backend.close()


# ---------------------------------------------------------------------------- the AO path
LIMITS = ActuatorLimits(stroke=0.04, velocity=0.5, acceleration=50.0, stop_time=0.5)


def _moving_plan() -> Any:
    t = np.arange(0, 3.0, 1 / FS)
    return plan_run(0.01 * np.sin(2 * np.pi * 2.0 * t), FS, LIMITS, ramp_in=0.2, ramp_out=0.2)


def _check_safe(z: np.ndarray) -> None:
    v, a = finite_differences(z, FS)
    assert np.max(np.abs(z)) <= LIMITS.stroke + 1e-9
    assert np.max(np.abs(v)) <= LIMITS.velocity + 1e-9
    assert np.max(np.abs(a)) <= LIMITS.acceleration + 1e-9


def test_commands_are_written_ahead_of_the_ai_and_held_at_rest() -> None:
    rig = FakeRig()
    backend = configured(rig)
    backend.start(lambda b: None)
    plan = _moving_plan()
    sent = 0
    for k in range(20):  # the actuator node's pacing: one block of commands per block of samples
        rig.step()
        block = backend.read_block(2.0)
        assert block is not None and block.seq == 50 * k
        for _ in range(50):
            backend.write(OutputSample(sent, float(plan.z[sent]), 0.5))
            sent += 1
    rig.step()
    assert backend.read_block(2.0) is not None
    z = rig.ao()[0] / 200.0
    lead = 150 + 50  # prefill + the block held before the first command arrived
    np.testing.assert_allclose(z[lead : lead + sent], plan.z[:sent], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rig.ao()[1, lead : lead + sent], 0.25)  # 0.5 A at 2 A/V
    s = backend.stats()
    assert s["commands"] == 1000 and s["command_gaps"] == 0 and s["ao_held_samples"] == 50
    assert s["ao_lead_samples"] == 150 and s["stroke_clamps"] == 0  # ao_lead_blocks = 3 and s["volt_clamps"] == 0
    rig.free = True
    backend.close()
    _check_safe(rig.ao()[0] / 200.0)


def test_commands_that_stop_arriving_while_moving_stop_the_actuator_smoothly() -> None:
    rig = FakeRig()
    errors: list[NidaqmxError] = []
    backend = configured(rig, on_error=errors.append)
    backend.start(lambda b: None)
    plan = _moving_plan()
    rig.step()
    assert backend.read_block(2.0) is not None
    for j in range(400):  # 0.4 s of commands, then nothing: the node hangs mid-run
        backend.write(OutputSample(j, float(plan.z[j]), 0.0))
    rig.free = True
    deadline = time.monotonic() + 5.0
    with pytest.raises(CommandUnderrun) as err:
        while time.monotonic() < deadline:
            backend.read_block(0.1)
    assert "stopped the actuator smoothly" in str(err.value) and err.value.kind == "command-underrun"
    assert errors == [err.value]  # reported once
    with pytest.raises(CommandUnderrun):
        backend.write(OutputSample(400, 0.0, 0.0))  # the actuator path sees it too
    backend.close()
    z = rig.ao()[0] / 200.0
    _check_safe(z)  # the backend's stop keeps every limit ...
    assert backend.counters.ao_stop_samples > 0
    v, _ = finite_differences(z, FS)
    assert abs(v[-1]) < 1e-9  # ... and ends at rest
    np.testing.assert_allclose(z[200:600], plan.z[:400], rtol=0, atol=1e-12)  # the commands it had, unchanged


def test_an_error_callback_that_raises_is_logged_and_the_node_is_still_woken(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """A broken ``on_error`` must not hide the error: it is logged, and ``notify`` still wakes
    the node, whose next call then raises the latched error."""
    rig = FakeRig()
    woken = threading.Event()

    def broken(err: NidaqmxError) -> None:
        raise RuntimeError("callback bug")

    backend = configured(rig, on_error=broken, notify=woken.set)
    backend.start(lambda b: None)
    plan = _moving_plan()
    rig.step()
    assert backend.read_block(2.0) is not None
    woken.clear()
    for j in range(400):
        backend.write(OutputSample(j, float(plan.z[j]), 0.0))
    rig.free = True
    with caplog.at_level("ERROR"):
        deadline = time.monotonic() + 5.0
        with pytest.raises(CommandUnderrun):
            while time.monotonic() < deadline:
                backend.read_block(0.1)
    assert woken.is_set()
    assert any("on_error callback raised" in r.getMessage() and r.exc_info for r in caplog.records)
    backend.close()


def test_stop_while_moving_brings_the_command_to_rest_before_stopping_the_tasks() -> None:
    rig = FakeRig()
    backend = configured(rig)
    backend.start(lambda b: None)
    plan = _moving_plan()
    rig.step()
    backend.read_block(2.0)
    for j in range(300):
        backend.write(OutputSample(j, float(plan.z[j]), 0.0))
    rig.step()
    backend.read_block(2.0)
    rig.free = True
    backend.stop()
    assert backend.error is None
    z = rig.ao()[0] / 200.0
    _check_safe(z)
    v, _ = finite_differences(z, FS)
    assert abs(v[-1]) < 1e-9 and backend.counters.ao_stop_samples > 0
    rig.tasks["fosusp_ao"].stop.assert_called_once_with()
    # The producer ended only after the AI had passed the last sample of the stop: it was played.
    assert backend.counters.blocks * 50 >= 150 + 50 + 300 + backend.counters.ao_stop_samples
    backend.close()


def test_the_buffer_sizes_are_set_and_the_values_read_back_are_used() -> None:
    rig = FakeRig()
    rig.coerce_buffer["fosusp_ao"] = 1000  # NI-DAQmx gives less than was asked
    backend = configured(rig)
    assert rig.buffer_requests["fosusp_ao"] == 4000 and rig.order == ["read actuator position"]  # nothing written
    s = backend.stats()
    assert s["ao_buffer_samples"] == 1000 and s["ai_buffer_samples"] == 12800
    backend.start(lambda b: None)
    plan = _moving_plan()
    for j in range(2000):  # two seconds of commands at once: more than the 1000-sample buffer holds
        backend.write(OutputSample(j, float(plan.z[j]), 0.0))
    for _ in range(35):  # 1.75 s: the commands last until 2.15 s
        rig.step()
        assert backend.read_block(2.0) is not None  # no write timeout: never more than the room
        assert rig.backlog() <= 1000
    z = rig.ao()[0] / 200.0
    np.testing.assert_allclose(z[150 : 150 + 2000], plan.z[:2000], rtol=0, atol=1e-12)  # all of them, in order
    rig.free = True
    backend.close()
    rig = FakeRig()
    rig.coerce_buffer["fosusp_ao"] = 600  # less than the lead, two blocks and a full-stroke lead-in ramp
    with pytest.raises(
        BenchFileError,
        match=r"the AO task: NI-DAQmx gives a buffer of 600 samples per channel, "
        r"fewer than the 753 it needs",
    ) as refused:
        configured(rig)
    assert refused.value.__cause__ is not refused.value  # an error of ours is raised as it is, not from itself
    rig = FakeRig()
    rig.coerce_buffer["fosusp_ai"] = 3000  # less than read_timeout (1 s = 3200 samples) plus two blocks
    with pytest.raises(
        BenchFileError,
        match=r"AI task fosusp_ai: NI-DAQmx gives a buffer of 3000 samples per "
        r"channel, fewer than the 3520 it needs: raise buffer_seconds",
    ):
        configured(rig)


# ---------------------------------------------------------------------------- errors
def test_a_buffer_overrun_ends_the_acquisition_once_with_a_clear_error() -> None:
    rig = FakeRig()
    errors: list[NidaqmxError] = []
    backend = configured(rig, on_error=errors.append)
    backend.start(lambda b: None)
    rig.fail_read = DaqReadError(
        "The application is not able to keep up with the hardware acquisition.\nIncreasing the buffer size...",
        -200279,
        0,
    )
    rig.step()
    with pytest.raises(BufferOverrun) as err:
        backend.read_block(2.0)
    assert err.value.daqmx_code == -200279 and err.value.kind == "buffer-overrun"
    assert "\n" not in str(err.value) and "-200279" in str(err.value)
    with pytest.raises(BufferOverrun):
        backend.pump()  # raised again, not logged in a loop: the thread has ended
    assert len(errors) == 1
    # The producer thread ends after it has latched the error (a deadline, not a fixed sleep).
    for t in [t for t in threading.enumerate() if t.name == "nidaqmx-producer"]:
        t.join(timeout=5.0)
    assert not any(t.name == "nidaqmx-producer" and t.is_alive() for t in threading.enumerate())
    backend.close()


def test_an_ao_underflow_maps_to_output_underflow() -> None:
    rig = FakeRig()
    backend = configured(rig)
    backend.start(lambda b: None)
    rig.fail_write_after = 1
    rig.step()
    with pytest.raises(OutputUnderflow) as err:
        backend.read_block(2.0)
    assert err.value.daqmx_code == -200290 and "AO underflow" in str(err.value)
    backend.close()


def test_a_read_timeout_maps_to_read_timeout() -> None:
    import yaml

    d = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    d["read_timeout"] = 0.2
    rig = FakeRig()
    backend = configured(rig, d)
    backend.start(lambda b: None)  # the clock never ticks: no block within read_timeout
    with pytest.raises(ReadTimeout) as err:
        backend.read_block(2.0)
    assert err.value.daqmx_code == -200284
    backend.close()


@pytest.mark.parametrize(
    ("error", "kind"),
    [
        (DaqNotFoundError("Could not find an installation of NI-DAQmx."), DriverMissing),
        (
            DaqFunctionNotSupportedError("The NI-DAQmx function DAQmxGetX is not supported in this version."),
            DriverTooOld,
        ),
        (DaqError("Device identifier is invalid.\nDevice Specified: cDAQ9Mod1", -200220), DeviceNotFound),
        (DaqError("Device cannot be accessed.", -201003), DeviceNotFound),
        (DaqReadError("Attempted to read samples that are no longer available.", -200279, 12), BufferOverrun),
        (DaqWriteError("Output FIFO underflow.", -200621, 0), OutputUnderflow),
        (DaqWriteError("DAC conversion attempted before data was available.", -200018, 0), OutputUnderflow),
        (DaqError("Some other problem.", -200077), NidaqmxError),
    ],
)
def test_nidaqmx_errors_map_to_one_line_backend_errors(error: Exception, kind: type[NidaqmxError]) -> None:
    e = translate_error(error, "testing")
    assert type(e) is kind and "\n" not in str(e) and "while testing" in str(e)
    assert e.__cause__ is error  # the driver's own error stays behind the one line
    assert translate_error(e, "again") is e and e.__cause__ is error  # translated once, cause kept


# Each code with a kind of its own, and a word of what to do in its message.
OWN_KINDS = [
    (DaqReadError("Onboard device memory overflow. Because of system and/or bus-bandwidth limitations...", -200283, 0),
     IntermediateOverrun, "intermediate-overrun", "could not keep up"),
    (DaqWriteError("The generation has stopped to prevent the intermediate buffer regeneration of old samples...",
                   -200291, 0), IntermediateUnderflow, "ao-intermediate-underflow", "raise ao_lead_blocks"),
    (DaqWriteError("Samples can not yet be written: the buffer is full.", -200292, 0), WriteTimeout, "write-timeout",
     "start trigger never fired"),
    (DaqError("The network device is not reserved by this host.", -201388), ChassisNotReserved,
     "chassis-not-reserved", "the preflight (fosusp up --hw) reserves it"),
    (DaqError("The network device is reserved by another host.", -201420), ReservedByAnotherHost,
     "reserved-by-another-host", "release it on that host"),
    (DaqError("The network connection to the device was lost.", -201390), ConnectionLost, "connection-lost",
     "check its power, Ethernet link"),
    (DaqError("The specified resource is reserved.", -50103), ResourceReserved, "resource-reserved",
     "close the other user"),
]  # fmt: skip


@pytest.mark.parametrize(("error", "cls", "kind", "todo"), OWN_KINDS)
def test_the_intermediate_buffer_write_timeout_and_network_codes_have_kinds_of_their_own(
    error: Exception, cls: type[NidaqmxError], kind: str, todo: str
) -> None:
    e = translate_error(error, "testing")
    assert type(e) is cls and e.kind == kind and e.daqmx_code == getattr(error, "error_code", None)
    assert "\n" not in str(e) and "while testing" in str(e) and todo in str(e)
    assert len({k for _, _, k, _ in OWN_KINDS}) == len(OWN_KINDS)  # one kind per code
    network = cls in (ChassisNotReserved, ReservedByAnotherHost, ConnectionLost, ResourceReserved)
    assert isinstance(e, HardwareUnavailable) == network  # fosusp up --hw exits 2 on those


def test_driver_missing_device_missing_and_bad_files_fail_configure_cleanly() -> None:
    rig = FakeRig()
    rig.system_cls.local.side_effect = DaqNotFoundError("Could not find an installation of NI-DAQmx.")
    with pytest.raises(DriverMissing, match="Could not find an installation of NI-DAQmx"):
        NidaqmxBackend(BENCH, api=rig.api).open()
    devices = [d for d in bench_devices() if d.name != "cDAQ1Mod3"]
    rig = FakeRig(devices)
    backend = NidaqmxBackend(BENCH, api=rig.api)
    backend.open()
    with pytest.raises(DeviceNotFound, match=r"slot 3: module cDAQ1Mod3 \(NI 9263\) not found"):
        backend.configure(DaqConfig(FS, CHANNELS))
    rig.task_cls.assert_not_called()  # nothing is created for a bench that is not there
    rig = FakeRig()
    task = autospec_task()
    task.ai_channels.add_ai_accel_chan.side_effect = DaqError("Device identifier is invalid.", -200220)
    rig.use_task("fosusp_ai", task)
    backend = NidaqmxBackend(BENCH, api=rig.api)
    backend.open()
    with pytest.raises(DeviceNotFound, match="-200220"):
        backend.configure(DaqConfig(FS, CHANNELS))
    task.close.assert_called_once_with()  # what was created is released
    with pytest.raises(BenchFileError, match="rate_hz = 500 Hz of the node is not the bench file's rate_hz = 1000 Hz"):
        configured_rate(500.0)
    with pytest.raises(BenchFileError, match="cannot be read"):
        load_bench(ROOT / "config" / "no_such_bench.yaml")
    assert INPUT_CHANNELS == CHANNELS


@pytest.mark.parametrize(
    ("edit", "line"),
    [
        (("rate_hz: 1000.0", "rate_hz: -1000.0"), "rate_hz = -1000.0 is not allowed: must be > 0 Hz"),
        (("block_size: 50", "block_size: 0"), "block_size = 0 is not allowed"),
    ],
)
def test_a_bad_value_of_a_bench_file_is_refused_at_its_line(tmp_path: Path, edit: tuple[str, str], line: str) -> None:
    text = BENCH.read_text(encoding="utf-8")
    assert edit[0] in text
    bench = tmp_path / "bench.yaml"
    bench.write_text(text.replace(edit[0], edit[1], 1), encoding="utf-8")
    at = 1 + text[: text.index(edit[0])].count("\n")
    with pytest.raises(BenchFileError) as err:
        load_bench(bench)
    assert str(err.value).startswith(f"{bench}:{at}: {line}"), err.value


def configured_rate(rate: float) -> None:
    rig = FakeRig()
    backend = NidaqmxBackend(BENCH, api=rig.api)
    backend.open()
    backend.configure(DaqConfig(rate, CHANNELS))


@pytest.mark.solo
def test_the_real_nidaqmx_reports_the_missing_driver_at_open() -> None:
    t0 = time.perf_counter()
    with pytest.raises(DriverMissing, match="Could not find an installation of NI-DAQmx"):
        NidaqmxBackend(BENCH).open()
    assert time.perf_counter() - t0 < 5.0


# ---------------------------------------------------------------------------- preflight
@pytest.mark.solo
def test_preflight_on_this_machine_reports_the_missing_driver_within_5_s() -> None:
    t0 = time.perf_counter()
    with pytest.raises(DriverMissing) as err:
        preflight(BENCH)  # real nidaqmx, no mocks
    assert time.perf_counter() - t0 < 5.0
    assert "Could not find an installation of NI-DAQmx" in str(err.value) and err.value.kind == "driver-missing"
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "bench_nodes.backends.nidaqmx_preflight", str(BENCH)],
        check=False,
        capture_output=True,
        text=True,
        timeout=30,
        cwd=ROOT,
    )
    assert time.perf_counter() - t0 < 5.0
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("hardware preflight failed [driver-missing]: ")
    assert "Could not find an installation of NI-DAQmx" in proc.stderr and proc.stderr.count("\n") == 1


def test_preflight_with_autospecced_devices_reports_what_it_found() -> None:
    rig = FakeRig()
    report = preflight(BENCH, api=rig.api)
    assert report.driver_version == "2025.3.0" and (report.chassis, report.chassis_product) == ("cDAQ1", "cDAQ-9188")
    assert [(m.slot, m.device, m.product) for m in report.modules] == [
        (1, "cDAQ1Mod1", "NI 9234"),
        (2, "cDAQ1Mod2", "NI 9215"),
        (3, "cDAQ1Mod3", "NI 9263"),
    ]
    assert report.channels == (
        "cDAQ1Mod1/ai0",
        "cDAQ1Mod2/ai0",
        "cDAQ1Mod2/ai1",
        "cDAQ1Mod2/ai2",
        "cDAQ1Mod3/ao0",
        "cDAQ1Mod3/ao1",
    )
    text = str(report)
    # NI-DAQmx gives the serial number as an int; it is printed in hex, as on the module's label.
    assert "NI-DAQmx driver: 2025.3.0" in text and "slot 2: cDAQ1Mod2 NI 9215 (serial 01ABCDEF)" in text
    rig.task_cls.assert_not_called()  # the preflight creates no task


def test_preflight_reserves_the_network_chassis_and_says_so() -> None:
    rig = FakeRig()
    chassis = rig.devices[0]
    report = preflight(BENCH, api=rig.api)
    chassis.reserve_network_device.assert_called_once_with(override_reservation=False)  # never another host's
    assert report.reservation == "reserved for this host"
    assert "chassis: cDAQ1 (cDAQ-9188): reserved for this host" in str(report).splitlines()
    for module in rig.devices[1:]:
        module.reserve_network_device.assert_not_called()  # modules go with their chassis


@pytest.mark.parametrize(
    ("code", "kind", "todo"),
    [
        (-201420, "reserved-by-another-host", "fosusp never overrides it"),
        (-201390, "connection-lost", "ping it"),
    ],
)
def test_preflight_reports_another_hosts_reservation_and_a_lost_connection(
    code: int, kind: str, todo: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    rig = FakeRig()
    rig.devices[0].reserve_network_device.side_effect = DaqError("Network device problem.", code)
    with pytest.raises(HardwareUnavailable) as err:
        preflight(BENCH, api=rig.api)
    assert err.value.kind == kind and "reserving the chassis cDAQ1 for this host" in str(err.value)
    assert todo in str(err.value) and str(code) in str(err.value)
    monkeypatch.setattr(preflight_module, "real_api", lambda: rig.api)  # the command line, on the autospecs
    assert preflight_main([str(BENCH)]) == 2
    assert capsys.readouterr().err.startswith(f"hardware preflight failed [{kind}]: ")


def test_a_simulated_chassis_is_not_reserved_and_configure_reserves_a_real_one() -> None:
    rig = FakeRig()
    rig.devices[0].is_simulated = True
    report = preflight(BENCH, api=rig.api)
    rig.devices[0].reserve_network_device.assert_not_called()
    assert report.reservation == "simulated chassis, nothing to reserve"
    rig = FakeRig()
    backend = configured(rig)  # a daq_node started without the preflight
    rig.devices[0].reserve_network_device.assert_called_once_with(override_reservation=False)
    assert backend.reservation == "reserved for this host"
    backend.close()
    rig = FakeRig()
    rig.devices[0].reserve_network_device.side_effect = DaqError("Reserved by another host.", -201420)
    with pytest.raises(ReservedByAnotherHost):
        configured(rig)
    rig.task_cls.assert_not_called()  # no task on a chassis this host does not hold


def test_preflight_lists_everything_missing_in_one_line() -> None:
    devices = bench_devices()
    devices = [
        devices[0],
        autospec_device("cDAQ1Mod1", "NI 9239", 1, ai=4),
        autospec_device("cDAQ1Mod2", "NI 9215", 4, ai=4),
    ]
    rig = FakeRig(devices)
    with pytest.raises(DeviceNotFound) as err:
        preflight(BENCH, api=rig.api)
    msg = str(err.value)
    assert "\n" not in msg
    assert "slot 1: cDAQ1Mod1 is a NI 9239, the bench file says NI 9234" in msg
    assert "cDAQ1Mod2 (NI 9215) is in slot 4, the bench file says slot 2" in msg
    assert "slot 3: module cDAQ1Mod3 (NI 9263) not found" in msg
    assert "NI-DAQmx sees: cDAQ1 (cDAQ-9188), cDAQ1Mod1 (NI 9239), cDAQ1Mod2 (NI 9215)" in msg
    rig = FakeRig([])
    with pytest.raises(DeviceNotFound, match=r"chassis cDAQ1 \(cDAQ-9188\) not found.*NI-DAQmx sees: no devices"):
        preflight(BENCH, api=rig.api)


def test_a_start_failure_is_reported_and_a_restart_begins_a_new_run() -> None:
    rig = FakeRig()
    backend = configured(rig)
    ao_starts = rig.tasks["fosusp_ao"].start.side_effect  # the fake AO's clock runs from its start
    rig.tasks["fosusp_ao"].start.side_effect = DaqError("Device cannot be accessed.", -201003)
    with pytest.raises(DeviceNotFound, match="while starting the tasks"):
        backend.start(lambda b: None)
    rig.tasks["fosusp_ai"].start.assert_not_called()  # the master never started
    rig.tasks["fosusp_ao"].start.side_effect = ao_starts
    backend.start(lambda b: None)  # deactivate -> activate: a new run, sequence numbers from 0
    rig.step(2)
    assert [backend.read_block(2.0).seq for _ in range(2)] == [0, 50]  # type: ignore[union-attr]
    rig.free = True
    backend.stop()
    while backend.read_block(0.5) is not None:  # what was queued, then the end: None, no error
        continue
    rig.free = False
    backend.start(lambda b: None)
    rig.step()
    block = backend.read_block(2.0)
    assert block is not None and block.seq == 0
    rig.free = True
    backend.close()
    assert rig.task_cls.call_count == 3  # the tasks were configured once and reused (and the position read once)
