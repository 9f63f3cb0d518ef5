"""Benchmark: the physics core's hot paths against established implementations.

Run as a plain script (not collected by pytest)::

    .venv/bin/python tests/benchmarks/bench_core.py

All timings are best of N with ``time.perf_counter`` in this one process, ours and the peer's
side by side, on the same inputs, and every pair is checked to give the same numbers:

1. Exact RMS of one parameter point (``simulate.rms_exact`` on the FO-ISD, Class C, 20 m/s)
   against adaptive quadrature (``scipy.integrate.quad``) of the same integrand in ``ln f``.
   Target < 2 ms.
2. A 60 s run at 1 kHz of the integer-order ISD (``integer_isd()``): our block simulation of
   the ZOH-discretised closed loop against python-control's ``forced_response`` of the same
   continuous model (``control.ss(A, B, C, D)``) discretised with
   ``control.sample_system(..., "zoh")``. Target < 50 ms for the simulation; model building
   (realisation, verification, discretisation) is timed separately.
3. The fractional derivative of order 0.82 of a road-velocity signal (60 000 samples, full
   memory, classical Grunwald-Letnikov weights): ``grunwald.gl_derivative`` against
   ``differint.differint.GL``. differint convolves by a circular FFT of the record's length, so
   it is given the record zero-padded to twice its length (without the padding its result wraps
   around; that error is printed too).
4. For information: the GL reference simulation of the FO quarter car (60 s at 1 kHz) and the
   same run by the approximated state space.

Always exits 0: it reports, it does not gate.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import control
import differint.differint as dfi
import numpy as np
from fosusp_core.grunwald import gl_derivative, quarter_car_gl
from fosusp_core.lti import discretise
from fosusp_core.quarter_car import INDICES, QuarterCar, fo_isd, frequency_response, integer_isd
from fosusp_core.road import iso_road, road_psd
from fosusp_core.simulate import quarter_car_model, rest_state, rms_exact, time_response
from scipy import integrate


def best(fn: Callable[[], object], repeat: int) -> float:
    """Best wall time [s] of ``repeat`` calls."""
    out = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out


def ms(x: float) -> str:
    return f"{1e3 * x:10.2f} ms"


def row(name: str, ours: float, peer: float | None, target: float | None) -> str:
    ratio = f"{peer / ours:8.1f}x" if peer is not None else "       —"
    verdict = "—" if target is None else ("PASS" if ours < target else "FAIL")
    tgt = f"< {1e3 * target:g} ms" if target is not None else "—"
    return f"{name:<44} {ms(ours)} {ms(peer) if peer is not None else '          —':>13} {ratio}   {tgt:<9} {verdict}"


def bench_rms(car: QuarterCar, lines: list[str], checks: list[str]) -> None:
    """1. Exact RMS of one parameter point against scipy quad of the same integrand."""
    rms_exact(car, "C", 20.0)

    def quad_rms() -> list[float]:
        out = []
        for k in INDICES:

            def integrand(lnf: float, k: str = k) -> float:
                f = math.exp(lnf)
                h = frequency_response(car, [f])[k][0]
                return float(abs(h) ** 2 * road_psd(f, "C", 20.0) * f)

            top = math.log(1e4)
            val, _ = integrate.quad(integrand, math.log(1e-4), top, limit=400, epsabs=0, epsrel=1e-10)
            # Above 1e4 Hz the integrand in ln f falls as 1/f: the rest of the integral is its end value.
            out.append(math.sqrt(val + integrand(top)))
        return out

    ours_rms = rms_exact(car, "C", 20.0)
    peer_rms = quad_rms()
    t_ours = best(lambda: rms_exact(car, "C", 20.0), 50)
    t_peer = best(quad_rms, 3)
    lines.append(row("exact RMS, one point (vs scipy quad)", t_ours, t_peer, 2e-3))
    diff = max(abs(ours_rms[k] / p - 1) for k, p in zip(INDICES, peer_rms))
    checks.append(f"exact RMS: largest relative difference from quad {diff:.1e}")


def bench_time_response(z: np.ndarray, fs: float, lines: list[str], checks: list[str]) -> None:
    """2. 60 s at 1 kHz of the integer-order ISD against python-control's forced_response."""
    ioc = integer_isd()
    t_build = best(lambda: discretise(quarter_car_model(ioc), 1 / fs, "zoh"), 5)
    ss = quarter_car_model(ioc)
    ours_sys = discretise(ss, 1 / fs, "zoh")
    x0 = rest_state(ours_sys, float(z[0]))
    y_ours, _ = ours_sys.simulate(z, x0)
    t_ours = best(lambda: ours_sys.simulate(z, x0), 20)

    csys = control.sample_system(control.ss(ss.A, ss.B, ss.C, ss.D), 1 / fs, "zoh")
    t_grid = np.arange(z.size) / fs

    def run_control() -> np.ndarray:
        return np.asarray(control.forced_response(csys, T=t_grid, U=z, X0=x0).outputs)

    y_peer = run_control()
    t_peer = best(run_control, 3)
    lines.append(row(f"60 s @ 1 kHz, integer ISD ({ours_sys.n_states} states)", t_ours, t_peer, 50e-3))
    lines.append(row("  + building the model (realise, verify, ZOH)", t_build, None, None))
    agree = max(
        float(np.max(np.abs(y_ours[:, i] - y_peer[i])) / np.max(np.abs(y_peer[i]))) for i in range(len(INDICES))
    )
    checks.append(f"60 s run: largest difference from python-control {agree:.1e} (relative to each output's peak)")


