"""The simulated drive's current limit on the graph: the lab's 10 A clamps the paper's bump, counted.

The integer-order ISD on the paper's bump (0.05 m x 0.3 m at 10 m/s, low-passed at 15 Hz) asks
the emulated drive for up to about 24 A (Kf = sqrt(Ke) = 83.6 N/A; clamped, the strut is not the
designed one and asks for more, about 29 A). With ``drive.current_limit``
at the lab drive's 10 A the rig clamps those commands and counts them: the run is not faulted
(the lab's drive clamps as its last line of defence, too), the sim_rig summary in the bag carries
the count, which is what the rig's own functions stepped offline on the recorded commands give,
and ``fosusp validate`` warns of it naming the count and the limit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import isolated_ros_env
from fosusp_bringup.cli import main
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.session import BenchSession
from fosusp_core.contract import COMMAND_TOPIC, DRIVE_LIMIT_KEY
from fosusp_core.quarter_car import integer_isd
from fosusp_core.records import clamp_note

from fosusp_core import hil

ROOT = Path(__file__).resolve().parents[2]
BUMP = {
    "road": {"type": "bump", "height": 0.05, "length": 0.3, "speed": 10.0, "lead_in": 2.0, "duration": 5.0},
    "band_limit": 15.0,
}
LIMIT_A = 10.0


def _offline_currents(commands: np.ndarray, fs: float, actuator: hil.ActuatorDynamics) -> np.ndarray:
    """The currents the circuit model asks for, the rig stepped as sim_rig steps it with the limit."""
    car = integer_isd()
    rig = hil.rig_model(car, fs, actuator=actuator, current_limit=LIMIT_A)
    circ = hil.circuit_model(car, fs)
    state, xn = hil.rig_start(rig, float(commands[0])), hil.circuit_start(circ)
    asked = []
    for z in commands:
        y, state = hil.rig_output(rig, state, float(z))
        out, xn = hil.circuit_step(circ, xn, float(y[3]))
        state = hil.rig_advance(rig, state, out.current)
        asked.append(out.current)
    return np.abs(asked)


def test_the_labs_current_limit_clamps_the_bump_counts_it_and_validate_warns(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = load_config(ROOT / "config" / "bench_sim.yaml").with_(
        suspension="preset:integer_isd", liveliness_lease=0.5, nodes={"sim_rig": {"drive": {"current_limit": LIMIT_A}}}
    )
    with BenchSession(config, out=tmp_path / "session", env=isolated_ros_env(tmp_path)) as bench:
        record = bench.run(BUMP, run_id="clamped-bump")
    assert record.outcome == "finished", (record.outcome, record.reason)  # clamped, not faulted
    limit = record.summaries["sim_rig"][DRIVE_LIMIT_KEY]
    commands = np.asarray(record.data.topics[COMMAND_TOPIC]["displacement"])[:-1]  # the last one is DONE's
    act = config.node("sim_rig")["actuator"]
    servo = hil.ActuatorDynamics(natural_frequency=act["natural_frequency"], damping=act["damping"], delay=act["delay"])
    asked = _offline_currents(commands, config.rate_hz, servo)
    surely, maybe = int(np.sum(asked > LIMIT_A * (1 + 1e-9))), int(np.sum(asked > LIMIT_A * (1 - 1e-9)))
    assert limit["limit_A"] == LIMIT_A and surely <= limit["clamps"] <= maybe and limit["clamps"] > 20
    assert limit["peak_A"] == pytest.approx(asked.max(), rel=1e-6) and limit["peak_A"] > 15.0
    assert f"on {limit['clamps']} of {limit['samples']} samples (sim_rig; limit ±10 A" in clamp_note(record.data)

    assert main(["validate", str(record.bag)]) in (0, 1)  # the model may disagree: the strut was not the design
    err = capsys.readouterr().err
    assert f"warning: {record.bag}: the drive current was clamped at its limit on {limit['clamps']} of" in err
    print(
        f"\n{limit['clamps']} of {limit['samples']} samples clamped at {LIMIT_A:g} A, largest {limit['peak_A']:.2f} A"
    )
