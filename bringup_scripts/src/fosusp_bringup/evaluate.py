"""The indices of a suspension for one study (road class, speeds, bump), and their JSON form.

Only glue: every number comes from ``fosusp_core`` (``simulate.rms_exact``,
``quarter_car.peak_gains``, ``simulate.bump_ptp``, ``metrics.improvement``). The JSON keys
spell their units out (``body_acc_rms_m_s2``) so a results file reads without this code.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.errors import ParameterError
from fosusp_core.metrics import improvement
from fosusp_core.networks import Disagreement, disagreement, paper_coefficients, paper_network
from fosusp_core.oustaloup import oustaloup_approximation
from fosusp_core.quarter_car import (
    GAIN_UNITS,
    INDICES,
    PAPER_APPROXIMATION,
    UNITS,
    PeakGains,
    QuarterCar,
    Responses,
    fo_isd,
    frequency_response,
    passive_reference,
    peak_gains,
)
from fosusp_core.road import bump as bump_profile
from fosusp_core.road import iso_level
from fosusp_core.simulate import Indices, bump_ptp, rms_exact, time_response

if TYPE_CHECKING:
    from fosusp_core.fotf import FOTF
    from fosusp_core.hil import ActuatorDynamics
    from fosusp_core.simulate import TimeResponse

    from fosusp_bringup.session import BenchSession

__all__ = [
    "Bump",
    "Study",
    "SuspensionResult",
    "evaluate",
    "DemoResults",
    "compute_demo",
    "demo_steps",
    "index_key",
    "peaks_json",
    "result_json",
    "results_json",
    "study_json",
    "BenchRun",
    "BenchResults",
    "compute_bench",
    "bench_steps",
    "bench_json",
    "UNIT_SUFFIX",
    "GAIN_SUFFIX",
]

UNIT_SUFFIX: Mapping[str, str] = {"body_acc": "m_s2", "working_space": "m", "tyre_load": "N"}
"""JSON key suffix spelling each index's unit (m/s^2 -> ``m_s2``)."""
GAIN_SUFFIX: Mapping[str, str] = {"body_acc": "m_s2_per_m", "working_space": "m_per_m", "tyre_load": "N_per_m"}
"""JSON key suffix of each index's gain per metre of road displacement."""


@dataclass(frozen=True)
class Bump:
    """The 1 - cos bump of the peak-to-peak test.

    Parameters
    ----------
    height : float
        Bump height [m], finite and non-zero (negative: a pothole).
    length : float
        Bump length along the road [m], > 0.
    speed : float
        Vehicle speed over the bump [m/s], > 0.
    """

    height: float = 0.05
    length: float = 0.3
    speed: float = 10.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.height) and self.height != 0):
            raise ParameterError("bump height", self.height, "a finite non-zero number [m]")
        for name, value, unit in (("length", self.length, "m"), ("speed", self.speed, "m/s")):
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"bump {name}", value, f"a finite number > 0 {unit}")


@dataclass(frozen=True)
class Study:
    """What is computed for every suspension.

    Parameters
    ----------
    road_class : str
        ISO 8608 class ``"A"`` .. ``"H"`` of the random road.
    speeds : sequence of float
        Vehicle speeds for the RMS indices [m/s], each > 0.
    bump : Bump
        The bump for the peak-to-peak indices.
    """

    road_class: str = "C"
    speeds: tuple[float, ...] = (10.0, 20.0, 30.0)
    bump: Bump = field(default_factory=Bump)

    def __post_init__(self) -> None:
        object.__setattr__(self, "road_class", str(self.road_class).strip().upper())
        iso_level(self.road_class)  # raises ParameterError naming the allowed classes
        if not self.speeds:
            raise ParameterError("speeds", list(self.speeds), "at least one speed > 0 m/s")
        for v in self.speeds:
            if not (math.isfinite(v) and v > 0):
                raise ParameterError("speed", v, "a finite number > 0 m/s")
        if len(set(self.speeds)) != len(self.speeds):
            raise ParameterError("speeds", list(self.speeds), "distinct speeds [m/s]")


@dataclass(frozen=True)
class SuspensionResult:
    """The indices of one suspension in one study (SI units).

    Attributes
    ----------
    name : str
        The suspension's label.
    source : str
        Where it came from (a file path or ``preset:NAME``).
    rms : dict of float to Indices
        Speed [m/s] -> exact RMS (PSD method) [m/s^2, m, N].
    peaks : dict of str to PeakGains
        Index -> LF/HF peak gains [GAIN_UNITS] and frequencies [Hz].
    bump_ptp : Indices
        Peak-to-peak over the bump [m/s^2, m, N].
    """

    name: str
    source: str
    rms: dict[float, Indices]
    peaks: dict[str, PeakGains]
    bump_ptp: Indices


