"""iemd.Stream as a user calls it: blocks of any size, the warm-up, the lag,
causality, the Kalman filter it runs (against scipy and statsmodels), errors."""

from __future__ import annotations

import functools
import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import iemd

FS = 100.0
# Short settings, so that a minute of record sees a dozen models: fits at 4,
# 8, 13, 18, ... s, each taking over 0.5 s later and faded in over 0.3 s.
QUICK = dict(window=10.0, warmup=4.0, refit_every=5.0, handover=0.5, blend=0.3)


@functools.cache
def record(profile: str = "swing", seconds: float = 60.0, axes: int = 3,
           seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    s = iemd.simulate(profile, duration=seconds, fs=FS, seed=seed, axes=axes)
    return s["gyro"], s["truth"]


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


def per_row(st: iemd.Stream, x: np.ndarray) -> np.ndarray:
    out = [st.push(row) for row in x]
    return np.concatenate([*out, st.finish()])


def whole(st: iemd.Stream, x: np.ndarray) -> np.ndarray:
    return np.concatenate([st.push(x), st.finish()])


# ------------------------------------------------------------- blocks


@pytest.mark.parametrize("lag", [0.0, 0.25])
def test_rows_random_blocks_and_the_whole_array_give_the_same_output(lag: float) -> None:
    x, _ = record()
    one = iemd.Stream(FS, 3, lag=lag, **QUICK)
    want = per_row(one, x)
    assert want.shape == x.shape and want.dtype == np.float64
    assert min(one.refits) >= 8, one.refits
    assert not np.array_equal(want, x)

    rng = np.random.default_rng(3)
    cuts = np.cumsum(rng.integers(0, 400, 200))
    cuts = np.unique(np.concatenate([[0], cuts[cuts < len(x)], [len(x)]]))
    st = iemd.Stream(FS, 3, lag=lag, **QUICK)
    parts = [st.push(x[a:b]) for a, b in zip(cuts[:-1], cuts[1:])]
    parts.append(st.push(x[:0]))  # an empty block: no rows
    assert all(p.ndim == 2 and p.shape[1] == 3 for p in parts)
    assert np.array_equal(np.concatenate([*parts, st.finish()]), want)

    assert np.array_equal(whole(iemd.Stream(FS, 3, lag=lag, **QUICK), x), want)
    # Refits on a thread, strided and Fortran-ordered input, a list of rows.
    threaded = iemd.Stream(FS, 3, lag=lag, refit="thread", **QUICK)
    assert np.array_equal(whole(threaded, x), want)
    wide = np.zeros((len(x), 6))
    wide[:, ::2] = x
    assert np.array_equal(whole(iemd.Stream(FS, 3, lag=lag, **QUICK), wide[:, ::2]), want)
    assert np.array_equal(whole(iemd.Stream(FS, 3, lag=lag, **QUICK), np.asfortranarray(x)), want)
    flipped = np.flipud(np.flipud(x).copy())  # negative row stride
    assert flipped.strides[0] < 0
    assert np.array_equal(whole(iemd.Stream(FS, 3, lag=lag, **QUICK), flipped), want)
    rows = x[:700].tolist()
    assert np.array_equal(whole(iemd.Stream(FS, 3, lag=lag, stream=QUICK), rows),
                          whole(iemd.Stream(FS, 3, lag=lag, **QUICK), x[:700]))


def test_float32_input_is_read_as_float64_and_one_axis_takes_a_series() -> None:
    x, _ = record(axes=1)
    x32 = x.astype(np.float32)
    want = whole(iemd.Stream(FS, 1, lag=0.1, **QUICK), x32.astype(np.float64))
    got = whole(iemd.Stream(FS, 1, lag=0.1, **QUICK), x32)
    assert got.dtype == np.float64 and np.array_equal(got, want)
    # A 1-axis stream: a 1-D series is that many samples, a scalar one sample.
    st = iemd.Stream(FS, 1, lag=0.1, **QUICK)
    series = st.push(x32[:, 0].astype(np.float64)[:-1])
    last = st.push(float(x32[-1, 0]))
    assert series.shape == (len(x) - 11, 1) and last.shape == (1, 1)
    assert np.array_equal(np.concatenate([series, last, st.finish()]), want)


# ------------------------------------------------------------- warm-up, lag


def test_output_is_the_input_delayed_until_the_first_model_takes_over() -> None:
    x, _ = record()
    lag, warmup, handover, blend = 10, 400, 50, 30
    st = iemd.Stream(FS, 3, lag=lag / FS, **QUICK)
    assert (st.lag, st.lag_seconds, st.axes, st.fs) == (lag, 0.1, 3, FS)
    takeover = warmup + handover - 1
    parts = []
    for t, row in enumerate(x):
        out = st.push(row)
        # The push of sample t returns the row of sample t - lag.
        assert out.shape == ((1, 3) if t >= lag else (0, 3))
        if lag <= t < takeover:
            assert np.array_equal(out[0], x[t - lag])
        parts.append(out)
        if t == takeover - 1:
            assert st.refits == [0, 0, 0] and st.models() == [None, None, None]
        if t == takeover:
            assert st.refits == [1, 1, 1] and all(m is not None for m in st.models())
    assert st.pushed == len(x)
    tail = st.finish()
    assert tail.shape == (lag, 3)
    y = np.concatenate([*parts, tail])
    assert y.shape == x.shape
    # The first model fits samples 0..399 and takes over at sample 449: the
    # output of every earlier sample is that sample.
    assert np.array_equal(y[:takeover - lag], x[:takeover - lag])
    assert np.all(y[takeover - lag] != x[takeover - lag])
    # The fade is no step: the largest move between outputs stays within the input's.
    fade = slice(takeover - lag, takeover - lag + blend + 10)
    assert np.abs(np.diff(y[fade], axis=0)).max() < np.abs(np.diff(x[fade], axis=0)).max()


def test_rmse_is_below_raw_after_the_warm_up_and_falls_as_the_lag_grows() -> None:
    x, truth = record(seconds=120.0, axes=1, seed=21)
    tail = slice(1000, None)  # 10 s: past the first models (default settings)
    raw = rmse(x[tail], truth[tail])
    errors = [rmse(whole(iemd.Stream(FS, 1, lag=lag), x)[tail], truth[tail]) for lag in (0.0, 0.05, 0.5)]
    assert errors[0] < 0.7 * raw, (errors, raw)
    assert errors[0] > errors[1] > errors[2], errors


@pytest.mark.parametrize("lag", [0, 5])
def test_no_output_depends_on_samples_beyond_its_lag(lag: int) -> None:
    x, _ = record(seconds=30.0, axes=2, seed=8)
    base = whole(iemd.Stream(FS, 2, lag=lag / FS, **QUICK), x)
    k = np.arange(len(x))[:, None]
    for cut in (0, 120, 399, 450, 1234, 2200):
        changed = x.copy()
        changed[cut:] += 5.0 * np.sin(0.37 * (k[cut:] - cut)) + 1.0
        out = whole(iemd.Stream(FS, 2, lag=lag / FS, **QUICK), changed)
        assert np.array_equal(out[:max(cut - lag, 0)], base[:max(cut - lag, 0)]), cut
        # ...and the output for sample cut - lag uses sample cut (the input
        # itself at lag 0; with a lag, once the first model is in at 449).
        if cut >= lag and (lag == 0 or cut - lag >= 449):
            assert np.all(out[cut - lag] != base[cut - lag]), cut


# ------------------------------------------------------------- the filter it runs


def companion(phi: np.ndarray) -> np.ndarray:
    p = len(phi)
    f = np.zeros((p, p))
    f[0] = phi
    f[1:, :-1] = np.eye(p - 1)
    return f


def steady_gain(m: dict) -> np.ndarray:
    """The steady-state Kalman gain of x_t = sum phi_i x_{t-i} + a_t,
    y_t = mean + x_t + v_t, from scipy's discrete algebraic Riccati solver."""
    from scipy.linalg import solve_discrete_are

    phi = np.asarray(m["phi"])
    p = len(phi)
    q = np.zeros((p, p))
    q[0, 0] = m["sigma2"]
    h = np.zeros((p, 1))
    h[0, 0] = 1.0
    pm = solve_discrete_are(companion(phi).T, h, q, np.array([[m["r"]]]))
    gain: np.ndarray = pm[:, 0] / (pm[0, 0] + m["r"])
    return gain


def kalman_filter(y: np.ndarray, m: dict, gain: np.ndarray) -> np.ndarray:
    """mean + x_{t|t}, from the zero state at y[0], with the given gain."""
    f = companion(np.asarray(m["phi"]))
    xp = np.zeros(len(gain))
    out = np.empty(len(y))
    for t, v in enumerate(y):
        xf = xp + gain * (v - m["mean"] - xp[0])
        out[t] = m["mean"] + xf[0]
        xp = f @ xf
    return out


def test_at_lag_0_the_output_is_the_kalman_filter_of_the_model_in_use() -> None:
    """Every model that takes over is run over the window it was adopted
    with (from the zero state) and faded in linearly from the previous
    output; after the fade the output is its steady-state Kalman filter. The
    reference here is a filter written from the model's parameters, its gain
    from scipy's Riccati solver."""
    x, _ = record(seconds=40.0, axes=2, seed=2)
    window, blend = 1000, 30
    # ladder=False: the fitted model alone (the default adds faster variants
    # of it, weighted by their evidence).
    st = iemd.Stream(FS, 2, lag=0.0, ladder=False, **QUICK)
    y = np.empty_like(x)
    adopted: list[tuple[int, list[dict]]] = []
    for t, row in enumerate(x):
        before = st.refits
        y[t] = st.push(row)[0]
        if st.refits != before:
            assert st.refits == [r + 1 for r in before]
            adopted.append((t, st.models()))
    assert len(adopted) >= 6
    checked = 0
    for k, (t0, models) in enumerate(adopted):
        end = adopted[k + 1][0] if k + 1 < len(adopted) else len(x)
        start = max(0, t0 - window + 1)
        for a, m in enumerate(models):
            assert 1 <= len(m["phi"]) <= 10 and m["sigma2"] > 0 and m["r"] > 0
            ref = kalman_filter(x[start:end, a], m, steady_gain(m))[t0 - start:]
            got = y[t0:end, a]
            # After the fade: the filter itself.
            np.testing.assert_allclose(got[blend:], ref[blend:], rtol=0, atol=1e-9 * np.std(x[:, a]))
            checked += end - t0 - blend
            if k == 0:
                # The first fade starts from the input itself (the warm-up).
                w = np.arange(1, blend + 1) / (blend + 1)
                raw = x[t0:t0 + blend, a]
                np.testing.assert_allclose(got[:blend], raw + w * (ref[:blend] - raw), rtol=0, atol=1e-9)
    assert checked > 0.7 * x.size


def test_the_filter_matches_statsmodels_on_a_model_the_stream_fitted() -> None:
    """statsmodels' Kalman filter of SARIMAX(p, 0, 0) with measurement error,
    on the parameters of a model the stream fitted: its own state-space form
    (phi down the first column) and its own recursions, started as the
    stream starts a model (the zero state at the start of the window it was
    adopted with, the steady-state covariance: scipy's Riccati solution in
    statsmodels' coordinates)."""
    sm = pytest.importorskip("statsmodels.api")
    from scipy.linalg import solve_discrete_are

    x, _ = record(seconds=40.0, axes=1, seed=2)
    st = iemd.Stream(FS, 1, lag=0.0, ladder=False, **QUICK)
    y = np.empty(len(x))
    adopted = []
    for t, row in enumerate(x):
        before = st.refits[0]
        y[t] = st.push(row)[0, 0]
        if st.refits[0] != before:
            adopted.append((t, st.models()[0]))
    (t0, m), (t1, _) = adopted[-2], adopted[-1]
    start = t0 - 1000 + 1  # the 10 s window the model was adopted with
    p = len(m["phi"])
    mod = sm.tsa.statespace.SARIMAX(x[start:t1, 0] - m["mean"], order=(p, 0, 0), trend="n",
                                    measurement_error=True, enforce_stationarity=False)
    values = {f"ar.L{i + 1}": v for i, v in enumerate(m["phi"])}
    values.update({"var.measurement_error": m["r"], "sigma2": m["sigma2"]})
    assert set(values) == set(mod.param_names)
    params = np.array([values[n] for n in mod.param_names])
    mod.update(params)
    ssm = mod.ssm
    sel = ssm["selection"]
    cov = solve_discrete_are(ssm["transition"].T, ssm["design"].T, sel @ ssm["state_cov"] @ sel.T, ssm["obs_cov"])
    mod.initialize_known(np.zeros(p), cov)
    ref = m["mean"] + mod.filter(params).filtered_state[0][t0 - start:]
    got = y[t0:t1]
    blend = 30  # after the fade from the previous model
    np.testing.assert_allclose(got[blend:], ref[blend:], rtol=0, atol=1e-9 * np.std(x))
    # Another model's filter is visibly different: the check can fail.
    other = dict(m, r=2.0 * m["r"])
    assert np.abs(kalman_filter(x[start:t1, 0], other, steady_gain(other))[t0 - start + blend:]
                  - got[blend:]).max() > 1e-3


def test_a_noise_model_sets_the_white_level(tmp_path: Path) -> None:
    x, _ = record("static", seconds=20.0, axes=2, seed=2)
    n = {"n_deg_per_sqrt_h": 1.8, "b_deg_per_h": 0.0, "k_deg_per_h_1p5": 0.0}
    white = (1.8 / 60.0) ** 2 * FS  # (N / 60 deg/s/sqrt(Hz))^2 fs, per sample
    for noise in (n, [n, n], {k: [v, v] for k, v in n.items()}):
        st = iemd.Stream(FS, 2, noise=noise, **QUICK)
        st.push(x[:1200])
        for m in st.models():
            assert m is not None and 0.5 * white < m["r"] <= white * (1 + 1e-12), (m["r"], white)
    path = tmp_path / "noise.json"
    path.write_text(json.dumps(n))
    st = iemd.Stream(FS, 2, noise=path, **QUICK)
    st.push(x[:1200])
    assert all(0.5 * white < m["r"] <= white * (1 + 1e-12) for m in st.models())
    with pytest.raises(ValueError):
        iemd.Stream(FS, 2, noise=[n, n, n])
    with pytest.raises(TypeError, match="noise"):
        iemd.Stream(FS, 2, noise=1.8)


# ------------------------------------------------------------- threads


def test_a_large_block_releases_the_gil_and_threads_give_the_same_bits() -> None:
    # Long enough that a push takes well over the 0.05 s the stall check
    # needs (120 s x 3 axes took 0.05-0.07 s on a 2-core machine).
    x, _ = record(seconds=600.0, axes=3, seed=9)
    want = [whole(iemd.Stream(FS, 3, lag=lag), x) for lag in (0.0, 0.2)]
    got: dict[float, np.ndarray] = {}
    spent: list[float] = []

    def worker(lag: float) -> None:
        t0 = time.perf_counter()
        got[lag] = whole(iemd.Stream(FS, 3, lag=lag), x)
        spent.append(time.perf_counter() - t0)

    threads = [threading.Thread(target=worker, args=(lag,)) for lag in (0.0, 0.2)]
    last = time.perf_counter()
    longest = 0.0
    for th in threads:
        th.start()
    while any(th.is_alive() for th in threads):
        now = time.perf_counter()
        longest = max(longest, now - last)
        last = now
    for th in threads:
        th.join()
    assert np.array_equal(got[0.0], want[0]) and np.array_equal(got[0.2], want[1])
    assert min(spent) > 0.05, spent
    assert longest < 0.5 * min(spent), f"main thread stalled {longest:.3f} s of {min(spent):.3f} s"


# ------------------------------------------------------------- errors


def test_a_non_finite_value_names_its_axis_and_index_and_leaves_the_stream_as_it_was() -> None:
    x, _ = record(axes=3)
    want = whole(iemd.Stream(FS, 3, lag=0.1, **QUICK), x)
    st = iemd.Stream(FS, 3, lag=0.1, **QUICK)
    parts = [st.push(x[:100])]
    bad = x[100:200].copy()
    bad[17, 2] = np.nan
    with pytest.raises(ValueError, match=r"index 117 of axis 2"):
        st.push(bad)
    row = x[100].copy()
    row[1] = np.inf
    with pytest.raises(ValueError, match=r"index 100 of axis 1"):
        st.push(row)
    assert st.pushed == 100
    parts.append(st.push(x[100:]))
    assert np.array_equal(np.concatenate([*parts, st.finish()]), want)


def test_wrong_shapes_are_value_errors() -> None:
    st = iemd.Stream(FS, 3)
    with pytest.raises(ValueError, match="3 axes"):
        st.push(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="3 axes"):
        st.push(np.zeros(4))
    with pytest.raises(ValueError, match="3 axes"):
        st.push(1.0)
    with pytest.raises(ValueError, match="shape"):
        st.push(np.zeros((2, 2, 3)))
    with pytest.raises(TypeError, match="real numbers"):
        st.push(np.array(["a", "b", "c"]))
    with pytest.raises(TypeError, match="real numbers"):
        st.push(np.zeros(3, dtype=complex))
    assert st.pushed == 0


def test_push_after_finish_is_a_value_error() -> None:
    st = iemd.Stream(FS, 2, lag=0.05)
    assert st.push(np.ones((3, 2))).shape == (0, 2)
    assert np.array_equal(st.finish(), np.ones((3, 2)))
    with pytest.raises(ValueError, match="finish"):
        st.push(np.ones(2))
    assert st.finish().shape == (0, 2)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"lag": -0.1}, "lag"),
        ({"lag": 100.0}, "window"),  # a window (90 s) must hold lag + 1 samples
        ({"window": -1.0}, "window"),
        ({"window": 0.1}, "window"),  # too short at this rate
        ({"warmup": 100.0}, "warmup"),  # longer than the window
        ({"handover": 3.0, "blend": 0.5, "warmup": 2.0}, "handover"),
        ({"refit_every": 0.0}, "refit_every"),
        ({"blend": float("nan")}, "blend"),
        ({"lag": float("inf")}, "lag"),
        ({"fit_samples": 10}, "fit_samples"),
        ({"refit": "later"}, "refit"),
        ({"ar_max_order": 0}, "ar_max_order"),
        ({"fs": 0.0}, "sampling rate"),
        ({"axes": 0}, "axes"),
    ],
)
def test_bad_values_are_value_errors_naming_the_option(options: dict, match: str) -> None:
    kw = {"fs": FS, "axes": 2, **options}
    with pytest.raises(ValueError, match=match):
        iemd.Stream(**kw)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"windw": 3.0}, "windw"),
        ({"smoother": False}, "smoother"),  # an option of the offline denoiser
        ({"stream": {"bogus": 1}}, "bogus"),
        ({"stream": {"lag": 0.1}}, "lag"),
        ({"stream": 3}, "stream"),
        ({"window": "long"}, "window"),
        ({"fit_samples": 100.5}, "fit_samples"),
        ({"refit": True}, "refit"),
        ({"axes": 1.5}, "axes"),
        ({"lag": "0.1"}, "lag"),
    ],
)
def test_wrong_types_and_unknown_options_are_type_errors_naming_them(options: dict, match: str) -> None:
    kw = {"fs": FS, "axes": 2, **options}
    with pytest.raises(TypeError, match=match):
        iemd.Stream(**kw)


