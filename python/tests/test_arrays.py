"""Arrays as numpy users hand them over: shapes, dtypes, strides, memory order,
pandas objects, and no copy of float64 input in the Python layer."""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable

import numpy as np
import pytest

import iemd

FS = 100.0
N = 3000


def swing3(n: int = N) -> np.ndarray:
    """(n, 3) float64, axes in columns: three swings and noise."""
    t = np.arange(n) / FS
    rng = np.random.default_rng(5)
    x = np.stack([6.0 * np.sin(2 * np.pi * f * t) for f in (0.3, 0.7, 1.1)], axis=1)
    return x + rng.normal(0.0, 0.4, x.shape)


# Layouts of the same (N, 3) data, time along axis 0: each yields an array
# holding exactly swing3()'s values.
LAYOUTS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "C": lambda x: np.ascontiguousarray(x),
    "F": lambda x: np.asfortranarray(x),
    "reversed-time": lambda x: np.ascontiguousarray(x[::-1])[::-1],
    "reversed-axes": lambda x: np.ascontiguousarray(x[:, ::-1])[:, ::-1],
    "every-other-row": lambda x: np.repeat(x, 2, axis=0)[::2],
    "column-slice": lambda x: np.concatenate([x[:, :1], x, x], axis=1)[:, 1:4],
}


@pytest.mark.parametrize("layout", list(LAYOUTS))
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_denoise_round_trips_shape_dtype_and_values_for_every_layout(layout: str, dtype: type) -> None:
    base = swing3().astype(dtype)
    x = LAYOUTS[layout](base)
    np.testing.assert_array_equal(x, base)
    ref = iemd.denoise(np.ascontiguousarray(base), fs=FS, scheme="emd")
    y = iemd.denoise(x, fs=FS, scheme="emd")
    assert y.shape == x.shape and y.dtype == dtype
    np.testing.assert_array_equal(y, ref)
    # The time axis on the other side: the transposed view, axis=1.
    yt = iemd.denoise(x.T, fs=FS, scheme="emd", axis=1)
    assert yt.shape == x.T.shape and yt.dtype == dtype
    np.testing.assert_array_equal(yt, ref.T)


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_decompose_axes_and_allan_read_every_layout(layout: str) -> None:
    base = swing3()
    x = LAYOUTS[layout](base)
    ref = iemd.decompose_axes(np.ascontiguousarray(base), max_siftings=10)
    got = iemd.decompose_axes(x, max_siftings=10)
    for (gi, gr), (ri, rr) in zip(got, ref):
        np.testing.assert_array_equal(gi, ri)
        np.testing.assert_array_equal(gr, rr)
    a_ref = iemd.allan(np.ascontiguousarray(base), fs=FS)
    a = iemd.allan(x, fs=FS)
    np.testing.assert_array_equal(a["adev"], a_ref["adev"])
    assert a["adev"].shape == (a["tau"].size, 3)
    at = iemd.allan(x.T, fs=FS, axis=1)
    np.testing.assert_array_equal(at["adev"], a_ref["adev"].T)


@pytest.mark.parametrize("view", ["reversed", "stride-3", "column-of-C", "row-of-F"])
def test_one_dimensional_strided_views(view: str) -> None:
    base = swing3(3 * N)[:, 0]
    v = {
        "reversed": lambda: base[::-1],
        "stride-3": lambda: base[::3],
        "column-of-C": lambda: np.stack([base, -base], axis=1)[:, 0],
        "row-of-F": lambda: np.asfortranarray(np.stack([base, -base]))[1],
    }[view]()
    assert not v.flags["C_CONTIGUOUS"]
    c = np.ascontiguousarray(v)
    np.testing.assert_array_equal(iemd.denoise(v, fs=FS, scheme="emd"), iemd.denoise(c, fs=FS, scheme="emd"))
    np.testing.assert_array_equal(iemd.decompose(v)[0], iemd.decompose(c)[0])
    np.testing.assert_array_equal(iemd.allan(v, fs=FS)["adev"], iemd.allan(c, fs=FS)["adev"])
    np.testing.assert_array_equal(iemd.ar_fit(v, 3)[0], iemd.ar_fit(c, 3)[0])


def test_result_keeps_the_input_memory_order() -> None:
    x = swing3()
    assert iemd.denoise(x, fs=FS, scheme="emd").flags["C_CONTIGUOUS"]
    assert iemd.denoise(np.asfortranarray(x), fs=FS, scheme="emd").flags["F_CONTIGUOUS"]


