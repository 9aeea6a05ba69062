#!/usr/bin/env python3
"""Quality benchmark: RMSE and SNR against the truth for iemd and the outside peers.

Cases (names ``motion/preset``, ``real_noise/motion`` or the recording's name)
  Simulated noise, every case once per preset (``--presets``, default ``3dm-10a`` and the noisier
  ``consumer``) and per seed (``--seeds``, default 1, 2, 3); one axis per record:
    static      ``iemd.simulate``: 1 h (``--quick``: 10 min), 100 Hz, x axis, truth 0
    rotation    ``iemd.simulate``: constant 10 deg/s, 10 min, x axis
    swing       ``iemd.simulate``: 10 deg/s sine at 0.4 Hz, 10 min, x axis
    sweep       ``iemd.simulate``: logarithmic chirp 0.01-5 Hz, 10 deg/s, 10 min, x axis
    vehicle     ``iemd.simulate``: 10 min drive, z axis (yaw: by far the most motion)
    steps       turntable step test: constant rates from {-30, -25, .., 30} deg/s (never the
                same twice running), starting and ending at 0, each held 20-60 s; 10 min
    ramp        tilt table: 0 for 20-40 s, up to 30 deg/s over 180-240 s, held 10-30 s, back
                to 0 over 180-240 s, then 0; 10 min
    slow_sweep  logarithmic chirp from 1/300 Hz to 1/30 Hz (periods of minutes), 10 deg/s,
                random phase; 10 min
    bursts      20 min still with 4-6 bursts 1-3 s long at random times (at least 60 s apart):
                Hann-windowed oscillations at 1-4 Hz or Hann pulses, peak 20-50 deg/s, random sign
    two_tones   8 deg/s at 0.3 Hz plus 3 deg/s at 2.2 Hz, random phases; 10 min
    walk_motion real foot-mounted walks, ``Gait-Tracking/short_walk.csv`` and ``long_walk.csv``
                (about 398 Hz), each gyro axis decimated by 4 (zero-phase FIR, about 99.4 Hz):
                6 records per seed
    turn_motion the three full turns of ``imucal/example_ferraris_session.csv`` (``x_rot``,
                ``y_rot``, ``z_rot`` of ``_list.json``, 2 s either side added), all three gyro
                axes, 102.4 Hz: 9 records per seed
  The schedules (steps, ramp, bursts, phases) are drawn from the seed, the same for every preset.
  For the five ``iemd.simulate`` profiles the record is the simulator's ``gyro`` and the truth its
  ``truth``. For the others the truth is the motion (for walk_motion and turn_motion the real
  recording itself, whose own noise is small next to the added noise) and the record is
  ``Quant(truth + e)``, where e = ``gyro - truth`` of ``iemd.simulate("static", preset=P, fs=fs,
  seed=...)`` (the record's seed; for walk_motion and turn_motion seed 1,000,000 + 100 seed + i,
  an independent noise per record i), and Quant re-quantises the sum to the preset's
  LSB (0.01 deg/s for 3dm-10a, 0.061 for consumer, 0.005 for imu-200a, none for tactical), as the
  sensor would. In every simulated case the error therefore includes the preset's constant bias
  (0.5 deg/s for consumer, 0 for 3dm-10a), which no denoiser removes; the five simulator profiles
  include its scale-factor error too, the others do not (the error is taken at rest).
  ``--calibrated`` counts these as truth instead (truth = (1 + s) motion + b0 for the simulator
  profiles, motion + b0 for the others), as the real-noise cases count the record's long-term mean:
  the error is then the noise alone.

  Low-passed noise, ``dlpf_<motion>/<preset>`` for static, swing and vehicle (the simulator's
  truth, 10 min): the record is Quant(truth + L(e)), e as above and L a causal 2nd-order
  Butterworth low-pass at 20 Hz (fs/5): the digital low-pass filter that consumer MEMS gyros run
  on chip (an MPU-6050's DLPF setting of 20 Hz, say), which makes the noise's spectrum fall above
  20 Hz and neighbouring samples' noise correlated (the imucal still poses show the same: lag-1
  correlation 0.11-0.28, the density above 40 Hz about half that below 30 Hz). The motion is not
  filtered (the case is about the noise's colour, not the filter's delay). The noise model of
  the model run is that of a separate static record through the same filter.

  Real noise, ``real_noise/<motion>`` for static, rotation, swing, sweep, vehicle (the
  simulator's truth), steps, ramp, slow_sweep, bursts, two_tones (all 10 min here, bursts too) and
  walk_motion (the decimated walks as above, taken as 100 Hz): ``fast-foav/gyro2_x.txt``
  (238,256 samples of one static L3G-class axis, LSB 0.00875 deg/s, sample rate unknown: taken as
  100 Hz). The first 2/3 of the record supplies the noise, the last third the noise model (below).
  A record is Quant(segment + motion) - m, the segment at offset u (L2 - n) (L2 the length of the
  first 2/3, n the record's, u uniform from the seed and the record's index), Quant to the
  record's LSB 0.00875 deg/s and m the mean of the whole record; the truth is the motion
  (the motion plus the record's long-term mean, i.e. 0 after it is removed; never the segment's
  own mean, so its warm-up drift counts as error).

  Real still segments (truth = the segment's own mean: the true rate is constant but the bias
  unknown), blind run only:
    imucal      the six static poses of ``imucal/example_ferraris_session.csv`` ([start, end)
                of ``_list.json``, keys x_p .. z_a), all three gyro axes, 102.4 Hz
    fusion      the first 5 s of ``Fusion/sensor_data.csv``, all three axes, fs from the times
  Cases that need ``../shared/data`` are skipped with a message when it is absent.

Runs (``--noise-model``)
  blind   ``iemd.iemd(x, fs)``: the default denoiser sees the record only.
  model   ``iemd.iemd(x, fs, noise=NM)``, NM = ``iemd.noise_coefficients(s, fs)`` of a separate
          static record s with the same noise: ``iemd.simulate("static", preset=P, duration=1800,
          fs=fs, seed=1000 + seed)`` for simulated noise, the last third of gyro2_x.txt for real
          noise. The still segments (imucal, fusion) have no separate static record: blind only.
          When the installed iemd has no ``noise=`` keyword this run is skipped with a note.
  Only the default changes between runs; every other column is the same in both.

Methods
  raw; iemd's schemes ``ar``, ``emd``, ``paper`` (blind; shown as columns) and ``iemd`` (the
  default; ``iemd+NM`` in the model run); the outside peers of ``../shared/peers/baselines.py``:
  ``wavelet_bayes`` (sym8 BayesShrink), ``wavelet_ti`` (its translation-invariant form, 16
  shifts), ``butter`` (4th-order zero-phase Butterworth, 5 Hz) and ``ar_rts`` (AR + white
  noise, maximum-likelihood R, RTS smoother; compiled by numba when installed: printed).

Metrics
  RMSE = sqrt(mean((est - truth)^2)) deg/s. SNR = 10 log10(sum truth^2 / sum (est - truth)^2)
  dB, truth not centred, for the cases whose truth is not constant zero or unknown (not for
  static, real_noise/static, imucal, fusion). Per case the RMSEs are averaged over the records
  (seeds x segments/axes); ratio = mean RMSE(iemd) / lowest mean RMSE among the peers
  (wavelet_bayes, wavelet_ti, butter, ar_rts; not iemd's own schemes); worst = the highest
  per-record ratio (iemd over that record's best peer); "<=raw" = iemd's RMSE is not above raw's
  on every record; floor = raw's mean |mean error| over the best peer's mean RMSE, the ratio of
  an estimate that keeps the record's mean (as a denoiser without the truth does) and is exact but
  for that constant, a bound no such estimate beats (the sensor's turn-on bias is not in the
  truth; the geometric mean of the floors is printed in the summary); with ``--oracle``, oracle =
  the ratio of the candidate of least true RMSE per record among iemd's own (``_iemd.
  candidate_outputs``, the run's noise model included): what a choice that saw the truth would
  score, so that the choice's loss and the candidates' own show apart; chosen = the candidates iemd chose, with counts; sigma = the noise level iemd
  reports (``report["noise_level"]``, mean over records, with its sources), when it does.

Targets, per run (printed as met / NOT met)
  records where iemd is worse than raw: 0 (hard); geometric mean of the case ratios <= 0.6;
  worst single record ratio <= 1.05; cases where iemd is strictly best (ratio < 1) are counted.
  In the geometric mean a case ratio below 0.1 counts as 0.1 (a still segment whose truth is its
  own mean gives ratio ~0 when iemd returns the mean; it would otherwise decide the mean alone).
  Blind run: the walking cases (motion that fills the finest scale: walk_motion/*,
  real_noise/walk_motion) only need case ratio <= 1.0 and are left out of the geometric mean and
  the worst-record figure (both are also printed over all cases).

Output
  Per run a table of every method's mean RMSE per case with ratio, worst, <=raw, chosen and
  sigma; an SNR table; the noise models used; per run the summary against the targets; the time
  per method. Progress goes to stderr. ``--json OUT`` writes every number (per record too).

Usage
  python benches/quality.py [--quick] [--seeds 1,2,3] [--presets 3dm-10a,consumer]
      [--cases PREFIX,...] [--noise-model {blind,model,both}] [--calibrated] [--json OUT] [--list]
  --cases takes case names or prefixes of them: ``--cases steps,real_noise`` runs steps/* and
  every real_noise/* case; ``--cases real_noise/swing`` that one. ``--list`` prints the names.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import sys
import time
import traceback
import warnings
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.normpath(os.path.join(HERE, "..", "..", "shared"))
PEERS_DIR = os.path.join(SHARED, "peers")
DATA = os.path.join(SHARED, "data")

try:
    import iemd
    from iemd import _iemd
except ImportError:
    sys.exit("quality.py: the iemd package is not installed (run `pip install .` at the repository root)")

# The band-limited-noise warning is the report's (`noise_whiteness`): on the dlpf cases it is
# expected, and a line per record would bury the tables.
warnings.filterwarnings("ignore", message=r".*band-limited", category=UserWarning)

if not os.path.isfile(os.path.join(PEERS_DIR, "baselines.py")):
    sys.exit(f"quality.py: the outside baselines are missing: {os.path.join(PEERS_DIR, 'baselines.py')}")
sys.path.insert(0, PEERS_DIR)
import baselines  # noqa: E402  (outside reference code, not part of the project)

SCHEMES = ("ar", "emd", "paper")          # iemd's other schemes: columns only
PEERS = ("wavelet_bayes", "wavelet_ti", "butter", "ar_rts")
BLIND, MODEL = "iemd", "iemd+NM"          # the default, blind and with the noise model
RUNS = {"blind": BLIND, "model": MODEL}

SIM_PROFILES = ("static", "rotation", "swing", "sweep", "vehicle")
SYNTH_MOTIONS = ("steps", "ramp", "slow_sweep", "bursts", "two_tones")
REAL_MOTION = ("walk_motion", "turn_motion")
DLPF_MOTIONS = ("static", "swing", "vehicle")
DLPF_HZ = 20.0                            # the on-chip low-pass of the dlpf_* cases' noise
DLPF_WARMUP = 200                         # samples of the filter's start dropped
REAL_NOISE_MOTIONS = SIM_PROFILES + SYNTH_MOTIONS + ("walk_motion",)
WALKING = ("walk_motion",)                # motion filling the finest scale: the blind run's rule
DEFAULT_PRESETS = ("3dm-10a", "consumer")
# Rate LSB of each simulator preset (crates/iemd-core/src/simulate.rs), deg/s; 0 = none.
PRESET_LSB = {"3dm-10a": 0.01, "imu-200a": 0.005, "tactical": 0.0, "consumer": 0.061}
# Constant gyro bias (deg/s) and scale-factor error of each preset (same source), for --calibrated.
PRESET_CAL = {"3dm-10a": (0.0, 0.0), "imu-200a": (0.2, 500e-6), "tactical": (1.0 / 3600.0, 100e-6),
              "consumer": (0.5, 1000e-6)}
CALIBRATED = False                        # set by --calibrated
REAL_NOISE_FILE = os.path.join(DATA, "fast-foav", "gyro2_x.txt")
REAL_NOISE_FS = 100.0                     # not stated upstream
REAL_NOISE_LSB = 0.00875
FS = 100.0
NOISE_MODEL_SECONDS = 1800.0
NOISE_SEED_BASE = 1_000_000               # simulator seeds of the walk and turn records' noise

TARGET_GEOMEAN = 0.6
TARGET_WORST = 1.05
TARGET_WALKING = 1.0
# A case ratio below this counts as this in the geometric mean: where a constant is exact (a
# still segment whose truth is its own mean, when iemd returns the mean) the ratio is ~0 and
# would otherwise decide the mean alone.
GEOMEAN_FLOOR = 0.1

HAVE_RESULT = hasattr(iemd, "iemd")
SALT = {m: i + 1 for i, m in enumerate(SIM_PROFILES + SYNTH_MOTIONS + REAL_MOTION)}


# ----------------------------------------------------------------------------- motions


def _rng(seed, motion, *extra):
    return np.random.default_rng([int(seed), SALT[motion], *extra])


def motion_steps(n, fs, rng):
    """Constant rates held 20-60 s each, from 0 back to 0, never the same level twice running."""
    T = n / fs
    levels = np.arange(-30, 31, 5)
    levels = levels[levels != 0]
    knots, vals = [0.0], [0.0]
    acc, cur = 0.0, 0.0
    first = True
    while T - acc > 80.0:
        d = rng.uniform(20.0, 60.0)
        if not first:
            cur = float(rng.choice(levels[levels != cur]))
        vals.append(cur)
        acc += d
        knots.append(acc)
        first = False
    rest = T - acc
    if rest > 60.0:                       # split so that every dwell stays within 20-60 s
        acc += rest / 2
        vals.append(float(rng.choice(levels[levels != cur])))
        knots.append(acc)
    vals.append(0.0)
    t = np.arange(n) / fs
    idx = np.searchsorted(np.array(knots[1:]), t, side="right")
    return np.array(vals[1:])[np.minimum(idx, len(vals) - 2)]


def motion_ramp(n, fs, rng):
    t = np.arange(n) / fs
    lead, up, hold, down = (rng.uniform(20, 40), rng.uniform(180, 240), rng.uniform(10, 30),
                            rng.uniform(180, 240))
    k = np.cumsum([0.0, lead, up, hold, down])
    return np.interp(t, np.r_[k, max(t[-1], k[-1]) + 1.0], [0, 0, 30, 30, 0, 0])


def motion_slow_sweep(n, fs, rng):
    t = np.arange(n) / fs
    T, f0, f1 = n / fs, 1 / 300, 1 / 30
    phase = 2 * np.pi * f0 * T / math.log(f1 / f0) * ((f1 / f0) ** (t / T) - 1.0)
    return 10.0 * np.sin(phase + rng.uniform(0, 2 * np.pi))


def motion_bursts(n, fs, rng):
    T = n / fs
    k = int(rng.integers(4, 7))
    while True:
        t0 = np.sort(rng.uniform(30.0, T - 33.0, k))
        if np.all(np.diff(t0) >= 60.0):
            break
    w = np.zeros(n)
    for start in t0:
        d = rng.uniform(1.0, 3.0)
        a = rng.uniform(20.0, 50.0) * rng.choice([-1.0, 1.0])
        i0, m = int(round(start * fs)), int(round(d * fs))
        tt = np.arange(m) / fs
        hann = np.sin(np.pi * np.arange(m) / (m - 1)) ** 2
        if rng.random() < 0.5:            # windowed oscillation
            w[i0:i0 + m] += a * hann * np.sin(2 * np.pi * rng.uniform(1.0, 4.0) * tt)
        else:                             # pulse
            w[i0:i0 + m] += a * hann
    return w


def motion_two_tones(n, fs, rng):
    t = np.arange(n) / fs
    return (8.0 * np.sin(2 * np.pi * 0.3 * t + rng.uniform(0, 2 * np.pi))
            + 3.0 * np.sin(2 * np.pi * 2.2 * t + rng.uniform(0, 2 * np.pi)))


SYNTH = {"steps": (motion_steps, 600.0), "ramp": (motion_ramp, 600.0),
         "slow_sweep": (motion_slow_sweep, 600.0), "bursts": (motion_bursts, 1200.0),
         "two_tones": (motion_two_tones, 600.0)}
# the real-noise cases: 10 min each (bursts too, so that segments at three offsets fit)
SYNTH_REAL = dict(SYNTH, bursts=(motion_bursts, 600.0))


def profile_truth(profile, n, fs, seed):
    """The noise-free rate of one iemd.simulate profile (the axis the simulated case uses)."""
    axis = 2 if profile == "vehicle" else 0
    kw = {"amplitude": 10.0} if profile in ("rotation", "swing", "sweep") else {}
    s = iemd.simulate(profile, preset="3dm-10a", duration=(n + 0.25) / fs, fs=fs, seed=seed, **kw)
    return s["truth"][:n, axis].copy()


# ----------------------------------------------------------------------------- data files

_cache: dict = {}


def _cached(key, make):
    if key not in _cache:
        _cache[key] = make()
    return _cache[key]


def walks():
    """[(name, fs, (N, 3) rates)] of the Gait-Tracking walks decimated by 4; None when absent."""
    def load():
        from scipy.signal import decimate
        out = []
        for name in ("short_walk", "long_walk"):
            path = os.path.join(DATA, "Gait-Tracking", f"{name}.csv")
            if not os.path.isfile(path):
                return None
            d = np.loadtxt(path, delimiter=",", skiprows=1)
            t = d[:, 0]
            fs = (t.size - 1) / (t[-1] - t[0])
            g = decimate(d[:, 1:4], 4, ftype="fir", axis=0, zero_phase=True)
            out.append((name, fs / 4, np.ascontiguousarray(g)))
        return out
    return _cached("walks", load)


def imucal_data():
    def load():
        csv = os.path.join(DATA, "imucal", "example_ferraris_session.csv")
        lst = os.path.join(DATA, "imucal", "example_ferraris_session_list.json")
        if not (os.path.isfile(csv) and os.path.isfile(lst)):
            return None
        head = open(csv).readline().strip().split(",")
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        with open(lst) as f:
            ranges = json.load(f)
        return head, data, ranges
    return _cached("imucal", load)


def turns():
    """[(label, x)] of the three imucal turns, 2 s either side, each gyro axis; None when absent."""
    d = imucal_data()
    if d is None:
        return None
    head, data, ranges = d
    pad = int(round(2 * 102.4))
    out = []
    for turn in ("x_rot", "y_rot", "z_rot"):
        a = max(ranges[turn]["start"] - pad, 0)
        b = min(ranges[turn]["end"] + pad, data.shape[0])
        for col in ("gyr_x", "gyr_y", "gyr_z"):
            out.append((f"{turn} {col}", data[a:b, head.index(col)].copy()))
    return out


def real_noise():
    """(raw record, long-term mean); None when absent."""
    def load():
        if not os.path.isfile(REAL_NOISE_FILE):
            return None
        with open(REAL_NOISE_FILE) as f:
            g = np.array(f.read().split(), dtype=float)
        return g, float(g.mean())
    return _cached("real_noise", load)


def real_noise_split(g):
    """Index where the noise part (first 2/3) ends and the noise-model part begins."""
    return (2 * g.size) // 3


# ----------------------------------------------------------------------------- records


@dataclass
class Record:
    label: str
    x: np.ndarray
    truth: np.ndarray
    fs: float
    nm_key: tuple | None          # which separate static record gives the noise model


@dataclass
class Case:
    name: str
    motion: str
    preset: str | None
    description: str
    make: Callable[[list, bool], list | None]
    snr: bool = True
    walking: bool = False
    data_needed: str | None = None
    records: list = field(default_factory=list)


def quantise(v, lsb):
    return lsb * np.round(v / lsb) if lsb > 0 else v


def bias_in_truth(preset):
    """The preset's constant bias when --calibrated counts it as truth, else 0."""
    return PRESET_CAL[preset][0] if CALIBRATED else 0.0


