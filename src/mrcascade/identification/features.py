"""Model inputs built from a data set, the contiguous train/validation/test split, and free-run simulation.

The forward static block of the paper takes four inputs per sample:
current [A], piston displacement [m], piston velocity [m/s] and the damping
force at the previous sample [N].  "Previous force" is the measured one when
the network is trained or scored one step ahead (series-parallel), and the
network's own previous output in free run (parallel), which is how the model
is used in simulation and the error it is judged by.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit, prange

from ..data import DamperData

FORWARD_INPUTS = ("current_cmd_A", "displacement_m", "velocity_m_s", "force_prev_N")
FORWARD_INPUTS_NO_FEEDBACK = FORWARD_INPUTS[:3]
EXOGENOUS = ("current_cmd_A", "displacement_m", "velocity_m_s")


def previous(values: np.ndarray, test_ids: np.ndarray) -> np.ndarray:
    """``values`` delayed by one sample within each test (a test's first sample repeats itself)."""
    out = np.empty_like(values)
    out[1:] = values[:-1]
    first = np.ones(len(values), dtype=bool)
    first[1:] = test_ids[1:] != test_ids[:-1]
    out[first] = values[first]
    return out


def forward_features(frame: pd.DataFrame, feedback: bool = True) -> np.ndarray:
    """Inputs of the forward static block, shape (n, 4), or (n, 3) without the force feedback."""
    X = frame[list(EXOGENOUS)].to_numpy(dtype=float)
    if not feedback:
        return X
    prev = previous(frame["force_N"].to_numpy(dtype=float), frame["test_id"].to_numpy())
    return np.column_stack([X, prev])


PARTS = ("train", "validation", "test")


@dataclass(frozen=True)
class Split:
    """Boolean masks of the training, validation and test rows of a data set, and each row's block index.

    The validation rows are carved from the training part of every block; they early-stop the
    training and select among models.  The test rows are read once, for the final numbers.
    """

    train: np.ndarray
    test: np.ndarray
    block: np.ndarray
    validation: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.validation is None:
            object.__setattr__(self, "validation", np.zeros_like(self.train))
        if (
            (self.train & self.validation).any()
            or (self.train & self.test).any()
            or (self.validation & self.test).any()
        ):
            raise ValueError("the train, validation and test rows must not overlap")

    def mask(self, part: str) -> np.ndarray:
        """Rows of ``part`` (one of :data:`PARTS`)."""
        if part not in PARTS:
            raise ValueError(f"part must be one of {PARTS}, got {part!r}")
        return {"train": self.train, "validation": self.validation, "test": self.test}[part]

    def apply(self, data: DamperData) -> tuple[DamperData, DamperData]:
        f = data.frame
        return (DamperData(f[self.train].reset_index(drop=True), f"{data.source}[train]"),
                DamperData(f[self.test].reset_index(drop=True), f"{data.source}[test]"))  # fmt: skip

    def segments(self, data: DamperData, part: str) -> pd.DataFrame:
        """Rows of ``part`` (one of :data:`PARTS`) with ``test_id`` made unique per contiguous segment
        (``"{test_id}/b{block}"``), so that a free run never crosses the gap between two blocks."""
        mask = self.mask(part)
        f = data.frame[mask].copy()
        f["test_id"] = f["test_id"].astype(str) + "/b" + self.block[mask].astype(str)
        return f.reset_index(drop=True)


def contiguous_split(data: DamperData, train_fraction: float, n_blocks: int, validation_fraction: float = 0.0) -> Split:
    """Split every test into ``n_blocks`` contiguous blocks of equal length; in each block the
    first ``train_fraction`` of the samples are the training part and the rest test; the last
    ``validation_fraction`` of each block's training part is held out for validation.

    A per-sample shuffle would put each test sample between two training
    neighbours one millisecond away; contiguous blocks keep the test samples
    at least a block-fraction away from most training samples.
    """
    if not 0 < train_fraction < 1:
        raise ValueError(f"train_fraction must be in (0, 1), got {train_fraction}")
    if not 0 <= validation_fraction < 1:
        raise ValueError(f"validation_fraction must be in [0, 1), got {validation_fraction}")
    if n_blocks < 1:
        raise ValueError(f"n_blocks must be positive, got {n_blocks}")
    f = data.frame
    train = np.zeros(len(f), dtype=bool)
    validation = np.zeros(len(f), dtype=bool)
    block_of = np.zeros(len(f), dtype=int)
    for _, idx in f.groupby("test_id", sort=False).indices.items():
        for k, block in enumerate(np.array_split(idx, n_blocks)):
            n_fit = round(train_fraction * len(block))
            n_val = round(validation_fraction * n_fit)
            train[block[: n_fit - n_val]] = True
            validation[block[n_fit - n_val : n_fit]] = True
            block_of[block] = k
    return Split(train, ~(train | validation), block_of, validation)


@njit(cache=True)
def _forward(x, W1, b1, w2, b2):
    h = np.tanh(W1 @ x + b1)
    return float(w2 @ h + b2)


@njit(cache=True, parallel=True)
def _free_run(offsets, U, F0, W1, b1, w2, b2, x_lo, x_hi, y_lo, y_hi, out):
    n_tests = offsets.shape[0] - 1
    for j in prange(n_tests):
        a, b = offsets[j], offsets[j + 1]
        prev = F0[j]
        x = np.empty(U.shape[1] + 1)
        for k in range(a, b):
            for c in range(U.shape[1]):
                x[c] = (U[k, c] - x_lo[c]) / (x_hi[c] - x_lo[c])
            x[-1] = (prev - x_lo[-1]) / (x_hi[-1] - x_lo[-1])
            yn = _forward(x, W1, b1, w2, b2)
            prev = y_lo + yn * (y_hi - y_lo)
            out[k] = prev


def free_run(net, frame: pd.DataFrame) -> np.ndarray:
    """Free-run force [N] of a forward network with force feedback, every test from its first
    measured force, each later sample fed the network's own previous output.

    ``net`` has weights ``W1 (q, 4)``, ``b1``, ``w2``, ``b2`` and min-max scalers
    ``input_scaler`` / ``output_scaler`` with ``lower`` and ``upper`` bounds, the
    last input being the previous force.
    """
    ids = frame["test_id"].to_numpy()
    starts = np.flatnonzero(np.concatenate([[True], ids[1:] != ids[:-1]]))
    offsets = np.concatenate([starts, [len(frame)]]).astype(np.int64)
    U = frame[list(EXOGENOUS)].to_numpy(dtype=float)
    F0 = frame["force_N"].to_numpy(dtype=float)[starts]
    out = np.empty(len(frame))
    _free_run(
        offsets, U, F0, np.asarray(net.W1, float), np.asarray(net.b1, float), np.asarray(net.w2, float),
        float(net.b2), np.asarray(net.input_scaler.lower, float), np.asarray(net.input_scaler.upper, float),
        float(np.squeeze(net.output_scaler.lower)), float(np.squeeze(net.output_scaler.upper)), out,
    )  # fmt: skip
    return out
