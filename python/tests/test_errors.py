"""Bad input to every public function: ValueError for bad values, TypeError for
wrong types, never a PanicException (which pyo3 derives from BaseException,
so `except Exception` would not even catch it)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import iemd

X = np.random.default_rng(0).normal(0.0, 1.0, 2000)

# Every public function with one valid call; the cases below vary one argument.
CALLS: dict[str, Callable[..., Any]] = {
    "decompose": lambda **kw: iemd.decompose(kw.pop("x", X), **kw),
    "decompose_axes": lambda **kw: iemd.decompose_axes(kw.pop("x", np.stack([X, X], 1)), **kw),
    "denoise": lambda **kw: iemd.denoise(kw.pop("x", X), **kw),
    "iemd": lambda **kw: iemd.iemd(kw.pop("x", X), **kw),
    "allan": lambda **kw: iemd.allan(kw.pop("x", X), **kw),
    "noise_coefficients": lambda **kw: iemd.noise_coefficients(kw.pop("x", X), **kw),
    "ar_fit": lambda **kw: iemd.ar_fit(kw.pop("x", X), kw.pop("order", 2), **kw),
}
TAKES_FS = ["denoise", "iemd", "allan", "noise_coefficients"]
TAKES_OPTIONS = ["decompose", "decompose_axes", "denoise", "iemd"]


@pytest.mark.parametrize("name", TAKES_OPTIONS)
def test_unknown_keyword_is_a_type_error_naming_it(name: str) -> None:
    with pytest.raises(TypeError, match="max_sifftings"):
        CALLS[name](max_sifftings=3)
    with pytest.raises(TypeError, match="bogus"):
        CALLS[name](emd={"bogus": 1})


@pytest.mark.parametrize("name", ["decompose", "decompose_axes"])
def test_denoiser_options_are_unexpected_in_a_decomposition(name: str) -> None:
    with pytest.raises(TypeError, match="smoother"):
        CALLS[name](smoother=False)


@pytest.mark.parametrize("name", ["allan", "noise_coefficients", "ar_fit"])
def test_functions_without_options_reject_keywords(name: str) -> None:
    with pytest.raises(TypeError, match="max_siftings"):
        CALLS[name](max_siftings=3)


@pytest.mark.parametrize("name", list(CALLS))
@pytest.mark.parametrize(
    ("x", "match"),
    [
        (np.where(np.arange(2000) == 17, np.nan, X), "index 17"),
        (np.where(np.arange(2000) == 3, -np.inf, X), "index 3"),
        (np.array([]), "empty|short|at least"),
    ],
)
def test_bad_values_are_value_errors(name: str, x: np.ndarray, match: str) -> None:
    if name == "decompose_axes":
        x = np.stack([X, x], 1) if x.size else np.zeros((0, 2))
    with pytest.raises(ValueError, match=match):
        CALLS[name](x=x)


@pytest.mark.parametrize("name", ["denoise", "iemd", "ar_fit"])
def test_too_short_is_a_value_error(name: str) -> None:
    with pytest.raises(ValueError, match="short|at least"):
        CALLS[name](x=X[:5])


def test_nan_in_a_later_axis_names_that_axis() -> None:
    x = np.stack([X, X, X], 1)
    x[99, 2] = np.nan
    with pytest.raises(ValueError, match="99") as e:
        iemd.denoise(x)
    assert "2" in str(e.value)


@pytest.mark.parametrize("name", list(CALLS))
@pytest.mark.parametrize("x", [np.array(["a"] * 100), np.ones(100, dtype=bool), np.ones(100) * 1j,
                               np.array([object()] * 100), [None] * 100])
def test_non_numeric_samples_are_type_errors(name: str, x: Any) -> None:
    if name == "decompose_axes":
        x = np.stack([np.asarray(x)] * 2, 1)
    with pytest.raises(TypeError):
        CALLS[name](x=x)


@pytest.mark.parametrize("name", TAKES_FS)
@pytest.mark.parametrize("fs", ["100", None, [100.0], True])
def test_fs_of_the_wrong_type_is_a_type_error(name: str, fs: Any) -> None:
    with pytest.raises(TypeError, match="fs"):
        CALLS[name](fs=fs)


@pytest.mark.parametrize("name", TAKES_FS)
@pytest.mark.parametrize("fs", [0.0, -100.0, np.nan, np.inf])
def test_bad_fs_is_a_value_error(name: str, fs: float) -> None:
    with pytest.raises(ValueError):
        CALLS[name](fs=fs)


@pytest.mark.parametrize("name", ["decompose_axes", "denoise", "iemd", "allan", "noise_coefficients"])
def test_axis_checks(name: str) -> None:
    x = np.stack([X, X], 1)
    with pytest.raises(TypeError, match="axis"):
        CALLS[name](x=x, axis="0")
    with pytest.raises(TypeError, match="axis"):
        CALLS[name](x=x, axis=1.0)
    with pytest.raises(ValueError, match="axis"):
        CALLS[name](x=x, axis=2)


def test_other_argument_types() -> None:
    with pytest.raises(TypeError, match="scheme"):
        iemd.denoise(X, scheme=3)
    with pytest.raises(ValueError, match="wavelet"):
        iemd.denoise(X, scheme="wavelet")
    with pytest.raises(TypeError, match="order"):
        iemd.ar_fit(X, 2.0)
    with pytest.raises(TypeError, match="method"):
        iemd.ar_fit(X, 2, method=None)
    with pytest.raises(ValueError, match="method"):
        iemd.ar_fit(X, 2, method="burg")
    with pytest.raises(TypeError, match="taus"):
        iemd.allan(X, taus=True)
    with pytest.raises(TypeError, match="taus"):
        iemd.allan(X, taus=["1s"])
    with pytest.raises(TypeError, match="duration"):
        iemd.simulate(duration="60")
    with pytest.raises(TypeError, match="seed"):
        iemd.simulate(seed=1.5)
    with pytest.raises(TypeError, match="axes"):
        iemd.simulate(axes="3")
    with pytest.raises(ValueError):
        iemd.simulate(duration=-1.0)
    with pytest.raises(ValueError, match="nowhere"):
        iemd.simulate(preset="nowhere")


# Any array hypothesis can make, through every function: a result or a
# ValueError, nothing else (a panic would surface as PanicException).
finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)
samples = hnp.arrays(np.float64, st.integers(0, 300), elements=finite_or_not)
wide = hnp.arrays(np.float64, st.integers(0, 300),
                  elements=st.floats(-1e300, 1e300, allow_nan=False, allow_infinity=False))
tiny = hnp.arrays(np.float64, st.integers(60, 300),
                  elements=st.sampled_from([0.0, 5e-324, -5e-324, 1e-300, 1.0, 1.0 + 2**-52]))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(x=st.one_of(samples, wide, tiny), fs=st.sampled_from([1.0, 100.0, 1e-3, 1e6]),
       scheme=st.sampled_from(["iemd", "paper", "emd", "ar"]))
def test_no_input_panics(x: np.ndarray, fs: float, scheme: str) -> None:
    for call in (
        lambda: iemd.decompose(x, max_siftings=5),
        lambda: iemd.denoise(x, fs=fs, scheme=scheme, max_siftings=5),
        lambda: iemd.allan(x, fs=fs),
        lambda: iemd.noise_coefficients(x, fs=fs),
        lambda: iemd.ar_fit(x, 2),
    ):
        try:
            call()
        except ValueError:
            pass
