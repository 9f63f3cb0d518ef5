"""``fosusp identify BAG [BAG ...]``: estimate the tested strut from its records.

Reads recorded runs (offline, no ROS runtime) and fits the strut's mechanical impedance
``Z(jw) = F / v`` [N s/m] with ``k / s + c + b s + Ke Y(s)``: the strut force from the body's
equation of motion (``F = -ms a``, the sprung mass ``ms`` from the manifest's suspension or
``--ms``), ``v`` the time derivative of the measured working space. ``Y`` is the network [S] in
coefficient form (A..H, alpha, beta), element form (a topology's element values and orders), or
integer form (each fractional element a rational function, the paper's Eq. 7/8).
``--model network`` fits ``Y(s)`` alone to the port's measured voltage and current
(``/rig/daq/port``, a network built on the motor). Whether the network was built on the motor
or emulated (an emulated one's force is fitted through its loop's one-sample hold) is what each
bag records (``electrical`` in its run summary); a bag recorded before it did is taken as built
when it holds the port, with a warning; bags of the two are refused.

Units: k [N/m], c [N s/m], b [kg] (the inertance: not the order a suspension YAML's network
calls b; the orders are alpha and beta), resistors [ohm], Ca [F s^(alpha-1)], Lb [H s^(beta-1)],
orders and coefficients [-], frequencies [Hz]. A passive strut (its suspension has no inerter)
is fitted as k / s + c with b held at 0 and no network; asking it for one (--form, --topology,
--model network) is refused. Each parameter is given with its 95 % confidence interval
(Jacobian), a bootstrap check over 10 s segments (``boot`` near 1: the interval holds) and its
design value; a parameter whose 95 % interval is wider than its value (worse than +-50 %: an
interval that only excludes zero is not a determination), that the fit left on a bound of its
range (no interval), whose bootstrap and Jacobian intervals disagree (``boot`` below 0.2 or
above 5, on 5 or more segments), or whose interval excludes its design value while a fit with it
held at design fits as well (a likelihood ratio at 95 %: one of several equally good fits, as the
coefficient form's orders beside undetermined coefficients) is named as not determined by the
records (hold it with ``--fix``). A warning line says when the model does not describe the records (reduced chi-square
above 10: the intervals assume it does), when the estimates are too noisy to test it by (a
``--band`` above the run spec's ``band_limit``, an octave of median coherence below 0.8, a
residual above 10 % RMS: chi-square stays near 1 there), when intervals disagree, when the
bootstrap rests on fewer than 5 segments, and when ``--ms`` is outside 0.8-1.25 times the
suspension's sprung mass (a wrong mass scales the fitted strut and no fit can show it), and, as
other commands do, when the suspension is unlike a road vehicle (a file in N/mm or tonnes: its
design column is then off, not the fit); the results say the same (``model_fits``,
``intervals_disagree``, ``fit_warnings``, ``suspension_implausible``), and the exit code stays
0. The bags must be records of one strut: bags whose manifests keep different design values are
refused unless ``--suspension`` names the one to fit them with (a warning says so); a preset and
a file of its values are one strut. A record given twice is refused (it would count its noise
twice): the same folder, a copy of it, a bag's .mcap file beside its folder, or a bag and its
recovered copy (the same run id and start in their manifests, or the same first sample). A
record with samples missing (sequence gaps, e.g. a bag recovered from a damaged chunk) or
repeated (its sequence goes back) is refused: a fit across its holes would be wrong; one that
ends before its run did is fitted on what it holds, with a warning. On a terminal a progress
line shows what it is doing. ``--report DIR`` writes ``results.json`` and ``bode.png``
(measured, fitted and design). Exit codes: 0 identified (warnings included), 2 bad input (a bag
without the needed channels, with samples missing or repeated, too short for the band once the
ramps are left out (said with its length, what ``--discard`` left and what is needed), a bad
option; a ``--fix`` value outside its parameter's range, or every parameter held; bags of
different struts, a record twice; a network asked of a passive strut), 1 the fit did not
converge; nothing is written then.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.contract import PORT_TOPIC

from fosusp_bringup.car_check import warn_if_implausible
from fosusp_bringup.fileio import load_strut
from fosusp_bringup.identify_warnings import fit_warnings, mass_warnings, network_warnings

if TYPE_CHECKING:
    from fosusp_core.identify import Identification

__all__ = ["register", "run", "identify_bags", "fix_advice"]

_NAME = "fosusp identify"
_CHANNELS = ("body_acc", "working_space")


class _BadInput(Exception):
    """One line for stderr, exit 2."""


def _band(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{text!r}: two frequencies LOW,HIGH [Hz]") from err
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise argparse.ArgumentTypeError(f"{text!r}: 0 < LOW < HIGH [Hz]")
    return lo, hi


def _discard(text: str) -> tuple[float, float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds (or START,END)") from err
    if len(values) not in (1, 2) or any(not (math.isfinite(v) and v >= 0) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: one or two finite numbers >= 0 s")
    return values[0], values[-1]


def _fix(text: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        name, _, value = item.partition("=")
        try:
            out[name.strip()] = float(value) if value else math.nan
        except ValueError as err:
            raise argparse.ArgumentTypeError(f"{item!r}: NAME or NAME=VALUE (SI units)") from err
        if value and not math.isfinite(out[name.strip()]):
            # nan would quietly mean "at its design value", the spelling without a value.
            raise argparse.ArgumentTypeError(f"{item!r}: VALUE must be a finite number (SI units)")
    return out


def register(sub: Any) -> None:
    p = sub.add_parser(
        "identify",
        help="estimate the strut (k, c, b and its network) from recorded runs",
        description=(__doc__ or "").replace("``", ""),  # plain text: the literals without their markup
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("bags", type=Path, nargs="+", metavar="BAG", help="bag folders of recorded runs (one strut)")
    p.add_argument(
        "--model",
        choices=("strut", "network"),
        default="strut",
        help="strut: Z = F/v from body acceleration and working space (default); network: Y = I/V from the port",
    )
    p.add_argument(
        "--form",
        choices=("coefficients", "elements", "integer"),
        help="the network's form (default: the suspension's own: elements for an element network, "
        "integer for an integer-order ISD, coefficients otherwise)",
    )
    p.add_argument(
        "--topology",
        metavar="TEXT",
        help="network topology and start values [SI], e.g. "
        "'(C:0.08^0.82 || R3:246.86) + (R1:4.69 || (R2:0.15 + L:0.28^0.88))' "
        "(elements form unless --form says otherwise)",
    )
    p.add_argument(
        "--fix",
        type=_fix,
        default=None,
        metavar="NAMES",
        help="parameters held, comma-separated: NAME (at its design value) or NAME=VALUE [SI], e.g. R1,R2,R3,Ca,Lb "
        "(coefficient form default: c; a passive strut: b=0); b is the inertance [kg], the orders are alpha, beta",
    )
    p.add_argument("--suspension", metavar="SPEC", help="preset:NAME or a suspension YAML (default: the manifest's)")
    p.add_argument("--ms", type=float, metavar="KG", help="sprung mass [kg] (default: the suspension's)")
    p.add_argument("--band", type=_band, default=(0.5, 20.0), metavar="LO,HI", help="band fitted [Hz] (default 0.5,20)")
    p.add_argument(
        "--discard",
        type=_discard,
        metavar="S[,E]",
        help="ramps left out [s] (default: each run's own, its spec's, else the actuator's as the bag records them, "
        "else 1 s)",
    )
    p.add_argument(
        "--loop-delay",
        type=float,
        default=0.0,
        metavar="S",
        help="an emulated network's drive delay beyond the one-sample hold [s] (default 0, the simulated bench)",
    )
    p.add_argument("--json", action="store_true", help="print the results as JSON instead of the table")
    p.add_argument("--report", type=Path, metavar="DIR", help="write results.json and bode.png into DIR")
    p.set_defaults(func=run)


def _read(
    bag: Path, model: str, discard: tuple[float, float] | None, band: tuple[float, float]
) -> tuple[Any, dict[str, np.ndarray], float, bool]:
    """A bag's arrays: the needed channels over the window (without ``discard``, default the
    run's ramps), the rate, and whether the port was measured."""
    from fosusp_core.records import read_run

    from fosusp_bringup.campaign_model import RampsError, ramps_window, record_ramps
    from fosusp_bringup.record_holes import end_note, holes

    data = read_run(bag)
    option = "--discard" if discard is not None else None
    discard = discard if discard is not None else record_ramps(data)
    s = data.samples
    if s is None or len(s) < 2:
        raise _BadInput(f"{bag}: holds no DAQ samples")
    if problem := holes(data, port=model == "network"):
        raise _BadInput(problem)
    if note := end_note(data):  # the estimate is made of what it holds; a run's early end or a lost end is said
        print(f"fosusp identify: {note}", file=sys.stderr)
    missing = [c for c in _CHANNELS if c not in s.channels]
    if missing:
        raise _BadInput(f"{bag}: has no {', '.join(missing)} channel (needed for the strut's force and velocity)")
    fs = 1.0 / s.sample_period
    try:
        mask = ramps_window(data, discard, option=option)
    except RampsError as e:
        raise _BadInput(f"{bag}: {e}") from e
    arrays = {c: np.asarray(s[c], dtype=float)[mask] for c in _CHANNELS}
    port = data.topics.get(PORT_TOPIC)
    has_port = port is not None and port.sequences.get("current", np.zeros(0)).size > 0
    if model == "network":
        if not has_port:
            raise _BadInput(f"{bag}: has no port voltage and current ({PORT_TOPIC}) for --model network")
        assert port is not None
        n = min(port["voltage"].size, port["current"].size)
        lo, hi = int(discard[0] * fs), n - int(discard[1] * fs)
        if hi - lo < 2:
            raise _BadInput(f"{bag}: its port record is shorter than the ramps left out")
        arrays["voltage"] = np.asarray(port["voltage"][lo:hi], dtype=float)
        arrays["current"] = np.asarray(port["current"][lo:hi], dtype=float)
    n = arrays["voltage" if model == "network" else "body_acc"].size
    _refuse_short(bag, data, mask, n, band, given=option is not None)
    return data, arrays, fs, has_port


