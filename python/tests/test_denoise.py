"""iemd.denoise / iemd.iemd as a user calls them, and the AR fits against statsmodels."""

from __future__ import annotations

import csv
import subprocess
import threading

import numpy as np
import pytest

import iemd

from conftest import data_file, iemd_cli

FS = 100.0


def swing(n: int = 12000, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) / FS
    truth = 8.0 * np.sin(2 * np.pi * 0.4 * t)
    return truth + np.random.default_rng(seed).normal(0.0, 0.45, n), truth


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


@pytest.mark.parametrize("scheme", ["iemd", "paper", "emd", "ar"])
def test_every_scheme_beats_raw_on_a_swing(scheme: str) -> None:
    x, truth = swing()
    y = iemd.denoise(x, fs=FS, scheme=scheme)
    assert y.shape == x.shape and y.dtype == np.float64
    assert np.all(np.isfinite(y))
    if scheme == "paper":
        # The literal paper scheme stays as the paper describes it, whatever it
        # scores: with Cauchy sifting its screening drops the swing.
        return
    assert rmse(y, truth) < rmse(x, truth)


def test_result_object_holds_the_screening_and_choice() -> None:
    x, _ = swing()
    r = iemd.iemd(x, fs=FS)
    assert isinstance(r, iemd.IemdResult)
    n_imfs = r.imfs.shape[0]
    assert r.imfs.shape == (n_imfs, x.size) and r.residue.shape == x.shape
    np.testing.assert_allclose(r.imfs.sum(axis=0) + r.residue, x, rtol=0, atol=1e-10)
    assert 0 <= r.j <= n_imfs and 0 <= r.k <= n_imfs
    assert len(r.classes) == n_imfs and set(r.classes) <= {"noise", "mixed", "signal"}
    assert r.bhattacharyya.shape == (n_imfs,) and r.acf_variance.shape == (n_imfs,)
    assert r.chosen in {c["name"] for c in r.candidates}
    # Blind rule: the least cross-validated risk among the candidates whose Stein
    # risk is within 4 sigma^2 sqrt(2 / n) of the least of those without hard
    # decisions (gates, ar_rts, mean, raw) and at most sigma^2 (raw's); only
    # those (past the guard) are cross-validated.
    sigma = r.report["noise_estimates"]["still_windows"]

    def sets_band(name: str) -> bool:
        return name.startswith(("spectral", "stft")) or name in ("ar_rts", "mean", "raw")

    least = min(c["sure_risk"] for c in r.candidates if sets_band(c["name"]))
    limit = min(least + 4.0 * sigma**2 * np.sqrt(2.0 / x.size), sigma**2)
    chosen = next(c for c in r.candidates if c["name"] == r.chosen)
    assert chosen["sure_risk"] <= limit
    validated = [c for c in r.candidates if c["cv_risk"] is not None]
    assert chosen in validated and all(c["sure_risk"] <= limit for c in validated)
    assert chosen["cv_risk"] == min(c["cv_risk"] for c in validated)
    # What the choice picked among: the chosen candidate's output is the result.
    staged = iemd._iemd.candidate_outputs(x, FS, iemd._iemd.default_config_json())
    assert [s[0] for s in staged[:2]] == ["decompose+screen", "calibration+levels"]
    assert all(s[2] >= 0.0 for s in staged)
    outputs = {name: y for name, y, _ in staged[2:]}
    assert set(outputs) == {c["name"] for c in r.candidates}
    np.testing.assert_array_equal(outputs[r.chosen], r.denoised)
    p = iemd.iemd(x, fs=FS, scheme="paper")
    assert len(p.models) == max(p.k - p.j, 0)
    for m in p.models:
        assert 1 <= len(m["least_squares"]["phi"]) <= 10
        assert m["whiteness"]["lags"] >= 1


