"""``fosusp up --sim | --hw``: bring the bench graph up, show its health, run, shut down cleanly.

Every input is checked before any process starts or any file is written: the graph settings
(``--config``), the strut (``--suspension``), the actuator's limits, and the run (``--run``) as
the actuator of this graph will plan it when asked to start it (:mod:`fosusp_bringup.run_check`:
the road at the bench rate, the ramps, the limits). A refusal is one line naming the option,
the file and line, the value and what is allowed, and exit code 2.

``--hw`` is the lab's bench (INSTRON 8800 + NI cDAQ-9188): before any process starts, the
hardware preflight (:func:`bench_nodes.backends.nidaqmx_preflight.preflight`) checks the bench
file and asks NI-DAQmx for the driver, the chassis, every module and channel the file names, and
reserves the network chassis for this host. It prints what it found (the reservation included),
or ``fosusp up: [kind] reason`` and exits 2 (on a machine without the NI-DAQmx driver:
``[driver-missing]``, within a second; a chassis another host holds:
``[reserved-by-another-host]``). Then the hardware graph comes up
(:data:`fosusp_bringup.graph_config.HW_NODES`).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

from fosusp_core.contract import SUSPENSION, RunState, StopCause, run_id_problem
from fosusp_core.errors import FosuspError, ParameterError, UnknownKeyError
from fosusp_core.metrics import rms
from fosusp_core.quarter_car import INDICES, UNITS
from fosusp_core.run_spec import run_spec_from_dict, run_spec_from_yaml
from fosusp_core.yaml_files import YamlDocument, dump_yaml

from fosusp_bringup import project_root
from fosusp_bringup.fileio import ConfigError, OutputError, check_creatable, read_yaml
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_config import GraphConfig, load_config
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.network_check import warn_spec
from fosusp_bringup.node_params import Locate
from fosusp_bringup.session import BenchSession, RunProgress, RunRecord, RunRefused
from fosusp_bringup.status_stream import progress_text

__all__ = ["register", "run", "stopped_lines"]

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1
EXIT_INTERRUPTED = 130
STATUS_PERIOD_S = 1.0
IDLE = (
    "idle: no run in progress (--run SPEC plays one; a replay --publish feeds the nodes without one; "
    "Ctrl-C stops the graph)"
)
"""Said on the status line while no run is in progress: the rig samples only during a run (command 0
starts its loop), so the rates read 0 Hz then, and that is no fault (unless a replay publishes into
the graph: the nodes then answer the replayed samples)."""


def default_bench_path() -> Path:
    """The lab's bench file, ``config/bench_cdaq9188.yaml`` (``--hw`` without ``--bench``)."""
    return project_root() / "config" / "bench_cdaq9188.yaml"


