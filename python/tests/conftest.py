"""Shared fixtures: the recordings beside the clone, and the built CLI."""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (CI runs on a fresh
# clone, with no example database, and must not pass or fail by chance);
# IEMD_HYPOTHESIS=explore draws new ones, to look for failures. A failure
# found that way is pinned as an @example of its test.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("IEMD_HYPOTHESIS", "repeatable"))

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data"


def data_file(rel: str) -> Path:
    """A recording in ../shared/data, or a skip that says where it was looked for."""
    p = DATA / rel
    if not p.exists():
        pytest.skip(f"{p} not found (the shared recordings are not beside this clone)")
    return p


def iemd_cli() -> Path:
    """The iemd binary built from this checkout.

    $IEMD_BIN when set (e.g. an installed ``iemd``); otherwise
    ``cargo build -p iemd-cli --bin iemd`` (debug profile, as the e2e tests in
    tests/ use; a no-op after ``cargo test --workspace`` in scripts/test) and
    the executable path cargo reports, which follows CARGO_TARGET_DIR and is
    never a stale binary left by an older build. Skips, saying so, when cargo
    is not on the PATH; a failed build fails the test.
    """
    env = os.environ.get("IEMD_BIN")
    if env:
        p = Path(env)
        if not p.exists():
            pytest.fail(f"IEMD_BIN={env} does not exist")
        return p
    return _cargo_built_cli()


@functools.cache
def _cargo_built_cli() -> Path:
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not on the PATH and IEMD_BIN is not set: no iemd binary to compare with")
    run = subprocess.run(
        [cargo, "build", "-p", "iemd-cli", "--bin", "iemd", "--message-format=json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        pytest.fail(f"cargo build -p iemd-cli failed:\n{run.stderr[-3000:]}")
    for line in run.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and \
                msg["target"]["name"] == "iemd":
            return Path(msg["executable"])
    pytest.fail("cargo build -p iemd-cli reported no iemd executable")