def static_error(preset, n, fs, seed, axes=1):
    """(n, axes) sensor error at rest: gyro - truth of a static simulation."""
    s = iemd.simulate("static", preset=preset, duration=(n + 0.25) / fs, fs=fs, seed=seed, axes=axes)
    e = s["gyro"] - s["truth"]
    assert e.shape[0] == n, (e.shape, n)
    return e


def sim_records(profile, preset):
    def make(seeds, quick):
        duration = 600.0 if (profile != "static" or quick) else 3600.0
        axis = 2 if profile == "vehicle" else 0
        out = []
        for seed in seeds:
            kw = {"amplitude": 10.0} if profile in ("rotation", "swing", "sweep") else {}
            s = iemd.simulate(profile, preset=preset, duration=duration, fs=FS, seed=seed, **kw)
            fs = float(s["fs"])
            truth = s["truth"][:, axis].copy()
            if CALIBRATED:
                b0, sf = PRESET_CAL[preset]
                truth = (1.0 + sf) * truth + b0
            out.append(Record(f"seed {seed}", s["gyro"][:, axis].copy(), truth, fs, ("sim", preset, fs, seed)))
        return out
    return make


def synth_records(motion, preset):
    gen, duration = SYNTH[motion]

    def make(seeds, quick):
        n = int(round(duration * FS))
        out = []
        for seed in seeds:
            truth = gen(n, FS, _rng(seed, motion))
            x = quantise(truth + static_error(preset, n, FS, seed)[:, 0], PRESET_LSB.get(preset, 0.0))
            out.append(Record(f"seed {seed}", x, truth + bias_in_truth(preset), FS, ("sim", preset, FS, seed)))
        return out
    return make


