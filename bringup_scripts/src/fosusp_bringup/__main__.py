"""``python -m fosusp_bringup``: the same as the ``fosusp`` launcher, minus the venv step."""

from __future__ import annotations

import os
import sys

from fosusp_bringup.cli import main

rc = main()
graph = sys.modules.get("fosusp_bringup.graph")
if graph is not None and graph.teardown_hung():
    # A deadlocked DDS participant would hang the interpreter's exit (graph.teardown_hung).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)
sys.exit(rc)