def _refuse_short(bag: Path, data: Any, mask: np.ndarray, n: int, band: tuple[float, float], *, given: bool) -> None:
    """A record too short for the band, said in the record's own terms: what the bag holds,
    what the ramps left out (``--discard`` when ``given``, else the run's own) left of it, and
    what the band needs."""
    from fosusp_core.frf import MIN_ESTIMATES, min_record_samples

    fs = 1.0 / data.samples.sample_period
    if band[1] > fs / 2:
        return  # refused by the estimate, with the band's range
    need = min_record_samples(fs, band)
    if n >= need:
        return
    t = np.asarray(data.samples.t)[mask]
    span = float(data.samples.duration_s)
    head, tail = float(t[0]), span - float(t[-1])
    left = f"the discard of {head:.3g},{tail:.3g} s (--discard)"
    if not given:  # the run's own ramps: no option to blame
        left = f"its ramps are left out ({head:.3g} s in, {tail:.3g} s out)"
    raise _BadInput(
        f"{bag}: record {span:.3g} s, {n / fs:.3g} s after {left}: "
        f"at least {need / fs:.3g} s needed for {MIN_ESTIMATES} estimates in {band[0]:g}..{band[1]:g} Hz: "
        "record longer, or leave out less (--discard)"
    )


def identify_bags(args: argparse.Namespace, progress: Any = None) -> tuple[Identification, Any, dict[str, Any]]:
    """Read the bags and fit (see the module notes): the identification, the design car and facts for the report.

    Raises
    ------
    _BadInput
        For bad input (one line).
    FitError
        If the fit does not converge.
    """
    from fosusp_core.identify import PortRecord, StrutRecord, identify_port, identify_records
    from fosusp_core.strut_models import emulated_port_factor, strut_model

    say = progress or (lambda _text: None)
    _refuse_repeats(args.bags)
    loaded = []
    for bag in args.bags:
        say(f"reading {bag}")
        loaded.append(_read(bag, args.model, args.discard, args.band))
        _refuse_same_run(args.bags[: len(loaded)], [data for data, *_ in loaded])
    rates = {round(fs, 6) for _, _, fs, _ in loaded}
    if len(rates) != 1:
        raise _BadInput(f"the bags were recorded at different rates ({', '.join(f'{r:g}' for r in sorted(rates))} Hz)")
    fs = loaded[0][2]
    car, spec = _strut_of(args, [data for data, *_ in loaded])
    # A suspension in N/mm or tonnes fits as well as the right one; its design column is what is off.
    implausible = warn_if_implausible("identify", car, spec)
    ms = car.ms if args.ms is None else float(args.ms)
    form, topology = _form_of(args, car, spec)
    mechanics = args.model == "strut"
    model = strut_model(form, car, topology=topology, mechanics=mechanics)
    fix = _default_fix(args.fix, form, mechanics)
    unknown = [n for n in fix if n not in model.names]
    if unknown:  # blamed on the option that named it, with what the fitted form has
        raise _BadInput(
            f"--fix = {unknown[0]!r} is not allowed: must be one of this model's parameters ({', '.join(model.names)})"
        )
    _warn_inertance(fix, model)
    built, unsaid = _built(args.bags, loaded) if form != "passive" else (False, [])
    say(f"fitting {form} form ({len(model.names) - len(fix)} parameters) to {len(loaded)} record(s) at {fs:g} Hz")
    if mechanics:
        records = [StrutRecord(a["body_acc"], a["working_space"], fs) for _, a, _, _ in loaded]
        passive = form == "passive"  # no network: no loop to put a factor on its force
        factor = None if built or passive else emulated_port_factor(car, fs, delay=args.loop_delay)
        result = identify_records(records, model, ms=ms, band=args.band, fix=fix, factor=factor)
    else:
        ports = [PortRecord(a["voltage"], a["current"], fs) for _, a, _, _ in loaded]
        result = identify_port(ports, model, band=args.band, fix=fix)
    facts = {
        "bags": [str(b) for b in args.bags],
        "suspension": str(spec),
        "ms_kg": ms,
        "sample_rate_hz": fs,
        "network_on_the_rig": "none" if form == "passive" else "built" if built else "emulated",
        "network_not_recorded": unsaid,  # bags that do not say it: taken from their port
        "band_hz": list(args.band),
        "band_limit_hz": _band_limit([data for data, *_ in loaded]),
        "suspension_implausible": [i.what for i in implausible],
    }
    return result, car, facts


