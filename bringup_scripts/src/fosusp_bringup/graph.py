"""The bench graph: start the nodes as processes, bring them up, run, shut down.

There is no ``ros2 launch`` on pip, so this is the project's own, small and strict:

- :class:`Graph` starts ``sim_rig``, ``daq``, ``circuit_model`` and ``actuator``
  (:data:`~fosusp_bringup.graph_config.NODES`; with a bench file, the lab's graph
  :data:`~fosusp_bringup.graph_config.HW_NODES`: no simulated rig, daq_node on the NI-DAQmx
  backend, see :func:`~fosusp_bringup.graph_config.hardware_parameters`) as separate processes
  (:mod:`fosusp_bringup.processes`), with the parameters its settings give each node
  (:class:`~fosusp_bringup.graph_config.GraphConfig`). It configures each node as soon as its
  lifecycle services answer, activates them in order (:mod:`fosusp_bringup.bring_up`), and runs
  bench runs through the actuator's run-control service.
- A transition that fails stops the bring-up with the node's own one-line reason
  (``node daq failed to configure: [driver-missing] ...``, from its /diagnostics status).
- Scheduling (:mod:`fosusp_bringup.scheduling`): when the loop runs on a wall clock
  (``mode: realtime``, or the lab's graph), the ``realtime:`` section gives nodes SCHED_FIFO
  priorities and CPUs and holds the CPU idle latency; in lockstep the ``lockstep:`` section
  places the nodes on CPUs and holds the idle latency (no priorities). ``nice`` applies in both.
  What the machine refuses is listed in :attr:`Graph.warnings`.
- :meth:`Graph.shutdown` ends a run in progress smoothly, stops every process with SIGINT (the
  nodes leave through their lifecycle and ``rclpy.shutdown``, which removes their Fast DDS
  shared memory), escalates to SIGKILL only after a timeout, and reports anything it had to
  kill (:attr:`Graph.kill_reasons`; the node's log gets its threads' stacks and the reason);
  what shared memory is left is accounted for and a killed node's removed (:mod:`fosusp_bringup.shm`).

The launcher talks to the graph through one rclpy node of its own
(:mod:`fosusp_bringup.launcher_node`).
"""

from __future__ import annotations

import contextlib
import os
import random
import signal
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import (
    ESTOP_SERVICE,
    START_RUN_SERVICE,
    STOP_RUN_SERVICE,
    TRANSIENT_REFUSALS,
    Refusal,
    RunState,
    StopCause,
)
from fosusp_core.yaml_files import dump_yaml

from fosusp_bringup import project_root
from fosusp_bringup.bring_up import BesideProcess, NodeReasons, bring_up_nodes
from fosusp_bringup.graph_config import HW_NODES, NODES, GraphConfig, hardware_parameters
from fosusp_bringup.graph_error import GraphError, GraphFailure
from fosusp_bringup.host_steal import steal_s, steal_since
from fosusp_bringup.launcher_node import TEARDOWN_S, _Monitor
from fosusp_bringup.node_logs import bring_up_name, make_log_dir
from fosusp_bringup.processes import log_tail, note_kill, spawn, stop
from fosusp_bringup.ros_domain import DomainHold, hold_domain
from fosusp_bringup.run_result import RunOutcome, RunResult
from fosusp_bringup.scheduling import CpuLatency, refused, scheduling_of
from fosusp_bringup.shm import ShmLedger, fastdds_segments, shared_memory_of

if TYPE_CHECKING:
    import subprocess

    from fosusp_bringup.emulation_gate import EmulationPlan

__all__ = ["RunOutcome", "RunResult", "Graph", "running_graph"]

LAUNCHER_ENV = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")
"""Besides ``ROS_SECURITY_*``, the variables of a graph's environment its launcher's own
participant takes too (the nodes get the whole environment): a lab's Fast DDS profile file."""


def _state_word(code: int) -> str:
    """A run state as the progress line shows it: in words, a fault or an e-stop in capitals."""
    try:
        state = RunState(code)
    except ValueError:
        return f"state {code}"
    return state.name if state in (RunState.FAULT, RunState.ESTOP) else state.label.replace("_", " ")


def _plan_emulation(config: GraphConfig, bench: Path) -> EmulationPlan:
    from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS

    from fosusp_bringup.emulation_gate import plan_emulation
    from fosusp_bringup.fileio import load_strut

    car = load_strut(config.suspension, base=project_root())
    osc = config.data.get("oustaloup", {})

    cells = int(osc.get("cells", DEFAULT_CELLS))
    band = (float(osc.get("band_low", DEFAULT_BAND[0])), float(osc.get("band_high", DEFAULT_BAND[1])))
    return plan_emulation(car, bench, cells=cells, band=band)


