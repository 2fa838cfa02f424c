"""The composed Hammerstein model (Section 2.3): forward static network, then the linear block G(s).

The static block runs at the model rate in free run (its own previous output fed
back), and its output drives the second-order linear block, discretised exactly
with a first-order hold at the same sample time.  Both the static block's output
and the composed output are returned, so the effect of G(s) is visible.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..data import atomic_write
from ..metrics import mse, nrmse
from .bpnet import BPNetwork
from .features import forward_features, free_run
from .linear_block import SecondOrder


def segment_starts(test_ids: np.ndarray) -> np.ndarray:
    """Index of the first sample of every test in a long-format column of test ids."""
    ids = np.asarray(test_ids)
    return np.flatnonzero(np.concatenate([[True], ids[1:] != ids[:-1]]))


def sample_time(frame: pd.DataFrame) -> float:
    """The (uniform) sample time of a long-format frame [s]; raises if the tests disagree."""
    dts = frame.groupby("test_id", sort=False)["time_s"].apply(lambda t: float(np.median(np.diff(t.to_numpy()))))
    if dts.empty or not np.allclose(dts, dts.iloc[0], rtol=1e-6):
        raise ValueError(f"tests have different sample times: {sorted(set(np.round(dts, 9)))}")
    return float(dts.iloc[0])


@dataclass(frozen=True)
class HammersteinResponse:
    """Free-run output of the Hammerstein model on a long-format frame.

    Attributes
    ----------
    test_id : numpy.ndarray
        Test of each sample.
    time_s : numpy.ndarray
        Time since the start of the test [s].
    static_N : numpy.ndarray
        Output of the static block [N].
    force_N : numpy.ndarray
        Output of the linear block, the model's damping force [N].
    """

    test_id: np.ndarray
    time_s: np.ndarray
    static_N: np.ndarray
    force_N: np.ndarray


@dataclass(frozen=True, eq=False)
class HammersteinModel:
    """Static BP network followed by a second-order linear block."""

    static: BPNetwork
    linear: SecondOrder

    def simulate(self, frame: pd.DataFrame) -> HammersteinResponse:
        """Free run on every test of ``frame`` (inputs ``current_cmd_A``, ``displacement_m``,
        ``velocity_m_s``; each test starts from its first measured ``force_N``, with the linear
        block at its steady state)."""
        static = free_run(self.static, frame)
        ids = frame["test_id"].to_numpy()
        force = self.linear.response(static, sample_time(frame), segment_starts(ids))
        return HammersteinResponse(ids, frame["time_s"].to_numpy(dtype=float), static, force)

    def one_step(self, frame: pd.DataFrame) -> np.ndarray:
        """One step ahead [N]: the static block on the measured previous force (series-parallel, as the
        network is trained), its output through the linear block from steady state, on every test."""
        ids = frame["test_id"].to_numpy()
        static = self.static.predict(forward_features(frame))
        return self.linear.response(static, sample_time(frame), segment_starts(ids))


def save_linear_block(block: SecondOrder, path: str | os.PathLike, metadata: dict | None = None) -> Path:
    """Write the linear block as JSON: ``wn`` [rad/s], ``zeta`` [-], DC gain [-], and metadata."""
    doc = {"linear_block": asdict(block), **(metadata or {})}
    with atomic_write(path) as tmp:
        Path(tmp).write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    return Path(path)


def load_linear_block(path: str | os.PathLike) -> SecondOrder:
    """Read a linear block written by :func:`save_linear_block`.

    Raises
    ------
    ValueError
        Naming the file, and the key where there is one, when the file is not JSON, lacks a key of
        the block, or holds a coefficient that is not a finite positive number (a stable lag with a
        positive gain).
    """
    try:
        doc = json.loads(Path(path).read_bytes())
    except (OSError, ValueError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise ValueError(f"{path}: not a linear-block file ({exc})") from exc
    block = doc.get("linear_block") if isinstance(doc, dict) else None
    if not isinstance(block, dict):
        raise ValueError(f"{path}: not a linear-block file (no key linear_block)")
    values = {}
    for key in ("natural_frequency_rad_s", "damping_ratio", "dc_gain"):
        if key not in block:
            raise ValueError(f"{path}: not a linear-block file (key linear_block.{key} missing)")
        value = block[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < math.inf:
            raise ValueError(
                f"{path}: key linear_block.{key}: {value!r} is not a finite positive number (the linear block "
                "is a stable second-order lag with a positive gain)"
            )
        values[key] = float(value)
    return SecondOrder(**values)


def peak_speed_tests(frame: pd.DataFrame, peak_speed_m_s: float, rtol: float = 0.03) -> pd.DataFrame:
    """The sinusoidal tests whose peak piston speed ``2 pi f A`` is within ``rtol`` of ``peak_speed_m_s``."""
    speed = 2 * np.pi * frame["frequency_Hz"] * frame["amplitude_m"]
    sel = frame[np.isclose(speed, peak_speed_m_s, rtol=rtol)]
    if sel.empty:
        raise ValueError(f"no sinusoidal test at a peak speed of {peak_speed_m_s} m/s")
    return sel.reset_index(drop=True)


def validation_errors(frame: pd.DataFrame, response: HammersteinResponse, one_step: np.ndarray) -> pd.DataFrame:
    """Errors of the Hammerstein model in free run and one step ahead (``one_step`` [N], e.g.
    :meth:`HammersteinModel.one_step`), one row per test.

    Columns: ``test_id``, ``current_A``; in free run ``max_error_kN`` [kN], ``mse_kN2`` [kN^2], ``nrmse``
    (RMS error over RMS force, dimensionless) and the same NRMSE of the static block alone,
    ``nrmse_static``; one step ahead ``max_error_kN_one_step``, ``mse_kN2_one_step``, ``nrmse_one_step``.
    """
    y = frame["force_N"].to_numpy(dtype=float)
    rows = []
    for test_id, idx in frame.groupby("test_id", sort=False).indices.items():
        f, s, o = response.force_N[idx], response.static_N[idx], one_step[idx]
        rows.append({
            "test_id": test_id, "current_A": float(frame["current_level_A"].iloc[idx[0]]),
            "max_error_kN": float(np.max(np.abs(f - y[idx]))) * 1e-3, "mse_kN2": mse(f, y[idx]) * 1e-6,
            "nrmse": nrmse(f, y[idx]), "nrmse_static": nrmse(s, y[idx]),
            "max_error_kN_one_step": float(np.max(np.abs(o - y[idx]))) * 1e-3,
            "mse_kN2_one_step": mse(o, y[idx]) * 1e-6, "nrmse_one_step": nrmse(o, y[idx]),
        })  # fmt: skip
    return pd.DataFrame(rows)


__all__ = [
    "HammersteinModel",
    "HammersteinResponse",
    "load_linear_block",
    "peak_speed_tests",
    "sample_time",
    "save_linear_block",
    "segment_starts",
    "validation_errors",
]


def hammerstein_nrmse(model, frame: pd.DataFrame) -> pd.DataFrame:
    """One-step and free-run NRMSE (dimensionless) of a Hammerstein model on every test of ``frame``.

    One step: the network on the measured previous force, then the linear block; free run: the
    network on its own previous output, then the linear block.  Column ``file`` is ``{test_id}.txt``.
    """
    one = model.one_step(frame)
    free = model.simulate(frame).force_N
    y = frame["force_N"].to_numpy()
    rows = [{"file": f"{tid}.txt", "nrmse_hammerstein_one_step": nrmse(one[idx], y[idx]),
             "nrmse_hammerstein_free_run": nrmse(free[idx], y[idx])}
            for tid, idx in frame.groupby("test_id", sort=False).indices.items()]  # fmt: skip
    return pd.DataFrame(rows)
