"""The bench graph's settings: ``config/bench_sim.yaml`` read, checked, and turned into node parameters.

- :func:`load_config` reads a graph settings file (units in its comments) into a
  :class:`GraphConfig`: the top-level settings (``mode``, ``rate_hz``, ``suspension``, ...),
  the scheduling sections (``realtime:``, ``lockstep:``, ``nice:``) and ``nodes.<name>``
  parameter sections. Unknown keys and nodes are refused with one line naming the file.
- :meth:`GraphConfig.node_parameters` gives each node of the simulated graph (:data:`NODES`)
  its ROS parameters; :func:`hardware_parameters` turns those into the lab's graph's
  (:data:`HW_NODES`: no simulated rig, daq_node on the NI-DAQmx backend).

:func:`load_config` checks every node parameter of the file as the nodes would when they start
(descriptor ranges); settings changed later (:meth:`GraphConfig.with_`) are checked by the nodes.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import (
    DAQ_STATUS_TOPIC,
    EXECUTOR,
    FORCE_PER_CURRENT,
    LIVELINESS_LEASE,
    LOOP_MODE,
    RATE_HZ,
    RUN_DIR,
    SUSPENSION,
)

from fosusp_bringup import project_root
from fosusp_bringup.fileio import ConfigError, read_yaml
from fosusp_bringup.node_params import floats_as_declared, in_config, parameters_problem
from fosusp_bringup.scheduling import SECTIONS, Scheduling, parse_scheduling

if TYPE_CHECKING:
    from fosusp_bringup.emulation_gate import EmulationPlan

__all__ = [
    "NODES",
    "HW_NODES",
    "PLACED",
    "GraphConfig",
    "load_config",
    "default_config_path",
    "hardware_parameters",
]

NODES: tuple[tuple[str, str], ...] = (
    ("sim_rig", "bench_nodes.sim_rig_node"),
    ("daq", "bench_nodes.daq_node"),
    ("circuit_model", "bench_nodes.circuit_model_node"),
    ("actuator", "bench_nodes.actuator_node"),
)
"""Node name and module of every process of the simulated graph, in bring-up order."""
HW_NODES: tuple[tuple[str, str], ...] = tuple(n for n in NODES if n[0] != "sim_rig")
"""The lab's graph: the rig is the real one, daq_node runs the cDAQ (AI and the AO commands)."""
PLACED = (*(n for n, _ in NODES), "recorder")
"""The processes a scheduling section may place: the graph's nodes and the recorder started beside them."""

_TOP_KEYS = {
    "mode",
    "executor",
    "rate_hz",
    "suspension",
    "run_dir",
    "startup_timeout",
    "oustaloup",
    "force_per_current",
    "liveliness_lease",
    "nice",
    "realtime",
    "lockstep",
    "nodes",
    "play_unsafe_emulation",
}
_SHARED = {  # top-level key -> nodes that take it as a parameter (fosusp_core.contract's names)
    EXECUTOR.name: ("sim_rig", "daq", "circuit_model", "actuator"),
    RATE_HZ.name: ("sim_rig", "daq", "circuit_model", "actuator"),
    RUN_DIR.name: ("sim_rig", "daq", "circuit_model", "actuator"),
    "mode": ("sim_rig",),
    SUSPENSION.name: ("sim_rig", "circuit_model", "daq"),  # daq: the static wheel load of the load limit (hw)
    "oustaloup": ("sim_rig", "circuit_model"),  # the oustaloup.* section
    FORCE_PER_CURRENT.name: ("sim_rig", "circuit_model"),
    LIVELINESS_LEASE.name: ("sim_rig", "circuit_model", "daq"),  # daq: the AO reads /rig/circuit/state (hw)
}
_READERS_OF_SAMPLES = frozenset({"daq", "circuit_model", "actuator"})


def default_config_path() -> Path:
    """The project's simulated-graph settings, ``config/bench_sim.yaml``."""
    return project_root() / "config" / "bench_sim.yaml"


