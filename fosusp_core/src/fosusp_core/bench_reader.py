"""Typed access to the mappings of a bench file, each refusal one line naming the file and the key.

:class:`BenchReader` wraps one mapping (the file, or a section of it, ``where`` its dotted path)
and reads numbers, integers and strings with their units and ranges, refusing unknown and
missing keys: :class:`~fosusp_core.errors.UnknownKeyError` and
:class:`~fosusp_core.errors.ParameterError`, as :func:`fosusp_core.lab_bench.bench_from_mapping`
raises them for every section.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from fosusp_core.errors import ParameterError, UnknownKeyError

__all__ = ["BenchReader"]


class BenchReader:
    """Typed access to one mapping of the bench file, with messages naming the file and key."""

    def __init__(self, data: object, where: str, source: str) -> None:
        self.where, self.source = where, source
        if not isinstance(data, Mapping):
            raise ParameterError(self.name(""), type(data).__name__, "a mapping")
        self.data: Mapping[Any, Any] = data

    def name(self, key: str) -> str:
        """``key`` as the messages name it: ``FILE: section.key``."""
        path = f"{self.where}.{key}" if self.where and key else (self.where or key)
        return f"{self.source}: {path}" if self.source else path

    def keys(self, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> None:
        """Refuse a key that is neither ``required`` nor ``optional``, then a missing required one."""
        allowed = list(required + optional)
        for k in self.data:
            if k not in allowed:
                where = (
                    f"{self.source}: {self.where or 'the bench file'}"
                    if self.source
                    else self.where or "the bench file"
                )
                raise UnknownKeyError(where, str(k), allowed)
        for k in required:
            if k not in self.data:
                raise ParameterError(self.name(k), None, "given (this key is required)")

    def has(self, key: str) -> bool:
        """Whether ``key`` is given."""
        return key in self.data

    def raw(self, key: str, default: Any = None) -> Any:
        """The value of ``key`` as parsed, unchecked (``default`` when absent)."""
        return self.data.get(key, default)

    def number(
        self,
        key: str,
        unit: str,
        *,
        default: float | None = None,
        lo: float | None = None,
        hi: float | None = None,
        strict_lo: bool = True,
        nonzero: bool = False,
    ) -> float:
        """A finite number [unit]: non-zero if ``nonzero``, within ``lo`` .. ``hi`` (``lo`` open if ``strict_lo``)."""
        v = self.data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise ParameterError(self.name(key), v, f"a finite number {unit}".rstrip())
        x = float(v)
        if nonzero and x == 0:
            raise ParameterError(self.name(key), v, f"a finite non-zero number {unit}".rstrip())
        if lo is not None and (x <= lo if strict_lo else x < lo):
            raise ParameterError(self.name(key), v, f"{'>' if strict_lo else '>='} {lo:g} {unit}".rstrip())
        if hi is not None and x > hi:
            raise ParameterError(self.name(key), v, f"<= {hi:g} {unit}".rstrip())
        return x

    def integer(self, key: str, *, default: int | None = None, lo: int, hi: int | None = None) -> int:
        """An integer within ``lo`` .. ``hi`` (booleans refused)."""
        v = self.data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
            rng = f"an integer >= {lo}" + (f" and <= {hi}" if hi is not None else "")
            raise ParameterError(self.name(key), v, rng)
        return int(v)

    def text(self, key: str, *, default: str | None = None, choices: tuple[str, ...] = ()) -> str:
        """A non-empty string, stripped; one of ``choices`` when given."""
        v = self.data.get(key, default)
        if not isinstance(v, str) or not v.strip():
            raise ParameterError(
                self.name(key), v, "a non-empty string" + (": " + ", ".join(choices) if choices else "")
            )
        if choices and v not in choices:
            raise ParameterError(self.name(key), v, "one of " + ", ".join(choices))
        return v.strip()

    def sub(self, key: str) -> BenchReader:
        """A reader of the mapping under ``key`` (refused if it is not a mapping)."""
        return BenchReader(self.data.get(key), f"{self.where}.{key}" if self.where else key, self.source)
