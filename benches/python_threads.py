"""Python threads calling iemd in parallel: the GIL is released while Rust works.

Denoises the same set of 1-D records (one axis each, so iemd itself uses one
core per call) serially, then from a ThreadPoolExecutor with --threads workers,
checks that the results are bit-identical and prints the times and the
speed-up, with the CPU time per wall second (the number of cores busy on
this process). With 2 threads on 2 idle cores the speed-up should approach
2; it is 1 if the GIL were held. Also times decompose and allan the same way.

    python benches/python_threads.py [--records 4] [--seconds 600] [--threads 2]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

import iemd


def timed(f: Callable[[], Any]) -> tuple[float, float, Any]:
    """Wall time, CPU time of this process (all threads), result."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    return time.perf_counter() - t0, time.process_time() - c0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--records", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    records = [iemd.simulate("swing", duration=args.seconds, fs=100.0, seed=s)["gyro"][:, 0]
               for s in range(1, args.records + 1)]
    print(f"{args.records} records of {records[0].size} samples, {args.threads} threads, "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    jobs: dict[str, Callable[[np.ndarray], Any]] = {
        "denoise": lambda x: iemd.denoise(x, fs=100.0),
        "decompose": lambda x: iemd.decompose(x)[0],
        "allan(taus=200)": lambda x: iemd.allan(np.tile(x, 20), fs=100.0, taus=200)["adev"],
    }
    for name, job in jobs.items():
        job(records[0])  # warm-up
        t_serial, c_serial, want = timed(lambda: [job(x) for x in records])
        with ThreadPoolExecutor(args.threads) as pool:
            t_par, c_par, got = timed(lambda: list(pool.map(job, records)))
        for a, b in zip(got, want):
            assert np.array_equal(a, b), f"{name}: threads changed the result"
        # CPU / wall above 1 means the threads ran at the same time (it stays
        # at or below 1 if the GIL serialised them), whatever else loads the
        # machine; the speed-up also needs idle cores.
        print(f"{name:16s} serial {t_serial:7.2f} s (CPU/wall {c_serial / t_serial:4.2f})   "
              f"{args.threads} threads {t_par:7.2f} s (CPU/wall {c_par / t_par:4.2f})   "
              f"speed-up {t_serial / t_par:4.2f}   (results identical)")


if __name__ == "__main__":
    main()
