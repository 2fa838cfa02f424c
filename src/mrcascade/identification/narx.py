"""A recurrent network of the BP family: lagged exogenous inputs, lagged force feedback and latent fed-back states.

:class:`NarxStructure` generalises the paper's 4-12-1 network (current, displacement, velocity and the
previous force): each exogenous input enters with ``exogenous_lags`` samples (``u(k) .. u(k-n+1)``), the
force with ``output_lags`` previous values, and ``latent_states`` extra outputs (squashed by tanh) are fed
back one sample later as inputs of their own, an unmeasured state the training shapes.  The network is
simulated in free run by a compiled loop that also propagates the exact sensitivities of the force to the
parameters, so the free-run residual is minimised by the project's Levenberg-Marquardt solver, optionally
with one weight per test (each test's squared error divided by its mean square force: the per-test NRMSE the
models are judged by).  The paper's network is ``NarxStructure(1, 1, 0)``.  See ``docs/model_structures.md``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch
from numba import njit

from .bpnet import BPNetwork
from .features import EXOGENOUS, previous
from .lm import LMSettings, levenberg_marquardt
from .scaling import MinMaxScaler
from .training import TrainingResult, torch_determinism, train_lm

__all__ = [
    "NarxNetwork",
    "NarxStructure",
    "NarxTrajectories",
    "exogenous_features",
    "free_run_sensitivities",
    "loss_weights",
    "narx_free_run",
    "narx_one_step",
    "train_narx",
]


@dataclass(frozen=True)
class NarxStructure:
    """Lags and states of a recurrent network: ``exogenous_lags`` samples of each of current, displacement
    and velocity (>= 1), ``output_lags`` previous forces (>= 1) and ``latent_states`` fed-back states (>= 0)."""

    exogenous_lags: int = 1
    output_lags: int = 1
    latent_states: int = 0
    n_hidden: int = 12

    def __post_init__(self) -> None:
        if self.exogenous_lags < 1 or self.output_lags < 1 or self.latent_states < 0 or self.n_hidden < 1:
            raise ValueError(f"a NARX structure needs lags >= 1, states >= 0 and hidden >= 1, got {self}")

    @property
    def n_exogenous(self) -> int:
        return len(EXOGENOUS) * self.exogenous_lags

    @property
    def n_inputs(self) -> int:
        return self.n_exogenous + self.output_lags + self.latent_states

    @property
    def label(self) -> str:
        return f"NARX nu={self.exogenous_lags} ny={self.output_lags} ns={self.latent_states} q={self.n_hidden}"


def exogenous_features(frame: pd.DataFrame, lags: int) -> np.ndarray:
    """``u(k), u(k-1), .., u(k-lags+1)`` of the exogenous inputs, shape (n, 3 lags); within each test the
    first sample repeats itself (the rig at rest before the record)."""
    ids = frame["test_id"].to_numpy()
    cols = [frame[c].to_numpy(dtype=float) for c in EXOGENOUS]
    out = []
    for _ in range(lags):
        out.append(np.column_stack(cols))
        cols = [previous(c, ids) for c in cols]
    return np.column_stack(out)


@dataclass(frozen=True, eq=False)
class NarxTrajectories:
    """The tests of a frame side by side (test-major, padded to the longest) with lagged exogenous inputs.

    ``U`` (B, T, 3 nu) physical inputs, ``y`` (B, T) force [N], ``mask`` real samples, ``y0`` (B,) the first
    measured force of each test, ``weights`` (B,) the per-test loss weights, ``rows`` the frame row of each
    real sample (B, T; -1 on padding)."""

    U: np.ndarray
    y: np.ndarray
    mask: np.ndarray
    y0: np.ndarray
    weights: np.ndarray
    rows: np.ndarray

    @classmethod
    def from_frame(cls, frame: pd.DataFrame, exogenous_lags: int, weights: np.ndarray | None = None):
        groups = list(frame.groupby("test_id", sort=False).indices.values())
        T, B = max(len(g) for g in groups), len(groups)
        X = exogenous_features(frame, exogenous_lags)
        F = frame["force_N"].to_numpy(dtype=float)
        U = np.zeros((B, T, X.shape[1]))
        y, mask, rows = np.zeros((B, T)), np.zeros((B, T), dtype=bool), np.full((B, T), -1, dtype=np.int64)
        for b, idx in enumerate(groups):
            n = len(idx)
            U[b, :n], y[b, :n], mask[b, :n], rows[b, :n] = X[idx], F[idx], True, idx
            U[b, n:] = X[idx[-1]]
        w = np.ones(B) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (B,) or not np.all(np.isfinite(w) & (w > 0)):
            raise ValueError(f"expected {B} positive finite test weights, got {w!r}")
        return cls(U, y, mask, F[[g[0] for g in groups]], w, rows)

    def flat(self, values: np.ndarray) -> np.ndarray:
        """The real samples of a (B, T) array in the frame's row order."""
        out = np.empty(int(self.mask.sum()))
        out[self.rows[self.mask]] = values[self.mask]
        return out