def register(sub: Any) -> None:
    p = sub.add_parser(
        "up",
        help="start the bench graph (simulated: --sim; the lab's INSTRON + cDAQ-9188: --hw) and keep it up",
        description="Start the bench graph as separate processes with parameters from the bench "
        "configuration (config/bench_sim.yaml), wait until every node is up and active, and print a "
        "status line every second (rate, sequence gaps, deadline misses, run progress, or that no run "
        "is in progress). Ctrl-C or the end of the run given with --run shuts everything down: the run "
        "is brought to rest first, then every node leaves through its lifecycle. Every input is checked "
        "before a process starts, the run spec as the actuator checks it (its road, ramps and limits). "
        "--hw first runs the hardware preflight on the bench file (--bench FILE, default "
        "config/bench_cdaq9188.yaml): it prints the NI-DAQmx driver version, the chassis and its "
        "reservation for this host, the modules and the channels it found and every input's coupling, "
        "or one line '[kind] reason' and exit code 2 if anything is missing (the driver, a device, a "
        "channel, the chassis' reservation, or the bench file is wrong); only then does the hardware "
        "graph (DAQ on NI-DAQmx, circuit model, actuator with the bench file's limits) start. Exit "
        "code 0 (run finished, or Ctrl-C without a run), 1 (run failed, or refused by the bench at run "
        "time, or a node failed to come up: reason printed), 2 (bad input, a run the actuator would "
        "refuse included, or the hardware preflight failed), 130 (Ctrl-C during a run).",
    )
    bench = p.add_mutually_exclusive_group()
    bench.add_argument("--sim", action="store_true", help="the simulated bench (rig, DAQ, circuit model, actuator)")
    bench.add_argument(
        "--hw",
        action="store_true",
        help="the lab bench (INSTRON 8800 + NI cDAQ-9188): preflight, then DAQ (NI-DAQmx), circuit model, actuator",
    )
    p.add_argument(
        "--bench",
        type=Path,
        metavar="FILE",
        help="--hw only: the lab bench file (chassis, modules, channels, scales, limits); "
        "default config/bench_cdaq9188.yaml",
    )
    p.add_argument(
        "--emulate",
        action="store_true",
        help="--hw only: emulate the network on the motor drive instead of monitoring the built one (the "
        "default). Refused, with the numbers, unless the bench's declared loop delay is within the strut's "
        "passive and stable delay margins (fosusp emulation check): never on the cDAQ's buffered AO",
    )
    p.add_argument("--mode", choices=("lockstep", "realtime"), help="--sim only: loop pacing (default: the config's)")
    p.add_argument(
        "--config",
        type=Path,
        metavar="FILE",
        help="graph settings (default config/bench_sim.yaml; with --hw its sim_rig section is unused "
        "and the actuator's limits come from the bench file)",
    )
    p.add_argument(
        "--executor", choices=("events", "single_threaded"), help="rclpy executor of every node (default: the config's)"
    )
    p.add_argument(
        "--suspension",
        metavar="SPEC",
        help="the strut on the rig and in the circuit model: preset:NAME or a suspension YAML (default: the "
        "config's suspension); a file's text is kept in the run's bag",
    )
    p.add_argument(
        "--run",
        type=Path,
        metavar="SPEC",
        help="run spec YAML to play; exit when it ends. Planned as the actuator plans it (road at the bench "
        "rate, ramps, the actuator's limits) before anything starts: a run it would refuse exits 2",
    )
    p.add_argument("--run-id", metavar="ID", help="name of the run's folder (default: run-<time>)")
    p.add_argument("--run-dir", type=Path, metavar="DIR", help="where runs are written (default: the config's)")
    p.set_defaults(func=run)


def _read_spec(path: Path) -> tuple[dict[str, Any], YamlDocument]:
    """The run spec file, checked as a spec, with a road path made absolute (relative to the file).

    Raises
    ------
    ConfigError
        One line ``FILE:LINE: problem`` if the file cannot be read, is not YAML (a duplicate
        key, a value YAML 1.1 reads otherwise, ...), holds no mapping or no valid run spec.
    """
    data, doc = read_yaml(path, mapping_of="run settings with a 'road' key")
    try:  # refused here, before a node starts, rather than by the actuator once the graph is up
        run_spec_from_dict(data)
    except ParameterError as e:
        raise ConfigError(doc.located(e)) from e
    except UnknownKeyError as e:  # at the line of the key
        raise ConfigError(f"{doc.where(e.path, key=True) if e.path else path}: {e}") from e
    except FosuspError as e:
        raise ConfigError(f"{path}: {e}") from e
    road = data.get("road")
    if isinstance(road, dict) and isinstance(road.get("path"), str) and not Path(road["path"]).is_absolute():
        road["path"] = str((path.parent / road["path"]).resolve())  # relative to the spec file
    return data, doc