@dataclass(frozen=True)
class GraphConfig:
    """A parsed bench configuration (see ``config/bench_sim.yaml``).

    Attributes
    ----------
    data : dict
        The validated mapping: top-level settings and ``nodes.<name>`` parameter sections.
    source : str
        Where it came from (a path), for messages.
    """

    data: dict[str, Any]
    source: str = "<dict>"

    @property
    def mode(self) -> str:
        return str(self.data.get("mode", "lockstep"))

    @property
    def rate_hz(self) -> float:
        return float(self.data.get("rate_hz", 1000.0))

    @property
    def suspension(self) -> str:
        return str(self.data.get("suspension", "preset:fo_isd"))

    @property
    def startup_timeout(self) -> float:
        return float(self.data.get("startup_timeout", 60.0))

    def nice(self, name: str) -> int:
        """Scheduling niceness of node ``name``'s process (``nice.<name>``, 0 .. 19)."""
        return int(self.data.get("nice", {}).get(name, 0))

    def scheduling(self, section: str) -> Scheduling:
        """The ``realtime:`` or ``lockstep:`` section: that mode's scheduling (:mod:`fosusp_bringup.scheduling`)."""
        return parse_scheduling(self.data.get(section), self.source, list(PLACED), section=section)

    def run_dir(self) -> Path:
        p = Path(str(self.data.get("run_dir", "out/runs")))
        return p if p.is_absolute() else _from_root(p)

    def node(self, name: str) -> dict[str, Any]:
        """The ``nodes.<name>`` section (a copy)."""
        section: dict[str, Any] = _deep_copy(self.data.get("nodes", {}).get(name, {}))
        return section

    def with_(self, **changes: Any) -> GraphConfig:
        """A copy with top-level keys replaced; ``nodes={'sim_rig': {...}}`` merges into the sections."""
        data = _deep_copy(self.data)
        nodes = changes.pop("nodes", None)
        for key, value in changes.items():
            if key not in _TOP_KEYS:
                raise ConfigError(f"{self.source}: unknown key {key!r}; allowed: {', '.join(sorted(_TOP_KEYS))}")
            data[key] = value
        if nodes:
            merged = data.setdefault("nodes", {})
            for name, section in nodes.items():
                merged[name] = _merge(merged.get(name, {}), section)
        return GraphConfig(_validated(data, self.source), self.source)

    def node_parameters(self, name: str, run_dir: Path) -> dict[str, Any]:
        """ROS parameters of node ``name`` (nested mappings become dotted names)."""
        params: dict[str, Any] = {}
        for key, nodes in _SHARED.items():
            if name in nodes and key in self.data:
                params[key] = _deep_copy(self.data[key])
        params["run_dir"] = str(run_dir)
        if name == "sim_rig":
            # The rig arms only once it sees every reader of its samples this graph has.
            params["expected_readers"] = ",".join(sorted(_READERS_OF_SAMPLES))
        if name == "circuit_model":
            # The guard pairs each command with the velocity it acts on: by default the loop delay
            # is the simulated drive's own (the lab's graph takes the bench file's declared one).
            drive = self.node("sim_rig").get("drive", {})
            if isinstance(drive, Mapping) and "delay" in drive:
                params["guard"] = {"loop_delay": drive["delay"]}
        suspension = params.get("suspension")
        if isinstance(suspension, str) and not suspension.startswith("preset:"):
            path = Path(suspension)
            params["suspension"] = str(path if path.is_absolute() else _from_root(path))
        return floats_as_declared(name, _merge(params, self.node(name)))


def _from_root(path: Path) -> Path:
    """A relative settings path, read from the repository folder, without ``x/../y`` in messages.

    Examples
    --------
    >>> _from_root(Path("config/../config/bench_sim.yaml")) == project_root() / "config" / "bench_sim.yaml"
    True
    """
    return Path(os.path.normpath(project_root() / path))


