"""The demo's bump fits the actuator's default limits, as played; the paper's bump as it is does not.

No graph: the demo's run spec goes through the same plan the actuator node makes (limits and
ramps of ``config/bench_sim.yaml``), which refuses a profile beyond a limit before sending it.
"""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_bringup.demo_bench import BENCH_BAND_LIMIT_HZ, BUMP_BAND_LIMIT_HZ, bump_spec
from fosusp_bringup.demo_cmd import DEMO_STUDY
from fosusp_bringup.graph_config import load_config
from fosusp_core.actuation import ActuatorLimits, UnsafeProfileError, finite_differences, plan_run
from fosusp_core.run_spec import run_spec_from_dict


def _defaults() -> tuple[ActuatorLimits, float, float, float]:
    config = load_config()
    node = config.node("actuator")
    lim = node["limits"]
    limits = ActuatorLimits(
        stroke=lim["stroke"], velocity=lim["velocity"], acceleration=lim["acceleration"], stop_time=lim["stop_time"]
    )
    return limits, config.rate_hz, float(node["ramp_in"]), float(node["ramp_out"])


def test_the_demo_bump_is_played_within_the_default_limits() -> None:
    limits, fs, ramp_in, ramp_out = _defaults()
    spec = bump_spec(DEMO_STUDY)
    assert spec["road"] == {"type": "bump", "height": 0.05, "length": 0.3, "speed": 10.0}  # the paper's bump
    z = run_spec_from_dict(spec).profile(fs).z
    plan = plan_run(z, fs, limits, ramp_in=ramp_in, ramp_out=ramp_out)
    v, a = finite_differences(plan.z, fs)
    assert 0.5 * limits.velocity < np.max(np.abs(v)) < limits.velocity  # 0.88 of 1.2 m/s: played, not trivial
    assert np.max(np.abs(a)) < limits.acceleration
    # The price, said in the report: low-passed at 15 Hz the 30 ms bump keeps half its height.
    assert np.ptp(plan.z) == pytest.approx(0.0246, rel=0.01)


@pytest.mark.parametrize("band", [None, BENCH_BAND_LIMIT_HZ])
def test_the_bump_unfiltered_or_at_the_roads_band_limit_is_refused(band: float | None) -> None:
    limits, fs, ramp_in, ramp_out = _defaults()
    spec = bump_spec(DEMO_STUDY, BUMP_BAND_LIMIT_HZ)
    if band is None:
        del spec["band_limit"]
    else:
        spec["band_limit"] = band
    z = run_spec_from_dict(spec).profile(fs).z
    with pytest.raises(UnsafeProfileError) as info:
        plan_run(z, fs, limits, ramp_in=ramp_in, ramp_out=ramp_out)
    assert info.value.quantity in ("velocity", "acceleration")
