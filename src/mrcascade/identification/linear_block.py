"""Least-squares identification of the Hammerstein model's linear dynamic block.

The linear block maps the static block's output ``u`` [N] to the damping force ``y`` [N].  It is
identified by an ARX fit by linear least squares (:func:`fit_arx`), converted to continuous time by
inverting the zero-order hold (:func:`zoh_to_continuous`), then optionally refined as a continuous
second-order output-error model (:func:`fit_output_error`, :class:`SecondOrder`).  Every model reports
its one-step and free-run errors; the free-run error is the one the model is judged by.

See ``docs/linear_block.md`` for the two steps and their equations.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd
from numba import njit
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
        with warnings.catch_warnings():
            # Only the poles are used.  The numerator of a converted model may have a rounding-level leading
            # coefficient (e.g. the continuous equivalent of an exactly second-order ARX model), over which
            # scipy warns that the zeros "may be meaningless" while it computes the poles.
            warnings.simplefilter("ignore", signal.BadCoefficients)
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
        return self.response(rec.u, rec.dt)

    def foh_matrices(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Exact first-order-hold discretisation of the paper's form (2) at sample time ``dt`` [s]:
        ``x[k+1] = Phi x[k] + G0 u[k] + G1 (u[k+1] - u[k])``, ``y = C x``."""
        ss = self.paper_state_space()
        A, B, C = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C))
        M = np.zeros((4, 4))
        M[:2, :2], M[:2, 2:3], M[2, 3] = A * dt, B * dt, 1.0
        E = linalg.expm(M)
        return E[:2, :2], E[:2, 2], E[:2, 3], C[0]

    def response(self, u: np.ndarray, dt: float, starts: np.ndarray | None = None) -> np.ndarray:
        """Output [N] for the input ``u`` [N] sampled every ``dt`` [s] (first-order hold); each
        segment beginning at an index of ``starts`` (default: only 0) starts at the steady state
        of its first input."""
        u = np.ascontiguousarray(u, dtype=float)
        starts = np.zeros(1, dtype=np.int64) if starts is None else np.asarray(starts, dtype=np.int64)
        Phi, G0, G1, C = self.foh_matrices(dt)
        x_ss = np.array([1.0 / self.natural_frequency_rad_s**2, 0.0])
        out = np.empty_like(u)
        _foh_run(Phi, G0, G1, C, x_ss, u, np.append(starts, len(u)), out)
        return out


@njit(cache=True)
def _foh_run(Phi, G0, G1, C, x_ss, u, bounds, out):
    for s in range(len(bounds) - 1):
        a, b = bounds[s], bounds[s + 1]
        x0, x1 = x_ss[0] * u[a], x_ss[1] * u[a]
        for k in range(a, b):
            out[k] = C[0] * x0 + C[1] * x1
            if k + 1 < b:
                du = u[k + 1] - u[k]
                n0 = Phi[0, 0] * x0 + Phi[0, 1] * x1 + G0[0] * u[k] + G1[0] * du
                n1 = Phi[1, 0] * x0 + Phi[1, 1] * x1 + G0[1] * u[k] + G1[1] * du
                x0, x1 = n0, n1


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


# --- identification from the current-step tests ---------------------------------------------------------------------


@dataclass(frozen=True)
class QuasiStaticSettings:
    """How the static block's output is reconstructed on the current-step tests.

    Parameters
    ----------
    settle_s : float
        Samples at least this long after a change of the commanded current are taken as settled [s].
    reversal_skip_s : float
        Each constant-speed leg is used from this long after its start [s].
    speed_fraction : float
        Samples faster than this fraction of the test's median speed belong to a constant-speed leg [-].
    degree : int
        Degree of the polynomial in the coil current of the static map [-].
    """

    settle_s: float = 0.03
    reversal_skip_s: float = 0.05
    speed_fraction: float = 0.9
    degree: int = 3

    @classmethod
    def from_mapping(cls, m) -> QuasiStaticSettings:
        return cls(float(m["settle_s"]), float(m["reversal_skip_s"]), float(m["speed_fraction"]), int(m["degree"]))