def evaluate(car: QuarterCar, study: Study, *, source: str = "") -> SuspensionResult:
    """Every index of ``car`` for ``study``, computed by the core."""
    rms = {v: rms_exact(car, study.road_class, v) for v in study.speeds}
    peaks = peak_gains(car)
    b = study.bump
    ptp = bump_ptp(car, height=b.height, length=b.length, speed=b.speed)
    return SuspensionResult(car.name, source, rms, peaks, ptp)


def index_key(index: str, what: str) -> str:
    """JSON key of one index value, e.g. ``index_key("body_acc", "rms") == "body_acc_rms_m_s2"``."""
    return f"{index}_{what}_{UNIT_SUFFIX[index]}"


def study_json(study: Study) -> dict[str, Any]:
    """The study's settings, keys with units."""
    return {
        "road_class": study.road_class,
        "road_level_Gd_n0_m3": iso_level(study.road_class),
        "rms_method": "exact PSD integration of the frequency response",
        "speeds_m_s": list(study.speeds),
        "bump": {
            "shape": "1 - cos",
            "height_m": study.bump.height,
            "length_m": study.bump.length,
            "speed_m_s": study.bump.speed,
        },
    }


def _indices_json(values: Indices, what: str) -> dict[str, float]:
    return {index_key(i, what): values[i] for i in INDICES}


def peaks_json(peaks: Mapping[str, PeakGains]) -> dict[str, dict[str, float]]:
    """Index -> LF/HF peak gain and frequency, keys with units."""
    out: dict[str, dict[str, float]] = {}
    for i in INDICES:
        p = peaks[i]
        unit = GAIN_SUFFIX[i]
        out[i] = {
            f"lf_gain_{unit}": p.lf_gain,
            "lf_freq_hz": p.lf_hz,
            f"hf_gain_{unit}": p.hf_gain,
            "hf_freq_hz": p.hf_hz,
        }
    return out


def result_json(result: SuspensionResult) -> dict[str, Any]:
    """One suspension's indices as plain JSON data, keys with units."""
    return {
        "name": result.name,
        "source": result.source,
        "rms": [{"speed_m_s": v, **_indices_json(r, "rms")} for v, r in result.rms.items()],
        "peaks": peaks_json(result.peaks),
        "bump_ptp": _indices_json(result.bump_ptp, "ptp"),
    }


def results_json(study: Study, results: Sequence[SuspensionResult]) -> dict[str, Any]:
    """A whole ``fosusp simulate`` run as JSON data."""
    return {
        "study": study_json(study),
        "units": dict(UNITS),
        "gain_units": dict(GAIN_UNITS),
        "suspensions": [result_json(r) for r in results],
    }


# ---------------------------------------------------------------------------- the demo
GAIN_BAND_HZ = (0.1, 15.0)
"""Frequency band of the gain plots [Hz] (the paper's 0-15 Hz, log axis from 0.1 Hz)."""
ADMITTANCE_BAND_HZ = (0.01, 100.0)
"""Frequency band of the network admittance comparison [Hz] (the paper's 1e-2..1e2 Hz)."""


@dataclass(frozen=True, eq=False)
class DemoResults:
    """Everything the demo report shows, computed by :func:`compute_demo`.

    Attributes
    ----------
    study : Study
        Road class, speeds and bump.
    reference : str
        Name of the suspension the changes are taken against (the passive strut).
    results : list of SuspensionResult
        Indices per suspension, the reference last.
    change_pct : dict
        Suspension -> quantity -> index -> % change against ``reference`` (negative = lower),
        quantity one of ``"rms@<speed>"``, ``"bump_ptp"``, ``"lf_peak"``, ``"hf_peak"``.
    responses : dict of str to Responses
        Frequency responses over :data:`GAIN_BAND_HZ` per suspension.
    bump_histories : dict of str to TimeResponse
        Time responses over the bump per suspension.
    admittance : dict of str to FOTF
        The FO network's admittance Ye(s) [S]: element form, coefficient form A..H and the
        integer-order (Oustaloup) form.
    admittance_gap : Disagreement
        How far the element and the coefficient forms disagree over :data:`ADMITTANCE_BAND_HZ`.
    bench : BenchResults or None
        The same study's roads run through the bench graph (:func:`compute_bench`), if it was run.
    """

    study: Study
    reference: str
    results: list[SuspensionResult]
    change_pct: dict[str, dict[str, dict[str, float]]]
    responses: dict[str, Responses]
    bump_histories: dict[str, TimeResponse]
    admittance: dict[str, FOTF]
    admittance_gap: Disagreement
    bench: BenchResults | None = None


def demo_steps(study: Study, n_cars: int = 2) -> int:
    """How many times :func:`compute_demo` calls ``progress`` (for a progress bar's total)."""
    return n_cars * (len(study.speeds) + 4) + 1


