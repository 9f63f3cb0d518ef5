"""``fosusp emulation check``: exit codes, report, JSON, plot and one-line refusals of bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from fosusp_bringup.cli import main
from fosusp_core.passivity import emulation_margin
from fosusp_core.quarter_car import fo_isd

ROOT = Path(__file__).resolve().parents[2]
PNG = b"\x89PNG\r\n\x1a\n"


def check(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    rc = main(["emulation", "check", *args])
    out, err = capsys.readouterr()
    return rc, out, err


def test_a_short_delay_is_safe(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = check(capsys, "--preset", "fo_isd", "--delay", "0.005")
    assert rc == 0, err
    assert "verdict: SAFE: loop delay 5.0 ms at 1000 Hz" in out
    assert "largest passive delay over 0.5-20 Hz  16.1 ms" in out
    assert err == ""


def test_the_loop_delay_is_said_in_samples_at_the_given_rate(capsys: pytest.CaptureFixture[str]) -> None:
    # 1 ms at 100 Hz is a tenth of a sample: the loop is checked one whole sample (10 ms) late.
    _, out, _ = check(capsys, "--preset", "fo_isd", "--rate", "100", "--delay", "0.001")
    (line,) = [ln for ln in out.splitlines() if ln.startswith("loop delay")]
    assert line.endswith(
        "1.0 ms beyond the hold (0.1 samples at 100 Hz; the closed loop is checked at 1 sample = 10.0 ms, rounded up)"
    )
    _, out, _ = check(capsys, "--preset", "fo_isd", "--delay", "0.005")
    assert "5.0 ms beyond the hold (5 samples at 1000 Hz)\n" in out


def test_a_current_loop_slower_than_the_band_is_safe_but_said_to_emulate_nothing(
    capsys: pytest.CaptureFixture[str],
) -> None:
    rc, out, err = check(capsys, "--preset", "fo_isd", "--delay", "0.001", "--drive-bandwidth", "0.01")
    assert rc == 0 and "verdict: SAFE" in out
    assert err.startswith(
        "fosusp emulation check: warning: the drive's 0.01 Hz current loop is slower than the checked"
    )
    assert "not whether it emulates" in err and len(err.strip().splitlines()) == 1
    rc, _, err = check(capsys, "--preset", "fo_isd", "--delay", "0.001", "--drive-bandwidth", "200")
    assert rc == 0 and err == ""


def test_the_lab_delay_is_refused_with_its_margins(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = check(capsys, "--preset", "fo_isd", "--delay", "0.150")
    assert rc == 3
    lines = out.splitlines()
    assert any(ln.startswith("strut") and "not passive from 1.91 Hz" in ln for ln in lines)
    assert any(ln.startswith("closed-loop pole radius") and "(unstable)" in ln for ln in lines)
    assert lines[-1].startswith("verdict: NOT SAFE: loop delay 150.0 ms")


def test_json_keys_carry_their_units_and_match_the_core(capsys: pytest.CaptureFixture[str]) -> None:
    path = ROOT / "config" / "suspensions" / "fo_isd.yaml"
    rc, out, _ = check(capsys, str(path), "--delay", "0.05", "--band", "1,15", "--json")
    assert rc == 3
    data = json.loads(out)
    ref = emulation_margin(fo_isd(), delay=0.05, band=(1.0, 15.0))
    assert data["source"] == str(path)
    assert data["delay_s"] == 0.05 and data["rate_hz"] == 1000.0 and data["band_hz"] == [1.0, 15.0]
    assert data["nonpassive_from_hz"] == pytest.approx(ref.nonpassive_from_hz)
    assert data["max_passive_delay_s"] == pytest.approx(ref.max_passive_delay)
    assert data["max_stable_delay_s"] == pytest.approx(ref.max_stable_delay)
    assert data["safe"] is False
    dimensionless = {"delay_samples", "pole_radius", "stable_delay_ratio"}
    for key, value in data.items():
        if isinstance(value, (int, float, list)) and not isinstance(value, bool) and key not in dimensionless:
            assert key.endswith(("_s", "_hz")), key


def test_the_plot_is_written_whole(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "margin.png"
    rc, _, err = check(
        capsys, "--preset", "integer_isd", "--delay", "0.05", "--drive-bandwidth", "200", "--plot", str(png)
    )
    assert rc == 3, err
    assert png.read_bytes()[:8] == PNG and png.stat().st_size > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["margin.png"]  # no temporary file left


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--preset", "fo_isd", "--delay", "-0.01"], "--delay = '-0.01'"),
        (["--preset", "fo_isd", "--delay", "nan"], "--delay = 'nan'"),
        (["--preset", "fo_isd"], "--delay SECONDS is required"),
        (["--preset", "fo_isd", "--delay", "0.01", "--band", "20,1"], "--band = '20,1'"),
        (["--preset", "fo_isd", "--delay", "0.01", "--band", "1,600"], "<= rate/2 = 500 Hz"),
        (["--preset", "fo_isd", "--delay", "0.01", "--band", "one"], "--band = 'one'"),
        (["--preset", "fo_isd", "--delay", "0.01", "--rate", "0"], "--rate = '0'"),
        (["--preset", "fo_isd", "--delay", "0.01", "--drive-bandwidth", "-5"], "--drive-bandwidth = '-5'"),
        (["--preset", "fo_isd", "--delay", "9"], "delay = 9.0 is not allowed: must be <= 2 s"),
        (["--preset", "nope", "--delay", "0.01"], "--preset = 'nope'"),
        (["--preset", "passive", "--delay", "0.01"], "suspension = 'passive'"),
        (["missing.yaml", "--delay", "0.01"], "missing.yaml: cannot read: no such file"),
        (["--delay", "0.01"], "give one suspension"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path, args: list[str], names: str
) -> None:
    png = tmp_path / "never.png"
    monkeypatch.chdir(tmp_path)
    rc, out, err = check(capsys, *args, "--plot", str(png))
    assert rc == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("fosusp emulation check: ") and names in err
    assert list(tmp_path.iterdir()) == []


def test_a_plot_into_a_missing_folder_is_refused_before_computing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    rc, _, err = check(capsys, "--preset", "fo_isd", "--delay", "0.01", "--plot", str(tmp_path / "no" / "m.png"))
    assert rc == 2 and err.count("\n") == 1 and "does not exist" in err


def test_help_explains_the_model_and_units(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["emulation", "check", "--help"])
    assert stop.value.code == 0
    text = capsys.readouterr().out
    for phrase in ("c + Re{Ze}", "--delay [s]", "zero-order hold", "0 safe, 3 not safe, 2 bad input", "[N s/m]"):
        assert phrase in text
