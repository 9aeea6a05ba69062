#!/usr/bin/env python3
"""Whole-process speed of the default denoiser against one EMD by emd.sift.sift, side by side.

One seeded hour of a simulated 3-axis swinging table (``iemd simulate --profile swing --preset
3dm-10a --fs 100 --duration 3600 --axes 3 --seed 1``: 360,000 rows, time, truth and gyro
columns). Timed in the same run, each best of ``--repeat``:

  cli     ``iemd denoise IN.csv -o OUT.csv --columns gyro_x,gyro_y,gyro_z -q``: the whole
          process, CSV parsed and written (the release binary: ``--iemd``, else
          ``target/release/iemd``, built by ``cargo build --release -p iemd-cli``)
  python  ``iemd.denoise`` of the (360000, 3) array
  sift    ``emd.sift.sift`` (emd 0.8, its defaults) of one axis, the gyro_x column

and the ratios cli / sift and python / sift (targets of issue "Speed": at most 1/3 and 1/5).

    python benches/whole_process.py [--repeat 3] [--iemd PATH]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import warnings
from pathlib import Path

import numpy as np

import iemd
from compare_emd import best_of  # benches/ is on the path when a bench runs

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each; the best is kept")
    ap.add_argument("--iemd", default=str(ROOT / "target" / "release" / "iemd"),
                    help="the iemd binary (release build)")
    args = ap.parse_args()
    exe = Path(args.iemd)
    if not exe.is_file():
        raise SystemExit(f"{exe}: no such binary; build it: cargo build --release -p iemd-cli")
    import emd  # the peer; a test dependency (python/requirements-test.txt)

    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "swing.csv", Path(tmp) / "out.csv"
        subprocess.run([str(exe), "simulate", "--profile", "swing", "--preset", "3dm-10a",
                        "--fs", "100", "--duration", "3600", "--axes", "3", "--seed", "1",
                        "-q", "-o", str(src)], check=True)
        names = src.open().readline().strip().split(",")
        data = np.loadtxt(src, delimiter=",", skiprows=1)
        gyro = np.ascontiguousarray(data[:, [names.index(f"gyro_{a}") for a in "xyz"]])
        print(f"{gyro.shape[0]} rows x 3 axes at 100 Hz ({src.stat().st_size / 1e6:.0f} MB CSV), "
              f"{os.cpu_count()} CPUs; best of {args.repeat}")
        cmd = [str(exe), "denoise", str(src), "-o", str(out), "--columns",
               "gyro_x,gyro_y,gyro_z", "-q"]
        t_cli, _ = best_of(args.repeat, lambda: subprocess.run(cmd, check=True))
        t_py, _ = best_of(args.repeat, lambda: iemd.denoise(gyro, fs=100.0))
        x0 = np.ascontiguousarray(gyro[:, 0])
        with warnings.catch_warnings():
            # emd 0.8 warns about its own np.log10(where=...) on every call.
            warnings.simplefilter("ignore", UserWarning)
            t_sift, _ = best_of(args.repeat, lambda: emd.sift.sift(x0))
    print(f"{'iemd denoise (CLI, CSV in and out)':38s} {t_cli:7.2f} s   {t_cli / t_sift:5.2f} x sift"
          "   (target <= 0.33)")
    print(f"{'iemd.denoise of the (n, 3) array':38s} {t_py:7.2f} s   {t_py / t_sift:5.2f} x sift"
          "   (target <= 0.20)")
    print(f"{'emd.sift.sift, one axis':38s} {t_sift:7.2f} s")


if __name__ == "__main__":
    main()
