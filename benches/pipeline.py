"""Time of the whole denoising pipeline on one hour of 3-axis 100 Hz gyro data.

Simulates a 1 h swinging-table recording (3dm-10a noise, 3 axes, seed 1) and
times iemd.denoise for each scheme on all three axes at once (axes run in
parallel) and on one axis. Target for the default scheme: under 1 s for the
three axes on 2 cores.

    python benches/pipeline.py [--seconds 3600] [--schemes iemd,paper,emd,ar]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import iemd


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=3600.0)
    ap.add_argument("--schemes", default="iemd,paper,emd,ar")
    args = ap.parse_args()
    sim = iemd.simulate("swing", preset="3dm-10a", duration=args.seconds, fs=100.0, seed=1, axes=3)
    x = np.asarray(sim["gyro"])
    truth = np.asarray(sim["truth"])
    print(f"{x.shape[0]} samples x {x.shape[1]} axes at 100 Hz, {os.cpu_count()} CPUs")
    for scheme in args.schemes.split(","):
        t0 = time.perf_counter()
        y = iemd.denoise(x, fs=100.0, scheme=scheme)
        t3 = time.perf_counter() - t0
        t0 = time.perf_counter()
        iemd.denoise(x[:, 0], fs=100.0, scheme=scheme)
        t1 = time.perf_counter() - t0
        rmse = np.sqrt(np.mean((y - truth) ** 2, axis=0))
        print(f"{scheme:6s} 3 axes {t3:7.2f} s, 1 axis {t1:7.2f} s; RMSE x,y,z "
              + ", ".join(f"{v:.4f}" for v in rmse))


if __name__ == "__main__":
    main()