def _band_limit(runs: list[Any]) -> float | None:
    """The lowest ``band_limit`` [Hz] of the runs' specs (the road is played low-passed there):
    above it the records hold little excitation. None when no manifest's spec gives one."""
    from fosusp_core.errors import YamlError
    from fosusp_core.yaml_files import load_yaml_text

    limits = []
    for run in runs:
        text = run.manifest.spec_yaml if run.manifest is not None else ""
        try:
            spec = load_yaml_text(text, source="run spec", strict=False) if text else {}
        except YamlError:
            continue
        v = spec.get("band_limit") if isinstance(spec, dict) else None
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0:
            limits.append(float(v))
    return min(limits) if limits else None


def _built(bags: list[Path], loaded: list[Any]) -> tuple[bool, list[str]]:
    """Whether the network was built on the motor (not emulated) in the runs, as each bag records
    it, and the bags recorded before their summaries said so: those are taken as built if their
    port was measured. Bags of the two set-ups are refused: no one loop factor fits both."""
    from fosusp_core.records import network_of

    said = [network_of(data) for data, _, _, _ in loaded]
    modes = [mode for mode, _ in said]
    for bag, mode in zip(bags, modes, strict=True):
        if mode != modes[0]:
            raise _BadInput(
                f"{bag} is not allowed with {bags[0]}: the network was {mode} in {bag} and {modes[0]} in {bags[0]} "
                "(an emulated network's loop is not a built one's): identify each set-up on its own"
            )
    return modes[0] == "built", [str(bag) for bag, (_, recorded) in zip(bags, said, strict=True) if not recorded]


