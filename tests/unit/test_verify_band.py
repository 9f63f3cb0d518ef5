"""The band a realisation is checked over: the caller's (``--wb/--wh``), named in every output.

The default band stays :data:`~fosusp_core.synthesis.VERIFY_BAND` on today's 241-point grid.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_core.errors import ParameterError, RealisationError
from fosusp_core.integer_order import integer_order_network
from fosusp_core.networks import Capacitor, Network, Parallel, Resistor, admittance_at, paper_network
from fosusp_core.networks_parse import EXAMPLE
from fosusp_core.oustaloup import approximate
from fosusp_core.rounded_networks import round_to_series
from fosusp_core.synthesis import (
    VERIFY_BAND,
    VERIFY_RTOL,
    check_points,
    require_realises,
    synthesize,
    verify,
)

WIDE = (1e-6, 1e6)
EQ7 = ([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])
# 1 S in parallel with 0.134 uF: the capacitor is 1.3e-4 of the admittance at 1e3 rad/s and
# 0.13 at 1e6 rad/s, so rounding it to E24 (0.13 uF) shows only over the wide band.
SMALL_C = ([1.34e-7, 1.0], [1.0])


def todays_grid() -> np.ndarray:
    """The grid every check used before the band was the caller's: 241 points over 1e-3..1e3."""
    x = np.linspace(-3.0, 3.0, 241)
    x[1:-1] += 1e-3 * (math.sqrt(2.0) - 1.0) * (x[1] - x[0])
    return 10.0**x


def rel_error(net: Network, num: list[float] | np.ndarray, den: list[float] | np.ndarray, w: np.ndarray) -> float:
    s = 1j * w
    want = np.polyval(num, s) / np.polyval(den, s)
    return float(np.max(np.abs(admittance_at(net, s) - want) / np.abs(want)))


# ---------------------------------------------------------------------------- the check itself
def test_check_points_keep_the_default_grid_and_its_density() -> None:
    assert check_points(VERIFY_BAND) == 241
    assert check_points((1e-9, 1e9)) == 721  # 40 a decade, as the default band has
    assert check_points(WIDE) == 481
    assert check_points((1.0, 10.0)) == 241
    for bad in [(1e3, 1e-3), (0.0, 1.0), (1.0, math.inf), (1.0, 1.0)]:
        with pytest.raises(ParameterError, match="verification band"):
            check_points(bad)
    with pytest.raises(ParameterError, match="verification band"):
        synthesize(*EQ7, band=(1e3, 1e-3))


def test_a_network_right_only_inside_the_default_band_is_caught_over_a_wide_band() -> None:
    # Target Y = 1 S; the network adds 0.1 nF: 1e-7 relative at 1e3 rad/s, 1e-4 at 1e6 rad/s.
    net = Parallel((Resistor(1.0, "R1"), Capacitor(1e-10, "C1")))
    assert require_realises(net, [1.0], [1.0]) < VERIFY_RTOL
    assert verify(net, [1.0], [1.0], band=WIDE) == pytest.approx(1e-4, rel=1e-6)
    with pytest.raises(RealisationError, match=r"differs from its target by 0\.0001 .* over 1e-06\.\.1e\+06 rad/s"):
        require_realises(net, [1.0], [1.0], band=WIDE, name="test")


def test_wide_band_synthesis_is_checked_and_recorded_over_that_band() -> None:
    ap = approximate(0.82, wb=WIDE[0], wh=WIDE[1], cells=2)
    num, den = ap.tf(whole=True)
    result = synthesize(num, den, band=WIDE)
    assert result.verify_band == WIDE and len(result) >= 4
    for r in result:
        assert r.verify_band == WIDE
        assert r.max_rel_error == verify(r.network, num, den, band=WIDE, points=481)
        assert "over 1e-06..1e+06 rad/s" in r.describe()
    w = np.logspace(-6, 6, 2001)
    assert rel_error(result[0].network, num, den, w) < VERIFY_RTOL


def test_rounding_error_is_taken_over_the_band_the_realisation_was_checked_over() -> None:
    wide = round_to_series(synthesize(*SMALL_C, band=WIDE)[0], "E24")
    default = round_to_series(synthesize(*SMALL_C)[0], "E24")
    assert (wide.band, default.band) == (WIDE, VERIFY_BAND)
    assert wide.max_rel_error == pytest.approx(rel_error(wide.network, *SMALL_C, np.array([1e6])), rel=1e-9)
    assert wide.max_rel_error > 3e-3
    assert default.max_rel_error < 1e-5
    assert "over 1e-06..1e+06 rad/s" in wide.describe()
    # An explicit band overrides the realisation's.
    assert round_to_series(synthesize(*SMALL_C)[0], "E24", band=WIDE).max_rel_error == wide.max_rel_error


