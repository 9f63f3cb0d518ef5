"""The bench graph launcher: start the nodes as processes, bring them up, run, shut down.

There is no ``ros2 launch`` on pip, so this is the project's own, small and strict:

- :func:`load_config` reads ``config/bench_sim.yaml`` (units in its comments) into a
  :class:`BenchConfig`; :meth:`BenchConfig.node_parameters` gives each node its parameters.
- :class:`Graph` starts ``sim_rig``, ``daq``, ``circuit_model`` and ``actuator`` (:data:`NODES`;
  with a bench file, the lab's graph :data:`HW_NODES`: no simulated rig, daq_node on the NI-DAQmx
  backend, see :func:`hardware_parameters`) as separate processes
  (``python -m bench_nodes.<node> --ros-args --params-file FILE``), each in its own session
  (a Ctrl-C at the terminal reaches the launcher only, which then stops the run and the nodes in
  order) and tied to the launcher's life (``PR_SET_PDEATHSIG``; the nodes also stop
  when their parent is gone). It waits until every node's lifecycle services answer, configures
  and activates them, and runs bench runs through the actuator's run-control service.
- A transition that fails stops the bring-up with the node's own one-line reason
  (``node daq failed to configure: [driver-missing] ...``, from its /diagnostics status).
- Scheduling (:mod:`fosusp_bringup.scheduling`): when the loop runs on a wall clock
  (``mode: realtime``, or the lab's graph), the ``realtime:`` section gives nodes SCHED_FIFO
  priorities and CPUs and holds the CPU idle latency; in lockstep the ``lockstep:`` section
  places the nodes on CPUs and holds the idle latency (no priorities). ``nice`` applies in both.
  What the machine refuses is listed in :attr:`Graph.warnings`.
- :meth:`Graph.shutdown` ends a run in progress smoothly, stops every process with SIGINT (the
  nodes leave through their lifecycle and ``rclpy.shutdown``, which removes their Fast DDS
  shared memory), escalates to SIGKILL only after a timeout, and reports anything it had to kill.

The launcher talks to the graph through one rclpy node of its own (``fosusp_launcher``) in a
private context, spun in a background thread.
"""

from __future__ import annotations

import contextlib
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from fosusp_core.contract import (
    CIRCUIT_STATE_TOPIC,
    COMMAND_TOPIC,
    DAQ_STATUS_TOPIC,
    DIAGNOSTICS_TOPIC,
    ESTOP_SERVICE,
    EXECUTOR,
    FORCE_PER_CURRENT,
    LIVELINESS_LEASE,
    RATE_HZ,
    RIG_STATUS_TOPIC,
    RUN_DIR,
    RUN_STATUS_TOPIC,
    SAMPLES_TOPIC,
    START_RUN_SERVICE,
    STOP_RUN_SERVICE,
    SUMMARY_TOPIC,
    SUSPENSION,
    TRANSIENT_REFUSALS,
    Refusal,
    RunState,
)
from fosusp_core.errors import FosuspError
from fosusp_core.yaml_files import dump_yaml

from fosusp_bringup import project_root
from fosusp_bringup.fileio import ConfigError, read_yaml
from fosusp_bringup.host_steal import steal_s, steal_since
from fosusp_bringup.scheduling import (
    SECTIONS,
    CpuLatency,
    Scheduling,
    parse_scheduling,
    refused,
    scheduling_of,
)

if TYPE_CHECKING:
    from fosusp_bringup.emulation_gate import EmulationPlan

__all__ = [
    "NODES",
    "HW_NODES",
    "hardware_parameters",
    "GraphError",
    "BenchConfig",
    "load_config",
    "default_config_path",
    "RunResult",
    "Graph",
    "fastdds_segments",
    "private_ros_env",
    "free_domain",
    "domain_in_use",
]

NODES: tuple[tuple[str, str], ...] = (
    ("sim_rig", "bench_nodes.sim_rig_node"),
    ("daq", "bench_nodes.daq_node"),
    ("circuit_model", "bench_nodes.circuit_model_node"),
    ("actuator", "bench_nodes.actuator_node"),
)
"""Node name and module of every process of the simulated graph, in bring-up order."""
HW_NODES: tuple[tuple[str, str], ...] = tuple(n for n in NODES if n[0] != "sim_rig")
"""The lab's graph: the rig is the real one, daq_node runs the cDAQ (AI and the AO commands)."""
PLACED = (*(n for n, _ in NODES), "recorder")
"""The processes a scheduling section may place: the graph's nodes and the recorder started beside them."""

_TOP_KEYS = {
    "mode",
    "executor",
    "rate_hz",
    "suspension",
    "run_dir",
    "startup_timeout",
    "oustaloup",
    "force_per_current",
    "liveliness_lease",
    "nice",
    "realtime",
    "lockstep",
    "nodes",
}
_SHARED = {  # top-level key -> nodes that take it as a parameter (fosusp_core.contract's names)
    EXECUTOR.name: ("sim_rig", "daq", "circuit_model", "actuator"),
    RATE_HZ.name: ("sim_rig", "daq", "circuit_model", "actuator"),
    RUN_DIR.name: ("sim_rig", "daq", "circuit_model", "actuator"),
    "mode": ("sim_rig",),
    SUSPENSION.name: ("sim_rig", "circuit_model"),
    "oustaloup": ("sim_rig", "circuit_model"),  # the oustaloup.* section
    FORCE_PER_CURRENT.name: ("sim_rig", "circuit_model"),
    LIVELINESS_LEASE.name: ("sim_rig", "circuit_model", "daq"),  # daq: the AO reads /rig/circuit/state (hw)
}
_FINAL = {RunState.FINISHED: "finished", RunState.FAULT: "fault", RunState.ESTOP: "estop"}  # final state -> outcome
_READERS_OF_SAMPLES = frozenset({"daq", "circuit_model", "actuator"})
_WIRING: tuple[tuple[str, str, frozenset[str]], ...] = (
    (SAMPLES_TOPIC, "publishers", frozenset({"sim_rig"})),
    (SAMPLES_TOPIC, "subscriptions", _READERS_OF_SAMPLES),
    (CIRCUIT_STATE_TOPIC, "publishers", frozenset({"circuit_model"})),
    (CIRCUIT_STATE_TOPIC, "subscriptions", frozenset({"sim_rig"})),
    (COMMAND_TOPIC, "publishers", frozenset({"actuator"})),
    (COMMAND_TOPIC, "subscriptions", frozenset({"sim_rig"})),
    (RIG_STATUS_TOPIC, "subscriptions", frozenset({"actuator"})),
    (RUN_STATUS_TOPIC, "subscriptions", frozenset({"sim_rig", "daq", "circuit_model"})),
)
"""Endpoints every graph has once active: topic, kind, the nodes that must own one."""
_SETTLE_S = 0.3  # after discovery, for the writers' side of matching to catch up
_CONFIRM_AFTER_S = 3.0  # without an answer, ask whether the call took effect (a lost reply)
TEARDOWN_S = 10.0
"""Longest the launcher waits for its own DDS participant to be destroyed [s]."""
_HUNG: list[Any] = []  # contexts whose teardown hung: never destroyed, kept out of the collector