def compute_demo(
    study: Study,
    cars: Sequence[QuarterCar] | None = None,
    *,
    progress: Callable[[str], None] | None = None,
) -> DemoResults:
    """The demo's whole computation: one function, so another engine (a ROS graph) can replace it.

    Parameters
    ----------
    study : Study
        Road class, speeds [m/s] and bump.
    cars : sequence of QuarterCar, optional
        The suspensions, the reference (passive) last; default FO-ISD and passive.
    progress : callable, optional
        Called with a short description after each step (see :func:`demo_steps`).
    """
    step = progress or (lambda _what: None)
    cars = list(cars) if cars is not None else [fo_isd(), passive_reference()]
    f = np.logspace(np.log10(GAIN_BAND_HZ[0]), np.log10(GAIN_BAND_HZ[1]), 600)
    b = study.bump
    bump_road = bump_profile(b.height, b.length, b.speed)
    results: list[SuspensionResult] = []
    responses: dict[str, Responses] = {}
    histories: dict[str, TimeResponse] = {}
    for car in cars:
        rms: dict[float, Indices] = {}
        for v in study.speeds:
            rms[v] = rms_exact(car, study.road_class, v)
            step(f"{car.name}: RMS at {v:g} m/s")
        peaks = peak_gains(car)
        step(f"{car.name}: LF/HF peaks")
        ptp = bump_ptp(car, height=b.height, length=b.length, speed=b.speed)
        step(f"{car.name}: bump peak-to-peak")
        histories[car.name] = time_response(car, bump_road)
        step(f"{car.name}: bump time history")
        responses[car.name] = frequency_response(car, f)
        step(f"{car.name}: frequency response")
        results.append(SuspensionResult(car.name, "built-in preset", rms, peaks, ptp))
    reference = results[-1].name
    change: dict[str, dict[str, dict[str, float]]] = {r.name: {} for r in results[:-1]}

    def rms_at(v: float) -> Callable[[SuspensionResult], Mapping[str, float]]:
        return lambda r: r.rms[v].as_dict()

    quantities: dict[str, Callable[[SuspensionResult], Mapping[str, float]]] = {
        **{f"rms@{v:g}": rms_at(v) for v in study.speeds},
        "bump_ptp": lambda r: r.bump_ptp.as_dict(),
        "lf_peak": lambda r: {i: r.peaks[i].lf_gain for i in INDICES},
        "hf_peak": lambda r: {i: r.peaks[i].hf_gain for i in INDICES},
    }
    for quantity, get in quantities.items():
        pct = improvement({r.name: get(r) for r in results}, reference)
        for name, per_index in pct.items():
            change[name][quantity] = per_index
    exact = paper_network()
    pa = PAPER_APPROXIMATION
    elements, coefficients = exact.admittance(), paper_coefficients()
    admittance = {
        "element form (exact FO)": elements,
        "coefficient form A..H (E = 1)": coefficients,
        f"integer order (Oustaloup, {int(pa['cells'])} cells)": exact.admittance(
            oustaloup_approximation(pa["wb"], pa["wh"], int(pa["cells"]))
        ),
    }
    gap = disagreement(elements, coefficients, band_hz=ADMITTANCE_BAND_HZ)
    step("network admittance")
    return DemoResults(study, reference, results, change, responses, histories, admittance, gap)


# ---------------------------------------------------------------------------- the demo on the bench graph
BENCH_BAND_LIMIT_HZ = 25.0
"""Band limit of the roads the demo plays on the bench [Hz] (well above the 0..15 Hz analysis band)."""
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
        What the actuator answered to the study's bump (refused with the first offending time and
        value when the bump is beyond its limits).
    bringup_s, total_wall_s : float
        Bring-up time of the graph and wall time of everything on it [s].
    realtime_factor : float
        Bench time over wall time of the road runs.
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

    def run(self, name: str, speed: float) -> BenchRun:
        return next(r for r in self.runs if r.name == name and r.speed == speed)

    def rms_by_speed(self, name: str) -> dict[float, Indices]:
        return {r.speed: r.rms for r in self.runs if r.name == name}


_PRESET_OF = {"FO-ISD": "preset:fo_isd", "IO-ISD": "preset:integer_isd", "passive": "preset:passive"}


def bench_steps(study: Study, n_cars: int = 2) -> int:
    """How many times :func:`compute_bench` calls ``progress``."""
    return 1 + n_cars * len(study.speeds) + 2


def _iso_spec(road_class: str, speed: float, duration: float, band_limit: float) -> dict[str, Any]:
    """The run spec of one demo speed: ISO 8608 road seeded by the speed in m/s, band-limited."""
    return {
        "road": {"type": "iso8608", "class": road_class, "speed": float(speed),
                 "duration": float(duration), "seed": int(round(speed))},
        "band_limit": float(band_limit),
    }  # fmt: skip


