"""Scheduling of a wall-clock loop (fosusp_bringup.scheduling) and the choice of a free ROS domain."""

from __future__ import annotations

import os
import socket
import struct
import subprocess
from pathlib import Path

import pytest
from conftest import fifo_allowed
from fosusp_bringup.fileio import ConfigError
from fosusp_bringup.graph_config import NODES, load_config
from fosusp_bringup.ros_domain import domain_in_use, free_domain
from fosusp_bringup.scheduling import (
    CPU_LATENCY_DEVICE,
    CpuLatency,
    Scheduling,
    child_setup,
    parse_scheduling,
    refused,
    scheduling_of,
)

ROOT = Path(__file__).resolve().parents[2]
KNOWN = [n for n, _ in NODES]


def test_the_shipped_sections_are_read() -> None:
    config = load_config(ROOT / "config" / "bench_sim.yaml")
    rt = config.scheduling("realtime")
    assert rt.priority == {"sim_rig": 50, "circuit_model": 50, "actuator": 40}
    assert rt.cpus == {"sim_rig": (0,), "circuit_model": (1,)}
    assert rt.cpu_latency == 0.0
    ls = config.scheduling("lockstep")
    assert ls.priority == {} and ls.cpu_latency == 0.0
    # the hand-over pair on one CPU, the off-loop readers on the other
    assert ls.cpus == {"sim_rig": (0,), "circuit_model": (0,), "daq": (1,), "actuator": (1,), "recorder": (1,)}
    assert parse_scheduling(None, "x.yaml", KNOWN) == Scheduling()
    assert parse_scheduling(None, "x.yaml", KNOWN, section="lockstep") == Scheduling()


def test_on_the_lab_graph_the_daq_takes_the_rigs_place() -> None:
    rt = load_config(ROOT / "config" / "bench_sim.yaml").scheduling("realtime").for_hardware()
    assert rt.priority == {"daq": 50, "circuit_model": 50, "actuator": 40}
    assert rt.cpus == {"daq": (0,), "circuit_model": (1,)} and rt.cpu_latency == 0.0
    own = Scheduling(priority={"sim_rig": 50, "daq": 60}).for_hardware()
    assert own.priority == {"daq": 60}  # a DAQ priority of its own is kept


