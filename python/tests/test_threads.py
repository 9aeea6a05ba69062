"""Threads: every long call releases the GIL, and calls from parallel threads
give the same bits as serial calls. (How much faster two threads are is a
benchmark: benches/python_threads.py.)"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest

import iemd

RNG = np.random.default_rng(11)
LONG = RNG.normal(0.0, 1.0, 4_000_000)

# Calls that take a few tenths of a second or more on a 2-core machine.
LONG_CALLS: dict[str, Callable[[], Any]] = {
    "denoise": lambda: iemd.denoise(LONG[:60_000], fs=100.0),
    "iemd": lambda: iemd.iemd(LONG[:120_000], fs=100.0),
    "decompose": lambda: iemd.decompose(LONG[:1_000_000]),
    "decompose_axes": lambda: iemd.decompose_axes(LONG[:2_000_000].reshape(-1, 2)),
    "allan": lambda: iemd.allan(LONG, fs=100.0, taus=200),
    "noise_coefficients": lambda: iemd.noise_coefficients(LONG, fs=100.0, taus=200),
    "ar_fit": lambda: iemd.ar_fit(LONG, 20),
    "simulate": lambda: iemd.simulate("vehicle", duration=3600.0, fs=100.0),
}


@pytest.mark.parametrize("name", list(LONG_CALLS))
def test_the_gil_is_released_while_rust_works(name: str) -> None:
    """While one thread is in the call, the main thread keeps running Python.

    Were the GIL held across the Rust work, the main thread would stall for
    the whole call: its longest pause would be about the call's duration."""
    call = LONG_CALLS[name]
    call()  # warm-up (caches, first-touch allocation)
    spent: list[float] = []

    def worker() -> None:
        t0 = time.perf_counter()
        call()
        spent.append(time.perf_counter() - t0)

    th = threading.Thread(target=worker)
    last = time.perf_counter()
    longest = 0.0
    th.start()
    while th.is_alive():
        now = time.perf_counter()
        longest = max(longest, now - last)
        last = now
    th.join()
    duration = spent[0]
    assert duration > 0.05, f"{name} took only {duration:.3f} s: too short to tell"
    assert longest < 0.5 * duration, f"main thread stalled {longest:.3f} s of a {duration:.3f} s call"


SMALL = RNG.normal(0.0, 1.0, (6000, 3)) + np.sin(np.arange(6000) / 40.0)[:, None]

SMALL_CALLS: dict[str, Callable[[], Any]] = {
    "denoise": lambda: iemd.denoise(SMALL, fs=100.0),
    "iemd": lambda: iemd.iemd(SMALL[:, 1], fs=100.0).denoised,
    "decompose": lambda: iemd.decompose(SMALL[:, 0]),
    "allan": lambda: iemd.allan(SMALL, fs=100.0)["adev"],
    "noise_coefficients": lambda: iemd.noise_coefficients(SMALL[:, 2])["c"],
    "ar_fit": lambda: iemd.ar_fit(SMALL[:, 0], 4),
}


def same(a: Any, b: Any) -> None:
    if isinstance(a, tuple):
        for u, v in zip(a, b):
            same(u, v)
    else:
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", list(SMALL_CALLS))
def test_parallel_threads_give_identical_results(name: str) -> None:
    call = SMALL_CALLS[name]
    want = call()
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda _: call(), range(8)))
    for g in got:
        same(g, want)
