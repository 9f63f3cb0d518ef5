"""What a session's reconfiguration may change, checked before any node changes.

:meth:`fosusp_bringup.session.BenchSession.reconfigure` takes every node down before it sets a
parameter (:meth:`fosusp_bringup.graph.Graph.reconfigure`): a value a node refuses there, or a
node the graph does not have, would leave the graph down. :func:`reconfigure_problem` refuses
those first, with the nodes' own checks (:func:`fosusp_bringup.node_params.parameters_problem`),
and one more: every node of the graph that takes the strut gets the same one (the simulated
rig, the circuit model, the DAQ), or the bag's manifest would name a strut the rig does not
have, or the DAQ's load limit check would use another strut's static wheel load. :func:`earlier_values` gives what to
set back when a reconfiguration fails midway.

Examples
--------
>>> graph = ("sim_rig", "circuit_model", "actuator")
>>> reconfigure_problem({"actuator": {"nosuch": 1}}, nodes=graph)[:72]
"reconfigure: unknown key nosuch: node actuator has no parameter 'nosuch'"
>>> reconfigure_problem({"circuit_model": {"suspension": "preset:passive"}}, nodes=graph)[:61]
'reconfigure: sim_rig and circuit_model take the same strut on'
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fosusp_core.contract import PARAMS_BY_NODE, Refusal

from fosusp_bringup.graph_error import GraphError, GraphFailure
from fosusp_bringup.node_params import flat_parameters, floats_as_declared, parameters_problem

__all__ = [
    "ReconfigureRefused",
    "STRUT_NODES",
    "earlier_values",
    "flat_values",
    "reconfigure_problem",
    "strut_spec",
]

STRUT_NODES = ("sim_rig", "circuit_model", "daq")
"""Every node that takes the strut (``suspension``): the simulated rig, the circuit model and the
DAQ, whose load limit check needs its static wheel load."""


class ReconfigureRefused(GraphError):
    """A reconfiguration refused before any node changed; :attr:`code` says why (decide on it).

    ``BUSY``: a run is in progress; ``BAD_SPEC``: a node would refuse a value, the graph has no
    such node, or the simulated rig and the circuit model would get different struts.
    ``str()`` is one line.
    """

    failure = GraphFailure.RECONFIGURE

    def __init__(self, code: Refusal, message: str) -> None:
        super().__init__(message)
        self.code = code

    def __reduce__(self) -> tuple[Any, ...]:  # pickle and copy: the arguments are not BaseException's
        return (type(self), (self.code, str(self)), self.__dict__)


def flat_values(values: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """``values`` with nested sections as dotted names and whole numbers for floats made floats.

    Examples
    --------
    >>> flat_values({"actuator": {"limits": {"velocity": 2}}})
    {'actuator': {'limits.velocity': 2.0}}
    """
    out: dict[str, dict[str, Any]] = {}
    for node, params in values.items():
        flat = flat_parameters(params)
        out[node] = floats_as_declared(node, flat) if node in PARAMS_BY_NODE else flat
    return out


def reconfigure_problem(values: Mapping[str, Mapping[str, Any]], *, nodes: Sequence[str]) -> str:
    """Why a graph of ``nodes`` would not take ``values`` (node -> parameters), in one line, or ``""``.

    Parameters
    ----------
    values : mapping
        Node name -> its parameters (dotted names or nested sections).
    nodes : sequence of str
        The graph's nodes.

    Returns
    -------
    str
        ``reconfigure: ...``, or ``""`` when every node takes its values.
    """
    for node, params in values.items():
        if node not in nodes or node not in PARAMS_BY_NODE:
            return f"reconfigure: this graph has no node {node!r}; its nodes: {', '.join(nodes)}"
        if not isinstance(params, Mapping):
            return f"reconfigure: the values of node {node} must be a mapping of parameters, not {params!r}"
        flat = flat_values({node: params})[node]
        problem = parameters_problem(node, flat, lambda _n, name, _k: ("reconfigure", name))
        if problem:
            return problem
    takers = [n for n in STRUT_NODES if n in nodes]
    given = {n: flat_parameters(values[n]).get("suspension") for n in takers if n in values}
    struts = {n: s for n, s in given.items() if s is not None}
    if struts and (len(struts) < len(takers) or len(set(struts.values())) > 1):
        said = ", ".join(f"{n} {s!r}" for n, s in struts.items())
        return (
            f"reconfigure: {' and '.join(takers)} take the same strut on this graph "
            f"(given: {said}); give each the same suspension, or use set_suspension(spec)"
        )
    return ""


def strut_spec(spec: str) -> str:
    """A strut as a node takes it: a relative file path made absolute from the repository folder
    (as the settings' are), checked to load.

    Raises
    ------
    ReconfigureRefused
        ``BAD_SPEC``: the strut does not load (no such preset or file, a bad file).

    Examples
    --------
    >>> strut_spec("preset:passive")
    'preset:passive'
    """
    from fosusp_bringup import project_root
    from fosusp_bringup.fileio import ConfigError, load_strut

    try:
        load_strut(spec, base=project_root())
    except ConfigError as err:
        raise ReconfigureRefused(Refusal.BAD_SPEC, f"reconfigure: {err}") from err
    if spec.startswith("preset:") or Path(spec).is_absolute():
        return spec
    return os.path.normpath(project_root() / spec)


def earlier_values(
    values: Mapping[str, Mapping[str, Any]], started: Mapping[str, Mapping[str, Any]]
) -> dict[str, dict[str, Any]]:
    """The values the nodes had for the parameters in ``values`` (dotted names): as started, else
    their declared defaults.

    Parameters
    ----------
    values : mapping
        Node -> the parameters a reconfiguration set (dotted names).
    started : mapping
        Node -> its parameters as they are now (dotted names): as the graph started them, with
        the reconfigurations since.

    Returns
    -------
    dict
        Node -> the same parameters, with their earlier values.
    """
    out: dict[str, dict[str, Any]] = {}
    for node, params in values.items():
        defaults = {s.name: s.default for s in PARAMS_BY_NODE[node]}
        now = started.get(node, {})
        out[node] = {k: now[k] if k in now else defaults[k] for k in params if k in now or k in defaults}
    return out