def _warn(text: str) -> None:
    print(f"{_NAME}: warning: {' '.join(text.split())}", file=sys.stderr)


def _refuse_repeats(bags: list[Path]) -> None:
    """The same record twice would count its noise twice: intervals narrower by sqrt 2, of nothing new."""
    seen: dict[Path, Path] = {}
    for bag in bags:
        where = bag.resolve()
        if where in seen:
            raise _BadInput(f"{bag} is not allowed: it is {seen[where]} again (each record counts once)")
        seen[where] = bag


def _run_keys(data: Any) -> list[tuple[Any, ...]]:
    """What tells one recorded run from another: its manifest's run id and start, and its first
    sample (sequence number and acquisition time [ns]), which a copy, or a recovered copy of a
    damaged bag, keeps as well."""
    keys: list[tuple[Any, ...]] = [("sample", int(data.samples.seq[0]), int(data.samples.t_ns[0]))]
    if data.manifest is not None:
        keys.append(("manifest", str(data.manifest.run_id), int(data.manifest.started_ns)))
    return keys


def _refuse_same_run(bags: list[Path], runs: list[Any]) -> None:
    """The last of ``runs`` must be none of the others: a copy of a bag is the same record."""
    last = set(_run_keys(runs[-1]))
    for bag, run in zip(bags[:-1], runs[:-1], strict=True):
        same = sorted(last & set(_run_keys(run)))
        if not same:
            continue
        what, a, b = same[0]
        why = f"run {a!r} started at {b} ns" if what == "manifest" else f"its first sample, seq {a} at {b} ns"
        raise _BadInput(f"{bags[-1]} is not allowed: it is the record of {bag} again ({why}; each record counts once)")