def loss_weights(frame: pd.DataFrame) -> np.ndarray:
    """One loss weight per test of ``frame`` (in order of appearance): the inverse mean square force of the
    test it was cut from (a segment ``"{test_id}/b{block}"`` counts as its test), normalised to mean 1, so
    that each test's squared error counts as its NRMSE^2."""
    source = frame["test_id"].astype(str).str.replace(r"/b\d+$", "", regex=True)
    ms = frame["force_N"].pow(2).groupby(source, sort=False).mean()
    per_test = source.groupby(frame["test_id"], sort=False).first().map(ms).to_numpy(dtype=float)
    w = 1.0 / np.maximum(per_test, 1e-12)
    return w / w.mean()


@dataclass(frozen=True, eq=False)
class NarxNetwork:
    """A trained recurrent network: normalised weights ``W1 (q, m)``, ``b1``, ``W2 (1 + ns, q)``, ``b2`` and
    the scalers of its inputs (exogenous and force lags; the latent inputs are already in (-1, 1)) and of
    the force."""

    structure: NarxStructure
    W1: np.ndarray
    b1: np.ndarray
    W2: np.ndarray
    b2: np.ndarray
    input_scaler: MinMaxScaler
    output_scaler: MinMaxScaler

    @property
    def n_parameters(self) -> int:
        q, m, r = self.W1.shape[0], self.W1.shape[1], self.W2.shape[0]
        return q * m + q + r * q + r

    def parameter_vector(self) -> np.ndarray:
        return np.concatenate([self.W1.ravel(), self.b1, self.W2.ravel(), self.b2])

    def with_parameters(self, theta) -> NarxNetwork:
        q, m, r = self.W1.shape[0], self.W1.shape[1], self.W2.shape[0]
        th = np.asarray(theta, dtype=float)
        if th.shape != (q * m + q + r * q + r,):
            raise ValueError(f"expected {q * m + q + r * q + r} parameters, got shape {th.shape}")
        k, k2 = q * m, q * m + q + r * q
        return dataclasses.replace(self, W1=th[:k].reshape(q, m).copy(), b1=th[k : k + q].copy(),
                                   W2=th[k + q : k2].reshape(r, q).copy(), b2=th[k2:].copy())  # fmt: skip

    def feedback_map(self) -> tuple[float, float]:
        """``(rho, kappa)``: the normalised force output ``y_n`` enters as the force-lag input ``rho y_n + kappa``."""
        m_ex = self.structure.n_exogenous
        lo_in, hi_in = self.input_scaler.lower[m_ex], self.input_scaler.upper[m_ex]
        lo, hi = float(self.output_scaler.lower[0]), float(self.output_scaler.upper[0])
        return (hi - lo) / (hi_in - lo_in), (lo - lo_in) / (hi_in - lo_in)

    @classmethod
    def from_bp(cls, net: BPNetwork, structure: NarxStructure, rng: np.random.Generator | None = None,
                scale: float = 0.1) -> NarxNetwork:  # fmt: skip
        """``net`` (inputs: the exogenous lags, then the force lags) as a recurrent network with
        ``structure.latent_states`` latent states added: small random weights (``scale``) on the new
        inputs and outputs, so that the start computes nearly what ``net`` computes."""
        ns, q = structure.latent_states, net.n_hidden
        if net.n_inputs != structure.n_exogenous + structure.output_lags:
            raise ValueError(f"{structure.label}: the start network has {net.n_inputs} inputs")
        rng = np.random.default_rng(0) if rng is None else rng
        W1 = np.column_stack([net.W1, scale * rng.standard_normal((q, ns))]) if ns else np.array(net.W1)
        W2 = np.vstack([net.w2[None, :], scale * rng.standard_normal((ns, q))])
        b2 = np.concatenate([[net.b2], np.zeros(ns)])
        lo = np.concatenate([net.input_scaler.lower, np.zeros(ns)])  # the latent inputs enter as they are
        hi = np.concatenate([net.input_scaler.upper, np.ones(ns)])
        return cls(structure, W1, np.array(net.b1), W2, b2, MinMaxScaler(lo, hi), net.output_scaler)


