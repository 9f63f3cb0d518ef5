"""The paper's network given as its printed coefficients A..H (Table 1) instead of its elements.

Its orders a = 0.82 and b = 0.88 are not commensurate, so the Oustaloup state space of the
coefficient form has degree 61 and cannot be built in double precision. The exact indices
(PSD integration, gain peaks) and the bump must not need it; the time-domain methods that do
need it must say so and what to use instead.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fosusp_bringup.cli import main
from fosusp_bringup.evaluate import Scenario, evaluate, index_key
from fosusp_bringup.fileio import load_suspension
from fosusp_core.errors import RealisationError
from fosusp_core.fotf import FOTF
from fosusp_core.networks import disagreement, paper_coefficients, paper_network
from fosusp_core.quarter_car import INDICES, QuarterCar, from_dict, preset

from fosusp_core import simulate

ROOT = Path(__file__).resolve().parents[2]
COEF_FILE = ROOT / "config" / "suspensions" / "fo_isd_coefficients.yaml"
STUDY = Scenario()  # Class C at 10, 20, 30 m/s and the paper's bump


def coefficient_car() -> QuarterCar:
    return load_suspension(COEF_FILE)


def element_car(ca: float) -> QuarterCar:
    return from_dict({"preset": "fo_isd", "inerter": {"network": {"elements": {"Ca": ca}}}})


def test_the_shipped_file_is_the_fo_isd_car_with_the_printed_coefficients() -> None:
    car, fo = coefficient_car(), preset("fo_isd")
    assert car.inerter is not None and fo.inerter is not None
    assert isinstance(car.inerter.network, FOTF)
    w = 2 * np.pi * np.logspace(-2, 2, 50)
    np.testing.assert_allclose(car.inerter.network.freqresp(w), paper_coefficients().freqresp(w), rtol=1e-12)
    assert (car.ms, car.mu, car.kt, car.k, car.c) == (fo.ms, fo.mu, fo.kt, fo.k, fo.c)
    assert (car.inerter.b, car.inerter.Ke, car.inerter.Rm) == (fo.inerter.b, fo.inerter.Ke, fo.inerter.Rm)
    assert car.approximation is None and car.is_fractional


@pytest.mark.parametrize("ca", [0.08, 0.075])
def test_coefficient_form_gives_the_element_forms_indices_within_their_disagreement(ca: float) -> None:
    """Ca = 0.08 F is Table 1 (admittances 0.62 dB apart), 0.075 F the value that matches the
    printed coefficients (0.13 dB, docs/PHYSICS.md §3.3). Measured: RMS within 2.0 % and 0.13 %,
    bump peak-to-peak within 0.4 %."""
    gap = disagreement(paper_network(Ca=ca).admittance(), paper_coefficients())
    allowed = 10 ** (gap.max_db / 20) - 1  # the admittances' largest gain ratio: 7.4 % and 1.5 %
    got, want = evaluate(coefficient_car(), STUDY), evaluate(element_car(ca), STUDY)
    pairs = [(got.rms[v][i], want.rms[v][i]) for v in STUDY.speeds for i in INDICES]
    pairs += [(got.bump_ptp[i], want.bump_ptp[i]) for i in INDICES]
    rel = [g / w - 1 for g, w in pairs]
    assert all(math.isfinite(g) and g > 0 for g, _ in pairs)
    assert max(map(abs, rel)) <= allowed, (rel, gap)
    assert max(map(abs, rel)) > 1e-4  # two different networks: the file's coefficients were used


@pytest.mark.parametrize("make", [coefficient_car, lambda: preset("fo_isd")], ids=["coefficients", "elements"])
def test_the_exact_indices_and_the_bump_build_no_state_space(
    make: Callable[[], QuarterCar], monkeypatch: pytest.MonkeyPatch
) -> None:
    def refused(*_args: object, **_kwargs: object) -> None:
        raise AssertionError("a state space was built")

    for name in ("realise", "discretise", "quarter_car_model", "network_model"):
        monkeypatch.setattr(simulate, name, refused)
    res = evaluate(make(), Scenario(speeds=(20.0,)))
    assert all(math.isfinite(res.rms[20.0][i]) and math.isfinite(res.bump_ptp[i]) for i in INDICES)
    assert res.lift_off is not None and res.lift_off.lifts  # the paper's bump, as for the element form


def test_hold_methods_say_what_failed_and_what_is_allowed_and_the_alternatives_work() -> None:
    car = coefficient_car()
    with pytest.raises(RealisationError) as info:
        simulate.bump_ptp(car, method="foh")
    text = str(info.value)
    assert "nan" not in text
    for part in ("'FO-ISD (A..H)'", "coefficient form", "s^1.7, s^0.88, s^0.82", "degree 61", "non-finite",
                 "10 Oustaloup cells", "`elements:`", "`approximation:`", "'fft'", "'gl'"):  # fmt: skip
        assert part in text, part
    assert isinstance(info.value.__cause__, RealisationError)
    exact = simulate.bump_ptp(car, method="fft")
    for other in (
        simulate.bump_ptp(car, method="gl"),  # measured 0.4 % below
        simulate.bump_ptp(car.with_(approximation={"wb": 1e-3, "wh": 1e3, "cells": 2}), method="foh"),  # 0.2 %
    ):
        for i in INDICES:
            assert other[i] == pytest.approx(exact[i], rel=0.01), i


def test_fosusp_simulate_on_the_coefficient_file_prints_the_indices(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", str(COEF_FILE), "--speeds", "20", "--json"]) == 0
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    (entry,) = json.loads(out)["suspensions"]
    want = evaluate(coefficient_car(), Scenario(speeds=(20.0,)))
    assert entry["name"] == "FO-ISD (A..H)" and entry["source"] == str(COEF_FILE)
    for i in INDICES:
        assert entry["rms"][0][index_key(i, "rms")] == pytest.approx(want.rms[20.0][i], rel=1e-12)
        assert entry["bump_ptp"][index_key(i, "ptp")] == pytest.approx(want.bump_ptp[i], rel=1e-12)
    assert main(["simulate", str(COEF_FILE), "--speeds", "20"]) == 0
    table = capsys.readouterr().out
    assert "FO-ISD (A..H)" in table and "bump peak-to-peak" in table
    assert f"{want.rms[20.0]['working_space']:.4g}" in table
