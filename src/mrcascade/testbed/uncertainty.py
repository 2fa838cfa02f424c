"""The calibration's parameter uncertainty, and testbeds drawn from it: the Monte Carlo's model-plant mismatch.

At the calibration optimum the weighted residuals ``r`` (:mod:`.calibration`) and their Jacobian ``J`` in the
fitted coordinates (log of a positive parameter, ``f0 / 100 N``) give the Gauss-Newton covariance
``s^2 (J^T J)^-1``, ``s^2 = r.r / (m - p)``.  The residuals of a free-run fit are strongly correlated from
sample to sample, so ``m`` samples carry far less information than ``m`` independent ones: with
``inflation="autocorrelation"`` the covariance is multiplied by ``m / m_eff``, ``m_eff = m (1 - rho) / (1 + rho)``
for the mean lag-one autocorrelation ``rho`` of the residuals (an AR(1) effective sample size).  A parameter
whose standard deviation exceeds one unit of its coordinate (a factor ``e`` for a log) is not identified by the
data: it is held at its calibrated value and the covariance of the others is recomputed without it
(``docs/monte_carlo.md``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..data import DamperData, atomic_write
from .calibration import (
    DIFF_STEP,
    LINEAR_PARAMETERS,
    CalibrationSettings,
    ParameterSweep,
    excitations_from_measured,
    residual_weights,
)
from .params import DamperParams
from .rig import Testbed

__all__ = ["INFLATIONS", "ParameterUncertainty", "calibration_uncertainty"]

INFLATIONS: tuple[str, ...] = ("autocorrelation", "none")
UNIDENTIFIED_SD = 1.0  # a standard deviation above this, in the fitted coordinate, holds the parameter


def _to_theta(name: str, value: float) -> float:
    return value / LINEAR_PARAMETERS[name] if name in LINEAR_PARAMETERS else math.log(value)


def _from_theta(name: str, theta: float) -> float:
    return theta * LINEAR_PARAMETERS[name] if name in LINEAR_PARAMETERS else math.exp(theta)


@dataclass(frozen=True, eq=False)
class ParameterUncertainty:
    """The calibrated damper parameters' covariance in the fitted coordinates.

    Parameters
    ----------
    names : tuple of str
        The perturbed parameters (fields of :class:`~mrcascade.testbed.params.DamperParams`).
    theta : numpy.ndarray
        Their calibrated values in the fitted coordinates (log [-], or ``f0 / 100 N``).
    covariance : numpy.ndarray
        Covariance of ``theta`` (inflation included).
    held : dict
        Fitted parameters held at their calibrated value, with the standard deviation that held them.
    inflation : float
        Factor applied to the Gauss-Newton covariance [-] (1: none).
    residual_lag1 : float
        Mean lag-one autocorrelation of the residuals [-].
    samples : int
        Number of residuals [-].
    """

    names: tuple[str, ...]
    theta: np.ndarray
    covariance: np.ndarray
    held: dict
    inflation: float
    residual_lag1: float
    samples: int

    def draw(self, testbed: Testbed, rng: np.random.Generator) -> Testbed:
        """``testbed`` with its damper's parameters drawn from ``N(theta, covariance)`` (Cholesky factor times
        standard normals from ``rng``)."""
        if not self.names:
            return testbed
        chol = np.linalg.cholesky(self.covariance)
        theta = self.theta + chol @ rng.standard_normal(len(self.names))
        values = {n: _from_theta(n, float(t)) for n, t in zip(self.names, theta, strict=True)}
        return testbed.replace(damper=dataclasses.replace(testbed.damper, **values))

    def table(self, damper: DamperParams) -> pd.DataFrame:
        """One row per fitted parameter: its calibrated value [SI], the standard deviation in its fitted
        coordinate, whether it is held and why."""
        sd = dict(zip(self.names, np.sqrt(np.diag(self.covariance)), strict=True))
        rows = []
        for name in (*self.names, *self.held):
            rows.append(
                {
                    "parameter": name,
                    "value": float(getattr(damper, name)),
                    "unit": DamperParams.UNITS[name],
                    "coordinate": "linear / 100 N" if name in LINEAR_PARAMETERS else "log",
                    "sd": float(sd.get(name, self.held.get(name, math.nan))),
                    "held": name in self.held,
                }
            )
        return pd.DataFrame(rows)

    def to_dict(self) -> dict:
        return {"names": list(self.names), "theta": self.theta.tolist(), "covariance": self.covariance.tolist(),
                "held": dict(self.held), "inflation": self.inflation, "residual_lag1": self.residual_lag1,
                "samples": self.samples}  # fmt: skip

    def save(self, path: str | os.PathLike) -> Path:
        with atomic_write(path) as tmp:
            tmp.write_text(json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n")
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike) -> ParameterUncertainty:
        """Read a file written by :meth:`save`; ``ValueError`` naming the file and the key when malformed."""
        try:
            d = json.loads(Path(path).read_bytes())
            names = tuple(str(n) for n in d["names"])
            theta = np.asarray(d["theta"], dtype=float)
            cov = np.asarray(d["covariance"], dtype=float).reshape(len(names), len(names))
            out = cls(names, theta, cov, {str(k): float(v) for k, v in d["held"].items()}, float(d["inflation"]),
                      float(d["residual_lag1"]), int(d["samples"]))  # fmt: skip
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{path}: not a parameter-uncertainty file ({type(exc).__name__}: {exc})") from exc
        unknown = [n for n in names if n not in DamperParams.UNITS]
        if unknown or theta.shape != (len(names),) or not np.all(np.isfinite(cov)):
            raise ValueError(f"{path}: key names/theta/covariance: unknown or inconsistent parameters {unknown}")
        return out


def _jacobian(sweep: ParameterSweep, damper: DamperParams, names: list[str], theta: np.ndarray, measured, weights):
    """Weighted residuals at ``theta`` and their central-difference Jacobian (one parallel call)."""
    h = DIFF_STEP * np.maximum(1.0, np.abs(theta))
    eye = np.eye(len(names))
    steps = [h[j] * eye[j] for j in range(len(names))]
    thetas = [theta, *(theta + s for s in steps), *(theta - s for s in steps)]
    dampers = [dataclasses.replace(damper, **{n: _from_theta(n, float(t)) for n, t in zip(names, th, strict=True)})
               for th in thetas]  # fmt: skip
    rows = (sweep.forces(dampers) - measured) * weights
    p = len(names)
    return rows[0], ((rows[1 : p + 1] - rows[p + 1 :]) / (2 * h[:, None])).T


def calibration_uncertainty(testbed: Testbed, data: DamperData, settings: CalibrationSettings,
                            inflation: str = "autocorrelation") -> ParameterUncertainty:  # fmt: skip
    """The covariance of the calibrated ``testbed``'s fitted parameters on the calibration ``data`` (module docs)."""
    if inflation not in INFLATIONS:
        raise ValueError(f"inflation must be one of {INFLATIONS}, got {inflation!r}")
    excitations = excitations_from_measured(data, settings.max_duration_s)
    measured = np.concatenate([data.test(e.test_id)["force_N"].to_numpy()[: len(e.time_s)] for e in excitations])
    weights = residual_weights(excitations, measured)
    sweep = ParameterSweep(testbed, excitations)
    names = list(settings.parameters)
    theta = np.array([_to_theta(n, getattr(testbed.damper, n)) for n in names])
    r, J = _jacobian(sweep, testbed.damper, names, theta, measured, weights)
    m = r.size
    pieces = np.split(r, np.cumsum([len(e.time_s) for e in excitations])[:-1])
    rho = float(np.mean([np.corrcoef(q[:-1], q[1:])[0, 1] for q in pieces]))
    factor = (1 + rho) / (1 - rho) if inflation == "autocorrelation" else 1.0
    held: dict[str, float] = {}
    keep = list(range(len(names)))
    while keep:
        Jk = J[:, keep]
        cov = factor * float(r @ r) / (m - len(keep)) * np.linalg.pinv(Jk.T @ Jk)
        sd = np.sqrt(np.diag(cov))
        worst = int(np.argmax(sd))
        if sd[worst] <= UNIDENTIFIED_SD:
            break
        held[names[keep[worst]]] = float(sd[worst])
        keep.pop(worst)
    cov = 0.5 * (cov + cov.T) if keep else np.zeros((0, 0))
    return ParameterUncertainty(tuple(names[k] for k in keep), theta[keep], cov, held, factor, rho, m)
