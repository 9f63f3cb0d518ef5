"""The bench file's emulation parts: declared loop delay, drive, port inputs, the HWTSP section, the loop logic."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest
from bench_examples import EMULATION, PORTS, shipped  # tests/bench_examples.py
from fosusp_core.emulation_config import DEFAULT_DRIVE_BANDWIDTH, HWTSP_DEVICES, EmulationConfig
from fosusp_core.emulation_io import (
    LoopDelay,
    LoopState,
    declared_loop_delay,
    loop_start,
    loop_step,
)
from fosusp_core.errors import ParameterError, UnknownKeyError
from fosusp_core.lab_bench import INPUT_CHANNELS, PORT_INPUTS, bench_from_mapping

RESAMPLE_DELAY = 10e-3  # the 3200 -> 1000 Hz resampler: 10 output samples (config/bench_cdaq9188.yaml)
DIFFERENCE_DELAY = 0.5 / 3200.0  # half a sample of the backward difference at the acquisition rate


def _refused(data: dict[str, Any], error: type[Exception] = ParameterError) -> str:
    with pytest.raises(error) as err:
        bench_from_mapping(data, source="bench.yaml")
    msg = str(err.value)
    assert "\n" not in msg and "bench.yaml" in msg  # one line, naming the file
    return msg


def _emulation(**changes: Any) -> dict[str, Any]:
    d = shipped(*EMULATION)
    for key, value in changes.items():
        if isinstance(value, dict):
            d["emulation"][key].update(value)
        else:
            d["emulation"][key] = value
    return d


def _config(**changes: Any) -> EmulationConfig:
    em = bench_from_mapping(_emulation(**changes)).emulation
    assert em is not None
    return em


# ---------------------------------------------------------------------------- declared loop delay
def test_the_shipped_cdaq_file_declares_150_ms_of_ao_lead_plus_the_velocity_acquisition() -> None:
    b = bench_from_mapping(shipped(), source="bench_cdaq9188.yaml")
    assert b.emulation is None and b.drive_bandwidth == DEFAULT_DRIVE_BANDWIDTH == 2000.0
    d = declared_loop_delay(b)
    assert d.path == "cdaq-buffered"
    assert d.ao_lead == pytest.approx(0.150, abs=1e-15)  # 3 blocks x 50 samples at 1000 Hz
    assert d.sample_period == 1e-3 and d.drive_bandwidth == 2000.0
    assert d.input_delay == pytest.approx(RESAMPLE_DELAY + DIFFERENCE_DELAY, abs=1e-15)
    assert d.total == pytest.approx(0.150 + RESAMPLE_DELAY + DIFFERENCE_DELAY, abs=1e-15)
    assert d.describe() == (
        "cDAQ buffered AO: 160.2 ms transport (AO lead 150.0 ms = 3 blocks x 50 samples at 1000 Hz; "
        "velocity acquisition 10.2 ms: resampling 3200 -> 1000 Hz 10.00 ms, backward difference of "
        "working_space 0.16 ms), drive current loop 2000 Hz"
    )


def test_a_velocity_read_at_the_bench_rate_declares_the_ao_lead_alone() -> None:
    d = shipped()
    d["acquisition"]["mode"] = "split"  # the NI 9215 in its own 1 kHz task: no resampling
    split = declared_loop_delay(bench_from_mapping(d))
    assert split.input_delay == pytest.approx(0.5e-3) and split.total == pytest.approx(0.1505)
    d["inputs"]["relative_velocity"] = {
        "kind": "voltage", "slot": 2, "channel": 3, "scale": {"slope": 0.1}, "min": -1.0, "max": 1.0
    }  # fmt: skip
    measured = declared_loop_delay(bench_from_mapping(d))
    assert measured.input_delay == 0.0 and measured.total == pytest.approx(0.150, abs=1e-15)
    assert "velocity acquisition" not in measured.describe()
    d["ao_lead_blocks"], d["block_size"], d["buffer_seconds"] = 2, 10, 1.0
    assert declared_loop_delay(bench_from_mapping(d)).total == pytest.approx(0.020, abs=1e-15)


def test_an_emulation_section_declares_one_sample_and_its_drive_bandwidth() -> None:
    d = shipped(*EMULATION)
    d["drive"] = {"bandwidth": 1500.0}
    d["emulation"]["rate_hz"] = 2000.0
    b = bench_from_mapping(d, source="bench.yaml")
    delay = declared_loop_delay(b)
    assert delay.path == "hw-timed-single-point"
    assert (delay.sample_period, delay.ao_lead, delay.input_delay, delay.total) == (5e-4, 5e-4, 0.0, 5e-4)
    assert delay.drive_bandwidth == 1500.0
    assert delay.describe() == (
        "HW-timed single point: 0.5 ms transport (one sample at 2000 Hz on Dev1, PCIe-6343), drive current loop 1500 Hz"
    )


def test_loop_delay_parts_are_checked_and_keyword_only() -> None:
    ok = LoopDelay(path="cdaq-buffered", sample_period=1e-3, ao_lead=0.05, drive_bandwidth=800.0)
    assert ok.total == 0.05 and ok.input_delay == 0.0 and ok.describe().startswith("cDAQ buffered AO: 50.0 ms")
    for bad, name in (
        ({"path": "ethercat"}, "loop delay path"),
        ({"sample_period": 0.0}, "loop delay sample_period"),
        ({"ao_lead": -1e-3}, "loop delay ao_lead"),
        ({"input_delay": math.nan}, "loop delay input_delay"),
        ({"drive_bandwidth": 0.0}, "loop delay drive_bandwidth"),
    ):
        with pytest.raises(ParameterError) as err:
            dataclasses.replace(ok, **bad)
        assert err.value.name == name
    with pytest.raises(TypeError):
        LoopDelay("cdaq-buffered", 1e-3, 0.05, 800.0)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        ok.ao_lead = 0.0  # type: ignore[misc]


# ---------------------------------------------------------------------------- drive
def test_the_drive_bandwidth_is_read_and_checked() -> None:
    d = shipped()
    d["drive"] = {"bandwidth": 750.0}
    assert bench_from_mapping(d).drive_bandwidth == 750.0
    del d["drive"]
    assert bench_from_mapping(d).drive_bandwidth == 2000.0
    for value, written in ((0.0, "0.0"), (-10.0, "-10.0"), (2e6, "2000000.0"), ("fast", "'fast'"), (True, "true")):
        d["drive"] = {"bandwidth": value}
        msg = _refused(d)
        assert f"drive.bandwidth = {written} is not allowed" in msg and "Hz" in msg
    d["drive"] = {"bandwidth": 1000.0, "poles": 2}
    msg = _refused(d, UnknownKeyError)
    assert "'poles'" in msg and "bench.yaml: drive" in msg and "bandwidth" in msg
    d["drive"] = 2000.0
    assert "drive = 'float' is not allowed: must be a mapping" in _refused(d)


# ---------------------------------------------------------------------------- port inputs
def test_the_commented_port_inputs_of_the_shipped_file_parse_into_the_ai_task() -> None:
    b = bench_from_mapping(shipped(*PORTS), source="bench.yaml")
    assert tuple(b.inputs) == INPUT_CHANNELS + PORT_INPUTS
    v, i = b.inputs["port_voltage"], b.inputs["port_current"]
    assert (v.kind, v.physical, v.min_value, v.max_value) == ("voltage", "cDAQ1Mod4/ai0", -40.0, 40.0)
    assert v.scale is not None and (v.scale.slope, v.scale.units) == (4.0, "V")
    assert (i.physical, i.scale.units if i.scale else "") == ("cDAQ1Mod4/ai1", "A")
    (task,) = b.ai_tasks
    assert task.channels[-2:] == PORT_INPUTS and task.physical[-2:] == ("cDAQ1Mod4/ai0", "cDAQ1Mod4/ai1")
    d = shipped(*PORTS)
    d["acquisition"]["mode"] = "split"
    master, slave = bench_from_mapping(d).ai_tasks
    assert master.channels[-2:] == PORT_INPUTS and not set(PORT_INPUTS) & set(slave.channels)
    del d["inputs"]["port_current"]
    assert "port_current" not in bench_from_mapping(d).inputs  # either alone


def test_port_inputs_are_voltage_channels_checked_like_the_others() -> None:
    d = shipped(*PORTS)
    d["inputs"]["port_voltage"]["kind"] = "accel"
    assert "inputs.port_voltage.kind = 'accel' is not allowed: must be one of voltage" in _refused(d)
    d = shipped(*PORTS)
    d["inputs"]["port_current"] = {"derive": "working_space"}
    assert "inputs.port_current.derive = 'working_space'" in _refused(d)
    d = shipped(*PORTS)
    d["inputs"]["port_voltage"]["max"] = 50.0  # 12.5 V at the NI 9215 through the 4:1 divider
    msg = _refused(d)
    assert "inputs.port_voltage.max = 50.0" in msg and "±10 V" in msg and "12.5 V" in msg
    d = shipped(*PORTS)
    d["inputs"]["port_current"]["channel"] = 0  # port_voltage's channel
    msg = _refused(d)
    assert "inputs.port_current = 'cDAQ1Mod4/ai0'" in msg and "port_voltage has it" in msg
    d = shipped(*PORTS)
    d["inputs"]["port_voltage"]["slot"] = 3
    assert "an analogue input module (NI 9263 in slot 3 is AO)" in _refused(d)
    d = shipped(*PORTS)
    d["inputs"]["port_power"] = d["inputs"]["port_current"]
    msg = _refused(d, UnknownKeyError)
    assert "'port_power'" in msg and "port_voltage" in msg and "port_current" in msg


# ---------------------------------------------------------------------------- the emulation section
def test_the_commented_emulation_section_of_the_shipped_file_parses() -> None:
    em = _config()
    assert (em.device, em.product, em.rate_hz, em.late_limit, em.sample_period) == (
        "Dev1", "PCIe-6343", 1000.0, 3, 1e-3
    )  # fmt: skip
    v, c = em.velocity, em.current
    assert (v.physical, v.terminal, v.scale.slope, v.scale.units, v.min_value, v.max_value) == (
        "Dev1/ai0", "diff", 0.1, "m/s", -1.0, 1.0
    )  # fmt: skip
    assert (c.physical, c.scale.amps_per_volt, c.limit, c.range_v, c.rest_volts) == ("Dev1/ao0", 2.0, 10.0, 10.0, 0.0)
    assert c.volts(3.0) == 1.5
    assert "PCIe-6343" in HWTSP_DEVICES


@pytest.mark.parametrize(
    ("product", "why"),
    [
        (
            "NI 9215",
            "a cDAQ-9188 (Ethernet) chassis times its output only buffered: no hardware-timed single point",
        ),
        (
            "cDAQ-9188",
            "a cDAQ-9188 (Ethernet) chassis times its output only buffered: no hardware-timed single point",
        ),
        ("USB-6343", "USB devices have no hardware-timed single-point mode"),
        ("PCIe-9999", "not a known device with hardware-timed single-point sampling"),
    ],
)
def test_a_device_without_hwtsp_is_refused_with_the_reason(product: str, why: str) -> None:
    msg = _refused(_emulation(product=product))
    assert f"bench.yaml: emulation.product = {product!r} is not allowed" in msg
    assert why in msg and "PCIe-6321, PCIe-6323, PCIe-6343, PCIe-6363, PXIe-6363" in msg


@pytest.mark.parametrize(
    ("changes", "what", "allowed"),
    [
        ({"device": "cDAQ1Mod2"}, "device = 'cDAQ1Mod2'", "the name of the PCIe-6343, not one the cDAQ uses"),
        ({"device": ""}, "device = ''", "a non-empty string"),
        ({"rate_hz": 0.0}, "rate_hz = 0.0", "> 0 Hz"),
        ({"rate_hz": 6e5}, "rate_hz = 600000.0", "<= 500000 Hz"),
        ({"late_limit": 0}, "late_limit = 0", "an integer >= 1 and <= 100"),
        ({"late_limit": 101}, "late_limit = 101", "an integer >= 1 and <= 100"),
        ({"late_limit": 2.5}, "late_limit = 2.5", "an integer >= 1 and <= 100"),
        ({"velocity": {"channel": 32}}, "velocity.channel = 32", "an integer >= 0 and <= 31"),
        ({"velocity": {"terminal": "pseudo"}}, "velocity.terminal = 'pseudo'", "one of default, diff, rse, nrse"),
        ({"velocity": {"scale": {"slope": 0.0}}}, "velocity.scale.slope = 0.0", "a finite non-zero number m/s per V"),
        ({"velocity": {"max": 1.5}}, "velocity.max = 1.5", "a velocity the PCIe-6343 (±10 V) can read"),
        ({"velocity": {"min": 1.0}}, "velocity.max = 1.0", "> min = 1 m/s"),
        ({"current": {"channel": 4}}, "current.channel = 4", "an integer >= 0 and <= 3"),
        ({"current": {"scale": 0.0}}, "current.scale = 0.0", "a finite non-zero number A/V"),
        ({"current": {"limit": 25.0}}, "current.limit = 25.0", "<= 20 A: at 2 A/V and offset 0 V it needs 12.5 V"),
        ({"current": {"limit": 0.0}}, "current.limit = 0.0", "> 0 A"),
    ],
)
def test_emulation_values_are_refused_with_key_value_and_what_is_allowed(
    changes: dict[str, Any], what: str, allowed: str
) -> None:
    assert f"bench.yaml: emulation.{what} is not allowed: must be {allowed}" in _refused(_emulation(**changes))


def test_emulation_keys_are_checked_at_every_level() -> None:
    for where, key in (("", "watchdog"), ("velocity", "gain"), ("current", "polarity")):
        d = shipped(*EMULATION)
        (d["emulation"][where] if where else d["emulation"])[key] = 1
        msg = _refused(d, UnknownKeyError)
        assert repr(key) in msg and f"bench.yaml: emulation{'.' + where if where else ''}" in msg
    d = shipped(*EMULATION)
    d["emulation"]["velocity"]["scale"]["offset"] = 0.0
    assert "intercept, slope" in _refused(d, UnknownKeyError)
    d = shipped(*EMULATION)
    del d["emulation"]["late_limit"]
    assert "emulation.late_limit = null is not allowed: must be given (this key is required)" in _refused(d)


# ---------------------------------------------------------------------------- the loop's logic
def _run(config: EmulationConfig, late: list[bool], currents: list[float]) -> tuple[list[Any], LoopState]:
    state, out = loop_start(), []
    for flag, i in zip(late, currents, strict=True):
        cmd, new = loop_step(config, state, late=flag, current=i)
        assert new is not state  # a new state each step, the old one untouched
        out.append(cmd)
        state = new
    return out, state


def test_late_samples_in_a_row_fault_at_late_limit_and_the_fault_latches() -> None:
    cfg = _config(late_limit=3)
    late = [False, True, True, False, True, True, True, False, False]
    cmds, state = _run(cfg, late, [2.0] * len(late))
    assert [c.volts for c in cmds] == [1.0] * 6 + [0.0] * 3  # 2 A at 2 A/V, then 0 A
    assert [bool(c.fault) for c in cmds] == [False] * 6 + [True] * 3
    assert "3 late samples in a row at 1000 Hz (late_limit = 3)" in cmds[6].fault
    assert (state.samples, state.late, state.longest, state.fault) == (9, 5, 3, "late")
    assert state.consecutive == 3  # counting stops once faulted


def test_late_limit_one_faults_at_the_first_late_sample() -> None:
    cmds, state = _run(_config(late_limit=1), [False, True], [1.0, 1.0])
    assert cmds[0].fault == "" and cmds[1].fault and cmds[1].current == 0.0 and state.late == 1


def test_the_current_is_limited_and_a_non_finite_one_faults() -> None:
    d = _emulation(current={"scale": 4.0, "offset": -0.5, "limit": 6.0})
    cfg = bench_from_mapping(d).emulation
    assert cfg is not None
    cmds, state = _run(cfg, [False] * 4, [8.0, -7.0, 2.0, math.inf])
    assert [c.current for c in cmds] == [6.0, -6.0, 2.0, 0.0]
    assert [c.volts for c in cmds] == [1.0, -2.0, 0.0, -0.5]  # -0.5 V is 0 A
    assert state.clamps == 2 and state.fault == "nonfinite" and "non-finite current (inf A)" in cmds[3].fault
    after, _ = loop_step(cfg, state, late=False, current=1.0)
    assert (after.current, after.volts, after.fault) == (0.0, -0.5, cmds[3].fault)
