"""``fosusp campaign run CAMPAIGN.yaml [--sim] [--resume] [--out DIR]``: run a bench campaign.

The campaign (:mod:`fosusp_core.campaign`) is run through one simulated graph
(:class:`~fosusp_bringup.graph.Graph`) and the recorder (:class:`~fosusp_bringup.recording.Recorder`):
each run goes through the actuator's run control (planning, limit checks, ramps, watchdog,
e-stop), the graph is reconfigured through the lifecycle when the suspension changes, and every
run is recorded into ``DIR/bags/<run_id>/``. ``DIR/campaign.json`` (written atomically after
every run) holds the campaign and each run's status (``completed``, ``failed`` with the
reason, or ``stopped`` by the operator), outcome, cause, run spec, bag and manifest. A failed run
stops the campaign or not by the campaign's ``on_failure``. ``--resume`` skips completed runs and
reruns the others; it refuses (exit 2, nothing written) when a completed run was played otherwise
than the campaign plans it now (its road, speed, suspension file or bench configuration), and
sets aside the recorded runs the campaign no longer plans (:mod:`fosusp_bringup.campaign_resume`).
Ctrl-C (:mod:`fosusp_bringup.operator_stop`) ramps the run in progress to rest, records it
as ``stopped`` and starts no further run; the report of the completed runs is still written. A
second Ctrl-C ends the campaign at once: the run in progress is not recorded, and a report left
in ``DIR/report`` from before is removed (it would no longer say what the index holds; so with
``--no-report``). At the end the report (:mod:`fosusp_bringup.report_cmd`) is written into
``DIR/report`` and its path is the last line printed (``report: DIR/report/report.html``),
unless ``--no-report``. On a terminal the campaign and the run in progress have progress bars
(the run's with its samples of those planned); into a log or a pipe, one line is printed as each
run starts and as it ends (its status, outcome and cause, and its wall time).

Every input is checked before a process starts or a file is written
(:mod:`fosusp_bringup.campaign_check`): relative paths in the campaign file are read from its
folder, and ``--out`` must be new, empty or a campaign folder (it holds ``campaign.json``), as
:func:`fosusp_bringup.fileio.check_output_directory` allows. A folder whose campaign recorded
no run (its graph never came up) starts again without ``--resume``.

Exit codes: 0 every run completed, 1 a run failed, 2 bad input (one line on stderr, ``FILE:LINE:
KEY = VALUE is not allowed: must be ...``, or the completed runs a ``--resume`` would keep differ
from the campaign now; nothing started, nothing written), 130 stopped by the operator (Ctrl-C).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fosusp_core.contract import StopCause

from fosusp_bringup import project_root
from fosusp_bringup.fileio import ConfigError, atomic_write_text

__all__ = ["register", "run_campaign", "INDEX"]

INDEX = "campaign.json"
_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s bench time{postfix} [{elapsed}<{remaining}]"
"""The bars' format; a run's bar has its samples as postfix (``, 1200/2000 samples``)."""


_RUN_DESCRIPTION = """\
Run a campaign (suspensions x roads x speeds x repetitions) on the simulated bench: one graph,
every run through the actuator's limit checks, ramps and watchdog, each recorded to a rosbag2
MCAP bag. Every input is checked before anything starts.

writes (DIR: --out, default out/campaigns/<name>):
  DIR/campaign.json       each run's status (completed, failed with the reason, stopped),
                          outcome, cause, bag and manifest; rewritten atomically after every run
  DIR/bags/<run_id>/      each run's bag (open it with fosusp bag info, Foxglove, ros2 bag)
  DIR/report/report.html  the report (model beside measurement, Table-8 style), unless --no-report

shows a progress bar for the campaign and one for the run in progress [s of bench time, and its
samples] on a terminal; into a log or a pipe (or with --quiet) one line as each run starts and as
it ends; and why a run failed (with --quiet too).

Ctrl-C ramps the run in progress to rest and starts no further run; --resume continues (and says
each stopped or failed run it plays again). A second Ctrl-C ends at once, the run in progress not
recorded; a report from before is then removed (fosusp report DIR writes it again).
--resume refuses a folder whose completed runs were played otherwise than the campaign plans
them now (road, seed, speed, drive file, suspension file, bench configuration): run a changed
campaign into another --out. Recorded runs it no longer plans are kept aside, out of the report.

