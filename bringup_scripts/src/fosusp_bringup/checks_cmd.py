"""``fosusp test`` and ``fosusp bench``: the project's checks, as CI runs them."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Protocol

from fosusp_bringup import project_root


class CommandModule(Protocol):
    """What a sub-command module provides to the CLI."""

    def register(self, sub: Any) -> None: ...


def register(sub: Any) -> None:
    p = sub.add_parser(
        "test",
        help="run the checks: ruff (lint, format), mypy --strict on the three packages, then pytest (the CI command)",
        description="Run ruff's lint and format check on the whole project, mypy --strict on fosusp_core, "
        "bench_nodes and fosusp_bringup, and the pytest "
        "suite under tests/ (benchmarks excluded: see `fosusp bench`): first in parallel, then the "
        "tests marked `solo` (wall-clock bounds) one at a time. Extra arguments go to pytest.",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=2,
        metavar="N",
        help="pytest processes for the parallel phase (default 2, at most the CPU count; 1 runs "
        "everything in one process)",
    )
    p.add_argument("pytest_args", nargs=argparse.REMAINDER, help="passed to pytest (e.g. -k road -x)")
    p.set_defaults(func=run_tests, accepts_extra=True)

    b = sub.add_parser(
        "bench",
        help="run the benchmarks in tests/benchmarks side by side with their peers and print ratios",
        description="Run every benchmark script under tests/benchmarks/ (or the ones named). Each "
        "prints a table of our timing against the named peer in the same process, and the ratio.",
    )
    b.add_argument("names", nargs="*", help="benchmark names, e.g. bench_core (default: all)")
    b.set_defaults(func=run_benchmarks)


def _run(step: str, cmd: list[str]) -> int:
    print(f"fosusp test: {step}: {' '.join(cmd)}", flush=True)
    return subprocess.call(cmd, cwd=project_root())


def _missing_system_packages() -> list[str]:
    listing = project_root() / "system-packages.txt"
    if not listing.exists():
        return []
    wanted = [ln.split("#")[0].strip() for ln in listing.read_text().splitlines()]
    missing = []
    for pkg in filter(None, wanted):
        probe = subprocess.run(["dpkg-query", "-W", "-f=${Status}", pkg], capture_output=True, text=True, check=False)
        if "install ok installed" not in probe.stdout:
            missing.append(pkg)
    return missing


def ensure_system_packages() -> int:
    """Install the Debian packages of system-packages.txt that are missing (root only)."""
    missing = _missing_system_packages()
    if not missing:
        return 0
    if os.geteuid() != 0:
        print(
            f"fosusp test: missing Debian packages {missing}; install them with "
            f"`sudo apt-get install {' '.join(missing)}` (the tests that use them will fail without)",
            file=sys.stderr,
        )
        return 0
    print(f"fosusp test: installing Debian packages {missing} (system-packages.txt)", flush=True)
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    rc = subprocess.call(["apt-get", "update", "-qq"], env=env)
    if rc == 0:
        rc = subprocess.call(["apt-get", "install", "-y", "-qq", "--no-install-recommends", *missing], env=env)
    if rc != 0:
        print(f"fosusp test: apt-get failed (exit {rc}) installing {missing}", file=sys.stderr)
    return rc


NO_TESTS_COLLECTED = 5
"""pytest's exit code when no test was selected."""

SOURCE_PACKAGES = ("fosusp_core/src", "bringup_scripts/src", "bench_nodes")
"""The source trees the environment's ``.pth`` file puts on the path (compiled before the tests)."""

TYPED_PACKAGES = ("fosusp_core/src/fosusp_core", "bench_nodes/bench_nodes", "bringup_scripts/src/fosusp_bringup")
"""Checked with ``mypy --strict`` (settings in ``mypy.ini``) before the tests run."""


