"""Multi-rate closed-loop simulation of the cascaded controller (Sections 3-4), one batched numba kernel.

The law, the linear block and the observer run at the control rate ``dt_c``; the forward and inverse
networks at the model rate ``dt_m = N dt_c`` they were trained at, their outputs held between model
samples (``network_update="hold"``) or run at every step through a one-model-period delay line
(``"delay_line"``), optionally behind the forward network's force band (``band_limit``).
:func:`simulate_closed_loop` runs a batch of runs from rest on the Hammerstein model and returns a
:class:`ClosedLoopResponse`; the observer is designed by :mod:`mrcascade.control.observer`.

See ``docs/engine.md`` for the loop and its equations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
import pandas as pd
from numba import njit, prange

from ..identification.bpnet import BPNetwork
from ..identification.linear_block import SecondOrder
from . import kernels as kn
from .lower import ControllerContext, keyed_call, lower_current, lower_demand, lower_start
from .lower import controller as registered_controller
from .observer import observer_gain, zoh_matrices
from .rates import steps_per_period
from .triple_step import PlantModel, TripleStepLaw

__all__ = [
    "INVERSE_MODES",
    "OBSERVERS",
    "OUTPUTS",
    "STATIC_MODES",
    "ClosedLoopResponse",
    "simulate_closed_loop",
]

Controller = str  # the name of a registered lower-level controller (mrcascade.control.lower)
InverseMode = Literal["network", "none"]
Observer = Literal["model", "exact"]
StaticMode = Literal["network", "pass"]
NetworkUpdate = Literal["hold", "delay_line"]

INVERSE_MODES: tuple[str, ...] = ("network", "none")
OBSERVERS: tuple[str, ...] = ("model", "exact")
STATIC_MODES: tuple[str, ...] = ("network", "pass")
NETWORK_UPDATES: tuple[str, ...] = ("hold", "delay_line")

# Rows of the kernel's output array, in this order.
OUTPUTS: tuple[str, ...] = ("y", "y_meas", "e", "u0", "u1", "u2", "u", "current", "force", "x1_hat", "x2_hat")
_Y, _YM, _E, _U0, _U1, _U2, _U, _I, _F, _X1H, _X2H = range(len(OUTPUTS))

# Columns of ClosedLoopResponse.frame(), with units.
_COLUMNS = {
    "y": "force_N", "y_meas": "force_meas_N", "e": "error_N", "u0": "u0_N", "u1": "u1_N", "u2": "u2_N",
    "u": "u_N", "current": "current_A", "force": "static_force_N", "x1_hat": "x1_hat_Ns2", "x2_hat": "x2_hat_Ns",
}  # fmt: skip


def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")


# --------------------------------------------------------------------------- kernel


@njit(cache=True, parallel=True)
def _closed_loop_kernel(
    key, n_factor, n_control, delay_line, band, need_band, given_current, static_net, exact, Ad, Bd, c_p, a_p, Ao, Bo,
    c_o, a_o, L, params, n_state, Wf1, bf1, wf2, bf2, Wi1, bi1, wi2, bi2, i_lo, i_hi, dt, x, v, yr, dyr, ddyr, noise,
    cur, force0, current0, out,
):  # fmt: skip
    numba.literally(key)
    n_runs, n = x.shape
    for r in prange(n_runs):
        F = force0[r]
        i_prev = current0[r]
        p1, p2 = -F / a_p if a_p != 0.0 else 0.0, 0.0
        o1, o2 = -F / a_o if a_o != 0.0 else 0.0, 0.0
        pre = np.empty(Wf1.shape[0])
        f_mem = np.full(n_factor, force0[r])  # the networks' outputs of the last model period
        i_mem = np.full(n_factor, current0[r])
        state = np.zeros(n_state)
        sig = np.zeros(len(kn.SIG_NAMES))
        diag = np.zeros(len(kn.DIAG_NAMES))
        sig[kn.SIG_ILO], sig[kn.SIG_IHI], sig[kn.SIG_BAND] = i_lo, i_hi, 1.0 if band else 0.0
        sig[kn.SIG_DT] = n_control * dt
        u, h1, h2 = 0.0, 0.0, 0.0
        for k in range(n):
            y = c_p * p1
            ym = y + noise[r, k]
            control_step = k % n_control == 0  # the controller runs every n_control steps, its outputs held
            if control_step:
                h1, h2 = (p1, p2) if exact else (o1, o2)
                sig[kn.SIG_REF], sig[kn.SIG_DREF], sig[kn.SIG_DDREF] = yr[r, k], dyr[r, k], ddyr[r, k]
                sig[kn.SIG_YMEAS], sig[kn.SIG_X1H], sig[kn.SIG_X2H] = ym, h1, h2
                if k == 0:
                    lower_start(key, params, state, sig)
                diag[:] = 0.0
                u = lower_demand(key, params, state, sig, diag)
            if control_step and (delay_line or k % n_factor == 0):
                # delay_line: at every control step, the networks' memory inputs being their own outputs one
                # model period (n_factor steps) earlier; hold: at the model samples only, held in between
                slot = k % n_factor if delay_line else 0
                f_prev, i_last = f_mem[slot], i_mem[slot]
                if static_net or need_band:
                    kn.forward_pre(Wf1, bf1, x[r, k], v[r, k], f_prev, pre)
                fa, fb = 0.0, 0.0
                if need_band:
                    fa = kn.forward_at(Wf1, pre, wf2, bf2, i_lo)
                    fb = kn.forward_at(Wf1, pre, wf2, bf2, i_hi)
                sig[kn.SIG_X], sig[kn.SIG_V], sig[kn.SIG_FLO], sig[kn.SIG_FHI] = x[r, k], v[r, k], fa, fb
                sig[kn.SIG_ILAST] = i_last
                if given_current:  # the open-loop programme instead of the controller's current
                    i_now = cur[r, k]
                else:
                    i_now = lower_current(key, params, state, u, sig, diag, Wi1, bi1, wi2, bi2)
                i_prev = i_now
                F = kn.forward_at(Wf1, pre, wf2, bf2, i_now) if static_net else u
                i_mem[slot] = i_now
                f_mem[slot] = F
            kn.store(out, r, k, (y, ym, yr[r, k] - y, diag[kn.DIAG_U0], diag[kn.DIAG_U1], diag[kn.DIAG_U2], u, i_prev,
                                 F, h1, h2))  # fmt: skip
            if control_step:
                o1, o2 = kn.observer_step(Ao, Bo, L, c_o, o1, o2, F, ym)
            q1 = Ad[0, 0] * p1 + Ad[0, 1] * p2 + Bd[0] * F
            q2 = Ad[1, 0] * p1 + Ad[1, 1] * p2 + Bd[1] * F
            p1, p2 = q1, q2


# --------------------------------------------------------------------------- response


@dataclass(frozen=True, eq=False)
class ClosedLoopResponse:
    """Closed-loop signals of a batch of runs, every array of shape (runs, n) at the control rate.

    Parameters
    ----------
    time_s : numpy.ndarray, shape (n,)
        Time of each control step [s].
    y_ref : numpy.ndarray
        Reference force ``y*`` [N].
    y : numpy.ndarray
        Plant force ``c x1`` [N].
    y_meas : numpy.ndarray
        Measured force ``y + noise`` [N], the one the law and the observer see.
    e : numpy.ndarray
        Tracking error ``y* - y`` [N].
    u0, u1, u2 : numpy.ndarray
        Parts of the law's output [N] (zero for ``controller="olc_im"``).
    u : numpy.ndarray
        Desired static-block force [N]: the law's output, or ``y*`` for ``"olc_im"``.
    current : numpy.ndarray
        Applied (held) current [A].
    force : numpy.ndarray
        Held static-block force ``F``, the linear block's input [N].
    x1_hat : numpy.ndarray
        State ``x1`` the law used [N s^2] (observer estimate, or the plant's for ``"exact"``).
    x2_hat : numpy.ndarray
        State ``x2`` the law used [N s].
    dt_control_s : float
        Control sample time [s].
    model_rate_factor : int
        Control steps per model sample [-].
    """

    time_s: np.ndarray
    y_ref: np.ndarray
    y: np.ndarray
    y_meas: np.ndarray
    e: np.ndarray
    u0: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    u: np.ndarray
    current: np.ndarray
    force: np.ndarray
    x1_hat: np.ndarray
    x2_hat: np.ndarray
    dt_control_s: float
    model_rate_factor: int

    @property
    def n_runs(self) -> int:
        """Number of runs in the batch."""
        return int(self.y.shape[0])

    @property
    def dt_model_s(self) -> float:
        """Model sample time ``N dt_c`` [s]."""
        return self.model_rate_factor * self.dt_control_s

    def frame(self, run: int = 0) -> pd.DataFrame:
        """Signals of one run as a frame: ``time_s`` [s], ``force_ref_N`` [N], then one column per
        signal with its unit in the name (``force_N``, ``force_meas_N``, ``error_N``, ``u0_N`` ...,
        ``current_A``, ``static_force_N``, ``x1_hat_Ns2``, ``x2_hat_Ns``).

        Parameters
        ----------
        run : int
            Index of the run in the batch [-].
        """
        if not 0 <= int(run) < self.n_runs:
            raise IndexError(f"run {run} out of range for {self.n_runs} runs")
        cols = {"time_s": self.time_s, "force_ref_N": self.y_ref[run]}
        cols.update({col: getattr(self, name)[run] for name, col in _COLUMNS.items()})
        return pd.DataFrame(cols)


# --------------------------------------------------------------------------- public entry point


def _runs_array(value, name: str, n_runs: int | None, n: int | None) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2:
        raise ValueError(f"{name} must have shape (runs, n) or (n,), got {np.shape(value)}")
    if (n_runs is not None and a.shape[0] != n_runs) or (n is not None and a.shape[1] != n):
        raise ValueError(f"{name} has shape {a.shape}, expected ({n_runs}, {n})")
    return np.ascontiguousarray(a)


def _per_run(value, name: str, n_runs: int) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=np.float64), (n_runs,)) if np.ndim(value) == 0 else value
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.shape != (n_runs,):
        raise ValueError(f"{name} must be a scalar or of shape ({n_runs},), got {np.shape(value)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def _network_arrays(net: BPNetwork | None, name: str, needed: bool):
    if net is None:
        if needed:
            raise ValueError(f"{name} is required with the chosen options")
        return np.zeros((0, 4)), np.zeros(0), np.zeros(0), 0.0
    return net.kernel_arrays(4, name)


def _checked_options(controller, inverse, observer, static, network_update, model_rate_factor, linear, i_range_A):
    """The registered controller, ``N`` [-] and ``(i_min, i_max)`` [A], every option of
    :func:`simulate_closed_loop` checked."""
    ctrl = registered_controller(controller)
    _check_choice("inverse", inverse, INVERSE_MODES)
    _check_choice("observer", observer, OBSERVERS)
    _check_choice("static", static, STATIC_MODES)
    _check_choice("network_update", network_update, NETWORK_UPDATES)
    if isinstance(model_rate_factor, bool) or not isinstance(model_rate_factor, int | np.integer):
        raise ValueError(f"model_rate_factor must be an integer, got {model_rate_factor!r}")
    n_factor = int(model_rate_factor)
    if n_factor < 1:
        raise ValueError(f"model_rate_factor must be >= 1, got {n_factor}")
    if not isinstance(linear, SecondOrder):
        raise TypeError(f"linear must be a SecondOrder, got {type(linear).__name__}")
    i_lo, i_hi = (float(b) for b in i_range_A)
    if not (math.isfinite(i_lo) and math.isfinite(i_hi) and i_hi > i_lo):
        raise ValueError(f"i_range_A must be finite with high > low, got {tuple(i_range_A)}")
    return ctrl, n_factor, i_lo, i_hi


def _excitations(ctrl, controller, inverse, displacement_m, velocity_m_s, y_ref_N, dy_ref_N_s, ddy_ref_N_s2, noise_N,
                 current_A):  # fmt: skip
    """The excitations of :func:`simulate_closed_loop` as float64 arrays of shape (runs, n), checked: ``x``,
    ``v``, ``y*``, ``y*'``, ``y*''``, the noise and the open-loop current (zeros where not given)."""
    x = _runs_array(displacement_m, "displacement_m", None, None)
    if noise_N is not None and np.ndim(noise_N) == 2 and x.shape[0] == 1:
        # one excitation under several noise realisations: the excitation repeats for every run
        # (an array of another shape is left as it is, for _runs_array to name it)
        one, runs = x.shape, np.shape(noise_N)[0]
        x = np.ascontiguousarray(np.broadcast_to(x, (runs, x.shape[1])))
        velocity_m_s, y_ref_N, dy_ref_N_s, ddy_ref_N_s2, current_A = (
            np.broadcast_to(np.asarray(a, dtype=np.float64), x.shape) if np.shape(a) in (one, one[1:]) else a
            for a in (velocity_m_s, y_ref_N, dy_ref_N_s, ddy_ref_N_s2, current_A)
        )
    n_runs, n = x.shape
    if n == 0 or n_runs == 0:
        raise ValueError("the excitation must have at least one run and one sample")
    v = _runs_array(velocity_m_s, "velocity_m_s", n_runs, n)
    yr = _runs_array(y_ref_N, "y_ref_N", n_runs, n)
    zeros = np.zeros((n_runs, n))
    if ctrl.uses_reference_derivatives and (dy_ref_N_s is None or ddy_ref_N_s2 is None):
        raise ValueError(f"controller={controller!r} needs dy_ref_N_s and ddy_ref_N_s2")
    dyr = zeros if dy_ref_N_s is None else _runs_array(dy_ref_N_s, "dy_ref_N_s", n_runs, n)
    ddyr = zeros if ddy_ref_N_s2 is None else _runs_array(ddy_ref_N_s2, "ddy_ref_N_s2", n_runs, n)
    noise = zeros if noise_N is None else _runs_array(noise_N, "noise_N", n_runs, n)
    if inverse == "none" and current_A is None:
        raise ValueError('inverse="none" needs current_A')
    cur = zeros if current_A is None else _runs_array(current_A, "current_A", n_runs, n)
    for name, arr in (("displacement_m", x), ("velocity_m_s", v), ("y_ref_N", yr), ("dy_ref_N_s", dyr),
                      ("ddy_ref_N_s2", ddyr), ("noise_N", noise), ("current_A", cur)):  # fmt: skip
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite")
    return x, v, yr, dyr, ddyr, noise, cur


def simulate_closed_loop(
    forward_net: BPNetwork | None,
    inverse_net: BPNetwork | None,
    linear: SecondOrder,
    law: TripleStepLaw,
    model_rate_factor: int,
    *,
    displacement_m,
    velocity_m_s,
    y_ref_N,
    dy_ref_N_s=None,
    ddy_ref_N_s2=None,
    noise_N=None,
    current_A=None,
    force0_N=0.0,
    current0_A=None,
    i_range_A: Sequence[float] = (0.0, 1.0),
    controller: Controller = "cascade",
    inverse: InverseMode = "network",
    observer: Observer = "model",
    static: StaticMode = "network",
    observer_pole_factor: float = 2.0,
    network_update: NetworkUpdate = "hold",
    band_limit: bool = False,
    context: ControllerContext | None = None,
) -> ClosedLoopResponse:
    """Simulate a batch of closed-loop runs (the loop: ``docs/engine.md``).

    Parameters
    ----------
    forward_net : BPNetwork or None
        Forward static block, inputs (current [A], displacement [m], velocity [m/s], previous force
        [N]), output force [N]; may be None with ``static="pass"``.
    inverse_net : BPNetwork or None
        Inverse network, inputs (displacement [m], velocity [m/s], force [N], previous current [A]),
        output current [A]; may be None with ``inverse="none"``.
    linear : SecondOrder
        The plant's linear block (``wn`` [rad/s], ``zeta`` [-], DC gain [-]).
    law : TripleStepLaw
        The triple-step law; its ``dt`` is the control sample time ``dt_c`` [s] and its plant model
        is the observer's.
    model_rate_factor : int
        ``N`` [-], control steps per model sample: ``dt_m = N dt_c`` (e.g. 50 for 5 ms at 10 kHz).
    displacement_m : array_like, shape (runs, n) or (n,)
        Piston displacement at the control rate [m].
    velocity_m_s : array_like, shape (runs, n) or (n,)
        Piston velocity [m/s].
    y_ref_N : array_like, shape (runs, n) or (n,)
        Reference force ``y*`` [N].
    dy_ref_N_s, ddy_ref_N_s2 : array_like, shape (runs, n) or (n,), optional
        Its first [N/s] and second [N/s^2] derivatives; required with ``controller="cascade"``.
    noise_N : array_like, shape (runs, n) or (n,), optional
        Measurement noise added to the force [N]; zeros by default.
    current_A : array_like, shape (runs, n) or (n,), optional
        Open-loop current [A], read at the model samples; required with ``inverse="none"``.
    force0_N : float or array_like, shape (runs,)
        Static block's previous output before the first sample [N]; the linear block starts at its
        steady state.
    current0_A : float or array_like, shape (runs,), optional
        Previous current before the first sample [A]; ``i_range_A[0]`` by default.
    i_range_A : (float, float)
        Admissible current ``(i_min, i_max)`` [A].
    controller : {"cascade", "olc_im"}
        Triple-step law plus inverse network, or the inverse network on ``y*`` alone (open loop).
    inverse : {"network", "none"}
        Current from the inverse network, or the given ``current_A``.
    observer : {"model", "exact"}
        States for the law: the Luenberger observer, or the plant's states.
    static : {"network", "pass"}
        Static block: the forward network, or ``F = u`` (a unit static block, for linear checks).
    observer_pole_factor : float
        Observer poles as a multiple of the law's poles [-] (:func:`~mrcascade.control.observer.observer_gain`).
    network_update : {"hold", "delay_line"}
        Networks at the model samples with their outputs held, or at every control step with a
        one-model-period delay line on their memory inputs (``docs/engine.md``).
    band_limit : bool
        A desired force outside the forward network's force band at ``i_range_A`` gets the end current of
        the nearer edge, without the inverse network (``docs/engine.md``).

    Returns
    -------
    ClosedLoopResponse

    Raises
    ------
    ValueError
        On an unknown option, a non-integer or non-positive ``model_rate_factor``, a missing network
        or signal, mismatched shapes, or non-finite excitations.
    """
    ctrl, n_factor, i_lo, i_hi = _checked_options(
        controller, inverse, observer, static, network_update, model_rate_factor, linear, i_range_A
    )
    x, v, yr, dyr, ddyr, noise, cur = _excitations(
        ctrl, controller, inverse, displacement_m, velocity_m_s, y_ref_N, dy_ref_N_s, ddy_ref_N_s2, noise_N, current_A
    )
    n_runs, n = x.shape
    force0 = _per_run(force0_N, "force0_N", n_runs)
    current0 = _per_run(i_lo if current0_A is None else current0_A, "current0_A", n_runs)

    given = inverse == "none"
    fwd = _network_arrays(forward_net, "forward_net", static == "network" or bool(band_limit))
    inv = _network_arrays(inverse_net, "inverse_net", not given and ctrl.uses_inverse)
    need_band = bool(band_limit) and not given and ctrl.uses_inverse
    if context is None:
        context = ControllerContext(law, (i_lo, i_hi))
    params = ctrl.parameter_vector(context)
    dt_c = law.dt
    own = ctrl.control_law(context)  # the law at the controller's rate: every n_control steps
    n_control = steps_per_period(own.dt, dt_c, f"controller {controller}")
    if n_factor % n_control and n_control % n_factor:
        raise ValueError(f"controller {controller}: its period ({n_control} steps) and the model's ({n_factor} "
                         "steps) must be multiples of one another")  # fmt: skip
    plant = PlantModel.from_second_order(linear)
    Ad, Bd = zoh_matrices(plant, dt_c)
    Ao, Bo = zoh_matrices(own.plant, own.dt)
    L = observer_gain(own, observer_pole_factor).gain if observer == "model" else np.zeros(2)

    out = np.empty((len(OUTPUTS), n_runs, n))
    keyed_call(
        _closed_loop_kernel, ctrl.key, n_factor, n_control, network_update == "delay_line", bool(band_limit),
        need_band, given, static == "network", observer == "exact", Ad, Bd, plant.c, plant.a, Ao, Bo,
        law.plant.c, law.plant.a, np.ascontiguousarray(L), params, ctrl.n_state, *fwd, *inv, i_lo, i_hi,
        float(dt_c), x, v, yr, dyr, ddyr, noise, cur, force0, current0, out,
    )  # fmt: skip
    signals = {name: out[k] for k, name in enumerate(OUTPUTS)}
    return ClosedLoopResponse(
        time_s=np.arange(n) * dt_c, y_ref=yr, dt_control_s=dt_c, model_rate_factor=n_factor, **signals
    )
