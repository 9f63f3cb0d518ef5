"""The nodes' run summaries as a bag holds them (``/rig/run/summary``, RunSummary: JSON)."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import SUMMARY_TOPIC
from fosusp_core.errors import BagError

if TYPE_CHECKING:
    from fosusp_core.records._reader import RunData

__all__ = ["run_summaries"]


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
    if topic is None:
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