@njit(cache=True)
def _simulate(Un, y_in, fb0, mask, rows, W1, b1, W2, b2, ny, ns, rho, kappa, teacher, want_jac, out, J):
    # Un (B, T, m_ex) normalised exogenous inputs; y_in (B, T) the measured force in input units (teacher).
    B, T, m_ex = Un.shape
    q, m = W1.shape
    r = W2.shape[0]
    p = q * m + q + r * q + r
    nfb = ny + ns
    fb = np.empty(nfb)
    Sfb = np.zeros((nfb, p))
    newS = np.zeros((r, p))
    x, h, dh, o = np.empty(m), np.empty(q), np.empty(q), np.empty(r)
    for b in range(B):
        fb[:] = fb0[b]
        Sfb[:, :] = 0.0
        for k in range(T):
            if not mask[b, k]:
                out[b, k] = 0.0
                continue
            for c in range(m_ex):
                x[c] = Un[b, k, c]
            for i in range(nfb):
                x[m_ex + i] = fb[i]
            for j in range(q):
                a = b1[j]
                for c in range(m):
                    a += W1[j, c] * x[c]
                h[j] = math.tanh(a)
                dh[j] = 1.0 - h[j] * h[j]
            for c in range(r):
                s = b2[c]
                for j in range(q):
                    s += W2[c, j] * h[j]
                o[c] = s if c == 0 else math.tanh(s)
            out[b, k] = o[0]
            if want_jac:
                for c in range(r):
                    for t in range(p):
                        newS[c, t] = 0.0
                    for j in range(q):
                        g = W2[c, j] * dh[j]
                        for i in range(m):
                            newS[c, j * m + i] = g * x[i]
                        newS[c, q * m + j] = g
                        newS[c, q * m + q + c * q + j] = h[j]
                    newS[c, q * m + q + r * q + c] = 1.0
                    for i in range(nfb):
                        gci = 0.0
                        for j in range(q):
                            gci += W2[c, j] * dh[j] * W1[j, m_ex + i]
                        if gci != 0.0 and not (teacher and i < ny):
                            for t in range(p):
                                newS[c, t] += gci * Sfb[i, t]
                    if c > 0:  # latent outputs pass through tanh
                        d = 1.0 - o[c] * o[c]
                        for t in range(p):
                            newS[c, t] *= d
                J[rows[b, k], :] = newS[0, :]
                for i in range(ny - 1, 0, -1):
                    Sfb[i, :] = Sfb[i - 1, :]
                for t in range(p):
                    Sfb[0, t] = rho * newS[0, t]
                for s_ in range(ns):
                    Sfb[ny + s_, :] = newS[1 + s_, :]
            for i in range(ny - 1, 0, -1):
                fb[i] = fb[i - 1]
            fb[0] = y_in[b, k] if teacher else rho * o[0] + kappa
            for s_ in range(ns):
                fb[ny + s_] = o[1 + s_]