def dlpf(e, fs):
    """e through a 2nd-order Butterworth low-pass at DLPF_HZ, causal (as a gyro's digital
    low-pass filter runs), its first DLPF_WARMUP samples dropped."""
    from scipy.signal import butter, lfilter
    b, a = butter(2, DLPF_HZ / (fs / 2.0))
    return lfilter(b, a, e)[DLPF_WARMUP:]


def dlpf_error(preset, n, fs, seed):
    """n samples of the preset's static error through the low-pass, the rate LSB not yet applied."""
    return dlpf(static_error(preset, n + DLPF_WARMUP, fs, seed)[:, 0], fs)


def dlpf_records(profile, preset):
    def make(seeds, quick):
        axis = 2 if profile == "vehicle" else 0
        out = []
        for seed in seeds:
            kw = {"amplitude": 10.0} if profile == "swing" else {}
            s = iemd.simulate(profile, preset=preset, duration=600.0, fs=FS, seed=seed, **kw)
            truth = s["truth"][:, axis].copy()
            x = quantise(truth + dlpf_error(preset, truth.size, FS, seed), PRESET_LSB.get(preset, 0.0))
            out.append(Record(f"seed {seed}", x, truth + bias_in_truth(preset), FS, ("dlpf", preset, FS, seed)))
        return out
    return make