def _bench_run(
    session: BenchSession, car: QuarterCar, speed: float, spec: dict[str, Any], fs: float, servo: ActuatorDynamics
) -> tuple[BenchRun, dict[str, Any]]:
    """Play ``spec`` on the bench and compare its record with the offline model of the same road.

    Returns the run and the rig's summary (bench and wall time of the run).
    """
    from fosusp_core.actuation import PHASE_DONE
    from fosusp_core.contract import COMMAND_TOPIC
    from fosusp_core.metrics import rms
    from fosusp_core.offline_loop import actuator_response

    from fosusp_bringup.graph_error import GraphError

    record = session.run(spec, run_id=f"{car.name}-{speed:g}", manifest={"speed": float(speed)})
    if record.failed:
        raise GraphError(f"bench run {record.run_id} {record.outcome}: {record.reason}")
    # Every number from the run's bag: what the DAQ recorded and what the actuator played.
    data = record.data
    assert data.samples is not None
    got = Indices(**{i: rms(data.samples[i]) for i in INDICES})
    commands = data.topics[COMMAND_TOPIC]
    played_z = np.asarray(commands["displacement"], dtype=float)[commands["phase"] != PHASE_DONE]
    t = np.arange(played_z.size) / fs
    offline = time_response(car, (t, actuator_response(played_z, fs, servo))).rms()
    gaps = sum(record.result.sequence_gaps().values())
    rig: dict[str, Any] = record.summaries.get("sim_rig", {})
    return BenchRun(car.name, float(speed), record.run_id, got, offline, record.wall_time, gaps), rig


def _change_vs_reference(
    study: Study, cars: Sequence[QuarterCar], runs: Sequence[BenchRun]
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
    study: Study,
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

    from fosusp_core.hil import ActuatorDynamics

    from fosusp_bringup.graph_config import load_config
    from fosusp_bringup.ros_domain import private_ros_env
    from fosusp_bringup.session import BenchSession, RunRefused

    step = progress or (lambda _what: None)
    cars = list(cars) if cars is not None else [fo_isd(), passive_reference()]
    for car in cars:
        if car.name not in _PRESET_OF:
            raise ParameterError("demo suspension", car.name, "one of " + ", ".join(_PRESET_OF))
    # The demo is about results, not fault detection: a loaded laptop must not make a live
    # circuit model look dead (see bench_nodes.qos.CIRCUIT_LEASE_S).
    config = load_config().with_(mode="lockstep", suspension=_PRESET_OF[cars[0].name], liveliness_lease=0.5)
    servo_cfg = config.node("sim_rig").get("actuator", {})
    servo = ActuatorDynamics(
        float(servo_cfg.get("natural_frequency", 0.0)),
        float(servo_cfg.get("damping", 0.7)),
        float(servo_cfg.get("delay", 0.0)),
    )
    fs = config.rate_hz
    tmp = tempfile.TemporaryDirectory(prefix="fosusp-demo-bench-") if work is None else None
    folder = Path(tmp.name) if tmp is not None else Path(work)
    t_all = time.perf_counter()
    runs: list[BenchRun] = []
    bench_time = wall = 0.0
    try:
        session = BenchSession(config, out=folder, env=private_ros_env(log_dir=folder / "ros_log"))
        try:
            session.start()
            bringup = time.perf_counter() - t_all
            step("bench graph up")
            b = study.bump
            bump = {"road": {"type": "bump", "height": b.height, "length": b.length, "speed": b.speed}}
            try:
                played = session.run(bump, run_id="bump")
                bump_answer = f"played ({played.outcome}): {played.result.message}"
            except RunRefused as e:
                bump_answer = str(e)
            step("bump offered to the actuator")
            for n, car in enumerate(cars):
                if n:
                    preset = _PRESET_OF[car.name]
                    session.reconfigure({"sim_rig": {"suspension": preset}, "circuit_model": {"suspension": preset}})
                for v in study.speeds:
                    road = _iso_spec(study.road_class, float(v), duration, band_limit)
                    run, rig = _bench_run(session, car, float(v), road, fs, servo)
                    bench_time += float(rig.get("bench_time_s", 0.0))
                    wall += float(rig.get("wall_time_s", 0.0))
                    runs.append(run)
                    step(f"{car.name}: bench run at {v:g} m/s")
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
        runs=runs,
        change_pct=_change_vs_reference(study, cars, runs),
        bump_answer=bump_answer,
        bringup_s=bringup,
        total_wall_s=time.perf_counter() - t_all,
        realtime_factor=bench_time / wall if wall > 0 else float("nan"),
    )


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
