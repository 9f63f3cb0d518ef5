"""The bench's Fast DDS profile: its heartbeat is the contract's, it loads, and a lab's own is kept."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from bench_nodes.dds_profile import PROFILE_FILE, PROFILE_VARIABLES, heartbeat_period, use_bench_profile
from conftest import isolated_ros_env
from fosusp_core.contract import RECORDER_PARAMS, WRITER_HEARTBEAT_S

PROBE = (
    "import rclpy; rclpy.init(); from std_msgs.msg import UInt64; "
    "node = rclpy.create_node('profile_probe'); node.create_publisher(UInt64, '/probe', 10); print('made')"
)


def test_the_profiles_heartbeat_is_the_contracts_and_well_inside_the_recorders_drain() -> None:
    drain_quiet = next(p.default for p in RECORDER_PARAMS if p.name == "drain_quiet")
    assert heartbeat_period() == pytest.approx(WRITER_HEARTBEAT_S)
    assert isinstance(drain_quiet, float) and WRITER_HEARTBEAT_S <= drain_quiet / 4


def test_a_profile_without_a_default_writer_heartbeat_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "profiles.xml"
    bad.write_text('<dds xmlns="http://www.eprosima.com"><profiles><data_writer profile_name="w"/></profiles></dds>')
    with pytest.raises(ValueError, match="no default data_writer profile"):
        heartbeat_period(bad)


def test_the_bench_profile_is_set_unless_the_lab_brings_its_own() -> None:
    env: dict[str, str] = {}
    assert use_bench_profile(env) == PROFILE_FILE
    assert env == {PROFILE_VARIABLES[0]: str(PROFILE_FILE)}
    for name in PROFILE_VARIABLES:
        own = {name: "/lab/secure_profiles.xml"}
        assert use_bench_profile(own) == Path("/lab/secure_profiles.xml")
        assert own == {name: "/lab/secure_profiles.xml"}


def _load(profile: Path, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    env = isolated_ros_env(tmp_path) | {PROFILE_VARIABLES[0]: str(profile)}
    return subprocess.run(
        [sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=60, check=False
    )


def test_fast_dds_loads_the_bench_profile_without_an_error(tmp_path: Path) -> None:
    good = _load(PROFILE_FILE, tmp_path)
    assert good.returncode == 0 and "made" in good.stdout, good.stderr
    assert "XMLPARSER" not in good.stderr, good.stderr
    # The check can fail: a misspelt element is reported by Fast DDS on stderr.
    broken = tmp_path / "broken.xml"
    broken.write_text(PROFILE_FILE.read_text().replace("<nanosec>", "<nanosecs>").replace("</nanosec>", "</nanosecs>"))
    assert "XMLPARSER" in _load(broken, tmp_path).stderr
