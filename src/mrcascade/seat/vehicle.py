"""The cab floor under the seat: a road profile through a quarter-vehicle model.

The seat rig's base is the cab floor, i.e. the sprung mass of a linear quarter-vehicle model driven by
the road under its tyre (ERRATA.md, E26)::

    m_b z_b'' = k_s (z_w - z_b) + c_s (z_w' - z_b')
    m_w z_w'' = k_t (z_r - z_w) - k_s (z_w - z_b) - c_s (z_w' - z_b')

with body (sprung) mass ``m_b``, wheel (unsprung) mass ``m_w``, suspension spring ``k_s`` and damper
``c_s``, tyre stiffness ``k_t`` and road height ``z_r``.  The seat's reaction on the body is neglected
(the seat is a light load on a much heavier vehicle).  The response is computed exactly for a road
height that is linear between samples (first-order hold).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy import linalg

__all__ = ["BaseMotion", "QuarterVehicle", "cab_floor_motion"]


@dataclass(frozen=True)
class QuarterVehicle:
    """Linear quarter-vehicle parameters.

    Parameters
    ----------
    body_mass_kg : float
        Sprung mass ``m_b`` [kg].
    wheel_mass_kg : float
        Unsprung mass ``m_w`` [kg].
    suspension_stiffness_N_m : float
        ``k_s`` [N/m].
    suspension_damping_Ns_m : float
        ``c_s`` [N s/m].
    tyre_stiffness_N_m : float
        ``k_t`` [N/m].
    """

    body_mass_kg: float
    wheel_mass_kg: float
    suspension_stiffness_N_m: float
    suspension_damping_Ns_m: float
    tyre_stiffness_N_m: float

    def __post_init__(self):
        for name in ("body_mass_kg", "wheel_mass_kg", "suspension_stiffness_N_m", "tyre_stiffness_N_m"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")
        if not (math.isfinite(self.suspension_damping_Ns_m) and self.suspension_damping_Ns_m >= 0):
            raise ValueError(f"suspension_damping_Ns_m must be finite and >= 0, got {self.suspension_damping_Ns_m}")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float]) -> QuarterVehicle:
        """From a mapping with the field names as keys (config ``seat.vehicle``)."""
        return cls(**{k: float(mapping[k]) for k in cls.__dataclass_fields__})

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """``A`` (4, 4) and ``B`` (4,) of ``x' = A x + B z_r`` with ``x = (z_b, z_b', z_w, z_w')`` [m, m/s]."""
        mb, mw = self.body_mass_kg, self.wheel_mass_kg
        ks, cs, kt = self.suspension_stiffness_N_m, self.suspension_damping_Ns_m, self.tyre_stiffness_N_m
        A = np.array([
            [0.0, 1.0, 0.0, 0.0],
            [-ks / mb, -cs / mb, ks / mb, cs / mb],
            [0.0, 0.0, 0.0, 1.0],
            [ks / mw, cs / mw, -(ks + kt) / mw, -cs / mw],
        ])  # fmt: skip
        B = np.array([0.0, 0.0, 0.0, kt / mw])
        return A, B

    @property
    def body_frequency_Hz(self) -> float:
        """Body mode on a rigid tyre, ``sqrt(k_s k_t / (k_s + k_t) / m_b) / (2 pi)`` [Hz]."""
        ks, kt = self.suspension_stiffness_N_m, self.tyre_stiffness_N_m
        return math.sqrt(ks * kt / (ks + kt) / self.body_mass_kg) / (2 * math.pi)


@dataclass(frozen=True, eq=False)
class BaseMotion:
    """Motion of the seat's base (the cab floor) at the rig rate.

    Parameters
    ----------
    time_s : numpy.ndarray
        Time [s].
    displacement_m, velocity_m_s, acceleration_m_s2 : numpy.ndarray
        Floor displacement [m], velocity [m/s] and acceleration [m/s^2].
    """

    time_s: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    acceleration_m_s2: np.ndarray


def cab_floor_motion(vehicle: QuarterVehicle | None, time_s, road_m) -> BaseMotion:
    """The cab floor's motion for a road height sampled at ``time_s``, from rest at ``road_m[0]``.

    Parameters
    ----------
    vehicle : QuarterVehicle or None
        The vehicle; ``None`` applies the road to the base directly (a shaker rig), its velocity and
        acceleration by central differences.
    time_s : array_like
        Uniform sample times [s].
    road_m : array_like
        Road height under the tyre [m].
    """
    t = np.asarray(time_s, dtype=float)
    zr = np.asarray(road_m, dtype=float)
    if t.ndim != 1 or t.shape != zr.shape or t.size < 3:
        raise ValueError("time_s and road_m must be 1-D of the same length (>= 3)")
    dt = float(t[1] - t[0])
    if not (dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12)):
        raise ValueError("time_s must be uniform and increasing")
    if vehicle is None:
        v = np.gradient(zr, dt)
        return BaseMotion(t, zr.copy(), v, np.gradient(v, dt))
    A, B = vehicle.state_space()
    # exact first-order hold: augment with the road height and its (piecewise constant) slope
    M = np.zeros((6, 6))
    M[:4, :4], M[:4, 4], M[4, 5] = A, B, 1.0
    E = linalg.expm(M * dt)
    Phi, G0, G1 = E[:4, :4], E[:4, 4], E[:4, 5] / dt
    x = np.array([zr[0], 0.0, zr[0], 0.0])  # at rest on the first road height
    X = np.empty((t.size, 4))
    X[0] = x
    for k in range(t.size - 1):
        slope = zr[k + 1] - zr[k]
        x = Phi @ x + G0 * zr[k] + G1 * slope
        X[k + 1] = x
    acc = (A @ X.T).T[:, 1] + B[1] * zr
    return BaseMotion(t, X[:, 0], X[:, 1], acc)