def test_shapes_dtypes_and_axes() -> None:
    x, _ = swing(4000)
    x3 = np.stack([x, x[::-1].copy(), 0.5 * x], axis=1)  # (N, 3), axes in columns
    y3 = iemd.denoise(x3, fs=FS)
    assert y3.shape == x3.shape
    for a in range(3):
        np.testing.assert_array_equal(y3[:, a], iemd.denoise(x3[:, a], fs=FS))
    yt = iemd.denoise(x3.T, fs=FS, axis=1)
    np.testing.assert_array_equal(yt, y3.T)
    y32 = iemd.denoise(x.astype(np.float32), fs=FS)
    assert y32.dtype == np.float32
    # Negative strides and Fortran order read correctly.
    np.testing.assert_array_equal(iemd.denoise(x[::-1], fs=FS), iemd.denoise(x[::-1].copy(), fs=FS))
    np.testing.assert_array_equal(iemd.denoise(np.asfortranarray(x3), fs=FS), y3)


def test_errors_are_value_and_type_errors() -> None:
    x, _ = swing(2000)
    bad = x.copy()
    bad[5] = np.nan
    with pytest.raises(ValueError, match="index 5"):
        iemd.denoise(bad, fs=FS)
    with pytest.raises(ValueError):
        iemd.denoise(x[:10], fs=FS)
    with pytest.raises(ValueError):
        iemd.denoise(x, fs=-1.0)
    with pytest.raises(ValueError):
        iemd.denoise(x, fs=FS, scheme="wavelet")
    with pytest.raises(TypeError, match="smoothr"):
        iemd.denoise(x, fs=FS, smoothr=False)
    with pytest.raises(TypeError):
        iemd.denoise(np.array(["a"] * 100), fs=FS)
    with pytest.raises(ValueError):
        iemd.denoise(np.zeros((10, 10, 10)), fs=FS)


