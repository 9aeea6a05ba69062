"""Denoise many recordings, or one very long one, on many cores or machines.

Usage::

    python python/examples/scale_out.py threads   logs/*.csv -o clean/      # one process, a thread per file
    python python/examples/scale_out.py processes logs/*.csv -o clean/      # a process per core
    python python/examples/scale_out.py dask-bag  logs/*.csv -o clean/      # Dask (a cluster with --scheduler)
    python python/examples/scale_out.py long one_day.csv --column gyr_z -o clean/ --chunk-s 600 --overlap 2000

Many files: every file is an independent job, ``denoise_file`` below, which
reads a CSV, denoises its gyro columns (``iemd.denoise`` on the 2-D block, the
axes in parallel inside Rust) and writes ``<stem>_denoised.csv``. iemd
releases the GIL while Rust works, so a ``ThreadPoolExecutor`` keeps every core
busy without pickling any data; a ``ProcessPoolExecutor`` or ``dask.bag`` does
the same across processes, and ``dask.bag`` on a ``dask.distributed`` cluster
(``--scheduler tcp://host:8786``; every worker needs ``pip install iemd``)
across machines. The result of a file does not depend on how it was scheduled.

One long record: ``denoise_long`` splits it into chunks with
``dask.array.map_overlap``. Each chunk is denoised with ``depth`` samples of
its neighbours on both sides, which are then dropped, so EMD's end effects
(the spline overshoot at a record's ends) stay out of the result. EMD works in
samples, so the overlap is counted in samples: on a 100 Hz swing, 1,000
samples already made the chunked ``emd`` scheme equal to the single call to
rounding (6e-15 relative) wherever both dropped the same IMFs; the default,
2,000, leaves a margin. What the overlap cannot do is make the chunks decide
as one call on the whole record would: the denoiser estimates from each
record its noise level, its AR models and, for the default scheme, which
candidate to apply. So chunks must be long compared with the slowest motion
to keep (a chunk shorter than a slow swing or the start of a slow sweep looks
like bias drift to the still-record test, which then returns the chunk's
mean): the default chunk is 10 minutes. The README gives the agreement
measured.
"""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

import iemd