def test_the_offline_denoiser_refuses_the_stream_settings() -> None:
    x, _ = record(axes=1)
    with pytest.raises(TypeError, match="window"):
        iemd.denoise(x[:, 0], fs=FS, window=5.0)


def test_the_ladder_follows_a_turn_after_a_still_start():
    """A model fitted on a still start smooths the turn that follows into a
    ramp; the default's faster variants follow it (below raw), the fitted
    model alone (ladder=False) does not."""
    noise = iemd.simulate("static", preset="3dm-10a", duration=60.0, fs=FS, seed=9)
    t = np.arange(noise["gyro"].shape[0]) / FS
    truth = np.where((t > 20) & (t < 23), 120.0 * np.sin(np.pi * (t - 20) / 3), 0.0)
    x = noise["gyro"][:, 0] - noise["truth"][:, 0] + truth
    raw = np.sqrt(np.mean((x - truth) ** 2))
    out = {}
    for ladder in (True, False):
        st = iemd.Stream(FS, 1, lag=0.0, ladder=ladder)
        y = np.concatenate([st.push(x), st.finish()])[:, 0]
        out[ladder] = np.sqrt(np.mean((y - truth) ** 2))
    assert out[True] < raw < out[False], (out, raw)


@pytest.mark.parametrize("clip", [None, 250.0])
def test_a_swing_of_300_deg_per_s_comes_out_better_than_raw_at_lag_0(clip):
    """A hand-turned swing of 300 deg/s (and a gyro saturating at 250):
    the stream's white level stays near the sensor's, so even the causal
    output is well below the raw error."""
    noise = iemd.simulate("static", preset="3dm-10a", duration=300.0, fs=FS, seed=2)
    t = np.arange(noise["gyro"].shape[0]) / FS
    truth = 300.0 * np.sin(2 * np.pi * 0.2 * t)
    x = noise["gyro"][:, 0] - noise["truth"][:, 0] + truth
    if clip is not None:
        truth, x = np.clip(truth, -clip, clip), np.clip(x, -clip, clip)
    st = iemd.Stream(FS, 1, lag=0.0)
    y = np.concatenate([st.push(x), st.finish()])[:, 0]
    tail = slice(10_000, None)
    assert rmse(y[tail], truth[tail]) < 0.98 * rmse(x[tail], truth[tail])
    assert 0.04 < st.models()[0]["r"] < 0.2