def _checked_run(path: Path | None, session: BenchSession, config: GraphConfig) -> str | None:
    """The actuator's limits checked as it checks them at configure, and the ``--run`` file as it
    checks a run it is asked to start (:mod:`fosusp_bringup.run_check`); the file then as the YAML
    text the actuator and the recorder take (None without ``--run``).

    Raises
    ------
    ConfigError
        One line: what is wrong, the value, what is allowed (``--run FILE:LINE: ...`` for the run).
    """
    from fosusp_bringup.node_params import in_config
    from fosusp_bringup.run_check import limits_refusal, spec_refusal

    _, config_doc = read_yaml(config.source)  # read a moment ago: for the line of a ramp or a limit
    params, locate = session.graph.parameters("actuator"), in_config(config_doc)
    problem = limits_refusal(params, locate)
    if problem:
        raise ConfigError(problem)
    if path is None:
        return None
    try:
        data, doc = _read_spec(path)
    except ConfigError as e:
        raise ConfigError(f"--run {e}") from e
    problem = spec_refusal(data, doc, params, locate)
    if problem:
        raise ConfigError(f"--run {problem}")
    _warn_of_clamps(path, data, session, params, locate)
    return dump_yaml(data)


def _warn_of_clamps(
    path: Path, data: dict[str, Any], session: BenchSession, params: dict[str, Any], locate: Locate
) -> None:
    """Say before the graph comes up when the drive's current limit would clamp the run
    (:mod:`fosusp_bringup.current_check`: a warning, the run still plays)."""
    from fosusp_bringup.current_check import graph_drive, run_warning
    from fosusp_bringup.fileio import load_strut

    where, key = locate("sim_rig", "drive.current_limit", False)
    drive = graph_drive(session.graph, f"{key}, {where}")
    if drive is None:
        return
    rig = "sim_rig" if session.graph.bench is None else "circuit_model"
    car = load_strut(str(session.graph.parameters(rig)[SUSPENSION.name]), base=project_root())
    if line := run_warning(data, params, drive, car):
        print(f"fosusp up: warning: --run {path}: {line}", file=sys.stderr)


def _report(record: RunRecord) -> None:
    result = record.result
    cause = "" if record.cause is StopCause.NONE else f" [{record.cause.label}]"
    why = f" ({record.reason})" if record.failed or record.cause is not StopCause.NONE else ""
    print(f"run {record.run_id}: {record.outcome}{cause}{why} in {record.wall_time:.1f} s wall")
    rig = result.summaries.get("sim_rig", {})
    if rig:
        factor = rig.get("realtime_factor") or math.nan
        print(
            f"  {rig.get('samples', 0)} samples, {rig.get('bench_time_s', 0.0):.3f} s bench time "
            f"({factor:.2f}x real time), deadline misses {rig.get('deadline_misses', 0)}"
        )
    gaps = result.sequence_gaps()
    print(f"  sequence gaps: {sum(gaps.values())} ({', '.join(f'{k} {v}' for k, v in sorted(gaps.items()))})")
    data = record.data
    cut = record.failed or record.cause is not StopCause.NONE  # e-stopped, stopped or faulted: no ramp-out
    if data.samples is not None and len(data.samples):
        for line in _index_lines(data, planned=record.duration if cut else None):
            print(f"  {line}")
    print(f"  record: {record.bag}")


def _index_lines(data: Any, *, planned: float | None = None) -> list[str]:
    """The record's indices as ``fosusp report`` gives them: RMS without the ramps (as ``validate`` and
    ``replay`` give them too) and, for a bump road, the peak-to-peak over the whole record.

    ``planned`` [s]: the run was cut (e-stop, stop, fault) before the end of its planned
    ``planned`` seconds: the lines say where, and the RMS is over what followed the ramp-in,
    labelled a partial run's (there was no ramp-out to leave out).
    """
    from fosusp_core.metrics import peak_to_peak

    spec = data.manifest.spec_yaml if data.manifest is not None else ""
    if planned is None:
        idx, where = _rms_whole_run(data)
        lines = [f"RMS {where}: " + ", ".join(f"{i} {idx[i]:.5g} {UNITS[i]}" for i in INDICES)]
    else:
        lines = _rms_partial_run(data, planned)
    if _road_type(spec) == "bump":  # what the paper gives for a bump, over the record as the report takes it
        ptp = ", ".join(f"{i} {peak_to_peak(data.samples[i]):.5g} {UNITS[i]}" for i in INDICES)
        lines.append(f"peak-to-peak over the whole record (a bump road): {ptp}")
    return lines


