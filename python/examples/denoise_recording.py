"""Denoise the gyro axes of a real recording and plot them.

Usage::

    python python/examples/denoise_recording.py ../shared/data/Gait-Tracking/short_walk.csv
    python python/examples/denoise_recording.py ../shared/data/imucal/example_ferraris_session.csv \
        --fs 102.4 --columns gyr_x,gyr_y,gyr_z -o ferraris.png

Reads a CSV with a header (pandas), takes the gyro columns (by default every
column whose name starts with "Gyroscope" or "gyr"), the sampling rate from the
time column (a column named "t", "timestamp" or starting with "time": 1 / the
median step) unless ``--fs`` is given, denoises all axes in one call
(``iemd.denoise`` on the DataFrame, axes in columns, in parallel) and writes a
PNG: per axis the raw and denoised rate over the whole record and over a
zoomed window (the quietest one, where sensor noise shows), and the Allan
deviation of both. Prints what was done.
Headless use: ``MPLBACKEND=Agg``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import iemd


def time_column(df: pd.DataFrame) -> str | None:
    for name in df.columns:
        low = str(name).strip().lower()
        if low in ("t", "timestamp") or low.startswith("time"):
            return str(name)
    return None


def quietest_window(y: np.ndarray, m: int) -> slice:
    """The m consecutive samples where the rows of y vary least (summed variance
    over the axes, by cumulative sums: O(N))."""
    m = min(m, y.shape[0])
    c1 = np.cumsum(np.vstack([np.zeros((1, y.shape[1])), y]), axis=0)
    c2 = np.cumsum(np.vstack([np.zeros((1, y.shape[1])), y**2]), axis=0)
    s1, s2 = c1[m:] - c1[:-m], c2[m:] - c2[:-m]
    start = int(np.argmin((s2 - s1**2 / m).sum(axis=1)))
    return slice(start, start + m)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", type=Path, help="CSV recording with a header line")
    ap.add_argument("--columns", help="comma-separated gyro column names (default: Gyroscope*/gyr*)")
    ap.add_argument("--fs", type=float, help="sampling rate in Hz (default: from the time column)")
    ap.add_argument("--scheme", default="iemd", choices=["iemd", "paper", "emd", "ar"])
    ap.add_argument("--zoom", type=float, default=2.0, help="seconds shown in the zoomed panel")
    ap.add_argument("-o", "--output", type=Path, help="PNG to write (default: <input stem>_denoised.png)")
    args = ap.parse_args(argv)

    df = pd.read_csv(args.path)
    if args.columns:
        cols = [c.strip() for c in args.columns.split(",")]
        missing = [c for c in cols if c not in df.columns]
        if missing:
            ap.error(f"{args.path}: no column {', '.join(map(repr, missing))}; it has {list(df.columns)}")
    else:
        cols = [str(c) for c in df.columns if str(c).lower().startswith(("gyroscope", "gyr"))]
        if not cols:
            ap.error(f"{args.path}: no Gyroscope*/gyr* column; give --columns")
    tcol = time_column(df)
    if args.fs is not None:
        fs = args.fs
    elif tcol is not None:
        fs = 1.0 / float(np.median(np.diff(df[tcol].to_numpy(dtype=float))))
    else:
        ap.error(f"{args.path}: no time column; give --fs")
    t = df[tcol].to_numpy(dtype=float) if tcol is not None else np.arange(len(df)) / fs

    raw = df[cols]
    results = iemd.iemd(raw, fs=fs, scheme=args.scheme)   # one IemdResult per column
    clean = np.column_stack([r.denoised for r in results])

    n = len(cols)
    fig, ax = plt.subplots(n + 1, 2, figsize=(12, 2.6 * (n + 1)), squeeze=False,
                           gridspec_kw={"width_ratios": [3, 1]})
    zoom = quietest_window(clean, max(int(args.zoom * fs), 2))
    for k, (name, r) in enumerate(zip(cols, results)):
        x = raw[name].to_numpy(dtype=float)
        label = f"{args.scheme}" + (f" ({r.chosen})" if r.chosen else "")
        removed = float(np.sqrt(np.mean((x - clean[:, k]) ** 2)))
        print(f"{name}: {x.size} samples at {fs:.4g} Hz, {r.imfs.shape[0]} IMFs, {label}, "
              f"RMS removed {removed:.4g}")
        for a, sel in ((ax[k, 0], slice(None)), (ax[k, 1], zoom)):
            a.plot(t[sel], x[sel], color="0.7", lw=0.6, label="raw")
            a.plot(t[sel], clean[sel, k], color="C0", lw=0.9, label=label)
        ax[k, 0].set_ylabel(name, fontsize=8)
        ax[k, 0].legend(loc="upper right", fontsize=7)
        ad_raw = iemd.allan(x, fs=fs)
        ad_clean = iemd.allan(clean[:, k], fs=fs)
        ax[n, 0].loglog(ad_raw["tau"], ad_raw["adev"], color=f"C{k}", ls=":", label=f"{name} raw")
        ax[n, 0].loglog(ad_clean["tau"], ad_clean["adev"], color=f"C{k}", label=f"{name} denoised")
    ax[0, 1].set_title(f"zoom: {t[zoom][0]:.1f}-{t[zoom][-1]:.1f} s (quietest {args.zoom:g} s)", fontsize=8)
    ax[n - 1, 0].set_xlabel("time (s)")
    ax[n, 0].set_xlabel("tau (s)")
    ax[n, 0].set_ylabel("Allan deviation", fontsize=8)
    ax[n, 0].legend(fontsize=6, ncol=2)
    ax[n, 1].axis("off")
    fig.suptitle(f"{args.path.name}: iemd.denoise(scheme={args.scheme!r}, fs={fs:.4g})")
    fig.tight_layout()
    out = args.output or Path(f"{args.path.stem}_denoised.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
