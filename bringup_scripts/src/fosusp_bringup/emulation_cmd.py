"""``fosusp emulation check``: may this suspension's network be emulated with this loop delay?

Prints where the emulated strut is not passive at the declared delay, the largest delay that
keeps it passive over a band and the largest delay for which the sampled loop with the quarter
car is stable (:func:`fosusp_core.passivity.emulation_margin`), then a verdict. A network that is
not passive at any delay gets the warning line every command prints, first
(:mod:`fosusp_bringup.network_check`). Exit codes: 0 the delay is safe, 3 it is not, 2 bad input
(one line on stderr, nothing written), 1 the plot could not be written.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fosusp_core.atomic_files import atomic_open
from fosusp_core.errors import FosuspError
from fosusp_core.quarter_car import PRESETS, QuarterCar, preset

from fosusp_bringup.car_check import warn_if_implausible
from fosusp_bringup.fileio import ConfigError, check_output_file, load_suspension
from fosusp_bringup.network_check import warn_if_not_passive

if TYPE_CHECKING:
    from fosusp_core.passivity import EmulationMargin

__all__ = ["register", "run_check", "format_report", "plot_margin"]

EXIT_SAFE = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_UNSAFE = 3
DEFAULT_RATE_HZ = 1000.0

_EPILOG = """\
model:
  In emulate mode the motor drive applies the current the circuit model computed from the
  measured relative velocity, late. The emulated port's force per velocity [N s/m] is
      Ze(jw) = Ke Y(jw) H0(jw) e^(-jw tau) / (1 + jw / (2 pi fc))
  Ke Y  the inerter's electrical impedance (FO network exact, or the file's approximation)
  H0    zero-order hold of the loop sampled at --rate (1 - e^(-jwT)) / (jwT), T = 1 / rate
  tau   --delay [s], the transport delay beyond that hold (AO lead of a buffered output, ...)
  fc    --drive-bandwidth [Hz], the drive's current loop (0: ideal)
  The strut's damping is c + Re{Ze} [N s/m]; where it is negative the strut is not passive.

output:
  strut / network not passive from   lowest frequency [Hz] up to rate/2 where c + Re{Ze} < 0
                                     (resp. Re{Ze} < 0), with the bands
  largest passive delay              [ms] keeping c + Re{Ze} >= 0 over --band (default 0.5,20 Hz)
  largest stable delay               [ms] for which the sampled loop (rig + circuit model, FO
                                     elements as Oustaloup cells, the drive d samples late) has
                                     every pole inside the unit circle; and the largest pole
                                     radius at --delay
  verdict                            safe if --delay is at most both largest delays
  The closed loop takes --delay in whole samples (rounded up; at most 2000 samples, 2 s at
  1 kHz). --json keys carry their units (delay_s, nonpassive_from_hz, ...); a null delay is no
  limit when its *_at_any_delay flag is true, else (stable delay) unstable even without delay.
  --plot writes a PNG: c + Re{Ze} against frequency at --delay and at zero delay, non-passive
  bands shaded, and the closed-loop poles with the unit circle.
  A network that is not passive at any delay (an order above 1, a negative coefficient, ...)
  gets a warning line on stderr first, the one simulate prints; JSON: network_passivity.

exit codes: 0 safe, 3 not safe, 2 bad input (one line on stderr, nothing written), 1 the plot
could not be written.

examples:
  fosusp emulation check --preset fo_isd --delay 0.150
  fosusp emulation check config/suspensions/integer_isd.yaml --delay 0.005 --band 0.5,30 --json
  fosusp emulation check --preset fo_isd --delay 0.02 --drive-bandwidth 200 --plot margin.png
