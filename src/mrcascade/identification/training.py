"""Training of a :class:`~.bpnet.BPNetwork` on one-step data: Levenberg-Marquardt, or Adam as a baseline.

Both minimise the mean squared error in normalised units, in torch (float64), from the same seeded
Nguyen-Widrow initial parameters, with the torch thread count and deterministic algorithms fixed for
the call (:func:`torch_determinism`); the solver is :func:`.lm.levenberg_marquardt`.  See
``docs/bpnet.md`` for the network, the Jacobian and the training.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from .bpnet import BPNetwork, normalised_mse, split_parameters
from .lm import LMSettings, StopReason, TrainingHistory, levenberg_marquardt
from .scaling import MinMaxScaler

__all__ = [
    "TrainingResult",
    "initial_parameters",
    "network_output",
    "output_jacobian",
    "torch_determinism",
    "train_adam",
    "train_lm",
]


def network_output(theta: torch.Tensor, Xn: torch.Tensor, *, n_inputs: int, n_hidden: int) -> torch.Tensor:
    """Normalised output ``w2 . tanh(W1 x_n + b1) + b2`` for normalised inputs ``Xn (n, m)``, shape (n,)."""
    W1, b1, w2, b2 = split_parameters(theta, n_inputs, n_hidden)
    return torch.tanh(Xn @ W1.T + b1) @ w2 + b2


def output_jacobian(
    theta: torch.Tensor, Xn: torch.Tensor, *, n_inputs: int, n_hidden: int, out: torch.Tensor | None = None
) -> torch.Tensor:
    """Analytic Jacobian of :func:`network_output` w.r.t. ``theta``, shape (n, p), dimensionless.

    With ``h = tanh(W1 x + b1)`` and ``g_j = w2_j (1 - h_j^2)``: ``dy/dW1_jk = g_j x_k``,
    ``dy/db1_j = g_j``, ``dy/dw2_j = h_j``, ``dy/db2 = 1``.  ``out``, a contiguous float64
    (n, p) tensor, is filled and returned instead of a new one (the training loop reuses it).
    """
    W1, b1, w2, _ = split_parameters(theta, n_inputs, n_hidden)
    h = torch.tanh(Xn @ W1.T + b1)
    g = w2 * (1.0 - h * h)
    n, q, m = Xn.shape[0], n_hidden, n_inputs
    J = torch.empty((n, q * m + 2 * q + 1), dtype=Xn.dtype) if out is None else out
    torch.mul(g[:, :, None], Xn[:, None, :], out=J[:, : q * m].view(n, q, m))
    J[:, q * m : q * m + q] = g
    J[:, q * m + q : q * m + 2 * q] = h
    J[:, -1] = 1.0
    return J


def initial_parameters(n_inputs: int, n_hidden: int, seed: int) -> np.ndarray:
    """Seeded Nguyen-Widrow initial parameters for inputs normalised to [0, 1], shape (p,), dimensionless.

    Hidden weight rows have random directions and norm ``0.7 q^(1/m)`` for inputs
    in [-1, 1], with biases uniform in ``±0.7 q^(1/m)``; they are then mapped to
    inputs in [0, 1].  Output weights and bias are uniform in (-0.5, 0.5).
    Depends only on ``(n_inputs, n_hidden, seed)``.
    """
    gen = torch.Generator().manual_seed(int(seed))
    m, q = n_inputs, n_hidden
    beta = 0.7 * q ** (1.0 / m)
    W = 2.0 * torch.rand((q, m), generator=gen, dtype=torch.float64) - 1.0
    W = beta * W / torch.linalg.vector_norm(W, dim=1, keepdim=True)
    b = beta * (2.0 * torch.rand(q, generator=gen, dtype=torch.float64) - 1.0)
    w2 = torch.rand(q, generator=gen, dtype=torch.float64) - 0.5
    b2 = torch.rand(1, generator=gen, dtype=torch.float64) - 0.5
    # x' = 2 x - 1 maps [0, 1] onto [-1, 1]: W x' + b = (2 W) x + (b - W 1)
    return torch.cat([(2.0 * W).reshape(-1), b - W.sum(dim=1), w2, b2]).numpy().copy()


@contextlib.contextmanager
def torch_determinism(num_threads: int) -> Iterator[None]:
    """Fixed intra-op thread count and deterministic algorithms, restored on exit (process-wide meanwhile)."""
    threads = torch.get_num_threads()
    det, warn_only = torch.are_deterministic_algorithms_enabled(), torch.is_deterministic_algorithms_warn_only_enabled()
    torch.set_num_threads(int(num_threads))
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(det, warn_only=warn_only)
        torch.set_num_threads(threads)


@dataclass(frozen=True, eq=False)
class TrainingResult:
    """Outcome of :func:`train_lm` or :func:`train_adam`.

    Parameters
    ----------
    network : BPNetwork
        The returned network: the best-validation one if validation data were
        given to :func:`train_lm`, otherwise the last one.
    history : TrainingHistory
        Per-epoch losses and damping.
    epochs : int
        Number of epochs run (accepted LM steps, or Adam updates).
    best_epoch : int
        History index of ``network``.
    stop_reason : StopReason
        Why training stopped.
    wall_time_s : float
        Wall-clock training time [s].
    train_mse : float
        Training loss of ``network``, normalised MSE, dimensionless.
    val_mse : float or None
        Validation loss of ``network``, normalised MSE, dimensionless; None without validation data.
    method : str
        ``"lm"`` or ``"adam"``.
    seed : int
        Seed of the initial parameters.
    settings : dict
        The training settings, JSON-ready.
    """

    network: BPNetwork
    history: TrainingHistory
    epochs: int
    best_epoch: int
    stop_reason: StopReason
    wall_time_s: float
    train_mse: float
    val_mse: float | None
    method: str
    seed: int
    settings: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary, suitable for :meth:`BPNetwork.save`'s ``training``."""
        return {
            "method": self.method, "seed": self.seed, "settings": dict(self.settings),
            "epochs": self.epochs, "best_epoch": self.best_epoch, "stop_reason": str(self.stop_reason),
            "wall_time_s": self.wall_time_s, "train_mse": self.train_mse, "val_mse": self.val_mse,
        }  # fmt: skip

    def save(self, path: str | os.PathLike, data: Mapping[str, Any] | None = None) -> Path:
        """:meth:`BPNetwork.save` of the network with this summary and, if given, a description of the
        training data under ``"data"`` (e.g. :func:`data_fingerprint`)."""
        summary = self.summary()
        if data is not None:
            summary["data"] = dict(data)
        return self.network.save(path, training=summary)


