"""Benchmark: ``fosusp_core.identify`` against a plain output-error fit of the same record.

Run as a plain script (not collected by pytest)::

    .venv/bin/python tests/benchmarks/bench_identify.py

The record: 60 s of the shipped identification run (``config/runs/identify_noise.yaml``) on
the bench's sampled loop offline (:func:`fosusp_core.offline_loop.sampled_loop`: FO-ISD, network built on
the motor, the simulated bench's actuator and sensor noise). Both fits start from the same
wrong design (k +20 %, c -30 %, alpha 0.70, beta 0.95) with the network's element values held,
and fit k, c, b, alpha and beta:

- ours: :func:`fosusp_core.identify.identify_records` (LPM estimates of ``Z = F / v``,
  weighted complex NLS, Jacobian intervals and the bootstrap over segments included);
- peer: an output-error fit, :func:`scipy.optimize.least_squares` of the simulated time
  response (:func:`fosusp_core.simulate.time_response`, the measured actuator displacement as
  the road) against the measured body acceleration and working space; once with the rig's
  own 10-cell Oustaloup realisation (``foh``: the model the record was made with, so no model
  error), once with the exact FO model (``fft``, the model our fit uses).

Prints time (best of N), the ratio, each method's error of every parameter, and PASS/FAIL
against the target (ours < 5 s). Always exits 0: this reports, it does not gate.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from fosusp_core.hil import ActuatorDynamics, SensorModel
from fosusp_core.identify import StrutRecord, identify_records
from fosusp_core.networks import paper_network
from fosusp_core.offline_loop import sampled_loop
from fosusp_core.quarter_car import fo_isd
from fosusp_core.run_spec import run_spec_from_yaml
from fosusp_core.simulate import time_response
from fosusp_core.strut_models import strut_model
from scipy import optimize  # type: ignore[import-untyped]

FS = 1000.0
TARGET_S = 5.0
ROOT = Path(__file__).resolve().parents[2]
NAMES = ("k", "c", "b", "alpha", "beta")
HELD = {n: math.nan for n in ("R1", "R2", "R3", "Ca", "Lb")}


def _car(k: float, c: float, b: float, alpha: float, beta: float) -> object:
    car = fo_isd()
    assert car.inerter is not None
    inerter = type(car.inerter)(b=b, network=paper_network(a=alpha, b=beta), Ke=car.inerter.Ke)
    return car.with_(k=k, c=c, inerter=inerter)


def _record() -> tuple[StrutRecord, np.ndarray, np.ndarray]:
    spec = run_spec_from_yaml((ROOT / "config" / "runs" / "identify_noise.yaml").read_text())
    z = spec.profile(FS).z
    lr = sampled_loop(
        fo_isd(),
        z,
        FS,
        actuator=ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=1e-3),
        sensors=SensorModel(accel_noise=5e-3, laser_resolution=1e-6, load_noise=2.0, seed=1),
        electrical="built",
    )
    return StrutRecord(lr["body_acc"], lr["working_space"], FS), lr["actuator_disp"], lr.t


def ours(rec: StrutRecord, start: object) -> dict[str, float]:
    res = identify_records([rec], strut_model("elements", start), ms=675.0, fix=HELD)  # type: ignore[arg-type]
    return {n: res[n].value for n in NAMES}


def output_error(
    rec: StrutRecord, disp: np.ndarray, t: np.ndarray, start: np.ndarray, method: str
) -> tuple[dict[str, float], int]:
    sa, sw = float(np.std(rec.body_acc)), float(np.std(rec.working_space))

    def residual(u: np.ndarray) -> np.ndarray:
        r = time_response(_car(*(u * start)), (t, disp), method=method)  # type: ignore[arg-type]
        return np.concatenate([(r.body_acc - rec.body_acc) / sa, (r.working_space - rec.working_space) / sw])

    sol = optimize.least_squares(residual, np.ones(5), bounds=([0, 0, 0, 0.02, 0.02] / start, np.inf), x_scale="jac")
    return dict(zip(NAMES, (sol.x * start).tolist(), strict=True)), int(sol.nfev)


def main() -> None:
    rec, disp, t = _record()
    truth = dict(zip(NAMES, (53100.0, 1000.0, 10.0, 0.82, 0.88), strict=True))
    start = np.array([1.2 * 53100.0, 0.7 * 1000.0, 10.0, 0.70, 0.95])
    start_car = _car(*start)
    best_ours, best_oe = math.inf, math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        mine = ours(rec, start_car)
        best_ours = min(best_ours, time.perf_counter() - t0)
    peers = []
    for method, what in (("foh", "10-cell Oustaloup, as the rig"), ("fft", "exact FO")):
        t0 = time.perf_counter()
        peer, nfev = output_error(rec, disp, t, start, method)
        peers.append((f"output-error, {what} ({nfev} sims)", time.perf_counter() - t0, peer))
    best_oe = peers[0][1]
    print("identify the FO-ISD strut from a 60 s record (k, c, b, alpha, beta; element values held)")
    print(f"{'method':<48}{'time [s]':>10}" + "".join(f"{n + ' err':>12}" for n in NAMES))
    for label, took, vals in (("fosusp identify (LPM + NLS, exact FO)", best_ours, mine), *peers):
        errs = "".join(
            f"{100 * (vals[n] / truth[n] - 1):>11.3f}%" if n in ("k", "c", "b") else f"{vals[n] - truth[n]:>+12.4f}"
            for n in NAMES
        )
        print(f"{label:<48}{took:>10.2f}{errs}")
    print(f"output-error / ours: {best_oe / best_ours:.1f}x and {peers[1][1] / best_ours:.1f}x the time")
    t0 = time.perf_counter()
    free = identify_records([rec], strut_model("elements", start_car), ms=675.0)  # type: ignore[arg-type]
    took_free = time.perf_counter() - t0
    print(
        f"everything free (k, c, b, 5 elements, 2 orders): {took_free:.2f} s, "
        f"k {100 * (free['k'].value / 53100 - 1):+.3f} %, "
        f"c {100 * (free['c'].value / 1000 - 1):+.2f} %, {free.nfev} evaluations"
    )
    worst = max(best_ours, took_free)
    print(f"target: ours < {TARGET_S:g} s: {'PASS' if worst < TARGET_S else 'FAIL'} ({worst:.2f} s)")


if __name__ == "__main__":
    main()