def _rms_whole_run(data: Any) -> tuple[dict[str, float], str]:
    """The RMS without the ramps, and the words saying over what; all of a record shorter than its ramps."""
    from fosusp_core.errors import BagError

    from fosusp_bringup.campaign_model import record_ramps

    ramps = record_ramps(data)
    try:
        idx = data.indices(discard_start=ramps[0], discard_end=ramps[1])
        return {i: float(idx[i]) for i in INDICES}, f"without the ramps ({ramps[0]:g} s in, {ramps[1]:g} s out)"
    except (ParameterError, BagError):  # a record shorter than its ramps: all of it, said so
        return {i: rms(data.samples[i]) for i in INDICES}, "over the whole record (shorter than its ramps)"


def _rms_partial_run(data: Any, planned: float) -> list[str]:
    """Where a cut run ended, and its RMS over the stretch after its ramp-in (none if it ended in it)."""
    import numpy as np

    from fosusp_bringup.campaign_model import record_ramps

    s = data.samples
    t = np.asarray(s.t, dtype=float) - float(s.t[0])
    cut = float(t[-1]) + s.sample_period
    head = f"the run was cut at {cut:.2f} s of its planned {planned:g} s"
    ramp_in = record_ramps(data)[0]
    keep = t >= ramp_in
    if keep.sum() < 2:
        return [f"{head}: no RMS (it ended within its {ramp_in:g} s ramp-in)"]
    idx = {i: rms(np.asarray(s[i])[keep]) for i in INDICES}
    window = f"{t[keep][0]:.3f} .. {t[keep][-1]:.3f} s, after the {ramp_in:g} s ramp-in; no ramp-out"
    values = ", ".join(f"{i} {idx[i]:.5g} {UNITS[i]}" for i in INDICES)
    return [head, f"partial run ({cut:.2f} s of {planned:g} s): RMS over {window}: {values}"]


def _road_type(spec_yaml: str) -> str:
    """The ``road.type`` of a run spec's YAML text, ``""`` if it does not read."""
    try:
        return run_spec_from_yaml(spec_yaml).kind if spec_yaml else ""
    except (FosuspError, ValueError):
        return ""


def _print_scheduling(graph: Graph) -> None:
    applied = graph.schedule
    if applied.priority or applied.cpus or applied.cpu_latency is not None:
        sched = ", ".join(f"{n} {got}" for n, got in graph.scheduling.items())
        if graph.cpu_latency_held and graph.schedule.cpu_latency is not None:
            sched += f"; CPU idle latency held at {graph.schedule.cpu_latency * 1e6:g} us"
        print(f"fosusp up: scheduling ({graph.section}): {sched}", file=sys.stderr, flush=True)
    for line in graph.warnings:
        print(f"fosusp up: warning: {line}", file=sys.stderr, flush=True)


def _play(session: BenchSession, spec: str, run_id: str | None, manifest: dict[str, Any], stop: threading.Event) -> int:
    """Play one run spec, a status line a second (with the run's bench time and samples); Ctrl-C
    brings the actuator to rest first."""
    shown = {"next": time.monotonic(), "estop": False}

    def progress(p: RunProgress) -> None:
        if time.monotonic() >= shown["next"]:
            print(f"{session.graph.status_line()} | {progress_text(p)}", file=sys.stderr, flush=True)
            shown["next"] = time.monotonic() + STATUS_PERIOD_S
        if stop.is_set() and not shown["estop"]:
            shown["estop"] = True
            rest = session.estop("interrupted at the terminal")
            print(f"fosusp up: interrupted: e-stop, at rest within {rest:.3f} s", file=sys.stderr, flush=True)

    try:
        record = session.run(spec, run_id=run_id, manifest=manifest, on_progress=progress)
    except RunRefused as e:
        print(f"run refused ({e.code.name}): {e}")
        _drop_refused_bag(e.bag, session.bags)
        return EXIT_FAILED
    except GraphError as e:
        print(f"fosusp up: the run failed: {' '.join(str(e).split())}", file=sys.stderr)
        return EXIT_FAILED
    _report(record)
    if stop.is_set():
        return EXIT_INTERRUPTED
    return EXIT_FAILED if record.failed else 0


