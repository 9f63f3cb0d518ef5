"""The demo's numbers: FO-ISD against the passive strut on one study, offline, with the bench beside them.

:func:`compute_demo` computes everything the demo report shows from the model alone (each
suspension's indices as a :class:`~fosusp_bringup.evaluate.SuspensionResult`, its frequency and
bump responses, the FO network's admittance in its three forms);
:func:`fosusp_bringup.demo_bench.compute_bench` plays the same study's roads on the bench graph,
and its :class:`~fosusp_bringup.demo_bench.BenchResults` join them in :attr:`DemoResults.bench`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from fosusp_core.metrics import improvement
from fosusp_core.networks import Disagreement, disagreement, paper_coefficients, paper_network
from fosusp_core.oustaloup import oustaloup_approximation
from fosusp_core.quarter_car import (
    INDICES,
    PAPER_APPROXIMATION,
    QuarterCar,
    Responses,
    fo_isd,
    frequency_response,
    passive_reference,
    peak_gains,
)
from fosusp_core.road import bump as bump_profile
from fosusp_core.simulate import Indices, bump_response, lift_off, rms_exact, time_response

from fosusp_bringup.demo_bench import BenchResults
from fosusp_bringup.evaluate import Scenario, SuspensionResult

if TYPE_CHECKING:
    from fosusp_core.fotf import FOTF
    from fosusp_core.simulate import TimeResponse

__all__ = ["GAIN_BAND_HZ", "ADMITTANCE_BAND_HZ", "DemoResults", "demo_steps", "compute_demo"]

GAIN_BAND_HZ = (0.1, 15.0)
"""Frequency band of the gain plots [Hz] (the paper's 0-15 Hz, log axis from 0.1 Hz)."""
ADMITTANCE_BAND_HZ = (0.01, 100.0)
"""Frequency band of the network admittance comparison [Hz] (the paper's 1e-2..1e2 Hz)."""


@dataclass(frozen=True, eq=False)
class DemoResults:
    """Everything the demo report shows, computed by :func:`compute_demo`.

    Attributes
    ----------
    study : Scenario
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
        The same study's roads run through the bench graph
        (:func:`~fosusp_bringup.demo_bench.compute_bench`), if it was run.
    """

    study: Scenario
    reference: str
    results: list[SuspensionResult]
    change_pct: dict[str, dict[str, dict[str, float]]]
    responses: dict[str, Responses]
    bump_histories: dict[str, TimeResponse]
    admittance: dict[str, FOTF]
    admittance_gap: Disagreement
    bench: BenchResults | None = None


def demo_steps(study: Scenario, n_cars: int = 2) -> int:
    """How many times :func:`compute_demo` calls ``progress`` (for a progress bar's total)."""
    return n_cars * (len(study.speeds) + 4) + 1


def compute_demo(
    study: Scenario,
    cars: Sequence[QuarterCar] | None = None,
    *,
    progress: Callable[[str], None] | None = None,
) -> DemoResults:
    """The demo's whole computation: one function, so another engine (a ROS graph) can replace it.

    Parameters
    ----------
    study : Scenario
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
        history = bump_response(car, height=b.height, length=b.length, speed=b.speed)
        ptp = history.ptp()
        lift = lift_off(history.t, history.tyre_load, car.static_wheel_load)
        step(f"{car.name}: bump peak-to-peak")
        histories[car.name] = time_response(car, bump_road)
        step(f"{car.name}: bump time history")
        responses[car.name] = frequency_response(car, f)
        step(f"{car.name}: frequency response")
        results.append(SuspensionResult(car.name, "built-in preset", rms, peaks, ptp, lift))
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