def _static_basis(current: np.ndarray, displacement: np.ndarray, degree: int) -> np.ndarray:
    return np.column_stack([current**p for p in range(degree + 1)] + [displacement])


@dataclass(frozen=True)
class StepRecords:
    """Records of the linear block built from the current-step tests.

    Attributes
    ----------
    records : list of Record
        One record per constant-speed leg: reconstructed static force ``u`` [N] and measured force ``y`` [N].
    test_ids : list of str
        The test each record comes from.
    map_rms_N : dict
        RMS residual of the static map on the settled samples, per ``"{test_id}/{direction}"`` [N].
    """

    records: list[Record]
    test_ids: list[str]
    map_rms_N: dict[str, float]


def step_records(frame: pd.DataFrame, settings: QuasiStaticSettings) -> StepRecords:
    """Reconstruct the static block's output on current-step tests at constant piston speed.

    On each test and stroke direction the settled force is fitted by least squares as a polynomial
    in the measured coil current (``current_eff_A``, the driver's output) plus a term linear in the
    displacement (the accumulator and the slow drift of the force along a leg).  That map, applied
    to every sample of the leg, is the static block's output ``u``; the measured force is ``y``.
    """
    recs, ids, rms = [], [], {}
    for test_id, g in frame.groupby("test_id", sort=False):
        t = g["time_s"].to_numpy(dtype=float)
        dt = float(np.median(np.diff(t)))
        v = g["velocity_m_s"].to_numpy(dtype=float)
        cmd = g["current_cmd_A"].to_numpy(dtype=float)
        cur = g["current_eff_A"].to_numpy(dtype=float)
        x = g["displacement_m"].to_numpy(dtype=float)
        y = g["force_N"].to_numpy(dtype=float)
        if np.isnan(cur).any():
            raise ValueError(f"test {test_id}: current_eff_A (measured coil current) is missing")
        fast = np.abs(v) > settings.speed_fraction * np.median(np.abs(v))
        direction = np.where(fast, np.sign(v), 0.0)
        change = np.flatnonzero(np.diff(cmd) != 0) + 1
        last_change = np.zeros(len(t), dtype=int)
        last_change[change] = change
        last_change = np.maximum.accumulate(last_change)
        settled = (np.arange(len(t)) - last_change) * dt >= settings.settle_s
        edges = np.concatenate([[0], np.flatnonzero(np.diff(direction) != 0) + 1, [len(t)]])
        skip = round(settings.reversal_skip_s / dt)
        for s, name in ((1.0, "extension"), (-1.0, "compression")):
            use = (direction == s) & settled
            if use.sum() < 10 * (settings.degree + 2):
                raise ValueError(f"test {test_id}: too few settled samples in {name} for the static map")
            Phi = _static_basis(cur[use], x[use], settings.degree)
            coef, *_ = np.linalg.lstsq(Phi, y[use], rcond=None)
            rms[f"{test_id}/{name}"] = float(np.sqrt(np.mean((y[use] - Phi @ coef) ** 2)))
            for a, b in itertools.pairwise(edges):
                if direction[a] != s or b - (a + skip) < 100:
                    continue
                sl = slice(a + skip, b)
                recs.append(Record(_static_basis(cur[sl], x[sl], settings.degree) @ coef, y[sl], dt))
                ids.append(str(test_id))
    if not recs:
        raise ValueError("no constant-speed legs long enough to identify the linear block")
    return StepRecords(recs, ids, rms)


@dataclass(frozen=True, eq=False)
class LinearBlockIdentification:
    """Order trials (ARX, alternate legs for training and test) and the second-order block used downstream."""

    records: StepRecords
    trials: list[OrderTrial]
    arx: ARXModel
    arx_second_order: SecondOrder
    model: SecondOrder  # output-error refinement of the second-order ARX model

    @property
    def preferred_order(self) -> int:
        """Order with the smallest free-run error on the test legs."""
        return min(self.trials, key=lambda tr: tr.free_run_rmse_N).order


