"""Free-run (parallel, output-error) training of the forward network with force feedback.

A network trained one step ahead (series-parallel: the measured previous
force as input) predicts the next sample almost perfectly, since the force
barely changes in a millisecond, and can still drift without bound when it is
fed its own output.  The model is used in free run, so it is trained in free
run here: Levenberg-Marquardt on the residual of the simulated trajectories,
with the exact Jacobian from the forward sensitivity recursion

    S_k = d y_k / d theta = D_k + g_k S_{k-1},
    g_k = rho sum_j w2_j (1 - h_j^2) W1[j, prev],

where ``D_k`` is the Jacobian with the previous output held fixed and
``rho`` converts the normalised output into the normalised previous-force
input.  All tests are simulated together (padded to the longest one).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch
from numba import njit

from .bpnet import BPNetwork
from .features import EXOGENOUS
from .lm import LMSettings, levenberg_marquardt
from .training import TrainingResult, torch_determinism


@dataclass(frozen=True, eq=False)
class Trajectories:
    """Tests of a data set side by side, padded to the longest.

    Attributes
    ----------
    U : numpy.ndarray, shape (T, B, 3)
        Exogenous inputs (current [A], displacement [m], velocity [m/s]).
    y : numpy.ndarray, shape (T, B)
        Measured force [N].
    mask : numpy.ndarray of bool, shape (T, B)
        True on real samples, False on padding.
    y0 : numpy.ndarray, shape (B,)
        Force at each test's first sample [N], the first "previous force".
    """

    U: np.ndarray
    y: np.ndarray
    mask: np.ndarray
    y0: np.ndarray

    @classmethod
    def from_frame(cls, frame: pd.DataFrame) -> Trajectories:
        groups = list(frame.groupby("test_id", sort=False).indices.values())
        T, B = max(len(g) for g in groups), len(groups)
        U = np.zeros((T, B, len(EXOGENOUS)))
        y = np.zeros((T, B))
        mask = np.zeros((T, B), dtype=bool)
        Ux = frame[list(EXOGENOUS)].to_numpy(dtype=float)
        F = frame["force_N"].to_numpy(dtype=float)
        for b, idx in enumerate(groups):
            n = len(idx)
            U[:n, b], y[:n, b], mask[:n, b] = Ux[idx], F[idx], True
            U[n:, b] = Ux[idx[-1]]  # padding repeats the last sample (masked out)
        return cls(U, y, mask, F[[g[0] for g in groups]])

    def flat(self, values: np.ndarray) -> np.ndarray:
        """Real samples of a (T, B, ...) array, test after test (the frame's order)."""
        return np.concatenate([values[self.mask[:, b], b] for b in range(self.mask.shape[1])])


@njit(cache=True)
def _simulate(Un, prev0, mask, rows, W1, b1, w2, b2, rho, kappa, want_jac, y_n, J):
    # Test-major layout (B, T, ...): each trajectory is contiguous in memory.
    B, T, m_ex = Un.shape
    q, m = W1.shape
    p = q * m + 2 * q + 1
    S = np.zeros(p)
    h = np.empty(q)
    dh = np.empty(q)
    x = np.empty(m)
    for b in range(B):
        prev = prev0[b]
        S[:] = 0.0
        for k in range(T):
            if not mask[b, k]:
                y_n[b, k] = 0.0
                continue
            for c in range(m_ex):
                x[c] = Un[b, k, c]
            x[m - 1] = prev
            out = b2
            g = 0.0
            for j in range(q):
                a = b1[j]
                for c in range(m):
                    a += W1[j, c] * x[c]
                h[j] = math.tanh(a)
                out += w2[j] * h[j]
                dh[j] = w2[j] * (1.0 - h[j] * h[j])
                g += dh[j] * W1[j, m - 1]
            y_n[b, k] = out
            if want_jac:
                g *= rho
                # S_k = D_k + g S_{k-1}; parameter order: W1 (row-major), b1, w2, b2
                for j in range(q):
                    for c in range(m):
                        i = j * m + c
                        S[i] = dh[j] * x[c] + g * S[i]
                    i = q * m + j
                    S[i] = dh[j] + g * S[i]
                    i = q * m + q + j
                    S[i] = h[j] + g * S[i]
                S[p - 1] = 1.0 + g * S[p - 1]
                J[rows[b, k], :] = S
            prev = rho * out + kappa


def _jacobian_rows(mask: np.ndarray) -> np.ndarray:
    """Row of each real sample in the compact Jacobian (``mask``'s row-major order), -1 on padding;
    returned test-major, shape (B, T), as the kernel reads it."""
    return np.ascontiguousarray(np.where(mask, np.cumsum(mask.ravel()).reshape(mask.shape) - 1, -1).T)


def _run(net: BPNetwork, traj: Trajectories, theta, J: np.ndarray | None, rows: np.ndarray | None) -> np.ndarray:
    """Free-run normalised output ``(T, B)``; with ``J`` (shape (n_real, p)) its sensitivities are
    written into ``J``, one row per real sample in the order of ``traj.mask[traj.mask]``."""
    net = net if theta is None else net.with_parameters(theta)
    lo_in, hi_in = net.input_scaler.lower, net.input_scaler.upper
    lo_out, hi_out = float(net.output_scaler.lower[0]), float(net.output_scaler.upper[0])
    rho = (hi_out - lo_out) / (hi_in[-1] - lo_in[-1])
    kappa = (lo_out - lo_in[-1]) / (hi_in[-1] - lo_in[-1])
    Un = np.ascontiguousarray(((traj.U - lo_in[:-1]) / (hi_in[:-1] - lo_in[:-1])).transpose(1, 0, 2))
    prev0 = (traj.y0 - lo_in[-1]) / (hi_in[-1] - lo_in[-1])
    y_n = np.empty(traj.mask.shape[::-1])
    want = J is not None
    _simulate(Un, prev0, np.ascontiguousarray(traj.mask.T), rows if want else np.empty((1, 1), dtype=np.int64),
              np.ascontiguousarray(net.W1), net.b1, net.w2, float(net.b2), rho, kappa, want, y_n,
              J if want else np.empty((1, 1)))  # fmt: skip
    return y_n.T


def simulate(net: BPNetwork, traj: Trajectories, theta: np.ndarray | None = None, jacobian: bool = False):
    """Free-run normalised output ``(T, B)`` of ``net`` (or of its parameters ``theta``), and with
    ``jacobian`` its sensitivities ``(T, B, p)`` to the flat parameters (zero on padding)."""
    if not jacobian:
        return _run(net, traj, theta, None, None)
    p = net.n_parameters
    compact = np.empty((int(traj.mask.sum()), p))
    y_n = _run(net, traj, theta, compact, _jacobian_rows(traj.mask))
    J = np.zeros((*traj.mask.shape, p))
    J[traj.mask] = compact
    return y_n, J


def free_run_mse(net: BPNetwork, traj: Trajectories) -> float:
    """Free-run MSE in the network's normalised output units (dimensionless)."""
    y_n = simulate(net, traj)
    target = net.output_scaler.transform(traj.y.reshape(-1)).reshape(traj.y.shape)
    e = (y_n - target)[traj.mask]
    return float(np.mean(e * e))


def train_free_run(
    start: BPNetwork, train: Trajectories, settings: LMSettings, val: Trajectories | None = None
) -> TrainingResult:
    """Levenberg-Marquardt on the free-run residual, from ``start`` (e.g. a one-step-trained network).

    The scalers of ``start`` are kept.  With ``val`` the best-validation network
    is returned (free-run validation MSE).  ``train_mse``/``val_mse`` of the
    result are free-run normalised MSEs.
    """
    t0 = time.perf_counter()
    target = start.output_scaler.transform(train.y.reshape(-1)).reshape(train.y.shape)
    mask = train.mask

    def residual(theta: torch.Tensor) -> torch.Tensor:
        y_n = simulate(start, train, theta.numpy())
        return torch.from_numpy((y_n - target)[mask])

    rows = _jacobian_rows(mask)
    J = np.empty((int(mask.sum()), start.n_parameters))  # reused by every epoch

    def jacobian(theta: torch.Tensor) -> torch.Tensor:
        _run(start, train, theta.numpy(), J, rows)
        return torch.from_numpy(J)

    val_loss = None if val is None else (lambda th: free_run_mse(start.with_parameters(th), val))
    with torch_determinism(1):
        run = levenberg_marquardt(
            residual, jacobian, torch.tensor(start.parameter_vector(), dtype=torch.float64), settings, val_loss
        )
    net = start.with_parameters(run.theta)
    return TrainingResult(
        network=net, history=run.history, epochs=run.epochs, best_epoch=run.best_epoch, stop_reason=run.stop_reason,
        wall_time_s=time.perf_counter() - t0, train_mse=free_run_mse(net, train),
        val_mse=None if val is None else free_run_mse(net, val), method="lm-free-run", seed=-1,
        settings={"max_epochs": settings.max_epochs, "max_fail": settings.max_fail},
    )  # fmt: skip


__all__ = ["Trajectories", "free_run_mse", "simulate", "train_free_run"]
