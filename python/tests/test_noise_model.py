"""The sensor noise model (``noise=``) as a user passes it: the dict that
``iemd.noise_coefficients`` returns for a static recording, a plain N, B, K dict,
per-axis lists, or the path of an ``iemd allan --json`` report."""
from __future__ import annotations

import json

import numpy as np
import pytest

import iemd

FS = 100.0


def _static(seed: int, duration: float = 900.0) -> np.ndarray:
    return iemd.simulate("static", preset="3dm-10a", duration=duration, fs=FS, seed=seed)["gyro"][:, 0]


@pytest.fixture(scope="module")
def model() -> dict:
    return iemd.noise_coefficients(_static(1001), fs=FS)


def _steps(n: int) -> np.ndarray:
    return np.array([0.0, 20.0, -15.0, 5.0, 30.0])[(np.arange(n) // 2500) % 5]


def test_the_noise_coefficients_dict_is_accepted_and_reported(model: dict) -> None:
    x = _static(7, 300.0)
    r = iemd.iemd(x, fs=FS, noise=model)
    assert r.noise_estimates["noise_model"] == pytest.approx(model["n_deg_per_sqrt_h"] / 60 * FS**0.5)
    assert r.drift_variance is not None and r.drift_variance > 0
    assert r.chosen in {c["name"] for c in r.candidates}
    blind = iemd.iemd(x, fs=FS)
    assert blind.drift_variance is None and blind.noise_estimates["noise_model"] is None


def test_a_still_record_comes_out_near_constant_with_the_model_and_steps_do_not(model: dict) -> None:
    x = _static(8, 300.0)
    y = iemd.denoise(x, fs=FS, noise=model)
    assert np.std(y) < 0.03
    truth = _steps(30_000)
    noisy = truth + _static(9, 300.0)
    for noise in (None, model):
        z = iemd.denoise(noisy, fs=FS, noise=noise)
        assert np.sqrt(np.mean((z - truth) ** 2)) < np.sqrt(np.mean((noisy - truth) ** 2))
        assert np.std(z) > 0.8 * np.std(truth)


def test_plain_dict_lists_per_axis_and_allan_report_path(tmp_path, model: dict) -> None:
    x = np.stack([_static(s, 120.0) for s in (3, 4)], axis=1)
    plain = {"n_deg_per_sqrt_h": model["n_deg_per_sqrt_h"], "b_deg_per_h": model["b_deg_per_h"]}
    a = iemd.denoise(x, fs=FS, noise=plain)
    b = iemd.denoise(x, fs=FS, noise=[plain, plain])
    np.testing.assert_array_equal(a, b)
    two = iemd.noise_coefficients(np.stack([_static(1001), _static(1002)], axis=1), fs=FS)
    assert iemd.denoise(x, fs=FS, noise=two).shape == x.shape
    report = {"schema": "iemd.allan/1",
              "units": {"n": "deg/h^0.5", "b": "deg/h", "k": "deg/h^1.5"},
              "axes": [{"column": "x", "coefficients": plain}]}
    path = tmp_path / "allan.json"
    path.write_text(json.dumps(report))
    np.testing.assert_array_equal(iemd.denoise(x, fs=FS, noise=str(path)), a)


def _spur(n: int, start: int = 0) -> np.ndarray:
    return 0.04 * np.sin(2 * np.pi * 5.03 * (np.arange(n) + start) / FS)


def test_a_spur_of_the_static_record_is_a_line_where_scipy_sees_its_peak() -> None:
    from scipy.signal import welch

    x = _static(1001) + _spur(90_000)
    lines = iemd.noise_coefficients(x, fs=FS)["lines"]
    assert len(lines) == 1
    (line,) = lines
    f, p = welch(x, fs=FS, nperseg=8192)
    peak = f[np.argmax(p * (f > 1))]
    assert line["f_lo_hz"] <= peak <= line["f_hi_hz"] and line["f_hi_hz"] - line["f_lo_hz"] < 0.1
    assert line["variance"] == pytest.approx(0.04**2 / 2, rel=0.3)
    assert iemd.noise_coefficients(_static(1001), fs=FS)["lines"] == []


def test_a_modelled_spur_is_removed_and_an_unmodelled_one_kept() -> None:
    calib = iemd.noise_coefficients(_static(1001) + _spur(90_000, 123), fs=FS)
    no_lines = {**calib, "lines": []}
    x = _static(11, 300.0) + _spur(30_000)

    def left(y: np.ndarray) -> float:
        w = 2 * np.pi * 5.03 * np.arange(y.size) / FS
        return float(2 * abs(np.sum(y * np.exp(-1j * w))) / y.size / 0.04)

    assert left(iemd.denoise(x, fs=FS, noise=no_lines)) > 0.7
    assert left(iemd.denoise(x, fs=FS, noise=calib)) < 0.3
    assert left(iemd.denoise(x, fs=FS)) > 0.7  # blind: a spur looks like a vibration


@pytest.mark.parametrize("lines, match", [
    ([{"f_lo_hz": 1.0, "f_hi_hz": 2.0, "variance": -1.0}], r"lines\[0\]\.variance"),
    ([{"f_lo_hz": 2.0, "f_hi_hz": 1.0, "variance": 1.0}], r"lines\[0\]\.f_hi_hz"),
    ([{"f_lo_hz": 1.0, "variance": 1.0}], r"lines\[0\]\.f_hi_hz"),
    ([{"f_lo_hz": 1.0, "f_hi_hz": 2.0, "variance": 1.0, "db": 3}], "not a line field"),
    (3, "list of lines"),
])
def test_bad_lines_are_value_errors_naming_the_field(lines: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        iemd.denoise(_static(5, 60.0), fs=FS, noise={"n_deg_per_sqrt_h": 1.8, "lines": lines})


@pytest.mark.parametrize("bad, match", [
    ({}, "n_deg_per_sqrt_h"),
    ({"n_deg_per_sqrt_h": -1.0}, "greater than 0"),
    ({"n_deg_per_sqrt_h": 1.8, "b_deg_per_h": -3}, "b_deg_per_h"),
    ({"n_deg_per_sqrt_h": 1.8, "units": {"n": "deg/s^0.5"}}, "units.n"),
    ({"n_deg_per_sqrt_h": 1.8, "n_deg_per_hour": 1}, "n_deg_per_hour"),
    ({"n_deg_per_sqrt_h": 60.0}, "more than twice"),
    ({"n_deg_per_sqrt_h": 0.01}, "twentieth"),
])
def test_bad_models_are_value_errors_naming_the_problem(bad: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        iemd.denoise(_static(5, 60.0), fs=FS, noise=bad)


def test_a_model_of_the_wrong_shape_is_an_error(model: dict) -> None:
    x = np.stack([_static(s, 60.0) for s in (3, 4, 5)], axis=1)
    with pytest.raises(ValueError, match="one per denoised axis"):
        iemd.denoise(x, fs=FS, noise=[model, model])
    with pytest.raises(TypeError, match="noise"):
        iemd.denoise(x, fs=FS, noise=3.0)
