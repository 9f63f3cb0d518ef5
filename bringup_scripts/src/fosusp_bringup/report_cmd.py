"""``fosusp report FOLDER [--out DIR] [--speed V]``: the report of a recorded campaign, or of one run's bag.

Reads ``FOLDER/campaign.json`` and every completed run's bag offline (no ROS runtime), or, when
``FOLDER`` is a single bag (``fosusp up --run`` leaves one), that run as a campaign of one, and
writes ``report.html`` (self-contained), ``report.md``, ``tables/*.csv``, ``figures/*.png``
and ``results.json`` into ``DIR`` (default ``FOLDER/report`` for a campaign, ``BAG-report``
beside a bag, so the bag folder holds only the bag), atomically: a failure leaves no report
folder behind (see :mod:`fosusp_bringup.campaign_report`). ``--speed V`` [m/s] gives the road
speed of a single bag whose run spec gives none (a drive file's run).

Exit codes: 0 written (last line ``report: <path of report.html>``), 2 bad input (one line on
stderr).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["register", "run"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "report",
        help="tables and figures of a recorded campaign or one run's bag (HTML, Markdown, CSV), offline",
        description="Report of a campaign folder written by `fosusp campaign run`, or of one run's bag "
        "(e.g. from `fosusp up --sim --run SPEC`): RMS of body "
        "acceleration [m/s^2], working space [m] and tyre load [N] per suspension and speed (mean "
        "± std over repetitions, change against the reference [%]) beside the model on the measured drive "
        "and on the requested road, the split of their gap, time histories, PSDs, "
        "transmissibility with coherence, bump peak-to-peak values, failed runs and manifests.",
    )
    p.add_argument(
        "campaign_dir", type=Path, metavar="FOLDER", help="campaign folder (holds campaign.json) or a run's bag folder"
    )
    p.add_argument(
        "--out", type=Path, metavar="DIR", help="report folder (default FOLDER/report; for a bag, BAG-report beside it)"
    )
    p.add_argument(
        "--speed",
        type=float,
        metavar="V",
        help="road speed [m/s] of a single bag whose run spec gives none (a drive file's run); not for a campaign",
    )
    p.set_defaults(func=run)


def _fail(message: str) -> int:
    print(f"fosusp report: {' '.join(message.split())}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from fosusp_bringup.campaign_report import ReportError, is_bag, load_campaign_results, write_campaign_report
    from fosusp_bringup.fileio import OutputError, check_output_directory

    folder = Path(args.campaign_dir)
    if args.out is not None:
        out = Path(args.out)
    elif is_bag(folder):  # its report goes beside it: the bag folder holds only the bag
        bag = folder.parent if folder.is_file() else folder
        out = bag.parent / f"{bag.name}-report"
    else:
        out = folder / "report"
    try:
        res = load_campaign_results(folder, speed=args.speed)
        check_output_directory(out)
        path = write_campaign_report(res, out)
    except (ReportError, OutputError) as e:
        return _fail(str(e))
    print(f"fosusp report: {res.name}: {res.tally()}")
    print(f"report: {path}")
    return 0
