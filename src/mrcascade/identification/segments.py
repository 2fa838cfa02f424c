"""Per-sample arrays of long-format data, the tests in contiguous runs of rows, as the networks' loops take them.

Where each test starts (:func:`segment_offsets`), checked float64 columns, values given per test,
checked ``(low, high)`` ranges and a compiled :func:`clip`: the shared input checks of the inverse
network's free run (:mod:`.inverse`) and of the force tracking (:mod:`.inverse_tracking`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["checked_column", "checked_range", "clip", "per_test", "segment_offsets"]


def segment_offsets(test_ids) -> np.ndarray:
    """Start of every run of equal consecutive ``test_ids`` and the total length, int64 (n_tests + 1,)."""
    ids = np.asarray(test_ids)
    if ids.ndim != 1 or ids.size == 0:
        raise ValueError(f"expected a non-empty 1-D array of test ids, got shape {ids.shape}")
    starts = np.flatnonzero(np.concatenate([[True], ids[1:] != ids[:-1]]))
    return np.concatenate([starts, [ids.size]]).astype(np.int64)


def checked_range(pair, what: str) -> tuple[float, float]:
    """``(low, high)`` as floats; ``ValueError`` naming ``what`` unless both are finite with ``high >= low``."""
    lo, hi = (float(v) for v in pair)
    if not (math.isfinite(lo) and math.isfinite(hi) and hi >= lo):
        raise ValueError(f"{what} must be a finite (low, high) pair with high >= low, got {pair!r}")
    return lo, hi


def per_test(value, n_tests: int, what: str) -> np.ndarray:
    """``value`` once per test, shape (n_tests,): a scalar repeated, or an array of that shape (copied)."""
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        return np.full(n_tests, float(a))
    if a.shape != (n_tests,):
        raise ValueError(f"{what}: expected a scalar or one value per test ({n_tests}), got shape {a.shape}")
    return a.copy()


def checked_column(values, n: int, what: str) -> np.ndarray:
    """A float64 copy of ``values`` of shape (n,); ``ValueError`` naming ``what`` for another shape, NaN or inf."""
    a = np.array(values, dtype=np.float64)  # a copy: the caller's array is never frozen or aliased
    if a.shape != (n,):
        raise ValueError(f"{what}: expected shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} contains NaN or inf")
    return a


@njit(cache=True)
def clip(value, lo, hi):
    """``value`` limited to ``[lo, hi]``."""
    return min(max(value, lo), hi)
