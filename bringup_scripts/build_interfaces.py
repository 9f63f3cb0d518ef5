"""Build ros_ws/src/fosusp_interfaces and install it into the running venv.

Run by the ``fosusp`` launcher with the venv's interpreter whenever the interface files
change. The ROS 2 wheels ship CMake exports that still name the wheel builder's Python
prefix; those paths are rewritten to this venv's before configuring (see
docs/ROS.md, "Building the project's interfaces").
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

BUILDER_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
BUILDER_NUMPY = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


def _fix_cmake_exports(prefix: Path) -> int:
    import numpy as np

    here_include = sysconfig.get_paths()["include"]
    here_numpy = np.get_include()
    fixed = 0
    for path in (prefix / "share").rglob("*.cmake"):
        text = path.read_text(errors="surrogateescape")
        if BUILDER_INCLUDE not in text and BUILDER_NUMPY not in text:
            continue
        text = text.replace(BUILDER_NUMPY, here_numpy).replace(BUILDER_INCLUDE, here_include)
        path.write_text(text, errors="surrogateescape")
        fixed += 1
    return fixed


def main() -> int:
    root = Path(__file__).resolve().parents[1]
    src = root / "ros_ws" / "src" / "fosusp_interfaces"
    prefix = Path(sys.prefix)
    if shutil.which("cmake") is None:
        print("fosusp: cmake is needed to build the ROS interfaces (apt-get install cmake)", file=sys.stderr)
        return 2
    fixed = _fix_cmake_exports(prefix)
    if fixed:
        print(f"fosusp: rewrote the wheel builder's Python paths in {fixed} CMake export files", file=sys.stderr)
    env = dict(os.environ)
    env["CMAKE_PREFIX_PATH"] = str(prefix)
    env["AMENT_PREFIX_PATH"] = str(prefix)
    env["PYTHONPATH"] = sysconfig.get_paths()["purelib"]
    with tempfile.TemporaryDirectory(prefix="fosusp-interfaces-") as build:
        steps = [
            [
                "cmake",
                "-S",
                str(src),
                "-B",
                build,
                f"-DCMAKE_INSTALL_PREFIX={prefix}",
                f"-DPython3_EXECUTABLE={sys.executable}",
                "-DBUILD_TESTING=OFF",
                "-DCMAKE_BUILD_TYPE=Release",
            ],
            ["cmake", "--build", build, "-j", str(os.cpu_count() or 2)],
            ["cmake", "--install", build],
        ]
        for cmd in steps:
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-30:])
                print(f"fosusp: building fosusp_interfaces failed at `{' '.join(cmd[:2])}`:\n{tail}", file=sys.stderr)
                return proc.returncode
    print("fosusp: fosusp_interfaces built and installed into the venv", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
