#!/usr/bin/env python3
"""EMD speed, side by side: iemd, PyEMD 1.10 and emd.sift.sift (emd 0.8).

One seeded, one-hour, 100 Hz gyro-like signal (360,000 samples): white noise
of 0.5 deg/s, an 8 deg/s swing at 0.4 Hz and a slow drift. Each package runs
with its own defaults. iemd and emd.sift are timed best of 3, PyEMD once (it
takes about a minute); ``--skip-pyemd`` leaves it out. iemd is also timed on
three such axes at once, a (360000, 3) array through ``iemd.decompose_axes``,
once with Rilling's stop rule (the default before Cauchy's SD at 0.2), and
all three packages with exactly ``--fixed`` siftings per IMF.

    python benches/compare_emd.py [--skip-pyemd] [--seconds 3600]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

import iemd

FS = 100.0


def gyro_like(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    drift = 0.02 * np.cumsum(rng.standard_normal(n)) / np.sqrt(FS) + 1e-4 * t
    return 0.5 * rng.standard_normal(n) + 8.0 * np.sin(2 * np.pi * 0.4 * t) + drift


def best_of(k: int, f: Callable[[], Any]) -> tuple[float, Any]:
    best, out = float("inf"), None
    for _ in range(k):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--skip-pyemd", action="store_true", help="leave out PyEMD (about a minute)")
    ap.add_argument("--seconds", type=float, default=3600.0, help="length of the signal in s (at 100 Hz)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of iemd and emd.sift; the best is kept")
    ap.add_argument("--fixed", type=int, default=10, help="siftings per IMF of the like-for-like run")
    args = ap.parse_args()

    n = int(args.seconds * FS)
    x = gyro_like(n, seed=7)
    xyz = np.stack([x, gyro_like(n, seed=8), gyro_like(n, seed=9)], axis=1)
    print(f"signal: {n} samples ({args.seconds:g} s at {FS:g} Hz), {os.cpu_count()} CPUs")

    t_iemd, (imfs, _) = best_of(args.repeat, lambda: iemd.decompose(x))
    n_iemd = imfs.shape[0]
    t_axes, res = best_of(args.repeat, lambda: iemd.decompose_axes(xyz))
    n_axes = [r[0].shape[0] for r in res]

    import emd  # noqa: PLC0415  (imported late: optional for a quick iemd-only look)

    with warnings.catch_warnings():
        # emd 0.8 warns about its own use of np.log10(where=...); not ours to fix.
        warnings.simplefilter("ignore", UserWarning)
        t_sift, sift = best_of(args.repeat, lambda: emd.sift.sift(x))
    n_sift = sift.shape[1]  # (N, n_imfs)

    t_py = n_py = None
    if not args.skip_pyemd:
        from PyEMD import EMD  # noqa: PLC0415

        e = EMD()
        t0 = time.perf_counter()
        e.emd(x)
        t_py = time.perf_counter() - t0
        n_py = e.get_imfs_and_residue()[0].shape[0]

    print(f"iemd            {t_iemd:8.3f} s  ({n_iemd} IMFs), best of {args.repeat}")
    print(
        f"iemd, 3 axes    {t_axes:8.3f} s  ({', '.join(map(str, n_axes))} IMFs), "
        f"{t_axes / t_iemd:.2f}x one axis"
    )
    print(f"emd.sift.sift   {t_sift:8.3f} s  ({n_sift} IMFs), best of {args.repeat}")
    if t_py is not None:
        print(f"PyEMD EMD().emd {t_py:8.3f} s  ({n_py} IMFs), once")
    parts = [f"iemd {t_iemd:.3g} s ({n_iemd} IMFs)"]
    if t_py is not None:
        parts.append(f"PyEMD {t_py:.3g} s ({n_py} IMFs)")
    parts.append(f"emd.sift {t_sift:.3g} s ({n_sift} IMFs)")
    ratios = []
    if t_py is not None:
        ratios.append(f"PyEMD/iemd {t_py / t_iemd:.1f}")
    ratios.append(f"emd/iemd {t_sift / t_iemd:.2f}")
    print(", ".join(parts) + "; ratio " + ", ".join(ratios))

    # Rilling's rule, iemd's default before Cauchy's SD at 0.2: it rarely holds on
    # a long noisy record, so most of its IMFs run to the 50-sifting cap. Kept as
    # a row so the cost of each rule stays visible.
    rilling = {"rule": "rilling", "theta1": 0.05, "theta2": 0.5, "alpha": 0.05}
    t_ril, (imfs_r, _) = best_of(1, lambda: iemd.decompose(x, stop=rilling))
    print(f"iemd, Rilling's rule (theta 0.05/0.5, alpha 0.05): {t_ril:.3g} s "
          f"({imfs_r.shape[0]} IMFs), once; {t_ril / t_iemd:.1f}x the default rule")

    # Like for like: the same stop rule everywhere, exactly 10 siftings per IMF
    # (iemd "fixed", emd.sift stop_method="fixed", PyEMD FIXE=10), so the ratio
    # measures the cost of a sifting and not the choice of stop rule (iemd's
    # default is Cauchy's SD at 0.2, emd.sift's an SD rule at 0.1).
    fixed = {"rule": "fixed", "siftings": args.fixed}
    t_if, (imfs_f, _) = best_of(args.repeat, lambda: iemd.decompose(x, stop=fixed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        t_sf, sift_f = best_of(
            args.repeat,
            lambda: emd.sift.sift(x, imf_opts={"stop_method": "fixed", "max_iters": args.fixed}),
        )
    line = (
        f"fixed {args.fixed} siftings: iemd {t_if:.3g} s ({imfs_f.shape[0]} IMFs), "
        f"emd.sift {t_sf:.3g} s ({sift_f.shape[1]} IMFs)"
    )
    ratio = f"emd/iemd {t_sf / t_if:.1f}"
    if not args.skip_pyemd:
        e = EMD(FIXE=args.fixed)
        t0 = time.perf_counter()
        e.emd(x)
        t_pf = time.perf_counter() - t0
        line += f", PyEMD {t_pf:.3g} s ({e.get_imfs_and_residue()[0].shape[0]} IMFs)"
        ratio = f"PyEMD/iemd {t_pf / t_if:.0f}, " + ratio
    print(line + "; ratio " + ratio)


if __name__ == "__main__":
    main()