def test_chain_checks_every_element_and_the_network_over_the_approximation_band() -> None:
    io = integer_order_network(paper_network(), wb=WIDE[0], wh=WIDE[1])
    assert io.verify_band == WIDE
    for er in io.elements:
        assert er.realisations.verify_band == WIDE and er.chosen.verify_band == WIDE
    w = np.logspace(-6, 6, 481)
    ref = io.approximated_admittance(w)
    got = admittance_at(io.network, 1j * w)
    assert float(np.max(np.abs(got - ref) / np.abs(ref))) < VERIFY_RTOL
    assert io.max_rel_error < VERIFY_RTOL


# ---------------------------------------------------------------------------- the default band
def test_default_band_is_todays_check() -> None:
    w = todays_grid()
    result = synthesize(*EQ7)
    assert result.verify_band == VERIFY_BAND
    for r in result:
        assert r.verify_band == VERIFY_BAND
        assert r.max_rel_error == rel_error(r.network, *EQ7, w)
    rr = round_to_series(result[0], "E24")
    assert rr.band == VERIFY_BAND and rr.max_rel_error == rel_error(rr.network, *EQ7, w)
    io = integer_order_network(paper_network())
    ref = io.approximated_admittance(w)
    err = float(np.max(np.abs(admittance_at(io.network, 1j * w) - ref) / np.abs(ref)))
    assert io.verify_band == VERIFY_BAND and io.max_rel_error == err


# ---------------------------------------------------------------------------- the command
def test_synthesize_coefficients_over_a_wide_band_names_it(tmp_path: Path) -> None:
    rep = tmp_path / "rep"
    args = ["--num", "1.34e-7", "1", "--den", "1", "--series", "E24"]
    run = run_fosusp("synthesize", *args, "--wb", "1e-6", "--wh", "1e6", "--report", str(rep))
    assert run.returncode == 0, run.stderr
    assert "0.001..1000" not in run.stdout
    # R∥C, which every procedure builds: one realisation, under each procedure's name.
    assert len(re.findall(r"verified: max relative error \S+ over 1e-06\.\.1e\+06 rad/s", run.stdout)) == 1
    assert "Foster I (RC) = Foster II (RC) = Cauer I (RC)" in run.stdout
    data = json.loads((rep / "results.json").read_text())
    assert data["verify_band_rad_s"] == [1e-6, 1e6]
    assert all(r["verify_band_rad_s"] == [1e-6, 1e6] for r in data["realisations"])
    assert data["rounded"]["band_rad_s"] == [1e-6, 1e6] and data["rounded"]["max_rel_error"] > 3e-3
    assert "over 1e-06..1e+06 rad/s" in (rep / "report.md").read_text()


def test_synthesize_network_over_a_wide_band_names_it() -> None:
    run = run_fosusp("synthesize", EXAMPLE, "--wb", "1e-6", "--wh", "1e6", "--series", "E24")
    assert run.returncode == 0, run.stderr
    assert "0.001..1000" not in run.stdout
    assert "against the approximated network over 1e-06..1e+06 rad/s" in run.stdout
    assert re.search(r"admittance error against the approximated network: max \S+ % over 1e-06\.\.1e\+06", run.stdout)


def test_approximate_over_a_wide_band_names_it(tmp_path: Path) -> None:
    rep = tmp_path / "rep"
    run = run_fosusp("approximate", "C:0.08^0.82", "--wb", "1e-6", "--wh", "1e6", "--report", str(rep))
    assert run.returncode == 0, run.stderr
    assert "0.001..1000" not in run.stdout and "verified: max relative error" in run.stdout
    data = json.loads((rep / "results.json").read_text())
    assert {tuple(r["verify_band_rad_s"]) for r in data["element"]["realisations"]} == {WIDE}


def test_synthesize_default_band_prints_todays_lines(tmp_path: Path) -> None:
    rep = tmp_path / "rep"
    eq7 = ["--num", *map(str, EQ7[0]), "--den", *map(str, EQ7[1])]
    run = run_fosusp("synthesize", *eq7, "--series", "E24", "--report", str(rep))
    assert run.returncode == 0, run.stderr
    data = json.loads((rep / "results.json").read_text())
    assert data["verify_band_rad_s"] == [0.001, 1000.0]
    verified = re.findall(r"verified: max relative error (\S+) over 0\.001\.\.1000 rad/s", run.stdout)
    assert [float(v) for v in verified] == [float(f"{r['max_rel_error']:.2e}") for r in data["realisations"]]
    assert f"immittance error vs target: max {100 * data['rounded']['max_rel_error']:.3g} % " in run.stdout
    assert "over 0.001..1000 rad/s" in (rep / "report.md").read_text()
    assert "1e-06" not in run.stdout