def walk_records(preset):
    def make(seeds, quick):
        w = walks()
        if w is None:
            return None
        out = []
        lsb = PRESET_LSB.get(preset, 0.0)
        for seed in seeds:
            for k, (name, fs, g) in enumerate(w):
                e = static_error(preset, g.shape[0], fs, NOISE_SEED_BASE + 100 * seed + k, axes=3)
                for ax, axname in enumerate("XYZ"):
                    truth = g[:, ax].copy()
                    out.append(Record(f"{name} {axname} seed {seed}", quantise(truth + e[:, ax], lsb),
                                      truth + bias_in_truth(preset), fs, ("sim", preset, fs, seed)))
        return out
    return make


def turn_records(preset):
    def make(seeds, quick):
        tr = turns()
        if tr is None:
            return None
        fs = 102.4
        lsb = PRESET_LSB.get(preset, 0.0)
        out = []
        for seed in seeds:
            for k, (label, truth) in enumerate(tr):
                e = static_error(preset, truth.size, fs, NOISE_SEED_BASE + 100 * seed + k)[:, 0]
                out.append(Record(f"{label} seed {seed}", quantise(truth + e, lsb),
                                  truth + bias_in_truth(preset), fs, ("sim", preset, fs, seed)))
        return out
    return make


def real_noise_records(motion):
    def make(seeds, quick):
        rn = real_noise()
        if rn is None:
            return None
        g, mean = rn
        head = real_noise_split(g)
        fs = REAL_NOISE_FS
        if motion == "walk_motion":
            w = walks()
            if w is None:
                return None
            parts = [(f"{name} {axname}", g3[:, ax].copy())
                     for name, _, g3 in w for ax, axname in enumerate("XYZ")]
        else:
            n = int(round((SYNTH_REAL[motion][1] if motion in SYNTH_REAL else 600.0) * fs))
            parts = [("", None)]
        out = []
        for seed in seeds:
            for k, (label, truth) in enumerate(parts):
                if truth is None:
                    truth = (SYNTH_REAL[motion][0](n, fs, _rng(seed, motion)) if motion in SYNTH_REAL
                             else profile_truth(motion, n, fs, seed))
                m = truth.size
                if m > head:
                    raise ValueError(f"real_noise/{motion}: {m} samples do not fit the noise part ({head})")
                u = np.random.default_rng([int(seed), 77, k]).random()
                off = int(u * (head - m))
                x = quantise(g[off:off + m] + truth, REAL_NOISE_LSB) - mean
                lab = f"{label + ' ' if label else ''}seed {seed} @ {off}"
                out.append(Record(lab, x, truth, fs, ("real",)))
        return out
    return make


def still_records(case):
    def make(seeds, quick):
        if case == "imucal":
            d = imucal_data()
            if d is None:
                return None
            head, data, ranges = d
            out = []
            for pose in ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a"):
                a, b = ranges[pose]["start"], ranges[pose]["end"]
                for col in ("gyr_x", "gyr_y", "gyr_z"):
                    x = data[a:b, head.index(col)].copy()
                    out.append(Record(f"{pose} {col}", x, np.full_like(x, x.mean()), 102.4, None))
            return out
        csv = os.path.join(DATA, "Fusion", "sensor_data.csv")
        if not os.path.isfile(csv):
            return None
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        t = data[:, 0]
        keep = t < t[0] + 5.0
        fs = float((keep.sum() - 1) / (t[keep][-1] - t[keep][0]))
        return [Record(col, data[keep, 1 + i].copy(), np.full(int(keep.sum()), data[keep, 1 + i].mean()),
                       fs, None)
                for i, col in enumerate(("gyro x", "gyro y", "gyro z"))]
    return make


DESCRIPTIONS = {
    "static": "static, {static_len}, x axis, truth 0",
    "rotation": "constant 10 deg/s, 10 min, x axis",
    "swing": "10 deg/s sine at 0.4 Hz, 10 min, x axis",
    "sweep": "log chirp 0.01-5 Hz, 10 deg/s, 10 min, x axis",
    "vehicle": "drive, 10 min, z (yaw) axis",
    "steps": "rate steps -30..30 deg/s held 20-60 s, 10 min",
    "ramp": "0 -> 30 deg/s over 3-4 min and back, 10 min",
    "slow_sweep": "log chirp 1/300-1/30 Hz, 10 deg/s, 10 min",
    "bursts": "4-6 bursts of 1-3 s, 20-50 deg/s, in 20 min still",
    "two_tones": "8 deg/s at 0.3 Hz + 3 deg/s at 2.2 Hz, 10 min",
    "walk_motion": "Gait-Tracking walks decimated to ~99.4 Hz, 2 walks x 3 axes",
    "turn_motion": "imucal's 3 full turns (+-2 s) x 3 axes, 102.4 Hz",
}


DATA_FILES = {"walk_motion": "Gait-Tracking/short_walk.csv and long_walk.csv",
              "turn_motion": "imucal/example_ferraris_session.csv and _list.json",
              "real_noise": "fast-foav/gyro2_x.txt", "fusion": "Fusion/sensor_data.csv"}


