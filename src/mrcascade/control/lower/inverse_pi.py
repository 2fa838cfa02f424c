"""The inverse model with PI force feedback, a classic MR baseline: the inverse network behind the force band
fed ``u = F* + kp e + ki integral(e)``, ``e = F* - F`` on the measured force, with conditional integration
(no integration while the current saturates and the error would wind the integral further).

The gains follow a stated design rule, not a tuning: the PI loop around the design plant ``G(s) / (tau s + 1)``
(the identified linear block and the current driver's lag) crosses over where that plant's phase is
``crossover_plant_phase_deg``, with the phase margin ``phase_margin_deg`` (:func:`pi_gains`,
``docs/controllers.md``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy import optimize

from .. import kernels as kn
from .registry import ControllerContext, LowerLevel, register

INTEGRAL, SATURATED = range(2)  # the state: error integral [N s], saturation of the last current


def pi_gains(plant, driver_time_constant_s: float, crossover_plant_phase_deg: float,
             phase_margin_deg: float) -> tuple[float, float, float]:  # fmt: skip
    """``(kp [-], ki [1/s], crossover [rad/s])`` of the PI design rule (module docstring) on the design plant
    ``c / (s^2 - b s - a) / (tau s + 1)`` of ``plant`` (:class:`~mrcascade.control.triple_step.PlantModel`)."""
    tau = float(driver_time_constant_s)

    def gain(w: float) -> float:
        return plant.c / math.hypot(-plant.a - w * w, -plant.b * w) / math.hypot(1.0, w * tau)

    def phase(w: float) -> float:  # unwrapped, from 0 down to -270 deg
        return -math.atan2(-plant.b * w, -plant.a - w * w) - math.atan(w * tau)

    target = math.radians(crossover_plant_phase_deg)
    wn = math.sqrt(-plant.a)
    if not -1.5 * math.pi < target < 0.0:
        raise ValueError(f"crossover_plant_phase_deg must lie in (-270, 0), got {crossover_plant_phase_deg}")
    wc = optimize.brentq(lambda w: phase(w) - target, 1e-6 * wn, 1e3 * wn)
    theta = math.radians(-180.0 + phase_margin_deg) - phase(wc)  # the PI's own phase at the crossover
    if not -math.pi / 2 < theta < 0.0:
        raise ValueError(
            f"no PI with positive gains gives a {phase_margin_deg} deg margin at a plant phase of "
            f"{crossover_plant_phase_deg} deg (the PI would need {math.degrees(theta):.1f} deg)"
        )
    magnitude = 1.0 / gain(wc)
    return magnitude * math.cos(theta), -wc * magnitude * math.sin(theta), wc


def parameters(context: ControllerContext) -> np.ndarray:
    cfg = context.settings.get("inverse_pi", {})
    missing = [k for k in ("driver_time_constant_s", "crossover_plant_phase_deg", "phase_margin_deg") if k not in cfg]
    if missing:
        raise ValueError(f"controller inverse_pi needs the settings control.lower_levels.inverse_pi: {missing}")
    kp, ki, _ = pi_gains(context.law.plant, float(cfg["driver_time_constant_s"]),
                         float(cfg["crossover_plant_phase_deg"]), float(cfg["phase_margin_deg"]))  # fmt: skip
    return np.array([kp, ki])


@njit(cache=True)
def start(p, s, sig):
    pass


@njit(cache=True)
def demand(p, s, sig, diag):
    e = sig[kn.SIG_REF] - sig[kn.SIG_YMEAS]
    u2 = p[0] * e + p[1] * s[INTEGRAL]
    de = sig[kn.SIG_DT] * e
    if s[SATURATED] != 0.0 and p[1] * de * u2 > 0.0:  # conditional integration while saturated
        de = 0.0
    s[INTEGRAL] += de
    diag[kn.DIAG_U2] = u2
    return sig[kn.SIG_REF] + u2


@njit(cache=True)
def current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    i_now, saturated = kn.inverse_step(u, sig, Wi1, bi1, wi2, bi2)
    s[SATURATED] = 1.0 if saturated else 0.0
    return i_now


INVERSE_PI = register(LowerLevel(name="inverse_pi", label="inverse model + PI", n_state=2, parameters=parameters,
                                 start=start, demand=demand, current=current, color="C4", linestyle="--"))  # fmt: skip
