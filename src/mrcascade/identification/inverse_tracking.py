"""Force tracking through the inverse network in series with the forward network (open loop).

Sample by sample, in every test, the inverse network turns the desired force into a current, clipped
to the admissible range, and the forward network turns that current into the force it produces
(:func:`track_force`); :func:`tracking_errors` scores the result per test.  See
``docs/inverse_network.md`` for the equations.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit

from ..control.kernels import network4
from ..metrics import max_abs_error, mse, nrmse
from .bpnet import BPNetwork
from .segments import checked_column, checked_range, clip, per_test, segment_offsets

INITIAL_CURRENT_GRID = 101  # currents tried by the initial-current rule of track_force

__all__ = ["INITIAL_CURRENT_GRID", "TrackingResult", "initial_current", "track_force", "tracking_errors"]


@dataclass(frozen=True, eq=False)
class TrackingResult:
    """Response of the forward network driven by the inverse network's current.

    Parameters
    ----------
    test_id : numpy.ndarray, shape (n,)
        Test of every sample.
    time_s : numpy.ndarray, shape (n,)
        Time [s].
    displacement_m : numpy.ndarray, shape (n,)
        Piston displacement [m].
    velocity_m_s : numpy.ndarray, shape (n,)
        Piston velocity [m/s].
    desired_N : numpy.ndarray, shape (n,)
        Desired force [N].
    force_N : numpy.ndarray, shape (n,)
        The forward network's force [N].
    current_A : numpy.ndarray, shape (n,)
        The inverse network's (clipped) current [A].
    current0_A : numpy.ndarray, shape (n_tests,)
        Current ``i(-1)`` before each test's first sample [A].
    """

    test_id: np.ndarray
    time_s: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    desired_N: np.ndarray
    force_N: np.ndarray
    current_A: np.ndarray
    current0_A: np.ndarray

    def frame(self) -> pd.DataFrame:
        """The per-sample arrays (all but ``current0_A``) as a frame."""
        return pd.DataFrame({
            "test_id": self.test_id, "time_s": self.time_s, "displacement_m": self.displacement_m,
            "velocity_m_s": self.velocity_m_s, "desired_N": self.desired_N, "force_N": self.force_N,
            "current_A": self.current_A,
        })  # fmt: skip


def initial_current(
    forward_net: BPNetwork, displacement_m, velocity_m_s, force_N, i_range: Sequence[float] = (0.0, 1.0)
) -> np.ndarray:
    """Current that holds the forward network's force at ``force_N``: ``argmin_i |N(i, x, v, F) - F|``.

    Parameters
    ----------
    forward_net : BPNetwork
        Forward static network.
    displacement_m, velocity_m_s, force_N : array_like, shape (n_tests,)
        Displacement [m], velocity [m/s] and force [N] at each test's first sample.
    i_range : (float, float)
        Admissible current [A], searched on :data:`INITIAL_CURRENT_GRID` equally spaced values
        (ties go to the lowest current).

    Returns
    -------
    numpy.ndarray, shape (n_tests,)
        Current [A].
    """
    lo, hi = checked_range(i_range, "i_range")
    grid = np.linspace(lo, hi, INITIAL_CURRENT_GRID)
    x, v, F = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (displacement_m, velocity_m_s, force_N))
    out = np.empty(x.shape)
    for j in range(x.size):
        X = np.column_stack([grid, np.full_like(grid, x[j]), np.full_like(grid, v[j]), np.full_like(grid, F[j])])
        out[j] = grid[np.argmin(np.abs(forward_net.predict(X) - F[j]))]
    return out


@njit(cache=True)
def _track(offsets, x, v, Fd, i0, Wi1, bi1, wi2, bi2, Wf1, bf1, wf2, bf2, lo, hi, current, force):
    for j in range(offsets.shape[0] - 1):
        a = offsets[j]
        i_prev = clip(i0[j], lo, hi)
        F_prev = Fd[a]
        for k in range(a, offsets[j + 1]):
            i_prev = clip(network4(Wi1, bi1, wi2, bi2, x[k], v[k], Fd[k], i_prev), lo, hi)
            F_prev = network4(Wf1, bf1, wf2, bf2, i_prev, x[k], v[k], F_prev)
            current[k] = i_prev
            force[k] = F_prev


def track_force(
    forward_net: BPNetwork,
    inverse_net: BPNetwork,
    frame: pd.DataFrame,
    desired_force_N,
    i_range: Sequence[float] = (0.0, 1.0),
    current0_A=None,
) -> TrackingResult:
    """Follow a desired force with the inverse network in series with the forward network (open loop).

    Sample by sample, in every test::

        i(k) = clip(N_inv(x(k), v(k), F*(k), i(k-1)))
        F(k) = N(i(k), x(k), v(k), F(k-1))

    with ``F(-1) = F*(0)`` and, unless ``current0_A`` is given, ``i(-1)`` from
    :func:`initial_current`: the admissible current whose forward one-step force
    from ``F*(0)`` at the first sample's motion is closest to ``F*(0)``.

    Parameters
    ----------
    forward_net : BPNetwork
        Forward static network, inputs (current [A], displacement [m], velocity [m/s], previous force [N]).
    inverse_net : BPNetwork
        Inverse network, inputs (displacement [m], velocity [m/s], force [N], previous current [A]).
    frame : pandas.DataFrame
        Rows with ``test_id``, ``time_s`` [s], ``displacement_m`` [m] and ``velocity_m_s`` [m/s].
    desired_force_N : array_like, shape (n,)
        Desired force F* [N].
    i_range : (float, float)
        Admissible current ``(low, high)`` [A].
    current0_A : float or array_like, shape (n_tests,), optional
        ``i(-1)`` of each test [A], overriding the rule above.

    Returns
    -------
    TrackingResult
    """
    ids = frame["test_id"].to_numpy()
    off = segment_offsets(ids)
    n = int(off[-1])
    lo, hi = checked_range(i_range, "i_range")
    x = checked_column(frame["displacement_m"].to_numpy(dtype=float), n, "displacement_m")
    v = checked_column(frame["velocity_m_s"].to_numpy(dtype=float), n, "velocity_m_s")
    Fd = checked_column(desired_force_N, n, "desired_force_N")
    starts = off[:-1]
    if current0_A is None:
        i0 = initial_current(forward_net, x[starts], v[starts], Fd[starts], (lo, hi))
    else:
        i0 = per_test(current0_A, len(starts), "current0_A")
    current, force = np.empty(n), np.empty(n)
    inv, fwd = inverse_net.kernel_arrays(4, "inverse_net"), forward_net.kernel_arrays(4, "forward_net")
    _track(off, x, v, Fd, i0, *inv, *fwd, lo, hi, current, force)
    return TrackingResult(
        test_id=ids, time_s=frame["time_s"].to_numpy(dtype=float), displacement_m=x, velocity_m_s=v,
        desired_N=Fd, force_N=force, current_A=current, current0_A=np.clip(i0, lo, hi),
    )  # fmt: skip


def tracking_errors(result: TrackingResult) -> pd.DataFrame:
    """Force-tracking error per test and over all samples.

    Parameters
    ----------
    result : TrackingResult
        Desired force [N] and the forward network's force [N] per sample.

    Returns
    -------
    pandas.DataFrame
        One row per test (in order) and a last row ``test_id = "all"``; columns
        ``max_error_kN`` [kN], ``mse_kN2`` [kN^2] and ``nrmse`` (RMS error over RMS desired
        force, dimensionless).
    """
    off = segment_offsets(result.test_id)
    parts = [(str(result.test_id[a]), slice(a, b)) for a, b in itertools.pairwise(off)]
    parts.append(("all", slice(0, int(off[-1]))))
    return pd.DataFrame([
        {"test_id": name, "max_error_kN": max_abs_error(result.force_N[s], result.desired_N[s]) * 1e-3,
         "mse_kN2": mse(result.force_N[s], result.desired_N[s]) * 1e-6,
         "nrmse": nrmse(result.force_N[s], result.desired_N[s])}
        for name, s in parts
    ])  # fmt: skip
