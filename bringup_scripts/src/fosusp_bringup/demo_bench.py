"""The demo on the bench graph: the paper's roads played through a bench session, beside the model.

:func:`compute_bench` plays each suspension's Class C runs and the bump on the simulated bench
through a :class:`~fosusp_bringup.session.BenchSession` and reads the indices from each run's
bag; :func:`fosusp_bringup.demo.compute_demo` is the offline half of the demo.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.errors import ParameterError
from fosusp_core.metrics import improvement
from fosusp_core.quarter_car import INDICES, QuarterCar, fo_isd, passive_reference
from fosusp_core.simulate import Indices, time_response

from fosusp_bringup.evaluate import Scenario, index_key

if TYPE_CHECKING:
    from fosusp_core.hil import ActuatorDynamics

    from fosusp_bringup.graph_config import GraphConfig
    from fosusp_bringup.session import BenchSession

__all__ = [
    "BENCH_BAND_LIMIT_HZ",
    "BENCH_DURATION_S",
    "BUMP_BAND_LIMIT_HZ",
    "bump_spec",
    "BenchBump",
    "BenchRun",
    "BenchResults",
    "bench_steps",
    "compute_bench",
    "bench_json",
]

BENCH_BAND_LIMIT_HZ = 25.0
"""Band limit of the roads the demo plays on the bench [Hz] (well above the 0..15 Hz analysis band)."""
BUMP_BAND_LIMIT_HZ = 15.0
"""Band limit of the bump the demo plays [Hz], as ``config/campaigns/paper_bench.yaml`` plays it.

The paper's bump (0.05 m x 0.3 m at 10 m/s) lasts 30 ms. Played as it is, it needs 5.2 m/s
of the actuator, and 2.1 m/s low-passed at 25 Hz: both beyond the default limit of
``config/bench_sim.yaml`` (1.2 m/s), so the actuator refuses them. Low-passed at 15 Hz it
needs 0.88 m/s and 75 m/s^2, within the default limits: a servo-hydraulic bench plays a bump
that way.
"""
BENCH_DURATION_S = 10.0
"""Length of each road the demo plays on the bench [s of bench time], ramps included."""


@dataclass(frozen=True)
class BenchRun:
    """One road run of the demo on the bench graph.

    Attributes
    ----------
    name : str
        The suspension on the rig.
    speed : float
        Vehicle speed of the road [m/s].
    run_id : str
        The run's id.
    rms : Indices
        RMS of the acquired indices (what the bench measured) [m/s^2, m, N].
    offline : Indices
        RMS of ``simulate.time_response`` of the same car on the road the actuator played (the
        same band-limited, ramped profile through the same servo model).
    wall_time : float
        Wall time of the run [s].
    sequence_gaps : int
        Sequence gaps seen by any node in the run (0 when nothing was lost).
    """

    name: str
    speed: float
    run_id: str
    rms: Indices
    offline: Indices
    wall_time: float
    sequence_gaps: int

    def deviation_pct(self) -> dict[str, float]:
        """Bench vs offline, per index [%]."""
        return {i: 100.0 * (self.rms[i] / self.offline[i] - 1.0) for i in INDICES}


@dataclass(frozen=True)
class BenchBump:
    """The bump as the bench played it, beside the model of the same played bump.

    Attributes
    ----------
    name : str
        The suspension on the rig.
    run_id : str
        The run's id.
    ptp : Indices
        Peak-to-peak of the acquired indices [m/s^2, m, N].
    offline : Indices
        Peak-to-peak of ``simulate.time_response`` of the same car on the displacement the
        actuator played (through the same servo model).
    """

    name: str
    run_id: str
    ptp: Indices
    offline: Indices


@dataclass(frozen=True, eq=False)
class BenchResults:
    """The demo's runs on the bench graph (lockstep) and what they show.

    Attributes
    ----------
    mode, executor : str
        The graph's pacing and rclpy executor.
    duration, band_limit : float
        Bench time of each road run [s], band limit of its road [Hz].
    runs : list of BenchRun
        One per suspension and speed.
    change_pct : dict
        Suspension -> ``"rms@<speed>"`` -> index -> % change of the bench RMS against the
        reference (negative = lower).
    bump_answer : str
        What became of the study's bump (:func:`bump_spec`): played, or refused with the first
        offending time and value when it is beyond the actuator's limits.
    bringup_s, total_wall_s : float
        Bring-up time of the graph and wall time of everything on it [s].
    realtime_factor : float
        Bench time over wall time of the road runs.
    bump : BenchBump or None
        The bump's peak-to-peak values from the bench and the model, when it was played.
    window_spread_pct : dict
        Speed -> index -> the spread to expect of a run's RMS over its one road of ``duration``
        about the exact value [% , 1 sigma] (:func:`fosusp_core.model_gap.road_window_cov`, of
        the reference suspension): a bench change of a few percent within it says nothing.
    """

    mode: str
    executor: str
    duration: float
    band_limit: float
    runs: list[BenchRun]
    change_pct: dict[str, dict[str, dict[str, float]]]
    bump_answer: str
    bringup_s: float
    total_wall_s: float
    realtime_factor: float
    bump: BenchBump | None = None
    window_spread_pct: dict[float, dict[str, float]] = field(default_factory=dict)

    def run(self, name: str, speed: float) -> BenchRun:
        return next(r for r in self.runs if r.name == name and r.speed == speed)

    def rms_by_speed(self, name: str) -> dict[float, Indices]:
        return {r.speed: r.rms for r in self.runs if r.name == name}


_PRESET_OF = {"FO-ISD": "preset:fo_isd", "IO-ISD": "preset:integer_isd", "passive": "preset:passive"}


def bench_steps(study: Scenario, n_cars: int = 2) -> int:
    """How many times :func:`compute_bench` calls ``progress``."""
    return 1 + n_cars * len(study.speeds) + 2


def _iso_spec(road_class: str, speed: float, duration: float, band_limit: float) -> dict[str, Any]:
    """The run spec of one demo speed: ISO 8608 road seeded by the speed in m/s, band-limited."""
    return {
        "road": {"type": "iso8608", "class": road_class, "speed": float(speed),
                 "duration": float(duration), "seed": int(round(speed))},
        "band_limit": float(band_limit),
    }  # fmt: skip


def bump_spec(study: Scenario, band_limit: float = BUMP_BAND_LIMIT_HZ) -> dict[str, Any]:
    """The run spec of the study's bump, low-passed at ``band_limit`` Hz (:data:`BUMP_BAND_LIMIT_HZ`)."""
    b = study.bump
    road = {"type": "bump", "height": b.height, "length": b.length, "speed": b.speed}
    return {"road": road, "band_limit": float(band_limit)}


