"""``fosusp validate BAG [--suspension SPEC] [--discard S[,E]] [--plot PNG] [--json]``: model vs bench.

Reads a recorded run (offline, no ROS runtime), drives the bench's discrete loop offline
(:func:`fosusp_core.offline_loop.sampled_loop`: rig plant + circuit model, ideal actuator and sensors)
with the recorded actuator displacement [m], and compares the predicted with the measured:

- RMS of body acceleration [m/s^2], working space [m] and tyre load [N] over the evaluated
  window (ramps left out: by default those the run was played with, its run spec's, else the
  actuator's as the bag records them, else 1 s: :func:`fosusp_bringup.campaign_model.record_ramps`),
  with the relative error [%];
- the H1 transmissibility from actuator displacement to body acceleration
  (:func:`fosusp_core.metrics.transmissibility_h1`) of both, compared where the measured
  coherence is >= 0.9 (``--coherence``) between 0.5 and 30 Hz: the median and largest gain error [dB].
  The Welch segment is chosen from the run's length (:func:`spectral_segment`): the longest that
  still averages 6 half-overlapping segments, for the finest resolution a steady estimate
  allows. A window that cannot give 20 bins in the band that way is too short for a spectral
  comparison, and the output says so in one line (``spectral_note``); so it does when fewer
  than 20 bins reach the coherence (the excitation allows no more: the band limit, the noise);
- with the network built on the motor and its port measured (``/rig/daq/port``): the circuit
  model's predicted current against the measured one [% RMS], and the built network's
  admittance (voltage to current, :func:`fosusp_core.port.port_admittance`) against the design
  between 0.5 and 20 Hz where the coherence is >= 0.9: the largest gain [dB] and phase [deg] error;
- ``--plot DIR``: into the folder DIR, ``psd.png`` with the PSD overlay
  (:func:`fosusp_core.metrics.welch_psd`) of the three indices and ``h1.png`` with both
  transmissibilities and the coherence.

The suspension is the run manifest's unless ``--suspension`` names another: the suspension
YAML kept in the bag when the run started (so the bag needs no file that may have moved), or
its ``preset:NAME``. A ``--suspension`` of another design than the recorded one: after a warning.
A suspension whose network is not passive is compared all the same, after a
warning line on stderr (:mod:`fosusp_bringup.network_check`). A run whose drive current was
clamped at the drive's limit (its run summaries count the clamps,
:func:`fosusp_core.records.clamp_note`) is compared too, after a warning line on stderr naming
the count and the limit: over those samples the emulated strut was not the designed one, and
the model does not hold there (``current_clamps`` in the JSON). A record with samples missing
(sequence gaps, e.g. a bag recovered from a damaged chunk) or repeated (its sequence goes back)
is refused (:mod:`fosusp_bringup.record_holes`): the loop driven across a hole would be wrong.

The verdict (:func:`verdict`): the bench and the model disagree when an index's RMS is more than
:data:`RMS_LIMIT_PCT` off, or the median H1 gain error over the coherent band more than
:data:`GAIN_LIMIT_DB` (``disagreements`` in the JSON, a warning line saying what to suspect).
Exit codes: 0 the model agrees with the bench, 1 validation failed (they disagree), 2 bad input
(one line on stderr).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from fosusp_core.contract import CIRCUIT_STATE_TOPIC, PORT_TOPIC
from fosusp_core.quarter_car import UNIT_SUFFIX

from fosusp_bringup.fileio import OutputError, check_creatable

__all__ = [
    "register",
    "run",
    "validate",
    "verdict",
    "spectral_segment",
    "MIN_BINS",
    "MIN_SEGMENTS",
    "RMS_LIMIT_PCT",
    "GAIN_LIMIT_DB",
]

COHERENCE_MIN = 0.9
CIRCUIT_TOPIC = CIRCUIT_STATE_TOPIC
BAND_HZ = (0.5, 30.0)
MIN_BINS = 20
"""Frequency bins with coherence >= ``--coherence`` in :data:`BAND_HZ` a spectral comparison wants."""
MIN_SEGMENTS = 6
"""Welch segments (50 % overlap) an H1 estimate averages at least: with one, coherence is 1 everywhere."""
MAX_SEGMENT_S = 32.0
RMS_LIMIT_PCT = 5.0
"""Largest |RMS error| [%] of an index a model that agrees with the bench shows (the simulated bench: < 0.1 %)."""
GAIN_LIMIT_DB = 1.0
"""Largest median H1 gain error [dB] over the coherent band a model that agrees with the bench shows."""
SUSPECTS = (
    "suspect that the suspension in the bag is not the strut on the rig (--suspension), the masses "
    "(ms, mu, kt), or a sensor's scale"
)
"""Longest Welch segment [s] (0.03 Hz resolution; longer runs average more segments instead)."""


def _discard(text: str) -> tuple[float, float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds (or START,END)") from err
    if len(values) not in (1, 2) or any(not (math.isfinite(v) and v >= 0) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: one or two finite numbers >= 0 s")
    return values[0], values[-1]


_DESCRIPTION = """\
Read a recorded run (offline, no ROS runtime) and drive the bench's sampled loop (rig plant and
circuit model, ideal actuator and sensors) with the recorded actuator displacement [m]; then
compare the predicted with the measured:

