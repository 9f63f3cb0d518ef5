"""The bench file: checked against the real module types, one clear line per refusal."""

from __future__ import annotations

import copy
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
import yaml
from fosusp_core.errors import ParameterError, UnknownKeyError
from fosusp_core.lab_bench import INPUT_CHANNELS, MODULES, bench_from_mapping

BENCH = Path(__file__).resolve().parents[2] / "config" / "bench_cdaq9188.yaml"


def _sample() -> dict[str, Any]:
    return yaml.safe_load(BENCH.read_text(encoding="utf-8"))


def _refused(data: dict[str, Any], error: type[Exception] = ParameterError) -> str:
    with pytest.raises(error) as err:
        bench_from_mapping(data, source="bench.yaml")
    msg = str(err.value)
    assert "\n" not in msg  # one line
    assert "bench.yaml" in msg  # naming the file
    return msg


def test_the_sample_bench_file_plans_one_resampled_ai_task_and_the_ao() -> None:
    b = bench_from_mapping(_sample(), source="bench_cdaq9188.yaml")
    assert (b.chassis_name, b.chassis.product, b.chassis.slots) == ("cDAQ1", "cDAQ-9188", 8)
    assert [(m.slot, m.product, m.device) for m in b.modules] == [
        (1, "NI 9234", "cDAQ1Mod1"),
        (2, "NI 9215", "cDAQ1Mod2"),
        (3, "NI 9263", "cDAQ1Mod3"),
    ]
    (task,) = b.ai_tasks
    assert task.role == "master" and task.rate == Fraction(3200) and task.resample == (5, 16)
    assert task.channels == ("body_acc", "working_space", "tyre_load", "actuator_disp")
    assert task.physical == ("cDAQ1Mod1/ai0", "cDAQ1Mod2/ai0", "cDAQ1Mod2/ai1", "cDAQ1Mod2/ai2")
    assert task.derived == (("relative_velocity", "working_space"),)
    assert task.raw_block == 160 and b.block_size == 50
    assert task.input_delay == pytest.approx(38.4 / 3200 + 3.2e-6)
    acc = b.inputs["body_acc"]
    assert (acc.kind, acc.sensitivity, acc.excitation, acc.min_value, acc.max_value) == (
        "accel",
        100.0,
        0.002,
        -200.0,
        200.0,
    )
    ws = b.inputs["working_space"]
    assert ws.scale is not None and (ws.scale.name, ws.scale.slope, ws.scale.units) == (
        "fosusp_working_space",
        0.005,
        "m",
    )
    assert b.outputs["displacement"].physical == "cDAQ1Mod3/ao0" and b.outputs["current"].physical == "cDAQ1Mod3/ao1"
    assert b.output.displacement.volts_per_metre == 200.0 and b.limits.stroke == 0.04
    assert b.buffer_samples(3200.0) == 12800 and b.ao_lead_blocks == 3
    assert tuple(b.inputs) == INPUT_CHANNELS


def test_split_mode_puts_the_sar_module_in_its_own_bench_rate_task() -> None:
    d = _sample()
    d["acquisition"]["mode"] = "split"
    master, slave = bench_from_mapping(d).ai_tasks
    assert (master.role, master.rate, master.resample, master.raw_block) == ("master", Fraction(1000), None, 50)
    assert master.channels == ("working_space", "tyre_load", "actuator_disp")
    assert master.derived == (("relative_velocity", "working_space"),)
    assert (slave.role, slave.rate, slave.resample, slave.raw_block) == ("slave", Fraction(3200), (5, 16), 160)
    assert slave.channels == ("body_acc",) and slave.derived == ()


def test_an_ni_9234_at_1_khz_is_refused_with_the_rates_it_can_run() -> None:
    d = _sample()
    d["acquisition"] = {"mode": "direct"}
    msg = _refused(d)
    assert "body_acc (NI 9234 in slot 1) = 1000.0 is not allowed" in msg
    assert "51200/n Hz for n = 1..31: 51200, 25600, 17066.7" in msg and "1651.61 Hz" in msg
    assert "nearest: 1651.61 Hz, n = 31" in msg
    d = _sample()
    d["acquisition"]["rate_hz"] = 3000.0
    msg = _refused(d)
    assert (
        "acquisition.rate_hz for body_acc (NI 9234 in slot 1) = 3000.0" in msg and "nearest: 3011.76 Hz, n = 17" in msg
    )


def test_a_legal_rate_that_does_not_frame_whole_blocks_is_refused() -> None:
    d = _sample()
    d["block_size"] = 7  # 7 samples at 1 kHz = 22.4 samples at 3.2 kHz
    msg = _refused(d)
    assert "22.4" in msg and "multiple of 5" in msg