def _suspension_key(entry: Any) -> str:
    """What identifies a manifest's suspension: its file's SHA-256 (or text), else the spec (a preset)."""
    if not isinstance(entry, dict):
        return ""
    return str(entry.get("sha256") or entry.get("yaml") or entry.get("spec") or "")


def _strut_of(args: argparse.Namespace, runs: list[Any]) -> tuple[Any, str]:
    """The strut the bags are fitted with, and its spec: ``--suspension``, else the bags' own one,
    which must be the same strut in every bag (one strut: records of two would fit neither).
    Same strut means the same design values: a preset and a file of its values are one."""
    from fosusp_bringup.bag_suspension import car_from_manifest, recorded_as

    entries = [dict(r.manifest.suspension) if r.manifest is not None else {} for r in runs]
    keys = [_suspension_key(e) for e in entries]
    if args.suspension is not None:
        asked = load_strut(str(args.suspension))
        for i, entry in enumerate(entries):
            if not recorded_as(asked, entry, where=str(args.bags[i])):
                # The user's word on what was built; said, since the records' own manifests say otherwise.
                _warn(
                    f"{args.bags[i]} was recorded with suspension {entry.get('spec') or '(none named)'}: "
                    f"fitted with --suspension {args.suspension} as asked (its design values, masses and Ke)"
                )
                break
        return asked, str(args.suspension)
    if not keys[0]:
        raise _BadInput(f"{args.bags[0]}: the manifest names no suspension; give --suspension")
    car = car_from_manifest(entries[0], where=str(args.bags[0]))
    for i in range(1, len(entries)):
        if keys[i] != keys[0] and not recorded_as(car, entries[i], where=str(args.bags[i])):
            a, b = entries[0], entries[i]
            raise _BadInput(
                f"{args.bags[i]} is not allowed with {args.bags[0]}: their manifests name different suspensions "
                f"({b.get('spec') or '(none)'} vs {a.get('spec') or '(none)'}): one strut per identification "
                "(--suspension SPEC fits them as one if they are)"
            )
    return car, str(entries[0].get("spec") or "")


