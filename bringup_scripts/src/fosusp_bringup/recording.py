"""Recording runs of a live graph: the recorder node's process and its run control.

:class:`Recorder` starts ``bench_nodes.recorder_node`` as one more process of a started
:class:`~fosusp_bringup.graph.Graph` (same environment, so the same ROS domain and discovery
range), brings it through its lifecycle with the graph's own launcher node, and records runs::

    with Graph(cfg, env=env, run_dir=runs) as g, Recorder(g) as rec:
        rec.start("r1", {"speed": 20.0, "road_seed": 3}, spec)
        result = g.run(spec, run_id="r1")
        bag = rec.stop()            # <bag_dir>/r1, closed, with metadata.yaml

The same works without the bench graph: a :class:`Launcher` is a graph of no nodes (only the
launcher's own node), and :class:`NodeProcess` runs any bench node module beside it, e.g. the
recorder under a benchmark's publisher, or a circuit model fed by ``fosusp replay --publish``::

    with Launcher(env=env, run_dir=runs) as la, NodeProcess(la, "circuit_model", MODULE, params):
        ...

Every process is tied to the launcher's life like the graph's nodes (``PR_SET_PDEATHSIG``).
"""

from __future__ import annotations

import json
import signal
import subprocess
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fosusp_core.contract import RECORDER_START_SERVICE, RECORDER_STOP_SERVICE, Refusal
from fosusp_core.yaml_files import dump_yaml

from fosusp_bringup.bring_up import BesideProcess
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_config import GraphConfig
from fosusp_bringup.graph_error import GraphError, GraphFailure
from fosusp_bringup.launcher_node import _Monitor
from fosusp_bringup.processes import log_tail, note_kill, spawn, stop
from fosusp_bringup.ros_domain import hold_domain
from fosusp_bringup.scheduling import refused, scheduling_of

__all__ = ["Launcher", "NodeProcess", "Recorder", "RecordingError"]

NAME = "recorder"
MODULE = "bench_nodes.recorder_node"


class RecordingError(GraphError):
    """The recorder cannot be brought up, refused a recording, exited, did not answer in time, or
    did not close a bag in time.

    :attr:`code` is the recorder's refusal (:class:`fosusp_core.contract.Refusal`) when it
    refused to start a recording, ``None`` otherwise: decide on it, not on the text.
    """

    failure = GraphFailure.RECORDER

    def __init__(self, message: str, code: Refusal | None = None, *, failure: GraphFailure | None = None) -> None:
        super().__init__(message, failure=failure)
        self.code = code


class Launcher(Graph):
    """A graph without bench nodes: only the launcher's node, for processes started beside it.

    Parameters are those of :class:`~fosusp_bringup.graph.Graph` (``config`` defaults to an
    empty configuration: the nodes' defaults). :meth:`start` starts no node process; lifecycle
    transitions (:meth:`transition`), parameter and service calls (``monitor.call``) and
    :meth:`shutdown` are the graph's.
    """

    def __init__(self, config: GraphConfig | None = None, **kwargs: Any) -> None:
        super().__init__(config if config is not None else GraphConfig({}), **kwargs)

    def start(self, *, along: Sequence[BesideProcess] = ()) -> None:
        """Start the launcher's own node in the environment's ROS domain, held as a graph's is,
        and the processes ``along`` beside it.

        Raises
        ------
        DomainInUse
            Another bench graph on this machine runs in the domain.
        GraphError
            A process of ``along`` that does not come up (its own error). As a graph's start,
            everything started is shut down first, the launcher's node and domain too.
        """
        self._domain = hold_domain(self.domain_id)
        try:
            self._enter()
        except BaseException:
            self._release_domain()
            raise
        try:
            self.monitor = _Monitor(self.domain_id)
            for beside in along:
                beside.spawn()
            for beside in along:
                beside.bring_up()
        except BaseException:
            self.shutdown(along=along)
            raise


