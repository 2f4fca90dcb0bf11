"""Timing for the benchmarks (`ocsbench bench` and its device and API parts)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    """The median wall time of `fn()` over `repeat` calls, in ms, after one warm-up."""
    fn()  # warm caches and imports
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    return 1e3 * statistics.median(samples)