def run_tests(args: argparse.Namespace) -> int:
    py = sys.executable
    root = project_root()
    rc = ensure_system_packages()
    if rc != 0:
        return rc
    lint_targets = [str(p) for p in ("fosusp_core", "bringup_scripts", "bench_nodes", "tests") if (root / p).exists()]
    rc = _run("lint", [py, "-m", "ruff", "check", *lint_targets])
    if rc != 0:
        print(f"fosusp test: lint failed (exit {rc})", file=sys.stderr)
        return rc
    rc = _run("format", [py, "-m", "ruff", "format", "--check", "--quiet", *lint_targets])
    if rc != 0:
        print(f"fosusp test: format failed (exit {rc}): `ruff format` the files named above", file=sys.stderr)
        return rc
    # The packages' bytecode, written ahead for every process the tests start: where
    # PYTHONDONTWRITEBYTECODE is set (CI machines set it) Python would compile each imported
    # module again in every node process. Only changed files are compiled.
    rc = _run("bytecode", [py, "-m", "compileall", "-q", "-j", "0", *SOURCE_PACKAGES])
    if rc != 0:
        print(f"fosusp test: compiling the packages failed (exit {rc})", file=sys.stderr)
        return rc
    # mypy takes most of a minute: it checks while the tests run, and its verdict counts the same.
    types_cmd = [py, "-m", "mypy", "--strict", *TYPED_PACKAGES]
    print(f"fosusp test: types (alongside the tests): {' '.join(types_cmd)}", flush=True)
    types = subprocess.Popen(types_cmd, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rc_tests = _pytest(py, root, [a for a in args.pytest_args if a != "--"], args.workers)
    out, _ = types.communicate()
    print(f"fosusp test: types: {out.strip()}", flush=True)
    if types.returncode != 0:
        print(f"fosusp test: types failed (exit {types.returncode})", file=sys.stderr)
    return rc_tests or types.returncode


def _solo_files(root: Path) -> list[str]:
    """The test files holding tests marked ``solo`` (the solo phase collects only these)."""
    tests = root / "tests"
    found = [p for p in tests.rglob("test_*.py") if "benchmarks" not in p.parts]
    return sorted(str(p.relative_to(root)) for p in found if "pytest.mark.solo" in p.read_text(encoding="utf-8"))


def _pytest(py: str, root: Path, extra: list[str], workers: int) -> int:
    base = [py, "-m", "pytest", "--ignore=tests/benchmarks", *extra]
    workers = max(1, min(workers, os.cpu_count() or 1))
    if workers == 1:
        return _run("pytest", [*base, "tests"])
    # Two phases: everything that holds no wall-clock bound on all cores at once (a test file stays
    # on one worker, so a module's graph is brought up once), then the `solo` tests one at a time.
    rc = _run("pytest (parallel)", [*base, "tests", "-m", "not solo", "-n", str(workers), "--dist", "loadfile"])
    solo = _solo_files(root)
    rc_solo = _run("pytest (solo)", [*base, *solo, "-m", "solo"]) if solo else 0
    if rc_solo == NO_TESTS_COLLECTED:  # e.g. `-k` chose none of them
        rc_solo = 0
    return rc or rc_solo


def run_benchmarks(args: argparse.Namespace) -> int:
    bench_dir = project_root() / "tests" / "benchmarks"
    scripts = sorted(bench_dir.glob("bench_*.py"))
    if args.names:
        wanted = {n.removesuffix(".py") for n in args.names}
        unknown = wanted - {s.stem for s in scripts}
        if unknown:
            known = ", ".join(s.stem for s in scripts)
            print(f"fosusp bench: unknown benchmark(s) {sorted(unknown)}; known: {known}", file=sys.stderr)
            return 2
        scripts = [s for s in scripts if s.stem in wanted]
    rc = 0
    env = dict(os.environ)
    for script in scripts:
        print(f"\n=== {script.stem} ===", flush=True)
        rc |= subprocess.call([sys.executable, str(script)], cwd=project_root(), env=env)
    return rc