exit codes: 0 every run completed, 1 a run failed, 2 bad input (one line, nothing written),
130 stopped by the operator
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("campaign", help="run a bench campaign (suspensions x road x speeds x repetitions)")
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    r = actions.add_parser(
        "run",
        help="run every run of a campaign YAML through the graph and record it",
        description=_RUN_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument(
        "campaign", type=Path, metavar="CAMPAIGN.yaml", help="the campaign; its relative paths are read from its folder"
    )
    r.add_argument("--sim", action="store_true", help="simulated bench (the default; the only one here)")
    r.add_argument(
        "--resume",
        action="store_true",
        help="skip completed runs (refused if they differ from the campaign now), rerun failed ones",
    )
    r.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="campaign folder: new, empty or a campaign's (default out/campaigns/<name>)",
    )
    r.add_argument(
        "--config", type=Path, metavar="BENCH.yaml", help="bench configuration (default config/bench_sim.yaml)"
    )
    r.add_argument("--quiet", action="store_true", help="no progress bars: a line per run instead")
    r.add_argument(
        "--no-report",
        action="store_true",
        help="skip the report at the end (`fosusp report DIR` writes it later)",
    )
    r.set_defaults(func=run_campaign)


def _fail(message: str) -> int:
    print(f"fosusp campaign: {' '.join(message.split())}", file=sys.stderr)
    return 2


def _write_index(path: Path, index: dict[str, Any]) -> None:
    atomic_write_text(path, json.dumps(index, indent=1, sort_keys=False) + "\n")