def all_cases(presets, quick):
    cases = []
    for motion in SIM_PROFILES + SYNTH_MOTIONS + REAL_MOTION:
        desc = DESCRIPTIONS[motion].format(static_len="10 min" if quick else "1 h")
        for p in presets:
            if motion in SIM_PROFILES:
                make, how = sim_records(motion, p), f"iemd.simulate {p}"
            elif motion in SYNTH:
                make, how = synth_records(motion, p), f"+ {p} static error, re-quantised"
            elif motion == "walk_motion":
                make, how = walk_records(p), f"+ {p} static error, re-quantised"
            else:
                make, how = turn_records(p), f"+ {p} static error, re-quantised"
            cases.append(Case(f"{motion}/{p}", motion, p, f"{desc}; {how}", make,
                              snr=motion != "static", walking=motion in WALKING,
                              data_needed=DATA_FILES.get(motion)))
    for motion in DLPF_MOTIONS:
        desc = DESCRIPTIONS[motion].format(static_len="10 min")
        for p in presets:
            cases.append(Case(f"dlpf_{motion}/{p}", motion, p,
                              f"{desc}; + {p} static error through a {DLPF_HZ:g} Hz 2nd-order low-pass,"
                              " re-quantised", dlpf_records(motion, p), snr=motion != "static"))
    for motion in REAL_NOISE_MOTIONS:
        desc = (DESCRIPTIONS[motion].format(static_len="10 min").replace("20 min", "10 min")
                .replace(", x axis", "").replace(", z (yaw) axis", ", its yaw rate"))
        if motion == "walk_motion":
            desc = "Gait-Tracking walks decimated by 4, taken as 100 Hz, 2 walks x 3 axes"
        cases.append(Case(f"real_noise/{motion}", motion, None,
                          f"{desc}; + gyro2_x.txt segment, its whole-record mean removed",
                          real_noise_records(motion), snr=motion != "static",
                          walking=motion in WALKING,
                          data_needed=DATA_FILES["real_noise"] + (", " + DATA_FILES[motion]
                                                                  if motion in DATA_FILES else "")))
    cases.append(Case("imucal", "still", None,
                      "imucal 6 static poses x 3 axes, 102.4 Hz, truth = segment mean; blind only",
                      still_records("imucal"), snr=False, data_needed=DATA_FILES["turn_motion"]))
    cases.append(Case("fusion", "still", None,
                      "Fusion first 5 s x 3 axes, ~100 Hz, truth = segment mean; blind only",
                      still_records("fusion"), snr=False, data_needed=DATA_FILES["fusion"]))
    return cases



# ----------------------------------------------------------------------------- noise models


def noise_model(key):
    """The noise coefficients of the separate static record named by key (computed once)."""
    def make():
        if key[0] == "sim":
            _, preset, fs, seed = key
            s = iemd.simulate("static", preset=preset, duration=NOISE_MODEL_SECONDS, fs=fs, seed=1000 + seed)
            return iemd.noise_coefficients(s["gyro"][:, 0], fs=fs)
        if key[0] == "dlpf":
            _, preset, fs, seed = key
            n = int(round(NOISE_MODEL_SECONDS * fs))
            e = quantise(dlpf_error(preset, n, fs, 1000 + seed), PRESET_LSB.get(preset, 0.0))
            return iemd.noise_coefficients(e, fs=fs)
        g, _ = real_noise()
        return iemd.noise_coefficients(g[real_noise_split(g):], fs=REAL_NOISE_FS)
    return _cached(("noise_model",) + key, make)


NM_KEYS = ("n_deg_per_sqrt_h", "b_deg_per_h", "k_deg_per_h_1p5")


def nm_label(key):
    if key[0] == "real":
        return "real: gyro2_x.txt last third"
    low = f", {DLPF_HZ:g} Hz low-pass" if key[0] == "dlpf" else ""
    return f"sim: {key[1]} static 1800 s{low}, fs {key[2]:.4g}, seed {1000 + key[3]}"


def probe_noise_keyword():
    """(form, note): how noise= is to be given ("full" dict, "three" keys), or (None, why not)."""
    s = iemd.simulate("static", preset="3dm-10a", duration=60.0, fs=100.0, seed=7)
    x = s["gyro"][:, 0]
    nm = iemd.noise_coefficients(x, fs=100.0)
    call = iemd.iemd if HAVE_RESULT else iemd.denoise
    errors = []
    for form, arg in (("full", nm), ("three", {k: nm.get(k) for k in NM_KEYS})):
        try:
            call(x[:2000], fs=100.0, noise=arg)
            return form, None
        except TypeError as e:
            errors.append(f"{type(e).__name__}: {e}")
            if "noise" in str(e) and "unexpected" in str(e):
                break
        except Exception as e:  # noqa: BLE001  (reported)
            errors.append(f"{type(e).__name__}: {e}")
    return None, "; ".join(errors)


def nm_argument(nm, form):
    return nm if form == "full" else {k: nm.get(k) for k in NM_KEYS}


# ----------------------------------------------------------------------------- methods


def run_default(x, fs, **kw):
    if HAVE_RESULT:
        r = iemd.iemd(x, fs=fs, **kw)
        rep = r.report if isinstance(getattr(r, "report", None), dict) else {}
        info = {"chosen": getattr(r, "chosen", None), "candidates": _plain(getattr(r, "candidates", None)),
                "noise_level": _plain(rep.get("noise_level")), "still_p_value": rep.get("still_p_value"),
                "j": getattr(r, "j", None), "k": getattr(r, "k", None)}
        return np.asarray(r.denoised, float), info
    return np.asarray(iemd.denoise(x, fs=fs, **kw), float), {}


def run_method(method, x, fs, nm=None):
    """(estimate, extra info dict) of one method on one record."""
    if method == "raw":
        return x.copy(), {}
    if method in SCHEMES:
        if HAVE_RESULT:
            r = iemd.iemd(x, fs=fs, scheme=method)
            return np.asarray(r.denoised, float), {"j": r.j, "k": r.k, "n_imfs": int(r.imfs.shape[0])}
        return np.asarray(iemd.denoise(x, fs=fs, scheme=method), float), {}
    if method == BLIND:
        return run_default(x, fs)
    if method == MODEL:
        return run_default(x, fs, noise=nm)
    if method == "wavelet_bayes":
        return baselines.wavelet_denoise(x, fs, rule="bayes"), {}
    if method == "wavelet_ti":
        return baselines.wavelet_ti(x, fs), {}
    if method == "butter":
        return baselines.butter_lp(x, fs), {}
    if method == "ar_rts":
        est, info = baselines.ar_rts(x, fs)
        return est, {"p": info.get("p"), "R": info.get("R")}
    raise ValueError(method)


def oracle(rec, nm):
    """The candidate of least true RMSE among those iemd chooses from on this record (blind, or
    with the noise model nm): the error of a choice that saw the truth, which separates what the
    risk estimate loses from what the candidates themselves leave."""
    cfg = json.loads(_iemd.default_config_json())
    if nm is not None:
        cfg["denoise"]["noise"] = iemd._noise_models(nm, "quality.py")
    outs = _iemd.candidate_outputs(rec.x, rec.fs, json.dumps(cfg))
    errs = {n: math.sqrt(float(np.mean((y - rec.truth) ** 2))) for n, y, _ in outs if len(y)}
    best = min(errs, key=lambda n: _finite(errs[n]))
    return dict(rmse=errs[best], candidate=best)


def _plain(v):
    """JSON-safe copy (numpy scalars and arrays to Python, non-finite floats to None)."""
    if isinstance(v, dict):
        return {str(k): _plain(w) for k, w in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(w) for w in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, np.generic):
        return _plain(v.item())
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _finite(v):
    """Sort key: a failed method (NaN) is never the best."""
    return math.inf if (v is None or math.isnan(v)) else v


