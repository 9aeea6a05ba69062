"""Rust extension of iemd: use the functions of the ``iemd`` package instead."""

import numpy as np
from numpy.typing import NDArray

__all__ = ["__version__", "decompose", "decompose_axes", "default_config_json"]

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
