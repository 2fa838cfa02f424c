"""Least-squares calibration of the testbed's damper on measured force data.

The damper parameters are fitted by free-run simulation: each measured file's
displacement and current drive the testbed (force lag included) from rest, and
the simulated force is compared with the measured one over the whole record.
The residual of file ``j`` is scaled by ``1/(RMS(F_j) sqrt(N_j))``, so the cost
is the sum over files of ``NRMSE_j**2`` and every file weighs the same however
long it is.  Positive parameters are fitted in log space, the accumulator
force ``f0`` linearly; the others stay at their configured values.  A local
optimiser (trust-region reflective) started from a few shapes of the
hysteresis (multi-start, ``CalibrationSettings.starts``) keeps the best fit.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from ..data import DamperData
from ..metrics import nrmse, rms
from ..signals import Excitation
from . import kernel
from .params import DamperParams
from .rig import Testbed

log = logging.getLogger(__name__)

LINEAR_PARAMETERS = {"f0": 100.0}  # fitted linearly, with this scale [N]
N_RANGE = (0.5, 10.0)  # admissible Bouc-Wen exponent n [-]
DIFF_STEP = 1e-4  # relative finite-difference step of the Jacobian (in fitted coordinates)


@dataclass(frozen=True)
class CalibrationSettings:
    """How the damper is fitted.

    Parameters
    ----------
    parameters : tuple of str
        Names of the :class:`DamperParams` fields to fit.
    bound_factor : float
        Positive parameters stay within ``[p0/bound_factor, p0*bound_factor]`` [-].
    max_duration_s : float
        Each measured record is cut to its first ``max_duration_s`` seconds [s].
    max_nfev : int
        Largest number of cost evaluations of each local fit (finite-difference
        Jacobian evaluations not counted).
    tolerance : float
        ``ftol`` and ``xtol`` of :func:`scipy.optimize.least_squares` [-].
    starts : tuple of dict
        Multi-start: each entry overrides damper start values for one local fit.
    """

    parameters: tuple[str, ...]
    bound_factor: float
    max_duration_s: float
    max_nfev: int
    tolerance: float
    starts: tuple[dict, ...] = ({},)

    @classmethod
    def from_mapping(cls, m: dict) -> CalibrationSettings:
        return cls(
            tuple(m["parameters"]),
            float(m["bound_factor"]),
            float(m["max_duration_s"]),
            int(m["max_nfev"]),
            float(m["tolerance"]),
            tuple(dict(d) for d in m.get("starts", [{}])) or ({},),
        )


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate`: the fitted testbed, per-file fit and optimiser record."""

    testbed: Testbed
    initial: DamperParams
    table: pd.DataFrame  # file, amplitude_mm, frequency_Hz, current_A, nrmse (and nrmse_initial)
    fit: pd.DataFrame  # test_id, time_s, force_N measured, force_model_N
    starts: tuple[StartResult, ...]  # every local fit, in the order of settings.starts
    wall_time_s: float

    @property
    def best(self) -> StartResult:
        return min(self.starts, key=lambda f: f.cost_final)


def excitations_from_measured(data: DamperData, max_duration_s: float = math.inf) -> list[Excitation]:
    """Imposed motion of each measured test: the recorded displacement, its central-difference
    derivative as the velocity (zero lag, consistent with the displacement), the nominal current."""
    out = []
    for test_id, rows in data.tests():
        rows = rows[rows["time_s"] <= rows["time_s"].iloc[0] + max_duration_s]
        t = rows["time_s"].to_numpy()
        x = rows["displacement_m"].to_numpy()
        out.append(
            Excitation(
                str(test_id), "measured", t, x, np.gradient(x, t), rows["current_cmd_A"].to_numpy(),
                {"frequency_Hz": float(rows["frequency_Hz"].iloc[0]),
                 "amplitude_m": float(rows["amplitude_m"].iloc[0]),
                 "current_level_A": float(rows["current_level_A"].iloc[0])},
            )
        )  # fmt: skip
    return out


def simulate_measured(testbed: Testbed, excitations: list[Excitation]) -> np.ndarray:
    """Free-run force [N] (after the force lag) for the measured excitations, concatenated."""
    return testbed.respond(excitations).frame["force_true_N"].to_numpy()