def metrics(est, truth, snr_defined):
    err = est - truth
    sse = float(np.sum(err * err))
    rmse = math.sqrt(sse / err.size)
    snr = None
    if snr_defined:
        sig = float(np.sum(truth * truth))
        snr = 10.0 * math.log10(sig / sse) if sse > 0 else math.inf
    return rmse, snr, float(np.mean(err))


# ----------------------------------------------------------------------------- command line


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="static case 10 min instead of 1 h")
    ap.add_argument("--seeds", default="1,2,3", help="seeds, comma-separated (default 1,2,3)")
    ap.add_argument("--presets", default=",".join(DEFAULT_PRESETS),
                    help="simulator presets for the simulated-noise cases (default 3dm-10a,consumer)")
    ap.add_argument("--cases", default="",
                    help="comma-separated case names or prefixes (default: all; see --list)")
    ap.add_argument("--noise-model", choices=("blind", "model", "both"), default="both",
                    help="run iemd blind, with the noise model of a separate static record, or both")
    ap.add_argument("--calibrated", action="store_true",
                    help="simulated noise: count the preset's constant bias (and, for the simulator "
                         "profiles, its scale-factor error) as truth, not as error")
    ap.add_argument("--oracle", action="store_true",
                    help="also score the choice: per record the least true RMSE among iemd's own "
                         "candidates (what a choice that saw the truth would take), per case its ratio")
    ap.add_argument("--json", metavar="OUT", help="write every number to this JSON file")
    ap.add_argument("--list", action="store_true", help="print the case names and exit")
    a = ap.parse_args(argv)
    try:
        a.seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--seeds must be comma-separated integers, got {a.seeds!r}")
    if not a.seeds:
        ap.error("--seeds is empty")
    a.presets = [p.strip() for p in a.presets.split(",") if p.strip()]
    bad = [p for p in a.presets if p not in PRESET_LSB]
    if bad or not a.presets:
        ap.error(f"unknown preset(s) {', '.join(bad) or '(none given)'}; choose from {', '.join(PRESET_LSB)}")
    cases = all_cases(a.presets, a.quick)
    if a.list:
        for c in cases:
            print(f"{c.name:<24}{c.description}")
        sys.exit(0)
    prefixes = [c.strip() for c in a.cases.split(",") if c.strip()]
    if prefixes:
        unmatched = [p for p in prefixes if not any(c.name.startswith(p) for c in cases)]
        if unmatched:
            ap.error(f"no case starts with {', '.join(unmatched)}; cases: "
                     f"{', '.join(c.name for c in cases)}")
        cases = [c for c in cases if any(c.name.startswith(p) for p in prefixes)]
    a.case_list = cases
    a.runs = ["blind", "model"] if a.noise_model == "both" else [a.noise_model]
    return a


def fmt(v, width=8, spec=".4f"):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-".rjust(width)
    return format(v, spec).rjust(width)


def build_id():
    """File name, modification time and sha256 prefix of the loaded Rust extension, so that
    results from different builds are not mixed up."""
    path = getattr(getattr(iemd, "_iemd", None), "__file__", None)
    if not path or not os.path.isfile(path):
        return "unknown"
    with open(path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()[:12]
    stamp = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(os.path.getmtime(path)))
    return f"{os.path.basename(path)} {stamp} sha256 {digest}"


BUILD_ID = build_id()  # at import, i.e. the build this process loaded


# ----------------------------------------------------------------------------- main


