"""Least-squares identification of the Hammerstein model's linear dynamic block.

The linear block maps the static block's output ``u`` [N] to the damping force
``y`` [N].  It is identified in two steps:

1. an ARX model ``A(q) y = B(q) u + e`` fitted by linear least squares on the
   sampled signals (several records, regressors never straddle a record
   boundary), then converted to continuous time by inverting the zero-order
   hold (matrix logarithm of the augmented state matrix);
2. optionally, an output-error refinement in continuous time: ``K wn^2 /
   (s^2 + 2 zeta wn s + wn^2)`` fitted by nonlinear least squares on the
   free-run (simulated) output, with the input interpolated linearly between
   samples (first-order hold), which removes the bias that the zero-order-hold
   assumption leaves when ``wn dt`` is not small.

Every model reports its one-step and free-run errors; the free-run error is
the one the model is judged by.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np
from scipy import linalg, optimize, signal

from ..testbed.params import ForceDynamicsParams


@dataclass(frozen=True)
class Record:
    """One input-output record of the linear block.

    Attributes
    ----------
    u : numpy.ndarray
        Input, the static block's force [N].
    y : numpy.ndarray
        Output, the measured force [N].
    dt : float
        Sample time [s].
    """

    u: np.ndarray
    y: np.ndarray
    dt: float

    def __post_init__(self):
        if len(self.u) != len(self.y):
            raise ValueError(f"u has {len(self.u)} samples, y has {len(self.y)}")


@dataclass(frozen=True)
class ARXModel:
    """``y[k] + a1 y[k-1] + ... + a_na y[k-na] = b1 u[k-1] + ... + b_nb u[k-nb]`` at sample time ``dt`` [s]."""

    a: np.ndarray  # (na,)
    b: np.ndarray  # (nb,)
    dt: float

    @property
    def order(self) -> int:
        return len(self.a)

    @property
    def n_parameters(self) -> int:
        return len(self.a) + len(self.b)

    def discrete_tf(self) -> control.TransferFunction:
        """The ARX model as a discrete-time transfer function in ``z`` (python-control)."""
        na, nb = len(self.a), len(self.b)
        n = max(na, nb)
        den = np.concatenate([[1.0], self.a, np.zeros(n - na)])
        num = np.concatenate([[0.0], self.b, np.zeros(n - nb)])
        return control.tf(num, den, self.dt)

    def continuous_tf(self) -> control.TransferFunction:
        """Continuous-time equivalent under a zero-order hold on the input (exact ZOH inverse)."""
        return zoh_to_continuous(self.discrete_tf())

    def one_step(self, rec: Record) -> np.ndarray:
        """One-step-ahead prediction (series-parallel: measured past outputs) [N]."""
        Phi, _, start = regressors(rec, len(self.a), len(self.b))
        pred = np.full(len(rec.y), np.nan)
        pred[start:] = Phi @ np.concatenate([self.a, self.b])
        return pred

    def free_run(self, rec: Record) -> np.ndarray:
        """Simulated output from the input alone (parallel: the model's own past outputs) [N]."""
        n = self.order
        start = max(len(self.a), len(self.b))
        zi_y = rec.y[:start][::-1]  # initial outputs taken from the record
        y = np.empty(len(rec.y))
        y[:start] = rec.y[:start]
        num = np.concatenate([[0.0], self.b])
        den = np.concatenate([[1.0], self.a])
        zi = signal.lfiltic(num, den, zi_y[:n], rec.u[:start][::-1])
        y[start:] = signal.lfilter(num, den, rec.u[start:], zi=zi)[0]
        return y


def regressors(rec: Record, na: int, nb: int) -> tuple[np.ndarray, np.ndarray, int]:
    """ARX regressor matrix and target of one record; rows start at ``max(na, nb)``."""
    start = max(na, nb)
    n = len(rec.y) - start
    if n <= na + nb:
        raise ValueError(f"record of {len(rec.y)} samples too short for orders ({na}, {nb})")
    cols = [-rec.y[start - k : start - k + n] for k in range(1, na + 1)]
    cols += [rec.u[start - k : start - k + n] for k in range(1, nb + 1)]
    return np.column_stack(cols), rec.y[start:], start


def fit_arx(records: Sequence[Record], na: int, nb: int | None = None) -> ARXModel:
    """Linear least-squares ARX fit over all records (no regressor straddles two records)."""
    nb = na if nb is None else nb
    dts = {r.dt for r in records}
    if len(dts) != 1:
        raise ValueError(f"records have different sample times {sorted(dts)}")
    blocks = [regressors(r, na, nb) for r in records]
    Phi = np.vstack([b[0] for b in blocks])
    target = np.concatenate([b[1] for b in blocks])
    theta, *_ = np.linalg.lstsq(Phi, target, rcond=None)
    return ARXModel(theta[:na], theta[na:], dts.pop())


def zoh_to_continuous(sys_d: control.TransferFunction) -> control.TransferFunction:
    """Continuous system whose zero-order-hold discretisation is ``sys_d``.

    Uses ``logm([[Ad, Bd], [0, I]]) / dt = [[Ac, Bc], [0, 0]]``; raises
    ``ValueError`` when a discrete pole on the negative real axis makes the
    logarithm complex (no real continuous equivalent).
    """
    ss = control.ss(sys_d)
    Ad, Bd, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (ss.A, ss.B, ss.C, ss.D))
    n, m = Ad.shape[0], Bd.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = Ad
    M[:n, n:] = Bd
    M[n:, n:] = np.eye(m)
    L = linalg.logm(M) / sys_d.dt
    if np.abs(L.imag).max() > 1e-8 * max(1.0, np.abs(L.real).max()):
        raise ValueError("a discrete pole on the negative real axis: no real continuous-time equivalent")
    L = L.real
    return control.tf(control.ss(L[:n, :n], L[:n, n:], C, D))


