"""The bench session: one way to play run specs on the bench, under every caller.

:class:`BenchSession` brings up the bench graph (simulated, or the lab's with a bench file) and
the recorder, plays run specs one at a time and hands back each run's one record, its bag
(:class:`RunRecord`). ``fosusp up``, ``fosusp campaign run`` and ``fosusp demo`` are clients of
it, and so are drive iteration, identification runs and the live view: none of them spawns
nodes, reads node files or decides anything on the text of a message::

    with BenchSession(load_config(), out=Path("out/session")) as bench:
        record = bench.run({"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 20.0}})
        print(record.data.indices())

What a session guarantees:

- every run it plays is recorded: the bag holds the samples, the commands, the circuit model's
  answers, every node's run summary (``/rig/run/summary``) and the manifest;
- a refusal raises :class:`RunRefused` with its code (:class:`fosusp_core.contract.Refusal`);
  refusals that clear by themselves after a bring-up are retried on their code only;
- its status stream (:meth:`BenchSession.subscribe`) gives every change of the rig's, the DAQ's
  and the run controller's state, each with one cause (the run's), and
  :meth:`BenchSession.subscribe_progress` each run's progress at the rate a client chooses, for
  a progress bar or a live view (the logic: :mod:`fosusp_bringup.status_stream`); each listener
  runs on a thread of its own, so one that raises, is slow or calls :meth:`BenchSession.estop`
  leaves the session and the other listeners working;
- :meth:`BenchSession.close` leaves no process and no shared memory of the session's behind
  (what it had to kill is in :attr:`BenchSession.forced`).
"""

from __future__ import annotations

import contextlib
import logging
import math
import queue
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import ACTUATOR_PARAMS, Refusal, RunState, StopCause

from fosusp_bringup.bag_suspension import suspension_record
from fosusp_bringup.graph import Graph, RunOutcome, RunResult
from fosusp_bringup.graph_config import GraphConfig
from fosusp_bringup.graph_error import GraphError, GraphFailure
from fosusp_bringup.node_params import flat_parameters
from fosusp_bringup.reconfigure_check import STRUT_NODES, ReconfigureRefused, flat_values, strut_spec
from fosusp_bringup.session_listeners import Listener, on_listener_thread
from fosusp_bringup.session_record import RunRecord, RunRefused
from fosusp_bringup.status_stream import (
    PlannedRun,
    ProgressTick,
    RunProgress,
    SessionStatus,
    StreamEvent,
    progress_due,
    stream_over,
    stream_planned,
    stream_start,
    stream_step,
)

if TYPE_CHECKING:
    from fosusp_core.actuation import CommandPlan
    from fosusp_core.road import RoadProfile
    from numpy.typing import ArrayLike

    from fosusp_bringup.recording import Recorder

__all__ = [
    "BenchSession",
    "ReconfigureRefused",
    "RunOutcome",
    "RunProgress",
    "RunRecord",
    "RunRefused",
    "SessionStatus",
]

_PROGRESS_PERIOD_S = 0.1
_CLOSE_WAIT_S = 30.0
"""Longest wait of :meth:`BenchSession.close` for a run it stopped to end (its ramp, its bag) [s]."""
_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class _Join:
    """A new listener and the stream as it stood when it subscribed (told to it first)."""

    listener: Listener
    statuses: tuple[SessionStatus, ...]
    progress: RunProgress | None


@dataclass(frozen=True)
class _Told:
    """A status message folded into the stream, and when it came (monotonic) [s]."""

    event: StreamEvent
    at: float


