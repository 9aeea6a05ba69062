"""A checksum of what the default denoiser returns, for changes that claim to keep its bits.

Hashes (SHA-256, first 16 hex digits) the denoised outputs and every candidate's
cross-validated and Stein risks of ``iemd.iemd`` on:

  * three simulated 3dm-10a records (a 10-minute drive, a 37.3 s swing, a
    half-hour still record), each axis blind and with the noise model of a
    separate static record;
  * the hour of ``benches/pipeline.py`` (a swing, seed 1), its three axes at
    once through ``iemd.denoise`` and each alone through ``iemd.iemd`` (the two
    must agree bit for bit: the script stops if they do not).

Run it on the build before a change and after it: the same line means the same
bits. Also printed: the RMSE of each axis of the hour against the truth, and
the candidate each chose, so that a change in a choice is seen at once.

    python benches/checksum.py
"""

from __future__ import annotations

import hashlib

import numpy as np

import iemd


def main() -> None:
    h = hashlib.sha256()
    st = iemd.simulate("static", preset="3dm-10a", duration=1800.0, fs=100.0, seed=99)
    model = iemd.noise_coefficients(st["gyro"][:, 0], fs=100.0)
    for profile, duration, seed in (("vehicle", 600.0, 1), ("swing", 37.3, 2), ("static", 1800.0, 3)):
        s = iemd.simulate(profile, preset="3dm-10a", duration=duration, fs=100.0, seed=seed, axes=3)
        for axis in range(s["gyro"].shape[1]):
            x = np.ascontiguousarray(s["gyro"][:, axis])
            for kw in ({}, {"noise": model}):
                r = iemd.iemd(x, fs=100.0, **kw)
                h.update(np.asarray(r.denoised).tobytes())
                h.update(str([(c["name"], c["cv_risk"], c["sure_risk"]) for c in r.candidates]).encode())
    sim = iemd.simulate("swing", preset="3dm-10a", duration=3600.0, fs=100.0, seed=1, axes=3)
    x, truth = np.asarray(sim["gyro"]), np.asarray(sim["truth"])
    together = iemd.denoise(x, fs=100.0)
    h.update(together.tobytes())
    rows = []
    for axis in range(3):
        r = iemd.iemd(np.ascontiguousarray(x[:, axis]), fs=100.0)
        if not np.array_equal(r.denoised, together[:, axis]):
            raise SystemExit(f"axis {axis}: iemd.denoise of the three axes differs from iemd.iemd of the axis")
        rmse = float(np.sqrt(np.mean((r.denoised - truth[:, axis]) ** 2)))
        rows.append(f"{'xyz'[axis]} {rmse:.4f} ({r.chosen})")
    print(f"checksum {h.hexdigest()[:16]}; the hour's RMSE by axis: " + ", ".join(rows))


if __name__ == "__main__":
    main()