"""


def register(sub: Any) -> None:
    """Add ``emulation`` with its ``check`` action."""
    p = sub.add_parser(
        "emulation",
        help="delay margins of an emulated network (is emulate mode safe with this loop delay?)",
        description="Delay margins of emulating a suspension's inerter network through the motor drive.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    actions = p.add_subparsers(dest="emulation_action", metavar="ACTION")
    actions.required = True
    c = actions.add_parser(
        "check",
        help="non-passive band, largest passive and stable delays, and a verdict for one loop delay",
        description=textwrap.fill(
            "Check whether a suspension's network may be emulated with the drive --delay seconds "
            "late: where the strut is not passive, the largest delays that keep it passive over a "
            "band and the sampled loop stable, and a verdict. All units SI unless a name says otherwise.",
            width=96,
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    c.add_argument("file", nargs="?", type=Path, metavar="SUSPENSION.yaml", help="suspension parameter file")
    c.add_argument("--preset", metavar="NAME", help=f"a built-in suspension instead: {', '.join(sorted(PRESETS))}")
    c.add_argument("--delay", metavar="SECONDS", help="loop delay beyond the sample hold [s], >= 0 (required)")
    c.add_argument("--band", metavar="F1,F2", default="0.5,20", help="band of the passive margin [Hz] (default 0.5,20)")
    c.add_argument("--rate", metavar="HZ", default=str(DEFAULT_RATE_HZ), help="loop sample rate [Hz] (default 1000)")
    c.add_argument(
        "--drive-bandwidth", metavar="HZ", default="0", help="drive current-loop bandwidth [Hz], 0 = ideal (default 0)"
    )
    c.add_argument("--json", action="store_true", help="print JSON instead of the report (keys carry their units)")
    c.add_argument("--plot", type=Path, metavar="PNG", help="write the damping and pole figure here (atomically)")
    c.set_defaults(func=run_check)


def _fail(message: str) -> int:
    print(f"fosusp emulation check: {' '.join(message.split())}", file=sys.stderr)
    return EXIT_BAD_INPUT


RATE_RANGE = (10.0, 1e5)
"""Loop sample rates ``--rate`` accepts [Hz]: a control loop's, where the hold and the delay in
samples stay representable (1e300 Hz overflows the hold's powers)."""
MAX_DRIVE_BANDWIDTH_HZ = 1e6
"""Largest ``--drive-bandwidth`` [Hz]; a current loop faster than this is ideal (0) for the loop."""


def _number(option: str, text: str, unit: str, *, positive: bool = False) -> float:
    """``text`` as a finite number (> 0 or >= 0); ``ValueError`` with a one-line message."""
    try:
        v = float(text)
    except ValueError as err:
        raise ValueError(f"{option} = {text!r} is not allowed: must be a number [{unit}]") from err
    if not (math.isfinite(v) and (v > 0 if positive else v >= 0)):
        bound = "> 0" if positive else ">= 0"
        raise ValueError(f"{option} = {text!r} is not allowed: must be a finite number {bound} {unit}")
    return v


def _band(text: str, rate: float) -> tuple[float, float]:
    parts = text.split(",")
    try:
        lo, hi = (float(p) for p in parts) if len(parts) == 2 else (math.nan, math.nan)
    except ValueError:
        lo, hi = math.nan, math.nan
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi <= rate / 2):
        raise ValueError(
            f"--band = {text!r} is not allowed: must be F1,F2 with 0 < F1 < F2 <= rate/2 = {rate / 2:g} Hz"
        )
    return lo, hi


def _car(args: argparse.Namespace) -> tuple[QuarterCar, str]:
    if (args.file is None) == (args.preset is None):
        names = ", ".join(sorted(PRESETS))
        raise ValueError(f"give one suspension: a SUSPENSION.yaml file or --preset NAME ({names})")
    if args.preset is not None:
        if args.preset not in PRESETS:
            raise ValueError(f"--preset = {args.preset!r} is not allowed: must be one of {', '.join(sorted(PRESETS))}")
        return preset(args.preset), f"preset:{args.preset}"
    return load_suspension(args.file), str(args.file)


def _check_plot_path(path: Path | None) -> None:
    if path is None:
        return
    if path.is_dir():
        raise ValueError(f"--plot {path}: is a folder, expected a PNG file name")
    if path.suffix.lower() != ".png":
        raise ValueError(f"--plot {path}: the figure is a PNG: name the file NAME.png")
    check_output_file(path, option="--plot")