@pytest.mark.parametrize(
    ("edit", "expect", "error"),
    [
        (lambda d: d["modules"][1].update(product="NI 9999"), "product = 'NI 9999'", ParameterError),
        (
            lambda d: d["inputs"].pop("tyre_load"),
            "inputs.tyre_load = null is not allowed: must be given (this key is required)",
            ParameterError,
        ),
        (
            lambda d: d["inputs"]["tyre_load"]["scale"].update(slope=0.0),
            "inputs.tyre_load.scale.slope = 0.0",
            ParameterError,
        ),
        (lambda d: d.update(sample_rate=1000.0), "unknown key 'sample_rate'", UnknownKeyError),
        (lambda d: d["inputs"]["body_acc"].update(sensitivty=100.0), "unknown key 'sensitivty'", UnknownKeyError),
        (lambda d: d["inputs"].update(wheel_acc={}), "unknown key 'wheel_acc'", UnknownKeyError),
        (lambda d: d["chassis"].update(product="cDAQ-9178"), "a known chassis: cDAQ-9188", ParameterError),
        (lambda d: d["modules"][1].update(slot=1), "a slot no other module is in", ParameterError),
        (lambda d: d["modules"][0].update(slot=9), "an integer >= 1 and <= 8", ParameterError),
        (lambda d: d["inputs"]["tyre_load"].update(channel=4), "an integer >= 0 and <= 3", ParameterError),
        (
            lambda d: d["inputs"]["tyre_load"].update(slot=3),
            "an analogue input module (NI 9263 in slot 3 is AO)",
            ParameterError,
        ),
        (lambda d: d["inputs"]["tyre_load"].update(slot=5), "a slot listed under modules: 1, 2, 3", ParameterError),
        (
            lambda d: d["inputs"]["tyre_load"].update(channel=0),
            "no other channel uses (working_space has it)",
            ParameterError,
        ),
        (lambda d: d["inputs"]["body_acc"].update(excitation=0.004), "0 or 0.002 A", ParameterError),
        (lambda d: d["inputs"]["body_acc"].update(max=600.0), "within ±490.332 m/s^2", ParameterError),
        (lambda d: d["inputs"]["tyre_load"].update(max=20000.0), "it needs 20 V", ParameterError),
        (lambda d: d["inputs"]["tyre_load"].update(max=-20000.0), "> min = -10000 N", ParameterError),
        (lambda d: d["outputs"]["displacement"].update(scale=300.0), "|scale| <= 250 V/m", ParameterError),
        (lambda d: d["outputs"]["current"].update(slot=2), "an analogue output module", ParameterError),
        (lambda d: d["limits"].update(stroke=-0.1), "limits.stroke = -0.1", ParameterError),
        (lambda d: d["limits"].update(acceleration=1.0), "limits.acceleration = 1.0", ParameterError),
        (lambda d: d["limits"].update(load=-1.0), "limits.load = -1.0 is not allowed: must be > 0 N", ParameterError),
        (lambda d: d["limits"].update(load=0), "limits.load = 0 is not allowed: must be > 0 N", ParameterError),
        (
            lambda d: d["limits"].update(load="25kN"),
            "limits.load = '25kN' is not allowed: must be a finite",
            ParameterError,
        ),
        (lambda d: d["limits"].update(loads=1.0), "unknown key 'loads'", UnknownKeyError),
        (lambda d: d["acquisition"].update(mode="fast"), "one of direct, resample, split", ParameterError),
        (lambda d: d.update(rate_hz="1kHz"), "rate_hz = '1kHz'", ParameterError),
        (lambda d: d.update(block_size=True), "block_size = true", ParameterError),
        (lambda d: d["inputs"]["relative_velocity"].update(derive="tyre_load"), "working_space (only", ParameterError),
        (lambda d: d.update(ao_lead_blocks=1), "ao_lead_blocks = 1", ParameterError),
    ],
)
def test_wrong_bench_files_are_refused_with_one_clear_line(edit: Any, expect: str, error: type[Exception]) -> None:
    d = copy.deepcopy(_sample())
    edit(d)
    assert expect in _refused(d, error)


@pytest.mark.parametrize(
    ("key", "value", "expect"),
    [
        ("stroke", -0.1, "bench.yaml: limits.stroke = -0.1 is not allowed: must be > 0 m"),
        (
            "acceleration",
            1.0,
            "bench.yaml: limits.acceleration = 1.0 is not allowed: must be >= 1.60285 m/s^2 so a stop from 0.5 m/s",
        ),
    ],
)
def test_a_wrong_limit_names_the_file_and_key_once(key: str, value: float, expect: str) -> None:
    """Both refusals, the number's own and the limits' together (a stop within stop_time)."""
    d = copy.deepcopy(_sample())
    d["limits"][key] = value
    msg = _refused(d)
    assert msg.startswith(expect), msg
    assert msg.count("bench.yaml") == 1 and msg.count("limits.") == 1, msg


