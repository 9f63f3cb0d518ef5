"""The network port measured on the real multi-process graph: the built network on the simulated motor.

The simulated rig with ``electrical: built`` publishes the motor's terminal voltage and current
(``/rig/daq/port``) as the bench's port channels would; the circuit model in monitor mode
predicts the current live, and the run's bag gives the built network's admittance.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.session import BenchSession
from fosusp_core.records import read_run

from tests.conftest import isolated_ros_env

_LIMIT_S = 300  # a 40-60 s lockstep run with its recorder, on a loaded machine
ROOT = Path(__file__).resolve().parents[2]
SPEC = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 40.0, "seed": 4}, "band_limit": 25.0}


def test_the_built_network_is_predicted_live_and_identified_from_the_bag(tmp_path: Path) -> None:
    config = load_config(ROOT / "config" / "bench_sim.yaml").with_(
        nodes={"sim_rig": {"electrical": "built", "circuit_timeout": 2.0}, "circuit_model": {"mode": "monitor"}}
    )
    env = isolated_ros_env(tmp_path)
    with BenchSession(config, out=tmp_path / "session", env=env) as bench:
        manifest = {"speed": 20.0, "road_seed": 4, "suspension": {"spec": "preset:fo_isd", "name": "FO-ISD"}}
        record = bench.run(SPEC, run_id="built", manifest=manifest, timeout=240.0)
    result, bag = record.result, record.bag
    assert result.outcome == "finished", result.reason
    # Live: the circuit model's window of the last second, predicted against measured current.
    live = result.summaries["circuit_model"]["port_current_error_pct_rms"]
    assert live is not None and 0.0 < live < 1.0, live
    run = read_run(bag)
    port = run.topics["/rig/daq/port"]
    # Every sample, from the first: the recorder matches a topic made in built mode before it
    # starts (it once found it by its discovery timer, after the run began, and lost samples 0..22).
    assert port.seq.gaps == 0 and port.seq.missing == 0
    assert port.count == 40_000 and int(port["seq"][0]) == 0
    # From the record, as a lab engineer asks for it.
    r = subprocess.run(
        [sys.executable, "-m", "fosusp_bringup", "validate", str(bag), "--json"],
        env=env,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    print(
        f"\nlive {live:.3f} %; record {out['port_current_error_pct_rms']:.3f} % RMS, admittance over "
        f"{out['port_admittance_bins_compared']} bins: {out['port_admittance_gain_error_max_db']:.3f} dB, "
        f"{out['port_admittance_phase_error_max_deg']:.3f} deg"
    )
    assert out["port_samples"] == port.count
    assert out["port_current_error_pct_rms"] < 1.0
    assert out["port_admittance_bins_compared"] > 400
    assert out["port_admittance_gain_error_max_db"] < 0.5
    assert out["port_admittance_phase_error_max_deg"] < 3.0
    # The measured current is the network's, not the prediction copied: they differ by the hold.
    state = run.topics["/rig/circuit/state"]
    assert np.abs(state["current"] - port["current"]).max() > 0.0