@dataclass(frozen=True)
class SecondOrder(ForceDynamicsParams):
    """An identified ``G(s) = dc_gain wn^2 / (s^2 + 2 zeta wn s + wn^2)``: the same three numbers as the
    testbed's force dynamics (:class:`~mrcascade.testbed.params.ForceDynamicsParams`), with the
    identification's conversions and simulation."""

    @classmethod
    def from_tf(cls, tf: control.TransferFunction) -> SecondOrder:
        """Dominant complex pole pair (or two real poles) and static gain of ``tf``."""
        poles = np.asarray(control.poles(tf))
        if len(poles) < 2:
            raise ValueError("a second-order description needs at least two poles")
        pair = poles[np.argsort(np.abs(poles))][:2]
        wn = float(math.sqrt(abs(np.prod(pair))))
        zeta = float(-np.sum(pair).real / (2 * wn))
        return cls(wn, zeta, float(np.real(control.dcgain(tf))))

    def tf(self) -> control.TransferFunction:
        wn, z = self.natural_frequency_rad_s, self.damping_ratio
        return control.tf([self.dc_gain * wn**2], [1.0, 2 * z * wn, wn**2])

    def paper_state_space(self) -> control.StateSpace:
        """The paper's form (2): ``x1' = x2, x2' = a x1 + b x2 + u, y = c x1``."""
        wn, z = self.natural_frequency_rad_s, self.damping_ratio
        a, b, c = -(wn**2), -2 * z * wn, self.dc_gain * wn**2
        return control.ss([[0.0, 1.0], [a, b]], [[0.0], [1.0]], [[c, 0.0]], [[0.0]])

    def simulate(self, rec: Record) -> np.ndarray:
        """Free-run output for the record's input, first-order hold between samples, starting at
        the steady state of the first sample [N]."""
        t = np.arange(len(rec.u)) * rec.dt
        wn, z = self.natural_frequency_rad_s, self.damping_ratio
        sys = signal.StateSpace([[0.0, 1.0], [-(wn**2), -2 * z * wn]], [[0.0], [1.0]],
                                [[self.dc_gain * wn**2, 0.0]], [[0.0]])  # fmt: skip
        x0 = [rec.u[0] / wn**2, 0.0]
        _, y, _ = signal.lsim(sys, rec.u, t, X0=x0, interp=True)
        return y


def fit_output_error(records: Sequence[Record], start: SecondOrder) -> SecondOrder:
    """Refine a second-order model by nonlinear least squares on its free-run output."""

    def residuals(theta):
        m = SecondOrder(math.exp(theta[0]), math.exp(theta[1]), theta[2])
        return np.concatenate([m.simulate(r) - r.y for r in records]) / max(1.0, rms_all(records))

    theta0 = [math.log(start.natural_frequency_rad_s), math.log(max(start.damping_ratio, 1e-3)), start.dc_gain]
    sol = optimize.least_squares(residuals, theta0, method="lm", xtol=1e-12, ftol=1e-12)
    return SecondOrder(math.exp(sol.x[0]), math.exp(sol.x[1]), float(sol.x[2]))


def rms_all(records: Sequence[Record]) -> float:
    return float(np.sqrt(np.mean(np.concatenate([r.y for r in records]) ** 2)))


@dataclass(frozen=True)
class OrderTrial:
    """Fit of one ARX order: errors in the unit of the force, AIC dimensionless."""

    order: int
    model: ARXModel
    one_step_rmse_N: float
    free_run_rmse_N: float
    fit_percent: float  # 100 (1 - ||y - y_free|| / ||y - mean(y)||), free run
    aic: float


def order_trials(train: Sequence[Record], test: Sequence[Record], orders=(1, 2, 3)) -> list[OrderTrial]:
    """Fit ARX models of each order on ``train`` and score them on ``test``.

    AIC = N log(V) + 2 p on the training one-step residuals (V their mean square,
    p the number of parameters); the errors are on the test records.
    """
    out = []
    for n in orders:
        model = fit_arx(train, n)
        res = np.concatenate([(model.one_step(r) - r.y)[max(n, n) :] for r in train])
        aic = len(res) * math.log(float(np.mean(res**2))) + 2 * model.n_parameters
        one = np.concatenate([(model.one_step(r) - r.y)[n:] for r in test])
        free = [model.free_run(r) for r in test]
        err = np.concatenate([f - r.y for f, r in zip(free, test, strict=True)])
        dev = np.concatenate([r.y - r.y.mean() for r in test])
        out.append(
            OrderTrial(
                n, model, float(np.sqrt(np.mean(one**2))), float(np.sqrt(np.mean(err**2))),
                float(100 * (1 - np.linalg.norm(err) / np.linalg.norm(dev))), float(aic),
            )
        )  # fmt: skip
    return out
