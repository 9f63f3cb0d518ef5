"""``fosusp up --hw`` and the hardware graph on a machine without the NI-DAQmx driver (this one).

Real processes throughout: the launcher as the user runs it (its preflight must say what is
missing and exit 2 within 5 s), and the hardware graph brought up past the preflight, where
daq_node on the ``nidaqmx`` backend must fail its configure transition cleanly (one
``[driver-missing]`` line, no traceback, the process still up and leaving cleanly) and the
bring-up must stop with that line.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_config import HW_NODES, hardware_parameters, load_config
from fosusp_bringup.graph_error import GraphError

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "config" / "bench_cdaq9188.yaml"
NO_DRIVER = "Could not find an installation of NI-DAQmx"
_LIMIT_S = 120


def _up(*args: str, env: dict[str, str]) -> tuple[subprocess.CompletedProcess[str], float]:
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", "fosusp_bringup", "up", *args],
        cwd=ROOT,
        env={**env, "FOSUSP_ROOT": str(ROOT)},
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    return r, time.perf_counter() - t0


@pytest.mark.solo
def test_up_hw_without_the_driver_exits_2_with_the_nidaqmx_reason_within_5_s(ros_env: dict[str, str]) -> None:
    r, wall = _up("--hw", "--bench", "config/bench_cdaq9188.yaml", env=ros_env)
    print(f"\nfosusp up --hw --bench config/bench_cdaq9188.yaml: exit {r.returncode} in {wall:.2f} s")
    assert r.returncode == 2, r.stderr
    assert wall < 5.0
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr  # one line, no traceback, no node started
    assert lines[0].startswith("fosusp up: [driver-missing] NI-DAQmx is not available") and NO_DRIVER in lines[0]


def test_up_hw_preflight_output_shows_the_reservation_and_each_inputs_coupling(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The preflight as ``fosusp up --hw`` prints it, on autospecced nidaqmx (no driver here)."""
    from bench_nodes.backends import nidaqmx_preflight
    from fosusp_bringup.up_cmd import _hardware_preflight
    from nidaqmx.errors import DaqError
    from nidaqmx_fakes import FakeRig

    rig = FakeRig()
    monkeypatch.setattr(nidaqmx_preflight, "real_api", lambda: rig.api)
    assert _hardware_preflight(BENCH) is None
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "fosusp up: hardware preflight passed"
    assert "  chassis: cDAQ1 (cDAQ-9188): reserved for this host" in lines
    assert "    body_acc: cDAQ1Mod1/ai0 (NI 9234), IEPE 2 mA, AC coupled (high-pass, -3 dB at 0.5 Hz)" in lines
    assert "    working_space: cDAQ1Mod2/ai0 (NI 9215), DC coupled" in lines
    rig.devices[0].reserve_network_device.side_effect = DaqError("Reserved by another host.", -201420)
    assert _hardware_preflight(BENCH) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("fosusp up: [reserved-by-another-host] the network chassis is reserved by another host")


def test_up_hw_refuses_a_bench_file_with_a_duplicated_limit_with_file_and_line(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    text = BENCH.read_text(encoding="utf-8")
    first = next(k for k, ln in enumerate(text.splitlines(), 1) if ln.startswith("  stroke: "))
    bad = tmp_path / "bench.yaml"
    bad.write_text(text.replace(text.splitlines()[first - 1], text.splitlines()[first - 1] + "\n  stroke: 0.09", 1))
    r, _ = _up("--hw", "--bench", str(bad), env=ros_env)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert f"{bad}:{first + 1}: duplicate key 'stroke' (first on line {first})" in lines[0], lines[0]


def test_up_hw_without_bench_uses_the_lab_bench_file(ros_env: dict[str, str]) -> None:
    r, wall = _up("--hw", env=ros_env)
    assert r.returncode == 2 and wall < 5.0
    lines = r.stderr.strip().splitlines()
    assert lines[0] == f"fosusp up: --hw without --bench: using {BENCH}"
    assert lines[1].startswith("fosusp up: [driver-missing] ") and len(lines) == 2


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (("--hw", "--bench", "config/no_such_bench.yaml"),
         "fosusp up: [bench-file] bench file config/no_such_bench.yaml: cannot be read (No such file or directory)"),
        (("--sim", "--hw"), "argument --hw: not allowed with argument --sim"),
        (("--sim", "--bench", "config/bench_cdaq9188.yaml"), "it goes with --hw, not --sim"),
        (("--hw", "--mode", "realtime"), "--mode realtime is the simulated rig's pacing"),
        ((), "choose the bench: --sim (the simulated bench) or --hw"),
    ],
)  # fmt: skip
def test_wrong_choices_of_bench_are_one_line_and_exit_2(
    ros_env: dict[str, str], args: tuple[str, ...], expect: str
) -> None:
    r, _ = _up(*args, env=ros_env)
    assert r.returncode == 2 and expect in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_up_help_documents_hw_and_its_default_bench_file(ros_env: dict[str, str]) -> None:
    r, _ = _up("--help", env=ros_env)
    text = " ".join(r.stdout.split())
    assert r.returncode == 0
    assert "--hw" in text and "--bench FILE" in text and "default config/bench_cdaq9188.yaml" in text
    assert "exit code 2 if anything is missing" in text


