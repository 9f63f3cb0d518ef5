"""The simulated graph's emulation against the strut's delay margins.

The simulated graph emulates by default, through its simulated drive's ``drive.delay``. The
margins the lab's graph is held to (:mod:`fosusp_bringup.emulation_gate`) hold here too: a delay
beyond them, or a network that is not passive at any delay, is refused before any process
starts, unless the settings say ``play_unsafe_emulation: true`` to watch the passivity guard stop
such a run (the simulated rig only; the lab's graph has no such switch).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from fosusp_bringup.emulation_gate import EmulationRefused

if TYPE_CHECKING:
    from fosusp_core.passivity import EmulationMargin

    from fosusp_bringup.graph_config import GraphConfig

__all__ = ["check_simulated_emulation", "emulates", "setting"]


def setting(config: GraphConfig, node: str, name: str) -> Any:
    """Node ``node``'s parameter ``name`` as it would be started with (the contract's default).

    Parameters
    ----------
    config : GraphConfig
        The simulated graph's settings.
    node, name : str
        A node of :data:`fosusp_core.contract.PARAMS_BY_NODE` and one of its parameters (dotted).

    Returns
    -------
    object
        The value the node is given, else the parameter's default.
    """
    from fosusp_core.contract import PARAMS_BY_NODE

    from fosusp_bringup.node_params import flat_parameters

    given = flat_parameters(config.node_parameters(node, config.run_dir()))
    if name in given:
        return given[name]
    return next(spec.default for spec in PARAMS_BY_NODE[node] if spec.name == name)


def emulates(config: GraphConfig) -> bool:
    """Whether the simulated graph emulates the strut's network on its drive.

    It does when the rig's drive follows the circuit model's current (``sim_rig.electrical:
    emulated``), the circuit model commands it (``mode: emulate``) and emulates the suspension's
    network (``network: suspension``); a built network or a monitored one draws no drive current.
    """
    return bool(
        setting(config, "sim_rig", "electrical") == "emulated"
        and setting(config, "circuit_model", "mode") == "emulate"
        and setting(config, "circuit_model", "network") == "suspension"
    )


def check_simulated_emulation(config: GraphConfig, suspension: str | None = None) -> EmulationMargin | None:
    """The margins of the simulated graph's emulation at its drive's delay; refused when not safe.

    Parameters
    ----------
    config : GraphConfig
        The simulated graph's settings.
    suspension : str, optional
        The strut the circuit model will emulate (default: the settings'; a campaign checks each
        of its struts).

    Returns
    -------
    EmulationMargin or None
        ``None`` when the graph does not emulate (a built network, monitor mode, no network).

    Raises
    ------
    EmulationRefused
        Not safe, and the settings do not say ``play_unsafe_emulation: true``; one line with the
        delay, the margins and what to change.
    """
    from fosusp_core.passivity import emulation_margin

    from fosusp_bringup import project_root
    from fosusp_bringup.fileio import load_strut

    if not emulates(config):
        return None
    spec = suspension if suspension is not None else str(setting(config, "circuit_model", "suspension"))
    car = load_strut(spec, base=project_root())
    if car.inerter is None or car.inerter.network is None:
        return None
    kf = float(setting(config, "circuit_model", "force_per_current"))
    margin = emulation_margin(
        car,
        delay=float(setting(config, "sim_rig", "drive.delay")),
        fs=config.rate_hz,
        drive_bandwidth=float(setting(config, "sim_rig", "drive.bandwidth")),
        cells=int(setting(config, "circuit_model", "oustaloup.cells")),
        oustaloup_band=(
            float(setting(config, "circuit_model", "oustaloup.band_low")),
            float(setting(config, "circuit_model", "oustaloup.band_high")),
        ),
        force_per_current=kf if kf > 0 else None,
    )
    if margin.safe or config.data.get("play_unsafe_emulation") is True:
        return margin
    no_delay = margin.max_passive_delay <= 0.0 or not margin.max_stable_delay >= 0.0  # nan: none
    fix = (
        "no delay makes this network safe to emulate"
        if no_delay
        else "lower nodes.sim_rig.drive.delay within the margins"
    )
    raise EmulationRefused(
        f"{config.source}: emulating {car.name} ({spec}) is refused: {margin.describe()}; {fix}, build the "
        "network (nodes.sim_rig.electrical: built) or monitor it (nodes.circuit_model.mode: monitor); "
        "play_unsafe_emulation: true plays it to show the passivity guard stopping it (the simulated rig only)"
    )