- RMS of body acceleration [m/s^2], working space [m] and tyre load [N] over the evaluated
  window (the ramps the run was played with left out, or --discard), with the relative error [%];
- the H1 transmissibility from actuator displacement to body acceleration, where the measured
  coherence is >= --coherence between 0.5 and 30 Hz: the median and largest gain error [dB]
  (a window too short for 20 bins says so in one line);
- with the motor's port measured (/rig/daq/port): the predicted current against the measured
  one [% RMS], and the built network's admittance against the design over 0.5..20 Hz [dB, deg].

The suspension is the run manifest's (the YAML kept in the bag) unless --suspension names
another. A network that is not passive is compared after a warning line on stderr, and so is a
run whose drive current was clamped at the drive's limit (the count and the limit). A record
with samples missing (sequence gaps) or repeated (its sequence goes back) is refused: the loop
driven across a hole would be wrong.
The verdict: the bench and the model disagree when an index's RMS is more than 5 % off, or the
median H1 gain error over the coherent band more than 1 dB: a warning line says which and what
to suspect (the JSON's "disagreements"), and the exit code is 1.
Exit codes: 0 the model agrees with the bench, 1 validation failed (they disagree), 2 bad input
(one line on stderr).
"""

PLOT_FILES = ("psd.png", "h1.png")
"""What ``--plot DIR`` writes into DIR."""


def register(sub: Any) -> None:
    p = sub.add_parser(
        "validate",
        help="compare a recorded run with the offline model driven by its actuator displacement",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("bag", type=Path, metavar="BAG", help="bag folder of a recorded run")
    p.add_argument("--suspension", metavar="SPEC", help="preset:NAME or a suspension YAML (default: the manifest's)")
    p.add_argument(
        "--discard",
        type=_discard,
        metavar="S[,E]",
        help="ramps left out [s] (default: the run's own, its spec's, else the actuator's as the bag records them, "
        "else 1 s)",
    )
    p.add_argument(
        "--coherence",
        type=float,
        default=COHERENCE_MIN,
        metavar="C",
        help=f"least measured coherence of an H1 bin compared, 0 .. 1 (default {COHERENCE_MIN})",
    )
    p.add_argument(
        "--plot",
        type=Path,
        metavar="DIR",
        help=f"write the PSD overlay and the transmissibility ({' and '.join(PLOT_FILES)}) into the folder DIR "
        "(created if missing)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.set_defaults(func=run)


def _fail(message: str) -> int:
    print(f"fosusp validate: {' '.join(str(message).split())}", file=sys.stderr)
    return 2


def spectral_segment(samples: int, fs: float, band: tuple[float, float] = BAND_HZ) -> tuple[int, int, str]:
    """The Welch segment for a window of ``samples`` at ``fs`` [Hz], and whether it is long enough.

    The segment is the longest that still averages :data:`MIN_SEGMENTS` half-overlapping
    segments (``K = (samples - L) / (L / 2) + 1``), capped at :data:`MAX_SEGMENT_S`.

    Returns
    -------
    (int, int, str)
        The segment length [samples], the frequency bins it gives in ``band``, and ``""`` or
        the one line saying the window is too short for a spectral comparison (fewer than
        :data:`MIN_BINS` bins in ``band``), with the window it would need.

    Examples
    --------
    >>> spectral_segment(10_000, 1000.0)[:2]
    (2857, 84)
    >>> print(spectral_segment(999, 1000.0)[2])  # doctest: +NORMALIZE_WHITESPACE
    too short for a spectral comparison: a 999-sample window (0.999 s) gives 8 bins in 0.5..30 Hz
    with 6 averaged segments, 20 needed (a window of at least 2.4 s)
    """
    seg = int(min(2 * samples // (MIN_SEGMENTS + 1), round(MAX_SEGMENT_S * fs)))
    df = fs / seg if seg >= 2 else math.inf
    f = np.arange(seg // 2 + 1) * df
    bins = int(np.count_nonzero((f >= band[0]) & (f <= band[1])))
    if bins >= MIN_BINS:
        return seg, bins, ""
    need = math.ceil(MIN_BINS * fs / (band[1] - band[0]) + 1) * (MIN_SEGMENTS + 1) / 2 / fs
    note = (
        f"too short for a spectral comparison: a {samples}-sample window ({samples / fs:.3g} s) gives {bins} bins in "
        f"{band[0]:g}..{band[1]:g} Hz with {MIN_SEGMENTS} averaged segments, {MIN_BINS} needed "
        f"(a window of at least {need:.2g} s)"
    )
    return seg, bins, note


def validate(
    data: Any, car: Any, discard: tuple[float, float], *, coherence: float = COHERENCE_MIN
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Model vs measurement of a run (see the module notes).

    Returns
    -------
    (dict, dict)
        The comparison as plain data, and the arrays the plot needs.
    """
    from fosusp_core.metrics import rms
    from fosusp_core.offline_loop import sampled_loop
    from fosusp_core.quarter_car import INDICES
    from fosusp_core.records import network_of

    s = data.samples
    fs = 1.0 / s.sample_period
    mask = data.window(discard_start=discard[0], discard_end=discard[1])
    disp = np.asarray(s["actuator_disp"], dtype=float)
    electrical, recorded = network_of(data)  # a built network acts without the drive's hold
    loop = sampled_loop(car, disp, fs, electrical=electrical)  # type: ignore[arg-type]
    out: dict[str, Any] = {"bag": str(data.path), "samples": int(mask.sum()), "sample_rate_hz": fs}
    out["network_on_the_rig"], out["network_recorded"] = electrical, recorded
    arrays: dict[str, Any] = {"fs": fs, "measured": {}, "predicted": {}, "disp": disp[mask]}
    for k in INDICES:
        meas = np.asarray(s[k], dtype=float)[mask]
        pred = np.asarray(loop[k], dtype=float)[mask]
        m, p = rms(meas), rms(pred)
        u = UNIT_SUFFIX[k]
        out[f"{k}_rms_measured_{u}"] = m
        out[f"{k}_rms_predicted_{u}"] = p
        out[f"{k}_rms_error_pct"] = (p - m) / m * 100.0 if m > 0 else math.nan
        arrays["measured"][k], arrays["predicted"][k] = meas, pred
    out.update(_lift_off(arrays, np.flatnonzero(mask) / fs, float(car.static_wheel_load)))
    out.update(_spectral(arrays, fs, coherence))
    out.update(_port(data, car, fs, coherence))
    out["disagreements"] = verdict(out)
    out["validation"] = "failed" if out["disagreements"] else "passed"
    return out, arrays


def verdict(out: Mapping[str, Any]) -> list[str]:
    """Where the bench and the model disagree, each a phrase; empty when they agree.

    Parameters
    ----------
    out : Mapping
        The comparison (:func:`validate`): the indices' ``*_rms_error_pct`` and ``h1_gain_error_median_db``.

    Returns
    -------
    list of str
        An index whose RMS is more than :data:`RMS_LIMIT_PCT` off, a median gain error above
        :data:`GAIN_LIMIT_DB` (a comparison not made, NaN, says nothing).

    Examples
    --------
    >>> verdict({"body_acc_rms_error_pct": -40.0, "h1_gain_error_median_db": 0.2})
    ['RMS body acceleration 40.0 % off (> 5 %)']
    >>> verdict({"body_acc_rms_error_pct": 0.1, "h1_gain_error_median_db": float("nan")})
    []
    """
    from fosusp_core.quarter_car import INDICES, LABELS

    found = []
    for k in INDICES:
        err = out.get(f"{k}_rms_error_pct", math.nan)
        if abs(err) > RMS_LIMIT_PCT:
            found.append(f"RMS {LABELS[k]} {abs(err):.1f} % off (> {RMS_LIMIT_PCT:g} %)")
    db = out.get("h1_gain_error_median_db", math.nan)
    if db > GAIN_LIMIT_DB:
        found.append(f"H1 median gain error {db:.2f} dB (> {GAIN_LIMIT_DB:g} dB)")
    return found


def _lift_off(arrays: dict[str, Any], t: Any, static_load: float) -> dict[str, Any]:
    """When and by how much the tyre load, measured and predicted, exceeds the static wheel load."""
    from fosusp_core.simulate import lift_off

    out: dict[str, Any] = {"static_wheel_load_N": static_load}
    for which in ("measured", "predicted"):
        r = lift_off(t, arrays[which]["tyre_load"], static_load)
        out[f"tyre_lift_off_{which}"] = r.lifts
        out[f"tyre_lift_off_{which}_first_time_s"] = math.nan if r.time is None else r.time
        out[f"tyre_lift_off_{which}_max_exceedance_N"] = r.exceedance
    return out


def _spectral(arrays: dict[str, Any], fs: float, coherence: float) -> dict[str, Any]:
    """The H1 comparison (see the module notes); puts both estimates into ``arrays`` for the plot."""
    from fosusp_core.metrics import transmissibility_h1

    n = int(arrays["disp"].size)
    seg, bins, note = spectral_segment(n, fs)
    plot_seg = seg if not note else None  # a too-short window is still plotted, on the default segment
    hm = transmissibility_h1(arrays["disp"], arrays["measured"]["body_acc"], fs, nperseg=plot_seg)
    hp = transmissibility_h1(arrays["disp"], arrays["predicted"]["body_acc"], fs, nperseg=plot_seg)
    arrays["h_measured"], arrays["h_predicted"] = hm, hp
    band = (hm.f >= BAND_HZ[0]) & (hm.f <= BAND_HZ[1])
    out: dict[str, Any] = {
        "h1_segment_samples": seg,
        "h1_segments": (n - seg) // (seg // 2) + 1 if seg >= 2 else 0,
        "h1_resolution_hz": fs / seg if seg >= 2 else math.nan,
        "h1_bins_in_band": bins,
        "h1_bins_wanted": MIN_BINS,
    }
    sel = band & (hm.coherence >= coherence) & np.isfinite(hm.gain) & np.isfinite(hp.gain)
    sel &= (hm.gain > 0) & (hp.gain > 0)
    if note:
        sel[:] = False
    db = 20.0 * np.log10(hp.gain[sel] / hm.gain[sel]) if np.any(sel) else np.zeros(0)
    out["h1_bins_compared"] = int(sel.sum())
    out["h1_gain_error_median_db"] = float(np.median(np.abs(db))) if db.size else math.nan
    out["h1_gain_error_max_db"] = float(np.max(np.abs(db))) if db.size else math.nan
    out["h1_coherence_median"] = float(np.median(hm.coherence[band])) if not note else math.nan
    if not note and sel.sum() < MIN_BINS:
        note = (
            f"only {int(sel.sum())} of {bins} bins in {BAND_HZ[0]:g}..{BAND_HZ[1]:g} Hz reach coherence "
            f">= {coherence:g} ({MIN_BINS} wanted): the excitation allows no more (band limit, noise)"
        )
    out["spectral_note"] = note
    return out


def _port(data: Any, car: Any, fs: float, coherence: float) -> dict[str, Any]:
    """The port's figures, when the run measured it (else nothing)."""
    from fosusp_core.port import check_port
    from fosusp_core.simulate import approximation_for

    port, state = data.topics.get(PORT_TOPIC), data.topics.get(CIRCUIT_TOPIC)
    if port is None or state is None or car.inerter is None or not port.sequences.get("current", np.zeros(0)).size:
        return {}
    if state.count == 0:  # a topic with no message has no fields: the circuit model said nothing
        return {}
    seq = np.repeat(port["seq"].astype(np.int64), port.lengths["current"]) + _within(port.lengths["current"])
    common, at_port, at_state = np.intersect1d(seq, state["seq"].astype(np.int64), return_indices=True)
    design = car.inerter.network_admittance(approximation_for(car))
    check = check_port(
        port["voltage"][at_port], port["current"][at_port], state["current"][at_state], fs, design,
        min_coherence=coherence,
    )  # fmt: skip
    return {
        "port_samples": int(common.size),
        "port_current_error_pct_rms": check.current_error_pct,
        "port_admittance_bins_compared": check.bins,
        "port_admittance_gain_error_max_db": check.gain_error_db,
        "port_admittance_phase_error_max_deg": check.phase_error_deg,
    }


def _within(lengths: Any) -> Any:
    """Index of each sample within its block."""
    total = int(lengths.sum())
    return np.arange(total) - np.repeat(np.cumsum(lengths) - lengths, lengths)


def _plot_folder(path: Path) -> str:
    """``""`` if ``--plot`` may write into ``path``, else why not (one line)."""
    if path.exists() and not path.is_dir():
        return f"--plot {path}: is a file; --plot takes a folder and writes {', '.join(PLOT_FILES)} into it"
    if not path.exists() and path.suffix.lower() == ".png":
        return f"--plot {path}: --plot takes a folder (it writes {', '.join(PLOT_FILES)} into it), not a PNG name"
    try:
        check_creatable(path, option="--plot")
    except OutputError as e:
        return str(e)
    return ""


def _plot(arrays: dict[str, Any], folder: Path) -> None:
    from fosusp_core.metrics import welch_psd
    from fosusp_core.quarter_car import INDICES

    from fosusp_bringup.campaign_plots import campaign_psd_plot, campaign_transmissibility_plot

    fs = arrays["fs"]
    spectra = {
        label: {k: welch_psd(arrays[key][k], fs) for k in INDICES}
        for label, key in (("measured", "measured"), ("model", "predicted"))
    }
    folder.mkdir(parents=True, exist_ok=True)
    campaign_psd_plot(spectra, folder / PLOT_FILES[0], title="PSD: bench vs model")
    tr = {
        "measured": (arrays["h_measured"].f, arrays["h_measured"].gain, arrays["h_measured"].coherence),
        "model": (arrays["h_predicted"].f, arrays["h_predicted"].gain, arrays["h_predicted"].coherence),
    }
    campaign_transmissibility_plot(tr, folder / PLOT_FILES[1], title="H1: bench vs model", log_frequency=True)


def run(args: argparse.Namespace) -> int:
    from fosusp_core.errors import FosuspError

    if args.plot is not None and _plot_folder(args.plot):
        return _fail(_plot_folder(args.plot))
    if not (math.isfinite(args.coherence) and 0.0 <= args.coherence <= 1.0):
        return _fail(f"--coherence = {args.coherence!r} is not allowed: must be 0 .. 1")
    try:
        out, arrays = _compare(args)
    except _Refused as e:
        return _fail(str(e))
    except (FosuspError, OSError, ValueError) as e:
        text = str(e)
        return _fail(text if text.startswith(str(args.bag)) else f"{args.bag}: {text}")
    if args.plot is not None:
        try:
            _plot(arrays, args.plot)
        except OSError as e:
            return _fail(f"{args.plot}: cannot write: {e.strerror or e}")
        print(f"fosusp validate: wrote {', '.join(str(args.plot / n) for n in PLOT_FILES)}", file=sys.stderr)
    if args.json:
        print(json.dumps({k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}))
    else:
        _print_text(out, coherence=args.coherence)
    if out["disagreements"]:
        print(
            f"fosusp validate: warning: {args.bag}: validation failed: the bench and the model disagree: "
            f"{'; '.join(out['disagreements'])}: {SUSPECTS}",
            file=sys.stderr,
        )
        return 1
    return 0


class _Refused(ValueError):
    """A bag that cannot be compared; the message names the bag."""


def _compare(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, Any]]:
    """The comparison of the bag with the model of its suspension (see :func:`validate`)."""
    from fosusp_core.records import clamp_note, drive_clamps, read_run

    from fosusp_bringup.bag_suspension import car_from_manifest, recorded_as
    from fosusp_bringup.campaign_model import ramps_window, record_ramps
    from fosusp_bringup.car_check import warn_if_implausible
    from fosusp_bringup.fileio import load_strut
    from fosusp_bringup.network_check import warn_if_not_passive
    from fosusp_bringup.record_holes import end_note, holes

    data = read_run(args.bag)
    if data.samples is None or len(data.samples) < 2:
        raise _Refused(f"{args.bag}: holds no DAQ samples")
    if problem := holes(data):
        raise _Refused(problem)
    if note := end_note(data):  # what it holds compares; a run's early end or a lost end is said
        print(f"fosusp validate: {note}", file=sys.stderr)
    if note := clamp_note(data):  # not a refusal: the lab's drive clamps too, as its last line of defence
        print(f"fosusp validate: warning: {args.bag}: {note}", file=sys.stderr)
    spec = args.suspension
    if spec is None:
        kept = data.manifest.suspension if data.manifest is not None else {}
        car = car_from_manifest(kept, where=str(args.bag))
        spec = str(kept.get("spec") or "")
        if "yaml" in kept:
            spec += " (kept in the bag)"
    else:
        car = load_strut(str(spec))
        kept = data.manifest.suspension if data.manifest is not None else {}
        if not recorded_as(car, kept, where=str(args.bag)):  # the user's word, said against the bag's
            print(
                f"fosusp validate: warning: {args.bag} was recorded with suspension "
                f"{kept.get('spec') or '(none named)'}: compared with the model of --suspension {spec} as asked",
                file=sys.stderr,
            )
    warn_if_implausible("validate", car, str(spec))
    verdict = warn_if_not_passive("validate", car, str(spec))
    discard = args.discard if args.discard is not None else record_ramps(data)
    ramps_window(data, discard, option="--discard" if args.discard is not None else None)  # said as given
    out, arrays = validate(data, car, discard, coherence=args.coherence)
    out["suspension"] = str(spec)
    out["current_clamps"] = sum(c.clamps for c in drive_clamps(data))
    out["network_passivity"] = None if verdict is None else verdict.as_dict()
    return out, arrays