def identify_linear_block(
    frame: pd.DataFrame, settings: QuasiStaticSettings, orders=(1, 2, 3)
) -> LinearBlockIdentification:
    """Least-squares identification of ``G(s)`` from current-step tests (see :func:`step_records`).

    ARX models of each order are fitted on alternate legs and scored on the others; the
    second-order ARX model of all legs, converted to continuous time (ZOH inverse), starts an
    output-error refinement, which is the model used downstream.
    """
    sr = step_records(frame, settings)
    trials = order_trials(sr.records[::2], sr.records[1::2], orders)
    arx = fit_arx(sr.records, 2)
    start = SecondOrder.from_tf(arx.continuous_tf())
    return LinearBlockIdentification(sr, trials, arx, start, fit_output_error(sr.records, start))


# --------------------------------------------------------------------------- the tables of the identification


def linear_block_table(ident, truth, ref: pd.DataFrame) -> pd.DataFrame:
    """The identified linear block beside the paper's G(s) and the testbed's true force dynamics.

    ``ident`` is a :class:`~mrcascade.identification.linear_block.LinearBlockIdentification`,
    ``truth`` the testbed's :class:`~mrcascade.testbed.params.ForceDynamicsParams`.  Columns:
    ``numerator`` [1/s^2], ``den_s1`` [1/s], ``den_s0`` [1/s^2] of ``num / (s^2 + den_s1 s + den_s0)``;
    ``natural_frequency_rad_s``, ``damping_ratio``, ``dc_gain``; the paper's state-space form (2)
    built with python-control, ``x1' = x2, x2' = ss_a x1 + ss_b x2 + u, y = ss_c x1``; and the
    relative errors of ``wn`` and ``zeta`` against the testbed's true values.
    """
    from ..tables import reference

    num, s1, s0 = (reference(ref, k) for k in ("eq1_numerator", "eq1_den_s1", "eq1_den_s0"))
    paper = SecondOrder(math.sqrt(s0), s1 / (2 * math.sqrt(s0)), num / s0)
    models = [
        ("paper, Eq. (1)", paper),
        ("testbed (true)", SecondOrder(truth.natural_frequency_rad_s, truth.damping_ratio, truth.dc_gain)),
        ("ARX order 2, ZOH inverse", ident.arx_second_order),
        ("output error, order 2 (used)", ident.model),
    ]
    rows = []
    for name, m in models:
        ss = m.paper_state_space()
        A, C = np.asarray(ss.A), np.asarray(ss.C)
        rows.append({
            "model": name, "numerator": float(C[0, 0]), "den_s1": float(-A[1, 1]), "den_s0": float(-A[1, 0]),
            "natural_frequency_rad_s": m.natural_frequency_rad_s, "damping_ratio": m.damping_ratio,
            "dc_gain": m.dc_gain, "ss_a": float(A[1, 0]), "ss_b": float(A[1, 1]), "ss_c": float(C[0, 0]),
            "wn_rel_error_vs_testbed": m.natural_frequency_rad_s / truth.natural_frequency_rad_s - 1,
            "zeta_rel_error_vs_testbed": m.damping_ratio / truth.damping_ratio - 1,
        })  # fmt: skip
    return pd.DataFrame(rows)


def linear_block_orders(ident) -> pd.DataFrame:
    """ARX order trial: errors on the test legs [N], free-run fit [%] and AIC (dimensionless)."""
    best = ident.preferred_order
    return pd.DataFrame([{
        "order": tr.order, "n_parameters": tr.model.n_parameters, "one_step_rmse_N": tr.one_step_rmse_N,
        "free_run_rmse_N": tr.free_run_rmse_N, "fit_percent": tr.fit_percent, "aic": tr.aic,
        "preferred": tr.order == best,
    } for tr in ident.trials])  # fmt: skip
