#!/usr/bin/env python3
"""The blind default on kinds of record that ``benches/quality.py`` does not hold.

Each record is 10 minutes at 100 Hz (unless its name says otherwise) of a known motion plus the
static error of the simulator's ``3dm-10a`` preset (white level about 0.3 deg/s), or a noise of
another kind; the truth is the motion. Kinds of motion: a swing in rad/s (the unit must not
matter), at 1 kHz and 50 Hz, on a 500 deg/s offset, 1,000 samples long; square waves and random
steps (jumps every 20-200 samples); swings of 300 and 400 deg/s clipped at 250 (a saturated
gyro); a 25 Hz vibration and a 45 Hz tone in the truth, and on the quiet ``tactical`` preset at
200 Hz a 50 Hz vibration and a 90 Hz tone; a chirp to 40 Hz; smooth random motion.
Kinds of noise: coarse quantisation (a swing at 0.5 deg/s per LSB, a still record at 1 deg/s),
5% of samples held (a logger repeating its last value), 0.1% spikes of 20 deg/s, Student-t(3)
noise, the noise tripled halfway (motors starting), a consumer-grade sensor.

Printed per record: the RMSE of raw, ``iemd`` (and what it chose), and each peer of
``../shared/peers/baselines.py`` (``butter_lp``, ``wavelet_ti``, ``wavelet_denoise``,
``ar_rts``); ``iemd``'s ratio to the best peer and to raw. Then the records worse than raw and
those where ``iemd`` is not best. No truth is seen by ``iemd``.

    python benches/robustness.py [--seeds 1,2]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np

import iemd

PEERS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "peers")
if not os.path.isfile(os.path.join(PEERS_DIR, "baselines.py")):
    sys.exit(f"robustness.py: the outside baselines are missing: {PEERS_DIR}/baselines.py")
sys.path.insert(0, PEERS_DIR)
import baselines  # noqa: E402  (outside reference code, not part of the project)

# Expected on some records; one line per record would bury the table.
warnings.filterwarnings("ignore", category=UserWarning)

PEERS = {
    "butter": lambda x, fs: baselines.butter_lp(x, fs),
    "wavelet_ti": lambda x, fs: baselines.wavelet_ti(x, fs),
    "wavelet": lambda x, fs: baselines.wavelet_denoise(x, fs),
    "ar_rts": lambda x, fs: baselines.ar_rts(x, fs)[0],
}


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def static_error(n: int, fs: float, seed: int, preset: str = "3dm-10a") -> np.ndarray:
    s = iemd.simulate("static", preset=preset, duration=n / fs, fs=fs, seed=seed)
    return np.asarray(s["gyro"])[:, 0] - np.asarray(s["truth"])[:, 0]


def swing_at(fs: float, n: int, seed: int):
    t = np.arange(n) / fs
    truth = 10 * np.sin(2 * np.pi * 0.4 * t)
    return truth, truth + static_error(n, fs, seed)


def records(seed: int):
    """(name, truth, record, fs) of every kind, for one seed."""
    rng = np.random.default_rng(seed)
    fs, n = 100.0, 60000
    t = np.arange(n) / fs
    e = static_error(n, fs, seed)
    swing = 10 * np.sin(2 * np.pi * 0.4 * t)
    yield "swing (as in quality.py)", swing, swing + e, fs
    k = np.pi / 180
    yield "swing in rad/s", swing * k, (swing + e) * k, fs
    yield ("swing at 1 kHz", *swing_at(1000.0, 300000, seed), 1000.0)
    yield ("swing at 50 Hz", *swing_at(50.0, 30000, seed), 50.0)
    yield "500 deg/s + swing", 500 + swing, 500 + swing + e, fs
    yield "swing, 1000 samples", swing[:1000], (swing + e)[:1000], fs
    yield "swing, LSB 0.5 deg/s", swing, np.round((swing + e) / 0.5) * 0.5, fs
    yield "still, LSB 1 deg/s", np.zeros(n), np.round(e), fs
    held = swing + e
    for i in np.nonzero(rng.random(n) < 0.05)[0]:
        if i > 0:
            held[i] = held[i - 1]
    yield "swing, 5% samples held", swing, held, fs
    spiky = swing + e
    at = rng.choice(n, n // 1000, replace=False)
    spiky[at] += rng.choice([-1.0, 1.0], at.size) * 20
    yield "swing, 0.1% spikes of 20", swing, spiky, fs
    yield "swing, t(3) noise of sd 0.3", swing, swing + rng.standard_t(3, n) * 0.3 / np.sqrt(3), fs
    louder = e.copy()
    louder[n // 2:] *= 3
    yield "swing, noise x3 after half", swing, swing + louder, fs
    yield "swing, consumer", swing, swing + static_error(n, fs, seed, "consumer"), fs
    for hz in (1.0, 2.5):
        sq = 20 * np.sign(np.sin(2 * np.pi * hz * t + 0.1))
        yield f"{hz} Hz square wave of 20", sq, sq + e, fs
    levels, i = [], 0
    while i < n:
        hold = int(rng.uniform(20, 200))
        levels += [rng.uniform(-50, 50)] * hold
        i += hold
    steps = np.array(levels[:n])
    yield "random steps every 0.2-2 s", steps, steps + e, fs
    big = 300 * np.sin(2 * np.pi * 0.2 * t)
    yield "300 deg/s swing clipped at 250", np.clip(big, -250, 250), np.clip(big + e, -250, 250), fs
    big = 400 * np.sin(2 * np.pi * 0.05 * t) * np.sin(2 * np.pi * 0.011 * t)
    yield "400 deg/s turns clipped at 250", np.clip(big, -250, 250), np.clip(big + e, -250, 250), fs
    vib = swing + 2 * np.sin(2 * np.pi * 25 * t)
    yield "swing + 2 deg/s at 25 Hz", vib, vib + e, fs
    tone = 3 * np.sin(2 * np.pi * 45 * t)
    yield "3 deg/s at 45 Hz", tone, tone + e, fs
    chirp = 5 * np.sin(2 * np.pi * (0.1 * t + (40 - 0.1) * t**2 / (2 * t[-1])))
    yield "chirp 0.1-40 Hz of 5", chirp, chirp + e, fs
    # A quiet sensor under a persistent vibration at fs/4 and a tone near fs/2.
    fs2 = 200.0
    t2 = np.arange(n) / fs2
    quiet = static_error(n, fs2, seed, "tactical")
    vib = 10 * np.sin(2 * np.pi * 0.4 * t2) + 2 * np.sin(2 * np.pi * 50 * t2)
    yield "tactical 200 Hz: swing + 50 Hz", vib, vib + quiet, fs2
    tone = 3 * np.sin(2 * np.pi * 90 * t2)
    yield "tactical 200 Hz: 3 deg/s at 90 Hz", tone, tone + quiet, fs2
    from scipy.signal import butter, filtfilt
    b, a = butter(2, 1.0 / (fs / 2))
    smooth = filtfilt(b, a, np.cumsum(rng.standard_normal(n)) * 0.05)
    yield "smooth random motion below 1 Hz", smooth, smooth + e, fs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1,2")
    args = ap.parse_args()
    worse, behind, total = [], [], 0
    t_all = time.time()
    for seed in (int(s) for s in args.seeds.split(",")):
        print(f"seed {seed}")
        print(f"{'record':34s} {'raw':>8s} {'iemd':>8s}  {'chose':28s} "
              + " ".join(f"{k:>10s}" for k in PEERS) + "  /best  /raw")
        for name, truth, x, fs in records(seed):
            r = iemd.iemd(x, fs=fs)
            got = rmse(r.denoised, truth)
            peers = {k: rmse(f(x, fs), truth) for k, f in PEERS.items()}
            raw = rmse(x, truth)
            best = min(peers.values())
            total += 1
            if got > raw:
                worse.append(f"{name} (seed {seed}) {got / raw:.2f}x raw")
            if got >= best:
                behind.append(f"{name} (seed {seed}) {got / best:.2f}x the best peer")
            print(f"{name:34s} {raw:8.4f} {got:8.4f}  {r.chosen:28s} "
                  + " ".join(f"{v:10.4f}" for v in peers.values())
                  + f"  {got / best:5.2f} {got / raw:5.2f}", flush=True)
    print(f"\nrecords worse than raw: {len(worse)}/{total}" + "".join(f"\n  {w}" for w in worse))
    print(f"records where iemd is not best: {len(behind)}/{total}" + "".join(f"\n  {b}" for b in behind))
    print(f"wall time {time.time() - t_all:.0f} s")


if __name__ == "__main__":
    main()
