"""Shared fixtures: the recordings beside the clone, and the built CLI."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data"


def data_file(rel: str) -> Path:
    """A recording in ../shared/data, or a skip that says where it was looked for."""
    p = DATA / rel
    if not p.exists():
        pytest.skip(f"{p} not found (the shared recordings are not beside this clone)")
    return p


def iemd_cli() -> Path:
    """The iemd binary: $IEMD_BIN, else target/debug/iemd (which `cargo test
    --workspace` in scripts/test has just built), else target/release/iemd."""
    env = os.environ.get("IEMD_BIN")
    if env:
        return Path(env)
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "iemd"
        if p.exists():
            return p
    pytest.skip("the iemd binary is not built (cargo build -p iemd-cli)")
