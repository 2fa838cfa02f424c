"""The state observer of the closed loops: exact zero-order-hold discretisation and the predictor gain.

The law's two states are estimated by a Luenberger observer in predictor form on the controller's model
of the linear block, ``x_hat+ = Ad x_hat + Bd F_hat + L (y_meas - c x1_hat)``, its poles placed at a
multiple of the law's two fastest error poles.  The Section 4 engine (:mod:`mrcascade.control.engine`)
and the seat rig (:mod:`mrcascade.seat.rig`) both use it.  See ``docs/engine.md`` for the loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy import linalg

from .triple_step import PlantModel, TripleStepLaw, error_poles

__all__ = ["ObserverDesign", "observer_gain", "zoh_matrices"]


def zoh_matrices(plant: PlantModel, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of the plant form (3) at ``dt``: ``expm([[A, B], [0, 0]] dt)``.

    Parameters
    ----------
    plant : PlantModel
        ``a`` [1/s^2], ``b`` [1/s], ``c`` [1/s^2].
    dt : float
        Sample time [s].

    Returns
    -------
    tuple of numpy.ndarray
        ``Ad`` (2, 2) [-, s; 1/s, -] and ``Bd`` (2,) [s^2, s]: ``x[k+1] = Ad x[k] + Bd u[k]``.
    """
    M = np.zeros((3, 3))
    M[0, 1], M[1, 0], M[1, 1], M[1, 2] = 1.0, plant.a, plant.b, 1.0
    E = linalg.expm(M * float(dt))
    return np.ascontiguousarray(E[:2, :2]), np.ascontiguousarray(E[:2, 2])


@dataclass(frozen=True, eq=False)
class ObserverDesign:
    """Gain and poles of the predictor observer ``x_hat+ = Ad x_hat + Bd F_hat + L (y - c x1_hat)``.

    Parameters
    ----------
    gain : numpy.ndarray, shape (2,)
        ``L`` [N s^2 / N, N s / N] = [s^2, s].
    continuous_poles : numpy.ndarray, shape (2,)
        Target poles ``factor p`` [rad/s].
    discrete_poles : numpy.ndarray, shape (2,)
        Eigenvalues of ``Ad - L c`` [-], ``exp(factor p dt)``.
    pole_factor : float
        Multiple of the law's error poles [-].
    """

    gain: np.ndarray
    continuous_poles: np.ndarray
    discrete_poles: np.ndarray
    pole_factor: float


def observer_gain(law: TripleStepLaw, pole_factor: float = 2.0) -> ObserverDesign:
    """Luenberger gain placing the observer poles at ``pole_factor`` times the law's two fastest poles.

    The law's error dynamics ``s^3 + kd s^2 + kp s + ki`` (:func:`~mrcascade.control.triple_step.error_poles`)
    have, with the paper's gains, a slow integral pole (about -1.6 rad/s) and two fast ones (about
    -2000 and -2500 rad/s); the two-state observer takes the two of largest magnitude, scaled by
    ``pole_factor``, and maps them to ``exp(s dt)`` at the law's sample time.

    Parameters
    ----------
    law : TripleStepLaw
        The law: its plant model (``a`` [1/s^2], ``b`` [1/s], ``c`` [1/s^2]), gains and ``dt`` [s].
    pole_factor : float
        Multiple of the law's poles [-], > 0 (e.g. 2-5: faster than the loop, slower than the rate).

    Returns
    -------
    ObserverDesign
    """
    factor = float(pole_factor)
    if not (math.isfinite(factor) and factor > 0.0):
        raise ValueError(f"pole_factor must be finite and > 0, got {pole_factor}")
    p = error_poles(law.gains, law.form)
    fast = factor * p[np.argsort(-np.abs(p))][:2]
    z = np.exp(fast * law.dt)
    Ad, _ = zoh_matrices(law.plant, law.dt)
    C = np.array([[law.plant.c, 0.0]])
    L = np.asarray(control.acker(Ad.T, C.T, z), dtype=float).ravel()
    return ObserverDesign(L, fast, z, factor)
