"""Bad input to every ``fosusp`` command: one short line, exit 2 (1 at run time), nothing written.

Each row of :data:`CASES` is one command line run in this process (``cli.main``) from a fresh
``tmp_path`` holding the input files of :func:`_inputs`. Every case must

- exit with the row's status (2 for bad input, 1 for a failure at run time),
- print at most two lines on stderr, with no traceback, containing the row's text (which
  names the file or option and the value),
- raise no ``RuntimeWarning`` (overflow, invalid value) on the way,
- leave ``tmp_path`` and the shared bag exactly as they were: no file or folder created.

Every refusal here comes before a graph, a process pool or a Dask cluster starts.
"""

from __future__ import annotations

import math
import shlex
import warnings
from pathlib import Path

import pytest
from fosusp_bringup.cli import main
from fosusp_bringup.graph import Graph
from fosusp_bringup.session import BenchSession
from test_bag_cli import make_bag  # tests/unit/test_bag_cli.py

ROOT = Path(__file__).resolve().parents[2]
CFG = ROOT / "config"

_CAR = "ms: 675.0\nmu: 62.5\nkt: 290000.0\nk: 53100.0\nc: 1000.0\n"
_FO = (CFG / "suspensions" / "fo_isd.yaml").read_text(encoding="utf-8")  # R1 on line 24, a on 28
_IO = (CFG / "suspensions" / "integer_isd.yaml").read_text(encoding="utf-8")  # wb, wh, cells on 27, 28, 29
_STUDY = (
    "name: small\nbase: fo_isd\nroad: {class: C, speed: 20.0}\n"
    "parameters:\n  k: {lo: 12000.0, hi: 80000.0, num: 2}\nobjectives: [rms_exact]\n"
)
_CAMPAIGN = (
    "name: small\nreference: a\nsuspensions: {a: preset:passive}\n"
    "roads: {c: {type: iso8608, class: C, duration: 4.0, seed: 1}}\nband_limit: 15.0\nspeeds: [20.0]\nrepetitions: 1\n"
)
_RUN = "road: {type: iso8608, class: C, speed: 20.0, duration: 4.0, seed: 3}\n"

