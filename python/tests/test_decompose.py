"""iemd.decompose as a numpy user calls it: shapes, dtypes, strides, exact
reconstruction, options, errors, threads, and agreement with the CLI."""

from __future__ import annotations

import csv
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import iemd
from conftest import data_file, iemd_cli

FS = 100.0


def signals() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(42)
    t = np.arange(6000) / FS
    return {
        "random": rng.standard_normal(t.size),
        "tonal": np.sin(2 * np.pi * 5 * t) + 0.5 * np.sin(2 * np.pi * 0.5 * t),
        "chirp": np.sin(2 * np.pi * (0.1 * t + 0.2 * t**2)) + 0.05 * rng.standard_normal(t.size),
        "step": np.where(t > 20.0, 3.0, -1.0) + 0.1 * rng.standard_normal(t.size),
    }


def assert_reconstructs(x: np.ndarray, imfs: np.ndarray, residue: np.ndarray) -> None:
    err = np.max(np.abs(imfs.sum(axis=0) + residue - x))
    assert err <= 1e-12 * np.max(np.abs(x)), f"reconstruction error {err}"


@pytest.mark.parametrize("name", list(signals()))
def test_reconstruction_and_shapes(name: str) -> None:
    x = signals()[name]
    imfs, residue = iemd.decompose(x)
    assert imfs.ndim == 2 and imfs.shape[1] == x.size
    assert residue.shape == x.shape
    assert imfs.dtype == np.float64 and residue.dtype == np.float64
    assert imfs.shape[0] >= 3, f"{name}: only {imfs.shape[0]} IMFs"
    assert_reconstructs(x, imfs, residue)


def test_reconstruction_on_real_recording() -> None:
    x = np.loadtxt(data_file("fast-foav/gyro2_x.txt"))
    assert x.shape == (238256,)
    imfs, residue = iemd.decompose(x)
    print(f"gyro2_x.txt: {imfs.shape[0]} IMFs")
    assert imfs.shape[0] >= 10
    assert_reconstructs(x, imfs, residue)


def test_two_tones_land_in_different_imfs() -> None:
    t = np.arange(6000) / FS
    fast, slow = np.sin(2 * np.pi * 5 * t), 0.5 * np.sin(2 * np.pi * 0.5 * t)
    imfs, _ = iemd.decompose(fast + slow)
    inner = slice(500, -500)  # away from the end effects
    cf = [abs(np.corrcoef(imf[inner], fast[inner])[0, 1]) for imf in imfs]
    cs = [abs(np.corrcoef(imf[inner], slow[inner])[0, 1]) for imf in imfs]
    assert np.argmax(cf) != np.argmax(cs)
    assert max(cf) >= 0.99 and max(cs) >= 0.99, (cf, cs)


def test_float32_and_lists_are_converted() -> None:
    x = signals()["tonal"]
    x32 = x.astype(np.float32)
    a = iemd.decompose(x32)
    b = iemd.decompose(x32.astype(np.float64))
    # Computed in float64, returned in the input's dtype.
    assert a[0].dtype == np.float32 and a[1].dtype == np.float32
    np.testing.assert_array_equal(a[0], b[0].astype(np.float32))
    np.testing.assert_array_equal(a[1], b[1].astype(np.float32))
    assert b[0].dtype == np.float64
    c = iemd.decompose(list(x))
    np.testing.assert_array_equal(c[0], iemd.decompose(x)[0])


@pytest.mark.parametrize(
    "view",
    [
        lambda base: base[::-1],  # negative stride
        lambda base: base[::3],  # non-contiguous slice
        lambda base: np.asfortranarray(np.stack([base, -base, base])).T[:, 1][::-1],
        lambda base: np.stack([base, base], axis=1)[:, 0],  # a column of a C-ordered matrix
    ],
)
def test_strided_views_match_contiguous_copy(view) -> None:  # type: ignore[no-untyped-def]
    base = signals()["random"]
    v = view(base)
    assert not v.flags["C_CONTIGUOUS"], "the case must be a strided view"
    got = iemd.decompose(v)
    want = iemd.decompose(np.ascontiguousarray(v, dtype=np.float64))
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


def test_decompose_axes_matches_one_axis_at_a_time() -> None:
    s = signals()
    x = np.stack([s["random"], s["tonal"], s["step"]], axis=1)  # (N, 3), axes in columns
    for arr, axis in [(x, 0), (np.asfortranarray(x), 0), (x.T, 1), (x[::-1].T[:, ::-1], 1)]:
        res = iemd.decompose_axes(arr, axis=axis)
        assert len(res) == 3
        for k, (imfs, residue) in enumerate(res):
            one = iemd.decompose(x[:, k])
            np.testing.assert_array_equal(imfs, one[0])
            np.testing.assert_array_equal(residue, one[1])