@dataclass(frozen=True)
class _Problem:
    template: BPNetwork
    Xn: torch.Tensor
    yn: torch.Tensor
    X_val: np.ndarray | None
    y_val: np.ndarray | None

    def val_mse(self, theta: np.ndarray) -> float:
        if self.X_val is None:
            return math.nan
        return normalised_mse(self.template.with_parameters(theta), self.X_val, self.y_val)


def _problem(X, y, X_val, y_val, n_hidden: int, seed: int, input_names, output_name: str) -> _Problem:
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if X.ndim != 2 or y.shape != (X.shape[0],):
        raise ValueError(f"expected X (n, m) and y (n,), got {X.shape} and {y.shape}")
    m = X.shape[1]
    names = tuple(f"x{k}" for k in range(m)) if input_names is None else tuple(input_names)
    if len(names) != m:
        raise ValueError(f"{len(names)} input names for {m} input columns")
    if int(n_hidden) < 1:
        raise ValueError(f"n_hidden must be >= 1, got {n_hidden}")
    if (X_val is None) != (y_val is None):
        raise ValueError("give both X_val and y_val, or neither")
    if X_val is not None:
        X_val = np.asarray(X_val, dtype=np.float64)
        y_val = np.asarray(y_val, dtype=np.float64)
        if X_val.ndim != 2 or X_val.shape[1] != m or y_val.shape != (X_val.shape[0],) or X_val.shape[0] == 0:
            raise ValueError(f"expected X_val (n_val, {m}) and y_val (n_val,), got {X_val.shape} and {y_val.shape}")
        if not (np.all(np.isfinite(X_val)) and np.all(np.isfinite(y_val))):
            raise ValueError("validation data contain NaN or inf")
    in_scaler = MinMaxScaler.fit(X, names)
    out_scaler = MinMaxScaler.fit(y, [output_name])
    theta0 = initial_parameters(m, int(n_hidden), seed)
    W1, b1, w2, b2 = split_parameters(theta0, m, int(n_hidden))
    template = BPNetwork(W1, b1, w2, float(b2[0]), in_scaler, out_scaler, names, output_name)
    return _Problem(
        template=template,
        Xn=torch.tensor(in_scaler.transform(X), dtype=torch.float64),
        yn=torch.tensor(out_scaler.transform(y), dtype=torch.float64),
        X_val=X_val,
        y_val=y_val,
    )