def _drop_refused_bag(bag: Path | None, bags: Path) -> None:
    """Remove the bag a refused run left: it holds a manifest and no run (the refusal is printed).

    The recorder opens a run's bag before the actuator is asked (it must hold the first
    samples), so a refusal leaves one; a campaign keeps it for its index, ``fosusp up`` has
    nothing to keep. Only a folder of the session's own bags is removed.
    """
    import shutil

    if bag is None or bag.parent != bags or not bag.is_dir():
        return
    shutil.rmtree(bag, ignore_errors=True)
    with contextlib.suppress(OSError):
        bags.rmdir()  # the recorder made it for this run; left if it holds other runs


def _check_run_id(run_id: str | None, out: Path) -> None:
    """Refuse a ``--run-id`` that cannot name a new bag, before anything starts.

    Raises
    ------
    OutputError
        One line: the id is not a plain name, or ``out`` holds a run of that id already.
    """
    if run_id is None:
        return
    problem = run_id_problem(run_id)
    if problem is not None:
        raise OutputError(f"--run-id: {problem}")
    bag = out / "bags" / run_id
    if bag.exists():
        raise OutputError(f"--run-id {run_id}: {bag} holds a run already: choose another id or --run-dir")


def _manifest(spec: str | None, config: GraphConfig) -> dict[str, Any]:
    """What the bag's manifest says of a ``--run`` (speed, road seed, the bench YAML's hash)."""
    from fosusp_core.records import sha256_file

    if spec is None:
        return {}
    road = run_spec_from_yaml(spec).road
    out: dict[str, Any] = {}
    if isinstance(road.get("speed"), (int, float)):
        out["speed"] = float(road["speed"])
    if isinstance(road.get("seed"), int):
        out["road_seed"] = int(road["seed"])
    source = Path(config.source)
    if source.is_file():
        out["bench_config_sha256"] = sha256_file(source)
    return out


def _check_bench_file(bench: Path) -> None:
    """The lab bench file read as the preflight reads it, before the actuator's limits are taken from it.

    Raises
    ------
    ConfigError
        ``[bench-file] ...``, the line the preflight would print.
    """
    from bench_nodes.backends.bench_file import load_bench
    from bench_nodes.backends.nidaqmx_errors import BenchFileError

    try:
        load_bench(bench)
    except BenchFileError as e:
        raise ConfigError(f"[{e.kind}] {e}") from e


def _hardware_preflight(bench: Path) -> int | None:
    """Check the bench file and the hardware it names; None if all is there, else the exit code."""
    from bench_nodes.backends.nidaqmx_errors import NidaqmxError
    from bench_nodes.backends.nidaqmx_preflight import preflight

    try:
        report = preflight(bench)
    except NidaqmxError as e:
        print(f"fosusp up: [{e.kind}] {e}", file=sys.stderr, flush=True)
        return EXIT_BAD_INPUT
    print("fosusp up: hardware preflight passed", file=sys.stderr)
    for line in report.lines():
        print(f"  {line}", file=sys.stderr)
    sys.stderr.flush()
    return None


def _choice_error(args: argparse.Namespace) -> str:
    """What is wrong with the choice of bench, or "" if nothing."""
    if not (args.sim or args.hw):
        return (
            "choose the bench: --sim (the simulated bench) or --hw (the lab's INSTRON 8800 + NI cDAQ-9188, "
            "with --bench FILE)"
        )
    if args.bench is not None and not args.hw:
        return f"--bench {args.bench} is the lab bench file: it goes with --hw, not --sim"
    if args.emulate and not args.hw:
        return "--emulate is for the lab's graph (--hw); the simulated graph emulates as its config says"
    if args.hw and args.mode:
        return f"--mode {args.mode} is the simulated rig's pacing: the hardware runs on the cDAQ's sample clock"
    return ""


