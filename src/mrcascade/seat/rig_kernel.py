"""The seat rig's compiled loop: the plant every step, the DAQ at its rate, the controller at its own rate.

:func:`rig_kernel` runs a batch of rig runs in parallel (one run per thread task).  Every loop step the seat
and the testbed's damper advance; every ``n_daq`` steps the DAQ samples the piston (:mod:`.sensors`); every
``n_control`` steps the controller runs: the upper level's demand, its projection on the force band and its
shaping, the lower level's current, the observer.  The networks' memories (their previous force and current)
advance once per model period.  The loop, its rates and the one force band are in ``docs/seat_rig.md``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from ..control import kernels as kn
from ..control.barrier_smc import barrier_smc_update
from ..control.lower import lower_current, lower_demand, lower_start
from ..testbed import kernel as tk
from .sensors import D_ZI0, D_ZI1, daq_sample

__all__ = ["KERNEL_OUTPUTS", "rig_kernel"]

# Quantities the kernel can write, in this order (rows of ``out`` through ``rowmap``).
KERNEL_OUTPUTS: tuple[str, ...] = (
    "x_s", "v_s", "a_s", "stroke", "piston_v", "x_meas", "v_meas", "f_des", "f_proj", "f_smc", "force",
    "force_meas", "force_damper", "band_lo", "band_hi", "current_cmd", "current_eff", "temperature", "u0", "u1",
    "u2", "u", "x1_hat", "x2_hat", "sigma", "gain",
)  # fmt: skip
# Integer settings (``ki``) and float settings (``kf``) of the kernel.
(K_NCONTROL, K_NDAQ, K_NMODEL, K_MEASURED, K_PROJECT, K_BAND) = range(6)
(F_DT, F_DTC, F_LAG, F_WF, F_OFFSET, F_MASS, F_KS, F_CP, F_ILO, F_IHI, F_KINIT) = range(11)

_smc_update = njit(cache=True)(barrier_smc_update)


@njit(cache=True, inline="always")
def _clip(f, lo, hi):
    """``f`` limited to the band between ``lo`` and ``hi`` (in either order)."""
    return min(max(f, min(lo, hi)), max(lo, hi))


@njit(cache=True, inline="always")
def _store(out, rowmap, r, k, values):
    for j in range(len(values)):
        row = rowmap[j]
        if row >= 0:
            out[row, r, k] = values[j]


@njit(cache=True, parallel=True)
def rig_kernel(
    key, ki, kf, dc, P, T0, params, current0, smc, n_state, Ao, Bo, L, c_o, a_o, Wf1, bf1, wf2, bf2, Wi1, bi1, wi2,
    bi2, xb, vb, ab, noise, rowmap, out,
):  # fmt: skip
    """Run every rig run (``docs/seat_rig.md``); ``out[rowmap[j], r, k]`` receives :data:`KERNEL_OUTPUTS` ``[j]``."""
    numba.literally(key)
    n_runs, n = xb.shape
    n_control, n_daq, n_model = ki[K_NCONTROL], ki[K_NDAQ], ki[K_NMODEL]
    measured, project = ki[K_MEASURED] != 0, ki[K_PROJECT] != 0
    dt, dtc, lag_gain, wf, i_lo, i_hi = kf[F_DT], kf[F_DTC], kf[F_LAG], kf[F_WF], kf[F_ILO], kf[F_IHI]
    for r in prange(n_runs):
        p, prm = P[r], params[r]
        x_s, v_s = xb[r, 0], vb[r, 0]  # at rest: the seat on its spring over the base, the damper settled
        x, v = 0.0, 0.0
        state = np.zeros(n_state)
        sig = np.zeros(len(kn.SIG_NAMES))
        diag = np.zeros(len(kn.DIAG_NAMES))
        sig[kn.SIG_ILO], sig[kn.SIG_IHI], sig[kn.SIG_BAND] = i_lo, i_hi, 1.0 if ki[K_BAND] != 0 else 0.0
        sig[kn.SIG_DT] = dtc
        i_cmd = current0[r]
        s = tk.initial_state(p, x, v, i_cmd, T0[r])
        q = s[2]
        f_damper = tk.damper_force(p, s, x, v)
        pre = np.empty(Wf1.shape[0])
        xq, vf = round(x / dc[0]) * dc[0] if dc[0] > 0 else x, v  # the DAQ settled on the start
        z1, z2, xm, vm = dc[D_ZI0] * v, dc[D_ZI1] * v, xq, vf
        # the networks' memories, their values of the last model period: the force at the applied current, the
        # current, and the forces of the band (the model run on its own output at the lowest / highest current)
        f_prev, i_prev, f_hat, lo_prev, hi_prev = q, i_cmd, q, q, q
        i_hat, fresh = math.nan, True  # the current f_hat was computed at, and whether pre changed since
        fa, fb, f_band, f_lag, f_des, f_smc, sigma, gain = q, q, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        o1, o2 = (-q / a_o if a_o != 0.0 else 0.0), 0.0
        h1, h2, u, ym = o1, o2, 0.0, q
        k_a, reached = kf[F_KINIT], False
        rf, drf = 0.0, 0.0  # reference filter: the demand and its rate for the law
        for k in range(n):
            if measured and k % n_daq == 0 and k > 0:
                xq, vf, z1, z2 = daq_sample(dc, x, xq, z1, z2)
            if k % n_control == 0:
                new_sample = k % n_model == 0
                if new_sample and k > 0:
                    f_prev, i_prev, lo_prev, hi_prev = f_hat, i_cmd, fa, fb
                if new_sample or not measured:
                    xm, vm = (xq, vf) if measured else (x, v)
                    fa = kn.network4(Wf1, bf1, wf2, bf2, i_lo, xm, vm, lo_prev)  # the force band (one for all)
                    fb = kn.network4(Wf1, bf1, wf2, bf2, i_hi, xm, vm, hi_prev)
                    kn.forward_pre(Wf1, bf1, xm, vm, f_prev, pre)
                    fresh = True
                ym = q + kf[F_OFFSET] + noise[r, k]
                f_smc, _, _, _, sigma, gain, k_a, reached, _ = _smc_update(
                    smc, k_a, reached, x_s, v_s, xb[r, k], vb[r, k], ab[r, k]
                )
                f_band = _clip(f_smc, fa, fb) if project else f_smc
                if k == 0:
                    f_lag = f_band
                f_lag += lag_gain * (f_band - f_lag)  # first-order shaping of the demand (lag_gain = 1: none)
                f_des = _clip(f_lag, fa, fb) if project else f_lag  # the lag must not leave the band (E28, E30)
                h1, h2 = o1, o2
                sig[kn.SIG_REF], sig[kn.SIG_YMEAS], sig[kn.SIG_X1H], sig[kn.SIG_X2H] = f_des, ym, h1, h2
                if k == 0:
                    rf = f_des
                    lower_start(key, prm, state, sig)
                ddrf = wf * wf * (f_des - rf) - 2.0 * wf * drf
                sig[kn.SIG_DREF], sig[kn.SIG_DDREF] = drf, ddrf
                diag[:] = 0.0
                u = lower_demand(key, prm, state, sig, diag)
                sig[kn.SIG_X], sig[kn.SIG_V], sig[kn.SIG_FLO], sig[kn.SIG_FHI] = xm, vm, fa, fb
                sig[kn.SIG_ILAST] = i_prev
                i_cmd = lower_current(key, prm, state, u, sig, diag, Wi1, bi1, wi2, bi2)
                if fresh or i_cmd != i_hat:  # the forward network's force at the applied current
                    f_hat, i_hat, fresh = kn.forward_at(Wf1, pre, wf2, bf2, i_cmd), i_cmd, False
                o1, o2 = kn.observer_step(Ao, Bo, L, c_o, o1, o2, f_hat, ym)
                rf, drf = rf + dtc * drf, drf + dtc * ddrf
            a_s = (-kf[F_KS] * x - kf[F_CP] * v - q) / kf[F_MASS]
            _store(out, rowmap, r, k, (x_s, v_s, a_s, x, v, xm, vm, f_des, f_band, f_smc, q, ym, f_damper, fa, fb,
                                       i_cmd, s[4], s[5], diag[kn.DIAG_U0], diag[kn.DIAG_U1], diag[kn.DIAG_U2], u, h1,
                                       h2, sigma, gain))  # fmt: skip
            if k + 1 < n:
                v_s = v_s + dt * a_s
                x_s = x_s + dt * v_s
                x1, v1 = x_s - xb[r, k + 1], v_s - vb[r, k + 1]
                f_damper = tk.advance_sample(p, s, x, v, x1, v1, i_cmd, dt)
                x, v, q = x1, v1, s[2]