class NodeProcess:
    """One bench node module as a process beside a started graph (or :class:`Launcher`).

    Parameters
    ----------
    graph : Graph
        A started graph or launcher: its environment, run and log folders, and its launcher
        node, which drives this node's lifecycle.
    name : str
        The node's name (``/<name>/change_state`` ...); its output goes to ``<graph.log_dir>/<name>.log``
        (the graph's bring-up folder, :mod:`fosusp_bringup.node_logs`).
    module : str
        Python module run with ``-m`` (e.g. ``bench_nodes.circuit_model_node``).
    params : mapping
        ROS parameters (nested mappings become dotted names), written to a params file.
    nice : int
        Scheduling niceness of the process (0 .. 19).
    """

    error: type[GraphError] = GraphError
    """What :meth:`start_process` raises."""

    def __init__(self, graph: Graph, name: str, module: str, params: Mapping[str, Any], *, nice: int = 0) -> None:
        self.graph = graph
        self.name = name
        self.module = module
        self.params = dict(params)
        self.nice = nice
        self.popen: subprocess.Popen[bytes] | None = None
        self.log = graph.log_dir / f"{name}.log"
        self._params: tempfile.TemporaryDirectory[str] | None = None

    def __enter__(self) -> NodeProcess:
        self.start_process()
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    @property
    def pid(self) -> int:
        assert self.popen is not None
        return self.popen.pid

    def start_process(self, timeout: float = 60.0) -> None:
        """Start the process, configure and activate it (:meth:`spawn`, then :meth:`bring_up`).

        Raises
        ------
        GraphError
            As :meth:`bring_up`.
        """
        self.spawn()
        self.bring_up(timeout)

    def spawn(self) -> None:
        """Start the process, unconfigured (:meth:`Graph.start <fosusp_bringup.graph.Graph.start>`
        spawns the processes it is given beside its nodes, and brings them up after them)."""
        self.log = self.graph.log_dir / f"{self.name}.log"  # the bring-up's folder, made by now
        self._params = tempfile.TemporaryDirectory(prefix=f"fosusp-{self.name}-")
        sched = self.graph.schedule
        # What the graph's section gives this name (the recorder off the lockstep loop's CPU).
        self.popen = spawn(
            self.name,
            self.module,
            self.params,
            params_dir=Path(self._params.name),
            log=self.log,
            env=self.graph.env,
            schedule=sched,
            nice=self.nice,
        )
        self.graph.warnings += refused(self.name, sched, scheduling_of(self.popen.pid))

    def bring_up(self, timeout: float = 60.0) -> None:
        """Configure and activate the process :meth:`spawn` started.

        Raises
        ------
        GraphError
            (:attr:`error`) If it exits or does not come up within ``timeout`` [s] (its log
            tail is quoted). The process is stopped first.
        """
        assert self.popen is not None
        try:
            for label in ("configure", "activate"):
                if self.popen.poll() is not None:
                    raise self._error(
                        f"{self.name} exited with code {self.popen.returncode}: {self._tail()} (log: {self.log})",
                        GraphFailure.NODE_EXITED,
                    )
                try:
                    done = self.graph.transition(self.name, label, timeout)
                except GraphError as err:
                    if err.failure is not GraphFailure.SERVICE:
                        raise
                    why = f"{self.name} did not {label} within {timeout:g} s: {self._tail()} (log: {self.log})"
                    raise self._error(why, GraphFailure.NOT_UP) from err
                if not done:
                    why = f"{self.name} failed to {label}: {self._tail()} (log: {self.log})"
                    raise self._error(why, GraphFailure.TRANSITION_FAILED)
        except BaseException:
            self.shutdown()
            raise

    def _tail(self, lines: int = 6) -> str:
        return log_tail(self.log, lines)

    def _error(self, message: str, failure: GraphFailure) -> GraphError:
        """This process's error (:attr:`error`): of kind ``failure``, unless its class has a kind of its own."""
        if self.error.failure is GraphFailure.OTHER:
            return self.error(message, failure=failure)
        return self.error(message)

    def kill(self, sig: int = signal.SIGKILL) -> None:
        """Send ``sig`` to the process (crash tests) and wait for it to end."""
        assert self.popen is not None
        self.popen.send_signal(sig)
        self.popen.wait(timeout=10.0)

    def shutdown(self, timeout: float = 10.0) -> bool:
        """Stop the process (SIGINT, then SIGKILL after ``timeout``, or later while it is still
        leaving: :func:`~fosusp_bringup.processes.stop`); True if it had to be killed.

        Its shared memory is noted in the graph's ledger, so the graph's shutdown removes what a
        kill left; a kill is said in its log and in the graph's
        :attr:`~fosusp_bringup.graph.Graph.kill_reasons`.
        """
        forced = False
        if self.popen is not None:
            pids = {self.name: self.popen.pid} if self.popen.poll() is None else {}
            self.graph.shm.note(pids, launcher=False)

            def killing(name: str, why: str) -> None:
                self.graph.shm.note(pids, launcher=False)
                self.graph.kill_reasons[name] = note_kill(self.log, why)

            forced = bool(stop({self.name: self.popen}, timeout, before_kill=killing))
        if self._params is not None:
            self._params.cleanup()
            self._params = None
        return forced