def _suspension(spec: str) -> str:
    """``--suspension``'s strut checked as the rig and the circuit model read it; a file's path made absolute.

    Raises
    ------
    ConfigError
        One line naming ``--suspension``: an unknown preset (with the known ones), or what is
        wrong in the file (its line, the key, the value, what is allowed).
    """
    from fosusp_core.quarter_car import preset, preset_name

    from fosusp_bringup.fileio import load_suspension

    name = preset_name(spec)
    if name is not None:
        try:
            preset(name)
        except FosuspError as e:
            raise ConfigError(f"--suspension {spec}: {e}") from e
        return spec
    try:
        load_suspension(spec)
    except ConfigError as e:
        raise ConfigError(f"--suspension {e}") from e
    # The graph reads a relative path from the repository folder; said in messages, so no "x/../y".
    return os.path.abspath(spec)


def _configured(args: argparse.Namespace) -> GraphConfig:
    """The graph settings of ``--config``, with ``--mode``, ``--executor`` and ``--suspension`` when given.

    Raises
    ------
    ConfigError
        One line; a file given with ``--config`` is named with the option.
    """
    try:
        config = load_config(args.config)
    except ConfigError as e:
        raise ConfigError(f"--config {e}" if args.config is not None else str(e)) from e
    changes: dict[str, Any] = {}
    if args.mode:
        changes["mode"] = args.mode
    if args.executor:
        changes["executor"] = args.executor
    if args.suspension:
        strut = changes["suspension"] = _suspension(args.suspension)
        # A node section's own suspension would outweigh the top-level one: it is replaced too.
        nodes = {n: {SUSPENSION.name: strut} for n in ("sim_rig", "circuit_model") if SUSPENSION.name in config.node(n)}
        if nodes:
            changes["nodes"] = nodes
    return config.with_(**changes) if changes else config


def _idle_status(graph: Graph) -> str:
    """The status line of a graph kept up without a run of its own: no run in progress is said so."""
    line = graph.status_line()
    run = graph.monitor.run_status if graph.monitor is not None else None
    try:
        running = run is not None and bool(run.run_id) and not RunState(int(run.state)).final
    except ValueError:  # a state this launcher does not know: not called idle
        running = True
    return line if running else f"{line} | {IDLE}"


def _serve(graph: Graph, stop: threading.Event) -> int:
    """Keep the graph up until ``stop``, a status line every ``STATUS_PERIOD_S``; a dead node ends it."""
    next_status = time.monotonic()
    while not stop.is_set():
        if time.monotonic() >= next_status:
            print(_idle_status(graph), file=sys.stderr, flush=True)
            next_status += STATUS_PERIOD_S
        dead = [n for n, code in graph.exit_codes().items() if code is not None]
        if dead:
            print(f"fosusp up: node {dead[0]} exited unexpectedly; shutting down", file=sys.stderr)
            return EXIT_FAILED
        # Not stop.wait(): the SIGINT handler sets ``stop`` in this same thread, and Event.set()
        # takes the lock Event.wait() holds when the signal lands inside it: the launcher hung
        # there for good, its nodes running (seen once in a test run, the stack read with gdb).
        time.sleep(0.05)
    print("fosusp up: stopping (interrupted)", file=sys.stderr, flush=True)
    return 0