def _run(net: NarxNetwork, traj: NarxTrajectories, teacher: bool, J: np.ndarray | None, rows) -> np.ndarray:
    """Normalised force output (B, T); with ``J`` its sensitivities are written there (one row per real
    sample, in ``rows``' numbering)."""
    st = net.structure
    lo, hi = net.input_scaler.lower, net.input_scaler.upper
    m_ex = st.n_exogenous
    Un = np.ascontiguousarray((traj.U - lo[:m_ex]) / (hi[:m_ex] - lo[:m_ex]))
    f_lo, f_hi = lo[m_ex], hi[m_ex]  # every force lag has the same scaling (the force column)
    y_in = np.ascontiguousarray((traj.y - f_lo) / (f_hi - f_lo))
    fb0 = np.zeros((traj.y.shape[0], st.output_lags + st.latent_states))
    fb0[:, : st.output_lags] = ((traj.y0 - f_lo) / (f_hi - f_lo))[:, None]
    rho, kappa = net.feedback_map()
    out = np.empty(traj.y.shape)
    want = J is not None
    _simulate(Un, y_in, fb0, traj.mask, rows if want else np.empty((1, 1), dtype=np.int64),
              np.ascontiguousarray(net.W1), net.b1, np.ascontiguousarray(net.W2), net.b2, st.output_lags,
              st.latent_states, rho, kappa, teacher, want, out, J if want else np.empty((1, 1)))  # fmt: skip
    return out


def _physical(net: NarxNetwork, yn: np.ndarray) -> np.ndarray:
    return net.output_scaler.inverse(yn.reshape(-1)).reshape(yn.shape)


def narx_free_run(net: NarxNetwork, frame: pd.DataFrame) -> np.ndarray:
    """Free-run force [N] of ``net`` on every test of ``frame`` (each from its first measured force), in the
    frame's row order."""
    traj = NarxTrajectories.from_frame(frame, net.structure.exogenous_lags)
    return traj.flat(_physical(net, _run(net, traj, False, None, None)))


def narx_one_step(net: NarxNetwork, frame: pd.DataFrame) -> np.ndarray:
    """One-step force [N]: the measured previous forces as the force lags (the latent states still run free)."""
    traj = NarxTrajectories.from_frame(frame, net.structure.exogenous_lags)
    return traj.flat(_physical(net, _run(net, traj, True, None, None)))


def free_run_sensitivities(net: NarxNetwork, traj: NarxTrajectories) -> tuple[np.ndarray, np.ndarray]:
    """Free-run normalised force output (B, T) and its exact derivatives with respect to
    :meth:`NarxNetwork.parameter_vector` (one row per real sample, test-major order)."""
    mask = traj.mask
    rows = np.where(mask, np.cumsum(mask.ravel()).reshape(mask.shape) - 1, -1)
    J = np.empty((int(mask.sum()), net.n_parameters))
    return _run(net, traj, False, J, rows), J


def _weighted_free_run_mse(net: NarxNetwork, traj: NarxTrajectories) -> float:
    """Free-run MSE in normalised output units, each test's samples weighted by its test weight."""
    target = net.output_scaler.transform(traj.y.reshape(-1)).reshape(traj.y.shape)
    e2 = (_run(net, traj, False, None, None) - target) ** 2 * traj.weights[:, None]
    return float(np.mean(e2[traj.mask]))


