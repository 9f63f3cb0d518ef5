"""The parameters a graph's nodes would be started with, checked the way the nodes check them.

A node refuses a parameter it does not declare, or a value of the wrong type or out of its range,
when it starts (``bench_nodes.params.Declarer``): the graph is up by then, and the refusal comes
from one node process. :func:`parameter_problem` applies the same check without starting
anything (:meth:`fosusp_core.contract.ParamSpec.refusal` on the node's tuple in
:data:`fosusp_core.contract.PARAMS_BY_NODE`), so a graph settings file
(:func:`fosusp_bringup.graph_config.load_config`) and a campaign
(:mod:`fosusp_bringup.campaign_check`) are refused when they are read, with the file and line.

Examples
--------
>>> where = lambda node, name, key: (f"bench.yaml:{node}", name)
>>> parameter_problem("sim_rig", "rate_hz", 1e300, where)
"bench.yaml:sim_rig: rate_hz = 1e+300 is not allowed: must be 100 .. 10000 Hz (sim_rig's parameter rate_hz)"
>>> parameter_problem("sim_rig", "rate_hz", 1000.0, where)
''
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import Any

from fosusp_core.contract import PARAMS_BY_NODE
from fosusp_core.yaml_files import YamlDocument

__all__ = [
    "Locate",
    "flat_parameters",
    "floats_as_declared",
    "has_path",
    "in_config",
    "parameter_problem",
    "parameters_problem",
]

Locate = Callable[[str, str, bool], tuple[str, str]]
"""``(node, parameter, key?) -> (FILE:LINE, the key as written there)``: where a value was given
(its key's line when the third argument is true)."""

_ROS_OWN = frozenset({"use_sim_time", "start_type_description_service"})
"""Parameters every rclpy node declares itself (the nodes' unknown-parameter check lets them pass)."""


def flat_parameters(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested sections as the params file gives them to a node: dotted names.

    Examples
    --------
    >>> flat_parameters({"rate_hz": 1000.0, "guard": {"window": 1.0}})
    {'rate_hz': 1000.0, 'guard.window': 1.0}
    """
    out: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        out.update(flat_parameters(value, f"{name}.") if isinstance(value, Mapping) else {name: value})
    return out


def floats_as_declared(node: str, params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``params`` with a whole number given for a float parameter of ``node`` made a float.

    ROS 2 refuses ``2`` for a parameter declared ``2.0``; in a settings file ``velocity: 2``
    means 2.0 m/s, so the files the graph writes for its nodes say ``2.0``. Other values,
    nested sections included, are kept as they are (and checked as they are).

    Examples
    --------
    >>> floats_as_declared("actuator", {"limits": {"velocity": 2, "stroke": 0.1}, "ramp_in": True})
    {'limits': {'velocity': 2.0, 'stroke': 0.1}, 'ramp_in': True}
    """
    kinds = {s.name: s.kind for s in PARAMS_BY_NODE[node]}
    out: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out[key] = floats_as_declared(node, value, f"{name}.")
        elif kinds.get(name) == "float" and isinstance(value, int) and not isinstance(value, bool):
            out[key] = float(value)
        else:
            out[key] = value
    return out


def has_path(data: Any, path: Sequence[Hashable]) -> bool:
    """Whether the nested mappings ``data`` hold ``path``."""
    for part in path:
        if not isinstance(data, Mapping) or part not in data:
            return False
        data = data[part]
    return True


def in_config(doc: YamlDocument) -> Locate:
    """Where a node's parameter is in a graph settings file: its ``nodes.<node>`` section, else the
    shared top-level key (``rate_hz``, ``oustaloup.cells``, ...), else the file."""

    def locate(node: str, name: str, key: bool) -> tuple[str, str]:
        parts: tuple[str, ...] = tuple(name.split("."))
        paths = [("nodes", node, *parts), parts]
        if (node, name) == ("circuit_model", "guard.loop_delay"):
            paths.append(("nodes", "sim_rig", "drive", "delay"))  # the graph takes the rig's drive delay
        for path in paths:
            if has_path(doc.data, path):
                return doc.where(path, key=key), ".".join(path)
        return doc.source, name

    return locate


def parameter_problem(node: str, name: str, value: Any, locate: Locate) -> str:
    """Why ``node`` would refuse parameter ``name`` = ``value`` at start-up, in one line, or ``""``.

    Parameters
    ----------
    node : str
        A node of :data:`fosusp_core.contract.PARAMS_BY_NODE`.
    name : str
        The parameter's dotted name.
    value : object
        Its value as the params file gives it (a YAML ``1`` is an integer).
    locate : Locate
        Where the value was written, for the message.

    Returns
    -------
    str
        ``FILE:LINE: KEY = VALUE is not allowed: must be ... (NODE's parameter NAME)``, or
        ``FILE:LINE: unknown key KEY: node NODE has no parameter ...; known: ...``; ``""`` if the
        node takes it.
    """
    specs = {s.name: s for s in PARAMS_BY_NODE[node]}
    spec = specs.get(name)
    if spec is None:
        if name in _ROS_OWN:
            return ""
        where, key = locate(node, name, True)
        section = name.rpartition(".")[0]
        near = sorted(n for n in specs if n.rpartition(".")[0] == section) or sorted(specs)
        close = difflib.get_close_matches(name, list(specs), n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        return f"{where}: unknown key {key}: node {node} has no parameter {name!r}{hint}; known: {', '.join(near)}"
    why = spec.refusal(value)
    if not why:
        return ""
    where, key = locate(node, name, False)
    return f"{where}: {key} = {value!r} is not allowed: {why} ({node}'s parameter {name})"


def parameters_problem(node: str, params: Mapping[str, Any], locate: Locate) -> str:
    """The first of :func:`parameter_problem` over ``params`` (nested sections allowed), or ``""``."""
    for name, value in flat_parameters(params).items():
        problem = parameter_problem(node, name, value, locate)
        if problem:
            return problem
    return ""