def bench_gl(z: np.ndarray, fs: float, lines: list[str], checks: list[str]) -> None:
    """3. The GL fractional derivative of a road-velocity signal against differint.GL."""
    vel = np.gradient(z, 1 / fs)
    q = 0.82
    n = vel.size
    d_ours = gl_derivative(vel, q, 1 / fs)
    t_ours = best(lambda: gl_derivative(vel, q, 1 / fs), 10)
    padded = np.concatenate([vel, np.zeros(n)])
    span = (2 * n - 1) / fs

    def run_differint() -> np.ndarray:
        return np.asarray(dfi.GL(q, padded, 0.0, span, 2 * n))[:n]

    d_peer = run_differint()
    t_peer = best(run_differint, 3)
    lines.append(row("GL D^0.82, 60 000 samples, full memory", t_ours, t_peer, None))
    direct = np.convolve(vel, dfi.GLcoeffs(q, n - 1))[:n] * fs**q  # O(N^2) reference
    scale = float(np.max(np.abs(direct)))
    checks.append(
        f"GL derivative: ours vs differint {np.max(np.abs(d_ours - d_peer)) / scale:.1e}; against a direct O(N^2) "
        f"convolution: ours {np.max(np.abs(d_ours - direct)) / scale:.1e}, differint "
        f"{np.max(np.abs(d_peer - direct)) / scale:.1e} (of the peak)"
    )
    wrapped = np.asarray(dfi.GL(q, vel, 0.0, (n - 1) / fs, n))
    checks.append(
        f"  (differint without padding wraps around: error {np.max(np.abs(wrapped - d_ours)) / scale:.1e} of peak)"
    )


def main() -> int:
    lines: list[str] = []
    checks: list[str] = []
    car = fo_isd()
    bench_rms(car, lines, checks)
    fs, dur = 1000.0, 60.0
    road = iso_road("C", 20.0, dur, fs=fs, seed=1)
    z = np.asarray(road.z)
    bench_time_response(z, fs, lines, checks)
    bench_gl(z, fs, lines, checks)

    # 4. FO quarter car, 60 s at 1 kHz: GL reference and approximated state space
    t_gl = best(lambda: quarter_car_gl(car, z, 1 / fs), 2)
    t_ss = best(lambda: time_response(car, road), 5)
    lines.append(row("FO-ISD 60 s @ 1 kHz: GL reference (10 s memory)", t_gl, None, None))
    lines.append(row("FO-ISD 60 s @ 1 kHz: state space, build + run", t_ss, None, None))

    head = f"{'benchmark':<44} {'ours':>13} {'peer':>13} {'peer/ours':>9}   {'target':<9} result"
    print(head)
    print("-" * len(head))
    for line in lines:
        print(line)
    print()
    print("peers: scipy.integrate.quad (1), python-control forced_response (2), differint.GL (3)")
    for c in checks:
        print(c)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
