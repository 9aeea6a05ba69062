"""The package's surface: what dir() shows, how a bad option value is told,
and the one version (the Cargo workspace's) everywhere."""

from __future__ import annotations

import importlib.metadata
import inspect
import re
import subprocess
from pathlib import Path

import pytest

import iemd
from conftest import iemd_cli

ROOT = Path(__file__).resolve().parents[2]


def cargo_version() -> str:
    """``version`` of ``[workspace.package]`` in the top-level Cargo.toml."""
    text = (ROOT / "Cargo.toml").read_text()
    section = re.search(r"^\[workspace\.package\]\n(.*?)(?=^\[|\Z)", text, re.M | re.S)
    assert section, "no [workspace.package] in Cargo.toml"
    m = re.search(r'^version\s*=\s*"([^"]+)"', section.group(1), re.M)
    assert m, "no version in [workspace.package]"
    return m.group(1)


def test_dir_is_the_public_api_and_dunders() -> None:
    dunders = {n for n in vars(iemd) if n.startswith("__") and n.endswith("__")}
    assert dir(iemd) == sorted(set(iemd.__all__) | dunders)
    for name in ("np", "json", "os", "Any", "Literal", "ArrayLike", "NDArray", "annotations", "_iemd"):
        assert name not in dir(iemd)


def test_all_names_exactly_the_public_definitions() -> None:
    assert len(iemd.__all__) == len(set(iemd.__all__))
    for name in iemd.__all__:
        assert hasattr(iemd, name), name
    defined = {
        name for name, obj in vars(iemd).items()
        if not name.startswith("_") and (inspect.isfunction(obj) or inspect.isclass(obj))
        and obj.__module__ == "iemd"
    }
    assert defined == set(iemd.__all__) - {"__version__"}


def test_unknown_scheme_names_the_option_and_its_choices() -> None:
    x = [0.0, 1.0, 0.5, -0.3] * 500
    with pytest.raises(ValueError) as e:
        iemd.denoise(x, scheme="wavelet")
    assert str(e.value) == "scheme='wavelet' is not one of 'iemd', 'paper', 'emd', 'ar'"


def test_option_errors_speak_of_the_option_not_of_json() -> None:
    x = [0.0, 1.0, 0.5, -0.3] * 500
    with pytest.raises(ValueError) as e:
        iemd.decompose(x, stop="wavelet")
    msg = str(e.value)
    assert msg.startswith("stop='wavelet' is not one of 'rilling', "), msg
    with pytest.raises(TypeError) as t:
        iemd.decompose(x, max_siftings="many")
    msg = str(t.value)
    assert msg.startswith("option max_siftings: invalid type: string"), msg
    with pytest.raises(TypeError) as t:
        iemd.decompose(x, stop={"rule": "cauchy", "sd": "small"})
    assert str(t.value).startswith('option stop: invalid type: string "small"'), str(t.value)
    for err in (e, t):
        assert "line" not in str(err.value) and "column" not in str(err.value)
        assert "json" not in str(err.value).lower()


def test_version_is_cargos() -> None:
    v = cargo_version()
    assert iemd.__version__ == v
    # The installed distribution's metadata (maturin takes it from Cargo.toml).
    assert importlib.metadata.version("iemd") == v


def test_cli_version_is_cargos() -> None:
    out = subprocess.run([str(iemd_cli()), "--version"], capture_output=True, text=True, check=True)
    assert out.stdout == f"iemd {cargo_version()}\n"
