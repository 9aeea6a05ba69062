"""Many files and one long record, as python/examples/scale_out.py runs them:
concurrent.futures threads and processes, dask.bag, dask.array.map_overlap."""

from __future__ import annotations

import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import iemd
from conftest import ROOT

sys.path.insert(0, str(ROOT / "python" / "examples"))
import scale_out  # noqa: E402

HEADER = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)"


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Four small 3-axis logs (simulated swings and a static one, 100 Hz)."""
    d = tmp_path_factory.mktemp("logs")
    paths = []
    for i, profile in enumerate(["swing", "static", "swing", "rotation"]):
        s = iemd.simulate(profile, duration=40.0, fs=100.0, seed=i + 1, axes=3)
        p = d / f"log{i}.csv"
        np.savetxt(p, np.column_stack([s["time"], s["gyro"]]), delimiter=",", header=HEADER,
                   comments="", fmt="%.17g")
        paths.append(p)
    return paths


def outputs(results: list[dict]) -> list[np.ndarray]:
    return [np.loadtxt(r["output"], delimiter=",", skiprows=1) for r in results]


@pytest.fixture(scope="module")
def serial(logs: list[Path], tmp_path_factory: pytest.TempPathFactory) -> list[np.ndarray]:
    out = tmp_path_factory.mktemp("serial")
    res = [scale_out.denoise_file(p, out) for p in logs]
    return outputs(res)


def test_denoise_file_writes_time_and_denoised_axes(logs: list[Path], serial: list[np.ndarray]) -> None:
    table = np.loadtxt(logs[0], delimiter=",", skiprows=1)
    assert serial[0].shape == table.shape
    np.testing.assert_array_equal(serial[0][:, 0], table[:, 0])
    np.testing.assert_array_equal(serial[0][:, 1:], iemd.denoise(table[:, 1:], fs=100.0))


def test_thread_pool_gives_the_serial_result(logs, serial, tmp_path) -> None:  # type: ignore[no-untyped-def]
    with ThreadPoolExecutor(2) as ex:
        got = outputs(scale_out.with_executor(ex, logs, tmp_path))
    for a, b in zip(got, serial):
        np.testing.assert_array_equal(a, b)


def test_process_pool_gives_the_serial_result(logs, serial, tmp_path) -> None:  # type: ignore[no-untyped-def]
    # spawn: each worker imports iemd afresh, as on another machine.
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        got = outputs(scale_out.with_executor(ex, logs, tmp_path))
    for a, b in zip(got, serial):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("scheduler", ["threads", "processes"])
def test_dask_bag_gives_the_serial_result(logs, serial, tmp_path, scheduler) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("dask.bag")
    got = outputs(scale_out.with_dask_bag(logs, tmp_path, scheduler=scheduler))
    for a, b in zip(got, serial):
        np.testing.assert_array_equal(a, b)


def test_command_line_of_the_example(logs: list[Path], serial: list[np.ndarray], tmp_path: Path) -> None:
    assert scale_out.main(["threads", *map(str, logs), "-o", str(tmp_path), "--workers", "2"]) == 0
    for p, want in zip(logs, serial):
        np.testing.assert_array_equal(np.loadtxt(tmp_path / f"{p.stem}_denoised.csv", delimiter=",", skiprows=1), want)


# --------------------------------------------------------- one long record

FS = 100.0


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


@pytest.fixture(scope="module")
def long_record() -> dict:
    """10 minutes of a 10 deg/s swing with 3dm-10a noise."""
    return iemd.simulate("swing", duration=600.0, fs=FS, seed=1)


def test_map_overlap_of_one_chunk_is_the_single_call(long_record: dict) -> None:
    pytest.importorskip("dask.array")
    x = long_record["gyro"][:, 0]
    np.testing.assert_array_equal(scale_out.denoise_long(x, FS, chunk_s=600.0, scheme="emd"),
                                  iemd.denoise(x, fs=FS, scheme="emd"))


def test_overlap_hides_the_emd_end_effects() -> None:
    """Scheme emd on 2 chunks of 10 minutes: wherever a chunk drops the same
    leading IMFs as the single call, the overlap leaves nothing of the chunk
    ends: the results agree to rounding (measured 6e-15 relative to the
    removed RMS at 1,000 and 2,000 samples of overlap, 0.45 without)."""
    pytest.importorskip("dask.array")
    x = iemd.simulate("swing", duration=1200.0, fs=FS, seed=2)["gyro"][:, 0]
    single = iemd.iemd(x, fs=FS, scheme="emd")
    chunked = scale_out.denoise_long(x, FS, chunk_s=600.0, overlap=scale_out.OVERLAP, scheme="emd")
    removed = rms(x - single.denoised)
    n, c, d = x.size, 60_000, scale_out.OVERLAP

    def dropped(r: iemd.IemdResult) -> int:
        return next((i for i, k in enumerate(r.classes) if k != "noise"), len(r.classes))

    agreeing = 0
    for start in range(0, n, c):
        seen = iemd.iemd(x[max(start - d, 0):min(start + c + d, n)], fs=FS, scheme="emd")
        if dropped(seen) == dropped(single):
            agreeing += 1
            part = slice(start, start + c)
            assert rms(chunked[part] - single.denoised[part]) < 1e-9 * removed
    assert agreeing >= 1, "no chunk made the single call's decision: nothing was compared"


# Tolerance on the RMS difference between map_overlap and the single call,
# over the samples more than one overlap from the record's ends, relative to
# the RMS of what the single call removes. The overlap hides EMD's end effects
# (above); what is left comes from each chunk fitting its own noise and AR
# models and, for the default, choosing its own candidate. Measured with
# 2.5-minute chunks and 2,000 samples of overlap on 10-minute 100 Hz records
# (swing, static, constant rotation; seeds 1-3): 0.036-0.074 for the default,
# 0.012-0.058 for ar; asserted at about twice the largest.
TOLERANCE = {"iemd": 0.15, "ar": 0.15}


@pytest.mark.parametrize("scheme", list(TOLERANCE))
def test_map_overlap_matches_the_single_call_within_the_stated_tolerance(long_record: dict, scheme: str) -> None:
    pytest.importorskip("dask.array")
    x, truth = long_record["gyro"][:, 0], long_record["truth"][:, 0]
    single = iemd.denoise(x, fs=FS, scheme=scheme)
    chunked = scale_out.denoise_long(x, FS, chunk_s=150.0, scheme=scheme)
    assert chunked.shape == x.shape and chunked.dtype == x.dtype
    inner = slice(scale_out.OVERLAP, -scale_out.OVERLAP)
    rel = rms(chunked[inner] - single[inner]) / rms(x - single)
    assert rel < TOLERANCE[scheme], rel
    # And chunking costs little accuracy against the truth (measured 1.03x).
    assert rms(chunked - truth) < 1.3 * rms(single - truth)
