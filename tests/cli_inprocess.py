"""The ``fosusp`` command run inside the test process: ``cli.main`` with its own cwd, env and streams.

A ``python -m fosusp_bringup`` child costs about a second of CPU to import numpy, scipy and the
CLI; the suite runs a few hundred command lines. Commands that bring up no graph run here
instead, through the same ``main`` the console script calls. Each file that does so keeps at
least one real subprocess for the entry point itself.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
from collections.abc import Iterator, Mapping
from pathlib import Path
from unittest import mock

from fosusp_bringup.cli import main

ROOT = Path(__file__).resolve().parents[1]


@contextlib.contextmanager
def _working_directory(cwd: Path) -> Iterator[None]:
    before = Path.cwd()
    os.chdir(cwd)
    try:
        yield
    finally:
        os.chdir(before)


def run_fosusp(
    *args: str | Path, cwd: Path = ROOT, env: Mapping[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """Run ``fosusp ARGS`` in this process and return what a subprocess run would have.

    Parameters
    ----------
    *args
        The command line after ``fosusp``.
    cwd
        Working directory for the command (restored afterwards).
    env
        Variables set for the command's duration, on top of ``os.environ`` (restored afterwards).

    Returns
    -------
    subprocess.CompletedProcess
        ``returncode`` (``SystemExit`` codes included, as argparse raises them), ``stdout`` and
        ``stderr`` as text.
    """
    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    variables = {"FOSUSP_ROOT": str(ROOT), **(env or {})}
    with (
        mock.patch.dict(os.environ, variables),
        _working_directory(cwd),
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
    ):
        try:
            code: int | str | None = main(argv)
        except SystemExit as stop:
            code = stop.code
    if isinstance(code, str):  # sys.exit("message") prints the message and exits 1
        err.write(code + "\n")
        code = 1
    return subprocess.CompletedProcess(["fosusp", *argv], int(code or 0), out.getvalue(), err.getvalue())
