"""``python -m fosusp_bringup``: the same as the ``fosusp`` launcher, minus the venv step."""

from __future__ import annotations

import os
import sys

from fosusp_bringup.cli import main

rc = main()
launcher_node = sys.modules.get("fosusp_bringup.launcher_node")
if launcher_node is not None and launcher_node.teardown_hung():
    # A deadlocked DDS participant would hang the interpreter's exit (launcher_node.teardown_hung).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)
sys.exit(rc)