INPUTS: dict[str, str | bytes] = {
    "bin.dat": bytes(range(128, 256)) * 4,  # not UTF-8 from its first byte
    "file.txt": "x\n",
    "empty.yaml": "",
    "list.yaml": "- 1\n- 2\n",
    "bad.yaml": "ms: [1, 2\n",
    "dup.yaml": "ms: 675.0\n" + _CAR,
    "car_unknown.yaml": _CAR + "wheels: 4\n",
    "car_k_huge.yaml": _CAR.replace("k: 53100.0", "k: 1.0e300"),
    "car_k_tiny.yaml": _CAR.replace("k: 53100.0", "k: 1.0e-300"),
    "car_k_neg.yaml": _CAR.replace("k: 53100.0", "k: -1.0"),
    "car_k_str.yaml": _CAR.replace("k: 53100.0", "k: stiff"),
    "car_k_bool.yaml": _CAR.replace("k: 53100.0", "k: true"),
    "car_ms_tiny.yaml": _CAR.replace("ms: 675.0", "ms: 1.0e-9"),
    "car_ms_huge.yaml": _CAR.replace("ms: 675.0", "ms: 1.0e300"),
    "car_ms_nan.yaml": _CAR.replace("ms: 675.0", "ms: .nan"),
    "car_ms_inf.yaml": _CAR.replace("ms: 675.0", "ms: .inf"),
    "car_mu_zero.yaml": _CAR.replace("mu: 62.5", "mu: 0.0"),
    "car_kt_huge.yaml": _CAR.replace("kt: 290000.0", "kt: 1.0e300"),
    "car_c_neg.yaml": _CAR.replace("c: 1000.0", "c: -1.0"),
    "car_c_huge.yaml": _CAR.replace("c: 1000.0", "c: 1.0e300"),
    "car_missing_k.yaml": _CAR.replace("k: 53100.0\n", ""),
    "car_preset_bad.yaml": "preset: nope\n",
    "car_cells50.yaml": (
        "preset: fo_isd\ninerter:\n  network:\n    coefficients: {A: 0.21, B: 3.7, C: 0.01, D: 0.2, E: 1.0,"
        " F: 0.52, G: 2.88, H: 49.13, a: 0.82, b: 0.88}\n    approximation: {wb: 1.0e-9, wh: 1.0e9, cells: 50}\n"
    ),
    "car_order3.yaml": "preset: fo_isd\ninerter:\n  network:\n    elements: {R1: 4.69, R2: 0.15, R3: 246.86,"
    " Ca: 0.08, a: 3.0, Lb: 0.28, b: 0.88}\n",
    "car_motor_pair.yaml": "preset: fo_isd\ninerter: {lead: 0.01, kt_motor: 0.1, ke_motor: 0.5}\n",
    "car_c_text.yaml": _CAR.replace("c: 1000.0", "c: 1,000"),
    # Rm: 0.0 is in the file too: the element's key and line, not a search for its value
    "car_R1_zero.yaml": _FO.replace("R1: 4.69", "R1: 0.0"),
    "car_a_zero.yaml": _FO.replace("a: 0.82", "a: 0.0"),
    "car_cells25.yaml": _IO.replace("cells: 2 ", "cells: 2.5 "),
    "car_cells0.yaml": _IO.replace("cells: 2 ", "cells: 0 "),
    "car_band_inverted.yaml": _IO.replace("wb: 1.0e-3", "wb: 1.0e+4"),
    "car_wb_zero.yaml": _IO.replace("wb: 1.0e-3", "wb: 0.0"),
    "car_b_yes.yaml": "preset: fo_isd\ninerter:\n  b: yes\n",
    "car_name_empty.yaml": "preset: fo_isd\nname: ''\n",
    "car_name_null.yaml": "preset: fo_isd\nname:\n",
    "car_approx_only.yaml": "preset: passive\ninerter:\n  network:\n    approximation: {cells: 2}\n",
    "study.yaml": _STUDY,
    "study_dup.yaml": _STUDY + "name: again\n",
    "study_unknown.yaml": _STUDY + "colour: red\n",
    "study_opt.yaml": _STUDY.replace(", num: 2}", "}") + "optimize: {popsize: 1}\n",
    "study_points.yaml": _STUDY.replace("num: 2}", "num: 100000000}"),
    "study_k_huge.yaml": _STUDY.replace("hi: 80000.0", "hi: 1.0e300"),
    "study_k_nan.yaml": _STUDY.replace("lo: 12000.0", "lo: .nan"),
    "study_num0.yaml": _STUDY.replace("num: 2", "num: 0"),
    "study_speed.yaml": _STUDY.replace("speed: 20.0", "speed: 1.0e300"),
    "study_base.yaml": _STUDY.replace("base: fo_isd", "base: missing.yaml"),
    "study_range.yaml": _STUDY.replace(", num: 2}", "}"),
    "study_obj_twice.yaml": _STUDY.replace(", num: 2}", "}") + "optimize: {objectives: [body_acc_rms, body_acc_rms]}\n",
    "study_no_tol.yaml": _STUDY.replace("{lo: 12000.0, hi: 80000.0, num: 2}", "{random: uniform}") + "samples: 4\n",
    "study_base_bad.yaml": _STUDY.replace("base: fo_isd", "base: car_k_neg.yaml"),
    "study_base_map.yaml": _STUDY.replace("base: fo_isd", "base: {preset: fo_isd, ms: -3.0}"),
    "camp.yaml": _CAMPAIGN,
    "camp_dup.yaml": _CAMPAIGN + "speeds: [10.0]\n",
    "camp_speed.yaml": _CAMPAIGN.replace("speeds: [20.0]", "speeds: [1.0e300]"),
    "camp_speed0.yaml": _CAMPAIGN.replace("speeds: [20.0]", "speeds: [0.0]"),
    "camp_reps.yaml": _CAMPAIGN.replace("repetitions: 1", "repetitions: -1"),
    "camp_susp.yaml": _CAMPAIGN.replace("preset:passive", "missing.yaml"),
    "camp_duration.yaml": _CAMPAIGN.replace("duration: 4.0", "duration: 1.0e300"),
    "camp_unknown.yaml": _CAMPAIGN + "colour: red\n",
    "camp_typo.yaml": _CAMPAIGN.replace("repetitions:", "repetitons:"),
    "run.yaml": _RUN,
    "run_dup.yaml": _RUN + "road: {type: iso8608}\n",
    "run_speed.yaml": _RUN.replace("speed: 20.0", "speed: 1.0e300"),
    "run_unknown.yaml": _RUN + "colour: red\n",
    "run_ok.yaml": _RUN,
    "run_short.yaml": _RUN.replace("duration: 4.0", "duration: 1.0"),  # no longer than its 1 s + 1 s ramps
    "run_ramps.yaml": _RUN + "ramp_in: 3.0\nramp_out: 2.5\n",
    "run_csv.yaml": "road: {type: file, path: nothere.csv, speed: 10.0}\n",
    "run_bump.yaml": "road: {type: bump, height: 0.5, length: 0.3, speed: 10.0}\n",  # 0.125 m > the 0.1 m stroke
    "run_mm.yaml": "road: {type: file, path: drive_mm.csv, speed: 10.0}\n",
    "run_ms.yaml": "road: {type: file, path: drive_ms.csv, speed: 10.0}\n",
    "run_typo.yaml": _RUN + "ramp_inn: 1.0\n",
    "run_typo_road.yaml": "road:\n  type: iso8608\n  class: C\n  speed: 20.0\n  duration: 4.0\n  seeed: 3\n",
    "run_nan.yaml": "road: {type: file, path: drive_nan.csv, speed: 10.0}\n",
    "drive_nan.csv": "time_s,z_m\n" + "".join(f"{k / 1000:.3f},{'nan' if k == 100 else 0}\n" for k in range(3000)),
    "run_gap.yaml": "road: {type: file, path: drive_gap.csv, speed: 10.0}\n",
    "drive_gap.csv": "# t [s], z [m]\n" + "".join(f"{k / 1000:.3f},0.0\n" for k in range(3000) if k != 2000),
    "run_rate.yaml": "road: {type: file, path: drive_rate.csv, speed: 10.0}\n",
    "drive_rate.csv": "".join(f"{k / 500:.3f},0.0\n" for k in range(3000)),
    "run_speed0.yaml": "road: {type: file, path: drive_mm.csv, speed: 0}\n",  # the recorder's manifest refuses 0
    "drive_ms.csv": "".join(f"{k:d},0.0\n" for k in range(3000)),  # time in ms
    "drive_mm.csv": "".join(f"{k / 1000:.3f},{10.0 * math.sin(math.pi * k / 1000):.6f}\n" for k in range(3000)),  # mm
    "run_band.yaml": _RUN + "band_limit: 900.0\n",
    "bench_dup.yaml": "mode: lockstep\nmode: realtime\n",
    "bench_unknown.yaml": "colour: red\n",
    "bench_rate.yaml": "mode: lockstep\nrate_hz: 1.0e+300\n",
    "bench_rate_int.yaml": "rate_hz: 50\n",  # a whole number is taken as the float it means, then checked
    "bench_stroke.yaml": "nodes:\n  actuator:\n    limits:\n      stroke: 5.0\n",
    "bench_slow_stop.yaml": "nodes:\n  actuator:\n    limits:\n      acceleration: 1.0\n",  # no stop from 1.2 m/s
    "bench_slow.yaml": "nodes:\n  actuator:\n    limits:\n      velocity: 0.001\n      acceleration: 1.0\n",
    "bench_param.yaml": "nodes:\n  sim_rig:\n    sensors:\n      acel_noise: 0.1\n",
    "bench_cells.yaml": "oustaloup:\n  cells: 1000\n",
    "bench_band.yaml": "oustaloup:\n  band_low: .nan\n",
    "bench_mode.yaml": "nodes:\n  circuit_model:\n    mode: bogus\n",
    "bench_seed.yaml": "nodes:\n  sim_rig:\n    sensors:\n      seed: -1\n",
    "bench_delay.yaml": "nodes:\n  sim_rig:\n    drive:\n      delay: 1.0e+300\n",
    "bench_cdaq_delay.yaml": "nodes:\n  sim_rig:\n    drive:\n      delay: 0.15\n",
    "bench_own_rate.yaml": "nodes:\n  actuator:\n    rate_hz: 250.0\n",
    "bench_unsafe_yes.yaml": "play_unsafe_emulation: 'yes'\n",
    "bench_preset.yaml": "suspension: preset:nope\n",
    "net_dup.yaml": "network: {series: [{R: 1.0}]}\nnetwork: {series: [{R: 2.0}]}\n",
    "net_huge.yaml": "series: [{R: 1.0e300}, {C: 0.08, order: 0.82}]\n",
    "net_neg.yaml": "series: [{R: -4.69}]\n",
    "net_order.yaml": "series: [{C: 0.08, order: 2.5}]\n",
    "net_unknown.yaml": "series: [{Q: 1.0}]\n",
    "full/other.txt": "someone else's file\n",
    "held/bags/s1/metadata.yaml": "a run recorded before\n",
}