def run_check(args: argparse.Namespace) -> int:
    # Everything is read and validated before anything is computed or written.
    from fosusp_core.passivity import emulation_margin

    try:
        if args.delay is None:
            raise ValueError("--delay SECONDS is required: the loop delay beyond the sample hold [s], >= 0")
        delay = _number("--delay", args.delay, "s")
        rate = _number("--rate", args.rate, "Hz", positive=True)
        if not RATE_RANGE[0] <= rate <= RATE_RANGE[1]:
            raise ValueError(
                f"--rate = {args.rate!r} is not allowed: must be in {RATE_RANGE[0]:g} .. {RATE_RANGE[1]:g} Hz"
            )
        fc = _number("--drive-bandwidth", args.drive_bandwidth, "Hz")
        if fc > MAX_DRIVE_BANDWIDTH_HZ:
            raise ValueError(
                f"--drive-bandwidth = {args.drive_bandwidth!r} is not allowed: "
                f"must be in 0 .. {MAX_DRIVE_BANDWIDTH_HZ:g} Hz (0 = ideal)"
            )
        band = _band(args.band, rate)
        _check_plot_path(args.plot)
        car, source = _car(args)
        # Before computing: a network no circuit builds is said as every command says it.
        warn_if_implausible("emulation check", car, source)
        verdict = warn_if_not_passive("emulation check", car, source)
        margin = emulation_margin(car, delay=delay, fs=rate, band=band, drive_bandwidth=fc)
    except (ConfigError, ValueError, FosuspError) as e:
        return _fail(str(e))
    if 0 < margin.drive_bandwidth < margin.band_hz[1]:
        # Passive is not faithful: a slow current loop damps safely and emulates nothing above it.
        print(
            f"fosusp emulation check: warning: the drive's {margin.drive_bandwidth:g} Hz current loop is slower "
            f"than the checked band's {margin.band_hz[1]:g} Hz: above it the motor's current lags the network's, "
            "so the emulated strut is not the designed one there (this check says whether the loop stays passive, "
            "not whether it emulates)",
            file=sys.stderr,
        )
    if args.plot is not None:
        try:
            plot_margin(car, margin, args.plot)
        except OSError as e:
            print(f"fosusp emulation check: cannot write {args.plot}: {e.strerror or e}", file=sys.stderr)
            return EXIT_FAILED
    if args.json:
        passivity = None if verdict is None else verdict.as_dict()
        data = {"source": source, **margin.as_dict(), "network_passivity": passivity}
        sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")
    else:
        sys.stdout.write(format_report(margin, source))
    return EXIT_SAFE if margin.safe else EXIT_UNSAFE


def _bands_text(bands: tuple[tuple[float, float], ...], limit: float) -> str:
    if not bands:
        return f"passive up to {limit:g} Hz"
    first = f"{bands[0][0]:.3g}-{bands[0][1]:.3g} Hz"
    more = f"; {len(bands)} bands up to {bands[-1][1]:.4g} Hz" if len(bands) > 1 else ""
    return f"not passive from {bands[0][0]:.3g} Hz (first band {first}{more})"


def _delay_text(m: EmulationMargin) -> str:
    """The declared delay in samples at the loop's rate, and the whole samples the loop is checked at."""
    from fosusp_core.passivity import format_delay as _ms

    exact = m.delay * m.fs
    d = m.delay_samples
    whole = f"{d} sample{'s' if d != 1 else ''}"
    if abs(exact - d) <= 1e-6:  # on the sample grid (passivity._samples' tolerance)
        return f"{_ms(m.delay)} beyond the hold ({whole} at {m.fs:g} Hz)"
    # The loop delays by whole samples: the closed loop is checked at the next one up.
    return (
        f"{_ms(m.delay)} beyond the hold ({exact:.3g} samples at {m.fs:g} Hz; the closed loop is checked at "
        f"{whole} = {_ms(d / m.fs)}, rounded up)"
    )