@pytest.mark.parametrize("terminal", ["/cDAQ1/ai/StartTrigger", "/cDAQ1/te0/StartTrigger", ""])
def test_a_start_trigger_in_the_bench_file_is_refused_with_the_reason(terminal: str) -> None:
    d = _sample()
    d["start_trigger"] = terminal  # a well-formed terminal too: it is the key that is the trap
    msg = _refused(d)
    assert msg.startswith(f"bench.yaml: start_trigger = {terminal!r} is not allowed: must be absent")
    assert "reserved that task and chosen its timing engine" in msg and "Delete the key" in msg
    assert "start_trigger" not in " ".join(_sample())  # the sample bench file has none


def test_the_accelerometer_coupling_follows_the_excitation_and_states_its_high_pass() -> None:
    acc = bench_from_mapping(_sample()).inputs["body_acc"]
    assert (acc.excitation, acc.coupling, acc.highpass_hz) == (0.002, "AC", 0.5)  # as the sample file states
    assert MODULES["NI 9234"].ac_cutoff_hz == 0.5  # the datasheet's -3 dB corner, the default
    d = _sample()
    del d["inputs"]["body_acc"]["coupling"], d["inputs"]["body_acc"]["highpass_hz"]
    assert bench_from_mapping(d).inputs["body_acc"].coupling == "AC"  # IEPE: AC by default
    d["inputs"]["body_acc"]["excitation"] = 0.0
    acc = bench_from_mapping(d).inputs["body_acc"]
    assert (acc.coupling, acc.highpass_hz) == ("DC", 0.0)  # no IEPE: DC by default
    d["inputs"]["body_acc"].update(coupling="AC", highpass_hz=0.45)
    assert bench_from_mapping(d).inputs["body_acc"].highpass_hz == 0.45  # a measured corner
    for name in ("working_space", "tyre_load", "actuator_disp"):
        assert bench_from_mapping(_sample()).inputs[name].coupling == ""  # NI 9215: DC only, not a setting


@pytest.mark.parametrize(
    ("edit", "expect"),
    [
        (lambda a: a.update(coupling="DC"), "coupling = 'DC' is not allowed: must be AC with IEPE excitation "
         "(0.002 A): NI-DAQmx refuses IEPE with DC coupling (error -201172)"),
        (lambda a: a.update(excitation=0.0, coupling="DC", highpass_hz=0.5), "highpass_hz = 0.5 is not allowed: "
         "must be absent with DC coupling"),
        (lambda a: a.update(coupling="ICP"), "coupling = 'ICP' is not allowed: must be one of AC, DC"),
        (lambda a: a.update(highpass_hz=0.0), "highpass_hz = 0.0 is not allowed: must be > 0 Hz"),
    ],
)  # fmt: skip
def test_a_coupling_the_module_cannot_do_is_refused(edit: Any, expect: str) -> None:
    d = _sample()
    edit(d["inputs"]["body_acc"])
    assert expect in _refused(d)


def test_missing_keys_name_what_is_required() -> None:
    d = _sample()
    del d["limits"]
    assert "bench.yaml: limits = null is not allowed: must be given (this key is required)" == _refused(d)
    d = _sample()
    del d["inputs"]["body_acc"]["sensitivity"]
    assert "inputs.body_acc.sensitivity = null" in _refused(d)
    assert "a mapping" in _refused([1, 2])  # type: ignore[arg-type]


def test_split_mode_needs_both_module_kinds() -> None:
    d = _sample()
    d["acquisition"]["mode"] = "split"
    d["modules"][0]["product"] = "NI 9215"  # no delta-sigma module left
    d["inputs"]["body_acc"] = {
        "kind": "voltage",
        "slot": 1,
        "channel": 0,
        "scale": {"slope": 10.0},
        "min": -50.0,
        "max": 50.0,
    }
    assert "split needs both" in _refused(d)
    d["acquisition"] = {"mode": "direct"}  # every module can run 1 kHz now
    (task,) = bench_from_mapping(d).ai_tasks
    assert task.rate == Fraction(1000) and task.resample is None and task.raw_block == 50


def test_the_catalogue_has_the_datasheet_values() -> None:
    dsa = MODULES["NI 9234"]
    assert dsa.is_dsa and len(dsa.rates()) == 31 and float(dsa.rates()[-1]) == pytest.approx(1651.6129)
    assert (dsa.channels, dsa.range_v, dsa.iepe_excitation) == (4, 5.0, (0.0, 0.002))
    sar, ao = MODULES["NI 9215"], MODULES["NI 9263"]
    assert (sar.channels, sar.range_v, sar.max_rate_hz, sar.direction) == (4, 10.0, 100000.0, "ai")
    assert (ao.channels, ao.range_v, ao.max_rate_hz, ao.direction) == (4, 10.0, 100000.0, "ao")
    with pytest.raises(ParameterError, match=r"a NI 9215 rate > 0 and <= 100000 Hz"):
        sar.check_rate(200000.0, "rate")