def _deep_copy(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value


def _merge(base: Mapping[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = _deep_copy(base)
    for k, v in extra.items():
        out[k] = _merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), Mapping) else _deep_copy(v)
    return out


def hardware_parameters(
    name: str, params: Mapping[str, Any], bench: Path, emulation: EmulationPlan | None = None
) -> dict[str, Any]:
    """Node ``name``'s parameters for the lab's graph, from its simulated-graph ``params``.

    daq_node gets the NI-DAQmx backend and the bench file; the actuator takes its limits from the
    bench file (its ``limits`` section is dropped: giving both is refused by the node) and sees
    the rig's ARMED on the DAQ's status, since the DAQ's AO plays its commands. The circuit
    model monitors the built network, whatever the graph settings say, unless ``emulation``
    is a checked plan (:func:`fosusp_bringup.emulation_gate.plan_emulation`): then it emulates,
    its guard pairs commands with the bench's declared delay, and on a hardware-timed
    single-point device it runs the loop there while the cDAQ's current output stays at 0 A.
    """
    out: dict[str, Any] = _deep_copy(params)
    if name == "daq":
        out.update(backend="nidaqmx", bench=str(bench))
        if emulation is not None and emulation.hw_timed:
            out["drive_current"] = False
    elif name == "actuator":
        out.pop("limits", None)
        out.update(bench=str(bench), rig_status_topic=DAQ_STATUS_TOPIC)
    elif name == "circuit_model":
        out["mode"] = "monitor" if emulation is None else "emulate"
        if emulation is not None:
            out["guard"] = _merge(out.get("guard", {}), {"loop_delay": emulation.guard_delay})
            if emulation.hw_timed:
                out.update(io="hwtsp", bench=str(bench))
    return out


def _validated(data: Any, source: str) -> dict[str, Any]:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a mapping of bench settings (mode, rate_hz, nodes, ...)")
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(f"{source}: unknown key {key!r}; allowed: {', '.join(sorted(_TOP_KEYS))}")
    for spec in (LOOP_MODE, EXECUTOR):  # the same specs the nodes declare
        problem = spec.refusal(data[spec.name]) if spec.name in data else ""
        if problem:
            raise ConfigError(f"{source}: {spec.name} = {data[spec.name]!r} is not allowed: {problem}")
    nodes = data.get("nodes", {}) or {}
    known = [n for n, _ in NODES]
    if not isinstance(nodes, Mapping):
        raise ConfigError(f"{source}: nodes must be a mapping of node name -> parameters ({', '.join(known)})")
    for name, section in nodes.items():
        if name not in known:
            raise ConfigError(f"{source}: unknown node {name!r} under nodes; known: {', '.join(known)}")
        if not isinstance(section, Mapping):
            raise ConfigError(f"{source}: nodes.{name} must be a mapping of parameters")
        if problem := graph_wide_refusal(name, section, data):
            raise ConfigError(f"{source}: {problem}")
    unsafe = data.get("play_unsafe_emulation", False)
    if not isinstance(unsafe, bool):
        raise ConfigError(f"{source}: play_unsafe_emulation = {unsafe!r} is not allowed: must be true or false")
    nice = data.get("nice", {}) or {}
    if not isinstance(nice, Mapping):
        raise ConfigError(f"{source}: nice must map node names to niceness 0 .. 19")
    for name, value in nice.items():
        if name not in known:
            raise ConfigError(f"{source}: unknown node {name!r} under nice; known: {', '.join(known)}")
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 19:
            raise ConfigError(f"{source}: nice.{name} = {value!r} is not allowed: must be an integer 0 .. 19")
    for section in SECTIONS:
        parse_scheduling(data.get(section), source, list(PLACED), section=section)
    timeout = data.get("startup_timeout", 60.0)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not 1.0 <= timeout <= 600.0:
        raise ConfigError(f"{source}: startup_timeout = {timeout!r} is not allowed: must be 1 .. 600 s")
    out: dict[str, Any] = _deep_copy(data)
    out["nodes"] = _deep_copy(nodes)
    return out


GRAPH_WIDE = (RATE_HZ.name,)
"""Settings every node must share: the actuator plans and checks a run against its limits at the
rate the rig then plays it at. A node of its own rate would play the checked road faster
(250 Hz planned, 1 kHz played: 4x the velocity, 16x the acceleration)."""


def graph_wide_refusal(node: str, section: Mapping[str, Any], data: Mapping[str, Any]) -> str:
    """Why node ``node``'s ``section`` may not be taken (it sets one of :data:`GRAPH_WIDE` for
    itself), or ``""``; ``data`` holds the graph's top-level settings.

    Examples
    --------
    >>> graph_wide_refusal("actuator", {"rate_hz": 250.0}, {"rate_hz": 1000.0})[:60]
    'nodes.actuator.rate_hz = 250.0 is not allowed: rate_hz is on'
    >>> graph_wide_refusal("actuator", {"limits": {}}, {})
    ''
    """
    for key in GRAPH_WIDE:
        if key in section:
            top = data.get(key, RATE_HZ.default)
            return (
                f"nodes.{node}.{key} = {section[key]!r} is not allowed: {key} is one for the whole graph "
                f"(now {top!r}); set the top-level {key}, which every node takes"
            )
    return ""


def _missing_suspension(config: GraphConfig) -> Path | None:
    """The suspension file the rig would read, if it does not exist (``None`` for a preset or a file)."""
    spec = config.suspension
    if spec.startswith("preset:"):  # a preset's name is the rig's to check
        return None
    path = Path(spec)
    full = path if path.is_absolute() else _from_root(path)
    return None if full.is_file() else full


def load_config(path: str | os.PathLike[str] | None = None) -> GraphConfig:
    """Read a bench configuration YAML (default ``config/bench_sim.yaml``).

    Every parameter each node of :data:`NODES` would be started with is checked here as the
    node checks it at start-up (:mod:`fosusp_bringup.node_params`: a name it does not declare,
    the wrong type, a value out of its range), so a bad file starts nothing.

    Raises
    ------
    ConfigError
        One line naming the file (and the line, for a node parameter) and what is wrong.
    """
    p = Path(path) if path is not None else default_config_path()
    data, doc = read_yaml(p)
    if data is None:
        raise ConfigError(f"{p}: empty file, expected bench settings")
    locate = in_config(doc)
    nodes = data.get("nodes") if isinstance(data, Mapping) else None
    for name, section in (nodes or {}).items() if isinstance(nodes, Mapping) else ():
        if isinstance(section, Mapping) and (problem := graph_wide_refusal(name, section, data)):
            key = next(k for k in GRAPH_WIDE if k in section)
            raise ConfigError(f"{locate(name, key, True)[0]}: {problem}")
    config = GraphConfig(_validated(data, str(p)), str(p))
    missing = _missing_suspension(config)
    if missing:  # the rig would refuse it at its configure, after the graph came up
        where = locate("sim_rig", "suspension", False)[0]
        raise ConfigError(
            f"{where}: suspension = {config.suspension!r}: no such file {missing} "
            f"(a relative path is read from the repository folder, {project_root()})"
        )
    for name, _ in NODES:
        problem = parameters_problem(name, config.node_parameters(name, config.run_dir()), locate)
        if problem:
            raise ConfigError(problem)
    return config
