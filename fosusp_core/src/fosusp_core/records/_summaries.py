"""The nodes' run summaries as a bag holds them (``/rig/run/summary``, RunSummary: JSON)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import DRIVE_LIMIT_KEY, ELECTRICAL, ELECTRICAL_KEY, PORT_TOPIC, SUMMARY_TOPIC
from fosusp_core.errors import BagError

if TYPE_CHECKING:
    from fosusp_core.records._reader import RunData

__all__ = ["run_summaries", "network_of", "network_on_rig", "DriveClamps", "drive_clamps", "clamp_note"]


def run_summaries(run: RunData, run_id: str | None = None) -> dict[str, dict[str, Any]]:
    """Node name -> its summary of the run, from the bag (the last one per node wins).

    Parameters
    ----------
    run : RunData
        A bag read with :func:`fosusp_core.records.read_run`.
    run_id : str, optional
        Keep only the summaries of this run (default the manifest's run id, else all).

    Raises
    ------
    BagError
        If a summary is not a JSON object (a damaged record).
    """
    topic = run.topics.get(SUMMARY_TOPIC)
    if topic is None or topic.count == 0:  # a topic with no message has no fields either
        return {}
    want = run_id if run_id is not None else (run.manifest.run_id if run.manifest is not None else None)
    out: dict[str, dict[str, Any]] = {}
    for rid, node, text in zip(topic["run_id"], topic["node"], topic["summary_json"]):
        if want is not None and str(rid) != want:
            continue
        try:
            doc = json.loads(str(text))
        except json.JSONDecodeError as err:
            raise BagError(f"{run.path}: the {node} summary of run {rid} is not JSON ({err.msg})") from err
        if not isinstance(doc, dict):
            raise BagError(f"{run.path}: the {node} summary of run {rid} is not a JSON object")
        out[str(node)] = doc
    return out


def network_on_rig(run: RunData) -> tuple[str, str] | None:
    """How the strut's network acted on the rig in this run, as the bag records it.

    Parameters
    ----------
    run : RunData
        A bag read with :func:`fosusp_core.records.read_run`.

    Returns
    -------
    (str, str) or None
        One of :data:`fosusp_core.contract.ELECTRICAL` (``"built"`` or ``"emulated"``) and the
        node whose run summary says so (:data:`fosusp_core.contract.ELECTRICAL_KEY`); ``None``
        when no summary says it (a bag written before the summaries did, or one whose run
        ended before its summaries were recorded).

    Raises
    ------
    BagError
        If a summary gives a value that is not one of them, or two summaries disagree.
    """
    said = {node: doc[ELECTRICAL_KEY] for node, doc in run_summaries(run).items() if ELECTRICAL_KEY in doc}
    for node, value in said.items():
        if value not in ELECTRICAL:
            raise BagError(
                f"{run.path}: the {node} summary's {ELECTRICAL_KEY} = {value!r} is not allowed: "
                f"must be one of {', '.join(ELECTRICAL)}"
            )
    if len(set(said.values())) > 1:
        both = ", ".join(f"{node} {value}" for node, value in sorted(said.items()))
        raise BagError(f"{run.path}: its summaries disagree on how the network acted on the rig ({both})")
    return next(((value, node) for node, value in sorted(said.items())), None)


def network_of(run: RunData) -> tuple[str, bool]:
    """How the strut's network acted on the rig, for a model of the run: as the bag records it
    (:func:`network_on_rig`), else by whether its port was measured.

    A bag recorded before the run summaries said it is taken as built when it holds the port's
    voltage and current (``/rig/daq/port``, measured only with a built network), else as emulated.

    Parameters
    ----------
    run : RunData
        A bag read with :func:`fosusp_core.records.read_run`.

    Returns
    -------
    (str, bool)
        ``"built"`` or ``"emulated"``, and whether the bag records it (``False``: taken from the port).

    Raises
    ------
    BagError
        As :func:`network_on_rig`.
    """
    said = network_on_rig(run)
    if said is not None:
        return said[0], True
    port = run.topics.get(PORT_TOPIC)
    measured = port is not None and len(port.sequences.get("current", ())) > 0
    return ("built" if measured else "emulated"), False


@dataclass(frozen=True)
class DriveClamps:
    """The drive current's clamps of a run, as one node's summary records them.

    Attributes
    ----------
    node : str
        The node that clamped (``sim_rig``; on the lab's graph ``daq`` or ``circuit_model``).
    clamps : int
        Current commands clamped to the limit [-].
    samples : int
        Current commands that went through the limit [-].
    limit : float
        The current limit [A].
    peak : float
        The largest |current| asked for [A].
    """

    node: str
    clamps: int
    samples: int
    limit: float
    peak: float


def _count(doc: Any, key: str) -> float | None:
    v = doc.get(key) if isinstance(doc, dict) else None
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def drive_clamps(run: RunData) -> list[DriveClamps]:
    """The nodes whose run summary says the drive current was clamped (clamps > 0), by name.

    Parameters
    ----------
    run : RunData
        A bag read with :func:`fosusp_core.records.read_run`.

    Returns
    -------
    list of DriveClamps
        Empty when no summary counted a clamp, or none records the limit
        (:data:`fosusp_core.contract.DRIVE_LIMIT_KEY`: a bag written before the summaries did).

    Raises
    ------
    BagError
        As :func:`run_summaries`.
    """
    out = []
    for node, doc in sorted(run_summaries(run).items()):
        section = doc.get(DRIVE_LIMIT_KEY)
        clamps, limit = _count(section, "clamps"), _count(section, "limit_A")
        if clamps and limit is not None:
            samples, peak = int(_count(section, "samples") or 0), _count(section, "peak_A") or 0.0
            out.append(DriveClamps(node, int(clamps), samples, limit, peak))
    return out


def clamp_note(run: RunData) -> str:
    """One line for a run whose drive current was clamped; ``""`` for one whose was not.

    The clamp is not a fault (the drive's limit is the last line of defence, on the lab bench
    as on the simulated one), but over the clamped samples the drive did not emulate the
    designed network: a model of the run does not hold there.

    Parameters
    ----------
    run : RunData
        A bag read with :func:`fosusp_core.records.read_run`.

    Returns
    -------
    str
        E.g. ``"the drive current was clamped at its limit ±10 A on 12 of 8000 samples (sim_rig;
        the largest asked 13.2 A): over those the emulated strut is not the designed one"``.

    Raises
    ------
    BagError
        As :func:`run_summaries`.
    """
    parts = [
        f"{c.clamps} of {c.samples} samples ({c.node}; limit ±{c.limit:g} A, the largest asked {c.peak:.3g} A)"
        for c in drive_clamps(run)
    ]
    if not parts:
        return ""
    return (
        f"the drive current was clamped at its limit on {'; '.join(parts)}: over those samples the emulated "
        "strut is not the designed one"
    )