class Recorder(NodeProcess):
    """The recorder process of a started graph.

    Parameters
    ----------
    graph : Graph
        A started graph or :class:`Launcher` (its launcher node calls the recorder's services).
    bag_dir : Path, optional
        Where the bags go, one ``<run_id>/`` folder each (default ``<graph.run_dir>/bags``).
    max_loss_s : float
        Most data a crash of the recorder may lose [s].
    nice : int
        Scheduling niceness of the recorder process (0 .. 19; a benchmark starves it on purpose).
    """

    error = RecordingError

    def __init__(self, graph: Graph, *, bag_dir: Path | None = None, max_loss_s: float = 1.0, nice: int = 0) -> None:
        self.bag_dir = Path(bag_dir) if bag_dir is not None else graph.run_dir / "bags"
        self.max_loss_s = max_loss_s
        params = {
            "executor": str(graph.config.data.get("executor", "events")),
            "run_dir": str(graph.run_dir),
            "bag_dir": str(self.bag_dir),
            "max_loss_s": float(max_loss_s),
        }
        super().__init__(graph, NAME, MODULE, params, nice=nice)
        self.current: str | None = None

    def __enter__(self) -> Recorder:
        self.start_process()
        return self

    def _call(self, srv: Any, name: str, request: Any, timeout: float) -> Any:
        if self.graph.monitor is None:
            raise RecordingError("the graph is not started", failure=GraphFailure.MISUSE)
        try:
            return self.graph.monitor.call(srv, name, request, timeout, check=self._check_alive)
        except GraphError as err:
            if isinstance(err, RecordingError) or err.failure is not GraphFailure.SERVICE:
                raise
            raise RecordingError(f"recorder: {err}") from err  # a recorder that hangs is the recorder's failure

    def _check_alive(self) -> None:
        """Raise at once when the recorder process has ended: its service will never answer."""
        if self.popen is not None and self.popen.poll() is not None:
            raise RecordingError(
                f"the recorder exited with code {self.popen.returncode}: {self._tail()} (log: {self.log})"
            )

    def start(
        self, run_id: str, manifest: Mapping[str, Any], run_spec: Mapping[str, Any] | str, timeout: float = 10.0
    ) -> Path:
        """Start recording run ``run_id``; returns the bag folder.

        ``manifest`` holds :class:`~fosusp_core.records.RunManifest` fields other than the run
        id, times and outcome (``suspension``, ``speed``, ``road_seed``, ``bench_config_sha256``,
        ``software_version``, ``extra``).
        """
        from fosusp_interfaces.srv import StartRun

        spec_text = run_spec if isinstance(run_spec, str) else dump_yaml(dict(run_spec))
        req = StartRun.Request()
        req.run_id = run_id
        req.spec_yaml = dump_yaml({"manifest": dict(manifest), "run_spec": spec_text})
        end = time.monotonic() + timeout
        while True:  # NOT_READY: discovery has not matched every publisher yet
            resp = self._call(StartRun, RECORDER_START_SERVICE, req, timeout)
            if resp.accepted or Refusal(resp.code) != Refusal.NOT_READY or time.monotonic() > end:
                break
            time.sleep(0.05)
        if not resp.accepted:
            raise RecordingError(f"recorder: {resp.message}", Refusal(resp.code))
        self.current = run_id
        return Path(resp.message)

    def stop(self, reason: str = "run over", timeout: float = 20.0) -> Path:
        """Close the current recording once its last messages are in; returns the bag folder.

        Raises
        ------
        RecordingError
            If the recorder does not close the bag within ``timeout`` [s].
        """
        from fosusp_interfaces.srv import StopRun

        if self.current is None:
            raise RecordingError("no recording in progress")
        rid, self.current = self.current, None
        req = StopRun.Request()
        req.reason = reason
        resp = self._call(StopRun, RECORDER_STOP_SERVICE, req, timeout)
        bag = self.bag_dir / rid
        if not resp.accepted:
            raise RecordingError(f"recorder: {resp.message}")
        done = bag / "recorder.json"
        end = time.monotonic() + timeout
        while not done.is_file():
            self._check_alive()
            if time.monotonic() > end:
                raise RecordingError(f"the recorder did not close {bag} within {timeout:g} s")
            time.sleep(0.05)
        return bag

    def counts(self, bag: Path) -> dict[str, int]:
        """Messages written per topic into a closed bag (the recorder's own count)."""
        data = json.loads((Path(bag) / "recorder.json").read_text(encoding="utf-8"))
        return {str(k): int(v) for k, v in data["counts"].items()}

    def kill(self, sig: int = signal.SIGKILL) -> None:
        """Send ``sig`` to the recorder (crash tests); the current recording is left as is."""
        super().kill(sig)
        self.current = None