def _open_index(out: Path, name: str, *, resume: bool) -> dict[str, Any]:
    """The campaign index already in ``out`` (empty for a new campaign).

    An index without a recorded run (its graph never came up) holds nothing to keep: the
    campaign starts again, with or without ``--resume``. Runs set aside (``not_planned``) count
    as recorded.

    Raises
    ------
    OutputError
        One line: ``out`` holds runs of this campaign and ``--resume`` was not given, holds
        another campaign, or its index cannot be read.
    """
    from fosusp_bringup.fileio import OutputError

    index_path = out / INDEX
    if not index_path.exists():
        return {}
    try:
        index = json.loads(index_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise OutputError(f"{index_path}: cannot read the campaign index: {e}") from e
    if not isinstance(index, dict) or not (index.get("runs") or index.get("not_planned")):
        return {}
    if not resume:
        raise OutputError(f"{out} holds a campaign already: use --resume to continue it, or another --out")
    if index.get("name") != name:
        raise OutputError(f"{index_path} is campaign {index.get('name')!r}, not {name!r}")
    return index


def run_campaign(args: argparse.Namespace) -> int:
    from fosusp_core.campaign import CampaignError, load_campaign
    from fosusp_core.errors import BagError
    from fosusp_core.records import read_run, sha256_file

    from fosusp_bringup.campaign_check import check_campaign
    from fosusp_bringup.campaign_resume import ResumeError, plan_resume
    from fosusp_bringup.fileio import OutputError, check_output_directory
    from fosusp_bringup.graph_config import default_config_path
    from fosusp_bringup.graph_error import GraphError
    from fosusp_bringup.network_check import warn_spec

    # Every input is checked, and the output folder and what it holds, before a process starts
    # or a file is written.
    try:
        campaign = load_campaign(args.campaign)
        cfg_path = args.config or default_config_path()
        _check_config_option(args.config)
        checked = check_campaign(campaign, cfg_path)
        cfg = checked.config
        for spec in dict.fromkeys(campaign.suspensions.values()):
            warn_spec("campaign", spec)
        out = Path(args.out) if args.out else project_root() / "out" / "campaigns" / campaign.name
        check_output_directory(out, marker=INDEX, what="a fosusp campaign")
        index = _open_index(out, campaign.name, resume=args.resume)
        bench_sha = sha256_file(cfg_path)
        plan = plan_resume(
            index,
            campaign,
            bench_sha=bench_sha,
            campaign_file=args.campaign,
            bench_config=cfg_path,
            index_path=out / INDEX,
        )
    except (CampaignError, ConfigError, OutputError, ResumeError, BagError) as e:
        return _fail(str(e))
    index_path = out / INDEX
    resumed = bool(index)
    for line in checked.warnings:  # a clamped run still runs: not a test of the designed strut, and flagged after
        print(f"fosusp campaign: warning: {line}", file=sys.stderr)
    _describe(index, campaign, source=Path(args.campaign), bench_config=cfg_path)
    index["predicted_drive_current"] = checked.drive_current  # beside each run's counted clamps
    runs: dict[str, Any] = plan.runs
    index["runs"] = runs
    index.pop("not_planned", None)
    if plan.not_planned:
        index["not_planned"] = plan.not_planned
    todo = [r for r in campaign.runs if r.run_id not in plan.kept]
    if resumed:
        _say_what_is_kept(campaign, plan, todo=len(todo), campaign_file=args.campaign, index=index_path)
    _say_replayed(out / "bags", todo, runs)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        return _fail(f"--out {out}: cannot create the folder: {e.strerror or e}")
    _write_index(index_path, index)
    ending = _Ending()
    try:
        ending = _run_all(args, campaign, cfg, out, todo, index, index_path, bench_sha, read_run)
    except GraphError as e:  # bringing the graph up or down: no run was in progress
        _write_index(index_path, index)
        print(f"fosusp campaign: graph error: {' '.join(str(e).split())}", file=sys.stderr)
    count = {s: sum(1 for r in runs.values() if r.get("status") == s) for s in ("completed", "failed", "stopped")}
    done = count["completed"]
    _say_how_it_ended(
        campaign.name, count=count, planned=len(campaign.runs), stopped=ending.stopped, runs=runs, index=index_path
    )
    if ending.interrupted or args.no_report or not done:
        if todo:  # the index changed: a report left from before would not say what it holds now
            _drop_stale_report(out, interrupted=ending.interrupted)
        report_failed = False
    else:
        report_failed = _write_report(out)
    if ending.stopped is not None or ending.interrupted:
        return 130
    return 1 if count["failed"] or done < len(campaign.runs) or report_failed else 0


def _drop_stale_report(out: Path, *, interrupted: bool) -> None:
    """Remove the report an earlier call wrote into ``out``: it no longer matches the campaign's index.

    Said in one line, with how to write the report of the index as it is now.
    """
    import shutil

    folder = out / "report"
    how = f"fosusp report {out} writes it"
    if not folder.exists():
        if interrupted:
            print(f"fosusp campaign: no report written: {how}", file=sys.stderr)
        return
    shutil.rmtree(folder)
    print(
        f"fosusp campaign: report not rewritten: {folder} removed, it no longer matched {INDEX}; {how}", file=sys.stderr
    )


def _check_config_option(path: Any) -> None:
    """A ``--config`` file that does not read is blamed on the option (as ``fosusp up`` does)."""
    from fosusp_bringup.graph_config import load_config

    if path is None:
        return
    try:
        load_config(path)
    except ConfigError as e:
        raise ConfigError(f"--config {e}") from e


def _describe(index: dict[str, Any], campaign: Any, *, source: Path, bench_config: Path) -> None:
    """Put what the campaign is into its index (a resumed one gets it again, unchanged)."""
    index.update(
        name=campaign.name,
        source=str(source.resolve()),  # the report reads its bench overrides from anywhere
        reference=campaign.reference,
        on_failure=campaign.on_failure,
        suspensions=campaign.suspensions,
        speeds=list(campaign.speeds),
        repetitions=campaign.repetitions,
        roads=campaign.roads,
        has_bump=campaign.has_bump,
        planned=[r.run_id for r in campaign.runs],
        bench_config=str(bench_config),
    )


def _say_replayed(bags: Path, todo: list[Any], recorded: Mapping[str, Any]) -> None:
    """Say which runs are played again: a rerun replaces a failed or stopped run's bag.

    Each run the index (``recorded``) holds is said to be played again, with how it ended
    (:func:`~fosusp_bringup.campaign_resume.replayed_line`), one line on stdout. A bag whose run
    the index holds no entry of is a partial one (a second Ctrl-C interrupted its run before it
    was recorded): its replacement is said, one line on stderr. Each old bag is removed only when
    its run starts (:func:`_replace_bag`): a resume that fails to bring the graph up, or is
    interrupted, loses no bag of a run it did not play.
    """
    from fosusp_bringup.campaign_resume import replayed_line

    for r in todo:
        bag = bags / r.run_id
        entry = recorded.get(r.run_id)
        if isinstance(entry, Mapping):
            print(f"fosusp campaign: {replayed_line(r.run_id, entry, bag=bag.exists())}", flush=True)
        if not bag.exists():
            continue
        if r.run_id not in recorded:
            print(
                f"fosusp campaign: run {r.run_id} was interrupted before it was recorded: its partial bag {bag} "
                f"({_recorded_outcome(bag)}) is replaced by the run played again",
                file=sys.stderr,
            )


def _replace_bag(bag: Path) -> None:
    """Remove the bag an earlier attempt of the run about to start left (the recorder writes a new one)."""
    import shutil

    if bag.exists():
        shutil.rmtree(bag)


def _recorded_outcome(bag: Path) -> str:
    """What a bag's manifest says of how its recording ended (``its recorder says aborted``)."""
    from fosusp_core.errors import BagError
    from fosusp_core.records import read_run

    try:
        manifest = read_run(bag, topics=()).manifest
    except (BagError, OSError, ValueError, KeyError):
        return "unreadable"
    return "no manifest" if manifest is None else f"its recorder says {manifest.outcome}"


def _say_what_is_kept(campaign: Any, plan: Any, *, todo: int, campaign_file: Path, index: Path) -> None:
    """A resumed campaign's first lines: the completed runs it keeps, and the recorded ones it no longer plans."""
    kept, planned = len(plan.kept), len(campaign.runs)
    # flush: stdout into a log is block-buffered, and its lines belong before the runs' own on stderr
    print(f"fosusp campaign: resuming {campaign.name}: {kept} of {planned} runs completed, {todo} to run", flush=True)
    if plan.not_planned:
        n = len(plan.not_planned)
        ids = list(plan.not_planned)
        shown = ", ".join(ids[:3]) + (f" and {n - 3} more" if n > 3 else "")
        print(
            f"fosusp campaign: warning: {n} recorded run{'s' if n != 1 else ''} ({shown}) {'are' if n != 1 else 'is'} "
            f"not in {campaign_file} now: kept under not_planned in {index}, with {'their' if n != 1 else 'its'} "
            "bag, and left out of the report",
            file=sys.stderr,
        )


def _say_how_it_ended(
    name: str, *, count: dict[str, int], planned: int, stopped: str | None, runs: dict[str, Any], index: Path
) -> None:
    """The campaign's closing lines: runs completed, failed and stopped, an operator's stop, no report.

    ``stopped`` is the run the operator's stop came in (``""``: before the first), None without one;
    the stop came during that run if it ended stopped, after it if it ended otherwise.
    """
    done, failed = count["completed"], count["failed"]
    tally = f"{done}/{planned} runs completed, {failed} failed, {count['stopped']} stopped"
    print(f"fosusp campaign: {name}: {tally}; {index}", flush=True)
    if stopped is not None:
        when = "before the first run"
        if stopped:
            when = f"{'during' if runs.get(stopped, {}).get('status') == 'stopped' else 'after'} run {stopped}"
        print(f"fosusp campaign: stopped by the operator {when}: --resume continues it", file=sys.stderr)
    if not done and failed:
        print(f"fosusp campaign: no run completed, so no report: why each failed is above and in {index}", flush=True)
    if stopped is None and done < planned:
        print("fosusp campaign: --resume runs the failed and the remaining runs", file=sys.stderr)


def _write_report(out: Path) -> bool:
    """Write the campaign's report into ``out/report`` (replacing an older one); True if that failed.

    A report of the runs that completed is written even when some failed: it lists the failed
    ones with their reasons, which is what the lab needs to decide on a ``--resume``.
    """
    import shutil

    from fosusp_bringup.campaign_report import ReportError, load_campaign_results, write_campaign_report
    from fosusp_bringup.fileio import OutputError

    folder = out / "report"
    t0 = time.perf_counter()
    try:
        res = load_campaign_results(out)
        if folder.exists():
            shutil.rmtree(folder)
        path = write_campaign_report(res, folder)
    except (ReportError, OutputError) as e:
        print(f"fosusp campaign: the report could not be written: {' '.join(str(e).split())}", file=sys.stderr)
        return True
    print(f"fosusp campaign: report of {len(res.runs)} run(s) in {time.perf_counter() - t0:.1f} s")
    print(f"report: {path}", flush=True)
    return False


@dataclass(frozen=True)
class _Ending:
    """How the series of runs ended besides its runs' own ends.

    ``stopped`` is the run the operator's stop (a first Ctrl-C) came in (``""``: before the
    first), None without one (see :func:`_say_how_it_ended`); ``interrupted`` that a second
    Ctrl-C ended it at once, the run in progress not recorded.
    """

    stopped: str | None = None
    interrupted: bool = False


@dataclass
class _Progress:
    """How a campaign shows its runs: bars on a terminal, else one plain line as each starts and ends.

    A log or a pipe gets no bars (their carriage returns would fill it), and without the lines
    it would get nothing for the minutes a campaign runs.
    """

    bar: Any
    """The campaign's bar [s of road] (tqdm; disabled without ``bars``)."""
    bars: bool
    """Bars are shown: stderr is a terminal and ``--quiet`` was not given."""
    of: int
    """Runs to play."""
    playing: str | None = None
    """The run in progress, until its entry is in the index."""

    def started(self, k: int, run: Any) -> None:
        if not self.bars:
            print(f"fosusp campaign: run {k + 1}/{self.of} {run.run_id}: started ({run.duration:g} s of road)",
                  file=sys.stderr, flush=True)  # fmt: skip

    def ended(self, k: int, run: Any, entry: Mapping[str, Any]) -> None:
        if self.bars:
            return
        status = str(entry["status"])
        why = ", ".join(str(entry[k]) for k in ("outcome", "cause") if entry[k] not in (status, "finished", "none"))
        why = f" ({why})" if why else ""
        wall = f"{float(entry.get('wall_time_s') or 0.0):.1f} s wall"
        print(
            f"fosusp campaign: run {k + 1}/{self.of} {run.run_id}: {status}{why}, {wall}", file=sys.stderr, flush=True
        )


def _run_all(
    args: argparse.Namespace,
    campaign: Any,
    cfg: Any,
    out: Path,
    todo: list[Any],
    index: dict[str, Any],
    index_path: Path,
    bench_sha: str,
    read_run: Any,
) -> _Ending:
    """Play the runs ``todo`` into ``index["runs"]``; how the series ended (:class:`_Ending`).

    A second Ctrl-C (:class:`KeyboardInterrupt`) ends it at once: the bars are closed first, so
    that what is said next starts on a line of its own, then the graph is brought down.
    """
    from tqdm import tqdm

    from fosusp_bringup.operator_stop import OperatorStop
    from fosusp_bringup.session import BenchSession

    if not todo:
        return _Ending()
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    bars = not args.quiet and sys.stderr.isatty()
    bar = tqdm(
        total=sum(r.duration for r in todo), desc=f"campaign {campaign.name}", disable=not bars, position=0,
        bar_format=_FORMAT,
    )  # fmt: skip
    progress = _Progress(bar=bar, bars=bars, of=len(todo))
    try:
        with BenchSession(cfg, out=out, env=env) as bench, OperatorStop(announce=tqdm.write) as operator:
            try:
                return _play_all(bench, operator, campaign, todo, index, index_path, bench_sha, read_run, progress)
            except KeyboardInterrupt:
                bar.close()
                what = f"during run {progress.playing}: it is not recorded" if progress.playing else "between runs"
                print(f"fosusp campaign: interrupted (a second Ctrl-C) {what}; the graph is brought down",
                      file=sys.stderr, flush=True)  # fmt: skip
                return _Ending(interrupted=True)
    finally:
        bar.close()


def _play_all(
    bench: Any,
    operator: Any,
    campaign: Any,
    todo: list[Any],
    index: dict[str, Any],
    index_path: Path,
    bench_sha: str,
    read_run: Any,
    progress: _Progress,
) -> _Ending:
    """The run loop of :func:`_run_all`: each run played, recorded in the index, and said."""
    from tqdm import tqdm

    from fosusp_bringup.campaign_resume import with_attempts
    from fosusp_bringup.graph_error import GraphError

    runs = index["runs"]
    current = campaign.runs[0].suspension_spec
    done = 0.0  # road seconds of the runs before this one [s]
    last = ""  # the run played last
    for k, run in enumerate(todo):
        if operator.requested:
            return _Ending(stopped=last)
        if run.suspension_spec != current:
            bench.set_suspension(run.suspension_spec)
            current = run.suspension_spec
        if k == 0:  # rate and time left from the first run on, not from the graph's bring-up
            progress.bar.reset(total=progress.bar.total)
        manifest = _run_manifest(run, campaign.name, bench_sha)
        last = progress.playing = run.run_id
        _replace_bag(bench.out / "bags" / run.run_id)
        progress.started(k, run)
        try:
            played = _one_run(bench, run, manifest, progress, operator=operator, base=done, restart=k == 0)
        except GraphError as e:  # the graph broke under the run: it failed, and no other can start
            entry = runs[run.run_id] = with_attempts(runs.get(run.run_id), _graph_failure(run, e, bench=campaign.bench))
            _write_index(index_path, index)
            progress.playing = None
            progress.ended(k, run, entry)
            tqdm.write(f"run {run.run_id} failed: {entry['reason']}", file=sys.stderr)
            break
        done += run.duration
        entry = _index_entry(run, played, out=bench.out, stopped=operator.requested, read_run=read_run,
                             bench=campaign.bench)  # fmt: skip
        entry = runs[run.run_id] = with_attempts(runs.get(run.run_id), entry)
        _write_index(index_path, index)
        progress.playing = None
        progress.ended(k, run, entry)
        if operator.requested:
            return _Ending(stopped=run.run_id)
        if entry["status"] == "failed":
            # Said with --quiet too: it hides the bars, never why a run failed.
            tqdm.write(f"run {run.run_id} failed: {' '.join(entry['reason'].split())}", file=sys.stderr)
            if campaign.on_failure == "stop":
                break
    return _Ending()


def _run_manifest(run: Any, campaign: str, bench_sha: str) -> dict[str, Any]:
    """What the run's bag manifest says of it besides its id, times and outcome."""
    return {
        "speed": run.speed,
        "road_seed": run.seed,
        "suspension": {"name": run.suspension, "spec": run.suspension_spec},
        "bench_config_sha256": bench_sha,
        "extra": {"campaign": campaign, "repetition": run.repetition, "road": run.spec["road"]},
    }


def _run_identity(run: Any, bench: dict[str, Any]) -> dict[str, Any]:
    """What the campaign index says of a planned run whatever became of it.

    ``run_spec`` is the spec as given to the actuator and ``bench_overrides`` the campaign's
    ``bench:`` (``bench``): a resumed campaign compares them with its plan
    (:mod:`fosusp_bringup.campaign_resume`).
    """
    return {
        "suspension": run.suspension,
        "road": run.road,
        "road_type": run.spec["road"]["type"],
        "speed": run.speed,
        "repetition": run.repetition,
        "seed": run.seed,
        "run_spec": run.spec,
        "bench_overrides": bench,
    }


def _graph_failure(run: Any, error: Exception, *, bench: dict[str, Any]) -> dict[str, Any]:
    """The campaign index's entry of a run the bench graph failed under (no bag to read)."""
    from fosusp_bringup.graph_error import GraphError, GraphFailure

    return {
        "status": "failed",
        "outcome": "graph error",  # not a run's end: the launcher lost the graph under it
        "cause": StopCause.NONE.label,
        "reason": f"graph error: {' '.join(str(error).split())}",
        "failure": error.failure.label if isinstance(error, GraphError) else GraphFailure.OTHER.label,
        **_run_identity(run, bench),
        "bag": "",
        "wall_time_s": 0.0,
        "manifest": {},
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }


def _index_entry(
    run: Any, played: Any, *, out: Path, stopped: bool, read_run: Any, bench: dict[str, Any]
) -> dict[str, Any]:
    """The campaign index's entry of a played run: its status, why, and its bag's manifest.

    ``played`` is what :func:`_one_run` returns; ``stopped`` that the operator asked for a stop;
    ``bench`` the campaign's ``bench:`` overrides.
    """
    from fosusp_bringup.campaign_results import STOPPED
    from fosusp_bringup.session import RunOutcome

    outcome, cause, reason, bag, wall = played
    # A run stopped on request ends "finished" too, but it did not play its whole road: its
    # outcome is "stopped", as its bag's manifest says (fosusp_core.records.run_end).
    status = "completed" if outcome is RunOutcome.FINISHED and cause is StopCause.NONE else "failed"
    if outcome is RunOutcome.FINISHED and cause is StopCause.STOP_REQUEST:
        outcome = STOPPED
        if stopped:
            status = STOPPED
    try:
        m = read_run(bag).manifest
        man = m.as_dict() if m is not None else {}
    except Exception as e:  # a bag that does not read is a failed run, with why
        status, man, reason = "failed", {}, f"bag unreadable: {e}"
    return {
        "status": status,
        "outcome": outcome,
        "cause": cause.label,
        "reason": reason if status != "completed" else "",
        **_run_identity(run, bench),
        "bag": str(bag.relative_to(out)),
        "wall_time_s": wall,
        "manifest": man,
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }


def _advance(bar: Any, target: float) -> None:
    """Move ``bar`` to ``target``, never back and never past its total.

    Set, not summed: a campaign's deltas summed in floating point end a few ulp past the total,
    and tqdm then warns ("clamping frac") and shows a negative time left.
    """
    target = min(target, float(bar.total))
    if target > bar.n:
        bar.update(target - bar.n)
        bar.n = target


def _one_run(
    bench: Any,
    run: Any,
    manifest: dict[str, Any],
    progress: _Progress,
    *,
    operator: Any,
    base: float = 0.0,
    restart: bool = False,
) -> Any:
    """Play one run and follow it on the campaign's bar (at ``base`` road seconds) and its own.

    ``operator`` (an :class:`~fosusp_bringup.operator_stop.OperatorStop`) turns a Ctrl-C into a
    smooth stop of the run. The run's bar counts its rate and time left from the run's first
    motion on, not from its start-up; so does the campaign's with ``restart`` (the campaign's
    first run: not from the graph's bring-up either). A run that ends moves the campaign's bar
    to its end; a run the operator stopped leaves it where the run got to.

    Returns ``(outcome, cause, reason, bag, wall time [s])``, the cause a
    :class:`~fosusp_core.contract.StopCause`; a refused run is an outcome too, with its bag.
    """
    from tqdm import tqdm

    from fosusp_bringup.session import RunOutcome, RunProgress, RunRefused
    from fosusp_bringup.status_stream import samples_text

    bar = progress.bar
    road = run.duration
    bars: dict[str, Any] = {}
    moving = False

    def follow(p: RunProgress) -> None:
        nonlocal moving
        operator.forward(bench)
        # The campaign bar counts road seconds, the run's bar the actuator's (its planned duration,
        # the road's rounded to whole samples): the campaign bar moves by the run's share done.
        inner = bars.get("run")
        if inner is None:
            inner = bars["run"] = tqdm(
                total=p.duration,
                desc=run.run_id,
                leave=False,
                disable=not progress.bars,
                position=1,
                bar_format=_FORMAT,
            )
        if not moving and p.bench_time > 0:
            moving = True
            inner.reset(total=p.duration)
            if restart:
                bar.reset(total=bar.total)
        inner.set_postfix_str(samples_text(p), refresh=False)  # shown with the bench time's update
        if p.bench_time > inner.n:
            inner.update(p.bench_time - inner.n)
        share = road / p.duration if p.duration > 0 else 0.0
        _advance(bar, base + min(road, share * p.bench_time))

    t0 = time.perf_counter()
    try:
        record = bench.run(run.spec, run_id=run.run_id, manifest=manifest, on_progress=follow)
        played = record.outcome, record.cause, record.reason, record.bag, record.wall_time
    except RunRefused as e:
        played = RunOutcome.REFUSED, StopCause.NONE, str(e), e.bag, time.perf_counter() - t0
    finally:
        if "run" in bars:
            bars["run"].close()
    if not operator.requested:  # a stopped run's remaining road was never played
        _advance(bar, base + road)
    return played