def test_options_map_onto_the_config() -> None:
    x = signals()["random"]
    imfs, _ = iemd.decompose(x, max_imfs=2)
    assert imfs.shape[0] == 2
    same, _ = iemd.decompose(x, emd={"max_imfs": 2})
    np.testing.assert_array_equal(imfs, same)
    default, _ = iemd.decompose(x)
    cauchy, _ = iemd.decompose(x, stop="cauchy")
    np.testing.assert_array_equal(default[0], cauchy[0])  # Cauchy SD 0.2 is the default
    rilling, _ = iemd.decompose(x, stop="rilling")
    assert not np.array_equal(default[0], rilling[0])
    a, _ = iemd.decompose(x, stop={"rule": "s_number", "s": 3})
    b, _ = iemd.decompose(x, stop={"rule": "s_number"})  # S takes its documented default, 4
    c, _ = iemd.decompose(x, stop={"rule": "s_number", "s": 4})
    np.testing.assert_array_equal(b, c)
    assert a.shape != b.shape or not np.array_equal(a, b)
    fixed, _ = iemd.decompose(x, stop={"rule": "fixed", "siftings": 1}, max_imfs=np.int64(1))
    assert fixed.shape[0] == 1


def test_default_config_is_a_fresh_dict() -> None:
    cfg = iemd.default_config()
    assert cfg["emd"]["max_siftings"] == 50
    assert cfg["emd"]["stop"] == {"rule": "cauchy", "sd": 0.2}
    cfg["emd"]["max_siftings"] = 1
    assert iemd.default_config()["emd"]["max_siftings"] == 50


def test_unknown_keyword_raises_type_error_naming_it() -> None:
    with pytest.raises(TypeError, match="max_sifting"):
        iemd.decompose(np.arange(10.0), max_sifting=3)
    with pytest.raises(TypeError, match="bogus"):
        iemd.decompose(np.arange(10.0), emd={"bogus": 1})


def test_bad_option_values_and_types() -> None:
    x = signals()["random"]
    with pytest.raises(ValueError, match="max_siftings"):
        iemd.decompose(x, max_siftings=0)
    with pytest.raises(TypeError):
        iemd.decompose(x, max_siftings="many")
    with pytest.raises(ValueError, match="no_such_rule"):
        iemd.decompose(x, stop="no_such_rule")
    with pytest.raises(TypeError, match="sdd"):
        iemd.decompose(x, stop={"rule": "cauchy", "sdd": 0.1})


@pytest.mark.parametrize(
    ("x", "exc", "match"),
    [
        (np.array([1.0, np.nan, 2.0]), ValueError, "index 1"),
        (np.array([0.0, 1.0, np.inf, 2.0]), ValueError, "index 2"),
        (np.array([]), ValueError, "empty"),
        (np.zeros((3, 4)), ValueError, "1-D"),
        (np.array(["a", "b"]), TypeError, "real numbers"),
        (np.array([1 + 2j, 3j]), TypeError, "real numbers"),
    ],
)
def test_bad_inputs_raise(x: np.ndarray, exc: type[Exception], match: str) -> None:
    with pytest.raises(exc, match=match):
        iemd.decompose(x)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_short_inputs_give_no_imfs(n: int) -> None:
    x = np.arange(float(n)) ** 2
    imfs, residue = iemd.decompose(x)
    assert imfs.shape == (0, n)
    np.testing.assert_array_equal(residue, x)


def test_constant_and_ramp_give_no_imfs() -> None:
    for x in (np.full(100, 2.5), np.linspace(-1, 1, 100)):
        imfs, residue = iemd.decompose(x)
        assert imfs.shape == (0, 100)
        np.testing.assert_array_equal(residue, x)


def test_threads_give_identical_results() -> None:
    x = signals()["chirp"]
    want = iemd.decompose(x)
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda _: iemd.decompose(x), range(8)))
    for imfs, residue in got:
        np.testing.assert_array_equal(imfs, want[0])
        np.testing.assert_array_equal(residue, want[1])


def test_cli_and_package_agree_on_a_recording(tmp_path: Path) -> None:
    src = data_file("imucal/example_ferraris_session.csv")
    out = tmp_path / "imfs.csv"
    run = subprocess.run(
        [str(iemd_cli()), "decompose", str(src), "--column", "gyr_z", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    with open(src, newline="") as f:
        rows = list(csv.DictReader(f))
    x = np.array([float(r["gyr_z"]) for r in rows])
    with open(out, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        cli = np.array([[float(v) for v in row] for row in reader]).T
    imfs, residue = iemd.decompose(x)
    assert header == [f"imf_{i + 1}" for i in range(imfs.shape[0])] + ["residue"]
    scale = np.max(np.abs(x))
    np.testing.assert_allclose(cli[:-1], imfs, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(cli[-1], residue, rtol=0, atol=1e-12 * scale)