@dataclass
class _Proc:
    name: str
    module: str
    popen: subprocess.Popen[bytes]
    log: Path


class Graph:
    """The simulated bench graph as separate processes (see the module notes).

    Parameters
    ----------
    config : GraphConfig
        The bench configuration.
    env : mapping, optional
        Environment of the node processes (default: this process's, with loopback-only
        discovery unless ROS_AUTOMATIC_DISCOVERY_RANGE is set). Its ROS_DOMAIN_ID is used by the
        launcher's own node too.
    run_dir : Path, optional
        Where runs are written (default the configuration's ``run_dir``).
    log_dir : Path, optional
        Where each node's output goes (``<name>.log``), as it is. Default: a folder of each
        bring-up's own, ``<run_dir>/.logs/<UTC time>-<pid>/``, with ``.logs/latest`` naming the
        newest and the newest :data:`~fosusp_bringup.node_logs.KEEP` kept
        (:mod:`fosusp_bringup.node_logs`).
    bench : Path, optional
        A lab bench file (``config/bench_cdaq9188.yaml``): bring up the hardware graph
        (:data:`~fosusp_bringup.graph_config.HW_NODES`,
        :func:`~fosusp_bringup.graph_config.hardware_parameters`) instead of the simulated one.
        Run the hardware preflight first (``fosusp up --hw`` does).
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
        config: GraphConfig,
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
                raise GraphError(
                    "emulate=True goes with bench=...: the simulated graph's mode is its config's",
                    failure=GraphFailure.MISUSE,
                )
            self.emulation = _plan_emulation(config, self.bench)
        elif self.bench is None:  # the simulated drive's delay against the same margins
            from fosusp_bringup.sim_emulation import check_simulated_emulation

            check_simulated_emulation(config)
        self.nodes = HW_NODES if self.bench is not None else NODES
        base = dict(os.environ if env is None else env)
        base.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        base.setdefault("PYTHONUNBUFFERED", "1")
        self.env = base
        self.domain_id = int(base.get("ROS_DOMAIN_ID", "0") or 0)
        self.run_dir = Path(run_dir) if run_dir is not None else config.run_dir()
        self.log_root: Path | None = self.run_dir / ".logs" if log_dir is None else None
        """Where the bring-ups' log folders go (None: the caller gave ``log_dir``)."""
        self.log_dir = Path(log_dir) if log_dir is not None else self._next_log_dir()
        """The node logs of this bring-up (of the next one, before :meth:`start`; made by it)."""
        self._log_dir_made = False
        self.procs: dict[str, _Proc] = {}
        self.killed: list[str] = []
        self.forced: list[str] = []
        """Nodes :meth:`shutdown` had to SIGKILL (a failed :meth:`start` shuts down too)."""
        self.kill_reasons: dict[str, str] = {}
        """Process name -> why it was killed, one line naming its log (the graph's nodes and the
        processes started beside them, the recorder's: :class:`~fosusp_bringup.recording.NodeProcess`)."""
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
        self._domain: DomainHold | None = None  # this graph's hold on its ROS domain, while it runs
        self.shm = ShmLedger()
        """The Fast DDS shared-memory files of the graph's processes and the launcher's own node."""

    @property
    def shm_files(self) -> set[str]:
        """/dev/shm files seen in use by the graph's processes and the launcher's own node."""
        return self.shm.shm_files

    @property
    def shm_by_process(self) -> dict[str, set[str]]:
        """The same, per node name (and ``launcher``): the files each process had mapped or open."""
        return self.shm.shm_by_process

    @property
    def leftover_shm(self) -> list[str]:
        """Those of :attr:`shm_files` left after :meth:`shutdown` that nobody uses: empty after a clean
        shutdown; a SIGKILLed node's files otherwise (then removed: :attr:`reclaimed_shm`)."""
        return self.shm.leftover_shm

    @property
    def reclaimed_shm(self) -> list[str]:
        """Those of :attr:`leftover_shm` that :meth:`shutdown` removed."""
        return self.shm.reclaimed_shm

    @property
    def leftover_made(self) -> dict[str, float]:
        """Per left file, when it was last made or resized, after the shutdown began [s] (negative: before)."""
        return self.shm.leftover_made

    @property
    def shared_shm(self) -> list[str]:
        """Those of :attr:`shm_files` another process on the machine still uses after :meth:`shutdown`."""
        return self.shm.shared_shm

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

    def _next_log_dir(self) -> Path:
        assert self.log_root is not None
        return self.log_root / bring_up_name(time.time(), os.getpid())

    def _make_folders(self) -> None:
        """The run folder and this bring-up's log folder (a new one for each start)."""
        folder = self.run_dir
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if self.log_root is None:
                folder = self.log_dir
                folder.mkdir(parents=True, exist_ok=True)
            else:
                if self._log_dir_made:  # started again: a bring-up of its own
                    self.log_dir = self._next_log_dir()
                folder = self.log_root
                self.log_dir = make_log_dir(self.log_root, self.log_dir.name)
                self._log_dir_made = True
        except OSError as e:
            raise GraphError(
                f"cannot create the folder {folder}: {e.strerror or e}", failure=GraphFailure.FOLDER
            ) from e

    def _enter(self) -> None:
        """Make the folders and put this process's own ROS participant into the graph's domain."""
        self.started_at = time.monotonic()
        self._steal_at_start = steal_s()
        self._make_folders()
        # The launcher's own participant must discover like the nodes: same range, same domain,
        # and under DDS security the same keystore and policy (rcl reads them from the process's
        # environment when the participant is made), and the same Fast DDS profile.
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = self.env["ROS_AUTOMATIC_DISCOVERY_RANGE"]
        for key, value in self.env.items():
            if key.startswith("ROS_SECURITY_") or key in LAUNCHER_ENV:
                os.environ[key] = value
        for key in ("ROS_LOG_DIR", "HOME"):
            if key in self.env:
                os.environ.setdefault(key, self.env[key])

    def start(self, *, along: Sequence[BesideProcess] = ()) -> None:
        """Start every node process, wait until all are up, configure and activate them.

        Parameters
        ----------
        along : sequence of BesideProcess
            Processes started beside the graph (the session's recorder): spawned with its nodes,
            so that their start-up overlaps, and brought up once the graph is ARMED.

        Raises
        ------
        GraphError
            If a node exits during bring-up (its message, e.g. a bad parameter, is quoted), or
            does not come up or activate within ``startup_timeout``; a process of ``along`` with
            its own error. Every process already started is shut down before the error is raised.
        DomainInUse
            Another bench graph on this machine runs in the same ROS domain (a GraphError):
            refused before any node starts, and the other graph is left as it was.
        """
        self._domain = hold_domain(self.domain_id)
        try:
            self._enter()
        except BaseException:
            self._release_domain()
            raise
        self._params_dir = tempfile.TemporaryDirectory(prefix="fosusp-params-")
        if self.schedule.cpu_latency is not None:
            self._cpu_latency = CpuLatency(self.schedule.cpu_latency)
            if self._cpu_latency.error:
                self.warnings.append(self._cpu_latency.error)
        try:
            for name, module in self.nodes:
                self._spawn(name, module)
            for beside in along:
                beside.spawn()
            self.shm.before = fastdds_segments()
            mine_before = shared_memory_of(os.getpid())
            self.monitor = _Monitor(self.domain_id)
            self._bring_up([beside.name for beside in along])
            for beside in along:
                beside.bring_up()
            self.shm.launcher = shared_memory_of(os.getpid()) - mine_before
            self._note_shm()
        except BaseException:
            self.shutdown(along=along)
            raise

    def _note_shm(self, only: str | None = None) -> None:
        """Note the shared memory of the live processes (only node ``only``'s, without the launcher's)."""
        live = {
            name: p.popen.pid
            for name, p in self.procs.items()
            if (only is None or name == only) and p.popen.poll() is None
        }
        self.shm.note(live, launcher=not only)

    def parameters(self, name: str) -> dict[str, Any]:
        """The ROS parameters node ``name`` is started with (on the lab's graph, :func:`hardware_parameters`)."""
        params = self.config.node_parameters(name, self.run_dir)
        if self.bench is not None:
            params = hardware_parameters(name, params, self.bench, self.emulation)
        return params

    def _spawn(self, name: str, module: str) -> None:
        assert self._params_dir is not None
        log = self.log_dir / f"{name}.log"
        popen = spawn(
            name,
            module,
            self.parameters(name),
            params_dir=Path(self._params_dir.name),
            log=log,
            env=self.env,
            schedule=self.schedule,
            nice=self.config.nice(name),
        )
        self.procs[name] = _Proc(name, module, popen, log)
        got = self.scheduling[name] = scheduling_of(popen.pid)
        self.warnings += refused(name, self.schedule, got)

    def _tail(self, name: str, lines: int = 6) -> str:
        return log_tail(self.procs[name].log, lines)

    def _log_of(self, name: str) -> str:
        """`` (log: PATH)``: where node ``name``'s whole output is, for an error about it."""
        return f" (log: {self.procs[name].log})" if name in self.procs else ""

    def _check_alive(self) -> None:
        for name, p in self.procs.items():
            rc = p.popen.poll()
            if rc is not None and name not in self.killed:
                raise GraphError(
                    f"node {name} exited with code {rc}: {self._tail(name)}{self._log_of(name)}",
                    failure=GraphFailure.NODE_EXITED,
                )

    def _bring_up(self, beside: Sequence[str]) -> None:
        """Bring the nodes up; the lifecycle clients of the processes named ``beside`` are made with theirs."""
        from fosusp_interfaces.srv import EStop, StartRun, StopRun
        from lifecycle_msgs.srv import ChangeState, GetState
        from rcl_interfaces.srv import SetParameters

        assert self.monitor is not None
        ahead: tuple[tuple[Any, str], ...] = (
            (EStop, ESTOP_SERVICE),
            (StopRun, STOP_RUN_SERVICE),
            (StartRun, START_RUN_SERVICE),
        )
        # The clients a reconfiguration calls too: made then, each would wait out its settling
        # (0.3 s) before its first call, a node after another.
        for name in self.procs:
            ahead += ((GetState, f"/{name}/get_state"), (SetParameters, f"/{name}/set_parameters"))
        for srv_type, srv in ahead:
            self.monitor.prepare(srv_type, srv)  # matched by the time they are needed
        for name in [*self.procs, *beside]:  # all at once: each settles while the others come up
            self.monitor.prepare(ChangeState, f"/{name}/change_state")
        deadline = self.started_at + self.config.startup_timeout
        reasons = NodeReasons(check_alive=self._check_alive, failure=self._failure, log_of=self._log_of)
        bring_up_nodes(
            self.monitor,
            list(self.procs),
            deadline=deadline,
            startup_timeout=self.config.startup_timeout,
            reasons=reasons,
        )
        # Everything is active once the rig reports ARMED.
        if not self.monitor.wait_for(self._armed, max(1.0, deadline - time.monotonic())):
            raise GraphError(
                f"the {self._armed_what} did not report ARMED after activation", failure=GraphFailure.NOT_UP
            )
        for srv_type, srv in ahead:  # their settling starts now if they have matched
            self.monitor.wait_matched(srv_type, srv, 0.0)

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
                rid,
                False,
                RunOutcome.REFUSED,
                resp.message,
                resp.message,
                refusal=Refusal(resp.code),
            )
        self._active_run = rid
        return RunResult(
            rid,
            True,
            RunOutcome.RUNNING,
            "",
            resp.message,
            duration=float(resp.duration),
            t_start=t0,
        )

    def wait_run(self, started: RunResult, timeout: float | None = None) -> RunResult:
        """Wait for a started run to end and collect what every node wrote about it."""
        if not started.accepted:
            return started
        assert self.monitor is not None
        rid = started.run_id
        t0 = started.t_start
        limit = timeout if timeout is not None else 60.0 + 10.0 * started.duration
        ended = self.monitor.wait_for(lambda: self.monitor is not None and rid in self.monitor.final, limit)
        wall = time.perf_counter() - t0
        self._active_run = None
        if not ended:
            return RunResult(
                rid,
                True,
                RunOutcome.TIMEOUT,
                f"no end of run within {limit:g} s",
                started.message,
                wall_time=wall,
            )
        final = self.monitor.final[rid]
        state, reason = RunState(int(final.state)), str(final.reason)
        cause = StopCause.of_run(state, int(final.cause))
        summaries = self._collect(rid)
        rig = summaries.get("sim_rig", {})
        if state is RunState.FINISHED and RunState.from_label(rig.get("outcome"), state) is RunState.FAULT:
            state, reason = RunState.FAULT, str(rig.get("reason", ""))
            cause = StopCause.from_label(rig.get("cause"), StopCause.RIG_FAULT)
        outcome = RunOutcome.of(state)
        return RunResult(
            rid,
            True,
            outcome,
            reason,
            started.message,
            summaries,
            wall,
            started.duration,
            t0,
            cause=cause,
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
        """Ask the actuator to end the run smoothly: it ends ``finished``, cause ``STOP_REQUEST``
        (a campaign counts it as failed: it did not play its whole road)."""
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

        Every node is taken down to unconfigured from the state it is in (deactivate, cleanup),
        the parameters are set (dotted names; refused values raise :class:`GraphError` with the
        node's reason), then all are configured and activated again. From the state a failed
        reconfiguration left, the same call with the earlier values brings the graph back.
        Check the values first (:mod:`fosusp_bringup.reconfigure_check`): a refusal here comes
        with every node already down.
        """
        assert self.monitor is not None
        order = [n for n, _ in self.nodes]
        for name in reversed(order):
            self._take_down(name, timeout)
        for name, params in values.items():
            for (ok, why), key in zip(self.set_parameters(name, params, timeout), params):
                if not ok:
                    raise GraphError(
                        f"node {name} refused {key} = {params[key]!r}: {why}", failure=GraphFailure.PARAMETER_REFUSED
                    )
        with self.monitor.lock:
            self.monitor.rig_status = None
            self.monitor.daq_status = None
        for label in ("configure", "activate"):
            for name in order:
                if not self.transition(name, label, timeout):
                    raise GraphError(
                        f"node {name} failed to {label}: {self._failure(name)}{self._log_of(name)}",
                        failure=GraphFailure.TRANSITION_FAILED,
                    )
        if not self.monitor.wait_for(self._armed, timeout):
            raise GraphError(
                f"the {self._armed_what} did not report ARMED after reconfiguration", failure=GraphFailure.NOT_UP
            )

    def _take_down(self, name: str, timeout: float) -> None:
        """Bring node ``name`` to its unconfigured state from the one it is in."""
        from lifecycle_msgs.msg import State
        from lifecycle_msgs.srv import GetState

        assert self.monitor is not None
        state = self.monitor.call(GetState, f"/{name}/get_state", GetState.Request(), timeout, check=self._check_alive)
        steps = {State.PRIMARY_STATE_ACTIVE: ("deactivate", "cleanup"), State.PRIMARY_STATE_INACTIVE: ("cleanup",)}
        for label in steps.get(int(state.current_state.id), ()):
            if not self.transition(name, label, timeout):
                raise GraphError(
                    f"node {name} failed to {label}: {self._failure(name)}{self._log_of(name)}",
                    failure=GraphFailure.TRANSITION_FAILED,
                )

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
            parts.append(f"run {run.run_id} {_state_word(int(run.state))} {run.bench_time:.1f} s")
        return " | ".join(parts)

    def end_active_run(self, reason: str) -> None:
        """End the run in progress smoothly (a stop request, limits kept) and wait up to 10 s
        for its end; nothing when no run is in progress. Errors are not raised: this is the
        clean-up of a caller that is already failing or closing."""
        rid = self._active_run
        if self.monitor is None or rid is None:
            return
        with contextlib.suppress(GraphError):
            self.stop_run(reason, timeout=2.0)
            self.monitor.wait_for(lambda: self.monitor is not None and rid in self.monitor.final, 10.0)
        self._active_run = None

    # ------------------------------------------------------------------ shutdown
    def shutdown(self, timeout: float = 10.0, *, along: Sequence[BesideProcess] = ()) -> list[str]:
        """Stop the graph: end a run smoothly, SIGINT every node, wait, escalate if needed.

        The processes ``along`` (those :meth:`start` started beside the nodes) are stopped at the
        same time, each by its own ``shutdown``.

        Returns the names of the processes that had to be killed (empty after a clean shutdown),
        those of ``along`` first.
        """
        self.shutdown_at = time.time()
        self._note_shm()
        self.end_active_run("launcher shutting down")
        with ThreadPoolExecutor(max_workers=max(1, len(along)), thread_name_prefix="fosusp-stop") as pool:
            stopping = [(beside.name, pool.submit(beside.shutdown, timeout)) for beside in along]
            forced = stop({n: p.popen for n, p in self.procs.items()}, timeout, before_kill=self._killing)
        killed_beside = [name for name, killed in stopping if killed.result()]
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
        self.shm.account(self.shutdown_at, reclaim=True)
        if self._cpu_latency is not None:
            self._cpu_latency.close()
            self._cpu_latency = None
        if self._params_dir is not None:
            self._params_dir.cleanup()
            self._params_dir = None
        self._release_domain()
        return killed_beside + forced

    def _release_domain(self) -> None:
        if self._domain is not None:
            self._domain.release()
            self._domain = None

    def _killing(self, name: str, why: str) -> None:
        """Node ``name`` is about to be killed (:func:`~fosusp_bringup.processes.stop`): note what it holds, say why."""
        self._note_shm(only=name)
        self.kill_reasons[name] = note_kill(self.procs[name].log, why)

    def exit_codes(self) -> dict[str, int | None]:
        return {n: p.popen.poll() for n, p in self.procs.items()}


@contextlib.contextmanager
def running_graph(config: GraphConfig, **kwargs: Any) -> Iterator[Graph]:
    """``with running_graph(cfg) as g:`` -- a started graph, always shut down."""
    g = Graph(config, **kwargs)
    g.start()
    try:
        yield g
    finally:
        g.shutdown()
