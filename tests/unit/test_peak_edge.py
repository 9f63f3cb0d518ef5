"""A gain maximum at a band's edge is flagged as no peak, in the result, the JSON and the tables."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_bringup.evaluate import Scenario, evaluate, peak_cell, peaks_json
from fosusp_bringup.report import fmt
from fosusp_bringup.simulate_cmd import format_table
from fosusp_core.errors import ParameterError
from fosusp_core.quarter_car import INDICES, QuarterCar, frequency_response, peak_gains, preset


def heavy_damper() -> QuarterCar:
    # c = 5000 N s/m damps the body mode away: body acceleration rises all the way to 4 Hz
    return QuarterCar(675.0, 62.5, 290_000.0, 53_100.0, 5000.0, name="heavy")


def test_a_gain_still_rising_at_4_hz_is_flagged_at_the_upper_edge() -> None:
    p = peak_gains(heavy_damper())["body_acc"]
    assert p.lf_at_edge and p.edge("lf") == "upper"
    assert p.lf_hz == pytest.approx(4.0, abs=0.01)
    # it is indeed still rising there: the gain just above the split is larger
    g = np.abs(frequency_response(heavy_damper(), [p.lf_hz, 4.2]).body_acc)
    assert g[1] > g[0]
    assert peak_cell(p, "lf", fmt) == "no peak below 4 Hz (rising to the edge)"


def test_a_gain_falling_from_4_hz_is_flagged_at_the_lower_edge_of_the_hf_band() -> None:
    p = peak_gains(heavy_damper())["working_space"]
    assert p.hf_at_edge and p.edge("hf") == "lower"
    assert peak_cell(p, "hf", fmt) == "no peak above 4 Hz (falling from the edge)"


@pytest.mark.parametrize("name", ["fo_isd", "integer_isd", "passive"])
def test_the_presets_have_true_peaks(name: str) -> None:
    for i, p in peak_gains(preset(name)).items():
        assert not p.lf_at_edge and not p.hf_at_edge, i
        assert p.edge("lf") == p.edge("hf") == ""
        assert peak_cell(p, "lf", fmt).endswith(f"@ {p.lf_hz:.2f} Hz")


def test_a_narrower_band_moves_the_edge_with_it() -> None:
    # the passive body mode near 1.3 Hz lies above a 1 Hz split: the LF band's maximum is its edge
    p = peak_gains(preset("passive"), split_hz=1.0)["body_acc"]
    assert p.lf_at_edge and p.edge("lf") == "upper" and p.split_hz == 1.0
    assert peak_cell(p, "lf", fmt) == "no peak below 1 Hz (rising to the edge)"


def test_edge_refuses_an_unknown_band() -> None:
    with pytest.raises(ParameterError):
        peak_gains(preset("passive"))["body_acc"].edge("mf")


def test_json_and_simulate_table_flag_the_edge() -> None:
    study = Scenario(speeds=(20.0,))
    res = evaluate(heavy_damper(), study)
    j = peaks_json(res.peaks)
    assert j["body_acc"]["lf_at_edge"] is True and j["body_acc"]["hf_at_edge"] is False
    assert all(isinstance(j[i]["lf_at_edge"], bool) for i in INDICES)
    ref = evaluate(preset("passive"), study)
    assert peaks_json(ref.peaks)["body_acc"]["lf_at_edge"] is False
    table = format_table(study, [res, ref])
    row = next(line for line in table.splitlines() if line.startswith("LF peak"))
    assert "no peak below 4 Hz (rising to the edge)" in row
    assert "@ 4.00 Hz" not in table