def _form_of(args: argparse.Namespace, car: Any, spec: str) -> tuple[str, Any]:
    """The network's form and topology; a strut without an inerter has none and refuses one."""
    from fosusp_core.networks_parse import parse_network

    if car.inerter is None:
        asked = [
            (o, v)
            for o, v in (("--form", args.form), ("--topology", args.topology), ("--model", "network"))
            if v is not None and (o != "--model" or args.model == "network")
        ]
        if asked:
            o, v = asked[0]
            raise _BadInput(
                f"{o} {v} is not allowed: suspension {spec} is a passive strut (no inerter), it has no network; "
                "leave it out (k and c are fitted) or give --suspension with an inerter"
            )
        return "passive", None
    topology = parse_network(args.topology) if args.topology else None
    return args.form or ("elements" if topology is not None else _own_form(car)), topology


def _default_fix(given: dict[str, float] | None, form: str, mechanics: bool) -> dict[str, float]:
    """What is held: ``--fix``, or the form's default (``c`` for the coefficient form). A passive
    strut has no inertance of its own: ``b`` stays at 0 unless ``--fix b=VALUE`` holds another."""
    if form == "passive":
        return {"b": 0.0, **(given or {})}
    if given is not None:
        return dict(given)
    return {"c": math.nan} if form == "coefficients" and mechanics else {}


def _warn_inertance(fix: dict[str, float], model: Any) -> None:
    """``b`` is the inertance [kg] here; a suspension YAML's network names an order ``b`` too."""
    if "b" not in fix or math.isnan(fix["b"]) or not model.mechanics or model.form == "passive":
        return
    design = float(model.design[model.index("b")])
    orders = [float(model.design[model.index(n)]) for n in ("alpha", "beta") if n in model.names]
    value = fix["b"]
    if not model.admits("b", value):
        return  # refused by the fit, with its range
    if any(math.isclose(value, o) for o in orders) or (design > 0 and not 0.1 <= value / design <= 10.0):
        _warn(
            f"--fix b={value:g} holds the inertance b at {value:g} kg (design {design:g} kg): here b is the "
            "inertance [kg]; the network's orders are alpha and beta (a and b in a suspension YAML's network)"
        )


def _own_form(car: Any) -> str:
    from fosusp_core.strut_models import design_network

    if design_network(car) is None:
        return "coefficients"
    return "integer" if car.approximation is not None else "elements"


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def results_json(result: Identification, car: Any, facts: dict[str, Any]) -> dict[str, Any]:
    """The identification as plain data (units in the keys or beside the values)."""
    f = result.frf.f
    design = _design(result, car, f)
    disagree = result.disagreeing
    return {
        **facts,
        "model": "strut" if result.model.mechanics else "network",
        "form": result.model.form,
        "Ke_N_s_per_m_S": result.model.Ke,
        "parameters": [
            {
                "name": p.name,
                "unit": p.unit,
                "value": p.value,
                "std": _finite(p.std),
                "ci95": [_finite(p.ci[0]), _finite(p.ci[1])],
                "bootstrap_std": _finite(p.boot_std),
                "bootstrap_ci95": [_finite(p.boot_ci[0]), _finite(p.boot_ci[1])],
                "bootstrap_ratio": _finite(p.boot_ratio),
                "design": p.design,
                "fixed": p.fixed,
                "at_bound": p.at_bound,
                "intervals_agree": None if p.fixed or not result.bootstrap_checked else p.name not in disagree,
            }
            for p in result.parameters
        ],
        "free": list(result.free),
        "undetermined": list(result.undetermined),
        "model_fits": result.model_fits,
        "intervals_disagree": list(disagree),
        "design_fits_as_well": list(result.design_fits_as_well),
        "bootstrap_checked": result.bootstrap_checked,
        "fit_warnings": fit_warnings(result, band_limit=facts.get("band_limit_hz"))
        + mass_warnings(result, float(facts.get("ms_kg", car.ms)), car.ms)
        + network_warnings(facts),
        "correlation": result.correlation.tolist(),
        "estimates": int(result.frf.size),
        "chi2_reduced": result.chi2_red,
        "residual_rms_pct": result.residual_rms_pct,
        "segments": result.segments,
        "bode": {
            "f_hz": f.tolist(),
            "measured_re": result.frf.H.real.tolist(),
            "measured_im": result.frf.H.imag.tolist(),
            "coherence": result.frf.coherence.tolist(),
            "fitted_re": result.fitted.real.tolist(),
            "fitted_im": result.fitted.imag.tolist(),
            "design_re": None if design is None else design.real.tolist(),
            "design_im": None if design is None else design.imag.tolist(),
        },
    }


