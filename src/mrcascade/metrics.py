"""Error metrics: pure functions of (prediction, reference), units stated per function."""

from __future__ import annotations

import numpy as np


def _pair(prediction, reference) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(prediction, dtype=float)
    r = np.asarray(reference, dtype=float)
    if p.shape != r.shape:
        raise ValueError(f"prediction shape {p.shape} differs from reference shape {r.shape}")
    if p.size == 0:
        raise ValueError("empty series")
    return p, r


def rms(x) -> float:
    """Root mean square, in the unit of ``x``."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x**2)))


def nrmse(prediction, reference) -> float:
    """RMS(prediction - reference) / RMS(reference), dimensionless."""
    p, r = _pair(prediction, reference)
    return rms(p - r) / rms(r)


def mse(prediction, reference) -> float:
    """Mean squared error, in the unit of the inputs squared."""
    p, r = _pair(prediction, reference)
    return float(np.mean((p - r) ** 2))


def max_abs_error(prediction, reference) -> float:
    """Largest absolute error, in the unit of the inputs."""
    p, r = _pair(prediction, reference)
    return float(np.max(np.abs(p - r)))
