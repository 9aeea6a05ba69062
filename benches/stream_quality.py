#!/usr/bin/env python3
"""Streaming quality benchmark: RMSE of ``iemd.Stream`` against the lag, beside the causal peers
and the offline default.

Cases: those of ``benches/quality.py`` (the same records, seeds and presets; see its docstring),
``--quick`` for a 10 min static record instead of 1 h.

Methods
  raw
  butter_causal  4th-order causal Butterworth low-pass at 5 Hz (``../shared/peers/baselines.py``)
  ar_kf          AR + white noise (maximum-likelihood R) fitted on the whole record, causal Kalman
                 filter (the same file); it sees the whole record before filtering, the stream
                 never does
  iemd           the offline default, ``iemd.denoise(x, fs)`` (``noise=NM`` in the model run)
  stream@L       ``iemd.Stream(fs, 1, lag=L)`` (``noise=NM`` in the model run), every sample
                 pushed, then ``finish()``; L in seconds from ``--lags`` (default 0, 0.1, 0.25,
                 0.5, 1, 2). Default settings otherwise: the output is the input until the first
                 model takes over (11 s in), and that counts.

Metric: RMSE over the whole record against the truth (as in quality.py), averaged over a case's
records.

Targets, per run (printed as met / NOT met)
  - lag 0 better than the best causal peer (min of butter_causal, ar_kf) on every dynamic case
    (every case but static, real_noise/static and the still segments imucal, fusion);
  - lag 1 s within 1.15x of the offline default's RMSE on every case;
  - never worse than raw on any record, at any lag.

Usage
  python benches/stream_quality.py [--quick] [--seeds 1,2,3] [--presets 3dm-10a,consumer]
      [--cases PREFIX,...] [--lags 0,0.1,0.25,0.5,1,2] [--noise-model {blind,model,both}]
      [--json OUT]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections import defaultdict

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import quality as q  # noqa: E402  (the cases, peers and helpers of the offline benchmark)

import iemd  # noqa: E402

baselines = q.baselines
TARGET_LAG0 = 1.0
TARGET_LAG1 = 1.15
STATIC = ("static", "still")


def run_stream(x, fs, lag, nm=None):
    kw = {} if nm is None else {"noise": nm}
    s = iemd.Stream(fs, 1, lag=lag, **kw)
    head = s.push(x[:, None])
    tail = s.finish()
    return np.concatenate([head, tail])[:, 0]


def methods_of(lags):
    return ["raw", "butter_causal", "ar_kf", "iemd"] + [f"stream@{lag:g}" for lag in lags]


def run_method(m, x, fs, nm):
    if m == "raw":
        return x.copy()
    if m == "butter_causal":
        return baselines.butter_causal(x, fs)
    if m == "ar_kf":
        est, _ = baselines.ar_kf(x, fs)
        return est
    if m == "iemd":
        return np.asarray(iemd.denoise(x, fs=fs) if nm is None else iemd.denoise(x, fs=fs, noise=nm))
    if m.startswith("stream@"):
        return run_stream(x, fs, float(m.split("@")[1]), nm)
    raise ValueError(m)


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="static case 10 min instead of 1 h")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--presets", default=",".join(q.DEFAULT_PRESETS))
    ap.add_argument("--cases", default="", help="comma-separated case names or prefixes")
    ap.add_argument("--lags", default="0,0.1,0.25,0.5,1,2", help="lags in seconds")
    ap.add_argument("--noise-model", choices=("blind", "model", "both"), default="both")
    ap.add_argument("--json", metavar="OUT")
    a = ap.parse_args(argv)
    a.seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    a.presets = [p.strip() for p in a.presets.split(",") if p.strip()]
    a.lags = [float(v) for v in a.lags.split(",") if v.strip()]
    for need in (0.0, 1.0):
        if need not in a.lags:
            a.lags.append(need)
    a.lags.sort()
    cases = q.all_cases(a.presets, a.quick)
    prefixes = [c.strip() for c in a.cases.split(",") if c.strip()]
    if prefixes:
        cases = [c for c in cases if any(c.name.startswith(p) for p in prefixes)]
        if not cases:
            ap.error(f"no case starts with {a.cases}")
    a.case_list = cases
    a.runs = ["blind", "model"] if a.noise_model == "both" else [a.noise_model]
    return a


def main(argv=None):
    a = parse_args(argv)
    wall0 = time.perf_counter()
    methods = methods_of(a.lags)
    print("iemd streaming quality benchmark")
    print(f"  iemd {iemd.__version__}; extension {q.BUILD_ID}")
    print(f"  ar_kf with numba: {'yes' if baselines.HAVE_NUMBA else 'NO (slow)'}; seeds "
          f"{','.join(map(str, a.seeds))}; presets {','.join(a.presets)}; lags {a.lags} s; runs {a.runs}")
    timing = defaultdict(float)
    results = {run: [] for run in a.runs}
    skipped = []
    for case in a.case_list:
        records = case.make(a.seeds, a.quick)
        if records is None:
            skipped.append(case.name)
            print(f"  skipping {case.name}: needs {case.data_needed}", file=sys.stderr)
            continue
        for run in a.runs:
            if run == "model" and any(r.nm_key is None for r in records):
                continue
            per = []
            for rec in records:
                nm = None
                if run == "model":
                    nm = q.nm_argument(q.noise_model(rec.nm_key), "full")
                row = {"label": rec.label}
                for m in methods:
                    if run == "model" and m in ("raw", "butter_causal", "ar_kf"):
                        # The same in both runs: computed once.
                        prev = next((c for c in results["blind"] if c["case"] == case.name), None) \
                            if "blind" in results else None
                        if prev is not None:
                            row[m] = prev["records"][len(per)][m]
                            continue
                    t0 = time.perf_counter()
                    est = run_method(m, rec.x, rec.fs, nm)
                    timing[m] += time.perf_counter() - t0
                    if est.shape != rec.x.shape or not np.all(np.isfinite(est)):
                        raise SystemExit(f"{case.name} {rec.label} {m}: bad output shape {est.shape}")
                    row[m] = float(np.sqrt(np.mean((est - rec.truth) ** 2)))
                per.append(row)
                print(f"  done {run} {case.name} {rec.label} at {time.perf_counter() - wall0:.0f} s",
                      file=sys.stderr)
            mean = {m: float(np.mean([r[m] for r in per])) for m in methods}
            results[run].append(dict(case=case.name, motion=case.motion,
                                     dynamic=case.motion not in STATIC, records=per, mean=mean))
    summary = {}
    for run in a.runs:
        summary[run] = report(run, results[run], methods, a.lags)
    print("\nTime per method, all records (s): " + ", ".join(f"{m} {timing[m]:.1f}" for m in methods))
    print(f"Wall time {time.perf_counter() - wall0:.0f} s")
    if skipped:
        print("Skipped (data absent): " + ", ".join(skipped))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(q._plain(dict(lags=a.lags, methods=methods, results=results, summary=summary,
                                    extension=q.BUILD_ID)), f, indent=1)
        print(f"Wrote {a.json}")


def report(run, cases, methods, lags):
    s0, s1 = "stream@0", "stream@1"
    print(f"\n== {run} run: mean RMSE per case (deg/s); lag0/peer = stream@0 over the best causal "
          f"peer, lag1/iemd = stream@1 over the offline default")
    w = 10
    print(f"{'case':<24}" + "".join(m.rjust(w + 2) for m in methods) + "  lag0/peer  lag1/iemd  <=raw")
    lag0_fail, lag1_fail, raw_fail, ratios0, ratios1 = [], [], 0, [], []
    for c in cases:
        mn = c["mean"]
        peer = min(mn["butter_causal"], mn["ar_kf"])
        r0 = mn[s0] / peer
        r1 = mn[s1] / mn["iemd"]
        le_raw = all(r[m] <= r["raw"] for r in c["records"] for m in methods if m.startswith("stream@"))
        raw_fail += sum(1 for r in c["records"] for m in methods if m.startswith("stream@") and r[m] > r["raw"])
        if c["dynamic"]:
            ratios0.append(r0)
            if not r0 < TARGET_LAG0:
                lag0_fail.append(c["case"])
        ratios1.append(r1)
        if not r1 <= TARGET_LAG1:
            lag1_fail.append(c["case"])
        print(f"{c['case']:<24}" + "".join(f"{mn[m]:{w + 2}.4f}" for m in methods)
              + f"{r0:11.3f}{r1:11.3f}  {'yes' if le_raw else 'NO'}")
    print("\nRMSE against the lag, as a ratio to raw (case means):")
    print(f"{'case':<24}" + "".join(f"{lag:>8g}s" for lag in lags))
    for c in cases:
        mn = c["mean"]
        print(f"{c['case']:<24}" + "".join(f"{mn[f'stream@{lag:g}'] / mn['raw']:9.3f}" for lag in lags))
    gm = lambda v: math.exp(sum(math.log(x) for x in v) / len(v)) if v else math.nan  # noqa: E731
    print(f"\nTargets ({run}):")
    print(f"  lag 0 better than the best causal peer on every dynamic case: "
          f"{'met' if not lag0_fail else 'NOT met'} ({len(ratios0) - len(lag0_fail)}/{len(ratios0)}; "
          f"geomean {gm(ratios0):.3f}){'; not: ' + ', '.join(lag0_fail) if lag0_fail else ''}")
    print(f"  lag 1 s within {TARGET_LAG1}x of the offline default: {'met' if not lag1_fail else 'NOT met'} "
          f"({len(ratios1) - len(lag1_fail)}/{len(ratios1)}; geomean {gm(ratios1):.3f})"
          f"{'; not: ' + ', '.join(lag1_fail) if lag1_fail else ''}")
    print(f"  never worse than raw (every record, every lag): {'met' if raw_fail == 0 else 'NOT met'} "
          f"({raw_fail} record-lags worse)")
    return dict(lag0_fail=lag0_fail, lag1_fail=lag1_fail, worse_than_raw=raw_fail,
                geomean_lag0=gm(ratios0), geomean_lag1=gm(ratios1))


if __name__ == "__main__":
    main()