class ParameterSweep:
    """Free-run forces of one set of excitations under many damper parameter sets, in one
    compiled call (every (parameter set, test) pair is a parallel task), for the
    finite-difference Jacobian of the calibration."""

    def __init__(self, base: Testbed, excitations: list[Excitation]):
        self.base = base
        self.n_tests = len(excitations)
        lengths = np.array([len(e.time_s) for e in excitations])
        self.n_samples = int(lengths.sum())
        self.offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        self.inputs = [np.concatenate([getattr(e, k) for e in excitations]).astype(float)
                       for k in ("time_s", "displacement_m", "velocity_m_s", "current_cmd_A")]  # fmt: skip

    def forces(self, dampers: list[DamperParams]) -> np.ndarray:
        """Force after the lag [N], shape ``(len(dampers), n_samples)``."""
        k = len(dampers)
        offsets = np.concatenate(
            [self.offsets[:-1] + m * self.n_samples for m in range(k)] + [[k * self.n_samples]]
        ).astype(np.int64)
        P = np.repeat(np.array([self.base.replace(damper=d).kernel_vector() for d in dampers]), self.n_tests, axis=0)
        T0 = np.full(k * self.n_tests, self.base.thermal.ambient_C)
        out = np.empty((k * self.n_samples, kernel.N_OUT))
        t, x, v, i = (np.tile(a, k) for a in self.inputs)
        kernel.simulate_batch(offsets, t, x, v, i, P, T0, out)
        return out[:, 1].reshape(k, self.n_samples)


