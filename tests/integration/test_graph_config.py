"""The launcher's bench configuration: parsing, checks, and the parameters each node is given."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from fosusp_bringup.fileio import ConfigError
from fosusp_bringup.graph_config import NODES, load_config

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_configuration_gives_every_node_its_parameters(tmp_path: Path) -> None:
    config = load_config(ROOT / "config" / "bench_sim.yaml")
    assert config.mode == "lockstep" and config.rate_hz == 1000.0
    names = [n for n, _ in NODES]
    assert names == ["sim_rig", "daq", "circuit_model", "actuator"]
    rig = config.node_parameters("sim_rig", tmp_path)
    # Shared settings reach the nodes that need them; a relative suspension path is made absolute.
    assert rig["mode"] == "lockstep" and rig["run_dir"] == str(tmp_path)
    assert Path(rig["suspension"]).is_absolute() and Path(rig["suspension"]).is_file()
    assert rig["actuator"]["natural_frequency"] == 80.0 and rig["oustaloup"]["cells"] == 10
    circuit = config.node_parameters("circuit_model", tmp_path)
    assert circuit["suspension"] == rig["suspension"] and circuit["liveliness_lease"] == rig["liveliness_lease"]
    assert circuit["force_per_current"] == rig["force_per_current"]
    assert "mode" not in config.node_parameters("daq", tmp_path)  # the rig's pacing is the rig's
    actuator = config.node_parameters("actuator", tmp_path)
    assert actuator["limits"]["stroke"] == 0.1 and "suspension" not in actuator
    assert config.nice("daq") == 5 and config.nice("sim_rig") == 0


def test_changes_merge_into_the_sections() -> None:
    config = load_config(ROOT / "config" / "bench_sim.yaml")
    changed = config.with_(mode="realtime", nodes={"sim_rig": {"actuator": {"delay": 0.002}}})
    assert changed.mode == "realtime"
    assert changed.node("sim_rig")["actuator"] == {"natural_frequency": 80.0, "damping": 0.7, "delay": 0.002}
    assert config.node("sim_rig")["actuator"]["delay"] == 0.001  # the original is untouched
    with pytest.raises(ConfigError, match="unknown key 'speed'"):
        config.with_(speed=3)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("mode: fast\n", "mode = 'fast' is not allowed: must be one of lockstep, realtime"),
        ("executor: threads\n", "executor = 'threads' is not allowed: must be one of events, single_threaded"),
        ("rate: 1000.0\n", "unknown key 'rate'"),
        ("nodes: {rig: {}}\n", "unknown node 'rig'"),
        ("nodes: {sim_rig: 3}\n", "nodes.sim_rig must be a mapping"),
        ("nice: {daq: 30}\n", "nice.daq = 30"),
        ("startup_timeout: 0.1\n", "startup_timeout = 0.1"),
        ("mode: [\n", "invalid YAML"),
        ("", "empty file"),
    ],
)
def test_a_bad_configuration_is_one_line_naming_the_file(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=match) as err:
        load_config(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_the_shipped_configuration_documents_its_units() -> None:
    # Every numeric leaf of config/bench_sim.yaml carries a comment (units, or what it counts).
    text = (ROOT / "config" / "bench_sim.yaml").read_text(encoding="utf-8")
    data = yaml.safe_load(text)
    numeric_lines = [ln for ln in text.splitlines() if ":" in ln and not ln.lstrip().startswith("#") and _is_number(ln)]
    assert numeric_lines and all("#" in ln for ln in numeric_lines), [ln for ln in numeric_lines if "#" not in ln]
    assert data["nodes"]["actuator"]["limits"]["velocity"] == 1.2


def _is_number(line: str) -> bool:
    value = line.split(":", 1)[1].split("#", 1)[0].strip()
    try:
        float(value)
    except ValueError:
        return False
    return True
