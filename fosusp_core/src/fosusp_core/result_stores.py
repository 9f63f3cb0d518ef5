"""Result tables of a parameter study and the files they are kept in.

A :class:`ResultTable` is tidy: one row per point, equal-length columns ``point``,
``point_key``, the parameters, the objectives and ``study_hash``. A :class:`ResultStore` is
where a study's table lives between runs: read at the start (the cache of computed points) and
replaced atomically as chunks finish. :func:`store_for` picks Parquet or CSV by suffix; both
read back every float bit for bit.

Examples
--------
>>> import numpy as np
>>> store = MemoryStore()
>>> store.save(ResultTable({"point": np.arange(2), "k": np.array([1.0, 2.0])}))
>>> len(store.load()), store.saves
(2, 1)
"""

from __future__ import annotations

import csv
import importlib
import io
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from fosusp_core.errors import ParameterError, UnknownKeyError

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "ResultTable",
    "ResultStore",
    "MemoryStore",
    "ParquetStore",
    "CsvStore",
    "store_for",
]


@dataclass(frozen=True, eq=False)
class ResultTable:
    """A tidy table: equal-length columns (``point``, ``point_key``, parameters, objectives, ``study_hash``).

    ``meta`` holds text metadata (study name, hash, units as JSON).
    """

    columns: Mapping[str, NDArray[Any]]
    meta: Mapping[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def column(self, name: str) -> NDArray[Any]:
        """One column.

        Raises
        ------
        UnknownKeyError
            If there is no such column.
        """
        if name not in self.columns:
            raise UnknownKeyError("results table", name, list(self.columns))
        return self.columns[name]


_KEY_COLS = ("point", "point_key")
_STR_COLS = ("point_key", "study_hash")
_BOOL_CELLS = {"True": True, "False": False}  # a boolean column (a flag) as CsvStore writes it


class ResultStore(Protocol):
    """Where a study's results live: read at start (the cache), written after chunks."""

    @property
    def path(self) -> Path | None: ...

    def load(self) -> ResultTable | None:
        """The stored table, or ``None`` if there is none yet."""
        ...

    def save(self, table: ResultTable) -> None:
        """Replace the stored table atomically (readers see the old or the new one)."""
        ...


class MemoryStore:
    """A store in memory (no file): for tests, benchmarks and the optimiser."""

    def __init__(self) -> None:
        self.table: ResultTable | None = None
        self.saves = 0

    @property
    def path(self) -> Path | None:
        return None

    def load(self) -> ResultTable | None:
        return self.table

    def save(self, table: ResultTable) -> None:
        self.table = table
        self.saves += 1


def _atomic_write(target: Path, write: Callable[[Path], object]) -> None:
    from fosusp_core.atomic_files import atomic_write_with

    atomic_write_with(target, write, parents=True)


def _pyarrow(module: str) -> Any:
    # Imported when a Parquet file is read or written: the core stays numpy/scipy at import time.
    return importlib.import_module(module)


class ParquetStore:
    """Results as Apache Parquet (pyarrow, imported when used); metadata in the schema."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._path = Path(path)

    @property
    def path(self) -> Path:
        return self._path

    def load(self) -> ResultTable | None:
        if not self._path.exists():
            return None
        pq = _pyarrow("pyarrow.parquet")
        try:
            t = pq.read_table(self._path)
        except (OSError, ValueError) as err:
            msg = f"a readable Parquet results file ({' '.join(str(err).split())}); delete it to start over"
            raise ParameterError("results", str(self._path), msg) from err
        meta = {k.decode(): v.decode() for k, v in (t.schema.metadata or {}).items() if k.startswith(b"fosusp.")}
        cols = {n: t.column(n).to_numpy(zero_copy_only=False) for n in t.column_names}
        return ResultTable(cols, meta)

    def save(self, table: ResultTable) -> None:
        pa, pq = _pyarrow("pyarrow"), _pyarrow("pyarrow.parquet")
        arrays = {n: pa.array(v.tolist() if n in _STR_COLS else v) for n, v in table.columns.items()}
        t = pa.table(arrays).replace_schema_metadata({k.encode(): v.encode() for k, v in table.meta.items()})
        _atomic_write(self._path, lambda tmp: pq.write_table(t, tmp))


class CsvStore:
    """Results as CSV (floats written with ``repr``, so they read back bit for bit; booleans as True/False)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._path = Path(path)

    @property
    def path(self) -> Path:
        return self._path

    def load(self) -> ResultTable | None:
        if not self._path.exists():
            return None
        with open(self._path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        if not rows:
            return None
        head, body = rows[0], rows[1:]
        cols: dict[str, NDArray[Any]] = {}
        try:
            for j, n in enumerate(head):
                raw = [r[j] for r in body]
                if n in _STR_COLS:
                    cols[n] = np.asarray(raw, dtype=object)
                elif n == "point":
                    cols[n] = np.asarray([int(x) for x in raw], dtype=np.int64)
                elif raw and all(x in _BOOL_CELLS for x in raw):
                    cols[n] = np.asarray([_BOOL_CELLS[x] for x in raw], dtype=bool)
                else:
                    cols[n] = np.asarray([float(x) for x in raw], dtype=float)
        except (IndexError, ValueError) as err:
            msg = "a results CSV written by fosusp (a row is short or not numeric); delete it to start over"
            raise ParameterError("results", str(self._path), msg) from err
        return ResultTable(cols, {})

    def save(self, table: ResultTable) -> None:
        names = list(table.columns)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(names)
        cols = [table.columns[n] for n in names]
        for i in range(len(table)):
            w.writerow([_cell(c[i]) for c in cols])
        text = buf.getvalue()

        _atomic_write(self._path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _cell(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return str(v)


def store_for(path: str | os.PathLike[str]) -> ResultStore:
    """A :class:`ParquetStore` for ``*.parquet``, a :class:`CsvStore` for ``*.csv``.

    Raises
    ------
    ParameterError
        For any other suffix.

    Examples
    --------
    >>> type(store_for("results/k_c_grid.results.csv")).__name__
    'CsvStore'
    """
    p = Path(path)
    if p.suffix == ".parquet":
        return ParquetStore(p)
    if p.suffix == ".csv":
        return CsvStore(p)
    raise ParameterError("results file", str(p), "a path ending in .parquet or .csv")
