"""Allan deviation against allantools 2024.6, the noise coefficients, and the simulator."""

from __future__ import annotations

import json

import allantools
import numpy as np
import pytest

import iemd
from conftest import data_file

RTOL = 1e-9


def _compare_with_allantools(y: np.ndarray, fs: float, taus: str | int = "octave") -> float:
    """Max relative difference of iemd.allan and allantools.oadev at the same taus."""
    ours = iemd.allan(y, fs=fs, taus=taus)
    t_ref, ad_ref, _, n_ref = allantools.oadev(y, rate=fs, data_type="freq", taus=ours["tau"])
    m_ref = np.rint(np.asarray(t_ref) * fs).astype(int)
    common = np.intersect1d(m_ref, ours["m"])
    # allantools evaluates every tau it was given (m <= (N - 1) / 2 on our side).
    np.testing.assert_array_equal(np.sort(m_ref), ours["m"])
    a = ours["adev"][np.searchsorted(ours["m"], common)]
    b = np.asarray(ad_ref)[np.searchsorted(m_ref, common)]
    # Same number of terms: N - 2m + 1.
    np.testing.assert_array_equal(ours["n_terms"][np.searchsorted(ours["m"], common)], np.asarray(n_ref)[np.searchsorted(m_ref, common)])
    return float(np.max(np.abs(a - b) / b))


def test_fast_foav_recording_agrees_with_allantools() -> None:
    # One static axis, 238,256 samples; the rate is not stated upstream, so we
    # compare in samples (fs = 1 Hz: tau = m).
    y = np.loadtxt(data_file("fast-foav/gyro2_x.txt")).ravel()
    assert y.size == 238_256
    for taus in ("octave", "decade", 60):
        worst = _compare_with_allantools(y, 1.0, taus)
        print(f"gyro2_x, taus={taus}: max relative difference {worst:.3e}")
        assert worst < RTOL, f"taus={taus}: {worst}"


def test_imucal_static_poses_agree_with_allantools() -> None:
    csv = data_file("imucal/example_ferraris_session.csv")
    poses = json.loads(data_file("imucal/example_ferraris_session_list.json").read_text())
    table = np.genfromtxt(csv, delimiter=",", names=True)
    worst_all = 0.0
    for pose in ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a"):
        seg = slice(poses[pose]["start"], poses[pose]["end"])
        gyr = np.column_stack([table[c][seg] for c in ("gyr_x", "gyr_y", "gyr_z")])
        for axis in range(3):
            worst = _compare_with_allantools(gyr[:, axis], 102.4, "octave")
            worst_all = max(worst_all, worst)
            assert worst < RTOL, f"{pose} axis {axis}: {worst}"
        # The 2-D form gives the same numbers as each column alone.
        both = iemd.allan(gyr, fs=102.4)
        assert both["adev"].shape == (len(both["tau"]), 3)
        for axis in range(3):
            np.testing.assert_array_equal(both["adev"][:, axis], iemd.allan(gyr[:, axis], fs=102.4)["adev"])
    print(f"imucal static poses: max relative difference {worst_all:.3e}")


def test_explicit_taus_in_seconds() -> None:
    y = np.random.default_rng(3).standard_normal(20_000)
    r = iemd.allan(y, fs=50.0, taus=[0.02, 0.1, 1.0, 10.0])
    np.testing.assert_array_equal(r["m"], [1, 5, 50, 500])
    np.testing.assert_allclose(r["tau"], [0.02, 0.1, 1.0, 10.0])
    assert np.all(r["ci_low"] <= r["adev"]) and np.all(r["adev"] <= r["ci_high"])
    np.testing.assert_array_equal(r["n_terms"], 20_000 - 2 * r["m"] + 1)
    with pytest.raises(ValueError):
        iemd.allan(y, fs=50.0, taus=[0.03])  # not a whole number of samples
    with pytest.raises(ValueError):
        iemd.allan(y, fs=50.0, taus="weekly")


