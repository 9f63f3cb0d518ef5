"""A node's bench file, read and checked: a path, a parsed mapping or a :class:`LabBench`.

:func:`load_bench` reads the file with the strict YAML loader (a key given twice is refused
with its line), checks it with :func:`fosusp_core.lab_bench.bench_from_mapping` and, when the
caller runs at a rate, that the file's ``rate_hz`` is the same. Every refusal is one
:class:`~bench_nodes.backends.nidaqmx_errors.BenchFileError` line naming the file. The daq
backend, the preflight, the actuator and the circuit model read their bench file here.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fosusp_core.errors import FosuspError, ParameterError
from fosusp_core.yaml_files import read_yaml_text

from bench_nodes.backends.nidaqmx_errors import BenchFileError
from fosusp_core import lab_bench as bc

__all__ = ["BenchFileError", "load_bench"]


def load_bench(
    bench: str | Path | Mapping[str, Any] | bc.LabBench, *, rate_hz: float | None = None, who: str = "the node"
) -> bc.LabBench:
    """A checked bench file from a path, a parsed mapping or a :class:`LabBench`.

    Parameters
    ----------
    bench : path, mapping or LabBench
        The bench file.
    rate_hz : float, optional
        The rate [Hz] ``who`` runs at; it must be the bench file's ``rate_hz``.
    who : str
        Names the caller in that message (``the node``, ``the actuator``).

    Raises
    ------
    BenchFileError
        One line: the file and what is wrong (unreadable, not YAML, a refused key or value, or
        a rate other than ``rate_hz``).
    """
    config = _load_bench(bench)
    if rate_hz is not None and abs(rate_hz - config.rate_hz) > 1e-9 * config.rate_hz:
        raise BenchFileError(
            f"rate_hz = {rate_hz:g} Hz of {who} is not the bench file's rate_hz = {config.rate_hz:g} Hz "
            f"({config.source}): they must be equal"
        )
    return config


def _load_bench(bench: str | Path | Mapping[str, Any] | bc.LabBench) -> bc.LabBench:
    if isinstance(bench, bc.LabBench):
        return bench
    if isinstance(bench, Mapping):
        try:
            return bc.bench_from_mapping(bench, source="bench")
        except FosuspError as err:
            raise BenchFileError(str(err)) from err
    path = Path(bench)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        why = getattr(err, "strerror", None) or "not UTF-8 text"
        raise BenchFileError(f"bench file {path}: cannot be read ({why})") from err
    try:
        # The strict loader: a key given twice (a second stroke: under limits:) is refused with its line.
        doc = read_yaml_text(text, source=str(path), mapping_of="a bench file (chassis, modules, inputs, ...)")
    except FosuspError as err:
        raise BenchFileError(f"bench file {err}") from err
    try:
        return bc.bench_from_mapping(doc.data, source=str(path))
    except ParameterError as err:
        raise BenchFileError(doc.located(err)) from err
    except FosuspError as err:
        raise BenchFileError(str(err)) from err
