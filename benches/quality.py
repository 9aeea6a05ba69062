#!/usr/bin/env python3
"""Quality benchmark: RMSE and SNR against the truth for iemd's schemes and outside baselines.

Cases
  Simulated (``iemd.simulate``, preset ``3dm-10a``, 100 Hz, seeds 1, 2, 3; one axis each):
    static    1 h (``--quick``: 10 min), x axis, truth 0
    rotation  10 deg/s constant, 10 min, x axis
    swing     10 deg/s amplitude at 0.4 Hz (the simulator's default), 10 min, x axis
    sweep     logarithmic chirp 0.01-5 Hz, 10 deg/s amplitude, 10 min, x axis
    vehicle   10 min drive, z axis (yaw: by far the most motion of the three axes)
  Real still segments from ``../shared/data`` (skipped with a message when it is absent):
    imucal    the six static poses of ``imucal/example_ferraris_session.csv`` (samples
              [start, end) of ``_list.json``, keys x_p .. z_a), all three gyro axes, 102.4 Hz
    fusion    the first 5 s of ``Fusion/sensor_data.csv``, all three axes, fs from the time column
  The true rate of a still segment is constant but the sensor's bias is unknown, so its truth is
  taken as the segment's own mean. ``fast-foav/gyro2_x.txt`` is not used: its sample rate is not
  known and its warm-up bias drift would count as error against any constant truth.

Methods
  raw; iemd's schemes ``ar``, ``emd``, ``paper`` and ``iemd`` (the default); and the outside
  baselines imported from ``../shared/peers/baselines.py``: ``wavelet_bayes`` (sym8
  BayesShrink), ``butter`` (4th-order zero-phase Butterworth, 5 Hz) and ``ar_rts`` (AR + white
  noise, maximum-likelihood R, RTS smoother; compiled by numba when it is installed).

Metrics
  RMSE = sqrt(mean((est - truth)^2)) in deg/s. For simulated records the error includes the
  simulated sensor bias and scale-factor error, which no denoiser can remove.
  SNR = 10 log10(sum truth^2 / sum (est - truth)^2) dB, truth not centred, only for the cases
  whose truth is not a constant of unknown or zero value (rotation, swing, sweep, vehicle).
  ratio = RMSE(iemd) / RMSE(best other), "best other" being the lowest RMSE among ar, emd,
  paper, wavelet_bayes, butter and ar_rts (raw is compared separately). Per case the RMSEs are
  averaged over the records (seeds or segments/axes) before the ratio is taken; the worst
  per-record ratio is shown too.

Usage
  python benches/quality.py [--quick] [--seeds 1,2,3] [--cases static,swing,...] [--json OUT]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import traceback
from collections import Counter, defaultdict

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.normpath(os.path.join(HERE, "..", "..", "shared"))
PEERS = os.path.join(SHARED, "peers")
DATA = os.path.join(SHARED, "data")

try:
    import iemd
except ImportError:
    sys.exit("quality.py: the iemd package is not installed (run `pip install .` at the repository root)")

if not os.path.isfile(os.path.join(PEERS, "baselines.py")):
    sys.exit(f"quality.py: the outside baselines are missing: {os.path.join(PEERS, 'baselines.py')}")
sys.path.insert(0, PEERS)
import baselines  # noqa: E402  (outside reference code, not part of the project)

SIM_CASES = ("static", "rotation", "swing", "sweep", "vehicle")
REAL_CASES = ("imucal", "fusion")
ALL_CASES = SIM_CASES + REAL_CASES
SCHEMES = ("ar", "emd", "paper", "iemd")
BASELINES = ("wavelet_bayes", "butter", "ar_rts")
METHODS = ("raw",) + SCHEMES + BASELINES
OTHERS = tuple(m for m in METHODS if m not in ("raw", "iemd"))
TARGET = 1.05
HAVE_DENOISE = hasattr(iemd, "denoise")
HAVE_RESULT = hasattr(iemd, "iemd")


# ----------------------------------------------------------------------------- records


def simulated_records(case, seeds, quick):
    """(label, x, truth, fs) for one simulated case, one record per seed."""
    fs = 100.0
    duration = 600.0 if (case != "static" or quick) else 3600.0
    axis = 2 if case == "vehicle" else 0
    for seed in seeds:
        kw = dict(preset="3dm-10a", duration=duration, fs=fs, seed=seed)
        if case in ("rotation", "swing", "sweep"):
            kw["amplitude"] = 10.0
        s = iemd.simulate(case, **kw)
        yield f"seed {seed}", s["gyro"][:, axis].copy(), s["truth"][:, axis].copy(), float(s["fs"])


def case_description(case, quick):
    return {
        "static": f"static, {'10 min' if quick else '1 h'}, x axis, truth 0",
        "rotation": "constant 10 deg/s, 10 min, x axis",
        "swing": "10 deg/s sine at 0.4 Hz, 10 min, x axis",
        "sweep": "log chirp 0.01-5 Hz, 10 deg/s, 10 min, x axis",
        "vehicle": "drive, 10 min, z (yaw) axis",
        "imucal": "imucal 6 static poses x 3 axes, 102.4 Hz, truth = segment mean",
        "fusion": "Fusion first 5 s x 3 axes, ~100 Hz, truth = segment mean",
    }[case]


def real_records(case):
    """(label, x, truth, fs) for the still segments of one recording; None when absent."""
    if case == "imucal":
        csv = os.path.join(DATA, "imucal", "example_ferraris_session.csv")
        lst = os.path.join(DATA, "imucal", "example_ferraris_session_list.json")
        if not (os.path.isfile(csv) and os.path.isfile(lst)):
            return None
        head = open(csv).readline().strip().split(",")
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        with open(lst) as f:
            ranges = json.load(f)
        out = []
        for pose in ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a"):
            a, b = ranges[pose]["start"], ranges[pose]["end"]
            for col in ("gyr_x", "gyr_y", "gyr_z"):
                x = data[a:b, head.index(col)].copy()
                out.append((f"{pose} {col}", x, np.full_like(x, x.mean()), 102.4))
        return out
    if case == "fusion":
        csv = os.path.join(DATA, "Fusion", "sensor_data.csv")
        if not os.path.isfile(csv):
            return None
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        t = data[:, 0]
        keep = t < t[0] + 5.0
        fs = float((keep.sum() - 1) / (t[keep][-1] - t[keep][0]))
        out = []
        for i, col in enumerate(("gyro x", "gyro y", "gyro z")):
            x = data[keep, 1 + i].copy()
            out.append((col, x, np.full_like(x, x.mean()), fs))
        return out
    raise ValueError(case)


# ----------------------------------------------------------------------------- methods


def run_method(method, x, fs):
    """(estimate, extra info dict) of one method on one record."""
    if method == "raw":
        return x.copy(), {}
    if method in SCHEMES:
        if HAVE_RESULT:
            r = iemd.iemd(x, fs=fs, scheme=method)
            info = {"j": r.j, "k": r.k, "n_imfs": int(r.imfs.shape[0])}
            if method == "iemd":
                info["chosen"] = r.chosen
                info["candidates"] = _plain(getattr(r, "candidates", None))
            return np.asarray(r.denoised, float), info
        return np.asarray(iemd.denoise(x, fs=fs, scheme=method), float), {}
    if method == "wavelet_bayes":
        return baselines.wavelet_denoise(x, fs, rule="bayes"), {}
    if method == "butter":
        return baselines.butter_lp(x, fs), {}
    if method == "ar_rts":
        est, info = baselines.ar_rts(x, fs)
        return est, {"p": info.get("p"), "R": info.get("R")}
    raise ValueError(method)


def _plain(v):
    """JSON-safe copy of report values (numpy scalars and arrays to Python)."""
    if isinstance(v, dict):
        return {k: _plain(w) for k, w in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(w) for w in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _finite(v):
    """Sort key: a failed method (NaN) is never the best."""
    return math.inf if math.isnan(v) else v


def metrics(est, truth, snr_defined):
    err = est - truth
    sse = float(np.sum(err * err))
    rmse = math.sqrt(sse / err.size)
    snr = None
    if snr_defined:
        sig = float(np.sum(truth * truth))
        snr = 10.0 * math.log10(sig / sse) if sse > 0 else math.inf
    return rmse, snr, float(np.mean(err))


# ----------------------------------------------------------------------------- main


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="static case 10 min instead of 1 h")
    ap.add_argument("--seeds", default="1,2,3", help="simulation seeds, comma-separated")
    ap.add_argument("--cases", default=",".join(ALL_CASES),
                    help=f"comma-separated subset of {','.join(ALL_CASES)}")
    ap.add_argument("--json", metavar="OUT", help="write every number to this JSON file")
    a = ap.parse_args(argv)
    try:
        a.seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--seeds must be comma-separated integers, got {a.seeds!r}")
    a.cases = [c.strip() for c in a.cases.split(",") if c.strip()]
    bad = [c for c in a.cases if c not in ALL_CASES]
    if bad:
        ap.error(f"unknown case(s) {', '.join(bad)}; choose from {', '.join(ALL_CASES)}")
    if not a.seeds:
        ap.error("--seeds is empty")
    return a


def fmt(v, width=8, spec=".4f"):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-".rjust(width)
    return format(v, spec).rjust(width)


def build_id():
    """File name, modification time and sha256 prefix of the loaded Rust extension, so that
    results from different builds are not mixed up."""
    import hashlib
    path = getattr(getattr(iemd, "_iemd", None), "__file__", None)
    if not path or not os.path.isfile(path):
        return "unknown"
    with open(path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()[:12]
    stamp = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(os.path.getmtime(path)))
    return f"{os.path.basename(path)} {stamp} sha256 {digest}"


BUILD_ID = build_id()  # at import, i.e. the build this process loaded


def main(argv=None):
    a = parse_args(argv)
    wall0 = time.perf_counter()
    methods = [m for m in METHODS if HAVE_DENOISE or m not in SCHEMES]
    others = [m for m in OTHERS if m in methods]

    print("iemd quality benchmark")
    print(f"  iemd {iemd.__version__} from {os.path.dirname(iemd.__file__)}; numpy {np.__version__}; "
          f"baselines from {PEERS}; numba {'yes' if baselines.HAVE_NUMBA else 'no (ar_rts is slow)'}")
    print(f"  extension {BUILD_ID}")
    print(f"  seeds {','.join(map(str, a.seeds))}; {'--quick' if a.quick else 'full'}; "
          f"simulated noise preset 3dm-10a")
    print("  RMSE (deg/s) against the truth, error = estimate - truth (includes the simulated bias);")
    print("  SNR = 10 log10(sum truth^2 / sum error^2) dB, truth not centred; not reported for static")
    print("  records (truth 0, or the segment mean for real still segments: biases are unknown).")
    print(f"  ratio = RMSE(iemd) / lowest RMSE among {', '.join(OTHERS)} (raw checked separately);")
    print("  RMSEs averaged over the records of a case first; 'worst' = worst per-record ratio.")
    if not HAVE_DENOISE:
        print("  NOTE: this iemd has no denoise(): the ar, emd, paper and iemd columns are left out;")
        print("        reinstall the package (pip install .) to include them.")

    timing = defaultdict(float)
    calls = Counter()
    if "ar_rts" in methods and baselines.HAVE_NUMBA:
        t0 = time.perf_counter()
        baselines.ar_rts(np.random.default_rng(0).standard_normal(2000), 100.0)
        jit = time.perf_counter() - t0
        print(f"  ar_rts: numba compilation {jit:.1f} s (once, not in the timings)")
    else:
        jit = None

    cases_out = []
    for case in a.cases:
        if case in SIM_CASES:
            records = list(simulated_records(case, a.seeds, a.quick))
        else:
            records = real_records(case)
            if records is None:
                print(f"  skipping {case}: its recording is not under {DATA}")
                continue
        snr_defined = case in ("rotation", "swing", "sweep", "vehicle")
        per_record = []
        for label, x, truth, fs in records:
            rec = {"label": label, "n": int(x.size), "fs": fs, "methods": {}}
            for m in methods:
                t0 = time.perf_counter()
                try:
                    est, info = run_method(m, x, fs)
                    dt = time.perf_counter() - t0
                    if est.shape != x.shape or not np.all(np.isfinite(est)):
                        raise ValueError(f"bad output (shape {est.shape}, finite {np.all(np.isfinite(est))})")
                    rmse, snr, bias = metrics(est, truth, snr_defined)
                    rec["methods"][m] = dict(rmse=rmse, snr_db=snr, mean_error=bias, seconds=dt, **info)
                except Exception as e:  # a failing method is reported, not fatal
                    dt = time.perf_counter() - t0
                    rec["methods"][m] = dict(rmse=math.nan, snr_db=None, error=f"{type(e).__name__}: {e}",
                                             seconds=dt)
                    print(f"  {case} {label} {m}: FAILED {type(e).__name__}: {e}")
                    if os.environ.get("QUALITY_TRACEBACK"):
                        traceback.print_exc()
                timing[m] += dt
                calls[m] += 1
            r = rec["methods"]
            if "iemd" in r:
                best = min(others, key=lambda m: _finite(r[m]["rmse"]))
                rec["best_other"] = best
                rec["ratio"] = r["iemd"]["rmse"] / r[best]["rmse"]
                rec["iemd_le_raw"] = bool(r["iemd"]["rmse"] <= r["raw"]["rmse"])
            per_record.append(rec)
            print(f"  done {case} {label} ({x.size} samples) at {time.perf_counter() - wall0:.0f} s",
                  file=sys.stderr)

        mean_rmse = {m: float(np.mean([rec["methods"][m]["rmse"] for rec in per_record])) for m in methods}
        mean_snr = {m: (float(np.mean([rec["methods"][m]["snr_db"] for rec in per_record]))
                        if snr_defined and all(rec["methods"][m].get("snr_db") is not None
                                               for rec in per_record) else None)
                    for m in methods}
        c = dict(case=case, description=case_description(case, a.quick), records=per_record,
                 mean_rmse=mean_rmse, mean_snr_db=mean_snr)
        if "iemd" in methods:
            best = min(others, key=lambda m: _finite(mean_rmse[m]))
            c.update(best_other=best, ratio=mean_rmse["iemd"] / mean_rmse[best],
                     worst_record_ratio=max(rec["ratio"] for rec in per_record),
                     iemd_best=bool(mean_rmse["iemd"] < mean_rmse[best]),
                     iemd_le_raw_every_record=all(rec["iemd_le_raw"] for rec in per_record),
                     chosen=dict(Counter(str(rec["methods"]["iemd"].get("chosen")) for rec in per_record)))
        cases_out.append(c)

    wall = time.perf_counter() - wall0
    print_tables(cases_out, methods)
    summary = summarise(cases_out, methods)
    print()
    print("Time per method, all records (s): " + ", ".join(
        f"{m} {timing[m]:.1f}" for m in methods))
    print(f"Wall time {wall:.0f} s")

    if a.json:
        out = dict(quick=a.quick, seeds=a.seeds, preset="3dm-10a", methods=methods, others=others,
                   target_ratio=TARGET, numba=bool(baselines.HAVE_NUMBA), numba_compile_seconds=jit,
                   iemd_version=iemd.__version__, extension=BUILD_ID, have_denoise=HAVE_DENOISE,
                   cases=cases_out, summary=summary,
                   seconds_per_method=dict(timing), calls_per_method=dict(calls), wall_seconds=wall)
        with open(a.json, "w") as f:
            json.dump(_plain(out), f, indent=1)
        print(f"Wrote {a.json}")


def colw(method):
    return max(9, len(method) + 2)


def print_tables(cases_out, methods):
    if not cases_out:
        print("\nno case was run")
        return
    has_iemd = "iemd" in methods
    head = f"{'case':<9}{'n':>3} " + "".join(m.rjust(colw(m)) for m in methods)
    if has_iemd:
        head += f"{'best other':>14}{'ratio':>7}{'worst':>7}  best  iemd chose (records)"
    print("\nRMSE (deg/s), mean over records")
    print(head)
    for c in cases_out:
        line = f"{c['case']:<9}{len(c['records']):>3} " + "".join(
            fmt(c["mean_rmse"][m], colw(m)) for m in methods)
        if has_iemd:
            chosen = ", ".join(f"{k} x{v}" for k, v in sorted(c["chosen"].items()))
            line += (f"{c['best_other']:>14}{c['ratio']:>7.3f}{c['worst_record_ratio']:>7.3f}"
                     f"  {'yes' if c['iemd_best'] else 'no ':<4}  {chosen}")
        print(line)
    snr_cases = [c for c in cases_out if any(v is not None for v in c["mean_snr_db"].values())]
    if snr_cases:
        print("\nSNR (dB), mean over records")
        print(f"{'case':<9}{'n':>3} " + "".join(m.rjust(colw(m)) for m in methods))
        for c in snr_cases:
            print(f"{c['case']:<9}{len(c['records']):>3} " + "".join(
                fmt(c["mean_snr_db"][m], colw(m), ".2f") for m in methods))
    print("\nCases:")
    for c in cases_out:
        print(f"  {c['case']:<9}{c['description']}")


def summarise(cases_out, methods):
    if "iemd" not in methods or not cases_out:
        return None
    n = len(cases_out)
    within = sum(c["ratio"] <= TARGET for c in cases_out)
    within_rec = sum(c["worst_record_ratio"] <= TARGET for c in cases_out)
    best = sum(c["iemd_best"] for c in cases_out)
    le_raw = sum(c["mean_rmse"]["iemd"] <= c["mean_rmse"]["raw"] for c in cases_out)
    le_raw_rec = sum(c["iemd_le_raw_every_record"] for c in cases_out)
    print()
    print(f"iemd within {TARGET} x the best other method on {within}/{n} cases "
          f"({within_rec}/{n} on every record); strictly best on {best}/{n}; "
          f"not worse than raw on {le_raw}/{n} ({le_raw_rec}/{n} on every record).")
    met = within == n and 2 * best >= n and le_raw == n
    print(f"Target on the case means (within {TARGET} on every case, strictly best on at least "
          f"half, never worse than raw): {'met' if met else 'NOT met'}.")
    return dict(cases=n, within_target=within, within_target_every_record=within_rec,
                strictly_best=best, not_worse_than_raw=le_raw,
                not_worse_than_raw_every_record=le_raw_rec, target_met=bool(met))


if __name__ == "__main__":
    main()