def train_lm(
    X, y, *, n_hidden: int, seed: int, settings: LMSettings | None = None, X_val=None, y_val=None,
    input_names: Sequence[str] | None = None, output_name: str = "y", num_threads: int = 1,
) -> TrainingResult:  # fmt: skip
    """Train an m-``n_hidden``-1 network by Levenberg-Marquardt on the normalised MSE.

    Parameters
    ----------
    X : array_like, shape (n, m)
        Training inputs, physical units; the input scaler is fitted on them.
    y : array_like, shape (n,)
        Training targets, physical unit; the output scaler is fitted on them.
    n_hidden : int
        Number of hidden neurons q.
    seed : int
        Seed of the initial parameters (:func:`initial_parameters`).
    settings : LMSettings, optional
        Defaults to ``LMSettings()``.
    X_val, y_val : array_like, optional
        Validation data (physical units) for early stopping; the best-validation
        network is returned, as ``trainlm`` does.
    input_names : sequence of str, optional
        Names of the input columns (default ``x0, x1, ...``).
    output_name : str
        Name of the output.
    num_threads : int
        Torch intra-op threads while training; results are bit-reproducible for a
        given machine, data, seed and thread count.

    Returns
    -------
    TrainingResult

    Notes
    -----
    Each epoch solves ``(J^T J + mu I) delta = J^T e`` (Cholesky) for the
    residual ``e = y_n_hat - y_n`` and its analytic Jacobian ``J`` (n, p), and
    tries ``theta - delta``.  A step that lowers the loss is accepted and
    ``mu *= mu_dec`` (floored at 1e-20); otherwise ``mu *= mu_inc`` and the step
    is retried, until ``mu > mu_max``.  Training stops on ``max_epochs``,
    ``goal``, ``min_grad`` (norm of ``2 J^T e / n``), ``mu_max`` or ``max_fail``
    consecutive epochs without a new best validation loss.  The torch thread
    count and deterministic-algorithms flag are set for the duration of the
    call (process-wide) and then restored.
    """
    settings = LMSettings() if settings is None else settings
    start = time.perf_counter()
    prob = _problem(X, y, X_val, y_val, n_hidden, seed, input_names, output_name)
    m, q = prob.template.n_inputs, prob.template.n_hidden

    J = torch.empty((prob.Xn.shape[0], prob.template.n_parameters), dtype=torch.float64)  # reused by every epoch
    with torch_determinism(num_threads):
        run = levenberg_marquardt(
            lambda t: network_output(t, prob.Xn, n_inputs=m, n_hidden=q) - prob.yn,
            lambda t: output_jacobian(t, prob.Xn, n_inputs=m, n_hidden=q, out=J),
            torch.tensor(prob.template.parameter_vector(), dtype=torch.float64),
            settings,
            prob.val_mse if prob.X_val is not None else None,
        )
    return _result(
        prob, run.theta, run.epochs, run.best_epoch, run.stop_reason, start, run.history,
        method="lm", seed=seed, settings=dataclasses.asdict(settings),
    )  # fmt: skip


def train_adam(
    X, y, *, n_hidden: int, seed: int, lr: float = 1e-2, epochs: int = 1000, X_val=None, y_val=None,
    input_names: Sequence[str] | None = None, output_name: str = "y", num_threads: int = 1,
) -> TrainingResult:  # fmt: skip
    """Baseline: full-batch Adam on the same normalised MSE from the same initial parameters as :func:`train_lm`.

    Parameters
    ----------
    X, y, n_hidden, seed, X_val, y_val, input_names, output_name, num_threads
        As for :func:`train_lm`.  Validation data are only recorded, not used to stop.
    lr : float
        Adam step size, dimensionless (normalised parameter units).
    epochs : int
        Number of full-batch Adam updates.

    Returns
    -------
    TrainingResult
        With the last network, ``stop_reason`` ``MAX_EPOCHS`` and ``history.mu`` NaN.
    """
    start = time.perf_counter()
    prob = _problem(X, y, X_val, y_val, n_hidden, seed, input_names, output_name)
    m, q = prob.template.n_inputs, prob.template.n_hidden
    epochs = int(epochs)
    if epochs < 0 or not lr > 0:
        raise ValueError(f"need epochs >= 0 and lr > 0, got {epochs}, {lr}")
    with torch_determinism(num_threads):
        theta = torch.tensor(prob.template.parameter_vector(), dtype=torch.float64, requires_grad=True)
        opt = torch.optim.Adam([theta], lr=lr)
        train_h, val_h = [], []
        for k in range(epochs + 1):
            opt.zero_grad()
            e = network_output(theta, prob.Xn, n_inputs=m, n_hidden=q) - prob.yn
            perf = torch.mean(e * e)
            train_h.append(float(perf.detach()))
            val_h.append(prob.val_mse(theta.detach().numpy()))
            if k == epochs:
                break
            perf.backward()
            opt.step()
        final_theta = theta.detach().numpy().copy()
    return _result(
        prob, final_theta, epochs, epochs, StopReason.MAX_EPOCHS, start,
        TrainingHistory(np.array(train_h), np.array(val_h), np.full(epochs + 1, np.nan)),
        method="adam", seed=seed, settings={"lr": float(lr), "epochs": epochs},
    )  # fmt: skip


def _result(
    prob: _Problem, theta: np.ndarray, epochs: int, best_epoch: int, reason: StopReason, start: float,
    history: TrainingHistory, *, method: str, seed: int, settings: dict[str, Any],
) -> TrainingResult:  # fmt: skip
    net = prob.template.with_parameters(theta)
    e = network_output(torch.tensor(theta), prob.Xn, n_inputs=net.n_inputs, n_hidden=net.n_hidden) - prob.yn
    return TrainingResult(
        network=net, history=history, epochs=epochs, best_epoch=best_epoch, stop_reason=reason,
        wall_time_s=time.perf_counter() - start, train_mse=float(torch.mean(e * e)),
        val_mse=None if prob.X_val is None else prob.val_mse(theta),
        method=method, seed=int(seed), settings=settings,
    )  # fmt: skip
