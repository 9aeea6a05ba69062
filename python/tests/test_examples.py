"""The scripts in python/examples run as their docstrings say, headless."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, data_file

EXAMPLES = ROOT / "python" / "examples"


def run_example(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def test_denoise_recording_plots_a_real_recording(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    src = data_file("imucal/example_ferraris_session.csv")
    png = tmp_path / "ferraris.png"
    run = run_example("denoise_recording.py", str(src), "--fs", "102.4", "-o", str(png), cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 20_000  # a figure, not an empty canvas
    # One line per gyro column found (gyr_x, gyr_y, gyr_z), then the file written.
    lines = run.stdout.splitlines()
    assert [ln.split(":")[0] for ln in lines[:3]] == ["gyr_x", "gyr_y", "gyr_z"]
    assert all("10376 samples at 102.4 Hz" in ln for ln in lines[:3])
    assert lines[-1] == f"wrote {png}"


def test_denoise_recording_reads_the_time_column(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    src = data_file("Gait-Tracking/short_walk.csv")
    run = run_example("denoise_recording.py", str(src), "--scheme", "emd", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "short_walk_denoised.png").exists()
    assert "at 398.3 Hz" in run.stdout  # 1 / median step of the Time (s) column


def test_denoise_recording_names_a_missing_column(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    src = data_file("imucal/example_ferraris_session.csv")
    run = run_example("denoise_recording.py", str(src), "--fs", "100", "--columns", "gyro_q", cwd=tmp_path)
    assert run.returncode == 2 and "gyro_q" in run.stderr


def test_scale_out_long_mode_on_a_real_recording(tmp_path: Path) -> None:
    pytest.importorskip("dask.array")
    src = data_file("Fusion/sensor_data.csv")
    run = run_example("scale_out.py", "long", str(src), "--column", "Gyroscope Z (deg/s)", "-o", str(tmp_path),
                      "--chunk-s", "60", "--overlap", "1000", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    y = np.loadtxt(tmp_path / "sensor_data_denoised.csv", skiprows=1)
    assert y.shape == (13514,) and np.all(np.isfinite(y))