@pytest.mark.parametrize("with_model", [False, True])
def test_a_gyro_behind_its_on_chip_low_pass_comes_out_well_below_raw(with_model):
    """The sensor's noise through scipy's 2nd-order Butterworth at 20 Hz (a
    gyro's digital low-pass filter) under a swing: blind, the stream reads
    the level of the band below the corner from the window's stillest
    stretches; with the sensor's noise model it keeps the model's level.
    Either way the output is well below the raw error (it had been within 1%
    of the input blind, 10% with the model)."""
    from scipy.signal import butter, lfilter

    noise = iemd.simulate("static", preset="3dm-10a", duration=200.0, fs=FS, seed=6)
    e = noise["gyro"][:, 0] - noise["truth"][:, 0]
    b, a = butter(2, 20.0 / (FS / 2.0))
    t = np.arange(e.size) / FS
    truth = 10.0 * np.sin(2 * np.pi * 0.4 * t)
    x = lfilter(b, a, e) + truth
    kw = {"noise": {"n_deg_per_sqrt_h": 1.8, "b_deg_per_h": 0.0, "k_deg_per_h_1p5": 0.0}} \
        if with_model else {}
    st = iemd.Stream(FS, 1, lag=1.0, **kw)
    y = np.concatenate([st.push(x), st.finish()])[:, 0]
    tail = slice(10_000, None)
    assert rmse(y[tail], truth[tail]) < 0.6 * rmse(x[tail], truth[tail])
    white = (1.8 / 60.0) ** 2 * FS
    assert 0.6 * white < st.models()[0]["r"] <= white * (1 + 1e-12), (st.models()[0]["r"], white)