def _print_text(out: Mapping[str, Any], *, coherence: float) -> None:
    """The comparison as the text table and lines ``fosusp validate`` prints."""
    from fosusp_core.quarter_car import INDICES, LABELS, UNITS

    print(
        f"bag        {out['bag']} ({out['samples']} samples at {out['sample_rate_hz']:.1f} Hz, "
        f"suspension {out['suspension']})"
    )
    how = "as the bag records" if out["network_recorded"] else "taken from whether its port was measured"
    print(f"network    {out['network_on_the_rig']} on the rig ({how}), modelled so")
    names = {k: f"RMS {LABELS[k]} [{UNITS[k]}]" for k in INDICES}
    w = max(len(n) for n in names.values()) + 2
    print(f"{'index':<{w}}{'measured':>14}{'model':>14}{'error':>10}")
    for k in INDICES:
        u = UNIT_SUFFIX[k]
        m, p, err = out[f"{k}_rms_measured_{u}"], out[f"{k}_rms_predicted_{u}"], out[f"{k}_rms_error_pct"]
        print(f"{names[k]:<{w}}{m:>14.5g}{p:>14.5g}{err:>+9.2f}%")
    for which in ("measured", "predicted"):
        if out[f"tyre_lift_off_{which}"]:
            print(
                f"warning: {which} tyre load exceeds the static wheel load {out['static_wheel_load_N']:.0f} N at "
                f"t = {out[f'tyre_lift_off_{which}_first_time_s']:.3f} s of the record by up to "
                f"{out[f'tyre_lift_off_{which}_max_exceedance_N']:.0f} N: the tyre would leave the road there, "
                "which the linear model does not represent"
            )
    if out["h1_bins_compared"]:
        print(
            f"H1 body acc/actuator disp: {out['h1_bins_compared']} bins with coherence >= {coherence:g} in "
            f"{BAND_HZ[0]:g}..{BAND_HZ[1]:g} Hz ({out['h1_segments']} segments of {out['h1_segment_samples']} "
            f"samples, {out['h1_resolution_hz']:.3g} Hz), gain error median {out['h1_gain_error_median_db']:.3f} dB, "
            f"max {out['h1_gain_error_max_db']:.3f} dB"
        )
    if out["spectral_note"]:
        print(f"H1 body acc/actuator disp: {out['spectral_note']}")
    if "port_samples" in out:
        print(
            f"port: predicted current {out['port_current_error_pct_rms']:.3f} % RMS off the measured; admittance "
            f"against the design over {out['port_admittance_bins_compared']} bins in 0.5..20 Hz: gain "
            f"{out['port_admittance_gain_error_max_db']:.3f} dB, "
            f"phase {out['port_admittance_phase_error_max_deg']:.2f} deg"
        )
    if out["disagreements"]:
        print(f"verdict    validation failed: {'; '.join(out['disagreements'])}")
    else:
        print(
            f"verdict    passed: every index's RMS within {RMS_LIMIT_PCT:g} %, the median H1 gain error (where "
            f"compared) within {GAIN_LIMIT_DB:g} dB"
        )
