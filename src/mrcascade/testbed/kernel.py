"""Compiled integration core of the virtual testbed.

The physics lives in a handful of numba functions over a flat parameter vector (layout
:data:`mrcascade.testbed.params.KERNEL_LAYOUT`) and a state vector ``[y, z, q, qdot, i_eff, T]``.
:func:`advance_sample` advances one DAQ sample interval: the piston on a cubic Hermite path, the current
command held, Runge-Kutta substeps for the damper and the force lag, one thermal step; the closed-loop
engines call it directly from their own compiled loops.  :func:`simulate_batch` runs many tests.

See ``docs/testbed_kernel.md`` for the state, the sample interval and its equations.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .params import KERNEL_INDEX as _K

# Parameter indices as compile-time constants.
I_ALPHA_A = _K["alpha_a"]
I_ALPHA_B = _K["alpha_b"]
I_C0_A = _K["c0_a"]
I_C0_B = _K["c0_b"]
I_C1_A = _K["c1_a"]
I_C1_B = _K["c1_b"]
I_K0 = _K["k0"]
I_K1 = _K["k1"]
I_F0 = _K["f0"]
I_GAMMA = _K["gamma"]
I_BETA = _K["beta"]
I_A = _K["A"]
I_N = _K["n"]
I_ISAT = _K["i_sat"]
I_TAU = _K["tau_driver"]
I_WN = _K["omega_n"]
I_ZETA = _K["zeta"]
I_KDC = _K["dc_gain"]
I_CTH = _K["heat_capacity"]
I_RTH = _K["thermal_resistance"]
I_RCOIL = _K["coil_resistance"]
I_RCOIL_TC = _K["coil_temp_coeff"]
I_TAMB = _K["ambient"]
I_TREF = _K["reference"]
I_KY = _K["yield_temp_coeff"]
I_KV = _K["viscous_temp_coeff"]
I_YFLOOR = _K["yield_floor"]
I_MAXSTEP = _K["max_step"]
I_MAXTRAVEL = _K["max_travel"]

N_STATE = 6
N_OUT = 6  # force_damper, force_true, current_eff, temperature, z, y


@njit(cache=True, inline="always")
def temperature_factors(p, T):
    """The yield and viscous factors [-] at temperature ``T`` [degC]."""
    dT = T - p[I_TREF]
    return max(p[I_YFLOOR], 1.0 - p[I_KY] * dT), math.exp(-p[I_KV] * dT)


@njit(cache=True, inline="always")
def _coefficients(p, i_eff, fy, fv):
    isat = p[I_ISAT]
    th = math.tanh(i_eff / isat)  # shared by the three terms, each still a + (b isat) tanh(i / isat)
    alpha = (p[I_ALPHA_A] + p[I_ALPHA_B] * isat * th) * fy
    c0 = (p[I_C0_A] + p[I_C0_B] * isat * th) * fv
    c1 = (p[I_C1_A] + p[I_C1_B] * isat * th) * fv
    return alpha, c0, c1


@njit(cache=True)
def damper_coefficients(p, i_eff, T):
    """alpha [N/m], c0 [N s/m], c1 [N s/m] at current ``i_eff`` [A] and temperature ``T`` [degC]."""
    fy, fv = temperature_factors(p, T)
    return _coefficients(p, i_eff, fy, fv)


@njit(cache=True, inline="always")
def _rates(p, alpha, c0, c1, x, v, y, z, q, qd):
    """Time derivatives of (y, z, q, qd) and the damper force F [N]."""
    ydot = (alpha * z + c0 * v + p[I_K0] * (x - y)) / (c0 + c1)
    r = v - ydot
    az = abs(z)
    n = p[I_N]
    if n == 2.0:  # fast paths for the common integer exponents
        zn = az * az
    elif n == 1.0:
        zn = az
    else:
        zn = az**n
    # z |z|^(n-1) written as sign(z) |z|^n: defined at z = 0 for every n > 0
    zdot = -p[I_GAMMA] * abs(r) * math.copysign(zn, z) - p[I_BETA] * r * zn + p[I_A] * r
    F = c1 * ydot + p[I_K1] * x + p[I_F0]
    wn = p[I_WN]
    qdd = wn * wn * (p[I_KDC] * F - q) - 2.0 * p[I_ZETA] * wn * qd
    return ydot, zdot, qd, qdd, F


@njit(cache=True, inline="always")
def _hermite(x0, v0, x1, v1, dt, s):
    """Displacement and velocity at fraction ``s`` of the interval (cubic Hermite)."""
    s2 = s * s
    s3 = s2 * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    x = h00 * x0 + h10 * dt * v0 + h01 * x1 + h11 * dt * v1
    d00 = 6 * s2 - 6 * s
    d10 = 3 * s2 - 4 * s + 1
    d01 = -6 * s2 + 6 * s
    d11 = 3 * s2 - 2 * s
    v = (d00 * x0 + d01 * x1) / dt + d10 * v0 + d11 * v1
    return x, v


@njit(cache=True)
def damper_force(p, state, x, v):
    """Damper force [N] at the current state for piston displacement ``x`` [m], velocity ``v`` [m/s]."""
    alpha, c0, c1 = damper_coefficients(p, state[4], state[5])
    return _rates(p, alpha, c0, c1, x, v, state[0], state[1], state[2], state[3])[4]


@njit(cache=True)
def initial_state(p, x0, v0, i0, T0):
    """State at rest in the piston frame: ``y = x``, ``z = 0``, force lag settled, current ``i0``."""
    s = np.zeros(N_STATE)
    s[0] = x0
    s[4] = i0
    s[5] = T0
    F = damper_force(p, s, x0, v0)
    s[2] = p[I_KDC] * F
    return s


@njit(cache=True)
def advance_sample(p, s, x0, v0, x1, v1, i_cmd, dt):
    """Advance ``s`` in place over one DAQ interval ``dt`` [s]; return the damper force at its end [N].

    The piston moves from ``(x0, v0)`` to ``(x1, v1)`` [m, m/s] along a cubic
    Hermite curve; the current command ``i_cmd`` [A] is held over the interval.
    """
    nt = math.ceil(dt / p[I_MAXSTEP])
    nx = math.ceil(abs(x1 - x0) / p[I_MAXTRAVEL])
    nsub = max(1, nt, nx)
    h = dt / nsub
    tau = p[I_TAU]
    decay_half = math.exp(-0.5 * h / tau)
    T = s[5]
    fy, fv = temperature_factors(p, T)  # the temperature is held over the interval
    y, z, q, qd, i = s[0], s[1], s[2], s[3], s[4]
    mech_energy = 0.0
    joule_energy = 0.0
    for k in range(nsub):
        sa = k / nsub
        sm = (k + 0.5) / nsub
        sb = (k + 1.0) / nsub
        xa, va = _hermite(x0, v0, x1, v1, dt, sa)
        xm, vm = _hermite(x0, v0, x1, v1, dt, sm)
        xb, vb = _hermite(x0, v0, x1, v1, dt, sb)
        im = i_cmd + (i - i_cmd) * decay_half
        ib = i_cmd + (im - i_cmd) * decay_half
        aa, c0a, c1a = _coefficients(p, i, fy, fv)
        am, c0m, c1m = _coefficients(p, im, fy, fv)
        ab, c0b, c1b = _coefficients(p, ib, fy, fv)
        k1y, k1z, k1q, k1d, F1 = _rates(p, aa, c0a, c1a, xa, va, y, z, q, qd)
        k2y, k2z, k2q, k2d, F2 = _rates(
            p, am, c0m, c1m, xm, vm,
            y + 0.5 * h * k1y, z + 0.5 * h * k1z, q + 0.5 * h * k1q, qd + 0.5 * h * k1d,
        )  # fmt: skip
        k3y, k3z, k3q, k3d, F3 = _rates(
            p, am, c0m, c1m, xm, vm,
            y + 0.5 * h * k2y, z + 0.5 * h * k2z, q + 0.5 * h * k2q, qd + 0.5 * h * k2d,
        )  # fmt: skip
        k4y, k4z, k4q, k4d, F4 = _rates(p, ab, c0b, c1b, xb, vb, y + h * k3y, z + h * k3z, q + h * k3q, qd + h * k3d)
        y += h / 6.0 * (k1y + 2 * k2y + 2 * k3y + k4y)
        z += h / 6.0 * (k1z + 2 * k2z + 2 * k3z + k4z)
        q += h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd += h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d)
        mech_energy += h / 6.0 * (F1 * va + 2 * F2 * vm + 2 * F3 * vm + F4 * vb)
        joule_energy += h / 6.0 * (i * i + 4 * im * im + ib * ib)
        i = ib
    r_coil = p[I_RCOIL] * (1.0 + p[I_RCOIL_TC] * (T - p[I_TREF]))
    heat_in = mech_energy + joule_energy * r_coil
    heat_out = dt * (T - p[I_TAMB]) / p[I_RTH]
    s[0], s[1], s[2], s[3], s[4] = y, z, q, qd, i
    s[5] = T + (heat_in - heat_out) / p[I_CTH]
    # The force at the end of the interval, consistent with the updated state.
    return damper_force(p, s, x1, v1)


@njit(cache=True, parallel=True)
def simulate_batch(offsets, t, x, v, i_cmd, P, T0, out):
    """Open-loop response of many tests in one call (tests run in parallel).

    Parameters
    ----------
    offsets : int64 array, shape (n_tests + 1,)
        Test ``j`` occupies samples ``offsets[j]:offsets[j+1]`` of the flat arrays.
    t, x, v, i_cmd : float64 arrays, shape (n_samples,)
        Time [s], piston displacement [m], velocity [m/s], current command [A].
    P : float64 array, shape (n_tests, n_params)
        Kernel parameter vector of each test.
    T0 : float64 array, shape (n_tests,)
        Initial temperature of each test [degC].
    out : float64 array, shape (n_samples, 6)
        Filled with damper force [N], force after the lag [N], effective current [A],
        temperature [degC], Bouc-Wen z [m] and internal displacement y [m].
    """
    n_tests = offsets.shape[0] - 1
    for j in prange(n_tests):
        a = offsets[j]
        b = offsets[j + 1]
        p = P[j]
        s = initial_state(p, x[a], v[a], i_cmd[a], T0[j])
        out[a, 0] = damper_force(p, s, x[a], v[a])
        out[a, 1] = s[2]
        out[a, 2] = s[4]
        out[a, 3] = s[5]
        out[a, 4] = s[1]
        out[a, 5] = s[0]
        for k in range(a, b - 1):
            F = advance_sample(p, s, x[k], v[k], x[k + 1], v[k + 1], i_cmd[k], t[k + 1] - t[k])
            out[k + 1, 0] = F
            out[k + 1, 1] = s[2]
            out[k + 1, 2] = s[4]
            out[k + 1, 3] = s[5]
            out[k + 1, 4] = s[1]
            out[k + 1, 5] = s[0]