def _height(spec: dict[str, Any]) -> float:
    """The bump's height in a run spec [m]."""
    return float(spec["road"]["height"])


def _played(data: Any, fs: float, servo: ActuatorDynamics) -> tuple[Any, Any]:
    """The displacement the actuator played, after its servo, and the time axis [s] of it."""
    from fosusp_core.actuation import PHASE_DONE
    from fosusp_core.contract import COMMAND_TOPIC
    from fosusp_core.offline_loop import actuator_response

    commands = data.topics[COMMAND_TOPIC]
    played_z = np.asarray(commands["displacement"], dtype=float)[commands["phase"] != PHASE_DONE]
    return np.arange(played_z.size) / fs, actuator_response(played_z, fs, servo)


def _bench_bump(
    session: BenchSession, car: QuarterCar, spec: dict[str, Any], fs: float, servo: ActuatorDynamics
) -> tuple[BenchBump, str]:
    """Play the bump on the bench; its peak-to-peak values beside the model's, and one line on it."""
    from fosusp_bringup.graph_error import GraphError, GraphFailure

    record = session.run(spec, run_id="bump")
    if record.failed:
        raise GraphError(
            f"bench run {record.run_id} {record.outcome}: {record.reason}", failure=GraphFailure.RUN_FAILED
        )
    data = record.data
    assert data.samples is not None
    got = Indices(**{i: float(np.ptp(np.asarray(data.samples[i], dtype=float))) for i in INDICES})
    t, z = _played(data, fs, servo)
    offline = time_response(car, (t, z)).ptp()
    body = "body_acc"
    answer = (
        f"played on the bench ({car.name}) low-passed at {spec['band_limit']:g} Hz, as the actuator's default "
        f"limits need and config/campaigns/paper_bench.yaml plays it: {100 * float(np.ptp(z)):.3g} cm high of "
        f"{100 * _height(spec):.3g} cm; body acceleration peak-to-peak {got[body]:.4g} m/s^2 on the bench, "
        f"{offline[body]:.4g} m/s^2 from the model of the played bump (the tables give the bump as it is)"
    )
    return BenchBump(car.name, record.run_id, got, offline), answer


