"""HIL equals offline: the whole multi-process graph in lockstep against the core's offline models.

One graph (four node processes, isolated ROS environment) plays a Class C road at 20 m/s for
8 s of bench time, first with the FO-ISD strut emulated by the circuit model, then (after a
lifecycle reconfiguration) with the passive strut, then for 5 s with the FO network built on the
motor and the circuit model in monitor mode. Each record is compared with
``simulate.time_response`` of the same car on the same road (the acceptance: RMS within 1 %)
and with ``offline_loop.sampled_loop`` (the same discrete loop offline: agreement to rounding shows that
nothing was lost, reordered or computed differently on the way through DDS).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import isolated_ros_env
from fosusp_bringup.fileio import load_suspension
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.session import BenchSession, RunRecord
from fosusp_core.actuation import PHASE_DONE, ActuatorLimits, plan_run
from fosusp_core.contract import COMMAND_TOPIC, PORT_TOPIC
from fosusp_core.quarter_car import INDICES
from fosusp_core.simulate import time_response

from fosusp_core import hil, offline_loop, run_spec

ROOT = Path(__file__).resolve().parents[2]
SPEC = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 8.0, "seed": 11}, "band_limit": 25.0}
SHORT = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 5.0, "seed": 12}, "band_limit": 25.0}
SPECS = {"fo_isd": SPEC, "passive": SPEC, "built": SHORT}
_LIMIT_S = 200


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie is gone for our purpose only once reaped; Popen.wait reaps, so check its state.
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    home = tmp_path_factory.mktemp("hil")
    config = load_config(ROOT / "config" / "bench_sim.yaml")
    assert config.mode == "lockstep"
    # Fault detection is the fault tests' business: here a loaded CI machine must not starve
    # the circuit model into looking dead (see qos.CIRCUIT_LEASE_S), so the lease is long.
    config = config.with_(liveliness_lease=0.5)
    bench = BenchSession(config, out=home / "session", env=isolated_ros_env(home))
    graph = bench.graph
    out: dict[str, Any] = {"config": config}
    try:
        bench.start()
        out["pids"] = dict(graph.pids)
        out["fo_isd"] = bench.run(SPEC, run_id="fo-isd-emulate")
        passive = str(ROOT / "config" / "suspensions" / "passive.yaml")
        bench.set_suspension(passive)
        out["passive"] = bench.run(SPEC, run_id="passive")
        # Monitor mode: the network built on the motor (inside the rig's model), the circuit
        # model only predicting.
        fo = str(ROOT / "config" / "suspensions" / "fo_isd.yaml")
        bench.reconfigure(
            {
                "sim_rig": {"suspension": fo, "electrical": "built"},
                "circuit_model": {"suspension": fo, "mode": "monitor"},
                "daq": {"suspension": fo},
            }
        )
        out["built"] = bench.run(SHORT, run_id="built-monitor")
    finally:
        out["forced"] = bench.close()
        out["exit_codes"] = graph.exit_codes()
        out["shm_files"], out["leftover_shm"] = sorted(graph.shm_files), graph.leftover_shm
        out["shm_by_process"] = {k: len(v) for k, v in graph.shm_by_process.items()}
    return out


def _offline(
    config: Any, suspension: Path, record: RunRecord, spec: dict[str, Any], electrical: str
) -> tuple[dict[str, float], offline_loop.LoopResponse, Any, offline_loop.LoopResponse | None]:
    """The offline models of the run, rebuilt here from the configuration and the run spec; with
    the network built, also the loop with its port read without noise."""
    car = load_suspension(suspension)
    fs = config.rate_hz
    rig, act_cfg = config.node("sim_rig"), config.node("actuator")
    a, lim = rig["actuator"], act_cfg["limits"]
    servo = hil.ActuatorDynamics(natural_frequency=a["natural_frequency"], damping=a["damping"], delay=a["delay"])
    sensors = hil.SensorModel(**rig["sensors"])  # every sensor the rig models, the port's noise included
    limits = ActuatorLimits(
        stroke=lim["stroke"], velocity=lim["velocity"], acceleration=lim["acceleration"], stop_time=lim["stop_time"]
    )
    road = run_spec.run_spec_from_dict(spec).profile(fs)  # the same seed, the same band limit
    plan = plan_run(road.z, fs, limits, ramp_in=act_cfg["ramp_in"], ramp_out=act_cfg["ramp_out"])
    commands = record.data.topics[COMMAND_TOPIC]
    assert commands["phase"][-1] == PHASE_DONE  # the stream's end, holding the last displacement
    np.testing.assert_array_equal(commands["displacement"][:-1], plan.z)  # it played this road, as the bag says
    t = np.arange(len(plan)) / fs
    reference = time_response(car, (t, offline_loop.actuator_response(plan.z, fs, servo))).rms()
    loop = offline_loop.sampled_loop(car, plan.z, fs, actuator=servo, sensors=sensors, electrical=electrical)
    quiet = None
    if electrical == "built":
        exact_port = dataclasses.replace(sensors, port_voltage_noise=0.0, port_current_noise=0.0)
        quiet = offline_loop.sampled_loop(car, plan.z, fs, actuator=servo, sensors=exact_port, electrical="built")
    return reference.as_dict(), loop, plan, quiet


@pytest.mark.parametrize(
    ("run", "suspension", "electrical"),
    [("fo_isd", "fo_isd.yaml", "emulated"), ("passive", "passive.yaml", "emulated"), ("built", "fo_isd.yaml", "built")],
)
def test_hil_equals_offline(runs: dict[str, Any], run: str, suspension: str, electrical: str) -> None:
    record: RunRecord = runs[run]
    assert record.outcome == "finished", record.reason
    path = ROOT / "config" / "suspensions" / suspension
    reference, loop, plan, quiet = _offline(runs["config"], path, record, SPECS[run], electrical)
    samples = record.data.samples
    assert samples is not None
    np.testing.assert_array_equal(samples.seq, np.arange(len(plan)))  # every sample, in order
    report = []
    for i in INDICES:
        got = float(np.sqrt(np.mean(samples[i] ** 2)))
        dev = got / reference[i] - 1
        report.append(f"{i} {100 * dev:+.3f} %")
        assert abs(dev) < 0.01, f"{run}: {i} RMS {got:.6g} vs offline {reference[i]:.6g} ({100 * dev:+.3f} %)"
        # The same discrete loop offline: equal to rounding, sample by sample.
        ref = loop[i]
        quantum = 1e-6 if i == "working_space" else 0.0  # a laser step may round either way
        assert np.max(np.abs(samples[i] - ref)) <= 1e-6 * np.max(np.abs(ref)) + quantum, i
        assert abs(got / float(np.sqrt(np.mean(ref**2))) - 1) < 1e-6, i
        if electrical == "built":
            # A network on the motor is the continuous car: only the sensors' noise differs.
            assert abs(dev) < 5e-4, f"{i}: {100 * dev:+.4f} %"
    print(f"\n{run}: HIL vs time_response RMS: " + ", ".join(report))
    if quiet is not None:
        _port_equals_offline(record, loop, quiet, hil.SensorModel(**runs["config"].node("sim_rig")["sensors"]))


def _port_equals_offline(
    record: RunRecord, loop: offline_loop.LoopResponse, quiet: offline_loop.LoopResponse, sensors: hil.SensorModel
) -> None:
    """The built network's measured port: the offline loop's to rounding, its noise included, and
    that noise (the record less the same port read without noise) at the configured RMS."""
    port = record.data.topics[PORT_TOPIC]
    assert loop.port_voltage is not None and loop.port_current is not None
    assert quiet.port_voltage is not None and quiet.port_current is not None
    assert port.count == loop.port_voltage.size
    np.testing.assert_array_equal(port["seq"], np.arange(port.count))
    rms = {}
    for name, ref, exact, noise in (
        ("voltage", loop.port_voltage, quiet.port_voltage, sensors.port_voltage_noise),
        ("current", loop.port_current, quiet.port_current, sensors.port_current_noise),
    ):
        got = np.asarray(port[name], dtype=float)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6 * np.abs(ref).max(), err_msg=name)  # as the samples
        rms[name] = float(np.sqrt(np.mean((got - exact) ** 2)))
        assert rms[name] == pytest.approx(noise, rel=0.05), (name, rms[name], noise)  # 5,000 samples: 1 % std
    print(f"port noise in the record: {rms['voltage'] * 1e3:.3f} mV, {rms['current'] * 1e3:.2f} mA RMS")


def test_the_two_struts_differ(runs: dict[str, Any]) -> None:
    # The comparison above could pass for a rig that ignored its strut: it does not. (Their RMS
    # body accelerations are within 1 % of each other on this road; the records are not.)
    a, b = runs["fo_isd"].data.samples, runs["passive"].data.samples
    for i in INDICES:
        diff = np.sqrt(np.mean((a[i] - b[i]) ** 2)) / np.sqrt(np.mean(b[i] ** 2))
        assert diff > 0.05, i


def test_no_sequence_gap_in_any_topic(runs: dict[str, Any]) -> None:
    for run in ("fo_isd", "passive", "built"):
        record: RunRecord = runs[run]
        result = record.result
        gaps = result.sequence_gaps()
        assert set(gaps) >= {
            "sim_rig.command",
            "sim_rig.circuit_state",
            "daq.samples",
            "circuit_model.samples",
            "actuator.feedback",
        }
        assert sum(gaps.values()) == 0, gaps
        assert result.summaries["daq"]["complete"], result.summaries["daq"]
        n = result.summaries["sim_rig"]["samples"]
        assert result.summaries["actuator"]["commands"] == n
        assert result.summaries["circuit_model"]["samples"] == n
        assert result.summaries["sim_rig"]["deadline_misses"] == 0
        assert record.summaries == result.summaries  # the bag holds what the launcher was told


def test_shutdown_leaves_no_process_and_no_shared_memory(runs: dict[str, Any]) -> None:
    assert runs["forced"] == []
    assert runs["exit_codes"] == {"sim_rig": 0, "daq": 0, "circuit_model": 0, "actuator": 0}
    assert not [name for name, pid in runs["pids"].items() if _alive(pid)]
    assert len(runs["shm_files"]) >= 8  # the scan saw every participant's segments in use
    assert set(runs["shm_by_process"]) >= {"launcher", "sim_rig", "daq", "circuit_model", "actuator"}
    assert all(n > 0 for n in runs["shm_by_process"].values())
    assert runs["leftover_shm"] == []