def main(argv=None):
    global CALIBRATED
    a = parse_args(argv)
    CALIBRATED = a.calibrated
    wall0 = time.perf_counter()

    print("iemd quality benchmark")
    print(f"  iemd {iemd.__version__} from {os.path.dirname(iemd.__file__)}; numpy {np.__version__}; "
          f"baselines from {PEERS_DIR}")
    print(f"  extension {BUILD_ID}")
    print(f"  ar_rts with numba: {'yes' if baselines.HAVE_NUMBA else 'NO (pure Python: slow; pip install numba)'}")
    print(f"  seeds {','.join(map(str, a.seeds))}; presets {','.join(a.presets)}; "
          f"{'--quick' if a.quick else 'full'}; runs: {', '.join(a.runs)}")
    if a.calibrated:
        print("  --calibrated: simulated-noise truth = (1 + scale factor) motion + constant bias of the preset")
    else:
        b = ", ".join(f"{p} {PRESET_CAL[p][0]:.3g} deg/s" for p in a.presets)
        print(f"  simulated-noise error includes the preset's constant bias ({b}) and, for the")
        print("  simulator profiles, its scale-factor error: no denoiser removes them (--calibrated: truth)")

    nm_form = None
    if "model" in a.runs:
        nm_form, why = probe_noise_keyword()
        if nm_form is None:
            print("  NOTE: this iemd does not accept noise= (iemd.iemd(x, fs, noise=NM)); the model run is")
            print(f"        SKIPPED. ({why})")
            a.runs = [r for r in a.runs if r != "model"]
            if not a.runs:
                sys.exit("quality.py: nothing to run (--noise-model model needs noise= support)")
        else:
            print(f"  noise= accepted (given {'the noise_coefficients dict' if nm_form == 'full' else 'N, B, K only'})")
    defaults = [RUNS[r] for r in a.runs]
    methods = ["raw", *SCHEMES, *defaults, *PEERS]

    timing = defaultdict(float)
    calls = Counter()
    jit = None
    if baselines.HAVE_NUMBA:
        t0 = time.perf_counter()
        baselines.ar_rts(np.random.default_rng(0).standard_normal(2000), 100.0)
        jit = time.perf_counter() - t0
        print(f"  ar_rts: numba compilation {jit:.1f} s (once, not in the timings)")

    cases_out = []
    skipped = []
    nm_used = {}
    for case in a.case_list:
        try:
            records = case.make(a.seeds, a.quick)
        except Exception as e:  # noqa: BLE001
            print(f"  {case.name}: could not build the records: {type(e).__name__}: {e}")
            skipped.append((case.name, f"{type(e).__name__}: {e}"))
            continue
        if records is None:
            msg = f"needs {case.data_needed} under {DATA}"
            print(f"  skipping {case.name}: {msg}")
            skipped.append((case.name, msg))
            continue
        per_record = []
        for rec in records:
            out = {"label": rec.label, "n": int(rec.x.size), "fs": rec.fs,
                   "noise_model": None if rec.nm_key is None else nm_label(rec.nm_key), "methods": {}}
            nm = None
            if MODEL in methods and rec.nm_key is not None:
                nm_full = noise_model(rec.nm_key)
                nm_used[nm_label(rec.nm_key)] = {k: nm_full.get(k) for k in NM_KEYS}
                nm = nm_argument(nm_full, nm_form)
            for m in methods:
                if m == MODEL and nm is None:
                    continue
                t0 = time.perf_counter()
                try:
                    est, info = run_method(m, rec.x, rec.fs, nm)
                    dt = time.perf_counter() - t0
                    if est.shape != rec.x.shape or not np.all(np.isfinite(est)):
                        raise ValueError(f"bad output (shape {est.shape}, finite {np.all(np.isfinite(est))})")
                    rmse, snr, bias = metrics(est, rec.truth, case.snr)
                    out["methods"][m] = dict(rmse=rmse, snr_db=snr, mean_error=bias, seconds=dt, **info)
                except Exception as e:  # noqa: BLE001  (a failing method is reported, not fatal)
                    dt = time.perf_counter() - t0
                    out["methods"][m] = dict(rmse=math.nan, snr_db=None, error=f"{type(e).__name__}: {e}",
                                             seconds=dt)
                    print(f"  {case.name} {rec.label} {m}: FAILED {type(e).__name__}: {e}")
                    if os.environ.get("QUALITY_TRACEBACK"):
                        traceback.print_exc()
                timing[m] += dt
                calls[m] += 1
            if a.oracle:
                out["oracle"] = {d: oracle(rec, nm if d == MODEL else None) for d in defaults
                                 if d != MODEL or nm is not None}
            r = out["methods"]
            out["best_peer"] = min(PEERS, key=lambda p: _finite(r[p]["rmse"]))
            for d in defaults:
                if d in r:
                    v = r[d]["rmse"]
                    ok = not math.isnan(v)
                    out.setdefault("ratio", {})[d] = v / r[out["best_peer"]]["rmse"] if ok else math.inf
                    out.setdefault("le_raw", {})[d] = bool(ok and v <= r["raw"]["rmse"])
            per_record.append(out)
            print(f"  done {case.name} {rec.label} ({rec.x.size} samples) at "
                  f"{time.perf_counter() - wall0:.0f} s", file=sys.stderr)
        cases_out.append(case_summary(case, per_record, methods, defaults))

    wall = time.perf_counter() - wall0
    summaries = {}
    for run in a.runs:
        d = RUNS[run]
        in_run = [c for c in cases_out if d in c["runs"]]
        print_run_table(run, d, in_run, methods,
                        [c["case"] for c in cases_out if d not in c["runs"] and BLIND in c["runs"]] or
                        [c["case"] for c in cases_out if c["motion"] == "still"])
    print_snr_table(cases_out, methods)
    print("\nCases:")
    for c in cases_out:
        print(f"  {c['case']:<24}{c['description']}")
    if nm_used:
        print("\nNoise models (iemd.noise_coefficients of the separate static record):")
        for k, v in nm_used.items():
            print(f"  {k:<48} N {fmt(v['n_deg_per_sqrt_h'], 7, '.3f')} deg/h^0.5  "
                  f"B {fmt(v['b_deg_per_h'], 7, '.2f')} deg/h  K {fmt(v['k_deg_per_h_1p5'], 7, '.2f')} deg/h^1.5")
    for run in a.runs:
        d = RUNS[run]
        summaries[run] = summarise(run, d, [c for c in cases_out if d in c["runs"]])
    if skipped:
        print("\nSkipped: " + "; ".join(f"{n} ({why})" for n, why in skipped))
    print()
    print("Time per method, all records (s): " + ", ".join(f"{m} {timing[m]:.1f}" for m in methods))
    print(f"Wall time {wall:.0f} s")

    if a.json:
        out = dict(quick=a.quick, calibrated=a.calibrated, seeds=a.seeds, presets=a.presets, runs=a.runs, methods=methods,
                   peers=list(PEERS), noise_keyword=nm_form,
                   targets=dict(geomean=TARGET_GEOMEAN, worst_record=TARGET_WORST,
                                walking_blind=TARGET_WALKING, worse_than_raw=0),
                   numba=bool(baselines.HAVE_NUMBA), numba_compile_seconds=jit,
                   iemd_version=iemd.__version__, extension=BUILD_ID, noise_models=nm_used,
                   cases=cases_out, skipped=skipped, summary=summaries,
                   seconds_per_method=dict(timing), calls_per_method=dict(calls), wall_seconds=wall)
        with open(a.json, "w") as f:
            json.dump(_plain(out), f, indent=1)
        print(f"Wrote {a.json}")


def case_summary(case, per_record, methods, defaults):
    def mean_of(m, key):
        vals = [rec["methods"][m][key] for rec in per_record if m in rec["methods"]]
        if not vals or any(v is None for v in vals):
            return None
        return float(np.mean(vals))

    present = [m for m in methods if all(m in rec["methods"] for rec in per_record) and per_record]
    mean_rmse = {m: mean_of(m, "rmse") for m in present}
    mean_snr = {m: (mean_of(m, "snr_db") if case.snr else None) for m in present}
    best = min(PEERS, key=lambda p: _finite(mean_rmse.get(p)))
    # |mean error| bounds the RMSE from below, and every estimate that keeps the record's
    # mean has raw's mean error: the ratio such an estimate, exact but for that constant
    # (the sensor's turn-on bias and the record's mean wander), would score.
    raw_bias = [abs(rec["methods"]["raw"]["mean_error"]) for rec in per_record
                if "raw" in rec["methods"] and rec["methods"]["raw"].get("mean_error") is not None]
    b = _finite(mean_rmse.get(best))
    floor = (float(np.mean(raw_bias)) / b
             if raw_bias and len(raw_bias) == len(per_record) and 0 < b < math.inf else None)
    c = dict(case=case.name, motion=case.motion, preset=case.preset, description=case.description,
             walking=case.walking, records=per_record, mean_rmse=mean_rmse, mean_snr_db=mean_snr,
             best_peer=best, bias_floor=floor, runs={})
    for d in defaults:
        if d not in present:
            continue
        v = mean_rmse[d]
        ratio = v / mean_rmse[best] if v is not None and not math.isnan(v) else math.inf
        levels = [rec["methods"][d].get("noise_level") for rec in per_record]
        sig = [lv.get("sigma") for lv in levels if isinstance(lv, dict) and lv.get("sigma") is not None]
        src = Counter(str(lv.get("source")) for lv in levels if isinstance(lv, dict))
        worse = [rec["label"] for rec in per_record if not rec["le_raw"][d]]
        c["runs"][d] = dict(
            ratio=ratio, worst_record_ratio=max(rec["ratio"][d] for rec in per_record),
            worst_record=max(per_record, key=lambda rec: rec["ratio"][d])["label"],
            strictly_best=bool(ratio < 1.0), le_raw_every_record=not worse, worse_than_raw=worse,
            chosen=dict(Counter(str(rec["methods"][d].get("chosen")) for rec in per_record)),
            oracle_ratio=(float(np.mean([rec["oracle"][d]["rmse"] for rec in per_record]))
                          / mean_rmse[best] if all(d in rec.get("oracle", {}) for rec in per_record)
                          else None),
            oracle_chosen=dict(Counter(rec["oracle"][d]["candidate"] for rec in per_record
                                       if d in rec.get("oracle", {}))),
            noise_sigma_mean=float(np.mean(sig)) if sig else None, noise_sources=dict(src))
    return c


def colw(method):
    return max(9, len(method) + 2)