def run(args: argparse.Namespace) -> int:
    wrong = _choice_error(args)
    if wrong:
        print(f"fosusp up: {wrong}", file=sys.stderr)
        return EXIT_BAD_INPUT
    bench: Path | None = None
    if args.hw:
        bench = args.bench if args.bench is not None else default_bench_path()
        if args.bench is None:
            print(f"fosusp up: --hw without --bench: using {bench}", file=sys.stderr)
    try:
        config = _configured(args)
        # The strut the rig and the circuit model will read: refused or warned about here, not by a node.
        rig = config.node_parameters("sim_rig", config.run_dir())
        warn_spec("up", str(rig.get(SUSPENSION.name, SUSPENSION.default)))  # a file may leave it to the node
        out = args.run_dir if args.run_dir is not None else config.run_dir()
        check_creatable(out, option="--run-dir")
        _check_run_id(args.run_id, out)
        if bench is not None:
            _check_bench_file(bench)
        # Emulation is checked before any hardware is touched: the refusal needs no driver.
        session = BenchSession(config, out=out, bench=bench, emulate=args.emulate)
        # The run as the actuator of this graph will plan it: a run it would refuse starts nothing.
        spec = _checked_run(args.run, session, config)
        manifest = _manifest(spec, config)
    except (ConfigError, OutputError, GraphError) as e:
        print(f"fosusp up: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if bench is not None:
        code = _hardware_preflight(bench)
        if code is not None:
            return code
        mode = "emulate" if session.graph.emulation is not None else "monitor (the built network on the motor)"
        print(f"fosusp up: circuit model in {mode} mode", file=sys.stderr, flush=True)
    what = f"hardware, {bench}" if bench is not None else config.mode
    return _bring_up(session, what=what, source=str(config.source), spec=spec, run_id=args.run_id, manifest=manifest)


def _bring_up(
    session: BenchSession, *, what: str, source: str, spec: str | None, run_id: str | None, manifest: dict[str, Any]
) -> int:
    """Start the session's graph, then play the run ``spec`` or serve until SIGINT/SIGTERM; stop it all."""
    stop = threading.Event()
    # The handler runs in the main thread: nothing in it may wait on a lock this thread can hold.
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    graph = session.graph
    names = ", ".join(n for n, _ in graph.nodes)
    print(f"fosusp up: starting {names} and the recorder ({what}, {source})", file=sys.stderr, flush=True)
    rig = "sim_rig" if any(n == "sim_rig" for n, _ in graph.nodes) else "circuit_model"
    print(f"fosusp up: suspension on the rig: {graph.parameters(rig)['suspension']}", file=sys.stderr, flush=True)
    print(f"fosusp up: node logs in {graph.log_dir}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    try:
        try:
            session.start()
        except GraphError as e:
            print(f"fosusp up: {e}", file=sys.stderr)
            bad = any(code == EXIT_BAD_INPUT for code in graph.exit_codes().values())
            return EXIT_BAD_INPUT if bad else EXIT_FAILED
        pids = ", ".join(f"{n} {p}" for n, p in graph.pids.items())
        print(f"fosusp up: graph up in {time.perf_counter() - t0:.1f} s (pids: {pids})", file=sys.stderr, flush=True)
        _print_scheduling(graph)
        if spec is not None:
            return _play(session, spec, run_id, manifest, stop)
        return _serve(graph, stop)
    finally:
        session.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
        for line in stopped_lines(graph):
            print(f"fosusp up: {line}", file=sys.stderr, flush=True)


def stopped_lines(graph: Graph) -> list[str]:
    """What ``fosusp up`` says after the shutdown of ``graph``.

    Parameters
    ----------
    graph : Graph
        A graph that has been shut down.

    Returns
    -------
    list of str
        A line per process the shutdown had to kill (why, and its log), then one for the
        shared memory: none left, or what was left behind and removed, and what is still left.
    """
    lines = list(graph.kill_reasons.values())
    removed = graph.reclaimed_shm
    left = [f for f in graph.leftover_shm if f not in removed]
    shm = [f"{len(removed)} shared-memory files left behind, removed: {removed}"] if removed else []
    shm += [f"{len(left)} shared-memory files left: {left}"] if left else []
    lines.append(f"all nodes stopped, {', '.join(shm) or 'no shared memory left'}")
    return lines
