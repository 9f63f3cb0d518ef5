"""Benchmark: integer-order approximation, passive synthesis and the whole FO -> circuit chain.

Run as a plain script (not collected by pytest)::

    .venv/bin/python tests/benchmarks/bench_synthesis.py

Best of N with ``time.perf_counter`` in this process, after a warm-up call (imports, caches).

1. Approximation of one element, s^0.82 over [1e-3, 1e3] rad/s with 2 cells (the paper's
   Eq. 7): our zero/pole/gain record plus its transfer-function coefficients, against the peer
   python-control building the same filter with ``control.zpk`` and converting it with
   ``control.tf`` (the coefficients are checked equal). Target < 1 ms.
2. Synthesis of one biquadratic (Eq. 7): :func:`synthesize` runs every applicable procedure
   (Foster, Cauer, the five-element quartets, the paper topology, the general procedure) and
   verifies each network at 241 frequencies. Target < 10 ms. There is no peer: no package in
   the environment synthesises passive networks (python-control has none).
3. The full chain and report: the paper's FO network to its integer-order circuit
   (:func:`integer_order_network`), and the report folder (Bode PNGs, suspension comparison,
   report.md, results.json). Target < 30 s. No peer.

Always exits 0: this reports, it does not gate.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import control
import numpy as np
from fosusp_bringup.synthesis_report import write_chain_report
from fosusp_core.integer_order import integer_order_network
from fosusp_core.networks import paper_network
from fosusp_core.oustaloup import matsuda, oustaloup, refined_oustaloup
from fosusp_core.synthesis import bott_duffin, synthesize

EQ7 = ([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])
NON_REGULAR = ([1.0, 1.0, 4.0], [1.0, 1.0, 1.0])


def best_of(fn: Callable[[], object], repeat: int) -> float:
    fn()
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def ours_tf() -> tuple[np.ndarray, np.ndarray]:
    return oustaloup(0.82, 1e-3, 1e3, 2).tf()


def peer_tf() -> control.TransferFunction:
    ap = oustaloup(0.82, 1e-3, 1e3, 2)
    return control.tf(control.zpk(ap.zeros, ap.poles, ap.gain))


def peer_only() -> control.TransferFunction:
    # The peer given the zeros, poles and gain already computed (the Oustaloup formula is ours).
    return control.tf(control.zpk(_Z, _P, _K))


_AP = oustaloup(0.82, 1e-3, 1e3, 2)
_Z, _P, _K = _AP.zeros, _AP.poles, _AP.gain


def chain_and_report() -> None:
    io = integer_order_network(paper_network())
    with tempfile.TemporaryDirectory() as tmp:
        write_chain_report(io, Path(tmp), series="E24")


def row(name: str, t: float, target: float | None, peer: str, ratio: str) -> str:
    limit = f"{target:g} s" if target is not None and target >= 1 else f"{(target or 0) * 1e3:g} ms"
    verdict = "-" if target is None else ("PASS" if t < target else "FAIL") + f" (< {limit})"
    return f"{name:<52}{t * 1e3:>12.3f}  {verdict:<20}{peer:>16}{ratio:>10}"


def main() -> int:
    num, den = ours_tf()
    tf = peer_tf()
    np.testing.assert_allclose(np.asarray(tf.num[0][0]), num, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(tf.den[0][0]), den, rtol=1e-12)

    t_ours = best_of(ours_tf, 2000)
    t_peer = best_of(peer_tf, 500)
    t_peer_only = best_of(peer_only, 500)
    t_refined = best_of(lambda: refined_oustaloup(0.82, 1e-3, 1e3, 2).tf(), 2000)
    t_matsuda = best_of(lambda: matsuda(0.82, 1e-3, 1e3, 2).tf(), 2000)
    t_syn = best_of(lambda: synthesize(*EQ7), 50)
    t_bd = best_of(lambda: bott_duffin(*NON_REGULAR, kind="impedance"), 50)
    t_chain = best_of(lambda: integer_order_network(paper_network()), 20)
    t_full = best_of(chain_and_report, 2)

    print(f"synthesis benchmarks, python {sys.version.split()[0]}, control {control.__version__}")
    print()
    head = f"{'name':<52}{'time [ms]':>12}  {'target':<20}{'peer [ms]':>16}{'ratio':>10}"
    print(head)
    print("-" * len(head))
    print(
        row(
            "approximate s^0.82, Oustaloup 2 cells (zpk + tf)",
            t_ours,
            1e-3,
            f"{t_peer * 1e3:.3f}",
            f"{t_ours / t_peer:.2f}",
        )
    )
    print(row("  peer control.tf(control.zpk(z, p, k)) only", t_peer_only, None, "-", "-"))
    print(row("approximate s^0.82, refined Oustaloup 2 cells", t_refined, 1e-3, "-", "-"))
    print(row("approximate s^0.82, Matsuda order 2", t_matsuda, 1e-3, "-", "-"))
    print(row("synthesize Eq. 7 (all procedures, each verified)", t_syn, 10e-3, "no peer", "-"))
    print(row("Bott-Duffin of a non-regular biquadratic", t_bd, 10e-3, "no peer", "-"))
    print(row("paper FO network -> integer-order network", t_chain, None, "no peer", "-"))
    print(row("chain + report (PNGs, suspension, md, json)", t_full, 30.0, "no peer", "-"))
    print()
    print("peer: python-control builds the same 2nd-order filter from our zeros, poles and gain")
    print("(ratio = ours / peer; the coefficients agree to 1e-12). No installed package does passive")
    print("network synthesis, so the synthesis rows have no peer.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
