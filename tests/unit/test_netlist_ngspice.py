"""SPICE netlists of synthesised networks, checked by ngspice in an AC analysis.

ngspice is a Debian package listed in system-packages.txt; ``fosusp test`` installs it. These
tests fail (they do not skip) without it, naming the package.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.integer_order import integer_order_network
from fosusp_core.netlist import DC_PATH_OHMS, read_wrdata_admittance, spice_deck, spice_subcircuit
from fosusp_core.networks import Capacitor, Inductor, Network, Resistor, admittance_at, paper_network
from fosusp_core.synthesis import bott_duffin, synthesize

EQ7 = ([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])
EQ8 = ([0.0082, 5.43, 3.57], [1.0, 1.52, 0.0023])


def ngspice() -> str:
    exe = shutil.which("ngspice")
    assert exe, "ngspice is not installed: `apt-get install ngspice` (system-packages.txt; `fosusp test` installs it)"
    return exe


def simulate(net: Network, tmp_path: Path, tag: str) -> tuple[np.ndarray, np.ndarray]:
    out = tmp_path / f"{tag}.txt"
    deck = tmp_path / f"{tag}.cir"
    deck.write_text(spice_deck(net, output=out, f_start_hz=0.01, f_stop_hz=100.0, points_per_decade=5))
    run = subprocess.run([ngspice(), "-b", str(deck)], capture_output=True, text=True, timeout=60, check=False)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "error" not in run.stdout.lower(), run.stdout
    return read_wrdata_admittance(out)


def networks() -> list[tuple[str, Network]]:
    cases = [(f"eq7 {r.name}", r.network) for r in synthesize(*EQ7)]
    cases += [(f"eq8 {r.name}", r.network) for r in synthesize(*EQ8)]
    cases.append(("bott-duffin", bott_duffin([1.0, 1.0, 4.0], [1.0, 1.0, 1.0], kind="impedance").network))
    cases.append(("paper integer-order", integer_order_network(paper_network()).network))
    return cases


@pytest.mark.parametrize(("tag", "net"), networks(), ids=[t for t, _ in networks()])
def test_ngspice_admittance_matches_within_0p1_percent(tag: str, net: Network, tmp_path: Path) -> None:
    f, y_spice = simulate(net, tmp_path, tag.replace(" ", "_").replace("(", "").replace(")", ""))
    assert f.size >= 20
    np.testing.assert_allclose(f[[0, -1]], [0.01, 100.0], rtol=1e-9)
    ours = admittance_at(net, 2j * np.pi * f)
    err = np.abs(y_spice - ours) / np.abs(ours)
    assert float(err.max()) < 1e-3, (tag, float(err.max()))


def test_floating_node_gets_a_dc_path_and_still_simulates(tmp_path: Path) -> None:
    net = Capacitor(2.0, "C1") + Capacitor(3.0, "C2")  # node n1 sees capacitors only
    sub = spice_subcircuit(net)
    assert f"RDC_n1 n1 b {DC_PATH_OHMS:g}" in sub
    f, y = simulate(net, tmp_path, "series_caps")
    np.testing.assert_allclose(y, 2j * np.pi * f * 1.2, rtol=1e-4)


def test_subcircuit_lines_and_refusals() -> None:
    net = Resistor(4.69, "R1") + (Inductor(0.5, "Lb.L1") | Resistor(2.0, "Lb.R1"))
    lines = spice_subcircuit(net, name="ISD").splitlines()
    assert lines[0] == ".subckt ISD a b" and lines[-1] == ".ends ISD"
    assert "R1 a n1 4.69" in lines and "Lb_L1 n1 b 0.5" in lines and "RLb_R1 n1 b 2" in lines
    with pytest.raises(ParameterError, match="approximate and synthesise fractional elements first"):
        spice_subcircuit(paper_network())
    with pytest.raises(ParameterError, match="subcircuit name"):
        spice_subcircuit(net, name="1bad")
    with pytest.raises(ParameterError, match="AC sweep band"):
        spice_deck(net, f_start_hz=10.0, f_stop_hz=1.0)
    with pytest.raises(ParameterError, match="without spaces"):
        spice_deck(net, output="a b.txt")
