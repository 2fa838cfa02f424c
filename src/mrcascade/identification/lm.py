"""Levenberg-Marquardt on a mean squared residual, as MATLAB's ``trainlm``: settings, history, the solver.

:func:`levenberg_marquardt` takes the residual and its Jacobian as callables (torch, float64), so the
one-step training of :mod:`.training` and the free-run training of :mod:`.free_run_training` share it.
See ``docs/bpnet.md`` for the update, the damping schedule and the stopping rules.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

__all__ = ["LMRun", "LMSettings", "StopReason", "TrainingHistory", "levenberg_marquardt"]

_MU_FLOOR = 1e-20  # trainlm keeps mu from underflowing to zero


class StopReason(enum.StrEnum):
    """Why training stopped."""

    MAX_EPOCHS = "max_epochs"
    GOAL = "goal"
    MIN_GRAD = "min_grad"
    MU_MAX = "mu_max"
    VALIDATION = "validation"


@dataclass(frozen=True)
class LMSettings:
    """Levenberg-Marquardt settings; the defaults are MATLAB ``trainlm``'s.

    Parameters
    ----------
    max_epochs : int
        Maximum number of accepted steps.
    min_grad : float
        Stop when the Euclidean norm of the gradient of the training loss falls below this,
        normalised MSE per unit parameter, dimensionless.
    mu0 : float
        Initial damping, dimensionless (same units as ``J^T J``: normalised output squared).
    mu_dec : float
        Factor (< 1) applied to ``mu`` after an accepted step.
    mu_inc : float
        Factor (> 1) applied to ``mu`` after a rejected step.
    mu_max : float
        Stop when ``mu`` exceeds this, dimensionless.
    max_fail : int
        Stop after this many consecutive epochs without a new best validation loss.
    goal : float
        Stop when the training loss reaches this, normalised MSE, dimensionless.
    """

    max_epochs: int = 1000
    min_grad: float = 1e-7
    mu0: float = 1e-3
    mu_dec: float = 0.1
    mu_inc: float = 10.0
    mu_max: float = 1e10
    max_fail: int = 6
    goal: float = 0.0

    def __post_init__(self) -> None:
        for name in ("max_epochs", "max_fail"):
            object.__setattr__(self, name, int(getattr(self, name)))
        for name in ("min_grad", "mu0", "mu_dec", "mu_inc", "mu_max", "goal"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.max_epochs < 0 or self.max_fail < 1:
            raise ValueError(f"need max_epochs >= 0 and max_fail >= 1, got {self.max_epochs}, {self.max_fail}")
        if not (self.mu0 > 0 and 0 < self.mu_dec < 1 < self.mu_inc and self.mu_max > 0):
            raise ValueError(f"need mu0 > 0, 0 < mu_dec < 1 < mu_inc, mu_max > 0; got {self}")
        if self.min_grad < 0 or self.goal < 0:
            raise ValueError(f"min_grad and goal must be non-negative, got {self.min_grad}, {self.goal}")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> LMSettings:
        """Settings from a configuration mapping; absent keys take the defaults, unknown keys raise KeyError."""
        unknown = sorted(set(mapping) - {f.name for f in dataclasses.fields(cls)})
        if unknown:
            raise KeyError(f"LMSettings: unknown keys {unknown}")
        return cls(**mapping)


@dataclass(frozen=True, eq=False)
class TrainingHistory:
    """Per-epoch record, entry 0 being the initial network; arrays of shape (epochs + 1,).

    Parameters
    ----------
    train_mse, val_mse : numpy.ndarray
        Training and validation loss, normalised MSE, dimensionless (``val_mse`` NaN without validation data).
    mu : numpy.ndarray
        LM damping after the epoch, dimensionless (NaN for Adam).
    """

    train_mse: np.ndarray
    val_mse: np.ndarray
    mu: np.ndarray


@dataclass(frozen=True, eq=False)
class LMRun:
    """Outcome of :func:`levenberg_marquardt`: parameters (best-validation ones when a validation
    loss was given), epochs run, history index of the returned parameters, stop reason, history."""

    theta: np.ndarray
    epochs: int
    best_epoch: int
    stop_reason: StopReason
    history: TrainingHistory


def levenberg_marquardt(residual, jacobian, theta0: torch.Tensor, settings: LMSettings, val_loss=None) -> LMRun:
    """Levenberg-Marquardt on the mean squared residual, trainlm-style.

    Parameters
    ----------
    residual : callable
        ``theta -> e`` (torch, shape (n,)), in normalised output units.
    jacobian : callable
        ``theta -> de/dtheta`` (torch, shape (n, p)).
    theta0 : torch.Tensor
        Initial parameters (float64).
    settings : LMSettings
        Damping schedule and stopping rules.
    val_loss : callable, optional
        ``theta (numpy) -> validation loss``; enables early stopping on ``max_fail`` and
        the return of the best-validation parameters.

    Notes
    -----
    Each epoch solves ``(J^T J + mu I) delta = J^T e`` (Cholesky) and tries
    ``theta - delta``.  A step that lowers the loss is accepted and ``mu *=
    mu_dec`` (floored at 1e-20); otherwise ``mu *= mu_inc`` and the step is
    retried, until ``mu > mu_max``.  Training stops on ``max_epochs``,
    ``goal``, ``min_grad`` (norm of ``2 J^T e / n``), ``mu_max`` or
    ``max_fail`` consecutive epochs without a new best validation loss.
    """
    theta = theta0.clone()
    p = theta.shape[0]
    eye = torch.eye(p, dtype=torch.float64)

    def loss(t: torch.Tensor) -> tuple[float, torch.Tensor]:
        e = residual(t)
        return float(torch.mean(e * e)), e

    mu = settings.mu0
    perf, e = loss(theta)  # the residual at theta is kept: the next epoch's Jacobian step needs it
    best_val, best_theta, best_epoch, fails = math.inf, theta.clone(), 0, 0
    train_h, val_h, mu_h = [], [], []

    def record(epoch: int) -> None:
        nonlocal best_val, best_theta, best_epoch, fails
        v = val_loss(theta.numpy()) if val_loss is not None else math.nan
        train_h.append(perf)
        val_h.append(v)
        mu_h.append(mu)
        if v < best_val:
            best_val, best_theta, best_epoch, fails = v, theta.clone(), epoch, 0
        elif val_loss is not None:
            fails += 1

    epoch = 0
    record(epoch)
    while True:
        if perf <= settings.goal:
            reason = StopReason.GOAL
            break
        if fails >= settings.max_fail:
            reason = StopReason.VALIDATION
            break
        if epoch >= settings.max_epochs:
            reason = StopReason.MAX_EPOCHS
            break
        J = jacobian(theta)
        JtJ, Jte = J.T @ J, J.T @ e
        if float(torch.linalg.vector_norm(Jte)) * 2.0 / e.shape[0] < settings.min_grad:
            reason = StopReason.MIN_GRAD
            break
        accepted = False
        while mu <= settings.mu_max:
            chol, info = torch.linalg.cholesky_ex(JtJ + mu * eye)
            if int(info) == 0:
                trial = theta - torch.cholesky_solve(Jte[:, None], chol)[:, 0]
                trial_perf, trial_e = loss(trial)
                if trial_perf < perf:  # NaN compares False: rejected
                    theta, perf, e, accepted = trial, trial_perf, trial_e, True
                    mu = max(mu * settings.mu_dec, _MU_FLOOR)
                    break
            mu *= settings.mu_inc
        if not accepted:
            reason = StopReason.MU_MAX
            break
        epoch += 1
        record(epoch)

    use_best = val_loss is not None
    final = (best_theta if use_best else theta).numpy().copy()
    history = TrainingHistory(np.array(train_h), np.array(val_h), np.array(mu_h))
    return LMRun(final, epoch, best_epoch if use_best else epoch, reason, history)