def test_bad_input_raises_value_error() -> None:
    with pytest.raises(ValueError):
        iemd.allan([], fs=1.0)
    with pytest.raises(ValueError):
        iemd.allan([1.0, np.nan, 2.0, 3.0], fs=1.0)
    with pytest.raises(ValueError):
        iemd.allan(np.ones(100), fs=-1.0)
    with pytest.raises(TypeError):
        iemd.allan(np.array(["a", "b"]))


def test_a_constant_series_has_no_coefficients_and_says_why() -> None:
    # Long enough, but its Allan deviation is zero at every tau: the message says so.
    with pytest.raises(ValueError, match=r"zero at \d+ of \d+ averaging times \(is the series constant\?\)"):
        iemd.noise_coefficients(np.full(10_000, 0.3), fs=100.0)
    r = iemd.allan(np.full(10_000, 0.3), fs=100.0)
    assert np.all(r["adev"] == 0.0)


def test_noise_coefficients_recover_the_preset() -> None:
    # 1 h of the 3dm-10a preset at 100 Hz: N = 1.8 deg/h^0.5 and B = 108 deg/h went in.
    s = iemd.simulate("static", preset="3dm-10a", duration=3600.0, seed=5)
    c = iemd.noise_coefficients(s["gyro"][:, 0], fs=s["fs"])
    assert c["n_deg_per_sqrt_h"] == pytest.approx(1.8, rel=0.1)
    assert c["b_deg_per_h"] == pytest.approx(108.0, rel=0.25)
    for key in ("q_deg", "n_deg_per_sqrt_h", "b_deg_per_h", "k_deg_per_h_1p5", "r_deg_per_h2"):
        assert c[key] is None or c[key] > 0.0, key
    assert len(c["c"]) == 5
    assert c["readings"]["n_deg_per_sqrt_h"] == pytest.approx(1.8, rel=0.1)
    assert isinstance(c["readings"]["b_floor_reached"], bool)
    # Two axes: one list entry per axis, each equal to the 1-D answer.
    c2 = iemd.noise_coefficients(np.column_stack([s["gyro"][:, 0], 2.0 * s["gyro"][:, 0]]), fs=s["fs"])
    assert c2["n_deg_per_sqrt_h"][0] == c["n_deg_per_sqrt_h"]
    assert c2["n_deg_per_sqrt_h"][1] == pytest.approx(2.0 * c["n_deg_per_sqrt_h"], rel=1e-9)


def test_simulate_is_deterministic_and_shaped() -> None:
    a = iemd.simulate("swing", preset="imu-200a", duration=10.0, fs=100.0, seed=3, axes=3)
    b = iemd.simulate("swing", preset="imu-200a", duration=10.0, fs=100.0, seed=3, axes=3)
    assert a["gyro"].shape == (1000, 3) and a["truth"].shape == (1000, 3)
    assert a["time"].shape == (1000,)
    np.testing.assert_array_equal(a["gyro"], b["gyro"])
    c = iemd.simulate("swing", preset="imu-200a", duration=10.0, fs=100.0, seed=4, axes=3)
    assert not np.array_equal(a["gyro"], c["gyro"])
    np.testing.assert_array_equal(a["truth"], c["truth"])
    assert np.max(a["truth"][:, 0]) == pytest.approx(10.0, rel=1e-3)
    one = iemd.simulate("swing", preset="imu-200a", duration=10.0, fs=100.0, seed=3, axes=1)
    np.testing.assert_array_equal(one["gyro"][:, 0], a["gyro"][:, 0])

    v = iemd.simulate("vehicle", preset="tactical", duration=30.0, fs=50.0, seed=1)
    for key in ("gyro", "truth", "accel", "truth_accel", "position", "velocity", "attitude"):
        assert v[key].shape == (1500, 3), key
    assert v["truth_accel"][0, 2] == pytest.approx(-9.80665)
    assert "accel" not in a

    with pytest.raises(ValueError):
        iemd.simulate("loop")
    with pytest.raises(ValueError):
        iemd.simulate("static", preset="no-such-imu")
    with pytest.raises(ValueError):
        iemd.simulate("vehicle", axes=1)
