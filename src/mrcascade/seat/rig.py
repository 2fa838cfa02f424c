"""The seat-suspension rig in closed loop on the virtual testbed: its settings, its response, the batched call.

The rig (Fig. 13 of the paper): the seat and its occupant on a spring above the cab floor, the MR damper between
them, the damper being the calibrated virtual testbed -- not the Hammerstein model the controllers were designed
on -- so heating it, or perturbing its parameters, creates a genuine model-plant mismatch.  The loop itself is
compiled (:mod:`.rig_kernel`); the models in it see the DAQ's signals (:mod:`.sensors`).

See ``docs/seat_rig.md`` for the loop, its rates, the force band and the shaping of the desired force.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..control.barrier_smc import BarrierSMC
from ..control.lower import ControllerContext, controller, keyed_call
from ..control.observer import observer_gain, zoh_matrices
from ..control.rates import steps_per_period
from ..control.triple_step import TripleStepLaw
from ..identification.bpnet import BPNetwork
from ..testbed.rig import Testbed
from .rig_kernel import (
    F_CP,
    F_DT,
    F_DTC,
    F_IHI,
    F_ILO,
    F_KINIT,
    F_KS,
    F_LAG,
    F_MASS,
    F_OFFSET,
    F_WF,
    K_BAND,
    K_MEASURED,
    K_NCONTROL,
    K_NDAQ,
    K_NMODEL,
    K_PROJECT,
    KERNEL_OUTPUTS,
    rig_kernel,
)
from .sensors import DaqChain
from .vehicle import BaseMotion

__all__ = ["RIG_OUTPUTS", "RigResponse", "SeatRig", "simulate_rig"]

RIG_OUTPUTS: dict[str, str] = {
    # kernel quantity -> column of RigResponse.frame(), with its unit
    "x_s": "seat_displacement_m", "v_s": "seat_velocity_m_s", "a_s": "seat_acceleration_m_s2",
    "stroke": "stroke_m", "piston_v": "piston_velocity_m_s", "x_meas": "displacement_meas_m",
    "v_meas": "velocity_meas_m_s", "f_des": "force_desired_N", "f_proj": "force_projected_N",
    "f_smc": "force_smc_N", "force": "force_N", "force_meas": "force_meas_N", "force_damper": "force_damper_N",
    "band_lo": "band_low_current_N", "band_hi": "band_high_current_N", "current_cmd": "current_cmd_A",
    "current_eff": "current_eff_A", "temperature": "temperature_C", "u0": "u0_N", "u1": "u1_N", "u2": "u2_N",
    "u": "u_N", "x1_hat": "x1_hat_Ns2", "x2_hat": "x2_hat_Ns", "sigma": "sigma_m_s", "gain": "smc_gain_m_s2",
}  # fmt: skip
assert tuple(RIG_OUTPUTS) == KERNEL_OUTPUTS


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
    """Signals of a batch of rig runs, every array of shape (runs, n) at the loop's step (see :data:`RIG_OUTPUTS`
    for the names and units; a call may have asked for some of them only), with the base motion they ran on."""

    time_s: np.ndarray
    signals: dict[str, np.ndarray]
    base_displacement_m: np.ndarray
    base_velocity_m_s: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def n_runs(self) -> int:
        return int(self.base_displacement_m.shape[0])

    def frame(self, run: int = 0) -> pd.DataFrame:
        """One run as a frame: ``time_s``, ``base_displacement_m``, ``base_velocity_m_s`` and every signal."""
        cols = {"time_s": self.time_s, "base_displacement_m": self.base_displacement_m[run],
                "base_velocity_m_s": self.base_velocity_m_s[run]}  # fmt: skip
        cols.update({col: self.signals[name][run] for name, col in RIG_OUTPUTS.items() if name in self.signals})
        return pd.DataFrame(cols)


def _per_run(value, n_runs: int, name: str) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=float), (n_runs,)).copy()
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def _base_arrays(base: list[BaseMotion], dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not base:
        raise ValueError("at least one base motion is needed")
    n = base[0].time_s.size
    if any(b.time_s.size != n for b in base):
        raise ValueError("all base motions must have the same length")
    if not np.allclose(np.diff(base[0].time_s), dt, rtol=1e-9):
        raise ValueError(f"the base motion must be sampled at the loop's step {dt} s")
    return tuple(np.ascontiguousarray(np.vstack([getattr(b, k) for b in base]))
                 for k in ("displacement_m", "velocity_m_s", "acceleration_m_s2"))  # fmt: skip


def _testbed_parameters(testbed: Testbed | Sequence[Testbed], n_runs: int) -> np.ndarray:
    beds = [testbed] * n_runs if isinstance(testbed, Testbed) else list(testbed)
    if len(beds) != n_runs:
        raise ValueError(f"one testbed per run is needed: {len(beds)} testbeds for {n_runs} runs")
    return np.ascontiguousarray(np.vstack([b.kernel_vector() for b in beds]))


def _row_map(outputs: Sequence[str] | None) -> tuple[np.ndarray, list[str]]:
    names = list(KERNEL_OUTPUTS if outputs is None else outputs)
    unknown = sorted(set(names) - set(KERNEL_OUTPUTS))
    if unknown:
        raise ValueError(f"unknown rig outputs {unknown}; known: {list(KERNEL_OUTPUTS)}")
    rowmap = np.full(len(KERNEL_OUTPUTS), -1, dtype=np.int64)
    for row, name in enumerate(names):
        rowmap[KERNEL_OUTPUTS.index(name)] = row
    return rowmap, names


def simulate_rig(
    testbed: Testbed | Sequence[Testbed], rig: SeatRig, smc: BarrierSMC, law: TripleStepLaw, forward_net: BPNetwork,
    inverse_net: BPNetwork, model_rate_factor: int, base: list[BaseMotion], *, lower: str, initial_temperature_C,
    passive_current_A=0.5, i_range_A=(0.0, 1.0), band_limit: bool = True, reference_filter_Hz: float = 100.0,
    observer_pole_factor: float = 2.0, force_noise_N=None, force_offset_N: float = 0.0, project_desired: bool = True,
    desired_lag_s: float = 0.0, context: ControllerContext | None = None, sensors: DaqChain | None = None,
    outputs: Sequence[str] | None = None,
) -> RigResponse:  # fmt: skip
    """Run the rig over each base motion (one run each, in parallel), with one lower level.

    Parameters
    ----------
    testbed : Testbed or sequence of Testbed
        The damper (parameters at the reference temperature; the thermal model heats it), or one per run.
    rig : SeatRig
        Seat mass [kg], natural frequency [Hz], parasitic damping [N s/m].
    smc : BarrierSMC
        The upper level; run at the lower level's rate (its ``dt`` is replaced by the controller's period).
    law : TripleStepLaw
        The triple-step law at the loop's step ``law.dt`` [s], the step of the plant and of ``base``; a lower
        level with its own rate (:meth:`~mrcascade.control.lower.LowerLevel.control_law`) runs every whole
        number of steps.
    forward_net, inverse_net : BPNetwork
        Forward static block (current, displacement, velocity, previous force) and inverse network.
    model_rate_factor : int
        Loop steps per model sample (the networks' sample time) [-].
    base : list of BaseMotion
        One base motion per run, all of the same length, sampled at ``law.dt``.
    lower : str
        A registered lower-level controller (:mod:`mrcascade.control.lower`).
    initial_temperature_C : float or array_like
        Damper temperature at the start of each run [degC].
    passive_current_A : float or array_like
        Current of the passive baseline [A], or one per run.
    i_range_A : (float, float)
        Admissible current [A].
    band_limit : bool
        Force band of the forward network in front of the inverse network (ERRATA.md, E22).
    reference_filter_Hz : float
        Bandwidth of the state-variable filter giving ``y*'`` and ``y*''`` [Hz].
    observer_pole_factor : float
        Observer poles as a multiple of the controller law's fast poles [-].
    force_noise_N : array_like, shape (runs, n), optional
        Load-cell noise [N], read at the control steps.
    force_offset_N : float
        Load-cell offset [N].
    project_desired : bool
        Limit the SMC's force to the force band (ERRATA.md, E28).
    desired_lag_s : float
        Time constant of a first-order lag shaping the (limited) desired force [s], whose output is limited
        to the band again when ``project_desired``; 0: none (E30).
    context : ControllerContext, optional
        What the controller's parameters are built from; by default the law, ``i_range_A`` and
        ``passive_current_A``.  Its ``passive_current_A`` is replaced by each run's.
    sensors : DaqChain, optional
        What the models see: the DAQ's signals, or with ``measured=False`` or None the true piston motion.
    outputs : sequence of str, optional
        The quantities to keep (:data:`RIG_OUTPUTS` keys); all by default.
    """
    ctrl = controller(lower)
    dt = float(law.dt)
    xb, vb, ab = _base_arrays(base, dt)
    n_runs, n = xb.shape
    noise = np.zeros((n_runs, n)) if force_noise_N is None else np.ascontiguousarray(force_noise_N, dtype=float)
    if noise.shape != (n_runs, n):
        raise ValueError(f"force_noise_N must have shape {(n_runs, n)}, got {noise.shape}")
    i_lo, i_hi = (float(i) for i in i_range_A)
    if not (math.isfinite(desired_lag_s) and desired_lag_s >= 0):
        raise ValueError(f"desired_lag_s must be finite and >= 0, got {desired_lag_s}")
    if context is None:
        context = ControllerContext(law, (i_lo, i_hi), 0.0)
    passive = _per_run(passive_current_A, n_runs, "passive_current_A")
    contexts = [replace(context, passive_current_A=float(c)) for c in passive]
    own = ctrl.control_law(context)  # the law at the controller's rate
    dtc = float(own.dt)
    n_control = steps_per_period(dtc, dt, f"controller {lower}")
    daq = sensors if sensors is not None else DaqChain(False, 1.0 / dtc, 0.0, np.ones(3), np.ones(3), np.zeros(2))
    n_daq = steps_per_period(1.0 / daq.rate_Hz, dt, "the DAQ") if daq.measured else n_control
    n_model = int(model_rate_factor)
    if n_model % n_control or n_daq % n_control or (daq.measured and n_model % n_daq):
        raise ValueError(
            f"controller {lower}: the model period ({n_model} steps) and the DAQ period ({n_daq}) must "
            f"be whole multiples of the control period ({n_control}), the model period of the DAQ's"
        )
    ki = np.zeros(6, dtype=np.int64)
    ki[[K_NCONTROL, K_NDAQ, K_NMODEL, K_MEASURED, K_PROJECT, K_BAND]] = (
        n_control, n_daq, n_model, int(daq.measured), int(bool(project_desired)), int(bool(band_limit)))  # fmt: skip
    kf = np.zeros(11)
    kf[[F_DT, F_DTC, F_LAG, F_WF, F_OFFSET, F_MASS, F_KS, F_CP, F_ILO, F_IHI, F_KINIT]] = (
        dt, dtc, 1.0 - math.exp(-dtc / desired_lag_s) if desired_lag_s > 0 else 1.0,
        2 * math.pi * float(reference_filter_Hz), float(force_offset_N), rig.mass_kg, rig.stiffness_N_m,
        rig.parasitic_damping_Ns_m, i_lo, i_hi, smc.gains.k_init,
    )  # fmt: skip
    params = np.ascontiguousarray(np.vstack([ctrl.parameter_vector(c) for c in contexts]))
    current0 = np.array([ctrl.start_current(c) for c in contexts])
    Ao, Bo = zoh_matrices(own.plant, dtc)
    L = observer_gain(own, observer_pole_factor).gain
    rowmap, names = _row_map(outputs)
    out = np.empty((len(names), n_runs, n))
    keyed_call(
        rig_kernel, ctrl.key, ki, kf, daq.constants(), _testbed_parameters(testbed, n_runs),
        _per_run(initial_temperature_C, n_runs, "initial_temperature_C"), params, current0,
        replace(smc, dt=dtc).coefficients(), ctrl.n_state, Ao, Bo, np.ascontiguousarray(L), own.plant.c, own.plant.a,
        *forward_net.kernel_arrays(4, "forward_net"), *inverse_net.kernel_arrays(4, "inverse_net"), xb, vb, ab, noise,
        rowmap, out,
    )  # fmt: skip
    return RigResponse(base[0].time_s, {name: out[k] for k, name in enumerate(names)}, xb, vb)