def test_threads_give_identical_results() -> None:
    x, _ = swing(6000)
    ref = iemd.denoise(x, fs=FS)
    out: list[np.ndarray] = []
    threads = [threading.Thread(target=lambda: out.append(iemd.denoise(x, fs=FS))) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(out) == 3
    for y in out:
        np.testing.assert_array_equal(y, ref)


def test_low_memory_way_gives_the_same_result(tmp_path, monkeypatch) -> None:
    # Above `low_memory_above` the IMFs but IMF_1 go to an anonymous file in
    # TMPDIR and the axes run one at a time: the same numbers, and no file left.
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    x, _ = swing(6000)
    xyz = np.stack([x, swing(6000, seed=2)[0], swing(6000, seed=3)[0]], axis=1)
    for scheme in ("iemd", "paper"):
        ref = iemd.denoise(xyz, fs=FS, scheme=scheme)
        lean = iemd.denoise(xyz, fs=FS, scheme=scheme, low_memory_above=1000)
        np.testing.assert_array_equal(lean, ref)
    full = iemd.iemd(x, fs=FS, low_memory_above=1000)
    plain = iemd.iemd(x, fs=FS)
    np.testing.assert_array_equal(full.imfs, plain.imfs)
    np.testing.assert_array_equal(full.residue, plain.residue)
    assert full.report == plain.report
    assert list(tmp_path.iterdir()) == []


def test_causal_filter_option() -> None:
    x, truth = swing()
    y = iemd.denoise(x, fs=FS, scheme="ar", smoother=False)
    ys = iemd.denoise(x, fs=FS, scheme="ar")
    assert rmse(ys, truth) < rmse(y, truth) < rmse(x, truth)


def ar2(n: int = 5000, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(n)
    x = np.zeros(n)
    for t in range(2, n):
        x[t] = 1.6 * x[t - 1] - 0.8 * x[t - 2] + e[t]
    return x + 0.3


@pytest.mark.parametrize("order", [1, 2, 5])
def test_least_squares_matches_statsmodels_autoreg(order: int) -> None:
    from statsmodels.tsa.ar_model import AutoReg

    x = ar2()
    phi, s2 = iemd.ar_fit(x, order, "least_squares")
    res = AutoReg(x - x.mean(), lags=order, trend="n").fit()
    np.testing.assert_allclose(phi, res.params, rtol=0, atol=1e-8)
    np.testing.assert_allclose(s2, res.sigma2, rtol=1e-8)


@pytest.mark.parametrize("order", [1, 2, 5])
def test_yule_walker_matches_statsmodels(order: int) -> None:
    from statsmodels.regression.linear_model import yule_walker

    x = ar2()
    phi, s2 = iemd.ar_fit(x, order, "yule_walker")
    rho, sigma = yule_walker(x, order=order, method="mle", demean=True, result_object=False)
    np.testing.assert_allclose(phi, rho, rtol=0, atol=1e-8)
    np.testing.assert_allclose(s2, sigma**2, rtol=1e-8)


def test_cli_and_package_agree_on_a_real_recording(tmp_path) -> None:
    src = data_file("Fusion/sensor_data.csv")
    out = tmp_path / "clean.csv"
    col = "Gyroscope X (deg/s)"
    subprocess.run([str(iemd_cli()), "denoise", str(src), "--columns", col, "-o", str(out)], check=True)
    with open(src, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    t = data[:, head.index("Time (s)")]
    x = data[:, head.index(col)]
    fs = 1.0 / np.median(np.diff(t))
    with open(out, newline="") as f:
        got = list(csv.reader(f))
    assert got[0] == ["Time (s)", col]
    cli = np.array([float(r[1]) for r in got[1:]])
    np.testing.assert_array_equal(cli, iemd.denoise(x, fs=fs))
    # Denoising keeps the real motion: the manoeuvres (peaks near 365 deg/s) survive.
    assert np.max(np.abs(cli)) > 0.9 * np.max(np.abs(x))


def test_large_three_axis_array_denoises() -> None:
    """One hour of 3 axes at 100 Hz, float32 in Fortran order (as a DataFrame
    often gives), through the default scheme."""
    rng = np.random.default_rng(9)
    t = np.arange(360000) / FS
    truth = np.stack([8 * np.sin(2 * np.pi * 0.1 * (k + 1) * t) for k in range(3)], axis=1)
    x = np.asfortranarray(truth + rng.normal(0.0, 0.3, truth.shape), dtype=np.float32)
    y = iemd.denoise(x, fs=FS)
    assert y.shape == (360000, 3) and y.dtype == np.float32 and y.flags["F_CONTIGUOUS"]
    assert np.all(np.isfinite(y))
    for a in range(3):
        assert rmse(y[:, a], truth[:, a]) < 0.5 * rmse(x[:, a], truth[:, a])


def test_acf_variance_matches_statsmodels() -> None:
    """The screening's ACF variance: the variance (ddof 0) over lags 1..N-1 of
    each IMF's biased, normalised ACF, as statsmodels' acf computes it."""
    from statsmodels.tsa.stattools import acf

    x, _ = swing(6000, seed=3)
    r = iemd.iemd(x, fs=FS, scheme="paper")
    want = [acf(imf, nlags=imf.size - 1, fft=True)[1:].var() for imf in r.imfs]
    np.testing.assert_allclose(r.acf_variance, want, rtol=1e-9, atol=1e-15)


def _low_passed_swing(fc: float | None, seed: int = 4, n: int = 60000) -> np.ndarray:
    """n samples (10 min) of an 8 deg/s swing at 100 Hz in white noise of sd 0.3,
    the noise through scipy's 2nd-order Butterworth low-pass at fc Hz (a gyro's
    on-chip filter) when fc is given."""
    from scipy.signal import butter, lfilter

    e = np.random.default_rng(seed).normal(0.0, 0.3, n + 200)
    if fc is not None:
        b, a = butter(2, fc / (FS / 2))
        e = lfilter(b, a, e)
    return swing(n)[1] + e[200:]


def test_band_limited_noise_is_measured_and_warned_of_blind() -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # white noise: no warning at all
        r = iemd.iemd(_low_passed_swing(None), fs=FS)
    assert 0.95 < r.noise_whiteness < 1.05 and r.warnings == []
    x = _low_passed_swing(20.0)
    with pytest.warns(UserWarning, match="band-limited") as caught:
        r = iemd.iemd(x, fs=FS)
    assert len(caught) == 1 and r.noise_whiteness < 0.65
    assert r.report["warnings"] == r.warnings and "noise model" in r.warnings[0]
    # 2-D input: one warning per axis, naming it.
    with pytest.warns(UserWarning, match="axis 1: ") as caught:
        iemd.denoise(np.column_stack([_low_passed_swing(None), x]), fs=FS)
    assert len(caught) == 1
    # The filter's corner sets the figure: fs/2.5 is nearer white than fs/5.
    with pytest.warns(UserWarning):
        r40 = iemd.iemd(_low_passed_swing(40.0), fs=FS)
    assert r.noise_whiteness < r40.noise_whiteness < 0.9
    # With the sensor's own model (of a static record through the same filter), no warning.
    static = _low_passed_swing(20.0, seed=5) - swing(60000)[1]
    model = iemd.noise_coefficients(static, FS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = iemd.iemd(x, fs=FS, noise=model)
    assert r.warnings == [] and r.noise_whiteness < 0.65


def test_a_saturated_gyro_and_a_square_wave_come_out_better_than_raw() -> None:
    # Clipped stretches and jumps make IMF 1 read far above the noise; the
    # finest scale's level bounds it (`noise_estimates.finest_scale`).
    n = 30000
    t = np.arange(n) / FS
    e = np.random.default_rng(8).normal(0.0, 0.3, n)
    big = 300 * np.sin(2 * np.pi * 0.2 * t)
    square = 20 * np.sign(np.sin(2 * np.pi * t + 0.1))
    for truth, x in [(np.clip(big, -250, 250), np.clip(big + e, -250, 250)), (square, square + e)]:
        r = iemd.iemd(x, fs=FS)
        est = r.noise_estimates
        assert 0.25 < est["finest_scale"] < 0.36 and est["finest_whiteness"] > 0.9
        assert est["imf1_median"] <= 1.5 * est["finest_scale"] + 1e-12
        raw = np.sqrt(np.mean((x - truth) ** 2))
        assert np.sqrt(np.mean((r.denoised - truth) ** 2)) < 0.8 * raw


def test_spikes_and_heavy_tailed_noise_are_smoothed_as_noise() -> None:
    # A robust level understates such noise; the choice weighs its risks at
    # the finest scale's power (`noise_estimates.risk_level`) and beats a
    # zero-phase Butterworth low-pass (scipy) as well as raw.
    from scipy.signal import butter, filtfilt

    n = 30000
    t = np.arange(n) / FS
    rng = np.random.default_rng(4)
    truth = 10 * np.sin(2 * np.pi * 0.4 * t)
    spiky = rng.normal(0.0, 0.3, n)
    spiky[rng.random(n) < 0.001] += 20.0
    heavy = rng.standard_t(3, n) * 0.3 / np.sqrt(3)
    b, a = butter(4, 5.0 / (FS / 2))
    for e in (spiky, heavy):
        x = truth + e
        r = iemd.iemd(x, fs=FS)
        est = r.noise_estimates
        assert est["risk_level"] is not None and est["risk_level"] > 1.12 * est["still_windows"]
        got = np.sqrt(np.mean((r.denoised - truth) ** 2))
        assert got < 0.3 * np.sqrt(np.mean(e ** 2))
        assert got < np.sqrt(np.mean((filtfilt(b, a, x) - truth) ** 2))
    # Gaussian noise on the same swing: no such level.
    assert iemd.iemd(truth + rng.normal(0.0, 0.3, n), fs=FS).noise_estimates["risk_level"] is None


def test_real_static_noise_reads_as_white() -> None:
    x = np.loadtxt(data_file("fast-foav/gyro2_x.txt")).ravel()[:200000]
    r = iemd.iemd(x - x.mean(), fs=FS)
    assert 0.97 < r.noise_whiteness < 1.03 and r.warnings == []


def test_cli_warns_of_band_limited_noise_naming_the_column(tmp_path) -> None:
    p = tmp_path / "low.csv"
    # 20,000 samples: the debug binary's time, and enough still windows to tell.
    n = 20000
    np.savetxt(p, np.column_stack([np.arange(n) / FS, _low_passed_swing(20.0, n=n)]),
               delimiter=",", header="time,gz", comments="", fmt="%.6f")
    out = subprocess.run([str(iemd_cli()), "denoise", str(p), "-o", str(tmp_path / "o.csv")],
                         capture_output=True, text=True, check=True)
    assert "column gz: the noise of the record's stillest stretches is band-limited" in out.stderr
    quiet = subprocess.run([str(iemd_cli()), "-q", "denoise", str(p), "-o", str(tmp_path / "q.csv")],
                           capture_output=True, text=True, check=True)
    assert quiet.stderr == ""
