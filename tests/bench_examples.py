"""The shipped bench file with its commented-out examples switched on, for the tests.

``config/bench_cdaq9188.yaml`` shows its optional parts (the second NI 9215, the port inputs,
the ``emulation:`` section) commented out. :func:`shipped` uncomments the blocks named, so the
tests check the very examples a lab would switch on.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

__all__ = ["BENCH", "PORTS", "EMULATION", "uncomment", "shipped"]

BENCH = Path(__file__).resolve().parents[1] / "config" / "bench_cdaq9188.yaml"
PORTS = ("- slot: 4", "port_voltage:", "port_current:")
"""The blocks that add the network port's inputs (the module they need, then both inputs)."""
EMULATION = ("emulation:",)
"""The block that adds the hardware-timed single-point emulation loop."""


def uncomment(text: str, start: str) -> str:
    """``text`` with the commented block that begins with ``# {start}`` uncommented.

    The block is that line and every following commented line indented deeper after its ``#``.
    """
    lines = text.splitlines()
    pattern = re.compile(r"^(\s*)# " + re.escape(start))
    first = next((k for k, ln in enumerate(lines) if pattern.match(ln)), None)
    if first is None:
        raise AssertionError(f"no commented block '# {start}' in the bench file")
    indent = len(pattern.match(lines[first]).group(1))  # type: ignore[union-attr]
    deeper = re.compile(r"^" + " " * indent + r"#( {3,}| -| {2,}\S)")
    end = first + 1
    while end < len(lines) and deeper.match(lines[end]) and not pattern.match(lines[end]):
        end += 1
    for k in range(first, end):
        ln = lines[k]
        lines[k] = ln[:indent] + ln[indent + 2 :]
    return "\n".join(lines) + "\n"


def shipped(*blocks: str) -> dict[str, Any]:
    """The shipped bench file, parsed, with the commented ``blocks`` switched on."""
    text = BENCH.read_text(encoding="utf-8")
    for b in blocks:
        text = uncomment(text, b)
    data: dict[str, Any] = yaml.safe_load(text)
    return data
