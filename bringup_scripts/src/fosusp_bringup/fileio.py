"""Files in and out: suspension YAMLs (safe_load, one-line errors), atomic files and folders.

Every failure to read a suspension file becomes a :class:`ConfigError` whose message is one
line naming the file, the line in it when known, the key, the value and what is allowed, so the
CLI can print it as is and exit 2.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import yaml
from fosusp_core.atomic_files import AtomicFolder, atomic_write_text
from fosusp_core.errors import FosuspError, ParameterError, UnknownKeyError
from fosusp_core.quarter_car import QuarterCar, from_dict

__all__ = [
    "ConfigError",
    "OutputError",
    "load_suspension",
    "read_yaml",
    "atomic_write_text",
    "atomic_directory",
    "check_output_directory",
]


class ConfigError(FosuspError, ValueError):
    """A configuration file cannot be used; ``str()`` is one line fit for stderr."""


class OutputError(FosuspError, OSError):
    """An output location cannot be used; ``str()`` is one line fit for stderr."""


class _Loader(yaml.SafeLoader):
    """``SafeLoader`` that refuses duplicate keys.

    Plain YAML keeps the last of two equal keys without a word, so a pasted ``k:`` line would
    silently replace the spring stiffness.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        self.flatten_mapping(node)
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | os.PathLike[str]) -> tuple[Any, yaml.Node | None]:
    """Parse one YAML document with safe semantics.

    Returns
    -------
    data : object
        The parsed document (``None`` for an empty file).
    node : yaml.Node or None
        Its node tree, to find the line of a key later.

    Raises
    ------
    ConfigError
        If the file cannot be read or is not valid YAML (one line, with the position).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{p}: is a directory, expected a YAML file") from None
    except (OSError, UnicodeDecodeError) as e:
        reason = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise ConfigError(f"{p}: cannot read: {reason}") from None
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"{p}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(p)
        what = " ".join(str(x) for x in (e.context, e.problem) if x)
        raise ConfigError(f"{where}: invalid YAML: {_one_line(what)}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{p}: YAML error: {_one_line(str(e))}") from None
    finally:
        loader.dispose()
    return data, node


def load_suspension(path: str | os.PathLike[str]) -> QuarterCar:
    """Read a suspension YAML file into a :class:`~fosusp_core.quarter_car.QuarterCar`.

    The keys are those of :func:`fosusp_core.quarter_car.from_dict`; without a ``name`` key
    the file's stem names the suspension.

    Raises
    ------
    ConfigError
        One line: ``FILE:LINE: KEY = VALUE is not allowed: must be ALLOWED`` (or the unknown
        key and the allowed keys, or the syntax error).
    """
    p = Path(path)
    data, node = read_yaml(p)
    if data is None:
        raise ConfigError(f"{p}: empty file, expected a mapping of suspension parameters (ms, mu, kt, k, c, ...)")
    if not isinstance(data, Mapping):
        raise ConfigError(f"{p}: expected a mapping of suspension parameters, got a {type(data).__name__}")
    if "name" not in data:
        data = {**data, "name": p.stem}
    try:
        return from_dict(data)
    except UnknownKeyError as e:
        key_path = [] if e.where == "suspension" else e.where.split(".")
        line = _line_of(node, [*key_path, e.key], key=True)
        raise ConfigError(_one_line(f"{_where(p, line)}: {e}")) from None
    except ParameterError as e:
        raise ConfigError(_parameter_message(p, data, node, e)) from None
    except (FosuspError, TypeError, ValueError) as e:
        raise ConfigError(f"{p}: invalid suspension: {_one_line(str(e))}") from None


def _parameter_message(p: Path, data: Mapping[str, Any], node: yaml.Node | None, e: ParameterError) -> str:
    # The core names a parameter by its physical meaning ("Ca order"); the user needs the key
    # they typed. When the bad value occurs exactly once in the file, that occurrence is it.
    dotted = e.name.split(" ", 1)[0]
    key_path = dotted.split(".") if _has_path(data, dotted.split(".")) else None
    if key_path is None and e.value is not None:
        hits = [path for path, v in _leaves(data) if _same_value(v, e.value)]
        if len(hits) == 1:
            key_path = hits[0]
    line = _line_of(node, key_path) if key_path is not None else None
    prefix = "" if key_path is None or ".".join(key_path) == dotted else ".".join(key_path) + ": "
    return _one_line(f"{_where(p, line)}: {prefix}{e}")


def _where(p: Path, line: int | None) -> str:
    return f"{p}:{line}" if line is not None else str(p)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _has_path(data: Any, path: list[str]) -> bool:
    for key in path:
        if not isinstance(data, Mapping) or key not in data:
            return False
        data = data[key]
    return True


def _leaves(data: Any, prefix: tuple[str, ...] = ()) -> Iterator[tuple[list[str], Any]]:
    if isinstance(data, Mapping):
        for k, v in data.items():
            yield from _leaves(v, (*prefix, str(k)))
    else:
        yield list(prefix), data


def _same_value(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b) or (math.isnan(float(a)) and math.isnan(float(b)))
    return bool(a == b)


def _line_of(node: yaml.Node | None, path: list[str], *, key: bool = False) -> int | None:
    """1-based line of the value at ``path`` in the node tree (of the key itself if ``key``)."""
    found: yaml.Node | None = node
    key_node: yaml.Node | None = None
    for part in path:
        if not isinstance(found, yaml.MappingNode):
            return None
        for k, v in found.value:
            if isinstance(k, yaml.ScalarNode) and k.value == part:
                key_node, found = k, v
                break
        else:
            return None
    target = key_node if key else found
    return None if target is None else int(target.start_mark.line) + 1


_MARKER = "results.json"
"""A folder holding this file was written by fosusp and may be replaced by a new run."""


def check_output_directory(target: str | os.PathLike[str]) -> Path:
    """Raise :class:`OutputError` unless :func:`atomic_directory` may write ``target``.

    Lets a command refuse a bad output folder before it spends time computing.
    """
    dest = Path(target)
    if dest.exists():
        if not dest.is_dir():
            raise OutputError(f"{dest}: exists and is not a folder")
        if any(dest.iterdir()) and not (dest / _MARKER).is_file():
            raise OutputError(f"{dest}: exists and holds files that are not a fosusp report; choose another --out")
    return dest


@contextlib.contextmanager
def atomic_directory(target: str | os.PathLike[str]) -> Iterator[Path]:
    """Build a folder under a temporary name next to ``target`` and rename it into place.

    Yields the temporary folder to write into. On success it becomes ``target`` (every file
    synced, mode ``0o777`` less the umask: :class:`fosusp_core.atomic_files.AtomicFolder`); on
    any error it is deleted and ``target`` is left as it was, so a reader never sees a
    half-written report. An existing ``target`` is replaced only if it is empty or a previous
    report (it holds ``results.json``), never a folder of other files.

    Raises
    ------
    OutputError
        If ``target`` is a file, a foreign non-empty folder, or its parent cannot be created.
    """
    dest = check_output_directory(target)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        folder = AtomicFolder(dest, replace=True)
    except OSError as e:
        raise OutputError(f"{dest}: cannot create: {e.strerror or e}") from None
    with folder as tmp:
        yield tmp
