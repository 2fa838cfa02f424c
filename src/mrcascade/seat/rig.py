"""The seat-suspension rig in closed loop on the virtual testbed, one batched numba kernel.

The rig (Fig. 13 of the paper): the seat and its occupant on a spring above the cab floor, the MR
damper between them, the damper being the calibrated virtual testbed -- not the Hammerstein model the
controllers were designed on -- so heating it creates a genuine model-plant mismatch.  Every control
step the barrier SMC (:mod:`mrcascade.control.barrier_smc`) computes the desired force, shaped to the
forward network's force band, a lower-level controller (:mod:`mrcascade.control.lower`) turns it into a
current, the testbed advances and the seat follows (semi-implicit Euler).  The controllers know the
seat, base and piston states exactly; only the force is measured, with offset and noise.

See ``docs/seat_rig.md`` for the control step, the shaping of the desired force and its derivatives.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numba
import numpy as np
import pandas as pd
from numba import njit, prange

from ..control import kernels as kn
from ..control.barrier_smc import BarrierSMC, barrier_smc_update
from ..control.lower import ControllerContext, controller, lower_current, lower_demand, lower_start
from ..control.observer import observer_gain, zoh_matrices
from ..control.triple_step import TripleStepLaw
from ..identification.bpnet import BPNetwork
from ..testbed import kernel as tk
from ..testbed.rig import Testbed
from .vehicle import BaseMotion

__all__ = ["RIG_OUTPUTS", "RigResponse", "SeatRig", "simulate_rig"]

RIG_OUTPUTS: dict[str, str] = {
    # kernel row -> column of RigResponse.frame(), with its unit
    "x_s": "seat_displacement_m", "v_s": "seat_velocity_m_s", "a_s": "seat_acceleration_m_s2",
    "stroke": "stroke_m", "piston_v": "piston_velocity_m_s", "f_des": "force_desired_N", "f_smc": "force_smc_N",
    "force": "force_N", "force_meas": "force_meas_N", "force_damper": "force_damper_N", "current_cmd": "current_cmd_A",
    "current_eff": "current_eff_A", "temperature": "temperature_C", "u0": "u0_N", "u1": "u1_N", "u2": "u2_N",
    "u": "u_N", "x1_hat": "x1_hat_Ns2", "x2_hat": "x2_hat_Ns", "sigma": "sigma_m_s", "gain": "smc_gain_m_s2",
}  # fmt: skip
_smc_update = njit(cache=True)(barrier_smc_update)
(R_XS, R_VS, R_AS, R_STROKE, R_PV, R_FDES, R_FSMC, R_F, R_FM, R_FD, R_IC, R_IE, R_T, R_U0, R_U1, R_U2, R_U, R_X1, R_X2,
 R_SIG, R_GAIN) = range(len(RIG_OUTPUTS))  # fmt: skip


@dataclass(frozen=True)
class SeatRig:
    """Seat parameters of the rig.

    Parameters
    ----------
    mass_kg : float
        Seat plus occupant [kg].
    natural_frequency_Hz : float
        ``sqrt(k / m) / (2 pi)`` [Hz]; sets the spring ``k``.
    parasitic_damping_Ns_m : float
        Friction-like linear damping of the seat mechanism [N s/m].
    """

    mass_kg: float
    natural_frequency_Hz: float
    parasitic_damping_Ns_m: float = 0.0

    def __post_init__(self):
        if not (self.mass_kg > 0 and self.natural_frequency_Hz > 0 and self.parasitic_damping_Ns_m >= 0):
            raise ValueError("mass_kg and natural_frequency_Hz must be > 0, parasitic_damping_Ns_m >= 0")

    @property
    def stiffness_N_m(self) -> float:
        """Seat spring ``m (2 pi f)^2`` [N/m]."""
        return self.mass_kg * (2 * math.pi * self.natural_frequency_Hz) ** 2

    @classmethod
    def from_mapping(cls, m: Mapping[str, float]) -> SeatRig:
        return cls(float(m["mass_kg"]), float(m["natural_frequency_Hz"]), float(m.get("parasitic_damping_Ns_m", 0.0)))


@dataclass(frozen=True, eq=False)
class RigResponse:
    """Signals of a batch of rig runs, every array of shape (runs, n) at the control rate (see
    :data:`RIG_OUTPUTS` for the names and units), with the base motion they ran on."""

    time_s: np.ndarray
    signals: dict[str, np.ndarray]
    base_displacement_m: np.ndarray
    base_velocity_m_s: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def n_runs(self) -> int:
        return int(self.signals["force"].shape[0])

    def frame(self, run: int = 0) -> pd.DataFrame:
        """One run as a frame: ``time_s``, ``base_displacement_m``, ``base_velocity_m_s`` and every signal."""
        cols = {"time_s": self.time_s, "base_displacement_m": self.base_displacement_m[run],
                "base_velocity_m_s": self.base_velocity_m_s[run]}  # fmt: skip
        cols.update({col: self.signals[name][run] for name, col in RIG_OUTPUTS.items()})
        return pd.DataFrame(cols)


@njit(cache=True, parallel=True)
def _rig_kernel(
    key, band, project, lag_gain, n_factor, dt, P, T0, current0, m, ks, cp, smc, k_init, params, n_state, Ao, Bo, c_o,
    a_o, L, wf, Wf1, bf1, wf2, bf2, Wi1, bi1, wi2, bi2, i_lo, i_hi, xb, vb, ab, noise, offset, out,
):  # fmt: skip
    numba.literally(key)
    n_runs, n = xb.shape
    for r in prange(n_runs):
        p = P[r]
        # start at rest: seat on its spring over the base, damper force settled at zero piston speed
        x_s, v_s = xb[r, 0], vb[r, 0]
        x, v = x_s - xb[r, 0], v_s - vb[r, 0]
        state = np.zeros(n_state)
        sig = np.zeros(len(kn.SIG_NAMES))
        diag = np.zeros(len(kn.DIAG_NAMES))
        sig[kn.SIG_ILO], sig[kn.SIG_IHI], sig[kn.SIG_BAND], sig[kn.SIG_DT] = i_lo, i_hi, 1.0 if band else 0.0, dt
        i_cmd = current0
        s = tk.initial_state(p, x, v, i_cmd, T0[r])
        q = s[2]
        pre = np.empty(Wf1.shape[0])
        f_mem = np.full(n_factor, q)
        i_mem = np.full(n_factor, i_cmd)
        lo_mem = np.full(n_factor, q)
        hi_mem = np.full(n_factor, q)
        o1 = -q / a_o if a_o != 0.0 else 0.0
        o2 = 0.0
        k_a, reached = k_init, False
        rf, drf = 0.0, 0.0  # reference filter states (F* estimate and its rate)
        f_lag = 0.0
        started = False
        for k in range(n):
            x, v = x_s - xb[r, k], v_s - vb[r, k]
            ym = q + offset + noise[r, k]
            f_smc, _, _, _, sigma, gain, k_a, reached, _ = _smc_update(
                smc, k_a, reached, x_s, v_s, xb[r, k], vb[r, k], ab[r, k]
            )
            slot = k % n_factor
            # the model's force along this motion under a constant lowest / highest current (their own
            # delay lines): the band the desired force is projected on
            lo_run = kn.network4(Wf1, bf1, wf2, bf2, i_lo, x, v, lo_mem[slot])
            hi_run = kn.network4(Wf1, bf1, wf2, bf2, i_hi, x, v, hi_mem[slot])
            lo_mem[slot], hi_mem[slot] = lo_run, hi_run
            f_band = min(max(f_smc, min(lo_run, hi_run)), max(lo_run, hi_run)) if project else f_smc
            if not started:
                f_lag = f_band
            f_lag += lag_gain * (f_band - f_lag)  # first-order shaping of the demand (lag_gain = 1: none)
            # the shaped demand is limited to the band again: the lag must not carry it outside (E28, E30)
            f_des = min(max(f_lag, min(lo_run, hi_run)), max(lo_run, hi_run)) if project else f_lag
            kn.forward_pre(Wf1, bf1, x, v, f_mem[slot], pre)
            fa = kn.forward_at(Wf1, pre, wf2, bf2, i_lo)
            fb = kn.forward_at(Wf1, pre, wf2, bf2, i_hi)
            sig[kn.SIG_REF], sig[kn.SIG_YMEAS], sig[kn.SIG_X1H], sig[kn.SIG_X2H] = f_des, ym, o1, o2
            if not started:
                rf, started = f_des, True
                lower_start(key, params, state, sig)
            ddrf = wf * wf * (f_des - rf) - 2.0 * wf * drf
            sig[kn.SIG_DREF], sig[kn.SIG_DDREF] = drf, ddrf
            diag[:] = 0.0
            u = lower_demand(key, params, state, sig, diag)
            sig[kn.SIG_X], sig[kn.SIG_V], sig[kn.SIG_FLO], sig[kn.SIG_FHI] = x, v, fa, fb
            sig[kn.SIG_ILAST] = i_mem[slot]
            i_cmd = lower_current(key, params, state, u, sig, diag, Wi1, bi1, wi2, bi2)
            F_hat = kn.forward_at(Wf1, pre, wf2, bf2, i_cmd)
            i_mem[slot] = i_cmd
            f_mem[slot] = F_hat
            # seat and base over the step, then the damper along the piston's path
            a_s = (-ks * (x_s - xb[r, k]) - cp * (v_s - vb[r, k]) - q) / m
            f_damper = tk.damper_force(p, s, x, v)
            u0, u1, u2 = diag[kn.DIAG_U0], diag[kn.DIAG_U1], diag[kn.DIAG_U2]
            kn.store(out, r, k, (x_s, v_s, a_s, x, v, f_des, f_smc, q, ym, f_damper, i_cmd, s[4], s[5], u0, u1, u2, u,
                                 o1, o2, sigma, gain))  # fmt: skip
            o1, o2 = kn.observer_step(Ao, Bo, L, c_o, o1, o2, F_hat, ym)
            rf, drf = rf + dt * drf, drf + dt * ddrf
            if k + 1 < n:
                v_s = v_s + dt * a_s
                x_s = x_s + dt * v_s
                x1, v1 = x_s - xb[r, k + 1], v_s - vb[r, k + 1]
                tk.advance_sample(p, s, x, v, x1, v1, i_cmd, dt)
                q = s[2]


def simulate_rig(
    testbed: Testbed, rig: SeatRig, smc: BarrierSMC, law: TripleStepLaw, forward_net: BPNetwork,
    inverse_net: BPNetwork, model_rate_factor: int, base: list[BaseMotion], *, lower: str,
    initial_temperature_C, passive_current_A: float = 0.5, i_range_A=(0.0, 1.0), band_limit: bool = True,
    reference_filter_Hz: float = 100.0, observer_pole_factor: float = 2.0, force_noise_N=None,
    force_offset_N: float = 0.0, project_desired: bool = True, desired_lag_s: float = 0.0,
    context: ControllerContext | None = None,
) -> RigResponse:  # fmt: skip
    """Run the rig over each base motion (one run each, in parallel), with one lower level.

    Parameters
    ----------
    testbed : Testbed
        The damper (parameters at the reference temperature; the thermal model heats it).
    rig : SeatRig
        Seat mass [kg], natural frequency [Hz], parasitic damping [N s/m].
    smc : BarrierSMC
        The upper level; its ``dt`` must equal the law's [s].
    law : TripleStepLaw
        The triple-step law at the control rate; its plant model is the observer's.
    forward_net, inverse_net : BPNetwork
        Forward static block (current, displacement, velocity, previous force) and inverse network.
    model_rate_factor : int
        Control steps per model sample [-].
    base : list of BaseMotion
        One base motion per run, all of the same length, sampled at ``law.dt``.
    lower : str
        A registered lower-level controller (:mod:`mrcascade.control.lower`): ``passive`` (a constant
        current), ``olc_im`` (the inverse model alone), ``cascade`` (triple-step plus inverse model) ...
    initial_temperature_C : float or array_like
        Damper temperature at the start of each run [degC].
    passive_current_A : float
        Current of the passive baseline [A].
    i_range_A : (float, float)
        Admissible current [A].
    band_limit : bool
        Force band of the forward network in front of the inverse network (ERRATA.md, E22).
    reference_filter_Hz : float
        Bandwidth of the state-variable filter giving ``y*'`` and ``y*''`` [Hz].
    observer_pole_factor : float
        Observer poles as a multiple of the law's fast poles [-].
    force_noise_N : array_like, shape (runs, n), optional
        Load-cell noise [N].
    force_offset_N : float
        Load-cell offset [N].
    project_desired : bool
        Limit the SMC's force to the band the forward network predicts along the motion under a
        constant lowest and highest current (ERRATA.md, E28).
    desired_lag_s : float
        Time constant of a first-order lag shaping the (limited) desired force [s], whose output is
        limited to the band again when ``project_desired``; 0: none (E30).
    context : ControllerContext, optional
        What the controller's parameters are built from; by default the law, ``i_range_A`` and
        ``passive_current_A``.
    """
    ctrl = controller(lower)
    if abs(smc.dt - law.dt) > 1e-15:
        raise ValueError(f"the SMC's dt ({smc.dt}) must equal the law's ({law.dt})")
    if not base:
        raise ValueError("at least one base motion is needed")
    n = base[0].time_s.size
    if any(b.time_s.size != n for b in base):
        raise ValueError("all base motions must have the same length")
    if not np.allclose(np.diff(base[0].time_s), law.dt, rtol=1e-9):
        raise ValueError(f"the base motion must be sampled at the control step {law.dt} s")
    n_runs = len(base)
    xb = np.ascontiguousarray(np.vstack([b.displacement_m for b in base]))
    vb = np.ascontiguousarray(np.vstack([b.velocity_m_s for b in base]))
    ab = np.ascontiguousarray(np.vstack([b.acceleration_m_s2 for b in base]))
    noise = np.zeros((n_runs, n)) if force_noise_N is None else np.ascontiguousarray(force_noise_N, dtype=float)
    if noise.shape != (n_runs, n):
        raise ValueError(f"force_noise_N must have shape {(n_runs, n)}, got {noise.shape}")
    T0 = np.broadcast_to(np.asarray(initial_temperature_C, dtype=float), (n_runs,)).copy()
    P = np.ascontiguousarray(np.tile(testbed.kernel_vector(), (n_runs, 1)))
    Ao, Bo = zoh_matrices(law.plant, law.dt)
    L = observer_gain(law, observer_pole_factor).gain
    i_lo, i_hi = (float(i) for i in i_range_A)
    if not (math.isfinite(desired_lag_s) and desired_lag_s >= 0):
        raise ValueError(f"desired_lag_s must be finite and >= 0, got {desired_lag_s}")
    lag_gain = 1.0 - math.exp(-law.dt / desired_lag_s) if desired_lag_s > 0 else 1.0
    if context is None:
        context = ControllerContext(law, (i_lo, i_hi), float(passive_current_A))
    out = np.empty((len(RIG_OUTPUTS), n_runs, n))
    _rig_kernel(
        ctrl.key, bool(band_limit), bool(project_desired), lag_gain, int(model_rate_factor), float(law.dt), P, T0,
        ctrl.start_current(context), rig.mass_kg, rig.stiffness_N_m, rig.parasitic_damping_Ns_m, smc.coefficients(),
        smc.gains.k_init, ctrl.parameter_vector(context), ctrl.n_state, Ao, Bo, law.plant.c, law.plant.a,
        np.ascontiguousarray(L), 2 * math.pi * float(reference_filter_Hz), *forward_net.kernel_arrays(4, "forward_net"),
        *inverse_net.kernel_arrays(4, "inverse_net"), i_lo, i_hi, xb, vb, ab, noise, float(force_offset_N), out,
    )  # fmt: skip
    return RigResponse(base[0].time_s, {name: out[k] for k, name in enumerate(RIG_OUTPUTS)}, xb, vb)
