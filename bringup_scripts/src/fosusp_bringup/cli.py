"""Command-line front end: one sub-command per module, each with its own ``--help``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

from fosusp_bringup import checks_cmd, demo_cmd, simulate_cmd

EXIT_USAGE = 2  # bad input, as argparse itself uses

_DESCRIPTION = """\
fosusp: the open bench stack for fractional-order mechatronic inerter-spring-damper (ISD)
suspensions. All quantities are SI (m, s, kg, N, ohm, F, H) unless a name says otherwise.
"""


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose usage errors are two lines: the error, then where help is.

    The full usage block argparse prints would bury the one line that says what was wrong;
    sub-parsers inherit this class through ``add_subparsers``.
    """

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n(see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fosusp", description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in _command_modules():
        module.register(sub)
    return parser


def _command_modules() -> list[checks_cmd.CommandModule]:
    from fosusp_bringup import (
        bag_cmd,
        campaign_cmd,
        emulation_cmd,
        identify_cmd,
        replay_cmd,
        report_cmd,
        sweep_cmd,
        synthesize_cmd,
        topics_cmd,
        up_cmd,
        validate_cmd,
    )

    modules = [checks_cmd, simulate_cmd, demo_cmd, sweep_cmd, synthesize_cmd, bag_cmd, replay_cmd, up_cmd]
    return [*modules, campaign_cmd, report_cmd, validate_cmd, emulation_cmd, identify_cmd, topics_cmd]


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    # `fosusp test -k road -x` hands unknown options to pytest; every other command is strict.
    args, extra = parser.parse_known_args(argv)
    if extra:
        if not getattr(args, "accepts_extra", False):
            # Named by the sub-command that refused them, whose --help lists what it takes.
            actions = (getattr(args, d, None) for d in ("action", "bag_action", "emulation_action"))
            words = [str(args.command), *(str(a) for a in actions if a)]
            prog = " ".join(["fosusp", *words])
            print(f"{prog}: error: unrecognized arguments: {' '.join(extra)}\n(see '{prog} --help')", file=sys.stderr)
            return EXIT_USAGE
        args.pytest_args = [*extra, *args.pytest_args]
    try:
        rc: int = args.func(args)
    except KeyboardInterrupt:
        print("fosusp: interrupted", file=sys.stderr)
        return 130
    return rc
