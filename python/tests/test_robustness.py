"""Malformed arguments raise ValueError or TypeError (never a Rust panic),
missing samples are refused or filled as asked, and properties of the API
hold on random inputs (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import iemd

BAD = (ValueError, TypeError)
RNG = np.random.default_rng(8)
X = RNG.normal(0.0, 1.0, 600)


def _not_a_panic(excinfo: pytest.ExceptionInfo[BaseException]) -> None:
    # pyo3's PanicException derives from BaseException, so pytest.raises(BAD)
    # would not catch it; asserting the type documents the contract.
    assert isinstance(excinfo.value, BAD)


MALFORMED_X = [
    pytest.param(np.array(["1", "2"] * 100), id="strings"),
    pytest.param(np.array([1.0, None] * 100, dtype=object), id="object"),
    pytest.param(np.ones(200, dtype=object), id="object-numbers"),
    pytest.param(np.ones(200, dtype=np.complex128), id="complex"),
    pytest.param(np.ones(200, dtype=bool), id="bool"),
    pytest.param(np.zeros((4, 50, 3)), id="3-D"),
    pytest.param(np.zeros(()), id="0-D"),
    pytest.param(np.array([]), id="empty"),
    pytest.param(np.zeros((0, 3)), id="empty-2D"),
    pytest.param(np.zeros((5, 0)), id="no-axes"),
    pytest.param(np.array([1.0, np.nan] * 100), id="nan"),
    pytest.param(np.full(100, np.inf, dtype=np.float32), id="inf-float32"),
    pytest.param(np.ones(10), id="too-short"),
    pytest.param([[1.0, 2.0], [3.0]], id="ragged"),
    pytest.param("abc", id="str"),
    pytest.param(None, id="None"),
]


@pytest.mark.parametrize("x", MALFORMED_X)
@pytest.mark.parametrize("func", ["denoise", "iemd"])
def test_denoise_rejects_malformed_x(func: str, x: object) -> None:
    with pytest.raises(BAD) as e:
        getattr(iemd, func)(x, fs=100.0)
    _not_a_panic(e)


@pytest.mark.parametrize("x", MALFORMED_X)
@pytest.mark.parametrize("func", ["decompose", "decompose_axes", "allan", "noise_coefficients"])
def test_other_functions_reject_malformed_x(func: str, x: object) -> None:
    if func in ("decompose", "decompose_axes") and isinstance(x, np.ndarray) and x.shape == (10,):
        # Too short to denoise, but a valid series to decompose (decompose_axes
        # reads a 1-D array as one axis of 10 samples only when 2-D).
        if func == "decompose":
            imfs, res = iemd.decompose(x)
            assert res.shape == (10,)
            return
        x = x.reshape(10)
    if func in ("allan", "noise_coefficients") and isinstance(x, np.ndarray) and x.shape == (10,):
        x = np.ones(2)  # Allan needs 3 samples
    with pytest.raises(BAD) as e:
        getattr(iemd, func)(x)
    _not_a_panic(e)


@pytest.mark.parametrize(
    "fs",
    [0.0, -100.0, float("nan"), float("inf"), -float("inf"), 10**400, "100", None, True, [100.0], 1j],
)
@pytest.mark.parametrize("func", ["denoise", "allan", "noise_coefficients"])
def test_bad_sampling_rates(func: str, fs: object) -> None:
    with pytest.raises(BAD) as e:
        getattr(iemd, func)(X, fs=fs)
    _not_a_panic(e)


@pytest.mark.parametrize("fs", [1e-300, 1e300, np.float32(300.0), np.int64(200)])
def test_extreme_but_valid_sampling_rates(fs: object) -> None:
    y = iemd.denoise(X, fs=fs)
    assert y.shape == X.shape and np.all(np.isfinite(y))
    a = iemd.allan(X, fs=fs)
    assert np.all(np.isfinite(a["adev"])) and np.all(a["adev"] >= 0)


def test_non_contiguous_and_float32_views_are_read_as_values() -> None:
    big = RNG.normal(0.0, 1.0, (1200, 6))
    view = big[::2, ::2]  # strided in both directions
    assert not view.flags.c_contiguous
    y = iemd.denoise(view, fs=100.0)
    assert y.shape == view.shape
    np.testing.assert_array_equal(y, iemd.denoise(np.ascontiguousarray(view), fs=100.0))
    rev = X[::-1]
    np.testing.assert_array_equal(iemd.denoise(rev), iemd.denoise(rev.copy()))
    imfs, res = iemd.decompose(big[:, 3])
    np.testing.assert_allclose(imfs.sum(0) + res, big[:, 3], rtol=0, atol=1e-12)
    y32 = iemd.denoise(X.astype(np.float32)[::3])
    assert y32.dtype == np.float32


@pytest.mark.parametrize(
    "options",
    [
        {"fill_gaps": -1},
        {"fill_gaps": "3"},
        {"fill_gaps": 1.5},
        {"ar_max_order": 0},
        {"ar_max_order": 10**30},
        {"max_siftings": -5},
        {"scheme": "bogus"},
        {"scheme": 3},
        {"no_such_option": 1},
        {"denoise": [1, 2]},
        {"stop": "no_such_rule"},
        {"threshold_c": float("nan")},
        {"kde_grid": 2**70},
    ],
)
def test_bad_options(options: dict[str, object]) -> None:
    with pytest.raises(BAD) as e:
        iemd.denoise(X, **options)  # type: ignore[arg-type]
    _not_a_panic(e)


@pytest.mark.parametrize("axis", [2, -3, "0", None, 0.5])
def test_bad_axis_of_a_2d_input(axis: object) -> None:
    with pytest.raises(BAD) as e:
        iemd.denoise(np.stack([X, X], axis=1), axis=axis)  # type: ignore[arg-type]
    _not_a_panic(e)


@pytest.mark.parametrize(
    "call",
    [
        lambda: iemd.ar_fit(X, 0),
        lambda: iemd.ar_fit(X, -1),
        lambda: iemd.ar_fit(X, 10**30),
        lambda: iemd.ar_fit(X, 2.0),  # type: ignore[arg-type]
        lambda: iemd.ar_fit(X, 500),
        lambda: iemd.ar_fit(X, 2, method=3),  # type: ignore[arg-type]
        lambda: iemd.ar_fit(X, 2, method="burg"),
        lambda: iemd.allan(X, taus=10**30),
        lambda: iemd.allan(X, taus=[]),
        lambda: iemd.allan(X, taus=[np.nan]),
        lambda: iemd.allan(X, taus="weekly"),
        lambda: iemd.simulate("static", seed=-1),
        lambda: iemd.simulate("static", seed=2**70),
        lambda: iemd.simulate("static", axes=0),
        lambda: iemd.simulate("static", axes=10**30),
        lambda: iemd.simulate("static", duration=-1.0),
        lambda: iemd.simulate("static", duration=10**400),
        lambda: iemd.simulate("static", fs=-5.0),
        lambda: iemd.simulate("swing", amplitude=float("nan")),
        lambda: iemd.simulate("static", preset=None),  # type: ignore[arg-type]
        lambda: iemd.simulate("no_such_profile"),
    ],
)
def test_bad_arguments_elsewhere(call) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(BAD) as e:
        call()
    _not_a_panic(e)


def test_nan_is_named_and_short_gaps_are_filled() -> None:
    x = np.sin(np.arange(3000) * 0.02) + RNG.normal(0.0, 0.1, 3000)
    x[700] = np.nan
    x[1200:1203] = np.inf
    with pytest.raises(ValueError, match=r"non-finite value NaN at index 700 of axis 0"):
        iemd.denoise(x)
    r = iemd.iemd(x, fill_gaps=3)
    assert np.all(np.isfinite(r.denoised))
    assert r.gaps_filled == [{"start": 700, "len": 1}, {"start": 1200, "len": 3}]
    with pytest.raises(ValueError, match=r"gap of 3 non-finite samples at index 1200 of axis 0 is longer than denoise\.fill_gaps = 2"):
        iemd.denoise(x, fill_gaps=2)
    # 2-D: the axis is named; each axis reports its own gaps.
    xy = np.stack([np.nan_to_num(x, posinf=0.0), x], axis=1)
    with pytest.raises(ValueError, match=r"index 700 of axis 1"):
        iemd.denoise(xy)
    rs = iemd.iemd(xy, fill_gaps=3)
    assert isinstance(rs, list)
    assert rs[0].gaps_filled == [] and len(rs[1].gaps_filled) == 2
    assert iemd.default_config()["denoise"]["fill_gaps"] is None


# ------------------------------------------------------------- properties

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, allow_subnormal=True)
series = hnp.arrays(np.float64, st.integers(1, 400), elements=finite)
quick = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@quick
@given(series)
def test_decompose_reconstructs(x: np.ndarray) -> None:
    imfs, res = iemd.decompose(x)
    assert imfs.shape[1:] == x.shape and res.shape == x.shape
    tol = 1e-12 * max(float(np.max(np.abs(x))), np.finfo(float).tiny)
    assert np.all(np.abs(imfs.sum(axis=0) + res - x) <= tol)


@quick
@given(hnp.arrays(np.float64, st.integers(3, 600), elements=finite),
       st.floats(1e-3, 1e3).filter(lambda c: c != 0) | st.floats(-1e3, -1e-3),
       st.floats(0.1, 1000.0))
# Found by this test: squares of values near 1e-160 fall below the normal range
# (the deviation came out 2e-4 off until the sums were scaled).
@example(x=np.array([0.0, 2.18201499e-160, 2.18201499e-160]), c=0.5, fs=1.0)
def test_allan_nonnegative_and_scale_equivariant(x: np.ndarray, c: float, fs: float) -> None:
    a = iemd.allan(x, fs=fs)["adev"]
    b = iemd.allan(c * x, fs=fs)["adev"]
    assert np.all(a >= 0) and np.all(b >= 0)
    scale = float(np.max(np.abs(x))) if x.size else 0.0
    np.testing.assert_allclose(b, abs(c) * a, rtol=1e-9, atol=1e-9 * abs(c) * (scale + float(a.max(initial=0))))


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hnp.arrays(np.float64, st.integers(64, 300), elements=finite),
       st.sampled_from(["iemd", "paper", "emd", "ar"]))
def test_denoise_is_finite_and_keeps_the_shape(x: np.ndarray, scheme: str) -> None:
    y = iemd.denoise(x, scheme=scheme)
    assert y.shape == x.shape and np.all(np.isfinite(y))


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(hnp.scalar_dtypes(), hnp.array_shapes(min_dims=0, max_dims=3, max_side=70)),
       st.one_of(st.floats(), st.integers(-10, 10**6), st.none(), st.text(max_size=3)))
def test_arbitrary_arrays_and_rates_never_panic(x: np.ndarray, fs: object) -> None:
    # Any dtype, any shape, any fs: a result or ValueError/TypeError.
    for f in (iemd.denoise, iemd.allan):
        try:
            f(x, fs=fs)  # type: ignore[operator]
        except BAD:
            pass
    try:
        iemd.decompose(x)
    except BAD:
        pass