class BenchSession:
    """The bench graph and its recorder, playing runs (see the module notes).

    Parameters
    ----------
    config : GraphConfig
        The graph settings (``config/bench_sim.yaml``).
    out : Path
        Where the session's bags (``bags/<run_id>/``) and node logs go (``.logs/<UTC time>-<pid>/<node>.log``,
        one folder per bring-up, ``.logs/latest`` the newest: :mod:`fosusp_bringup.node_logs`).
    bench : Path, optional
        A lab bench file: the lab's graph (run the hardware preflight first).
    emulate : bool
        With ``bench``: emulate the network (checked: :class:`~fosusp_bringup.emulation_gate.EmulationRefused`).
    env : mapping, optional
        Environment of the processes (default this process's, loopback-only discovery).
    """

    def __init__(
        self,
        config: GraphConfig,
        *,
        out: Path,
        bench: Path | None = None,
        emulate: bool = False,
        env: Mapping[str, str] | None = None,
    ) -> None:
        self.out = Path(out)
        self.bags = self.out / "bags"
        self.graph = Graph(config, env=env, run_dir=self.out, bench=bench, emulate=emulate)
        self._recorder: Recorder | None = None
        self._stream_lock = threading.Lock()  # the stream's state, and the order of the queue
        self._stream = stream_start()
        self._statuses: queue.SimpleQueue[_Told | _Join | None] = queue.SimpleQueue()
        self._dispatcher: threading.Thread | None = None
        self._listeners: list[Listener] = []  # every listener subscribed, each with its thread
        self._busy = threading.Lock()
        self._doing = ""  # what holds _busy: "run" or "reconfigure"
        self._run_thread = 0  # the thread in run(), while it plays
        self._values: dict[str, dict[str, Any]] = {}  # node -> what reconfigure() set (dotted names)
        self._broken = ""  # why the graph is down after a reconfiguration that could not be undone
        self.forced: list[str] = []
        """Processes :meth:`close` had to kill."""
        self._suspension = str(self.graph.parameters("circuit_model").get("suspension", ""))

    # ------------------------------------------------------------------ life
    def __enter__(self) -> BenchSession:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Bring the graph and the recorder up; every node active and the rig (or DAQ) ARMED.

        Raises
        ------
        GraphError
            A node that does not come up, with its one-line reason; nothing is left running.
        """
        from fosusp_bringup.recording import Recorder

        self._recorder = Recorder(self.graph, bag_dir=self.bags)
        try:
            self.graph.start(along=(self._recorder,))  # its start-up overlaps the nodes'
        except BaseException:
            self._recorder = None
            raise
        m = self.graph.monitor
        assert m is not None
        self._dispatcher = threading.Thread(target=self._dispatch, name="fosusp-session-listeners", daemon=True)
        self._dispatcher.start()
        # The statuses of the bring-up (the DAQ's ARMED: it reports on changes only) came before
        # this listener: the stream starts from them, under the lock that orders the newer ones.
        with m.changed:
            m.listeners.append(self._on_status)
            for source, msg in (("rig", m.rig_status), ("daq", m.daq_status), ("run", m.run_status)):
                if msg is not None:
                    self._on_status(source, msg)

    def close(self) -> list[str]:
        """Stop the recorder and every node through their lifecycles; what had to be killed.

        A run in progress is stopped first, smoothly (cause ``STOP_REQUEST``): the actuator comes
        to rest and the run's bag is closed whole before anything shuts down. From a listener
        too; from the run's own ``on_progress`` it is refused (raise there to end the run).

        Raises
        ------
        GraphError
            Called from the ``on_progress`` of the run in progress, whose end it would wait for.
        """
        if self._busy.locked() and self._run_thread == threading.get_ident():
            raise GraphError(
                "close() from the run's own on_progress would wait for itself: raise there to end the run",
                failure=GraphFailure.MISUSE,
            )
        if self._recorder is not None and self._busy.locked():
            self.stop("the session is closing")
        if self._busy.acquire(timeout=_CLOSE_WAIT_S):
            self._busy.release()
        else:
            _LOG.warning(
                "the %s in progress did not end within %g s of close(); closing anyway", self._doing, _CLOSE_WAIT_S
            )
        along = () if self._recorder is None else (self._recorder,)
        self._recorder = None
        self.forced = self.graph.shutdown(along=along)  # the recorder with the nodes, in parallel
        if self._dispatcher is not None:
            self._statuses.put(None)
            self._dispatcher.join(timeout=5.0)
            self._dispatcher = None
        for listener in self._listeners:
            listener.close()  # each takes what it was given first; not waited for from its own thread
        self._listeners = []
        return self.forced

    # ------------------------------------------------------------------ status
    def subscribe(self, listener: Callable[[SessionStatus], None], *, changes_only: bool = True) -> Callable[[], None]:
        """Call ``listener`` with the bench's states (:class:`SessionStatus`); returns the unsubscriber.

        First with the last status of each source (the bench as it is now), then with each
        change: a source's new state, cause or run id (``changes_only=False``: every status
        message, the rig's ten a second included). A status carries one cause, the run
        controller's for its run once it has one (:mod:`fosusp_bringup.status_stream`): an
        e-stopped run is ``ESTOP`` on the rig's FINISHED too; the state is the node's own.

        Each listener is called on a thread of its own (``fosusp-session-listener-<n>``,
        :mod:`fosusp_bringup.session_listeners`), its calls one at a time and in the order the
        statuses came, never on the thread that receives them: a listener may call
        :meth:`estop`, :meth:`stop` or any other method of the session but :meth:`run` (refused
        ``BUSY``), and a slow one delays only its own calls, not another listener nor the bench.
        A listener that raises is logged (logger ``fosusp_bringup.session``, with its traceback)
        and unsubscribed; the session and the other listeners go on.

        Parameters
        ----------
        listener : callable
            Called with each :class:`SessionStatus`.
        changes_only : bool
            Only the changes (default), or every status message.

        Returns
        -------
        callable
            Unsubscribes ``listener``: it is called no more (nothing when it is unsubscribed already).

        Examples
        --------
        >>> unsubscribe = bench.subscribe(print)  # doctest: +SKIP
        """
        return self._join(Listener(listener, changes_only=changes_only))

    def subscribe_progress(self, listener: Callable[[RunProgress], None], *, period: float = 0.5) -> Callable[[], None]:
        """Call ``listener`` with the progress of each run the session plays (:class:`RunProgress`).

        At most once every ``period``, and always at a new state of the run and with its last
        progress (its sample counts complete); a run in progress is told at once. The progress
        comes with the statuses: about ten a second on the simulated graph, about seven on the
        lab's (the run controller's two, the DAQ's five during a run).
        On a thread of its own, with the guarantees of :meth:`subscribe`; a slow one is given
        the newest progress of a state, not a backlog.

        Parameters
        ----------
        listener : callable
            Called with each :class:`RunProgress`.
        period : float
            Shortest time between two progresses of a state [s] (> 0).

        Returns
        -------
        callable
            Unsubscribes ``listener``.

        Raises
        ------
        ValueError
            ``period`` is not a finite time > 0.

        Examples
        --------
        >>> show = lambda p: print(f"{p.bench_time:.1f} s, {p.samples} of {p.planned} samples")
        >>> unsubscribe = bench.subscribe_progress(show, period=1.0)  # doctest: +SKIP
        """
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be a finite time > 0 s, not {period!r}")
        return self._join(Listener(listener, period=float(period)))

    def _join(self, listener: Listener) -> Callable[[], None]:
        """Start ``listener``'s thread and queue it behind the statuses it has not seen, with the
        stream as it stands."""
        self._listeners.append(listener)
        listener.start(len(self._listeners))
        with self._stream_lock:
            st = self._stream
            progress = st.progress if not st.ended else None
            statuses = tuple(st.told.values())
            self._statuses.put(_Join(listener, statuses, progress))

        def unsubscribe() -> None:
            listener.active = False
            listener.close(wait=False)  # its thread ends once its call in progress, if any, returns

        return unsubscribe

    def _on_status(self, source: str, msg: Any) -> None:
        """On the launcher's spin thread: fold the status into the stream and hand it to the
        listeners' fan-out, nothing else (a listener that blocks there would block every service
        answer of the session)."""
        status = SessionStatus(
            source,
            RunState(int(msg.state)),
            str(msg.run_id),
            str(msg.reason),
            float(msg.bench_time),
            int(msg.samples),
            StopCause.received(int(msg.cause), StopCause.NONE),
        )
        now = time.monotonic()
        with self._stream_lock:
            event, self._stream = stream_step(self._stream, status, now=now)
            self._statuses.put(_Told(event, now))

    def _dispatch(self) -> None:
        """The fan-out thread: each status and progress to the listeners that want it, each into
        its own mailbox (:mod:`fosusp_bringup.session_listeners`), until :meth:`close`."""
        listeners: list[Listener] = []
        while (item := self._statuses.get()) is not None:
            if isinstance(item, _Join):
                listeners.append(item.listener)
                _welcome(item)
                continue
            listeners = [x for x in listeners if x.active]
            event = item.event
            for x in listeners:
                if x.period is None:
                    if event.changed or not x.changes_only:
                        x.hand(event.status)
                    continue
                due, x.tick = progress_due(x.tick, event, now=item.at, period=x.period)
                if due:
                    x.hand(event.progress)

    # ------------------------------------------------------------------ runs
    def run(
        self,
        spec: Mapping[str, Any] | str,
        *,
        run_id: str | None = None,
        manifest: Mapping[str, Any] | None = None,
        on_progress: Callable[[RunProgress], None] | None = None,
        timeout: float | None = None,
    ) -> RunRecord:
        """Play ``spec`` and wait for its end; its record.

        Parameters
        ----------
        spec : mapping or str
            The run spec (road, band limit, ramps), as a mapping or YAML text. A file road is
            played with its path made absolute and its file's SHA-256 (``road.sha256``); the
            bag keeps the file (:attr:`fosusp_core.records.RunData.drive`).
        run_id : str, optional
            The run's id (default ``run-<time>``): its bag is ``<out>/bags/<run_id>``.
        manifest : mapping, optional
            What the bag's manifest says of the run besides its id, times and outcome
            (``suspension``, ``speed``, ``road_seed``, ``extra``, ...).
        on_progress : callable, optional
            Called about ten times a second with the run's :class:`RunProgress`, on the
            caller's thread, until its last (the rig's sample count complete).
        timeout : float, optional
            Longest wait for the end [s] (default 60 s plus ten times the planned duration).

        Raises
        ------
        RunRefused
            The bench refused the run (its code and message); nothing moved. ``BAD_SPEC``
            also when its drive file does not read or is not the one ``road.sha256`` names;
            ``BUSY`` when another run or a reconfiguration is in progress (from another thread).
        GraphError
            The graph or the recorder failed.
        """
        if self._recorder is None:
            raise GraphError("start() the session first", failure=GraphFailure.MISUSE)
        if self._broken:
            raise GraphError(
                f"the session's graph is down ({self._broken}): close the session", failure=GraphFailure.GRAPH_DOWN
            )
        if on_listener_thread():
            raise RunRefused(
                Refusal.BUSY,
                "refused: run() on a listener's thread would hold that listener for the whole run; "
                "call it from another thread",
            )
        with self._exclusive("run"):
            self._run_thread = threading.get_ident()
            try:
                return self._play(spec, run_id or time.strftime("run-%Y%m%d-%H%M%S"), manifest, on_progress, timeout)
            finally:
                self._run_thread = 0

    def _play(
        self,
        spec: Mapping[str, Any] | str,
        rid: str,
        manifest: Mapping[str, Any] | None,
        on_progress: Callable[[RunProgress], None] | None,
        timeout: float | None,
    ) -> RunRecord:
        """:meth:`run`, the session's only run in progress."""
        rec = self._recorder
        assert rec is not None
        spec = _pinned(spec)
        # The bag says which strut was on the rig, and keeps its file's text: the bag stays
        # self-contained when the file moves (validate and report read it from there).
        given = dict(manifest or {})
        strut = dict(given.get("suspension") or {"spec": self._suspension})
        given["suspension"] = {**suspension_record(str(strut.get("spec") or "")), **strut}
        _start_recording(rec, rid, given, spec)
        try:
            started = self.graph.start_run(spec, run_id=rid)
            if not started.accepted:
                bag = rec.stop(f"refused: {started.message}")
                raise RunRefused(started.refusal, started.message, bag)
            samples = round(started.duration * self.graph.config.rate_hz)  # the plan's, at the graph's rate
            plan = PlannedRun(run_id=rid, duration=started.duration, samples=samples)
            with self._stream_lock:
                self._stream = stream_planned(self._stream, plan)
            if on_progress is not None:
                self._follow(started, on_progress)
            result = self.graph.wait_run(started, timeout)
        except BaseException as err:
            # The rig comes to rest first; then a caller that catches the error and goes on
            # finds the recorder free for its next run, this run's bag closed with what went wrong.
            why = f"the session's run ended with {type(err).__name__}: {err}"
            self.graph.end_active_run(why)
            if rec.current == rid:
                with contextlib.suppress(GraphError):
                    rec.stop(why)
            raise
        bag = rec.stop(result.reason or result.outcome)
        return RunRecord(
            rid, result.outcome, result.reason, bag, started.duration, result.wall_time, result, planned=samples
        )

    def _follow(self, started: RunResult, on_progress: Callable[[RunProgress], None]) -> None:
        """On the caller's thread: the run's progress every :data:`_PROGRESS_PERIOD_S`, to its last."""
        end = time.monotonic() + 60.0 + 10.0 * started.duration
        while time.monotonic() < end:
            with self._stream_lock:
                st = self._stream
            if st.progress is not None and st.progress.run_id == started.run_id:
                on_progress(st.progress)
                if stream_over(st, time.monotonic()):
                    return
            time.sleep(_PROGRESS_PERIOD_S)

    def plan(self, spec: Mapping[str, Any] | str) -> tuple[RoadProfile, CommandPlan]:
        """The road and the commands the actuator would send for ``spec``, checked, playing nothing.

        The actuator's own planning (:meth:`fosusp_core.run_spec.RunSpec.plan`) with its limits,
        ramps and rate as the session has them now (its bench file's limits on the lab): a drive
        iteration checks a corrected drive here, and reads what it breaks from the error's fields.

        Parameters
        ----------
        spec : mapping or str
            A run spec, as :meth:`run` takes it.

        Returns
        -------
        profile : RoadProfile
            The requested road [m] at the bench's rate.
        plan : CommandPlan
            The samples the actuator would send (ramps applied) [m, m/s, m/s^2].

        Raises
        ------
        fosusp_core.actuation.UnsafeProfileError
            The plan breaks a limit: ``quantity``, ``value``, ``limit``, ``unit``, ``time`` (the
            first offending sample, from the start of the plan [s]), ``peak`` and ``peak_time``.
        fosusp_core.errors.ParameterError
            The spec cannot be played (a bad value, a road shorter than its ramps).

        Examples
        --------
        >>> profile, plan = bench.plan({"road": {"type": "file", "path": "drive.csv"}})  # doctest: +SKIP
        >>> float(abs(plan.z).max()) <= plan.limits.stroke  # doctest: +SKIP
        True
        """
        from fosusp_core.run_spec import run_spec_from_dict, run_spec_from_yaml

        from fosusp_bringup.run_check import actuator_limits

        params = self._values_now("actuator")
        limits = actuator_limits(params)[0]  # on the lab, its bench file's (the parameters name it)
        run = run_spec_from_yaml(spec) if isinstance(spec, str) else run_spec_from_dict(dict(spec))
        specs = {p.name: p for p in ACTUATOR_PARAMS}
        ramps = (float(params.get(n, specs[n].default)) for n in ("ramp_in", "ramp_out"))
        ramp_in, ramp_out = ramps
        return run.plan(self.graph.config.rate_hz, limits, ramp_in=ramp_in, ramp_out=ramp_out)

    def drive_spec(
        self,
        z: ArrayLike,
        *,
        speed: float | None = None,
        ramp_in: float | None = None,
        ramp_out: float | None = None,
    ) -> dict[str, Any]:
        """A run spec that plays displacements ``z`` [m] at the graph's rate: a drive in memory.

        The drive is written to ``<out>/drives/<SHA-256, first 16>.csv`` (atomically, and only
        when that file does not hold these samples already: the same samples give the same file)
        and the spec names it with its SHA-256, as a file road the session pinned. A drive
        iteration corrects its drive, checks the spec with :meth:`plan` and plays it with
        :meth:`run`; the bag keeps the file.

        Parameters
        ----------
        z : array_like
            Displacement per sample [m], at ``config.rate_hz``.
        speed : float, optional
            The vehicle speed the drive stands for [m/s] (the road's ``speed``), if it has one.
        ramp_in, ramp_out : float, optional
            The cosine ramps [s] the actuator fades the drive in and out with. Not given: the
            actuator's own (``ramp_in`` / ``ramp_out``, 1 s in ``config/bench_sim.yaml``), which
            window the drive's first and last seconds; 0 plays ``z`` as it is (:meth:`plan`
            checks the step in from rest and every limit; nothing brings a drive that ends away
            from rest back to it).

        Raises
        ------
        fosusp_core.errors.ParameterError
            ``drive``: not a 1-D series of two or more finite displacements; ``road.speed``, a
            ramp: not a speed, not a time >= 0. Nothing is written.
        """
        import hashlib

        from fosusp_core.atomic_files import atomic_write_bytes
        from fosusp_core.run_spec import check_speed, drive_csv, run_spec_from_dict

        raw = drive_csv(z, self.graph.config.rate_hz)
        sha = hashlib.sha256(raw).hexdigest()
        path = (self.out / "drives" / f"{sha[:16]}.csv").resolve()
        road: dict[str, Any] = {"type": "file", "path": str(path), "sha256": sha}
        if speed is not None:
            road["speed"] = check_speed("road.speed", speed)
        spec: dict[str, Any] = {"road": road}
        spec.update({k: v for k, v in (("ramp_in", ramp_in), ("ramp_out", ramp_out)) if v is not None})
        checked = run_spec_from_dict(spec)  # every value checked before anything is written
        spec.update({k: getattr(checked, k) for k in ("ramp_in", "ramp_out") if k in spec})  # as plain floats
        if not (path.is_file() and hashlib.sha256(path.read_bytes()).hexdigest() == sha):
            atomic_write_bytes(path, raw, parents=True)
        return spec

    def estop(self, reason: str = "e-stop from the session") -> float:
        """Bring the actuator to rest within its e-stop time, limits kept; when it will be at rest [s].

        With no run in progress the actuator is at rest already: nothing changes, and 0.0 is returned.
        """
        resp = self.graph.estop(reason)
        return float(resp.rest_within)

    def stop(self, reason: str = "stopped from the session") -> bool:
        """End the run in progress early, smoothly, limits kept: it ends ``finished`` with cause
        ``STOP_REQUEST`` (a drive iteration's "enough"). False when no run is in progress."""
        return bool(self.graph.stop_run(reason).accepted)

    def reconfigure(self, values: Mapping[str, Mapping[str, Any]]) -> None:
        """Change node parameters between runs (e.g. the strut: :meth:`set_suspension`), through the lifecycle.

        The values are checked first (:func:`~fosusp_bringup.reconfigure_check.reconfigure_problem`:
        parameter names and values as the nodes check them, the graph's nodes, and the same strut
        for every node that takes one: the simulated rig, the circuit model, the DAQ); on the simulated
        graph a new strut is emulated only within its delay margins
        (:func:`~fosusp_bringup.sim_emulation.check_simulated_emulation`). A refusal changes no node.

        Parameters
        ----------
        values : mapping
            Node name -> its parameters (dotted names, or nested sections as in a settings file).

        Raises
        ------
        ReconfigureRefused
            ``BUSY``: a run is in progress; ``BAD_SPEC``: the values would not be taken (a strut
            that does not load too). Nothing changed.
        EmulationRefused
            The new strut's delay margins are too small for the simulated drive. Nothing changed.
        GraphError
            A node failed its transition midway: the nodes are brought back with their earlier
            values, and the message says whether that worked (if not, close the session).
        """
        from fosusp_bringup.reconfigure_check import reconfigure_problem

        nodes = [n for n, _ in self.graph.nodes]
        problem = reconfigure_problem(values, nodes=nodes)
        if problem:
            raise ReconfigureRefused(Refusal.BAD_SPEC, problem)
        flat = flat_values(values)
        for params in flat.values():
            if "suspension" in params:
                params["suspension"] = strut_spec(str(params["suspension"]))
        suspension = flat.get("circuit_model", {}).get("suspension")
        if suspension is not None and self.graph.bench is None:
            from fosusp_bringup.sim_emulation import check_simulated_emulation

            check_simulated_emulation(self.graph.config, suspension=str(suspension))
        with self._exclusive("reconfigure"):
            self._reconfigure(flat)
        if suspension is not None:
            self._suspension = str(suspension)

    def set_suspension(self, spec: str) -> None:
        """Put strut ``spec`` (``preset:NAME`` or a suspension YAML path) on the bench, between runs:
        on every node that takes it (the simulated rig, the circuit model and the DAQ, whose load
        limit check takes its static wheel load; on the lab's graph the circuit model and the DAQ).
        The bags of the runs after it name it in their manifest.

        Raises
        ------
        ReconfigureRefused, EmulationRefused, GraphError
            As :meth:`reconfigure`.

        Examples
        --------
        >>> bench.set_suspension("preset:passive")  # doctest: +SKIP
        """
        takers = [n for n in STRUT_NODES if n in {name for name, _ in self.graph.nodes}]
        self.reconfigure({n: {"suspension": spec} for n in takers})

    def _reconfigure(self, flat: dict[str, dict[str, Any]]) -> None:
        """Set ``flat`` through the lifecycle; a failure midway brings the earlier values back."""
        from fosusp_bringup.reconfigure_check import earlier_values

        if self._broken:
            raise GraphError(
                f"the session's graph is down ({self._broken}): close the session", failure=GraphFailure.GRAPH_DOWN
            )
        now = {n: self._values_now(n) for n in flat}
        try:
            self.graph.reconfigure(flat)
        except GraphError as err:
            try:
                self.graph.reconfigure(earlier_values(flat, now))
            except GraphError as again:
                self._broken = str(again)
                raise GraphError(
                    f"reconfigure failed: {err}; bringing the nodes back failed too ({again}): close the session",
                    failure=GraphFailure.GRAPH_DOWN,
                ) from err
            raise GraphError(
                f"reconfigure failed: {err}; the nodes are back on their earlier values",
                failure=GraphFailure.RECONFIGURE,
            ) from err
        for node, params in flat.items():
            self._values.setdefault(node, {}).update(params)

    def _values_now(self, node: str) -> dict[str, Any]:
        """Node ``node``'s parameters now (dotted names): as started, with the reconfigurations since."""
        return {**flat_parameters(self.graph.parameters(node)), **self._values.get(node, {})}

    @contextlib.contextmanager
    def _exclusive(self, what: str) -> Iterator[None]:
        """One run or reconfiguration at a time: another one meanwhile is refused ``BUSY``."""
        if not self._busy.acquire(blocking=False):
            message = f"refused: {self._doing} is in progress; {what} once it is over"
            raise (RunRefused if what == "run" else ReconfigureRefused)(Refusal.BUSY, message)
        self._doing = what
        try:
            yield
        finally:
            self._busy.release()