def _bench_run(
    session: BenchSession, car: QuarterCar, speed: float, spec: dict[str, Any], fs: float, servo: ActuatorDynamics
) -> tuple[BenchRun, dict[str, Any]]:
    """Play ``spec`` on the bench and compare its record with the offline model of the same road.

    Returns the run and the rig's summary (bench and wall time of the run).
    """
    from fosusp_core.metrics import rms

    from fosusp_bringup.graph_error import GraphError, GraphFailure

    record = session.run(spec, run_id=f"{car.name}-{speed:g}", manifest={"speed": float(speed)})
    if record.failed:
        raise GraphError(
            f"bench run {record.run_id} {record.outcome}: {record.reason}", failure=GraphFailure.RUN_FAILED
        )
    # Every number from the run's bag: what the DAQ recorded and what the actuator played.
    data = record.data
    assert data.samples is not None
    got = Indices(**{i: rms(data.samples[i]) for i in INDICES})
    offline = time_response(car, _played(data, fs, servo)).rms()
    gaps = sum(record.result.sequence_gaps().values())
    rig: dict[str, Any] = record.summaries.get("sim_rig", {})
    return BenchRun(car.name, float(speed), record.run_id, got, offline, record.wall_time, gaps), rig


def _change_vs_reference(
    study: Scenario, cars: Sequence[QuarterCar], runs: Sequence[BenchRun]
) -> dict[str, dict[str, dict[str, float]]]:
    """Change (18) of each suspension's bench RMS against the last one's, per speed."""
    reference = cars[-1].name
    change: dict[str, dict[str, dict[str, float]]] = {c.name: {} for c in cars[:-1]}
    for v in study.speeds:
        values = {r.name: r.rms.as_dict() for r in runs if r.speed == v}
        for name, per in improvement(values, reference).items():
            change[name][f"rms@{v:g}"] = per
    return change


def compute_bench(
    study: Scenario,
    cars: Sequence[QuarterCar] | None = None,
    *,
    duration: float = BENCH_DURATION_S,
    band_limit: float = BENCH_BAND_LIMIT_HZ,
    work: Any = None,
    progress: Callable[[str], None] | None = None,
) -> BenchResults:
    """Run the study's roads through the simulated bench graph in lockstep (multi-process ROS 2).

    The graph of ``config/bench_sim.yaml`` is started once in a private ROS environment
    (loopback discovery, a random domain), each suspension is put on the rig by a lifecycle
    reconfiguration, and every speed's road (ISO 8608 ``study.road_class``, ``duration`` s,
    seed = the speed in m/s, band-limited at ``band_limit`` Hz) is played by the actuator. The
    bump is offered to the actuator too. Every number comes from the graph's record and
    ``fosusp_core`` (``metrics.rms``, ``simulate.time_response``, ``offline_loop.actuator_response``).

    Parameters
    ----------
    work : path, optional
        Folder for the run records and node logs (default: a temporary folder, removed).

    Raises
    ------
    GraphError
        If the graph cannot come up or a run does not finish (the reason is in the message).
    """
    import tempfile
    import time
    from pathlib import Path

    from fosusp_bringup.ros_domain import private_ros_env
    from fosusp_bringup.session import BenchSession

    step = progress or (lambda _what: None)
    cars = list(cars) if cars is not None else [fo_isd(), passive_reference()]
    for car in cars:
        if car.name not in _PRESET_OF:
            raise ParameterError("demo suspension", car.name, "one of " + ", ".join(_PRESET_OF))
    config, servo = _demo_config(cars[0])
    tmp = tempfile.TemporaryDirectory(prefix="fosusp-demo-bench-") if work is None else None
    folder = Path(tmp.name) if tmp is not None else Path(work)
    t_all = time.perf_counter()
    try:
        session = BenchSession(config, out=folder, env=private_ros_env(log_dir=folder / "ros_log"))
        try:
            session.start()
            bringup = time.perf_counter() - t_all
            step("bench graph up")
            played = _play_all(session, study, cars, (duration, band_limit, config.rate_hz), servo, step)
        finally:
            session.close()
        step("bench graph down")
    finally:
        if tmp is not None:
            tmp.cleanup()
    return BenchResults(
        mode=config.mode,
        executor=str(config.data.get("executor", "events")),
        duration=float(duration),
        band_limit=float(band_limit),
        runs=played.runs,
        change_pct=_change_vs_reference(study, cars, played.runs),
        bump_answer=played.bump_answer,
        bringup_s=bringup,
        total_wall_s=time.perf_counter() - t_all,
        realtime_factor=played.bench_time / played.wall if played.wall > 0 else float("nan"),
        bump=played.bump,
        window_spread_pct=_window_spread(study, cars[-1], duration, config.rate_hz),
    )


def _window_spread(study: Scenario, car: QuarterCar, duration: float, fs: float) -> dict[float, dict[str, float]]:
    """The spread of one road's RMS about the exact [%, 1 sigma] per speed and index."""
    from fosusp_core.model_gap import road_window_cov

    n = round(duration * fs)
    return {
        v: {i: 100.0 * float(c) for i, c in road_window_cov(car, study.road_class, v, n, fs).as_dict().items()}
        for v in study.speeds
    }