def print_run_table(run, d, cases, methods, note_blind_only=()):
    cols = [m for m in methods if m not in RUNS.values() or m == d]
    title = ("blind: iemd.iemd(x, fs)" if run == "blind"
             else "with the noise model: iemd.iemd(x, fs, noise=NM) of a separate static record")
    print(f"\nRMSE (deg/s), mean over records; run {run}, {title}")
    if run == "model" and note_blind_only:
        print(f"  ({', '.join(note_blind_only)}: blind only, no separate static record of the same sensor)")
    if not cases:
        print("  no case in this run")
        return
    w = max(24, max(len(c["case"]) for c in cases) + 1)
    orc = any(c["runs"][d].get("oracle_ratio") is not None for c in cases)
    print(f"{'case':<{w}}{'n':>3} " + "".join(m.rjust(colw(m)) for m in cols)
          + f"{'best peer':>14}{'ratio':>7}{'worst':>7}{'floor':>7}" + (f"{'oracle':>7}" if orc else "")
          + " <=raw  iemd chose (records); noise sigma (source)")
    for c in cases:
        r = c["runs"][d]
        chosen = ", ".join(f"{k} x{v}" for k, v in sorted(r["chosen"].items()))
        sig = ""
        if r["noise_sigma_mean"] is not None:
            sig = f"; sigma {r['noise_sigma_mean']:.4f} (" + ", ".join(
                f"{k} x{v}" for k, v in sorted(r["noise_sources"].items())) + ")"
        print(f"{c['case']:<{w}}{len(c['records']):>3} "
              + "".join(fmt(c["mean_rmse"].get(m), colw(m)) for m in cols)
              + f"{c['best_peer']:>14}{r['ratio']:>7.3f}{r['worst_record_ratio']:>7.3f}"
              + fmt(c.get("bias_floor"), 7, ".3f") + (fmt(r.get("oracle_ratio"), 7, ".3f") if orc else "")
              + f"  {'yes' if r['le_raw_every_record'] else 'NO ':<4} {chosen}{sig}")


def print_snr_table(cases, methods):
    snr_cases = [c for c in cases if any(v is not None for v in c["mean_snr_db"].values())]
    if not snr_cases:
        return
    cols = [m for m in methods if any(m in c["mean_snr_db"] for c in snr_cases)]
    w = max(24, max(len(c["case"]) for c in snr_cases) + 1)
    print("\nSNR (dB), mean over records")
    print(f"{'case':<{w}}{'n':>3} " + "".join(m.rjust(colw(m)) for m in cols))
    for c in snr_cases:
        print(f"{c['case']:<{w}}{len(c['records']):>3} "
              + "".join(fmt(c["mean_snr_db"].get(m), colw(m), ".2f") for m in cols))


def _geomean(v):
    """Geometric mean of the case ratios, each taken as at least GEOMEAN_FLOOR."""
    v = [x for x in v if x is not None]
    if not v:
        return None
    if any(not math.isfinite(x) for x in v):
        return math.inf
    return float(math.exp(np.mean(np.log(np.maximum(v, GEOMEAN_FLOOR)))))


def summarise(run, d, cases):
    print(f"\nSummary, run {run} ({d}):")
    if not cases:
        print("  no case")
        return None
    n = len(cases)
    walking = [c for c in cases if c["walking"]] if run == "blind" else []
    scored = [c for c in cases if c not in walking]
    worse = [(c["case"], lab) for c in cases for lab in c["runs"][d]["worse_than_raw"]]
    n_records = sum(len(c["records"]) for c in cases)
    best = [c["case"] for c in cases if c["runs"][d]["strictly_best"]]
    gm_all = _geomean([c["runs"][d]["ratio"] for c in cases])
    gm = _geomean([c["runs"][d]["ratio"] for c in scored])
    worst_all = max(cases, key=lambda c: c["runs"][d]["worst_record_ratio"])
    worst = max(scored, key=lambda c: c["runs"][d]["worst_record_ratio"]) if scored else None
    wv = worst["runs"][d]["worst_record_ratio"] if worst else None
    walk_bad = [c["case"] for c in walking if c["runs"][d]["ratio"] > TARGET_WALKING]

    def ok(b):
        return "met" if b else "NOT met"

    print(f"  records where iemd is worse than raw: {len(worse)}/{n_records}  (target 0, hard: "
          f"{ok(not worse)})" + ("" if not worse else "\n    " + "; ".join(f"{c} [{l}]" for c, l in worse)))
    print(f"  cases where iemd is strictly best (ratio < 1): {len(best)}/{n}"
          + ("" if len(best) == n else "; not: " + ", ".join(c["case"] for c in cases if c["case"] not in best)))
    sub = " (walking cases left out)" if walking else ""
    floored = [c["case"] for c in cases if c["runs"][d]["ratio"] < GEOMEAN_FLOOR]
    if floored:
        print(f"  (case ratios below {GEOMEAN_FLOOR} count as {GEOMEAN_FLOOR} in the geometric mean: "
              + ", ".join(floored) + ")")
    print(f"  geometric mean of the case ratios{sub}: {fmt(gm, 0, '.3f')}  (target <= {TARGET_GEOMEAN}: "
          f"{ok(gm is not None and gm <= TARGET_GEOMEAN)})" + (f"; over all {n} cases {gm_all:.3f}" if walking else ""))
    gm_floor = _geomean([c.get("bias_floor") for c in scored])
    if gm_floor is not None:
        print(f"  geometric mean of the case floors{sub}: {gm_floor:.3f}  (floor = raw's mean |mean error|"
              " over the best peer's RMSE: the ratio of an estimate that keeps the record's mean and is"
              " exact but for that constant)")
    gm_oracle = _geomean([c["runs"][d].get("oracle_ratio") for c in scored])
    if gm_oracle is not None and all(c["runs"][d].get("oracle_ratio") is not None for c in scored):
        print(f"  geometric mean of the case oracle ratios{sub}: {gm_oracle:.3f}  (per record the candidate"
              " of least true RMSE: what a choice that saw the truth would score with these candidates)")
    else:
        gm_oracle = None
    if worst:
        print(f"  worst single record ratio{sub}: {wv:.3f} ({worst['case']} "
              f"[{worst['runs'][d]['worst_record']}])  (target <= {TARGET_WORST}: {ok(wv <= TARGET_WORST)})"
              + (f"; over all cases {worst_all['runs'][d]['worst_record_ratio']:.3f} ({worst_all['case']})"
                 if walking else ""))
    if walking:
        print(f"  walking cases (blind rule: case ratio <= {TARGET_WALKING}): "
              + ", ".join(f"{c['case']} {c['runs'][d]['ratio']:.3f}" for c in walking)
              + f"  ({ok(not walk_bad)})")
    met = (not worse and gm is not None and gm <= TARGET_GEOMEAN
           and (wv is None or wv <= TARGET_WORST) and not walk_bad)
    print(f"  all targets: {ok(met)}")
    return dict(cases=n, records=n_records, worse_than_raw=worse, strictly_best=best,
                geomean_ratio=gm, geomean_ratio_all_cases=gm_all, geomean_floor=GEOMEAN_FLOOR,
                geomean_floored_cases=floored, geomean_bias_floor=gm_floor, geomean_oracle=gm_oracle,
                worst_record_ratio=wv, worst_record_case=worst["case"] if worst else None,
                worst_record_ratio_all_cases=worst_all["runs"][d]["worst_record_ratio"],
                walking_cases={c["case"]: c["runs"][d]["ratio"] for c in walking},
                walking_rule_met=not walk_bad, targets_met=bool(met))


if __name__ == "__main__":
    main()