def _design(result: Identification, car: Any, f: np.ndarray) -> np.ndarray | None:
    """The design's ``Z`` [N s/m] (or ``Y`` [S]) at ``f``, the loop's factor included as in the fit."""
    s = 2j * np.pi * f
    if result.model.mechanics:
        z = car.strut_impedance()(s) / s
        if result.factor is not None and car.inerter is not None:
            el = car.inerter.electrical_impedance()
            z = z + el(s) * (result.factor - 1.0)
        return np.asarray(z)
    if car.inerter is None:
        return None
    y = car.inerter.network_admittance()
    return None if y is None else np.asarray(y(s))


def _plot(result: Identification, car: Any, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    f = result.frf.f
    design = _design(result, car, f)
    fig = Figure(figsize=(8.0, 6.5))
    FigureCanvasAgg(fig)
    gain = fig.add_subplot(2, 1, 1)
    phase = fig.add_subplot(2, 1, 2, sharex=gain)
    unit = "N s/m" if result.model.mechanics else "S"
    curves = [("measured", result.frf.H, "o"), ("fitted", result.fitted, "-")]
    if design is not None:
        curves.append(("design", design, "--"))
    for label, h, style in curves:
        kw = {"markersize": 3, "linestyle": "none"} if style == "o" else {"linestyle": style}
        gain.semilogx(f, 20 * np.log10(np.abs(h)), marker="o" if style == "o" else None, label=label, **kw)
        phase.semilogx(f, np.degrees(np.angle(h)), marker="o" if style == "o" else None, **kw)
    name = "Z = F / v" if result.model.mechanics else "Y = I / V"
    gain.set_ylabel(f"|{name}| [dB re 1 {unit}]")
    phase.set_ylabel("phase [deg]")
    phase.set_xlabel("frequency [Hz]")
    gain.set_title(f"{name}: measured, fitted ({result.model.form} form) and design")
    gain.legend()
    for ax in (gain, phase):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(str(path), dpi=110)


def _table(result: Identification, facts: dict[str, Any]) -> list[str]:
    lines = [
        f"{_NAME}: {len(facts['bags'])} record(s), suspension {facts['suspension']}, "
        f"network {facts['network_on_the_rig']}, "
        f"{result.model.form} form, {result.frf.size} estimates in {facts['band_hz'][0]:g}..{facts['band_hz'][1]:g} Hz",
        f"{'parameter':<10}{'value':>14}{'95 % interval':>30}{'unit':>16}{'design':>13}{'boot':>7}",
    ]
    for p in result.parameters:
        ci = "fixed" if p.fixed else "on its bound" if p.at_bound else f"[{p.ci[0]:.6g}, {p.ci[1]:.6g}]"
        boot = "" if not math.isfinite(p.boot_ratio) else f"{p.boot_ratio:.2f}"
        lines.append(f"{p.name:<10}{_value(p):>14}{ci:>30}{p.unit:>16}{p.design:>13.6g}{boot:>7}")
    lines.append(
        f"residual {result.residual_rms_pct:.3f} % RMS of {'|Z|' if result.model.mechanics else '|Y|'}, "
        f"reduced chi-square {result.chi2_red:.3f}; "
        "largest correlations: " + _correlations(result)
    )
    if result.undetermined:
        lines.append(
            "not determined by these records (95 % interval wider than the value, the fit ended on a bound, "
            "the intervals disagree, or a fit at its design value fits as well): "
            f"{', '.join(result.undetermined)}; "
            f"hold them at design ({fix_advice(result)}) or record excitation where they act"
        )
    return lines


def _value(p: Any) -> str:
    """A parameter's value for the table: one the fit left on its bound of 0 within 1e-12 is 0.

    The optimiser stops a hair above the bound (``R2 8.6e-30``): that digit string is no estimate.
    """
    return "0" if p.at_bound and abs(p.value) < 1e-12 else f"{p.value:.6g}"


def fix_advice(result: Any) -> str:
    """The ``--fix`` that holds the undetermined parameters at design and keeps what is held now.

    ``--fix`` replaces the set held, so the advice names again what the run's ``--fix`` held (at
    its value); what the form holds whatever ``--fix`` says (a passive strut's ``b``) it leaves out.

    Parameters
    ----------
    result : Identification
        The fit (its ``parameters``, ``undetermined`` and ``model``'s form).

    Returns
    -------
    str
        ``"--fix c"``, or ``"--fix R1=4.7,R2, which keeps R1 held as now"``.
    """
    always = set(_default_fix({}, result.model.form, result.model.mechanics))
    held = [p for p in result.parameters if p.fixed and p.name not in always and p.name not in result.undetermined]
    named = [p.name if p.value == p.design else f"{p.name}={p.value:.12g}" for p in held]
    keep = f", which keeps {', '.join(p.name for p in held)} held as now" if held else ""
    return f"--fix {','.join([*named, *result.undetermined])}{keep}"


def _correlations(result: Identification) -> str:
    c = result.correlation
    pairs = [(abs(c[i, j]), result.free[i], result.free[j], c[i, j]) for i in range(c.shape[0]) for j in range(i)]
    pairs.sort(reverse=True)
    return ", ".join(f"{a}-{b} {v:+.3f}" for _, a, b, v in pairs[:3]) or "none"


def _fail(message: str, code: int = 2) -> int:
    print(f"{_NAME}: {' '.join(str(message).split())}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    from fosusp_core.errors import FosuspError
    from fosusp_core.identify import FitError, FixError

    from fosusp_bringup.fileio import OutputError, atomic_directory, check_output_directory

    started = time.monotonic()
    live = sys.stderr.isatty()

    def progress(text: str) -> None:
        # One line, rewritten in place, on a terminal only: a failure then leaves one line.
        if live:
            print(f"\r\x1b[K{_NAME}: {text} ({time.monotonic() - started:.1f} s)", end="", file=sys.stderr, flush=True)

    def done() -> None:
        if live:
            print("\r\x1b[K", end="", file=sys.stderr, flush=True)

    try:
        if not (math.isfinite(args.loop_delay) and args.loop_delay >= 0):
            return _fail(f"--loop-delay = {args.loop_delay!r} is not allowed: must be a finite number >= 0 s")
        if args.ms is not None and not (math.isfinite(args.ms) and args.ms > 0):
            return _fail(f"--ms = {args.ms!r} is not allowed: must be a finite number > 0 kg")
        if args.report is not None:
            check_output_directory(args.report, option="--report")
        try:
            result, car, facts = identify_bags(args, progress)
        finally:
            done()
    except FitError as e:
        return _fail(str(e), 1)
    except FixError as e:
        return _fail(f"--{e}")
    except (_BadInput, OutputError) as e:
        return _fail(str(e))
    except (FosuspError, OSError, ValueError, KeyError) as e:
        return _fail(str(e))
    out = results_json(result, car, facts)
    for w in out["fit_warnings"]:  # a result was produced (exit 0); what it is worth is said, on stderr
        _warn(w["message"])
    if args.report is not None:
        try:
            with atomic_directory(args.report, option="--report") as tmp:
                (tmp / "results.json").write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
                _plot(result, car, tmp / "bode.png")
        except (OutputError, OSError) as e:
            return _fail(f"{args.report}: cannot write: {e}")
    if args.json:
        print(json.dumps(out))
    else:
        print("\n".join(_table(result, facts)))
        if args.report is not None:
            print(f"report: {args.report}/results.json, {args.report}/bode.png")
    return 0