def _train_free_run(
    start: NarxNetwork, traj: NarxTrajectories, settings: LMSettings, val: NarxTrajectories | None = None
) -> tuple[NarxNetwork, object]:
    target = start.output_scaler.transform(traj.y.reshape(-1)).reshape(traj.y.shape)
    sw = np.sqrt(traj.weights)[:, None] * np.ones_like(target)
    mask = traj.mask
    rows = np.where(mask, np.cumsum(mask.ravel()).reshape(mask.shape) - 1, -1)
    J = np.empty((int(mask.sum()), start.n_parameters))
    row_w = sw[mask][:, None]

    def residual(theta: torch.Tensor) -> torch.Tensor:
        y_n = _run(start.with_parameters(theta.numpy()), traj, False, None, None)
        return torch.from_numpy(((y_n - target) * sw)[mask])

    def jacobian(theta: torch.Tensor) -> torch.Tensor:
        _run(start.with_parameters(theta.numpy()), traj, False, J, rows)
        return torch.from_numpy(J * row_w)

    val_loss = None if val is None else (lambda th: _weighted_free_run_mse(start.with_parameters(th), val))
    with torch_determinism(1):
        run = levenberg_marquardt(residual, jacobian, torch.tensor(start.parameter_vector()), settings, val_loss)
    return start.with_parameters(run.theta), run


@dataclass(frozen=True, eq=False)
class NarxTraining:
    """A trained recurrent network and its training record: the one-step start and the free-run LM run."""

    network: NarxNetwork
    static: TrainingResult
    epochs: int
    wall_time_s: float


def train_narx(
    structure: NarxStructure, train: pd.DataFrame, validation: pd.DataFrame, *, seed: int, one_step: LMSettings,
    free_run: LMSettings, weighted: bool = False, stop_on_validation: bool = False,
) -> NarxTraining:  # fmt: skip
    """Train ``structure`` on the segments of ``train`` as the paper's network is trained downstream
    (ERRATA.md E15): the network without force feedback (exogenous lags only) one step ahead by LM,
    early-stopped on ``validation``; embedded with zero force-lag weights (and small latent weights); then
    Levenberg-Marquardt on the free-run residual of the training segments, each segment weighted by its test's
    inverse mean square force with ``weighted`` (:func:`loss_weights`), and with ``stop_on_validation`` the
    epoch with the best (equally weighted) free-run error on ``validation`` kept (``free_run.max_fail``)."""
    t0 = time.perf_counter()
    X = exogenous_features(train, structure.exogenous_lags)
    Xv = exogenous_features(validation, structure.exogenous_lags)
    y, yv = train["force_N"].to_numpy(dtype=float), validation["force_N"].to_numpy(dtype=float)
    static = train_lm(X, y, n_hidden=structure.n_hidden, seed=seed, settings=one_step, X_val=Xv, y_val=yv,
                      output_name="force_N")  # fmt: skip
    s = static.network
    full = MinMaxScaler(  # every force lag scaled as the force itself, so the fed-back output maps exactly
        np.concatenate([s.input_scaler.lower, np.full(structure.output_lags, y.min())]),
        np.concatenate([s.input_scaler.upper, np.full(structure.output_lags, y.max())]),
    )
    bp = BPNetwork(np.column_stack([s.W1, np.zeros((s.n_hidden, structure.output_lags))]), s.b1, s.w2, s.b2, full,
                   s.output_scaler, tuple(f"x{k}" for k in range(full.n_columns)), "force_N")  # fmt: skip
    start = NarxNetwork.from_bp(bp, structure, np.random.default_rng([seed, 7]))
    traj = NarxTrajectories.from_frame(train, structure.exogenous_lags, loss_weights(train) if weighted else None)
    val = None
    if stop_on_validation:
        val = NarxTrajectories.from_frame(validation, structure.exogenous_lags,
                                          loss_weights(validation) if weighted else None)  # fmt: skip
    net, run = _train_free_run(start, traj, free_run, val)
    return NarxTraining(net, static, run.epochs, time.perf_counter() - t0)
