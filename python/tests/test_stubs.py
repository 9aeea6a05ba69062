"""The hand-written stub is the API's documentation: check it against the module."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_stubtest_passes(tmp_path: Path) -> None:
    # From a scratch directory, so that the installed package is the one checked.
    run = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "iemd"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stdout + run.stderr