def _welcome(join: _Join) -> None:
    """A new listener's first calls: the bench as it stood when it subscribed."""
    x, p = join.listener, join.progress
    if x.period is None:
        for status in join.statuses:
            x.hand(status)
    elif p is not None:
        x.tick = ProgressTick(at=time.monotonic(), run_id=p.run_id, state=p.state)
        x.hand(p)


def _start_recording(rec: Recorder, run_id: str, manifest: Mapping[str, Any], spec: Mapping[str, Any] | str) -> None:
    """Start the run's bag; a recorder that refuses the recording refuses the run, as the
    actuator would, with the recorder's code.

    Raises
    ------
    RunRefused
        ``BAD_SPEC``: the recorder could not keep the run's drive (it changed after the session
        pinned it); ``BAD_RUN_ID``: the run id is not a plain name; ``BUSY``, ... Nothing moved, no bag.
    """
    from fosusp_bringup.recording import RecordingError

    try:
        rec.start(run_id, manifest, spec)
    except RecordingError as err:
        if err.code is None:
            raise
        raise RunRefused(err.code, str(err).removeprefix("recorder: ")) from err


def _pinned(spec: Mapping[str, Any] | str) -> Mapping[str, Any] | str:
    """``spec`` with a file road's drive pinned (:func:`fosusp_core.run_spec.pin_drive`): the
    recorder and the actuator read the same file, and the bag keeps the one that was played.

    Raises
    ------
    RunRefused
        ``BAD_SPEC``: its drive file does not read, or is not the one its ``sha256`` names.
    """
    from fosusp_core.errors import ParameterError
    from fosusp_core.run_spec import pin_drive

    try:
        return pin_drive(spec)
    except ParameterError as err:
        raise RunRefused(Refusal.BAD_SPEC, f"refused: {err}") from err
