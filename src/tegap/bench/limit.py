"""The limit: one LAPACK banded LU + solve (`dgbsv`) of tegap's Newton-system size and bandwidth.

A Newton iteration of any implicit integrator on the gap system needs at least one solve with the banded
iteration matrix; `dgbsv` (factor + solve, no Python in the loop) is the cost floor per iteration when the
matrix is refactored every time. Multiplying by tegap's Newton iterations gives the run's floor.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from scipy.linalg.lapack import dgbsv


def banded_system(n: int, kl: int, ku: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A diagonally dominant random band matrix in LAPACK's `dgbsv` storage (2kl+ku+1, n) and a rhs."""
    rng = np.random.default_rng(seed)
    ab = np.zeros((2 * kl + ku + 1, n), order="F")
    ab[kl:, :] = rng.uniform(-1.0, 1.0, size=(kl + ku + 1, n))
    ab[kl + ku, :] = 2.0 * (kl + ku + 1)  # main diagonal dominates: no pivoting surprises
    return ab, rng.uniform(-1.0, 1.0, size=n)


def time_dgbsv(n: int, kl: int, ku: int, repeats: int = 7) -> float:
    """Median wall time (s) of one `dgbsv` (banded LU with partial pivoting + one solve)."""
    return statistics.median(dgbsv_times(n, kl, ku, repeats))


def dgbsv_times(n: int, kl: int, ku: int, repeats: int = 7) -> list[float]:
    """Wall times (s) of `repeats` calls of `dgbsv` on the same system (fresh copies each)."""
    ab0, b0 = banded_system(n, kl, ku)
    times = []
    for _ in range(max(1, repeats)):
        ab = ab0.copy(order="F")
        b = b0.copy()
        t0 = time.perf_counter()
        _, _, _, info = dgbsv(kl, ku, ab, b, overwrite_ab=1, overwrite_b=1)
        times.append(time.perf_counter() - t0)
        if info != 0:
            raise RuntimeError(f"dgbsv info = {info}")
    return times