# argv (after `fosusp`; {bag} is a recorded run, {cfg} the repository's config/), exit, stderr text
CASES: list[tuple[str, int, str]] = [
    # ------------------------------------------------------------------ simulate
    ("simulate missing.yaml", 2, "missing.yaml: cannot read: no such file"),
    ("simulate ''", 2, "cannot read"),
    ("simulate bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("simulate dir", 2, "dir: cannot read: is a folder"),
    ("simulate empty.yaml", 2, "empty.yaml: empty file"),
    ("simulate file.txt", 2, "file.txt:1: expected a mapping"),
    ("simulate list.yaml", 2, "list.yaml:1: expected a mapping"),
    ("simulate bad.yaml", 2, "bad.yaml:2: invalid YAML"),
    ("simulate dup.yaml", 2, "dup.yaml:2: duplicate key 'ms'"),
    ("simulate car_unknown.yaml", 2, "car_unknown.yaml:6: unknown key 'wheels'"),
    ("simulate car_k_huge.yaml", 2, "k (spring stiffness) = 1e+300 is not allowed"),
    ("simulate car_k_tiny.yaml", 2, "k (spring stiffness) = 1e-300 is not allowed"),
    ("simulate car_k_neg.yaml", 2, "k (spring stiffness) = -1.0 is not allowed"),
    ("simulate car_k_str.yaml", 2, "k = 'stiff' is not allowed"),
    ("simulate car_k_bool.yaml", 2, "k = true is not allowed"),
    ("simulate car_ms_tiny.yaml", 2, "ms (sprung mass) = 1e-09 is not allowed: must be in 0.1 .. 100000 kg"),
    ("simulate car_ms_huge.yaml", 2, "ms (sprung mass) = 1e+300 is not allowed"),
    ("simulate car_ms_nan.yaml", 2, "ms (sprung mass) = nan is not allowed"),
    ("simulate car_ms_inf.yaml", 2, "ms (sprung mass) = inf is not allowed"),
    ("simulate car_mu_zero.yaml", 2, "mu (unsprung mass) = 0.0 is not allowed"),
    ("simulate car_kt_huge.yaml", 2, "kt (tyre stiffness) = 1e+300 is not allowed"),
    ("simulate car_c_neg.yaml", 2, "c (damping) = -1.0 is not allowed"),
    ("simulate car_c_huge.yaml", 2, "c (damping) = 1e+300 is not allowed"),
    ("simulate car_missing_k.yaml", 2, "car_missing_k.yaml: k"),
    ("simulate car_preset_bad.yaml", 2, "preset = 'nope' is not allowed"),
    ("simulate car_cells50.yaml", 2, "cells = 50 is not allowed: must be an integer in 1 .. 20"),
    ("simulate car_order3.yaml", 2, "car_order3.yaml"),
    ("simulate car_motor_pair.yaml", 2, "ke_motor = 0.5 is not allowed"),
    ("simulate car_c_text.yaml", 2, "c = '1,000' is not allowed: must be a number"),
    ("simulate car_R1_zero.yaml", 2, "car_R1_zero.yaml:24: inerter.network.elements.R1 (resistance) = 0.0 is not"),
    ("simulate car_a_zero.yaml", 2, "car_a_zero.yaml:28: inerter.network.elements.a (Ca order) = 0.0 is not"),
    # a fractional cell count is refused as --cells 2.5 is, not truncated to 2
    ("simulate car_cells25.yaml", 2, "car_cells25.yaml:29: inerter.network.approximation.cells = 2.5 is not allowed"),
    ("simulate car_cells0.yaml", 2, "car_cells0.yaml:29: inerter.network.approximation.cells = 0 is not allowed"),
    ("simulate car_band_inverted.yaml", 2, "car_band_inverted.yaml:28: inerter.network.approximation.wh = 1000.0 is"),
    ("simulate car_wb_zero.yaml", 2, "car_wb_zero.yaml:27: inerter.network.approximation.wb = 0.0 is not allowed"),
    ("simulate car_name_empty.yaml", 2, "car_name_empty.yaml:2: name = '' is not allowed: must be a non-empty text"),
    ("simulate car_name_null.yaml", 2, "car_name_null.yaml:2: name = null is not allowed: must be a non-empty text"),
    (
        "simulate {cfg}/suspensions/passive.yaml {cfg}/suspensions/passive.yaml",
        2,
        "passive.yaml' is not allowed: must be given once",
    ),
    ("simulate --preset passive --preset passive", 2, "suspension = 'preset:passive' is not allowed: must be given"),
    ("simulate car_b_yes.yaml", 2, "car_b_yes.yaml:3: inerter.b = yes is the boolean true in YAML 1.1"),
    ("simulate car_approx_only.yaml", 2, "car_approx_only.yaml:4: inerter.network = ['approximation'] is not allowed"),
    ("synthesize --file {cfg}/suspensions/integer_isd.yaml --cells 3", 2, "--cells 3 conflicts with the suspension"),
    ("synthesize --file {cfg}/suspensions/integer_isd.yaml --method matsuda", 2, "--method matsuda conflicts with"),
    ("synthesize --file car_cells25.yaml", 2, "car_cells25.yaml:29: inerter.network.approximation.cells = 2.5"),
    ("emulation check car_cells25.yaml --delay 0", 2, "car_cells25.yaml:29: inerter.network.approximation.cells"),
    ("simulate --preset nope", 2, "argument --preset: invalid choice: 'nope'"),
    ("simulate --preset passive --speeds 1e300", 2, "argument --speeds: '1e300'"),
    ("simulate --preset passive --speeds 1e-300", 2, "argument --speeds: '1e-300'"),
    ("simulate --preset passive --speeds -1", 2, "argument --speeds: '-1'"),
    ("simulate --preset passive --speeds nan", 2, "argument --speeds: 'nan'"),
    ("simulate --preset passive --speeds inf", 2, "argument --speeds: 'inf'"),
    ("simulate --preset passive --speeds 10,,20", 2, "argument --speeds: '10,,20' has an empty item"),
    ("simulate --preset passive --speeds 10,", 2, "argument --speeds: '10,' has an empty item"),
    ("simulate --preset passive --speeds fast", 2, "'fast' is not a comma-separated list of speeds"),
    ("simulate --preset passive --speeds ''", 2, "argument --speeds: ''"),
    ("simulate --preset passive --speeds 10,10", 2, "a speed is given twice"),
    ("simulate --preset passive --road-class Z", 2, "'Z' is not an ISO 8608 class"),
    ("simulate --preset passive --bump-height 1e300", 2, "argument --bump-height: '1e300' must be a number in"),
    ("simulate --preset passive --bump-height 1e-300", 2, "argument --bump-height: '1e-300'"),
    ("simulate --preset passive --bump-height -1", 2, "argument --bump-height: '-1'"),
    ("simulate --preset passive --bump-length 1e-300", 2, "argument --bump-length: '1e-300'"),
    ("simulate --preset passive --bump-length 1e300", 2, "argument --bump-length: '1e300'"),
    ("simulate --preset passive --bump-length nan", 2, "argument --bump-length: 'nan'"),
    ("simulate --preset passive --bump-speed inf", 2, "argument --bump-speed: 'inf'"),
    ("simulate --preset passive --bump-speed 0", 2, "argument --bump-speed: '0'"),
    ("simulate --preset passive --out dir", 2, "--out dir: is a folder"),
    ("simulate --preset passive --out file.txt/out.json", 2, "--out file.txt/out.json: file.txt is a file, not a"),
    ("simulate --preset passive --out file.txt/a/out.json", 2, "--out file.txt/a/out.json: file.txt is a file, not"),
    ("simulate --preset passive --out missing/out.json", 2, "--out missing/out.json"),
    # /proc and /sys pass access(W_OK) for root but take no new file
    ("simulate --preset passive --out /proc/r.json", 2, "--out /proc/r.json: folder /proc is not writable"),
    ("simulate --preset passive --bogus", 2, "fosusp simulate: error: unrecognized arguments: --bogus"),
    ("bag info x.mcap --bogus", 2, "fosusp bag info: error: unrecognized arguments: --bogus"),
    # ------------------------------------------------------------------ approximate
    ("approximate", 2, "give exactly one input"),
    ("approximate C:1e300^0.82", 2, "capacitance = 1e+300 is not allowed: must be in 1e-12 .. 1e+12 F"),
    ("approximate C:1e-300^0.82", 2, "capacitance = 1e-300 is not allowed"),
    ("approximate L:1e300^0.88", 2, "inductance = 1e+300 is not allowed"),
    ("approximate C:-1^0.82", 2, "C at column 1"),
    ("approximate C:0.08^2.5", 2, "order = 2.5 is not allowed"),
    ("approximate C:0.08^0", 2, "C at column 1"),
    ("approximate R:4.7", 2, "ELEMENT = 'R:4.7' is not allowed"),
    # an integer order needs no approximation; an order above 1 is refused as synthesize refuses it
    ("approximate C:0.08^1.0", 2, "order 1 is an ordinary capacitor (admittance C s), which needs no approximation"),
    ("approximate L:0.28^1", 2, "order 1 is an ordinary inductor"),
    ("approximate C:0.08^1.5", 2, "network Ca is not passive [order_above_one]: Ca (fractional capacitor, order 1.5)"),
    ("approximate --mu -1.2", 2, "network Lb is not passive [order_above_one]: Lb (fractional inductor, order 1.2)"),
    ("approximate C:abc", 2, "'abc' is not allowed: must be a number (the value of C)"),
    ("approximate C:0.08^0.82 --wb 1e-9 --wh 1e9 --cells 50", 2, "--cells = '50' is not allowed"),
    ("approximate C:0.08^0.82 --cells 1e300", 2, "--cells = '1e300' is not allowed"),
    ("approximate C:0.08^0.82 --cells -1", 2, "--cells = '-1' is not allowed"),
    ("approximate C:0.08^0.82 --cells 2.5", 2, "--cells = '2.5' is not allowed"),
    ("approximate C:0.08^0.82 --cells two", 2, "--cells = 'two' is not allowed"),
    ("approximate C:0.08^0.82 --wb 1e-300", 2, "--wb = '1e-300' is not allowed: must be in 1e-09 .. 1e+09 rad/s"),
    ("approximate C:0.08^0.82 --wh 1e300", 2, "--wh = '1e300' is not allowed"),
    ("approximate C:0.08^0.82 --wb nan", 2, "--wb = 'nan' is not allowed"),
    ("approximate C:0.08^0.82 --wh inf", 2, "--wh = 'inf' is not allowed"),
    ("approximate C:0.08^0.82 --wb -1", 2, "--wb = '-1' is not allowed"),
    ("approximate C:0.08^0.82 --wb 10 --wh 1", 2, "--wb 10 / --wh 1 is not allowed"),
    # A band narrower than a decade: s^mu nearly a constant there, realised by parts of 1e21 F.
    ("synthesize Ca:0.08^0.82 --wb 1 --wh 1.0000001", 2, "--wb 1 / --wh 1.0000001 is not allowed: need wh >= 10 x wb"),
    ("approximate C:0.08^0.82 --method bogus", 2, "--method = 'bogus' is not allowed"),
    ("approximate C:0.08^0.82 --method refined --b -1", 2, "--b = '-1' is not allowed"),
    ("approximate C:0.08^0.82 --method refined --d nan", 2, "--d = 'nan' is not allowed"),
    ("approximate C:0.08^0.82 --series E7", 2, "--series = 'E7' is not allowed"),
    ("approximate --mu 1", 2, "--mu = '1' is not allowed"),
    ("approximate --mu 2.5", 2, "--mu = '2.5' is not allowed"),
    ("approximate --mu nan", 2, "--mu = 'nan' is not allowed"),
    ("approximate --mu 0.5 --gain inf", 2, "--gain = 'inf' is not allowed"),
    ("approximate --mu 0.5 --gain -1", 2, "--gain = '-1' is not allowed"),
    ("approximate --mu 0.5 --gain 1e300", 2, "--gain = '1e300' is not allowed"),
    ("approximate C:0.08^0.82 --mu 0.5", 2, "give exactly one input"),
    ("approximate C:0.08^0.82 --netlist dir", 2, "--netlist dir: is a folder"),
    ("approximate C:0.08^0.82 --netlist file.txt/x.cir", 2, "--netlist file.txt/x.cir: file.txt is a file, not a"),
    ("approximate C:0.08^0.82 --netlist missing/x.cir", 2, "--netlist missing/x.cir: folder missing does not exist"),
    ("approximate C:0.08^0.82 --report file.txt/r", 2, "--report file.txt/r: file.txt is a file"),
    ("approximate C:0.08^0.82 --report file.txt", 2, "file.txt: exists and is not a folder"),
    ("approximate C:0.08^0.82 --report full", 2, "full: exists and holds files"),
    # ------------------------------------------------------------------ synthesize
    ("synthesize", 2, "give exactly one input"),
    ("synthesize R:1 --num 1 --den 1", 2, "give exactly one input"),
    ("synthesize R1:", 2, "must be a number (the value of R1)"),
    ("synthesize R1:-1", 2, "R1 at column 1 resistance = -1.0 is not allowed"),
    ("synthesize R1:1e300", 2, "R1 at column 1 resistance = 1e+300 is not allowed"),
    ("synthesize 'R1:4.7 +'", 2, "network string"),
    ("synthesize '(R1:4.7'", 2, "network string"),
    ("synthesize Q:1", 2, "column 1 = 'Q' is not allowed"),
    (
        "synthesize '(Ca:0.08^0.82 || R3:246.86) + (R1:4.69 || (R2:0.15 + Lb:0.28^0.88))'"
        " --wb 1e-9 --wh 1e9 --cells 50",
        2,
        "--cells = '50' is not allowed",
    ),
    ("synthesize C:0.08^0.82 --wb 1e-300 --wh 1e300", 2, "--wb = '1e-300' is not allowed"),
    ("synthesize --num 1 2 --den nan 1", 2, "--den coefficient = 'nan' is not allowed"),
    ("synthesize --num inf --den 1", 2, "--num coefficient = 'inf' is not allowed"),
    ("synthesize --num 1 2", 2, "--num and --den go together"),
    ("synthesize --num 1 --den 1 --kind bogus", 2, "--kind = 'bogus' is not allowed"),
    ("synthesize --num -1 1 --den 1 1", 2, "is not passive [not_positive_real]"),
    ("synthesize --file missing.yaml", 2, "missing.yaml: cannot read: no such file"),
    ("synthesize --file bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("synthesize --file dir", 2, "dir: cannot read: is a folder"),
    ("synthesize --file empty.yaml", 2, "empty.yaml"),
    ("synthesize --file net_dup.yaml", 2, "net_dup.yaml:2: duplicate key 'network'"),
    ("synthesize --file net_huge.yaml", 2, "1e+300 is not allowed"),
    ("synthesize --file net_neg.yaml", 2, "-4.69 is not allowed"),
    ("synthesize --file net_order.yaml", 2, "2.5 is not allowed"),
    ("synthesize --file net_unknown.yaml", 2, "net_unknown.yaml"),
    ("synthesize --file dup.yaml", 2, "dup.yaml:2: duplicate key 'ms'"),
    ("synthesize R1:4.7 --prefer bogus", 2, "realisation = 'bogus' is not allowed"),
    ("synthesize R1:4.7 --netlist dir", 2, "--netlist dir: is a folder"),
    ("synthesize R1:4.7 --netlist file.txt/x.cir", 2, "--netlist file.txt/x.cir: file.txt is a file, not a folder"),
    ("synthesize R1:4.7 --netlist file.txt/a/x.cir", 2, "--netlist file.txt/a/x.cir: file.txt is a file, not"),
    ("synthesize R1:4.7 --netlist missing/x.cir", 2, "--netlist missing/x.cir: folder missing does not exist"),
    ("synthesize R1:4.7 --report file.txt/r", 2, "--report file.txt/r: file.txt is a file"),
    ("synthesize R1:4.7 --netlist /proc/n.cir", 2, "--netlist /proc/n.cir: folder /proc is not writable"),
    # every output is checked before any is written: no report is left behind a netlist that fails
    ("synthesize --file {cfg}/suspensions/fo_isd.yaml --netlist /proc/n.cir --report rep", 2, "folder /proc is not"),
    ("synthesize --file {cfg}/suspensions/fo_isd.yaml --report /proc/rep --netlist n.cir", 2, "--report /proc/rep"),
    # ------------------------------------------------------------------ sweep / optimize / tolerance
    ("sweep missing.yaml", 2, "missing.yaml: cannot read: no such file"),
    ("sweep bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("sweep dir", 2, "dir: cannot read: is a folder"),
    ("sweep empty.yaml", 2, "empty.yaml"),
    ("sweep study_dup.yaml", 2, "study_dup.yaml:7: duplicate key 'name'"),
    ("sweep study_unknown.yaml", 2, "unknown key 'colour' in study"),
    ("sweep study_k_huge.yaml", 2, "study_k_huge.yaml"),
    ("sweep study_k_nan.yaml", 2, "study_k_nan.yaml:5: parameters.k (lo, hi) = (nan, 80000.0) is not allowed"),
    ("sweep study_num0.yaml", 2, "study_num0.yaml:5: parameters.k.num = 0 is not allowed"),
    ("sweep study_speed.yaml", 2, "study_speed.yaml:3: road.speed = 1e+300 is not allowed"),
    ("sweep study_points.yaml", 2, "points = 100000000 is not allowed: must be <= 1,000,000; this study has"),
    ("sweep study_base.yaml", 2, "study_base.yaml:2: base = 'missing.yaml' is not allowed: must be a readable"),
    # a base file's bad value at its own line, a base mapping's under base.
    ("sweep study_base_bad.yaml", 2, "car_k_neg.yaml:4: k (spring stiffness) = -1.0 is not allowed: must be a fin"),
    ("sweep study_base_map.yaml", 2, "study_base_map.yaml:2: base.ms (sprung mass) = -3.0 is not allowed"),
    ("sweep study.yaml --scheduler bogus", 2, "scheduler = 'bogus' is not allowed"),
    ("sweep study.yaml --executor dask --scheduler bogus", 2, "scheduler = 'bogus' is not allowed"),
    ("sweep study.yaml --executor inprocess --scheduler tcp://127.0.0.1:1", 2, "--scheduler/--dask-local need"),
    ("sweep study.yaml --scheduler tcp://127.0.0.1:1 --dask-local 2", 2, "exclude each other"),
    ("sweep study.yaml --executor bogus", 2, "argument --executor: invalid choice: 'bogus'"),
    ("sweep study.yaml --out file.txt", 2, "--out file.txt: is a file"),
    ("sweep study.yaml --out file.txt/out", 2, "--out file.txt/out: file.txt is a file"),
    ("sweep study.yaml --out /proc/x", 2, "fosusp sweep: --out /proc/x: folder /proc is not writable"),
    ("sweep study.yaml --out /sys/x", 2, "fosusp sweep: --out /sys/x: folder /sys is not writable"),
    ("sweep study.yaml --workers -1", 2, "--workers = -1 is not allowed"),
    ("sweep study.yaml --workers 0", 2, "--workers = 0 is not allowed"),
    ("sweep study.yaml --workers many", 2, "argument --workers: invalid int value: 'many'"),
    ("sweep study.yaml --executor inprocess --workers 2", 2, "--workers is for the process pool"),
    ("sweep study.yaml --chunk-size 0", 2, "--chunk-size = 0 is not allowed"),
    ("sweep study.yaml --dask-local -1", 2, "--dask-local = -1 is not allowed"),
    ("sweep study.yaml --format xlsx", 2, "argument --format: invalid choice: 'xlsx'"),
    ("optimize missing.yaml", 2, "missing.yaml: cannot read"),
    ("optimize bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("optimize study_dup.yaml", 2, "duplicate key 'name'"),
    ("optimize study_range.yaml --out file.txt", 2, "--out file.txt: is a file"),
    ("optimize study_range.yaml --out file.txt/x", 2, "--out file.txt/x: file.txt is a file"),
    ("optimize study_range.yaml --out /proc/x", 2, "fosusp optimize: --out /proc/x: folder /proc is not writable"),
    ("optimize study_range.yaml --popsize 0", 2, "optimize: --popsize 0 is not allowed: must be an integer >= 2"),
    ("optimize study_range.yaml --maxiter -1", 2, "optimize: --maxiter -1 is not allowed: must be an integer >= 1"),
    ("optimize study_range.yaml --divisions 0", 2, "optimize: --divisions 0 is not allowed: must be an integer >= 1"),
    ("optimize study_opt.yaml", 2, "study_opt.yaml:7: optimize.popsize = 1 is not allowed: must be an integer >= 2"),
    ("optimize study_obj_twice.yaml", 2, "study_obj_twice.yaml:7: optimize.objectives = ['body_acc_rms', 'body_acc"),
    # a range's num is a sweep's grid: the optimiser would never look at it
    ("optimize study.yaml", 2, "study.yaml:5: unknown key 'num' in parameters.k: allowed keys are hi, lo, scale"),
    ("tolerance study_no_tol.yaml", 2, "study_no_tol.yaml:5: parameters.k.tol = null is not allowed: must be given"),
    ("optimize study_range.yaml --seed x", 2, "argument --seed: invalid int value: 'x'"),
    ("sweep {cfg}/studies/tolerance_1pct.yaml --sobol 64", 2, "fosusp sweep: --sobol is an option of fosusp tolerance"),
    ("tolerance missing.yaml", 2, "missing.yaml: cannot read"),
    ("tolerance bin.dat", 2, "bin.dat:1: not UTF-8"),
    # what was given, what a tolerance study takes, and where a grid belongs
    ("tolerance study.yaml", 2, "parameters.k = 'grid 12000..80000, 2 points' is not allowed: must be a random draw"),
    ("tolerance {cfg}/studies/tolerance_1pct.yaml --samples 0", 2, "--samples = 0 is not allowed"),
    ("tolerance {cfg}/studies/tolerance_1pct.yaml --sobol 3", 2, "--sobol = 3 is not allowed"),
    ("tolerance {cfg}/studies/tolerance_1pct.yaml --out file.txt/x", 2, "--out file.txt/x: file.txt is a file"),
    ("tolerance {cfg}/studies/tolerance_1pct.yaml --out /proc/x", 2, "--out /proc/x: folder /proc is not writable"),
    ("tolerance {cfg}/studies/tolerance_1pct.yaml --workers 0", 2, "--workers = 0 is not allowed"),
    # ------------------------------------------------------------------ bag
    ("bag", 2, "the following arguments are required: ACTION"),
    ("bag info missing", 2, "missing: no such file or folder"),
    ("bag info bin.dat", 2, "bin.dat: not a bag"),
    ("bag info dir", 2, "dir: not a bag"),
    ("bag info file.txt", 2, "file.txt: not a bag"),
    ("bag info empty.yaml", 2, "empty.yaml: not a bag"),
    ("bag recover missing", 2, "missing: no such file or folder"),
    ("bag recover dir", 2, "dir: not a bag"),
    ("bag recover bin.dat", 2, "bin.dat: not an MCAP file"),
    ("bag recover {bag} --out full", 2, "--out full: exists already"),
    ("bag export missing --out o", 2, "missing: no such file or folder"),
    ("bag export bin.dat --out o", 2, "bin.dat: not a bag"),
    ("bag export dir --out o", 2, "dir: not a bag"),
    ("bag export {bag}", 2, "the following arguments are required: --out"),
    ("bag export {bag} --out full", 2, "--out full: exists and is not an empty folder"),
    ("bag export {bag} --out file.txt", 2, "--out file.txt: exists"),
    ("bag export {bag} --out file.txt/x", 2, "--out file.txt/x: file.txt is a file, not a folder"),
    ("bag export {bag} --out file.txt/a/b", 2, "--out file.txt/a/b: file.txt is a file, not a folder"),
    ("bag export {bag} --out missing/o", 2, "--out missing/o: folder missing does not exist"),
    ("bag export {bag} --out o --topic /no/such", 2, "no topic '/no/such'"),
    ("bag export {bag} --out o --format xlsx", 2, "argument --format: invalid choice: 'xlsx'"),
    # ------------------------------------------------------------------ replay
    ("replay missing", 2, "missing: no such file or folder"),
    ("replay bin.dat", 2, "bin.dat: not a bag"),
    ("replay dir", 2, "dir: not a bag"),
    ("replay {bag} --discard -1", 2, "argument --discard: '-1'"),
    ("replay {bag} --discard nan", 2, "argument --discard: 'nan'"),
    ("replay {bag} --discard 1e300", 2, "discard = (1e+300, 1e+300) is not allowed"),
    ("replay {bag} --discard 4,4", 2, "discard = (4.0, 4.0) is not allowed"),
    ("replay {bag} --topic /no/such", 2, "no topic '/no/such'"),
    ("replay {bag} --rate 2", 2, "--rate only goes with --publish"),
    ("replay {bag} --publish --rate 0", 2, "--rate 0 is not allowed"),
    ("replay {bag} --publish --rate 1e300", 2, "--rate 1e300 is not allowed"),
    ("replay {bag} --publish --rate nan", 2, "--rate nan is not allowed"),
    ("replay {bag} --publish --timing foo", 2, "--timing 'foo' is not allowed"),
    ("replay {bag} --publish --wait -1", 2, "--wait -1 is not allowed"),
    ("replay dir --publish", 2, "dir: not a bag"),
    # ------------------------------------------------------------------ validate
    ("validate missing", 2, "missing: no such file or folder"),
    ("validate bin.dat", 2, "bin.dat: not a bag"),
    ("validate dir", 2, "dir: not a bag"),
    ("validate {bag} --discard abc", 2, "'abc' is not a number of seconds"),
    ("validate {bag} --discard 4,4 --suspension preset:passive", 2, "discard = (4.0, 4.0) is not allowed"),
    ("validate {bag} --coherence 2", 2, "--coherence = 2.0 is not allowed: must be 0 .. 1"),
    ("validate {bag} --coherence nan", 2, "--coherence = nan is not allowed"),
    ("validate {bag} --suspension missing.yaml", 2, "missing.yaml: cannot read"),
    ("validate {bag} --suspension car_k_huge.yaml", 2, "k (spring stiffness) = 1e+300 is not allowed"),
    ("validate {bag} --suspension dup.yaml", 2, "duplicate key 'ms'"),
    ("validate {bag} --suspension preset:nope", 2, "preset = 'nope' is not allowed"),
    ("validate {bag} --plot file.txt/x", 2, "--plot file.txt/x: file.txt is a file"),
    # ------------------------------------------------------------------ report
    ("report missing", 2, "missing: no such campaign folder"),
    ("report dir", 2, "dir: no campaign.json"),
    ("report bin.dat", 2, "bin.dat: not a folder"),
    ("report file.txt", 2, "file.txt: not a folder"),
    ("report {bag} --out file.txt", 2, "file.txt: exists and is not a folder"),
    ("report {bag} --out full", 2, "full: exists and holds files"),
    # ------------------------------------------------------------------ identify
    ("identify missing", 2, "missing: no such file or folder"),
    ("identify bin.dat", 2, "bin.dat: not a bag"),
    ("identify dir", 2, "dir: not a bag"),
    ("identify {bag} missing", 2, "missing: no such file or folder"),
    ("identify {bag} --band 10,1", 2, "argument --band: '10,1'"),
    ("identify {bag} --band 0,1e300", 2, "argument --band"),
    ("identify {bag} --ms -1", 2, "--ms = -1.0 is not allowed"),
    ("identify {bag} --ms nan", 2, "--ms = nan is not allowed"),
    ("identify {bag} --loop-delay -1", 2, "--loop-delay = -1.0 is not allowed"),
    ("identify {bag} --model bogus", 2, "argument --model: invalid choice: 'bogus'"),
    ("identify {bag} --form bogus", 2, "argument --form: invalid choice: 'bogus'"),
    ("identify {bag} --suspension car_ms_tiny.yaml", 2, "ms (sprung mass) = 1e-09 is not allowed"),
    ("identify {bag} --report file.txt/r", 2, "--report file.txt/r: file.txt is a file"),
    ("identify {bag} --suspension preset:fo_isd --fix R1=-3", 2, "--fix R1 = -3.0 is not allowed: must be > 0 ohm"),
    ("identify {bag} --suspension preset:fo_isd --fix alpha=2", 2, "--fix alpha = 2.0 is not allowed: must be 0.02 .."),
    ("identify {bag} --suspension preset:fo_isd --fix k,c,b,R1,R2,R3,Ca,Lb,alpha,beta", 2, "nothing is left to fit"),
    ("identify {bag} --fix R1=nan", 2, "argument --fix: 'R1=nan': VALUE must be a finite number"),
    # ------------------------------------------------------------------ emulation check
    ("emulation check --preset fo_isd", 2, "--delay SECONDS is required"),
    ("emulation check --preset fo_isd --delay 0.001 --plot m.txt", 2, "--plot m.txt: the figure is a PNG"),
    ("emulation check --preset fo_isd --delay -1", 2, "--delay = '-1' is not allowed"),
    ("emulation check --preset fo_isd --delay nan", 2, "--delay = 'nan' is not allowed"),
    ("emulation check --preset fo_isd --delay 1e300", 2, "delay = 1e+300 is not allowed"),
    ("emulation check --preset fo_isd --delay 0 --band 20,0.5", 2, "--band = '20,0.5' is not allowed"),
    ("emulation check --preset fo_isd --delay 0 --band 1e-300,1e300", 2, "--band = '1e-300,1e300' is not allowed"),
    ("emulation check --preset fo_isd --delay 0 --rate 0", 2, "--rate = '0' is not allowed"),
    ("emulation check --preset fo_isd --delay 0 --rate 1e300", 2, "--rate = '1e300' is not allowed"),
    ("emulation check --preset fo_isd --delay 0 --rate 1e-300", 2, "--rate = '1e-300' is not allowed"),
    ("emulation check --preset fo_isd --delay 0 --drive-bandwidth -1", 2, "--drive-bandwidth = '-1'"),
    ("emulation check --preset fo_isd --delay 0 --drive-bandwidth 1e300", 2, "--drive-bandwidth = '1e300'"),
    ("emulation check --preset fo_isd --delay 0 --plot file.txt/x.png", 2, "--plot file.txt/x.png: file.txt is a file"),
    ("emulation check --preset fo_isd --delay 0 --plot file.txt/a/x.png", 2, "file.txt is a file, not a folder"),
    ("emulation check --preset fo_isd --delay 0 --plot missing/x.png", 2, "folder missing does not exist"),
    ("emulation check --preset fo_isd --delay 0 --plot dir", 2, "--plot dir: is a folder"),
    ("emulation check --preset nope --delay 0", 2, "--preset = 'nope' is not allowed"),
    ("emulation check missing.yaml --delay 0", 2, "missing.yaml: cannot read"),
    ("emulation check bin.dat --delay 0", 2, "bin.dat:1: not UTF-8"),
    ("emulation check dup.yaml --delay 0", 2, "dup.yaml:2: duplicate key 'ms'"),
    ("emulation check car_k_huge.yaml --delay 0", 2, "k (spring stiffness) = 1e+300 is not allowed"),
    ("emulation check car_cells50.yaml --delay 0", 2, "cells = 50 is not allowed"),
    # ------------------------------------------------------------------ campaign run
    ("campaign", 2, "the following arguments are required: ACTION"),
    ("campaign run missing.yaml", 2, "missing.yaml: cannot read: no such file"),
    ("campaign run bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("campaign run dir", 2, "dir: cannot read: is a folder"),
    ("campaign run empty.yaml", 2, "empty.yaml"),
    ("campaign run camp_dup.yaml --out c", 2, "camp_dup.yaml:8: duplicate key 'speeds'"),
    ("campaign run camp_speed.yaml --out c", 2, "camp_speed.yaml"),
    ("campaign run camp_speed0.yaml --out c", 2, "speeds[0] = 0 is not allowed"),
    ("campaign run camp_reps.yaml --out c", 2, "repetitions = -1 is not allowed"),
    ("campaign run camp_susp.yaml --out c", 2, "unknown suspension a: no file"),
    ("campaign run camp_duration.yaml --out c", 2, "camp_duration.yaml"),
    ("campaign run camp_unknown.yaml --out c", 2, "camp_unknown.yaml:8: unknown key 'colour'"),
    ("campaign run camp_typo.yaml --out c", 2, "camp_typo.yaml:7: unknown key 'repetitons' (did you mean repetit"),
    ("campaign run camp.yaml --out file.txt", 2, "file.txt: exists and is not a folder"),
    ("campaign run camp.yaml --out file.txt/out", 2, "--out file.txt/out: file.txt is a file"),
    ("campaign run camp.yaml --out full", 2, "full: exists and holds files"),
    ("campaign run camp.yaml --out c --config missing.yaml", 2, "fosusp campaign: --config missing.yaml: cannot read"),
    ("campaign run camp.yaml --out c --config bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("campaign run camp.yaml --out c --config bench_dup.yaml", 2, "duplicate key 'mode'"),
    ("campaign run camp.yaml --out c --config bench_rate.yaml", 2, "bench_rate.yaml:2: rate_hz = 1e+300 is not"),
    ("campaign run camp.yaml --out c --config bench_stroke.yaml", 2, "bench_stroke.yaml:4: nodes.actuator.limits"),
    # ------------------------------------------------------------------ up
    ("up", 2, "choose the bench"),
    ("up --sim --hw", 2, "argument --hw: not allowed with argument --sim"),
    ("up --sim --mode bogus", 2, "argument --mode: invalid choice: 'bogus'"),
    ("up --sim --executor bogus", 2, "argument --executor: invalid choice: 'bogus'"),
    ("up --sim --config missing.yaml", 2, "fosusp up: --config missing.yaml: cannot read: no such file"),
    ("up --sim --config bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("up --sim --config dir", 2, "dir: cannot read: is a folder"),
    ("up --sim --config bench_dup.yaml", 2, "bench_dup.yaml:2: duplicate key 'mode'"),
    ("up --sim --config bench_unknown.yaml", 2, "unknown key 'colour'"),
    ("up --sim --config bench_rate.yaml", 2, "bench_rate.yaml:2: rate_hz = 1e+300 is not allowed: must be 100 .."),
    ("up --sim --config bench_rate_int.yaml", 2, "bench_rate_int.yaml:1: rate_hz = 50.0 is not allowed: must be 100"),
    ("up --sim --config bench_stroke.yaml", 2, "bench_stroke.yaml:4: nodes.actuator.limits.stroke = 5.0 is not"),
    ("up --sim --config bench_param.yaml", 2, "bench_param.yaml:4: unknown key nodes.sim_rig.sensors.acel_noise"),
    ("up --sim --config bench_cells.yaml", 2, "bench_cells.yaml:2: oustaloup.cells = 1000 is not allowed: must be"),
    ("up --sim --config bench_band.yaml", 2, "bench_band.yaml:2: oustaloup.band_low = nan is not allowed"),
    ("up --sim --config bench_mode.yaml", 2, "bench_mode.yaml:3: nodes.circuit_model.mode = 'bogus' is not allowed"),
    ("up --sim --config bench_seed.yaml", 2, "bench_seed.yaml:4: nodes.sim_rig.sensors.seed = -1 is not allowed"),
    ("up --sim --config bench_delay.yaml", 2, "bench_delay.yaml:4: nodes.sim_rig.drive.delay = 1e+300 is not allowed"),
    ("up --sim --config bench_preset.yaml", 2, "preset = 'nope' is not allowed"),
    ("up --sim --config bench_cdaq_delay.yaml", 2, "emulating FO-ISD (preset:fo_isd) is refused: loop delay 150.0 ms"),
    ("up --sim --config bench_own_rate.yaml", 2, "bench_own_rate.yaml:3: nodes.actuator.rate_hz = 250.0 is not all"),
    ("up --sim --config bench_unsafe_yes.yaml", 2, "play_unsafe_emulation = 'yes' is not allowed: must be true or"),
    ("up --hw --config bench_rate.yaml", 2, "bench_rate.yaml:2: rate_hz = 1e+300 is not allowed"),
    ("up --sim --run missing.yaml", 2, "fosusp up: --run missing.yaml: cannot read: no such file"),
    ("up --sim --run bin.dat", 2, "bin.dat:1: not UTF-8"),
    ("up --sim --run run_dup.yaml", 2, "run_dup.yaml:2: duplicate key 'road'"),
    ("up --sim --run run_speed.yaml", 2, "run_speed.yaml:1: road.speed = 1e+300 is not allowed: must be a finite"),
    ("up --sim --run run_unknown.yaml", 2, "unknown key 'colour' in run spec"),
    ("up --sim --run run_typo.yaml", 2, "run_typo.yaml:2: unknown key 'ramp_inn' in run spec (did you mean ramp_in?)"),
    ("up --sim --run run_typo_road.yaml", 2, "run_typo_road.yaml:6: unknown key 'seeed' in the iso8608 road (did"),
    ("up --sim --run run_speed0.yaml", 2, "run_speed0.yaml:1: road.speed = 0 is not allowed: must be a finite n"),
    ("up --sim --run-dir file.txt/x", 2, "--run-dir file.txt/x: file.txt is a file"),
    # the run as the actuator plans it, before a process starts: road, ramps, limits
    ("up --sim --run run_short.yaml", 2, "run_short.yaml:1: road.duration = 1.0 (a 1 s road): the run cannot be"),
    ("up --sim --run run_ramps.yaml", 2, "together <= 4 s (ramp_in: run_ramps.yaml:2, ramp_out: run_ramps.yaml:3)"),
    ("up --sim --run run_csv.yaml", 2, "--run run_csv.yaml:1: road.path = '"),
    ("up --sim --run run_bump.yaml", 2, "run_bump.yaml:1: the run breaks the actuator's limits (limits.stroke = 0.1"),
    ("up --sim --run run_ms.yaml", 2, "Hz (the time column is in seconds: this looks like milliseconds)"),
    ("up --sim --run run_nan.yaml", 2, "drive_nan.csv:102: displacement = nan is not allowed: must be finite"),
    ("up --sim --run run_gap.yaml", 2, "drive_gap.csv:2002: time step [s] = 0.002 is not allowed: must be 1 / fs ="),
    ("up --sim --run run_rate.yaml", 2, "road.path sample rate [Hz] = 500.0 is not allowed: must be the bench rate"),
    ("up --sim --run run_mm.yaml", 2, "nothing was sent (a drive's displacement is in metres: this looks like mil"),
    ("up --sim --run run_band.yaml", 2, "--run run_band.yaml:2: band_limit: band limit f_max = 900.0 is not allowed"),
    ("up --sim --run run_ok.yaml --config bench_slow.yaml", 2, "(limits.velocity = 0.001 m/s: bench_slow.yaml:4)"),
    ("up --sim --config bench_slow_stop.yaml", 2, "bench_slow_stop.yaml:4: the actuator's limits: actuator limit"),
    ("up --hw --bench {cfg}/bench_cdaq9188.yaml --run run_bump.yaml", 2, "breaks the actuator's limits (bench file"),
    ("up --hw --bench missing.yaml --run run_ok.yaml", 2, "fosusp up: [bench-file] bench file missing.yaml: cannot be"),
    ("up --sim --suspension preset:nope", 2, "--suspension preset:nope: preset = 'nope' is not allowed: must be"),
    ("up --sim --suspension missing.yaml", 2, "fosusp up: --suspension missing.yaml: cannot read: no such file"),
    ("up --sim --suspension car_k_neg.yaml", 2, "fosusp up: --suspension car_k_neg.yaml:4: k (spring stiffness) = -1"),
    ("up --sim --run run_ok.yaml --run-id ../evil", 2, "--run-id: run id '../evil' must be a plain name"),
    ("up --sim --run run_ok.yaml --run-dir held --run-id s1", 2, "--run-id s1: held/bags/s1 holds a run already"),
    ("up --sim --emulate", 2, "--emulate is for the lab's graph (--hw)"),
    ("up --sim --bench {cfg}/bench_cdaq9188.yaml", 2, "it goes with --hw, not --sim"),
    ("up --hw --mode realtime", 2, "--mode realtime is the simulated rig's pacing"),
    # ------------------------------------------------------------------ demo
    ("demo --duration 1", 2, "--duration 1 is not allowed: must be 4 .. 600 s"),
    ("demo --duration 1e300", 2, "--duration 1e+300 is not allowed"),
    ("demo --duration 1e-300", 2, "--duration 1e-300 is not allowed"),
    ("demo --duration nan", 2, "--duration nan is not allowed"),
    ("demo --duration -1", 2, "--duration -1 is not allowed"),
    ("demo --duration ten", 2, "argument --duration: invalid float value: 'ten'"),
    ("demo --out file.txt", 2, "file.txt: exists and is not a folder"),
    ("demo --out file.txt/x", 2, "--out file.txt/x: file.txt is a file"),
    ("demo --out full", 2, "full: exists and holds files"),
    # ------------------------------------------------------------------ the front end
    ("", 2, "the following arguments are required: COMMAND"),
    ("bogus", 2, "argument COMMAND: invalid choice: 'bogus'"),
    ("emulation", 2, "the following arguments are required: ACTION"),
]


def _no_graph(*_: object) -> None:
    raise AssertionError("a bench graph was started")


def _inputs(folder: Path) -> None:
    for name, content in INPUTS.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    (folder / "dir").mkdir()


def _snapshot(*folders: Path) -> dict[str, tuple[int, int]]:
    """Every path under ``folders`` with its size and modification time [ns]."""
    out: dict[str, tuple[int, int]] = {}
    for folder in folders:
        for p in sorted(folder.rglob("*")):
            st = p.lstat()
            out[str(p)] = (st.st_size if p.is_file() else -1, st.st_mtime_ns)
    return out


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bad_inputs") / "run_a"
    make_bag(path)
    return path


def test_the_table_is_large_and_has_no_duplicate_rows() -> None:
    argvs = [argv for argv, _, _ in CASES]
    assert len(CASES) >= 150
    assert len(set(argvs)) == len(argvs), [a for a in argvs if argvs.count(a) > 1]


@pytest.mark.parametrize(("argv", "code", "text"), CASES, ids=[c[0] or "(nothing)" for c in CASES])
def test_bad_input_is_one_clear_line_and_writes_nothing(
    argv: str,
    code: int,
    text: str,
    bag: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    _inputs(tmp_path)
    monkeypatch.chdir(tmp_path)
    for cls in (Graph, BenchSession):  # every refusal comes before a node starts
        monkeypatch.setattr(cls, "start", _no_graph)
    args = shlex.split(argv.format(bag=bag, cfg=CFG))
    before = _snapshot(tmp_path, bag.parent)
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            rc = main(args)
        except SystemExit as stop:  # argparse
            rc = stop.code if isinstance(stop.code, int) else 2
    _, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert rc == code, (rc, err)
    assert "Traceback" not in err and "Warning" not in err, err
    assert 1 <= len(lines) <= 2, err
    assert text in err, err
    runtime = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert not runtime, runtime
    assert _snapshot(tmp_path, bag.parent) == before