@pytest.mark.parametrize("dtype", [np.int16, np.int64, np.float16, ">f8"])
def test_other_real_dtypes_give_float64(dtype: str) -> None:
    x = np.round(swing3()[:, 0] * 100).astype(dtype)
    y = iemd.denoise(x, fs=FS, scheme="emd")
    assert y.dtype == np.float64 and y.dtype.isnative
    np.testing.assert_array_equal(y, iemd.denoise(x.astype(np.float64), fs=FS, scheme="emd"))
    imfs, res = iemd.decompose(x)
    assert imfs.dtype == np.float64 and res.dtype == np.float64


def test_float32_results_everywhere_they_are_series() -> None:
    x = swing3()[:, 0].astype(np.float32)
    r = iemd.iemd(x, fs=FS, scheme="emd")
    assert r.denoised.dtype == r.imfs.dtype == r.residue.dtype == np.float32
    [(imfs, res)] = iemd.decompose_axes(x[:, None])
    assert imfs.dtype == res.dtype == np.float32
    # Statistics stay float64.
    assert iemd.allan(x, fs=FS)["adev"].dtype == np.float64


def test_pandas_series_and_dataframe() -> None:
    pd = pytest.importorskip("pandas")
    x = swing3()
    df = pd.DataFrame(x, columns=["gx", "gy", "gz"], index=pd.RangeIndex(N) / FS)
    ref = iemd.denoise(x, fs=FS, scheme="emd")
    y = iemd.denoise(df, fs=FS, scheme="emd")
    assert isinstance(y, np.ndarray) and y.shape == (N, 3)
    np.testing.assert_array_equal(y, ref)
    np.testing.assert_array_equal(iemd.denoise(df["gy"], fs=FS, scheme="emd"), ref[:, 1])
    # The documented idiom: write the result back into the frame.
    df[["gx", "gy", "gz"]] = iemd.denoise(df[["gx", "gy", "gz"]], fs=FS, scheme="emd")
    np.testing.assert_array_equal(df.to_numpy(), ref)
    # Mixed float32 columns stay float32; a text column is a TypeError.
    f32 = pd.DataFrame({"a": x[:, 0].astype(np.float32), "b": x[:, 1].astype(np.float32)})
    assert iemd.denoise(f32, fs=FS, scheme="emd").dtype == np.float32
    with pytest.raises(TypeError, match="real numbers"):
        iemd.denoise(pd.DataFrame({"a": x[:, 0], "b": ["s"] * N}), fs=FS)
    # A nullable column with a missing value is refused.
    s = pd.Series(x[:, 0]).astype("Float64")
    s[7] = pd.NA
    with pytest.raises((TypeError, ValueError)):
        iemd.denoise(s, fs=FS)


def _python_peak(f: Callable[[], object]) -> int:
    """Peak bytes allocated through Python's and numpy's allocators during f()
    (numpy reports its buffers to tracemalloc; Rust's own allocations are not
    seen)."""
    f()  # warm caches (the noise calibration, imports)
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        f()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("layout", ["C", "F", "reversed-time", "every-other-row"])
def test_float64_input_is_not_copied_by_the_python_layer(layout: str) -> None:
    x = LAYOUTS[layout](swing3(40_000))
    nbytes = x.size * 8
    # decompose_axes returns Rust-allocated arrays only: nothing of size N
    # is allocated by Python unless the input is copied.
    peak = _python_peak(lambda: iemd.decompose_axes(x, max_siftings=2, max_imfs=2))
    assert peak < 0.25 * nbytes, f"{peak} bytes allocated for a {nbytes}-byte input"
    # denoise allocates its (N, 3) output once, and no copy of the input.
    peak = _python_peak(lambda: iemd.denoise(x, fs=FS, scheme="emd", max_siftings=2, max_imfs=2))
    assert peak < 1.25 * nbytes, f"{peak} bytes allocated for a {nbytes}-byte input"


def test_float32_input_is_converted_once() -> None:
    x = swing3(40_000).astype(np.float32)
    peak = _python_peak(lambda: iemd.decompose_axes(x, max_siftings=2, max_imfs=2))
    # One float64 copy (2 x the float32 bytes) plus the float32 results.
    assert peak < 2 * x.nbytes + 4 * x.nbytes, peak
