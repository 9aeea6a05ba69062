"""Cost of the denoising pipeline, in units of one EMD of the same record.

Simulates a swinging-table recording (3dm-10a noise, 100 Hz, seed 1; 1 h by
default) and times, on one axis, each best of ``--repeat`` runs:

  emd        ``iemd.decompose``: one EMD of the record (the unit)
  scheme     ``iemd.denoise`` for each scheme (``--schemes``)
  record     every ``iemd`` candidate applied to the record once, one after
             another on one thread, with the record's EMD, levels and
             calibration (``_iemd.candidate_outputs``): the default's work on
             the record without its cross-validation (two half-length EMDs and
             the band's candidates on each half) and without its second core
             (the default runs the record's AR fit and the halves beside the
             record's EMD, and two workers take the candidates from one
             queue, so it can take less time than this); each stage and
             candidate of that run is printed below it (the seconds of the
             best run)

and then the default on all three axes at once (axes in parallel). Printed:
seconds and the ratio to one EMD. Target (issue "Speed"): the default at
most 3 EMDs of the same record.

    python benches/pipeline.py [--seconds 3600] [--schemes iemd,paper,emd,ar] [--repeat 2]
"""

from __future__ import annotations

import argparse
import os

import numpy as np

import iemd
from compare_emd import best_of  # benches/ is on the path when a bench runs
from iemd import _iemd


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=3600.0)
    ap.add_argument("--schemes", default="iemd,paper,emd,ar")
    ap.add_argument("--repeat", type=int, default=2, help="runs per timing; the best is kept")
    args = ap.parse_args()
    sim = iemd.simulate("swing", preset="3dm-10a", duration=args.seconds, fs=100.0, seed=1, axes=3)
    x = np.asarray(sim["gyro"])
    truth = np.asarray(sim["truth"])
    x0 = np.ascontiguousarray(x[:, 0])
    print(f"{x.shape[0]} samples x {x.shape[1]} axes at 100 Hz, {os.cpu_count()} CPUs; "
          f"best of {args.repeat}")
    t_emd, (imfs, _) = best_of(args.repeat, lambda: iemd.decompose(x0))
    print(f"{'one EMD (1 axis)':40s} {t_emd:7.2f} s   1.00 EMD   ({imfs.shape[0]} IMFs)")
    cfg = _iemd.default_config_json()
    t_rec, staged = best_of(args.repeat, lambda: _iemd.candidate_outputs(x0, 100.0, cfg))
    print(f"{'record: EMD + every candidate, 1 thread':40s} {t_rec:7.2f} s   {t_rec / t_emd:4.2f} EMD")
    for name, _, t in staged:
        print(f"{'  ' + name:40s} {t:7.3f} s   {t / t_emd:4.2f} EMD")
    for scheme in args.schemes.split(","):
        t1, r = best_of(args.repeat, lambda: iemd.iemd(x0, fs=100.0, scheme=scheme))
        rmse = float(np.sqrt(np.mean((r.denoised - truth[:, 0]) ** 2)))
        extra = f", chose {r.chosen}" if scheme == "iemd" else ""
        print(f"{'scheme ' + scheme + ' (1 axis)':40s} {t1:7.2f} s   {t1 / t_emd:4.2f} EMD   "
              f"RMSE {rmse:.4f}{extra}")
    for scheme in args.schemes.split(","):
        t3, y = best_of(1, lambda: iemd.denoise(x, fs=100.0, scheme=scheme))
        rmse = np.sqrt(np.mean((y - truth) ** 2, axis=0))
        print(f"{'scheme ' + scheme + ' (3 axes at once)':40s} {t3:7.2f} s   "
              f"{t3 / t_emd:4.2f} EMD of one axis; RMSE x,y,z "
              + ", ".join(f"{v:.4f}" for v in rmse))


if __name__ == "__main__":
    main()