def format_report(m: EmulationMargin, source: str) -> str:
    """The check as aligned plain text, ending with the verdict line."""
    from fosusp_core.passivity import format_delay as _ms

    drive = f"{m.drive_bandwidth:g} Hz current loop" if m.drive_bandwidth > 0 else "ideal"
    ratio = m.stable_delay_ratio
    ratio_text = f" ({ratio:.3g} x the loop delay)" if math.isfinite(ratio) else ""
    stable = ("at least " if m.stable_delay_limited else "") + _ms(m.max_stable_delay)
    lost = f" (lost first at {m.passive_lost_at_hz:.3g} Hz)" if m.passive_lost_at_hz is not None else ""
    rows = [
        ("suspension", f"{m.suspension} ({source})"),
        ("loop", f"{m.fs:g} Hz sampled, drive {drive}"),
        ("loop delay", _delay_text(m)),
        ("strut", _bands_text(m.strut_bands, m.fs / 2)),
        ("network alone", _bands_text(m.network_bands, m.fs / 2)),
        (f"largest passive delay over {m.band_hz[0]:g}-{m.band_hz[1]:g} Hz", _ms(m.max_passive_delay) + lost),
        ("largest stable delay", stable + ratio_text),
        (
            "closed-loop pole radius",
            f"{m.pole_radius:.5f} at {_ms(m.delay)} ({'stable' if m.pole_radius < 1 else 'unstable'})",
        ),
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"{k.ljust(width)}  {v}" for k, v in rows]
    lines.append(f"verdict: {'SAFE' if m.safe else 'NOT SAFE'}: {m.describe()}")
    return "\n".join(lines) + "\n"


def plot_margin(car: QuarterCar, m: EmulationMargin, path: Path) -> Path:
    """Write the PNG: strut damping against frequency (at the delay and at zero) and the z-plane poles.

    Written to a temporary file next to ``path`` and renamed into place, so ``path`` is either
    the old file or the whole new one.
    """
    import numpy as np
    from fosusp_core.passivity import strut_damping
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    f = np.logspace(-2, math.log10(m.fs / 2), 6000)
    kw = {"fs": m.fs, "drive_bandwidth": m.drive_bandwidth}
    fig = Figure(figsize=(12.0, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax, az = fig.subplots(1, 2, width_ratios=(1.6, 1.0))
    ax.semilogx(f, strut_damping(car, f, delay=m.delay, **kw), lw=0.9, label=f"delay {m.delay * 1e3:g} ms")
    ax.semilogx(f, strut_damping(car, f, delay=0.0, **kw), lw=0.9, label="zero delay")
    ax.axhline(0.0, color="k", lw=0.8)
    for i, (lo, hi) in enumerate(m.strut_bands):
        ax.axvspan(lo, hi, color="C3", alpha=0.15, lw=0, label="not passive" if i == 0 else None)
    ax.axvspan(
        *m.band_hz, color="0.5", alpha=0.08, lw=0, label=f"passive-margin band {m.band_hz[0]:g}-{m.band_hz[1]:g} Hz"
    )
    ax.set_xlim(float(f[0]), float(f[-1]))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("strut damping c + Re{Ze} [N s/m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    theta = np.linspace(0.0, 2 * np.pi, 721)
    az.plot(np.cos(theta), np.sin(theta), color="0.4", lw=0.8, label="unit circle")
    outside = np.abs(m.poles) >= 1.0
    az.plot(m.poles.real[~outside], m.poles.imag[~outside], "x", color="C0", ms=5, label="poles")
    az.plot(m.poles.real[outside], m.poles.imag[outside], "x", color="C3", ms=7, mew=2, label="unstable poles")
    az.set_aspect("equal")
    az.set_xlabel("Re z")
    az.set_ylabel("Im z")
    az.set_title(f"closed loop at {m.delay_samples} samples: pole radius {m.pole_radius:.5f}", fontsize="medium")
    az.grid(True, alpha=0.3)
    az.legend(fontsize="small", loc="lower left")
    fig.suptitle(f"{m.suspension}: emulated network, loop delay {m.delay * 1e3:g} ms at {m.fs:g} Hz")
    return _write_png(fig, path)


def _write_png(fig: Any, path: Path) -> Path:
    """Save ``fig`` as PNG atomically (:func:`fosusp_core.atomic_files.atomic_open`)."""
    with atomic_open(path, "wb") as out:
        fig.savefig(out, dpi=100, format="png", metadata={"Software": None})
    return path