def teardown_hung() -> bool:
    """True once a launcher participant's teardown hung in this process (see :meth:`_Monitor.close`).

    Such a participant's threads are deadlocked, and destroying it again at interpreter exit
    (Fast DDS's participant factory does) would hang the exit too: the process must end with
    ``os._exit`` (the CLI and the test session do).
    """
    return bool(_HUNG)


class GraphError(FosuspError, RuntimeError):
    """The graph cannot be brought up or used; ``str()`` says which node and why."""


def default_config_path() -> Path:
    return project_root() / "config" / "bench_sim.yaml"


# ---------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class BenchConfig:
    """A parsed bench configuration (see ``config/bench_sim.yaml``).

    Attributes
    ----------
    data : dict
        The validated mapping: top-level settings and ``nodes.<name>`` parameter sections.
    source : str
        Where it came from (a path), for messages.
    """

    data: dict[str, Any]
    source: str = "<dict>"

    @property
    def mode(self) -> str:
        return str(self.data.get("mode", "lockstep"))

    @property
    def rate_hz(self) -> float:
        return float(self.data.get("rate_hz", 1000.0))

    @property
    def suspension(self) -> str:
        return str(self.data.get("suspension", "preset:fo_isd"))

    @property
    def startup_timeout(self) -> float:
        return float(self.data.get("startup_timeout", 60.0))

    def nice(self, name: str) -> int:
        """Scheduling niceness of node ``name``'s process (``nice.<name>``, 0 .. 19)."""
        return int(self.data.get("nice", {}).get(name, 0))

    def scheduling(self, section: str) -> Scheduling:
        """The ``realtime:`` or ``lockstep:`` section: that mode's scheduling (:mod:`fosusp_bringup.scheduling`)."""
        return parse_scheduling(self.data.get(section), self.source, list(PLACED), section=section)

    def run_dir(self) -> Path:
        p = Path(str(self.data.get("run_dir", "out/runs")))
        return p if p.is_absolute() else project_root() / p

    def node(self, name: str) -> dict[str, Any]:
        """The ``nodes.<name>`` section (a copy)."""
        return _deep_copy(self.data.get("nodes", {}).get(name, {}))

    def with_(self, **changes: Any) -> BenchConfig:
        """A copy with top-level keys replaced; ``nodes={'sim_rig': {...}}`` merges into the sections."""
        data = _deep_copy(self.data)
        nodes = changes.pop("nodes", None)
        for key, value in changes.items():
            if key not in _TOP_KEYS:
                raise ConfigError(f"{self.source}: unknown key {key!r}; allowed: {', '.join(sorted(_TOP_KEYS))}")
            data[key] = value
        if nodes:
            merged = data.setdefault("nodes", {})
            for name, section in nodes.items():
                merged[name] = _merge(merged.get(name, {}), section)
        return BenchConfig(_validated(data, self.source), self.source)

    def node_parameters(self, name: str, run_dir: Path) -> dict[str, Any]:
        """ROS parameters of node ``name`` (nested mappings become dotted names)."""
        params: dict[str, Any] = {}
        for key, nodes in _SHARED.items():
            if name in nodes and key in self.data:
                params[key] = _deep_copy(self.data[key])
        params["run_dir"] = str(run_dir)
        if name == "sim_rig":
            # The rig arms only once it sees every reader of its samples this graph has.
            params["expected_readers"] = ",".join(sorted(_READERS_OF_SAMPLES))
        if name == "circuit_model":
            # The guard pairs each command with the velocity it acts on: by default the loop delay
            # is the simulated drive's own (the lab's graph takes the bench file's declared one).
            drive = self.node("sim_rig").get("drive", {})
            if isinstance(drive, Mapping) and "delay" in drive:
                params["guard"] = {"loop_delay": drive["delay"]}
        suspension = params.get("suspension")
        if isinstance(suspension, str) and not suspension.startswith("preset:"):
            path = Path(suspension)
            params["suspension"] = str(path if path.is_absolute() else project_root() / path)
        return _merge(params, self.node(name))


