"""An independent reference solution of the testbed physics, for verification.

Plain Python right-hand side of the six-state ODE (the same equations as
:mod:`mrcascade.testbed.kernel`, written separately and with the temperature
as a continuous state) integrated by :func:`scipy.integrate.solve_ivp`.  Slow,
and meant for tests and benchmarks that check the compiled kernel.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..signals import Excitation
from .rig import Testbed

# Absolute tolerances per state at rtol = 1: m, m, N, N/s, A, K.
STATE_SCALES = np.array([0.05, 3e-3, 5e3, 1e6, 1.0, 100.0])


def reference_response(
    tb: Testbed,
    exc: Excitation,
    x_of_t,
    v_of_t,
    segments,
    rtol: float = 1e-10,
    atol=(1e-12, 1e-13, 1e-8, 1e-5, 1e-12, 1e-10),
    method: str = "LSODA",
):
    """States ``(n, 6)`` and damper force ``(n,)`` at the samples of ``exc``, and the number of
    right-hand-side evaluations.

    Parameters
    ----------
    x_of_t, v_of_t : callable
        Piston displacement [m] and velocity [m/s] as functions of time [s].
    segments : list of (int, int, float)
        (start index, end index, current command [A]) with the command constant on each;
        the solver restarts at every boundary so that no step straddles a command change.
    rtol, atol : float, sequence
        Tolerances of :func:`scipy.integrate.solve_ivp` (atol per state: m, m, N, N/s, A, K).
    """
    d, th, fd = tb.damper, tb.thermal, tb.force_dynamics
    tau = tb.driver.time_constant_s
    wn, zeta, kdc = fd.natural_frequency_rad_s, fd.damping_ratio, fd.dc_gain

    def coefficients(i, T):
        dT = T - th.reference_C
        fy = max(th.yield_floor, 1.0 - th.yield_temp_coeff_1_K * dT)
        fv = math.exp(-th.viscous_temp_coeff_1_K * dT)

        def sat(a, b):
            return a + b * d.i_sat * math.tanh(i / d.i_sat)

        return sat(d.alpha_a, d.alpha_b) * fy, sat(d.c0_a, d.c0_b) * fv, sat(d.c1_a, d.c1_b) * fv

    def damper(t, s):
        y, z, _, _, i, T = s
        x, v = x_of_t(t), v_of_t(t)
        alpha, c0, c1 = coefficients(i, T)
        ydot = (alpha * z + c0 * v + d.k0 * (x - y)) / (c0 + c1)
        return ydot, c1 * ydot + d.k1 * x + d.f0, x, v

    def rhs(t, s, i_cmd):
        _, z, q, qd, i, T = s
        ydot, F, _, v = damper(t, s)
        r = v - ydot
        az = abs(z)
        zdot = -d.gamma * abs(r) * z * az ** (d.n - 1) - d.beta * r * az**d.n + d.A * r
        qdd = wn**2 * (kdc * F - q) - 2 * zeta * wn * qd
        r_coil = th.coil_resistance_ohm * (1 + th.coil_temp_coeff_1_K * (T - th.reference_C))
        Tdot = (i * i * r_coil + F * v - (T - th.ambient_C) / th.thermal_resistance_K_W) / th.heat_capacity_J_K
        return [ydot, zdot, qd, qdd, (i_cmd - i) / tau, Tdot]

    t = exc.time_s
    s0 = np.array([x_of_t(t[0]), 0.0, 0.0, 0.0, exc.current_cmd_A[0], th.ambient_C])
    s0[2] = kdc * damper(t[0], s0)[1]
    states = np.empty((len(t), 6))
    states[0] = s0
    nfev = 0
    for a, b, i_cmd in segments:
        sol = solve_ivp(
            rhs, (t[a], t[b]), s0, method=method, t_eval=t[a : b + 1], rtol=rtol, atol=list(atol), args=(i_cmd,)
        )
        if not sol.success:
            raise RuntimeError(sol.message)
        nfev += sol.nfev
        states[a : b + 1] = sol.y.T
        s0 = sol.y[:, -1]
    force = np.array([damper(tk, sk)[1] for tk, sk in zip(t, states, strict=True)])
    return states, force, nfev