def _demo_config(first: QuarterCar) -> tuple[GraphConfig, ActuatorDynamics]:
    """The demo's graph settings (lockstep, ``first`` on the rig) and the rig's servo model."""
    from fosusp_core.hil import ActuatorDynamics

    from fosusp_bringup.graph_config import load_config

    # The demo is about results, not fault detection: a loaded laptop must not make a live
    # circuit model look dead (see bench_nodes.qos.CIRCUIT_LEASE_S).
    config = load_config().with_(mode="lockstep", suspension=_PRESET_OF[first.name], liveliness_lease=0.5)
    servo_cfg = config.node("sim_rig").get("actuator", {})
    servo = ActuatorDynamics(
        natural_frequency=float(servo_cfg.get("natural_frequency", 0.0)),
        damping=float(servo_cfg.get("damping", 0.7)),
        delay=float(servo_cfg.get("delay", 0.0)),
    )
    return config, servo


@dataclass(frozen=True)
class _Played:
    """What the demo played on the bench: its runs, the bump (or why not), bench and wall time [s]."""

    runs: list[BenchRun]
    bump: BenchBump | None
    bump_answer: str
    bench_time: float
    wall: float


def _play_all(
    session: BenchSession,
    study: Scenario,
    cars: Sequence[QuarterCar],
    road: tuple[float, float, float],
    servo: ActuatorDynamics,
    step: Callable[[str], None],
) -> _Played:
    """The bump with the first suspension, then every suspension's road at every speed;
    ``road`` is the roads' duration [s], band limit [Hz] and the bench's sample rate [Hz]."""
    from fosusp_bringup.session import RunRefused

    duration, band_limit, fs = road
    bench_bump: BenchBump | None = None
    try:
        bench_bump, bump_answer = _bench_bump(session, cars[0], bump_spec(study), fs, servo)
    except RunRefused as e:  # the actuator's own check, with the first offending value
        bump_answer = f"refused by the actuator: {e}"
    step("bump played on the bench")
    runs: list[BenchRun] = []
    bench_time = wall = 0.0
    for n, car in enumerate(cars):
        if n:
            preset = _PRESET_OF[car.name]
            session.set_suspension(preset)
        for v in study.speeds:
            spec = _iso_spec(study.road_class, float(v), duration, band_limit)
            run, rig = _bench_run(session, car, float(v), spec, fs, servo)
            bench_time += float(rig.get("bench_time_s", 0.0))
            wall += float(rig.get("wall_time_s", 0.0))
            runs.append(run)
            step(f"{car.name}: bench run at {v:g} m/s")
    return _Played(runs, bench_bump, bump_answer, bench_time, wall)


def bench_json(bench: BenchResults) -> dict[str, Any]:
    """The demo's bench runs as JSON data, keys with units."""
    return {
        "graph": "sim_rig, daq, circuit_model, actuator as separate ROS 2 processes (fosusp up --sim)",
        "mode": bench.mode,
        "executor": bench.executor,
        "road_duration_s": bench.duration,
        "band_limit_hz": bench.band_limit,
        "bringup_s": bench.bringup_s,
        "wall_time_s": bench.total_wall_s,
        "realtime_factor": bench.realtime_factor,
        "bump_answer": bench.bump_answer,
        "bump": None
        if bench.bump is None
        else {
            "suspension": bench.bump.name,
            "run_id": bench.bump.run_id,
            "band_limit_hz": BUMP_BAND_LIMIT_HZ,
            **{index_key(i, "ptp"): bench.bump.ptp[i] for i in INDICES},
            **{f"offline_{index_key(i, 'ptp')}": bench.bump.offline[i] for i in INDICES},
        },
        "runs": [
            {
                "suspension": r.name,
                "speed_m_s": r.speed,
                "run_id": r.run_id,
                **{index_key(i, "rms"): r.rms[i] for i in INDICES},
                **{f"offline_{index_key(i, 'rms')}": r.offline[i] for i in INDICES},
                **{f"{i}_vs_offline_pct": d for i, d in r.deviation_pct().items()},
                "sequence_gaps": r.sequence_gaps,
                "wall_time_s": r.wall_time,
            }
            for r in bench.runs
        ],
        "change_vs_reference_pct": {
            name: [
                {"speed_m_s": v, **{f"{i}_rms_change_pct": per[f"rms@{v:g}"][i] for i in INDICES}}
                for v in sorted({r.speed for r in bench.runs})
            ]
            for name, per in bench.change_pct.items()
        },
    }
