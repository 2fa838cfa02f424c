"""A recurrent network in torch beside the BP family: a GRU on the exogenous inputs, trained on sequences.

The GRU reads current, displacement and velocity (min-max scaled to [-1, 1]) and no force: its state
carries the damper's memory.  The state of a sequence starts from a learned map of the sequence's first
measured force and inputs (as every free run of the project starts from the first measured force), and a
linear read-out gives the force.  Training: full-batch Adam on windows cut from the training segments (each
window starts from its own first measured force), each window's squared error weighted by its test's inverse
mean square force when asked (as :func:`.narx.loss_weights`), in float64 with the torch thread count fixed
and deterministic algorithms; the free-run error on the validation segments is checked every
``check_every`` epochs and the best network is kept.  A GRU has no one-step mode (it never reads a measured
force after the first sample).  See ``docs/model_structures.md``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from .features import EXOGENOUS
from .narx import loss_weights
from .training import torch_determinism

__all__ = ["GruModel", "GruSettings", "gru_free_run", "train_gru"]


@dataclass(frozen=True)
class GruSettings:
    """``hidden`` state size; ``window`` training window [samples]; ``epochs`` Adam steps, step size
    ``learning_rate`` (cosine decay to zero); ``check_every`` epochs between validation checks; ``seed``."""

    hidden: int = 16
    window: int = 250
    epochs: int = 300
    learning_rate: float = 0.01
    check_every: int = 10
    seed: int = 1

    def __post_init__(self) -> None:
        if min(self.hidden, self.window, self.epochs, self.check_every) < 1 or not self.learning_rate > 0:
            raise ValueError(f"GRU settings need positive sizes, epochs and step size, got {self}")


class _Gru(torch.nn.Module):
    def __init__(self, hidden: int) -> None:
        super().__init__()
        n = len(EXOGENOUS)
        self.start = torch.nn.Linear(n + 1, hidden, dtype=torch.float64)
        self.gru = torch.nn.GRU(n, hidden, batch_first=True, dtype=torch.float64)
        self.out = torch.nn.Linear(hidden, 1, dtype=torch.float64)

    def forward(self, U: torch.Tensor, y0: torch.Tensor) -> torch.Tensor:
        h0 = torch.tanh(self.start(torch.cat([y0[:, None], U[:, 0]], dim=1)))[None]
        h, _ = self.gru(U, h0)
        return self.out(h)[..., 0]


@dataclass(frozen=True, eq=False)
class GruModel:
    """A trained GRU: its parameters (numpy, by torch name), hidden size and the [-1, 1] scaling bounds of
    the exogenous inputs (``lower``, ``upper``, (3,)) and of the force (``force_bounds``)."""

    state: dict
    hidden: int
    lower: np.ndarray
    upper: np.ndarray
    force_bounds: tuple[float, float]

    def module(self) -> _Gru:
        net = _Gru(self.hidden)
        net.load_state_dict({k: torch.from_numpy(v.copy()) for k, v in self.state.items()})
        return net

    def scaled(self, frame: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
        U = frame[list(EXOGENOUS)].to_numpy(dtype=float)
        lo, hi = self.force_bounds
        F = frame["force_N"].to_numpy(dtype=float)
        return 2 * (U - self.lower) / (self.upper - self.lower) - 1, 2 * (F - lo) / (hi - lo) - 1


def _padded(U: np.ndarray, y: np.ndarray, groups: list[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor, np.ndarray]:
    T, B = max(len(g) for g in groups), len(groups)
    Up, yp, mask = np.zeros((B, T, U.shape[1])), np.zeros((B, T)), np.zeros((B, T), dtype=bool)
    for b, g in enumerate(groups):
        Up[b, : len(g)], yp[b, : len(g)], mask[b, : len(g)] = U[g], y[g], True
        Up[b, len(g) :] = U[g[-1]]
    return torch.from_numpy(Up), torch.from_numpy(yp), mask


def gru_free_run(model: GruModel, frame: pd.DataFrame) -> np.ndarray:
    """Free-run force [N] on every test of ``frame`` (each from its first measured force), in row order."""
    U, y = model.scaled(frame)
    groups = list(frame.groupby("test_id", sort=False).indices.values())
    Ut, yt, _ = _padded(U, y, groups)
    with torch.no_grad(), torch_determinism(1):
        pred = model.module()(Ut, yt[:, 0]).numpy()
    out = np.empty(len(frame))
    for b, g in enumerate(groups):
        out[g] = pred[b, : len(g)]
    lo, hi = model.force_bounds
    return lo + (out + 1) * (hi - lo) / 2


def _windows(frame: pd.DataFrame, window: int) -> list[np.ndarray]:
    out = []
    for idx in frame.groupby("test_id", sort=False).indices.values():
        for start in range(0, len(idx), window):
            part = idx[start : start + window]
            if len(part) >= 2:
                out.append(part)
    return out


@dataclass(frozen=True, eq=False)
class GruTraining:
    model: GruModel
    best_epoch: int
    wall_time_s: float


def train_gru(
    train: pd.DataFrame, validation: pd.DataFrame, settings: GruSettings, weighted: bool = False
) -> GruTraining:
    """Train a GRU on the segments of ``train`` (see the module docstring); the network with the lowest
    free-run MSE on ``validation`` among the checks is returned."""
    t0 = time.perf_counter()
    U = train[list(EXOGENOUS)].to_numpy(dtype=float)
    F = train["force_N"].to_numpy(dtype=float)
    model = GruModel({}, settings.hidden, U.min(axis=0), U.max(axis=0), (float(F.min()), float(F.max())))
    Us, ys = model.scaled(train)
    groups = _windows(train, settings.window)
    Ut, yt, mask = _padded(Us, ys, groups)
    seg_w = loss_weights(train) if weighted else np.ones(train["test_id"].nunique())
    per_row = pd.Series(seg_w, index=pd.unique(train["test_id"])).loc[train["test_id"]].to_numpy()
    w = torch.from_numpy(np.array([per_row[g[0]] for g in groups])[:, None] * mask)
    Uv, yv = model.scaled(validation)
    vgroups = list(validation.groupby("test_id", sort=False).indices.values())
    Uvt, yvt, vmask = _padded(Uv, yv, vgroups)
    with torch_determinism(1):
        torch.manual_seed(settings.seed)
        net = _Gru(settings.hidden)
        opt = torch.optim.Adam(net.parameters(), lr=settings.learning_rate)
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, settings.epochs)
        best, best_epoch, best_state = np.inf, 0, None
        for epoch in range(settings.epochs + 1):
            if epoch % settings.check_every == 0 or epoch == settings.epochs:
                with torch.no_grad():
                    e = (net(Uvt, yvt[:, 0]) - yvt).numpy()[vmask]
                val = float(np.mean(e * e))
                if val < best:
                    best, best_epoch = val, epoch
                    best_state = {k: v.detach().numpy().copy() for k, v in net.state_dict().items()}
            if epoch == settings.epochs:
                break
            opt.zero_grad()
            loss = torch.sum(w * (net(Ut, yt[:, 0]) - yt) ** 2) / torch.sum(w)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
            opt.step()
            sched.step()
    final = GruModel(best_state, settings.hidden, model.lower, model.upper, model.force_bounds)
    return GruTraining(final, best_epoch, time.perf_counter() - t0)
