"""The ``--seconds`` option the timed benchmarks share: how long each run lasts, checked."""

from __future__ import annotations

import argparse


def parse_seconds(argv: list[str] | None, doc: str | None, *, default: float, most: float, each: str = "run") -> float:
    """Parse ``[--seconds S]`` for a benchmark whose ``--help`` is ``doc``; ``S`` in 1 .. ``most`` [s].

    A value out of range exits with status 2 and a line naming it and the range (argparse's error).
    """
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=default, help=f"length of each {each} [s] (default {default:g})")
    seconds: float = ap.parse_args(argv).seconds
    if not 1.0 <= seconds <= most:
        ap.error(f"--seconds {seconds:g}: must be 1 .. {most:g} s")
    return seconds