@pytest.mark.parametrize(
    ("section", "match"),
    [
        ({"priority": {"sim_rig": 99}}, r"priority\.sim_rig = 99 is not allowed: must be an integer 1 \.\. 98"),
        ({"priority": {"sim_rig": 0}}, r"realtime\.priority\.sim_rig = 0 "),
        ({"priority": {"sim_rig": True}}, r"realtime\.priority\.sim_rig = True "),
        ({"priority": {"sim_rig": "50"}}, r"realtime\.priority\.sim_rig = '50' "),
        ({"priority": {"rig": 50}}, r"unknown node 'rig' under realtime\.priority; known: sim_rig"),
        ({"priority": [50]}, r"realtime\.priority must map node names"),
        ({"cpus": {"sim_rig": 0}}, r"realtime\.cpus\.sim_rig = 0 is not allowed: must be a list of CPU numbers"),
        ({"cpus": {"sim_rig": [-1]}}, r"realtime\.cpus\.sim_rig = \[-1\] "),
        ({"cpus": {"sim_rig": []}}, r"realtime\.cpus\.sim_rig = \[\] "),
        ({"cpu_latency": 1.0}, r"realtime\.cpu_latency = 1\.0 is not allowed: must be 0 \.\. 0\.01 s, or null"),
        ({"cpu_latency": -1e-6}, r"realtime\.cpu_latency = -1e-06 "),
        ({"priorty": {}}, r"unknown key 'priorty' under realtime; allowed: priority, cpus, cpu_latency"),
        ([1, 2], r"realtime must be a mapping"),
    ],
)
def test_a_bad_section_is_one_line_naming_the_file_the_value_and_the_range(section: object, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as err:
        parse_scheduling(section, "bench.yaml", KNOWN)
    assert str(err.value).startswith("bench.yaml: ") and "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("section", "match"),
    [
        ({"priority": {"sim_rig": 50}}, r"lockstep\.priority is not allowed: a lockstep loop takes all the CPU"),
        ({"cpus": {"sim_rig": "0"}}, r"lockstep\.cpus\.sim_rig = '0' is not allowed: must be a list of CPU numbers"),
        ({"cpu_latency": 0.5}, r"lockstep\.cpu_latency = 0\.5 is not allowed"),
        ({"nice": {}}, r"unknown key 'nice' under lockstep; allowed: cpus, cpu_latency"),
    ],
)
def test_a_bad_lockstep_section_names_its_key(section: object, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as err:
        parse_scheduling(section, "bench.yaml", KNOWN, section="lockstep")
    assert str(err.value).startswith("bench.yaml: ") and "\n" not in str(err.value)


def test_a_bad_section_in_a_file_stops_load_config(tmp_path: Path) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text("realtime:\n  priority:\n    sim_rig: 120\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"bench\.yaml: realtime\.priority\.sim_rig = 120 is not allowed"):
        load_config(path)


def test_a_child_gets_the_priority_and_cpus_or_the_launcher_says_it_did_not() -> None:
    rt = Scheduling(priority={"sim_rig": 10}, cpus={"sim_rig": (0,)})
    with subprocess.Popen(["sleep", "5"], preexec_fn=child_setup(0, 10, (0,))) as proc:  # noqa: PLW1509
        try:
            got = scheduling_of(proc.pid)
        finally:
            proc.kill()
    if fifo_allowed():
        assert got.startswith("FIFO 10"), got
        if (os.cpu_count() or 1) > 1:  # on one CPU, "CPUs 0" is every CPU and is not shown
            assert got == "FIFO 10, CPUs 0" and refused("sim_rig", rt, got) == []
    else:
        assert got.startswith("normal"), got
        (line,) = [ln for ln in refused("sim_rig", rt, got) if "SCHED_FIFO" in ln]
        assert "priority 10 refused" in line and "CAP_SYS_NICE" in line
    assert scheduling_of(proc.pid) == "gone"


def test_a_cpu_the_machine_lacks_is_reported_not_fatal() -> None:
    missing = (os.cpu_count() or 1) + 7
    rt = Scheduling(cpus={"circuit_model": (missing,)})
    with subprocess.Popen(["sleep", "5"], preexec_fn=child_setup(0, 0, (missing,))) as proc:  # noqa: PLW1509
        try:
            got = scheduling_of(proc.pid)
        finally:
            proc.kill()
    assert got == "normal"  # the affinity was refused, the process runs anyway
    (line,) = refused("circuit_model", rt, got)
    assert f"CPUs [{missing}] not taken" in line


def test_a_pin_to_every_cpu_of_the_machine_is_not_reported_as_refused() -> None:
    # On a one-CPU machine the shipped lockstep pin to CPU 0 is "normal" (no CPUs named).
    every = tuple(range(os.cpu_count() or 1))
    assert refused("sim_rig", Scheduling(cpus={"sim_rig": every}), "normal") == []
    assert refused("sim_rig", Scheduling(cpus={"sim_rig": (*every, len(every))}), "normal") != []


def test_the_cpu_latency_is_held_while_open_and_released_on_close(tmp_path: Path) -> None:
    fake = tmp_path / "cpu_dma_latency"
    fake.write_bytes(b"")
    hold = CpuLatency(25e-6, device=str(fake))
    assert hold.held and hold.error == ""
    assert struct.unpack("i", fake.read_bytes()) == (25,)  # microseconds, as the kernel takes them
    hold.close()
    assert not hold.held
    gone = CpuLatency(0.0, device=str(tmp_path / "nope"))
    assert not gone.held and "CPU idle latency 0 us not set" in gone.error and "No such file" in gone.error


def test_the_real_device_goes_back_when_released() -> None:
    if not os.access(CPU_LATENCY_DEVICE, os.W_OK):
        hold = CpuLatency(0.0)
        assert not hold.held and CPU_LATENCY_DEVICE in hold.error
        return

    def current() -> int:
        with open(CPU_LATENCY_DEVICE, "rb") as f:
            return int(struct.unpack("i", f.read(4))[0])

    before = current()
    hold = CpuLatency(0.0)
    try:
        assert hold.held and current() == 0
    finally:
        hold.close()
    assert current() == before


def test_a_domain_with_a_bound_port_is_in_use_and_never_drawn() -> None:
    # Any fixed domain can be taken on a CI machine (another participant, an ephemeral port in
    # its block), so the test takes one that is free now and binds a participant's port in it.
    for _ in range(20):
        domain = free_domain(2, 100)
        port = 7400 + 250 * domain + 12  # the second participant's unicast port
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue  # taken since it was drawn: draw again
            assert domain_in_use(domain)
            ports = {7400 + 250 * domain + 249}
            assert domain_in_use(domain, ports=ports) and not domain_in_use(domain + 1, ports=ports)
            assert not domain_in_use(domain, ports={7400 + 250 * domain - 1, 7400 + 250 * (domain + 1)})
            neighbours = [d for d in (domain - 1, domain + 1) if not domain_in_use(d)]
            if neighbours:  # a free domain exists in the range: the taken one is never drawn
                drawn = {free_domain(domain - 1, domain + 1) for _ in range(60)}
                assert domain not in drawn and drawn <= set(neighbours)
        # Released: the port is free again (the port alone; another graph may take the domain).
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as again:
            again.bind(("127.0.0.1", port))
        return
    pytest.fail("no domain in 2..100 stayed free long enough to bind a port in it")


def test_the_single_threaded_executor_under_priorities_is_warned_of(tmp_path: Path) -> None:
    from fosusp_bringup.graph import Graph

    config = load_config(ROOT / "config" / "bench_sim.yaml").with_(mode="realtime", executor="single_threaded")
    g = Graph(config, env={"ROS_DOMAIN_ID": "1"}, run_dir=tmp_path)
    assert g.paced and g.section == "realtime" and g.schedule.priority
    (line,) = g.warnings
    assert "single_threaded" in line and "lose samples" in line
    assert Graph(config.with_(executor="events"), env={}, run_dir=tmp_path).warnings == []
    lockstep = Graph(config.with_(mode="lockstep"), env={}, run_dir=tmp_path)
    assert lockstep.warnings == [] and lockstep.section == "lockstep" and not lockstep.schedule.priority