def test_the_hardware_graph_stops_at_the_daq_configure_with_the_driver_missing_line(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    config = load_config(ROOT / "config" / "bench_sim.yaml")
    g = Graph(config, env=ros_env, run_dir=tmp_path / "runs", bench=BENCH)
    assert [n for n, _ in g.nodes] == [n for n, _ in HW_NODES] == ["daq", "circuit_model", "actuator"]
    t0 = time.perf_counter()
    with pytest.raises(GraphError) as err:
        g.start()  # start() shuts the processes down before it raises
    wall = time.perf_counter() - t0
    msg = str(err.value)
    print(f"\nhardware bring-up stopped after {wall:.1f} s: {msg}")
    assert msg.startswith("node daq failed to configure: [driver-missing] NI-DAQmx is not available"), msg
    assert NO_DRIVER in msg and "|" not in msg  # the node's one line, not a log tail
    # Every process was still up when the launcher stopped it, and each left: the DAQ cleanly,
    # after its one line. On a loaded host a node still starting up has missed its stop in 10 s
    # (empty log; a Fast DDS teardown stall is suspected) and was killed: then what it left is
    # reclaimed, as test_graph_faults asserts for a bad parameter.
    codes = g.exit_codes()
    assert codes["daq"] == 0 and set(codes) == {"daq", "circuit_model", "actuator"}
    assert all(code == (-9 if name in g.forced else 0) for name, code in codes.items()), (codes, g.forced)
    assert g.log_dir.parent == tmp_path / "runs" / ".logs"  # this bring-up's own folder
    assert msg.endswith(f" (log: {g.log_dir / 'daq.log'})"), msg
    log = (g.log_dir / "daq.log").read_text(encoding="utf-8")
    errors = [ln for ln in log.splitlines() if "[ERROR]" in ln]
    assert len(errors) == 1 and "[driver-missing] " in errors[0], log
    assert "Traceback" not in log
    if not g.forced:
        assert g.leftover_shm == []
    else:
        assert g.reclaimed_shm == g.leftover_shm
        assert not any(Path(f).exists() for f in g.leftover_shm)


def test_hardware_parameters_point_daq_and_actuator_at_the_bench_file(tmp_path: Path) -> None:
    config = load_config(ROOT / "config" / "bench_sim.yaml")
    daq = hardware_parameters("daq", config.node_parameters("daq", tmp_path), BENCH)
    assert daq["backend"] == "nidaqmx" and daq["bench"] == str(BENCH) and "liveliness_lease" in daq
    actuator = hardware_parameters("actuator", config.node_parameters("actuator", tmp_path), BENCH)
    assert "limits" not in actuator and actuator["bench"] == str(BENCH)
    assert actuator["rig_status_topic"] == "/rig/daq/status"
    circuit = config.node_parameters("circuit_model", tmp_path)
    assert circuit["mode"] == "emulate"  # the simulated graph's setting ...
    assert hardware_parameters("circuit_model", circuit, BENCH) == {**circuit, "mode": "monitor"}  # ... not the lab's


# ---------------------------------------------------------------------------- emulation on the lab's graph
def test_the_lab_graph_starts_the_circuit_model_in_monitor_mode(ros_env: dict[str, str], tmp_path: Path) -> None:
    from fosusp_bringup.recording import Launcher, NodeProcess

    config = load_config(ROOT / "config" / "bench_sim.yaml")
    g = Graph(config, env=ros_env, run_dir=tmp_path / "runs", bench=BENCH)
    assert g.emulation is None
    params = g.parameters("circuit_model")
    assert params["mode"] == "monitor"
    # The real node, started with exactly those parameters, says so when it configures.
    with Launcher(config, env=ros_env, run_dir=tmp_path / "runs") as la:
        with NodeProcess(la, "circuit_model", "bench_nodes.circuit_model_node", params) as node:
            log = node.log
        text = log.read_text(encoding="utf-8")
    assert "mode monitor" in text and "passivity guard" not in text, text


def test_up_hw_emulate_on_the_cdaq_is_refused_with_the_margins_in_one_line(ros_env: dict[str, str]) -> None:
    r, wall = _up("--hw", "--bench", "config/bench_cdaq9188.yaml", "--emulate", env=ros_env)
    print(f"\n{r.stderr.strip()}\n({wall:.1f} s)")
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr  # refused before the preflight: no hardware needed to say no
    line = lines[0]
    assert line.startswith("fosusp up: emulate refused for FO-ISD on ")
    for part in ("160.2 ms transport", "AO lead 150.0 ms", "largest passive delay over 0.5-20 Hz", "largest stable"):
        assert part in line, part
    assert "buffered AO over Ethernet cannot close a per-sample loop" in line


def test_a_bench_that_can_close_the_loop_is_planned_with_its_delay(tmp_path: Path) -> None:
    import yaml
    from bench_examples import EMULATION, shipped  # tests/bench_examples.py

    bench = tmp_path / "bench_x.yaml"
    bench.write_text(yaml.safe_dump(shipped(*EMULATION)), encoding="utf-8")
    g = Graph(load_config(ROOT / "config" / "bench_sim.yaml"), run_dir=tmp_path / "runs", bench=bench, emulate=True)
    assert g.emulation is not None and g.emulation.hw_timed and g.emulation.margin.safe
    assert g.emulation.guard_delay == pytest.approx(1e-3)
    circuit = g.parameters("circuit_model")
    assert circuit["mode"] == "emulate" and circuit["io"] == "hwtsp" and circuit["guard"]["loop_delay"] == 1e-3
    assert g.parameters("daq")["drive_current"] is False