def _deep_copy(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


def _merge(base: Mapping[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    out = _deep_copy(base)
    for k, v in extra.items():
        out[k] = _merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), Mapping) else _deep_copy(v)
    return out


def hardware_parameters(
    name: str, params: Mapping[str, Any], bench: Path, emulation: EmulationPlan | None = None
) -> dict[str, Any]:
    """Node ``name``'s parameters for the lab's graph, from its simulated-graph ``params``.

    daq_node gets the NI-DAQmx backend and the bench file; the actuator takes its limits from the
    bench file (its ``limits`` section is dropped: giving both is refused by the node) and sees
    the rig's ARMED on the DAQ's status, since the DAQ's AO plays its commands. The circuit
    model monitors the built network, whatever the graph settings say, unless ``emulation``
    is a checked plan (:func:`fosusp_bringup.emulation_gate.plan_emulation`): then it emulates,
    its guard pairs commands with the bench's declared delay, and on a hardware-timed
    single-point device it runs the loop there while the cDAQ's current output stays at 0 A.
    """
    out = _deep_copy(params)
    if name == "daq":
        out.update(backend="nidaqmx", bench=str(bench))
        if emulation is not None and emulation.hw_timed:
            out["drive_current"] = False
    elif name == "actuator":
        out.pop("limits", None)
        out.update(bench=str(bench), rig_status_topic=DAQ_STATUS_TOPIC)
    elif name == "circuit_model":
        out["mode"] = "monitor" if emulation is None else "emulate"
        if emulation is not None:
            out["guard"] = _merge(out.get("guard", {}), {"loop_delay": emulation.guard_delay})
            if emulation.hw_timed:
                out.update(io="hwtsp", bench=str(bench))
    return out


def _plan_emulation(config: BenchConfig, bench: Path) -> EmulationPlan:
    from fosusp_core.quarter_car import preset
    from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS

    from fosusp_bringup.emulation_gate import plan_emulation
    from fosusp_bringup.fileio import load_suspension

    spec = config.suspension
    path = Path(spec)
    if spec.startswith("preset:"):
        car = preset(spec.removeprefix("preset:"))
    else:
        car = load_suspension(path if path.is_absolute() else project_root() / path)
    osc = config.data.get("oustaloup", {})

    cells = int(osc.get("cells", DEFAULT_CELLS))
    band = (float(osc.get("band_low", DEFAULT_BAND[0])), float(osc.get("band_high", DEFAULT_BAND[1])))
    return plan_emulation(car, bench, cells=cells, band=band)


def _validated(data: Any, source: str) -> dict[str, Any]:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a mapping of bench settings (mode, rate_hz, nodes, ...)")
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(f"{source}: unknown key {key!r}; allowed: {', '.join(sorted(_TOP_KEYS))}")
    if data.get("mode", "lockstep") not in ("lockstep", "realtime"):
        raise ConfigError(f"{source}: mode = {data['mode']!r} is not allowed: must be 'lockstep' or 'realtime'")
    if data.get("executor", "events") not in ("events", "single_threaded"):
        raise ConfigError(
            f"{source}: executor = {data['executor']!r} is not allowed: must be 'events' or 'single_threaded'"
        )
    nodes = data.get("nodes", {}) or {}
    known = [n for n, _ in NODES]
    if not isinstance(nodes, Mapping):
        raise ConfigError(f"{source}: nodes must be a mapping of node name -> parameters ({', '.join(known)})")
    for name, section in nodes.items():
        if name not in known:
            raise ConfigError(f"{source}: unknown node {name!r} under nodes; known: {', '.join(known)}")
        if not isinstance(section, Mapping):
            raise ConfigError(f"{source}: nodes.{name} must be a mapping of parameters")
    nice = data.get("nice", {}) or {}
    if not isinstance(nice, Mapping):
        raise ConfigError(f"{source}: nice must map node names to niceness 0 .. 19")
    for name, value in nice.items():
        if name not in known:
            raise ConfigError(f"{source}: unknown node {name!r} under nice; known: {', '.join(known)}")
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 19:
            raise ConfigError(f"{source}: nice.{name} = {value!r} is not allowed: must be an integer 0 .. 19")
    for section in SECTIONS:
        parse_scheduling(data.get(section), source, list(PLACED), section=section)
    timeout = data.get("startup_timeout", 60.0)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not 1.0 <= timeout <= 600.0:
        raise ConfigError(f"{source}: startup_timeout = {timeout!r} is not allowed: must be 1 .. 600 s")
    out = _deep_copy(data)
    out["nodes"] = _deep_copy(nodes)
    return out


def load_config(path: str | os.PathLike[str] | None = None) -> BenchConfig:
    """Read a bench configuration YAML (default ``config/bench_sim.yaml``).

    Raises
    ------
    ConfigError
        One line naming the file and what is wrong. Node parameter values are checked by the
        nodes themselves at start-up (descriptor ranges), and a bad one stops the bring-up with
        the node's message.
    """
    p = Path(path) if path is not None else default_config_path()
    data, _ = read_yaml(p)
    if data is None:
        raise ConfigError(f"{p}: empty file, expected bench settings")
    return BenchConfig(_validated(data, str(p)), str(p))


# ---------------------------------------------------------------------------- environment
def private_ros_env(base: Mapping[str, str] | None = None, *, log_dir: Path | None = None) -> dict[str, str]:
    """An environment for a private graph: loopback discovery only and a random domain.

    Used by ``fosusp demo`` (a demo has no business on the lab network); ``fosusp up`` keeps
    the caller's ROS_DOMAIN_ID and discovery range when they are set.
    """
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(free_domain())
    if log_dir is not None:
        env["ROS_LOG_DIR"] = str(log_dir)
    env.setdefault("HOME", str(log_dir or tempfile.gettempdir()))
    return env


def _bound_udp_ports() -> set[int]:
    ports: set[int] = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        with contextlib.suppress(OSError):
            for line in Path(table).read_text().splitlines()[1:]:
                local = line.split()[1]
                ports.add(int(local.rsplit(":", 1)[1], 16))
    return ports


def domain_in_use(domain_id: int, ports: set[int] | None = None) -> bool:
    """Whether a DDS participant of ``domain_id`` runs on this machine.

    Every participant binds unicast ports in its domain's block (RTPS port mapping:
    ``7400 + 250 * domain`` .. ``+ 249``), so a bound UDP port there means the domain is taken.
    """
    base = 7400 + 250 * domain_id
    bound = _bound_udp_ports() if ports is None else ports
    return any(base <= p < base + 250 for p in bound)


def free_domain(low: int = 1, high: int = 101) -> int:
    """A random ROS_DOMAIN_ID in ``low .. high`` that no participant on this machine uses.

    Two private graphs that drew the same domain would answer each other's services (seen: a
    bring-up told by another graph's rig that its configure failed). Falls back to any domain
    of the range when all are taken.
    """
    rng = random.SystemRandom()
    ports = _bound_udp_ports()
    free = [d for d in range(low, high + 1) if not domain_in_use(d, ports)]
    return rng.choice(free) if free else rng.randint(low, high)


def fastdds_segments() -> set[str]:
    """Names of the Fast DDS shared-memory files under /dev/shm (to check none are left behind)."""
    shm = Path("/dev/shm")
    if not shm.is_dir():
        return set()
    return {p.name for pattern in ("fastdds_*", "sem.fastdds_*") for p in shm.glob(pattern)}


def shared_memory_of(pid: int) -> set[str]:
    """The /dev/shm files process ``pid`` has mapped or open (its Fast DDS segments, locks, semaphores)."""
    found: set[str] = set()
    with contextlib.suppress(OSError):
        for line in Path(f"/proc/{pid}/maps").read_text().splitlines():
            path = line.split(maxsplit=5)[-1] if line.count(" ") >= 5 else ""
            if path.startswith("/dev/shm/"):
                found.add(path.removesuffix(" (deleted)"))
    with contextlib.suppress(OSError):
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            with contextlib.suppress(OSError):
                target = os.readlink(fd)
                if target.startswith("/dev/shm/"):
                    found.add(target.removesuffix(" (deleted)"))
    return found


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class RunResult:
    """How a run ended: its outcome and every node's summary (the data is in its bag: the session's record).

    Attributes
    ----------
    run_id : str
        The run's id (its folder under the run directory).
    accepted : bool
        False if the actuator refused the run (``message`` says why: an unsafe profile names the
        first offending time and value); nothing moved then.
    outcome : str
        ``"finished"``, ``"estop"``, ``"fault"``, ``"refused"`` or ``"timeout"``.
    reason : str
        Why the run ended as it did (the fault's reason for a failed run).
    message : str
        The actuator's answer to the start request.
    summaries : dict
        Node name -> its run summary (from ``/rig/run/summary``), for the nodes that gave one.
    wall_time : float
        Wall time from the start request to the end of the run [s].
    folder : Path
        The run's folder.
    duration : float
        Planned length of the run, ramps included [s of bench time].
    t_start : float
        ``time.perf_counter()`` at the start request (launcher process).
    """

    run_id: str
    accepted: bool
    outcome: str
    reason: str
    message: str
    summaries: dict[str, dict[str, Any]] = field(default_factory=dict)
    wall_time: float = 0.0
    folder: Path = Path()
    duration: float = 0.0
    t_start: float = 0.0
    refusal: Refusal = Refusal.ACCEPTED
    """Why the run was refused (:class:`fosusp_core.contract.Refusal`); ``ACCEPTED`` otherwise."""

    @property
    def failed(self) -> bool:
        return self.outcome != "finished"

    def sequence_gaps(self) -> dict[str, int]:
        """``node.stream`` -> sequence gaps seen by that node in this run."""
        out: dict[str, int] = {}
        for node, summary in self.summaries.items():
            for stream, n in summary.get("sequence_gaps", {}).items():
                out[f"{node}.{stream}"] = int(n)
        return out


@dataclass
class _Proc:
    name: str
    module: str
    popen: subprocess.Popen[bytes]
    log: Path


# ---------------------------------------------------------------------------- the launcher's node
class _Monitor:
    """The launcher's own rclpy node in a private context, spun in a daemon thread."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from bench_nodes.qos import DIAGNOSTICS, STATUS, SUMMARY
        from diagnostic_msgs.msg import DiagnosticArray
        from fosusp_interfaces.msg import RigStatus, RunSummary
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("fosusp_launcher", context=self.ctx)
        self._clients: dict[tuple[str, Any], tuple[Any, float]] = {}
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        status_qos, diag_qos = STATUS, DIAGNOSTICS
        self.lock = threading.Lock()
        self.rig_status: Any = None
        self.daq_status: Any = None
        self.run_status: Any = None
        self.final: dict[str, Any] = {}  # run id -> final actuator status
        self.diagnostics: dict[str, dict[str, str]] = {}
        self.summaries: dict[str, dict[str, dict[str, Any]]] = {}  # run id -> node -> its summary
        self.listeners: list[Callable[[str, Any], None]] = []
        """Called with (source, RigStatus) on every status message: ``rig``, ``daq`` or ``run``."""
        self.changed = threading.Condition(self.lock)
        self.node.create_subscription(RigStatus, RIG_STATUS_TOPIC, self._on_rig, status_qos)
        self.node.create_subscription(RigStatus, DAQ_STATUS_TOPIC, self._on_daq, status_qos)
        self.node.create_subscription(RigStatus, RUN_STATUS_TOPIC, self._on_run, status_qos)
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diag, diag_qos)
        self.node.create_subscription(RunSummary, SUMMARY_TOPIC, self._on_summary, SUMMARY)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, name="fosusp-launcher-spin", daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # the context was shut down under us: stop quietly
                if self._stop.is_set():
                    return
                raise

    def _on_rig(self, msg: Any) -> None:
        with self.changed:
            self.rig_status = msg
            self.changed.notify_all()
        self._tell("rig", msg)

    def _on_daq(self, msg: Any) -> None:
        with self.changed:
            self.daq_status = msg
            self.changed.notify_all()
        self._tell("daq", msg)

    def _on_run(self, msg: Any) -> None:
        with self.changed:
            self.run_status = msg
            if msg.state in _FINAL and msg.run_id:
                self.final[msg.run_id] = msg
            self.changed.notify_all()
        self._tell("run", msg)

    def _tell(self, source: str, msg: Any) -> None:
        for listener in list(self.listeners):
            listener(source, msg)

    def _on_summary(self, msg: Any) -> None:
        import json

        with self.changed:
            self.summaries.setdefault(str(msg.run_id), {})[str(msg.node)] = json.loads(msg.summary_json)
            self.changed.notify_all()

    def _on_diag(self, msg: Any) -> None:
        with self.lock:
            for st in msg.status:
                self.diagnostics[st.name.lstrip("/")] = {kv.key: kv.value for kv in st.values} | {
                    "_level": str(int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else st.level),
                    "_message": st.message,
                }

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        with self.changed:
            while not predicate():
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self.changed.wait(min(left, 0.1))
        return True

    def call(
        self,
        srv_type: Any,
        name: str,
        request: Any,
        timeout: float,
        check: Callable[[], None] | None = None,
        confirm: Callable[[], Any] | None = None,
    ) -> Any:
        """Call a service; ``check`` runs every 0.1 s while waiting and may raise (a dead node).

        One client per service, kept for the launcher's life. ``wait_for_service`` only says that
        this side has matched; the server's reply writer matches this client's reader a little
        later, and a reply sent before that is lost (seen: "failed to send response (timeout):
        client will not receive response" in the rig's log, and a bring-up waiting 56 s for its
        configure). So a client is not used before it is ``_SETTLE_S`` old (:meth:`prepare`
        makes the e-stop's and the run controls' at bring-up, so they never wait). The settling
        time is not a bound on a loaded machine (a recorder's configure reply was lost that way
        once more): ``confirm``, when given, is asked every second after ``_CONFIRM_AFTER_S``
        without an answer and may return the answer the lost reply would have carried.
        """
        end = time.monotonic() + timeout
        client, created = self.prepare(srv_type, name)
        while not client.wait_for_service(timeout_sec=0.1):
            if check is not None:
                check()
            if time.monotonic() > end:
                raise GraphError(f"service {name} is not available after {timeout:g} s")
        time.sleep(max(0.0, created + _SETTLE_S - time.monotonic()))
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        next_confirm = time.monotonic() + _CONFIRM_AFTER_S
        while not done.wait(0.1):
            if check is not None:
                check()
            if confirm is not None and time.monotonic() > next_confirm:
                confirmed = confirm()
                if confirmed is not None:
                    return confirmed
                next_confirm = time.monotonic() + 1.0
            if time.monotonic() > end:
                raise GraphError(f"service {name} did not answer within {timeout:g} s")
        return future.result()

    def prepare(self, srv_type: Any, name: str) -> tuple[Any, float]:
        """The client of service ``name`` and when it was made (made now if it does not exist)."""
        key = (name, srv_type)
        if key not in self._clients:
            self._clients[key] = (self.node.create_client(srv_type, name), time.monotonic())
        return self._clients[key]

    def change_state(self, node: str, transition: int, timeout: float, check: Callable[[], None] | None = None) -> bool:
        """Ask ``node`` for a lifecycle ``transition``; True when it reports success.

        A lost reply is caught by asking the node's state: a node already in the transition's
        goal state has made it.
        """
        from lifecycle_msgs.msg import State, Transition
        from lifecycle_msgs.srv import ChangeState, GetState

        goal = {
            Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
            Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
            Transition.TRANSITION_DEACTIVATE: State.PRIMARY_STATE_INACTIVE,
            Transition.TRANSITION_CLEANUP: State.PRIMARY_STATE_UNCONFIGURED,
        }.get(transition)

        def confirm() -> Any:
            try:
                state = self.call(GetState, f"/{node}/get_state", GetState.Request(), 1.0, check)
            except GraphError:
                return None
            if goal is not None and int(state.current_state.id) == goal:
                return ChangeState.Response(success=True)
            return None

        req = ChangeState.Request()
        req.transition.id = transition
        return bool(self.call(ChangeState, f"/{node}/change_state", req, timeout, check, confirm).success)

    def close(self) -> bool:
        """Destroy the node and the context; False if that did not end within :data:`TEARDOWN_S`.

        Fast DDS can deadlock two of a participant's own threads when a remote writer goes away
        while the participant announces itself (its PDP lock against its event thread; seen once
        here as a shutdown that never returned, the pattern of eProsima/Fast-DDS#6502). The
        teardown then never ends: it runs in a daemon thread, and a hung one is reported and
        left (the participant's shared memory stays until the process exits).
        """
        import rclpy

        self._stop.set()
        self.thread.join(timeout=2.0)
        done = threading.Event()

        def teardown() -> None:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
            if self.ctx.ok():
                rclpy.shutdown(context=self.ctx)
            # Finalise the context now, not when a garbage collection gets to it: that deletes
            # the participant and with it the launcher's shared-memory segments.
            self.ctx.destroy()
            done.set()

        threading.Thread(target=teardown, name="fosusp-launcher-teardown", daemon=True).start()
        if done.wait(TEARDOWN_S):
            return True
        _HUNG.append(self.ctx)
        return False


# ---------------------------------------------------------------------------- the graph
class Graph:
    """The simulated bench graph as separate processes (see the module notes).

    Parameters
    ----------
    config : BenchConfig
        The bench configuration.
    env : mapping, optional
        Environment of the node processes (default: this process's, with loopback-only
        discovery unless ROS_AUTOMATIC_DISCOVERY_RANGE is set). Its ROS_DOMAIN_ID is used by the
        launcher's own node too.
    run_dir : Path, optional
        Where runs are written (default the configuration's ``run_dir``).
    log_dir : Path, optional
        Where each node's output goes (``<name>.log``); default a folder under ``run_dir``.
    bench : Path, optional
        A lab bench file (``config/bench_cdaq9188.yaml``): bring up the hardware graph
        (:data:`HW_NODES`, :func:`hardware_parameters`) instead of the simulated one. Run the
        hardware preflight first (``fosusp up --hw`` does).
    emulate : bool
        With ``bench``: emulate the network instead of monitoring the built one. Checked here:
        :class:`~fosusp_bringup.emulation_gate.EmulationRefused` (a :class:`GraphError`) when
        the bench's loop delay is beyond the strut's margins.

    Examples
    --------
    >>> with Graph(load_config()) as g:  # doctest: +SKIP
    ...     result = g.run({"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 20.0}})
    """

    def __init__(
        self,
        config: BenchConfig,
        *,
        env: Mapping[str, str] | None = None,
        run_dir: Path | None = None,
        log_dir: Path | None = None,
        bench: Path | None = None,
        emulate: bool = False,
    ) -> None:
        self.config = config
        self.bench = Path(bench).resolve() if bench is not None else None
        self.emulation: EmulationPlan | None = None
        """The checked emulation of the lab's graph (None: the circuit model monitors)."""
        if emulate:
            if self.bench is None:
                raise GraphError("emulate=True goes with bench=...: the simulated graph's mode is its config's")
            self.emulation = _plan_emulation(config, self.bench)
        self.nodes = HW_NODES if self.bench is not None else NODES
        base = dict(os.environ if env is None else env)
        base.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        base.setdefault("PYTHONUNBUFFERED", "1")
        self.env = base
        self.domain_id = int(base.get("ROS_DOMAIN_ID", "0") or 0)
        self.run_dir = Path(run_dir) if run_dir is not None else config.run_dir()
        self.log_dir = Path(log_dir) if log_dir is not None else self.run_dir / ".logs"
        self.procs: dict[str, _Proc] = {}
        self.killed: list[str] = []
        self.forced: list[str] = []
        """Nodes :meth:`shutdown` had to SIGKILL (a failed :meth:`start` shuts down too)."""
        self.shutdown_at = 0.0
        """When the last :meth:`shutdown` began (``time.time``) [s]."""
        self.monitor: _Monitor | None = None
        self._params_dir: tempfile.TemporaryDirectory[str] | None = None
        self._active_run: str | None = None
        self.started_at = 0.0
        self._steal_at_start: dict[str, float] = {}
        self.paced = self.bench is not None or config.mode == "realtime"
        """The loop runs on a wall clock (realtime mode, or the lab's hardware)."""
        self.section = "realtime" if self.paced else "lockstep"
        """The scheduling section that applies: ``realtime`` when paced, else ``lockstep``."""
        self.schedule = config.scheduling(self.section)
        """That section, as applied (on the lab's graph the DAQ takes the rig's place)."""
        if self.bench is not None:
            self.schedule = self.schedule.for_hardware()
        self.scheduling: dict[str, str] = {}
        """Per node, the scheduling its process got (:func:`~fosusp_bringup.scheduling.scheduling_of`)."""
        self.warnings: list[str] = []
        """What the bring-up could not do as configured (a refused priority, CPU or idle latency), one line each."""
        if self.schedule.priority and config.data.get("executor", "events") == "single_threaded":
            self.warnings.append(
                "executor single_threaded with realtime priorities: the loop then takes more CPU than the "
                "machine has to spare, and the nodes left at normal priority (the DAQ's record, a recorder) "
                "lose samples (docs/PERFORMANCE.md); use the events executor"
            )
        self._cpu_latency: CpuLatency | None = None
        self.shm_files: set[str] = set()
        """/dev/shm files seen in use by the graph's processes and the launcher's own node."""
        self.shm_by_process: dict[str, set[str]] = {}
        """The same, per node name (and ``launcher``): the files each process had mapped or open."""
        self.leftover_shm: list[str] = []
        """Those of :attr:`shm_files` left after :meth:`shutdown` that nobody uses: empty after a clean
        shutdown; a SIGKILLed node's files otherwise (then removed: :attr:`reclaimed_shm`)."""
        self.reclaimed_shm: list[str] = []
        """Those of :attr:`leftover_shm` that :meth:`shutdown` removed."""
        self.leftover_made: dict[str, float] = {}
        """Per left file, when it was last made or resized, after the shutdown began [s] (negative: before)."""
        self.shared_shm: list[str] = []
        """Those of :attr:`shm_files` another process on the machine still uses after :meth:`shutdown`."""

    @property
    def cpu_latency_held(self) -> bool:
        """The CPU idle latency of the applied section is being held (between start and shutdown)."""
        return self._cpu_latency is not None and self._cpu_latency.held

    # ------------------------------------------------------------------ bring-up
    def __enter__(self) -> Graph:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def _enter(self) -> None:
        """Make the folders and put this process's own ROS participant into the graph's domain."""
        self.started_at = time.monotonic()
        self._steal_at_start = steal_s()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        # The launcher's own participant must discover like the nodes: same range, same domain.
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = self.env["ROS_AUTOMATIC_DISCOVERY_RANGE"]
        for key in ("ROS_LOG_DIR", "HOME"):
            if key in self.env:
                os.environ.setdefault(key, self.env[key])

    def start(self) -> None:
        """Start every node process, wait until all are up, configure and activate them.

        Raises
        ------
        GraphError
            If a node exits during bring-up (its message, e.g. a bad parameter, is quoted), or
            does not come up or activate within ``startup_timeout``. The processes already
            started are shut down before the error is raised.
        """
        self._enter()
        self._params_dir = tempfile.TemporaryDirectory(prefix="fosusp-params-")
        if self.schedule.cpu_latency is not None:
            self._cpu_latency = CpuLatency(self.schedule.cpu_latency)
            if self._cpu_latency.error:
                self.warnings.append(self._cpu_latency.error)
        try:
            for name, module in self.nodes:
                self._spawn(name, module)
            self._shm_before = fastdds_segments()
            mine_before = shared_memory_of(os.getpid())
            self.monitor = _Monitor(self.domain_id)
            self._bring_up()
            self._launcher_shm = shared_memory_of(os.getpid()) - mine_before
            self._note_shm()
        except BaseException:
            self.shutdown()
            raise

    def _note_shm(self, only: str | None = None) -> None:
        # Only Fast DDS files this graph created: a domain's port files may be shared with other
        # participants on the machine, and files that were there before belong to someone else.
        before = {f"/dev/shm/{n}" for n in getattr(self, "_shm_before", set())}

        def ours(found: set[str]) -> set[str]:
            return {f for f in found if Path(f).name.startswith(("fastdds_", "sem.fastdds_"))} - before

        seen = {} if only else {"launcher": ours(set(getattr(self, "_launcher_shm", set())))}
        for name, p in self.procs.items():
            if (only is None or name == only) and p.popen.poll() is None:
                seen[name] = ours(shared_memory_of(p.popen.pid))
        for name, files in seen.items():
            self.shm_by_process.setdefault(name, set()).update(files)
            self.shm_files |= files

    def _held_by_others(self, files: set[str]) -> set[str]:
        """Those of ``files`` some other process on the machine has mapped or open."""
        held: set[str] = set()
        me = os.getpid()
        for proc in Path("/proc").iterdir():
            if proc.name.isdigit() and int(proc.name) != me:
                held |= shared_memory_of(int(proc.name)) & files
        return held

    def _account_shm(self, reclaim: bool) -> None:
        """Sort the graph's shared-memory files after shutdown: gone, shared, or left over.

        Fast DDS removes a participant's segments when it is destroyed, so a node that exits
        cleanly leaves none. A SIGKILLed one leaves its data segment, lock files and its share of
        the domain's port files. Every file of the graph's that no other process uses is listed
        in :attr:`leftover_shm` and, with ``reclaim``, removed (:attr:`reclaimed_shm`). A file
        another process still uses (a port file shared with another graph on the machine) is not
        this graph's to remove, and is listed in :attr:`shared_shm`. (This process may still map
        a dead writer's segment it read from; unlinking the name leaves that valid.)
        """
        existing = {f for f in self.shm_files if Path(f).exists()}
        held = self._held_by_others(existing) if existing else set()
        self.shared_shm = sorted(held)
        self.leftover_shm = sorted(existing - held)
        self.leftover_made = {}
        for f in self.leftover_shm:
            with contextlib.suppress(OSError):
                self.leftover_made[f] = os.stat(f).st_ctime - self.shutdown_at
        if reclaim:
            for f in self.leftover_shm:
                with contextlib.suppress(OSError):
                    os.unlink(f)
        self.reclaimed_shm = sorted(f for f in self.leftover_shm if not Path(f).exists())

    def parameters(self, name: str) -> dict[str, Any]:
        """The ROS parameters node ``name`` is started with (on the lab's graph, :func:`hardware_parameters`)."""
        params = self.config.node_parameters(name, self.run_dir)
        if self.bench is not None:
            params = hardware_parameters(name, params, self.bench, self.emulation)
        return params

    def _spawn(self, name: str, module: str) -> None:
        assert self._params_dir is not None
        params = self.parameters(name)
        pfile = Path(self._params_dir.name) / f"{name}.yaml"
        pfile.write_text(yaml.safe_dump({f"/{name}": {"ros__parameters": params}}, sort_keys=True), encoding="utf-8")
        log = self.log_dir / f"{name}.log"
        out = log.open("wb")
        rt = self.schedule
        try:
            popen = subprocess.Popen(
                [sys.executable, "-m", module, "--ros-args", "--params-file", str(pfile)],
                env=self.env,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,  # Ctrl-C at the terminal goes to the launcher only
                preexec_fn=rt.setup_for(name, self.config.nice(name)),  # noqa: PLW1509 (prctl, nice, scheduler)
            )
        finally:
            out.close()
        self.procs[name] = _Proc(name, module, popen, log)
        got = self.scheduling[name] = scheduling_of(popen.pid)
        self.warnings += refused(name, rt, got)

    def _tail(self, name: str, lines: int = 6) -> str:
        try:
            text = self.procs[name].log.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return ""
        kept = [ln for ln in text.strip().splitlines() if ln.strip()][-lines:]
        return " | ".join(kept)

    def _check_alive(self) -> None:
        for name, p in self.procs.items():
            rc = p.popen.poll()
            if rc is not None and name not in self.killed:
                raise GraphError(f"node {name} exited with code {rc} during bring-up: {self._tail(name)}")

    def _bring_up(self) -> None:
        from fosusp_interfaces.srv import EStop, StartRun, StopRun
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import GetState

        assert self.monitor is not None
        for srv_type, srv in ((EStop, ESTOP_SERVICE), (StopRun, STOP_RUN_SERVICE), (StartRun, START_RUN_SERVICE)):
            self.monitor.prepare(srv_type, srv)  # matched by the time they are needed
        deadline = self.started_at + self.config.startup_timeout
        for name in self.procs:
            while True:
                self._check_alive()
                left = deadline - time.monotonic()
                if left <= 0:
                    raise GraphError(f"node {name} did not come up within {self.config.startup_timeout:g} s")
                client = self.monitor.node.create_client(GetState, f"/{name}/get_state")
                try:
                    if client.wait_for_service(timeout_sec=min(0.5, left)):
                        break
                finally:
                    self.monitor.node.destroy_client(client)
        for label, tid in (
            ("configure", Transition.TRANSITION_CONFIGURE),
            ("activate", Transition.TRANSITION_ACTIVATE),
        ):
            for name in self.procs:
                self._check_alive()
                left = max(1.0, deadline - time.monotonic())
                if not self.monitor.change_state(name, tid, left, check=self._check_alive):
                    raise GraphError(f"node {name} failed to {label}: {self._failure(name)}")
        # Everything is active once the rig reports ARMED.
        if not self.monitor.wait_for(self._armed, max(1.0, deadline - time.monotonic())):
            raise GraphError(f"the {self._armed_what} did not report ARMED after activation")

    @property
    def _armed_what(self) -> str:
        return "DAQ" if self.bench is not None else "rig"

    def _armed(self) -> bool:
        """The rig (simulated) or the DAQ (hardware: its AO is the rig's input) reports ARMED."""
        m = self.monitor
        if m is None:
            return False
        status = m.daq_status if self.bench is not None else m.rig_status
        return status is not None and int(status.state) == RunState.ARMED

    def _failure(self, name: str, wait: float = 1.0) -> str:
        """Why node ``name``'s transition failed: its one-line /diagnostics ERROR, else its log's tail."""
        m = self.monitor
        if m is not None:
            end = time.monotonic() + wait
            while time.monotonic() < end:
                with m.lock:
                    d = dict(m.diagnostics.get(name, {}))
                if d.get("_level") == "2" and d.get("_message"):
                    return d["_message"]
                time.sleep(0.02)
        return self._tail(name)

    # ------------------------------------------------------------------ runs
    def start_run(self, spec: Mapping[str, Any] | str, run_id: str | None = None, timeout: float = 30.0) -> RunResult:
        """Ask the actuator to start a run; returns at once (use :meth:`wait_run`).

        The returned result is final only if the run was refused (``accepted`` False).
        """
        from fosusp_interfaces.srv import StartRun

        assert self.monitor is not None, "start() the graph first"
        rid = run_id or time.strftime("run-%Y%m%d-%H%M%S-") + f"{random.SystemRandom().randrange(16**4):04x}"
        req = StartRun.Request()
        req.run_id = rid
        req.spec_yaml = spec if isinstance(spec, str) else dump_yaml(dict(spec))
        t0 = time.perf_counter()
        end = time.monotonic() + timeout
        while True:
            resp = self.monitor.call(StartRun, START_RUN_SERVICE, req, timeout, check=self._check_alive)
            # Right after bring-up the actuator may not have the rig's or the DAQ's ARMED status
            # yet (each subscriber matches on its own time): that refusal is transient, try again.
            if resp.accepted or Refusal(resp.code) not in TRANSIENT_REFUSALS or time.monotonic() > end:
                break
            time.sleep(0.1)
        if not resp.accepted:
            return RunResult(
                rid, False, "refused", resp.message, resp.message, folder=self.run_dir / rid, refusal=Refusal(resp.code)
            )
        self._active_run = rid
        return RunResult(
            rid, True, "running", "", resp.message, folder=self.run_dir / rid, duration=float(resp.duration), t_start=t0
        )

    def wait_run(self, started: RunResult, timeout: float | None = None) -> RunResult:
        """Wait for a started run to end and collect what every node wrote about it."""
        if not started.accepted:
            return started
        assert self.monitor is not None
        rid = started.run_id
        t0 = started.t_start
        limit = timeout if timeout is not None else 60.0 + 10.0 * started.duration
        folder = self.run_dir / rid
        ended = self.monitor.wait_for(lambda: self.monitor is not None and rid in self.monitor.final, limit)
        wall = time.perf_counter() - t0
        self._active_run = None
        if not ended:
            return RunResult(
                rid,
                True,
                "timeout",
                f"no end of run within {limit:g} s",
                started.message,
                wall_time=wall,
                folder=folder,
            )
        final = self.monitor.final[rid]
        outcome, reason = _FINAL[int(final.state)], str(final.reason)
        summaries = self._collect(rid)
        rig = summaries.get("sim_rig", {})
        if outcome == "finished" and rig.get("outcome") == "fault":
            outcome, reason = "fault", str(rig.get("reason", ""))
        return RunResult(
            rid,
            True,
            outcome,
            reason,
            started.message,
            summaries,
            wall,
            folder,
            started.duration,
            t0,
        )

    def run(self, spec: Mapping[str, Any] | str, run_id: str | None = None, timeout: float | None = None) -> RunResult:
        """Start a run and wait for its end (see :meth:`start_run`, :meth:`wait_run`)."""
        return self.wait_run(self.start_run(spec, run_id), timeout)

    def _collect(self, run_id: str, wait: float = 60.0) -> dict[str, dict[str, Any]]:
        """Every live node's summary of the run, as it came on ``/rig/run/summary`` (waiting up to
        ``wait`` for the stragglers: the DAQ's record may trail a lockstep run on a loaded machine)."""
        m = self.monitor
        assert m is not None

        def complete() -> bool:
            alive = {n for n, p in self.procs.items() if p.popen.poll() is None}
            got = m.summaries.get(run_id, {})
            return all(n in got for n, _ in self.nodes if n in alive)

        m.wait_for(complete, wait)
        with m.lock:
            return {n: dict(v) for n, v in m.summaries.get(run_id, {}).items()}

    def estop(self, reason: str = "e-stop from the launcher", timeout: float = 5.0) -> Any:
        """Call the actuator's e-stop; returns its response (``rest_within`` [s])."""
        from fosusp_interfaces.srv import EStop

        assert self.monitor is not None
        req = EStop.Request()
        req.reason = reason
        return self.monitor.call(EStop, ESTOP_SERVICE, req, timeout)

    def stop_run(self, reason: str = "stopped from the launcher", timeout: float = 5.0) -> Any:
        """Ask the actuator to end the run smoothly (reported as stopped, not failed)."""
        from fosusp_interfaces.srv import StopRun

        assert self.monitor is not None
        req = StopRun.Request()
        req.reason = reason
        return self.monitor.call(StopRun, STOP_RUN_SERVICE, req, timeout)

    def set_parameters(self, node: str, values: Mapping[str, Any], timeout: float = 5.0) -> list[tuple[bool, str]]:
        """Set parameters of a running node; returns ``(successful, reason)`` per value."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        assert self.monitor is not None
        req = SetParameters.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        resp = self.monitor.call(SetParameters, f"/{node}/set_parameters", req, timeout)
        return [(bool(r.successful), str(r.reason)) for r in resp.results]

    def transition(self, node: str, label: str, timeout: float = 10.0) -> bool:
        """Trigger a lifecycle transition (``configure``, ``activate``, ``deactivate``, ``cleanup``)."""
        from lifecycle_msgs.msg import Transition

        assert self.monitor is not None
        ids = {
            "configure": Transition.TRANSITION_CONFIGURE,
            "activate": Transition.TRANSITION_ACTIVATE,
            "deactivate": Transition.TRANSITION_DEACTIVATE,
            "cleanup": Transition.TRANSITION_CLEANUP,
        }
        return self.monitor.change_state(node, ids[label], timeout)

    def reconfigure(self, values: Mapping[str, Mapping[str, Any]], timeout: float = 30.0) -> None:
        """Change node parameters that take effect at configure (e.g. the suspension) between runs.

        Every node is deactivated and cleaned up, the parameters are set (refused values raise
        :class:`GraphError` with the node's reason), then all are configured and activated again.
        """
        assert self.monitor is not None
        order = [n for n, _ in self.nodes]
        for label in ("deactivate", "cleanup"):
            for name in reversed(order):
                if not self.transition(name, label, timeout):
                    raise GraphError(f"node {name} failed to {label}: {self._failure(name)}")
        for name, params in values.items():
            for (ok, why), key in zip(self.set_parameters(name, params, timeout), params):
                if not ok:
                    raise GraphError(f"node {name} refused {key} = {params[key]!r}: {why}")
        with self.monitor.lock:
            self.monitor.rig_status = None
            self.monitor.daq_status = None
        for label in ("configure", "activate"):
            for name in order:
                if not self.transition(name, label, timeout):
                    raise GraphError(f"node {name} failed to {label}: {self._failure(name)}")
        if not self.monitor.wait_for(self._armed, timeout):
            raise GraphError(f"the {self._armed_what} did not report ARMED after reconfiguration")

    def kill(self, node: str, sig: int = signal.SIGKILL) -> float:
        """Send ``sig`` to one node's process (fault injection); it is not restarted.

        Returns the wall-clock time [s] (``time.time``) the signal was sent.
        """
        # What it has mapped as it dies: a killed process leaves those files, and it opens a peer's
        # port file only when it first sends there, possibly after the bring-up's snapshot. Only
        # its own maps are read, so the kill is barely delayed (the time returned is the signal's).
        self._note_shm(only=node)
        self.killed.append(node)
        sent = time.time()
        self.procs[node].popen.send_signal(sig)
        return sent

    @property
    def pids(self) -> dict[str, int]:
        return {n: p.popen.pid for n, p in self.procs.items()}

    # ------------------------------------------------------------------ status
    def status_line(self) -> str:
        """One line: mode, each node's rate, sequence gaps, deadline misses, the run's progress."""
        if self.monitor is None:
            return "graph not started"
        with self.monitor.lock:
            diag = {k: dict(v) for k, v in self.monitor.diagnostics.items()}
            run = self.monitor.run_status
        parts = [self.config.mode]
        gaps = misses = 0
        for name, _ in self.nodes:
            d = diag.get(name, {})
            rates = [float(v) for k, v in d.items() if k.endswith(".rate_hz")]
            gaps += sum(int(v) for k, v in d.items() if k.endswith(".sequence_gaps"))
            misses += sum(int(v) for k, v in d.items() if k == "deadline_misses")
            alive = self.procs[name].popen.poll() is None if name in self.procs else False
            rate = f"{max(rates):.0f} Hz" if rates else "-"
            parts.append(f"{name} {rate}" if alive else f"{name} DOWN")
        parts.append(f"gaps {gaps}")
        parts.append(f"deadline misses {misses}")
        if self.paced and self._steal_at_start:
            # On a virtual machine, CPU time the host took while the loop wanted it: each stolen
            # millisecond is about one cycle that cannot be on time (docs/PERFORMANCE.md).
            stolen = steal_since(self._steal_at_start).get("cpu", 0.0)
            if stolen > 0:
                parts.append(f"host steal {1e3 * stolen:.0f} ms")
        if run is not None and run.run_id:
            state = {2: "running", 3: "ramping down", 4: "finished", 5: "FAULT", 6: "ESTOP"}.get(int(run.state), "idle")
            parts.append(f"run {run.run_id} {state} {run.bench_time:.1f} s")
        return " | ".join(parts)

    # ------------------------------------------------------------------ shutdown
    def shutdown(self, timeout: float = 10.0) -> list[str]:
        """Stop the graph: end a run smoothly, SIGINT every node, wait, escalate if needed.

        Returns the names of nodes that had to be killed (empty after a clean shutdown).
        """
        forced: list[str] = []
        self.shutdown_at = time.time()
        self._note_shm()
        if self.monitor is not None and self._active_run is not None:
            rid = self._active_run
            with contextlib.suppress(GraphError):
                self.stop_run("launcher shutting down", timeout=2.0)
                self.monitor.wait_for(lambda: self.monitor is not None and rid in self.monitor.final, 10.0)
            self._active_run = None
        for p in self.procs.values():
            if p.popen.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    p.popen.send_signal(signal.SIGINT)
        end = time.monotonic() + timeout
        for p in self.procs.values():
            try:
                p.popen.wait(timeout=max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                forced.append(p.name)
                p.popen.kill()
                p.popen.wait(timeout=5.0)
        if self.monitor is not None:
            if not self.monitor.close():
                print(
                    f"warning: the launcher's DDS participant was not destroyed within {TEARDOWN_S:g} s "
                    "(a Fast DDS deadlock, eProsima/Fast-DDS#6502); it is left to the process exit",
                    file=sys.stderr,
                    flush=True,
                )
            self.monitor = None
        self.forced += forced
        self._account_shm(reclaim=True)
        if self._cpu_latency is not None:
            self._cpu_latency.close()
            self._cpu_latency = None
        if self._params_dir is not None:
            self._params_dir.cleanup()
            self._params_dir = None
        return forced

    def exit_codes(self) -> dict[str, int | None]:
        return {n: p.popen.poll() for n, p in self.procs.items()}


@contextlib.contextmanager
def running_graph(config: BenchConfig, **kwargs: Any) -> Iterator[Graph]:
    """``with running_graph(cfg) as g:`` -- a started graph, always shut down."""
    g = Graph(config, **kwargs)
    g.start()
    try:
        yield g
    finally:
        g.shutdown()
