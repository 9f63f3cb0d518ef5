"""The quarter car: parameters, presets, exact frequency responses and exact RMS."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fosusp_core.errors import ParameterError, UnknownKeyError
from fosusp_core.quarter_car import (
    INDICES,
    QuarterCar,
    fo_isd,
    frequency_response,
    from_dict,
    integer_isd,
    passive_reference,
    peak_gains,
    preset,
)
from fosusp_core.road import iso_level, road_psd
from fosusp_core.simulate import rms_exact
from scipy import integrate

ROOT = Path(__file__).resolve().parents[2]


def _solve_equations_of_motion(car: QuarterCar, f: np.ndarray) -> dict[str, np.ndarray]:
    """Independent of the closed form: solve equations (1) and (2) of docs/PHYSICS.md as a 2x2 system."""
    out: dict[str, list[complex]] = {k: [] for k in INDICES}
    for fi in f:
        s = 2j * np.pi * fi
        bs = car.strut_velocity_impedance()
        b = 0.0 if bs is None else complex(bs.freqresp([2 * np.pi * fi])[0])
        t = car.k + car.c * s + s * b
        m = np.array([[car.ms * s**2 + t, -t], [-t, car.mu * s**2 + t + car.kt]])
        zs, zu = np.linalg.solve(m, np.array([0.0, car.kt]))  # Zr = 1
        out["body_acc"].append(s**2 * zs)
        out["working_space"].append(zs - zu)
        out["tyre_load"].append(car.kt * (zu - 1.0))
    return {k: np.asarray(v) for k, v in out.items()}


@pytest.mark.parametrize("make", [passive_reference, fo_isd, integer_isd])
def test_frequency_response_solves_the_equations_of_motion(make: object) -> None:
    car = make()  # type: ignore[operator]
    f = np.logspace(-1, 2, 40)
    r = frequency_response(car, f)
    ref = _solve_equations_of_motion(car, f)
    for name in INDICES:
        np.testing.assert_allclose(r[name], ref[name], rtol=1e-9, err_msg=name)


def test_static_limits() -> None:
    r = frequency_response(fo_isd(), [1e-4, 1e4])
    # Quasi-static: the car follows the road (no acceleration, no deflection, no tyre load).
    assert abs(r.body_acc[0]) < 1e-4 and abs(r.working_space[0]) < 1e-6 and abs(r.tyre_load[0]) < 1e-2
    # Far above wheel hop the tyre deflects by the road itself: |tyre load| -> kt per metre.
    assert abs(r.tyre_load[1]) == pytest.approx(fo_isd().kt, rel=1e-2)


def test_exact_rms_equals_adaptive_quadrature() -> None:
    car, v = fo_isd(), 20.0
    got = rms_exact(car, "C", v)
    for name in INDICES:

        def integrand(f: float, name: str = name) -> float:
            return float(np.abs(frequency_response(car, [f])[name][0]) ** 2 * road_psd(f, "C", v))

        pieces = [(1e-4, 0.5), (0.5, 4.0), (4.0, 20.0), (20.0, 200.0), (200.0, 2e4)]
        var = sum(integrate.quad(integrand, a, b, limit=400, epsrel=1e-10)[0] for a, b in pieces)
        var += integrand(2e4) * 2e4  # f^-2 tail beyond 20 kHz
        assert got[name] == pytest.approx(np.sqrt(var), rel=1e-5), name


def test_exact_rms_scales_with_road_level_and_grows_with_speed() -> None:
    car = passive_reference()
    c, d = rms_exact(car, "C", 20.0), rms_exact(car, "D", 20.0)
    ratio = np.sqrt(iso_level("D") / iso_level("C"))
    for name in INDICES:
        assert d[name] == pytest.approx(ratio * c[name], rel=1e-12)
    speeds = [rms_exact(car, "C", v).body_acc for v in (10.0, 20.0, 30.0)]
    assert speeds[0] < speeds[1] < speeds[2]


def test_fo_isd_lowers_body_acceleration_and_working_space_against_passive() -> None:
    # The paper's qualitative result for the ISD strut; derived, not tuned.
    for v in (10.0, 20.0, 30.0):
        isd, ref = rms_exact(fo_isd(), "C", v), rms_exact(passive_reference(), "C", v)
        assert isd.body_acc < ref.body_acc
        assert isd.working_space < ref.working_space


def test_integer_isd_is_close_to_fo_isd() -> None:
    fo, io = rms_exact(fo_isd(), "C", 20.0), rms_exact(integer_isd(), "C", 20.0)
    for name in INDICES:
        assert abs(io[name] / fo[name] - 1) < 0.15, name
    assert integer_isd().is_fractional is False and fo_isd().is_fractional is True


def test_peak_gains_split_at_4_hz() -> None:
    peaks = peak_gains(passive_reference())
    for name in INDICES:
        p = peaks[name]
        assert 0.5 < p.lf_hz <= 4.0 < p.hf_hz <= 15.0
        assert p.lf_gain > 0 and p.hf_gain > 0
    # The body mode of the passive car sits near sqrt(k kt / (k + kt) / ms) / 2 pi.
    car = passive_reference()
    f_body = np.sqrt(car.k * car.kt / (car.k + car.kt) / car.ms) / (2 * np.pi)
    assert peaks["working_space"].lf_hz == pytest.approx(f_body, rel=0.15)
    with pytest.raises(ParameterError, match="peak bands"):
        peak_gains(car, split_hz=20.0)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"ms": -675.0}, r"ms \(sprung mass\) = -675.0 is not allowed: must be a finite number > 0 kg"),
        ({"mu": 0.0}, r"mu \(unsprung mass\) = 0.0"),
        ({"kt": float("inf")}, r"kt \(tyre stiffness\) = inf"),
        ({"k": -1.0}, r"k \(spring stiffness\)"),
        ({"c": -5.0}, r"c \(damping\) = -5.0 .* >= 0 N s/m"),
    ],
)
def test_parameters_are_validated_with_name_value_and_range(changes: dict[str, float], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        passive_reference().with_(**changes)


def test_presets_match_table_1_and_the_passive_reference() -> None:
    car = preset("fo_isd")
    assert (car.ms, car.mu, car.kt, car.k, car.c) == (675.0, 62.5, 290_000.0, 53_100.0, 1000.0)
    assert car.inerter is not None and car.inerter.b == 10.0
    p = preset("passive")
    assert (p.k, p.c, p.inerter) == (49_000.0, 2_900.0, None)
    with pytest.raises(ParameterError, match="preset = 'nope'"):
        preset("nope")


def test_from_dict_builds_every_form() -> None:
    fo = from_dict({"preset": "fo_isd"})
    np.testing.assert_allclose(
        frequency_response(fo, [1.0, 10.0]).body_acc, frequency_response(fo_isd(), [1.0, 10.0]).body_acc
    )
    coeff = from_dict(
        {
            "ms": 675,
            "mu": 62.5,
            "kt": 290000,
            "k": 53100,
            "c": 1000,
            "inerter": {
                "b": 10,
                "lead": 0.01,
                "kt_motor": 0.133041347,
                "ke_motor": 0.133041347,
                "network": {
                    "coefficients": {
                        "A": 0.21,
                        "B": 3.7,
                        "C": 0.01,
                        "D": 0.2,
                        "F": 0.52,
                        "G": 2.88,
                        "H": 49.13,
                        "a": 0.82,
                        "b": 0.88,
                    }
                },
            },
        }
    )
    assert coeff.is_fractional
    io = from_dict(
        {
            "preset": "fo_isd",
            "inerter": {"network": {"elements": {"R1": 4.69}, "approximation": {"wb": 1e-3, "wh": 1e3, "cells": 2}}},
        }
    )
    np.testing.assert_allclose(
        frequency_response(io, [2.0]).tyre_load, frequency_response(integer_isd(), [2.0]).tyre_load
    )
    passive = from_dict({"preset": "fo_isd", "inerter": None})
    assert passive.inerter is None


def test_a_network_over_a_preset_keeps_what_it_leaves_out() -> None:
    """An approximation alone approximates the preset's network; elements alone keep the preset's
    approximation; ``approximation: null`` removes it."""
    approx_only = from_dict({"preset": "fo_isd", "inerter": {"network": {"approximation": {"cells": 2}}}})
    assert approx_only.approximation == {"wb": 1e-3, "wh": 1e3, "cells": 2} and not approx_only.is_fractional
    f = [0.5, 2.0, 8.0]
    io = frequency_response(integer_isd(), f).body_acc
    np.testing.assert_allclose(frequency_response(approx_only, f).body_acc, io, rtol=1e-12)
    r1 = from_dict({"preset": "integer_isd", "inerter": {"network": {"elements": {"R1": 10.0}}}})
    assert r1.approximation == integer_isd().approximation and not r1.is_fractional
    assert not np.allclose(frequency_response(r1, f).body_acc, io)
    exact = from_dict({"preset": "integer_isd", "inerter": {"network": {"approximation": None}}})
    assert exact.approximation is None and exact.is_fractional
    with pytest.raises(ParameterError, match="no network to approximate"):
        from_dict({"preset": "passive", "inerter": {"network": {"approximation": {"cells": 2}}}})


def test_an_approximation_is_kept_with_every_key_and_a_whole_cell_count() -> None:
    car = fo_isd().with_(approximation={"wb": 1e-2, "cells": 3.0})
    assert car.approximation == {"wb": 1e-2, "wh": 1e3, "cells": 3} and isinstance(car.approximation["cells"], int)
    for cells in (2.5, 0, 21, float("nan"), float("inf")):
        with pytest.raises(ParameterError, match=r"approximation.cells = .* must be an integer in 1 .. 20"):
            fo_isd().with_(approximation={"cells": cells})
    with pytest.raises(ParameterError, match=r"approximation.cells = true is not allowed: must be a number"):
        fo_isd().with_(approximation={"cells": True})
    with pytest.raises(ParameterError, match=r"inerter.network.approximation.wh = 0.001 .* must be > wb = 1000"):
        from_dict({"preset": "fo_isd", "inerter": {"network": {"approximation": {"wb": 1e3, "wh": 1e-3}}}})


@pytest.mark.parametrize(
    ("d", "exc", "match"),
    [
        ({"preset": "passive", "mass": 3}, UnknownKeyError, "unknown key 'mass' in suspension"),
        (
            {"preset": "fo_isd", "inerter": {"network": {"elements": {"Ca": 0.08, "a": 2.5}}}},
            ParameterError,
            r"inerter.network.elements.a \(Ca order\) = 2.5",
        ),
        (
            {"preset": "fo_isd", "inerter": {"network": {"elements": {"R2": 0.0}}}},
            ParameterError,
            r"inerter.network.elements.R2 \(resistance\) = 0.0 is not allowed",
        ),
        (
            {"preset": "fo_isd", "inerter": {"network": {"elements": {"R4": 1}}}},
            UnknownKeyError,
            "unknown key 'R4' in inerter.network.elements",
        ),
        ({"ms": 1, "mu": 1, "kt": 1, "k": 1}, ParameterError, "c = null"),
        ({"preset": "passive", "ms": "heavy"}, ParameterError, "ms = 'heavy' .* a number"),
        (
            {"preset": "fo_isd", "inerter": {"lead": 0.01}},
            ParameterError,
            r"inerter.kt_motor = null .* given with lead, ke_motor: the three make Ke .* or give Ke alone; "
            r"the preset keeps only its Ke = 6987.68",
        ),
        # The old files' split of the product 0.0177: not one PM motor (kt = ke in SI units).
        (
            {"preset": "fo_isd", "inerter": {"lead": 0.01, "kt_motor": 0.0177, "ke_motor": 1.0}},
            ParameterError,
            r"inerter.ke_motor = 1.0 is not allowed: must be equal to kt_motor = 0.0177 within 5 %",
        ),
        (
            {"preset": "fo_isd", "inerter": {"Ke": 7000.0, "lead": 0.01, "kt_motor": 0.13, "ke_motor": 0.13}},
            ParameterError,
            "inerter.lead = 0.01 is not allowed: must be absent when Ke is given",
        ),
    ],
)
def test_from_dict_refuses_bad_input(d: dict[str, object], exc: type[Exception], match: str) -> None:
    with pytest.raises(exc, match=match):
        from_dict(d)


def test_motor_constants_of_one_pm_motor_and_the_graph_split_agree(tmp_path: Path) -> None:
    from fosusp_bringup.fileio import ConfigError, load_suspension
    from fosusp_core.hil import motor_constants
    from fosusp_core.inerter import DEFAULT_KE, DEFAULT_KT_MOTOR, KT_KE_TOLERANCE, ke_from_motor

    # The shipped file's constants are the preset's Ke exactly, and the graph's sqrt(Ke) split
    # gives back the file's (2 pi / lead) kt_motor: one motor throughout.
    car = load_suspension(ROOT / "config" / "suspensions" / "fo_isd.yaml")
    preset_ke = fo_isd().inerter.Ke  # type: ignore[union-attr]
    assert car.inerter is not None and car.inerter.Ke == DEFAULT_KE == preset_ke
    kv, kf = motor_constants(car.inerter)
    assert kv == kf == pytest.approx(2 * np.pi / 0.010 * DEFAULT_KT_MOTOR, rel=1e-12)
    assert DEFAULT_KT_MOTOR**2 == pytest.approx(0.0177, rel=1e-8)
    # A datasheet pair a few percent apart is one motor; beyond the tolerance it is refused.
    assert ke_from_motor(0.01, 0.1, 0.1 * (1 + 0.99 * KT_KE_TOLERANCE)) > 0
    with pytest.raises(ParameterError, match="ke_motor"):
        ke_from_motor(0.01, 0.1, 0.1 * (1 + 1.01 * KT_KE_TOLERANCE))
    bad = tmp_path / "old.yaml"
    bad.write_text("preset: fo_isd\ninerter:\n  lead: 0.010\n  kt_motor: 0.0177\n  ke_motor: 1.0\n")
    with pytest.raises(ConfigError) as info:
        load_suspension(bad)
    msg = str(info.value)
    assert msg.startswith(f"{bad}:5: inerter.ke_motor = 1.0 is not allowed") and "give Ke instead" in msg, msg


def test_a_recording_kept_with_the_old_motor_constants_still_reads() -> None:
    from fosusp_bringup.bag_suspension import car_from_manifest
    from fosusp_core.inerter import DEFAULT_KE

    # What the bags recorded before the kt = ke check keep: the same product, another split.
    old = (ROOT / "config" / "suspensions" / "integer_isd.yaml").read_text(encoding="utf-8")
    old = old.replace("kt_motor: 0.133041347", "kt_motor: 0.0177").replace("ke_motor: 0.133041347", "ke_motor: 1.0")
    assert "ke_motor: 1.0" in old
    car = car_from_manifest({"spec": "config/suspensions/integer_isd.yaml", "yaml": old}, where="bag")
    assert car.inerter is not None and car.inerter.Ke == pytest.approx(DEFAULT_KE, rel=1e-9)
    with pytest.raises(ParameterError, match="ke_motor"):
        from_dict({"preset": "fo_isd", "inerter": {"lead": 0.01, "kt_motor": 0.0177, "ke_motor": 1.0}})


@pytest.mark.parametrize("name", ["fo_isd", "integer_isd", "passive"])
def test_a_preset_and_the_shipped_file_of_its_values_are_one_design(name: str) -> None:
    """What ``identify`` counts as one strut: the values, not how they were named or written."""
    from fosusp_bringup.fileio import load_suspension
    from fosusp_core.quarter_car import same_design

    shipped = load_suspension(ROOT / "config" / "suspensions" / f"{name}.yaml")
    assert same_design(preset(name), shipped)
    assert not same_design(preset(name), shipped.with_(c=shipped.c * (1 + 1e-6)))
    assert not same_design(preset(name), shipped.with_(ms=shipped.ms + 1.0))
    if shipped.inerter is not None:
        from dataclasses import replace

        other = replace(shipped.inerter, b=shipped.inerter.b * 1.01)
        assert not same_design(preset(name), shipped.with_(inerter=other))
        assert not same_design(preset(name), shipped.with_(inerter=None))