# Chunking of one long record (dask.array.map_overlap): chunks in seconds
# (long compared with the motion), the overlap in samples (EMD's end effects
# are a matter of samples).
CHUNK_S = 600.0
OVERLAP = 2000


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Header names and the (N, n_columns) float64 table of a CSV file."""
    with open(path) as f:
        header = [h.strip() for h in f.readline().split(",")]
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, table


def gyro_columns(header: list[str]) -> list[int]:
    return [i for i, h in enumerate(header) if h.lower().startswith(("gyroscope", "gyr"))]


def time_column(header: list[str]) -> int | None:
    for i, h in enumerate(header):
        low = h.lower()
        if low in ("t", "timestamp") or low.startswith("time"):
            return i
    return None


def denoise_file(path: str | Path, out_dir: str | Path, fs: float | None = None,
                 scheme: str = "iemd") -> dict[str, Any]:
    """Denoises the gyro columns of one CSV and writes <out_dir>/<stem>_denoised.csv
    (the time column, when there is one, and the denoised gyro columns).
    fs: Hz, default from the time column (1 / median step), else 100 Hz.
    Returns a summary: the path written, samples, fs and the RMS removed per axis."""
    path, out_dir = Path(path), Path(out_dir)
    header, table = read_csv(path)
    cols = gyro_columns(header)
    if not cols:
        raise ValueError(f"{path}: no Gyroscope*/gyr* column in {header}")
    tcol = time_column(header)
    if fs is None:
        fs = 1.0 / float(np.median(np.diff(table[:, tcol]))) if tcol is not None else 100.0
    raw = table[:, cols]                      # a strided view: read in place
    clean = iemd.denoise(raw, fs=fs, scheme=scheme)
    keep = ([tcol] if tcol is not None else [])
    out = np.column_stack([table[:, keep], clean]) if keep else clean
    names = [header[i] for i in keep + cols]
    out_dir.mkdir(parents=True, exist_ok=True)
    dest = out_dir / f"{path.stem}_denoised.csv"
    np.savetxt(dest, out, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    return {"input": str(path), "output": str(dest), "samples": raw.shape[0], "fs": fs,
            "rms_removed": np.sqrt(np.mean((raw - clean) ** 2, axis=0)).tolist()}


def with_executor(executor: Executor, paths: Iterable[str | Path], out_dir: str | Path,
                  **kw: Any) -> list[dict[str, Any]]:
    """denoise_file over paths with a concurrent.futures executor (results in order)."""
    job = functools.partial(denoise_file, out_dir=out_dir, **kw)   # picklable for processes
    return list(executor.map(job, paths))


def with_dask_bag(paths: Iterable[str | Path], out_dir: str | Path, scheduler: str = "processes",
                  **kw: Any) -> list[dict[str, Any]]:
    """denoise_file over paths as a dask.bag, one partition per file. scheduler:
    "threads", "processes", "sync", or the address of a dask.distributed
    scheduler (tcp://host:8786)."""
    import dask.bag as db

    paths = [str(p) for p in paths]
    bag = db.from_sequence(paths, npartitions=max(len(paths), 1)).map(denoise_file, out_dir, **kw)
    if "://" in scheduler:
        from dask.distributed import Client

        with Client(scheduler):
            return list(bag.compute())
    return list(bag.compute(scheduler=scheduler))


def denoise_long(x: np.ndarray, fs: float, chunk_s: float = CHUNK_S, overlap: int = OVERLAP,
                 scheme: str = "iemd", scheduler: str = "threads", **options: Any) -> np.ndarray:
    """Denoises one long 1-D record in chunks of chunk_s seconds, each seen with
    ``overlap`` samples of its neighbours on both sides (dask.array.map_overlap,
    no padding at the record's own ends). Each chunk is an independent
    iemd.denoise call; a record no longer than one chunk is one call."""
    import dask.array as da

    chunk = max(int(round(chunk_s * fs)), 1)
    depth = int(overlap)
    if not 0 <= depth < chunk:
        raise ValueError(f"overlap ({depth} samples) must be shorter than a chunk ({chunk} samples)")
    arr = da.from_array(np.asarray(x), chunks=chunk)
    f: Callable[[np.ndarray], np.ndarray] = lambda b: iemd.denoise(b, fs=fs, scheme=scheme, **options)
    return np.asarray(arr.map_overlap(f, depth=depth, boundary="none", dtype=arr.dtype)
                      .compute(scheduler=scheduler))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=["threads", "processes", "dask-bag", "long"])
    ap.add_argument("paths", nargs="+", type=Path)
    ap.add_argument("-o", "--out-dir", type=Path, required=True)
    ap.add_argument("--fs", type=float, help="Hz (default: from the time column, else 100)")
    ap.add_argument("--scheme", default="iemd", choices=["iemd", "paper", "emd", "ar"])
    ap.add_argument("--workers", type=int, help="threads or processes (default: the number of cores)")
    ap.add_argument("--scheduler", default="processes",
                    help="dask-bag: threads, processes, sync or tcp://host:port")
    ap.add_argument("--column", help="long: the column to denoise (default: the first gyro column)")
    ap.add_argument("--chunk-s", type=float, default=CHUNK_S, help="long: chunk length, s")
    ap.add_argument("--overlap", type=int, default=OVERLAP, help="long: overlap, samples")
    args = ap.parse_args(argv)

    kw = {"fs": args.fs, "scheme": args.scheme}
    if args.mode == "threads":
        with ThreadPoolExecutor(args.workers) as ex:
            done = with_executor(ex, args.paths, args.out_dir, **kw)
    elif args.mode == "processes":
        with ProcessPoolExecutor(args.workers) as ex:
            done = with_executor(ex, args.paths, args.out_dir, **kw)
    elif args.mode == "dask-bag":
        done = with_dask_bag(args.paths, args.out_dir, scheduler=args.scheduler, **kw)
    else:
        if len(args.paths) != 1:
            ap.error("long takes one file")
        header, table = read_csv(args.paths[0])
        col = header.index(args.column) if args.column else gyro_columns(header)[0]
        tcol = time_column(header)
        fs = args.fs or (1.0 / float(np.median(np.diff(table[:, tcol]))) if tcol is not None else 100.0)
        y = denoise_long(table[:, col], fs, args.chunk_s, args.overlap, scheme=args.scheme)
        args.out_dir.mkdir(parents=True, exist_ok=True)
        dest = args.out_dir / f"{args.paths[0].stem}_denoised.csv"
        np.savetxt(dest, y, header=header[col], comments="", fmt="%.17g")
        done = [{"input": str(args.paths[0]), "output": str(dest), "samples": y.size, "fs": fs}]
    for d in done:
        print(f"{d['input']} -> {d['output']} ({d['samples']} samples at {d['fs']:.4g} Hz)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
