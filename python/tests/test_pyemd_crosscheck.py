"""Cross-check of iemd's EMD against PyEMD (PyPI ``EMD-signal`` 1.10.0).

Matching settings: ``EMD(spline_kind="cubic", nbsym=2)`` (cubic-spline
envelopes, two extrema mirrored at each end, as iemd's default), and the same
stop rule on both sides.

What was found, and why the two do not agree exactly under the S-number rule:

* With a fixed number of siftings (PyEMD ``FIXE=k``, iemd
  ``stop={"rule": "fixed", "siftings": k}``) the two decompositions agree to
  rounding: the same number of IMFs and every IMF equal to about 1e-15 of the
  signal's amplitude on the three signals below. Extrema detection, the
  not-a-knot spline envelopes and Rilling's end mirroring are therefore the
  same; the differences below come from the stop rules alone.
* PyEMD's ``FIXE_H=k`` is not quite Huang's S-number: it stops after k
  consecutive siftings (not counting the first) in which |#extrema - #zero
  crossings| <= 1, without asking that the two counts stay unchanged, and it
  counts on the proto-IMF after the subtraction. iemd's ``s_number`` rule
  (Huang et al. 2003, as libeemd) also asks that both counts be unchanged for
  S consecutive siftings. iemd therefore sifts as long or longer; IMF_1 still
  correlates >= 0.99, later IMFs drift apart more on noise (IMF_2 about 0.93
  at S = 4), and the IMF count differs by at most one at S = 4 and 5 (the
  library's default S is 4). At S = 3 the chirp gives 11 IMFs in iemd and 9
  in PyEMD: the laxer PyEMD rule leaves more of the chirp in early IMFs.
* PyEMD also ends the decomposition when the residue's range falls below
  ``range_thr`` (0.001) or its summed absolute value below
  ``total_power_thr`` (0.005), absolute thresholds in the signal's unit;
  iemd stops only on the residue's extrema (fewer than three) or
  ``max_imfs``. On small-amplitude signals PyEMD can thus return fewer IMFs.
  The signals here are of unit amplitude, where these thresholds do not act.
* ``EMD.emd()`` appends the residue as a last row when it is not near zero;
  ``get_imfs_and_residue()`` separates them and is used here.
* PyEMD's sifting cap is ``MAX_ITERATION`` = 1000 (iemd: ``max_siftings``
  50); the cap is set to 1000 on both sides.
"""

from __future__ import annotations

import numpy as np
import pytest

import iemd

PyEMD = pytest.importorskip("PyEMD")

FS = 100.0


def signals() -> dict[str, np.ndarray]:
    t = np.arange(6000) / FS
    rng = np.random.default_rng(3)
    return {
        "two_tones": np.sin(2 * np.pi * 5 * t) + 0.5 * np.sin(2 * np.pi * 0.5 * t),
        "chirp_noise": np.sin(2 * np.pi * (0.2 * t + 0.1 * t**2)) + 0.1 * rng.standard_normal(t.size),
        "noise": rng.standard_normal(t.size),
    }


def pyemd(x: np.ndarray, **kw: int) -> np.ndarray:
    e = PyEMD.EMD(spline_kind="cubic", nbsym=2, MAX_ITERATION=1000, **kw)
    e.emd(x)
    imfs, _ = e.get_imfs_and_residue()
    return np.asarray(imfs)


@pytest.mark.parametrize("name", list(signals()))
@pytest.mark.parametrize("s", [4, 5])
def test_s_number_rule_against_fixe_h(name: str, s: int) -> None:
    x = signals()[name]
    ref = pyemd(x, FIXE_H=s)
    imfs, _ = iemd.decompose(x, stop={"rule": "s_number", "s": s}, max_siftings=1000)
    assert abs(imfs.shape[0] - ref.shape[0]) <= 1, (imfs.shape[0], ref.shape[0])
    corr = np.corrcoef(imfs[0], ref[0])[0, 1]
    assert corr >= 0.99, f"IMF_1 correlation {corr:.4f}"


@pytest.mark.parametrize("name", list(signals()))
def test_fixed_siftings_agree_to_rounding(name: str) -> None:
    x = signals()[name]
    ref = pyemd(x, FIXE=10)
    imfs, _ = iemd.decompose(x, stop={"rule": "fixed", "siftings": 10}, max_siftings=1000)
    assert imfs.shape == ref.shape
    np.testing.assert_allclose(imfs, ref, rtol=0, atol=1e-9 * np.max(np.abs(x)))


# The default stop rule, Cauchy's SD at 0.2 (sum (h_prev - h)^2 / sum h_prev^2 <
# 0.2), is the same metric as the `emd` package's ``stop_method="sd"``
# (``emd.sift.stop_imf_sd``; emd 0.8.1 pinned). The envelopes are not the same
# (emd pads and interpolates its own way), so the IMFs agree only where the
# scales separate cleanly. Measured on the three signals: IMF counts 3/4, 7/7,
# 8/8; IMF_1 correlation 1.000 (two tones), 0.916 (chirp in noise), 0.985
# (noise); both reconstruct the signal to 1e-15.
@pytest.mark.parametrize("name", list(signals()))
def test_cauchy_rule_against_emd_sd_rule(name: str) -> None:
    emd = pytest.importorskip("emd")
    import warnings

    x = signals()[name]
    imfs, residue = iemd.decompose(x, stop={"rule": "cauchy", "sd": 0.2})
    with warnings.catch_warnings():
        # emd 0.8 warns about its own use of np.log10(where=...).
        warnings.simplefilter("ignore", UserWarning)
        ref = emd.sift.sift(x, imf_opts={"stop_method": "sd", "sd_thresh": 0.2}).T
    assert abs(imfs.shape[0] - ref.shape[0]) <= 1, (imfs.shape[0], ref.shape[0])
    np.testing.assert_allclose(imfs.sum(axis=0) + residue, x, rtol=0, atol=1e-12)
    corr = np.corrcoef(imfs[0], ref[0])[0, 1]
    assert corr >= 0.9, f"IMF_1 correlation {corr:.4f}"