def fit_table(testbed: Testbed, data: DamperData, excitations: list[Excitation]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per-file NRMSE of ``testbed`` on ``data`` and the simulated-against-measured series."""
    sim = testbed.respond(excitations).frame
    rows, fits = [], []
    for exc in excitations:
        measured = data.test(exc.test_id)["force_N"].to_numpy()[: len(exc.time_s)]
        model = sim.loc[sim["test_id"] == exc.test_id, "force_true_N"].to_numpy()
        rows.append(
            {
                "file": f"{exc.test_id}.txt",
                "amplitude_mm": exc.meta["amplitude_m"] * 1e3,
                "frequency_Hz": exc.meta["frequency_Hz"],
                "current_A": exc.meta["current_level_A"],
                "nrmse": nrmse(model, measured),
            }
        )
        fits.append(
            pd.DataFrame({"test_id": exc.test_id, "time_s": exc.time_s, "displacement_m": exc.displacement_m,
                          "velocity_m_s": exc.velocity_m_s, "force_N": measured, "force_model_N": model})
        )  # fmt: skip
    return pd.DataFrame(rows), pd.concat(fits, ignore_index=True)


def residual_weights(excitations: list[Excitation], measured: np.ndarray) -> np.ndarray:
    lengths = [len(e.time_s) for e in excitations]
    pieces = np.split(measured, np.cumsum(lengths)[:-1])
    return np.concatenate([np.full(n, 1.0 / (math.sqrt(n) * rms(f))) for n, f in zip(lengths, pieces, strict=True)])


@dataclass(frozen=True)
class StartResult:
    """One local least-squares fit of the multi-start calibration."""

    start: dict
    damper: DamperParams
    cost_initial: float
    cost_final: float
    nfev: int
    message: str


def fit_from(
    base: Testbed, names: list[str], excitations: list[Excitation], measured: np.ndarray, settings: CalibrationSettings
) -> StartResult:
    """Local least-squares fit of ``names`` from the damper of ``base``."""
    p0 = dataclasses.asdict(base.damper)
    for n in names:
        if n not in LINEAR_PARAMETERS and p0[n] <= 0:
            raise ValueError(f"testbed.damper.{n}: start value must be positive to be fitted in log space")
    weights = residual_weights(excitations, measured)

    def unpack(theta: np.ndarray) -> DamperParams:
        values = dict(p0)
        for n, th in zip(names, theta, strict=True):
            values[n] = float(th * LINEAR_PARAMETERS[n] if n in LINEAR_PARAMETERS else math.exp(th))
        return DamperParams(**values)

    theta0 = np.array([p0[n] / LINEAR_PARAMETERS[n] if n in LINEAR_PARAMETERS else math.log(p0[n]) for n in names])
    span = math.log(settings.bound_factor)
    linear = np.array([n in LINEAR_PARAMETERS for n in names])
    lower = np.where(linear, -50.0, theta0 - span)
    upper = np.where(linear, 50.0, theta0 + span)
    if "n" in names:  # the Bouc-Wen exponent stays within the schema's range
        k = names.index("n")
        lower[k], upper[k] = max(lower[k], math.log(N_RANGE[0])), min(upper[k], math.log(N_RANGE[1]))
        theta0[k] = min(max(theta0[k], lower[k] + 1e-9), upper[k] - 1e-9)

    sweep = ParameterSweep(base, excitations)

    def residual_rows(thetas: list[np.ndarray]) -> np.ndarray:
        r = (sweep.forces([unpack(th) for th in thetas]) - measured) * weights
        return np.where(np.isfinite(r), r, 1e3)

    def residuals(theta: np.ndarray) -> np.ndarray:
        return residual_rows([theta])[0]

    def jacobian(theta: np.ndarray) -> np.ndarray:
        # Forward differences (as scipy's '2-point'), all perturbed runs in one parallel call;
        # a step that would leave the bounds is taken backwards.
        h = DIFF_STEP * np.maximum(1.0, np.abs(theta))
        h = np.where(theta + h > upper, -h, h)
        thetas = [theta] + [theta + h[j] * np.eye(len(theta))[j] for j in range(len(theta))]
        rows = residual_rows(thetas)
        return ((rows[1:] - rows[0]) / h[:, None]).T

    r0 = residuals(theta0)
    sol = least_squares(
        residuals, theta0, jac=jacobian, bounds=(lower, upper), method="trf", x_scale=1.0,
        ftol=settings.tolerance, xtol=settings.tolerance, max_nfev=settings.max_nfev,
    )  # fmt: skip
    return StartResult({}, unpack(sol.x), 0.5 * float(r0 @ r0), float(sol.cost), int(sol.nfev), str(sol.message))


def calibrate(base: Testbed, data: DamperData, settings: CalibrationSettings) -> CalibrationResult:
    """Fit ``settings.parameters`` of ``base.damper`` to the measured ``data`` (see module docs).

    Multi-start: one local fit from the damper of ``base`` with each entry of
    ``settings.starts`` applied over it; the fit of least cost is kept.
    """
    t_start = time.perf_counter()
    names = list(settings.parameters)
    unknown = [n for n in names if n not in DamperParams.UNITS]
    if unknown:
        raise KeyError(f"calibration.parameters: unknown damper parameter(s) {unknown}")
    excitations = excitations_from_measured(data, settings.max_duration_s)
    measured = np.concatenate([data.test(e.test_id)["force_N"].to_numpy()[: len(e.time_s)] for e in excitations])
    fits = []
    for k, overrides in enumerate(settings.starts):
        start_damper = dataclasses.replace(base.damper, **overrides)
        fit = dataclasses.replace(
            fit_from(base.replace(damper=start_damper), names, excitations, measured, settings), start=dict(overrides)
        )
        log.info("calibration start %d %s: cost %.4g -> %.4g in %d evaluations: %s",
                 k, overrides, fit.cost_initial, fit.cost_final, fit.nfev, fit.message)  # fmt: skip
        fits.append(fit)
    best = min(fits, key=lambda f: f.cost_final)
    fitted = base.replace(damper=best.damper)
    table, series = fit_table(fitted, data, excitations)
    initial = base.replace(damper=dataclasses.replace(base.damper, **best.start))
    table["nrmse_initial"] = fit_table(initial, data, excitations)[0]["nrmse"].to_numpy()
    wall = time.perf_counter() - t_start
    log.info("calibration: best start %s, cost %.4g, %.1f s", best.start, best.cost_final, wall)
    return CalibrationResult(fitted, initial.damper, table, series, tuple(fits), wall)


def measured_validation(testbed: Testbed, data: DamperData, calibration_files: list[str]) -> pd.DataFrame:
    """Free-run NRMSE of the testbed's force on every measured file (whole records)."""
    calibrated = {Path(f).name for f in calibration_files}
    excitations = excitations_from_measured(data)
    sim = testbed.respond(excitations).frame
    rows = []
    for exc in excitations:
        model = sim.loc[sim["test_id"] == exc.test_id, "force_true_N"].to_numpy()
        measured = data.test(exc.test_id)["force_N"].to_numpy()
        rows.append(
            {
                "file": f"{exc.test_id}.txt",
                "amplitude_mm": exc.meta["amplitude_m"] * 1e3,
                "frequency_Hz": exc.meta["frequency_Hz"],
                "current_A": exc.meta["current_level_A"],
                "nrmse_testbed": nrmse(model, measured),
                "in_calibration": f"{exc.test_id}.txt" in calibrated,
            }
        )
    return pd.DataFrame(rows)
