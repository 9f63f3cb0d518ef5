"""A drive in memory becomes a run spec: BenchSession.drive_spec writes it once and names it by its SHA-256.

A drive iteration's loop: correct the drive, check it with ``plan``, play it with ``run``. The
session needs no graph for the first two; the plan comes from the file the spec names.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.session import BenchSession
from fosusp_core.actuation import UnsafeProfileError
from fosusp_core.errors import ParameterError
from fosusp_core.run_spec import pin_drive

FS = 1000.0


def _drive(seconds: float = 4.0, amplitude: float = 0.005) -> np.ndarray:
    t = np.arange(round(seconds * FS)) / FS
    return amplitude * np.sin(2 * np.pi * 1.5 * t) * np.sin(np.pi * t / seconds) ** 2


def test_a_drive_in_memory_is_written_once_and_plans_as_its_samples(tmp_path: Path) -> None:
    bench = BenchSession(load_config(), out=tmp_path / "s")
    z = _drive()
    spec = bench.drive_spec(z, speed=10.0)
    road = spec["road"]
    path = Path(road["path"])
    assert path.parent == (tmp_path / "s" / "drives").resolve() and path.name == f"{road['sha256'][:16]}.csv"
    assert hashlib.sha256(path.read_bytes()).hexdigest() == road["sha256"] and road["speed"] == 10.0
    assert pin_drive(spec) == spec  # already pinned: the session plays it as given
    profile, plan = bench.plan(spec)
    assert profile.fs == FS and np.array_equal(profile.z, z)  # every sample read back as written, at the bench's rate
    assert plan.duration >= len(z) / FS
    # The same samples: the same file, not written again (a write renames a new file in); other
    # samples: another file.
    before = path.stat().st_ino
    assert bench.drive_spec(z) == {"road": {k: v for k, v in road.items() if k != "speed"}}
    assert path.stat().st_ino == before
    other = bench.drive_spec(1.01 * z)["road"]["path"]
    assert other != road["path"] and sorted(p.name for p in path.parent.iterdir()) == sorted(
        [path.name, Path(other).name]
    )


def test_a_bad_drive_is_refused_naming_the_sample_and_nothing_is_written(tmp_path: Path) -> None:
    bench = BenchSession(load_config(), out=tmp_path / "s")
    z = _drive()
    z[3] = np.nan
    with pytest.raises(ParameterError) as err:
        bench.drive_spec(z)
    assert "drive[3]" in str(err.value) and "finite" in str(err.value)
    with pytest.raises(ParameterError, match="1-D series"):
        bench.drive_spec(np.zeros((2, 5)))
    assert not (tmp_path / "s" / "drives").exists()


def test_an_unsafe_drive_is_refused_by_plan_with_its_numbers(tmp_path: Path) -> None:
    bench = BenchSession(load_config(), out=tmp_path / "s")
    spec = bench.drive_spec(_drive(amplitude=0.3))  # 0.3 m against the 0.1 m stroke
    with pytest.raises(UnsafeProfileError) as err:
        bench.plan(spec)
    assert err.value.quantity in {"stroke", "velocity", "acceleration"} and err.value.value > err.value.limit


def test_the_ramps_given_are_the_plans_and_none_given_are_the_actuators(tmp_path: Path) -> None:
    bench = BenchSession(load_config(), out=tmp_path / "s")
    z = _drive(seconds=4.321)  # 4321 samples: its time column alone gives 999.9999999999999 Hz
    _, windowed = bench.plan(bench.drive_spec(z))  # the actuator's 1 s ramps
    spec = bench.drive_spec(z, ramp_in=0.0, ramp_out=0.0)
    assert spec["ramp_in"] == spec["ramp_out"] == 0.0
    profile, plain = bench.plan(spec)
    assert profile.fs == FS and np.allclose(plain.z[: len(z)], z, atol=1e-12)  # played as it is
    assert not np.allclose(windowed.z[: len(z)], z, atol=1e-6)  # faded in and out over the ramps
    numpy_given = bench.drive_spec(z, ramp_in=np.float64(0.25), ramp_out=np.float64(0.5))
    assert type(numpy_given["ramp_in"]) is float and numpy_given["ramp_out"] == 0.5  # plain floats: the spec is YAML
    with pytest.raises(ParameterError, match="ramp_in"):
        bench.drive_spec(z, ramp_in=-1.0)
    with pytest.raises(ParameterError, match=r"road\.speed"):
        bench.drive_spec(z, speed=-3.0)


def test_drive_csv_writes_numbers_whatever_kind_of_float_the_rate_is() -> None:
    from fosusp_core.run_spec import drive_csv, drive_samples

    raw = drive_csv(np.array([0.0, 0.001, 0.002], dtype=np.float32), np.float64(1000.0))
    assert raw.decode().splitlines()[1:] == ["0.0,0.0", "0.001,0.0010000000474974513", "0.002,0.0020000000949949026"]
    assert drive_samples(raw, path="d.csv")[2, 0] == 0.002
