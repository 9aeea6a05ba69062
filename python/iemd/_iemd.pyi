"""Rust extension of iemd: use the functions of the ``iemd`` package instead."""

from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Stream",
    "__version__",
    "allan",
    "ar_fit",
    "candidate_outputs",
    "decompose",
    "decompose_axes",
    "default_config_json",
    "denoise_axes",
    "noise_coefficients_json",
    "parse_noise_json",
    "simulate",
]

__version__: str

def decompose(
    x: NDArray[np.float64], config_json: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """EMD of a 1-D float64 array; config_json is the JSON of an iemd Config.

    Returns (imfs of shape (n_imfs, N), residue of shape (N,)).
    """

def decompose_axes(
    x: NDArray[np.float64], config_json: str
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """EMD of each row of a (n_axes, N) float64 array, rows in parallel."""

def default_config_json() -> str:
    """The default iemd Config as JSON."""

def allan(
    x: NDArray[np.float64], fs: float, taus: str, samples: list[int] | None = None
) -> dict[str, Any]:
    """Overlapping Allan deviation of each row of a (n_axes, N) float64 array.

    Returns tau, m, n_terms, edf of shape (n_taus,) and adev, ci_low, ci_high of
    shape (n_axes, n_taus), and confidence.
    """

def noise_coefficients_json(
    x: NDArray[np.float64], fs: float, taus: str, samples: list[int] | None = None
) -> str:
    """IEEE 952 coefficients and slope readings per row, as JSON (null = not identified)."""

def simulate(
    profile_json: str, preset: str, duration: float, fs: float | None, seed: int, axes: int
) -> dict[str, Any]:
    """A seeded simulation; arrays with axes in columns."""


def denoise_axes(
    x: NDArray[np.float64], fs: float, config_json: str, keep_imfs: bool = True
) -> list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], str]]:
    """Denoise each row of a (n_axes, N) float64 array at fs Hz, rows in parallel.

    Returns per row (denoised, imfs, residue, report_json); with keep_imfs
    False the IMFs and residue are empty.
    """

def ar_fit(x: NDArray[np.float64], order: int, method: str) -> tuple[list[float], float]:
    """AR(order) fit (mean removed): (phi, sigma2), x_t = sum phi_i x_(t-i) + a_t."""

def parse_noise_json(text: str) -> str:
    """Parses and validates a noise model (JSON text); returns the per-axis models as JSON."""

def candidate_outputs(
    x: NDArray[np.float64], fs: float, config_json: str
) -> list[tuple[str, NDArray[np.float64]]]:
    """Every iemd candidate applied to the whole of x (benchmarks, diagnosis): (name, output)."""

@final
class Stream:
    """The streaming denoiser (iemd_core::stream); use iemd.Stream.

    config_json is the JSON of an iemd Config (its stream section,
    denoise.ar_max_order and denoise.noise).
    """

    def __new__(cls, axes: int, fs: float, config_json: str) -> Stream: ...
    def push(self, block_in: NDArray[np.float64]) -> NDArray[np.float64]:
        """Pushes a (rows, axes) float64 block; returns the rows now ready, (k, axes)."""
    def finish(self) -> NDArray[np.float64]:
        """Ends the stream: the last min(lag, pushed) rows, (k, axes)."""
    def models(self) -> list[dict[str, Any] | None]:
        """Per axis, the model in use (phi, sigma2, r, mean) or None."""
    @property
    def axes(self) -> int: ...
    @property
    def fs(self) -> float: ...
    @property
    def lag(self) -> int:
        """The lag in samples."""
    @property
    def pushed(self) -> int: ...
    @property
    def refits(self) -> list[int]: ...
