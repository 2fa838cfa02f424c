"""Parameters of the virtual MR damper testbed.

Every quantity is in SI units unless its name says otherwise (``_C`` for
degrees Celsius, ``_Hz`` for hertz).  The dataclasses are frozen: a testbed is
a value, and a changed testbed is a new object (:meth:`Testbed.replace`).

The damper follows the modified Bouc-Wen model of Spencer, Dyke, Sain and
Carlson (1997), "Phenomenological model for magnetorheological dampers",
J. Eng. Mech. 123(3), 230-238, with the current dependence of ``alpha``,
``c0`` and ``c1`` made saturating and every viscous and yield term scaled by
a temperature factor.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

# Layout of the flat parameter vector handed to the compiled kernel.  The
# order is part of the kernel's contract; keep it in step with kernel.py.
KERNEL_LAYOUT = (
    "alpha_a", "alpha_b", "c0_a", "c0_b", "c1_a", "c1_b", "k0", "k1", "f0",
    "gamma", "beta", "A", "n", "i_sat",
    "tau_driver", "omega_n", "zeta", "dc_gain",
    "heat_capacity", "thermal_resistance", "coil_resistance", "coil_temp_coeff",
    "ambient", "reference", "yield_temp_coeff", "viscous_temp_coeff", "yield_floor",
    "max_step", "max_travel",
)  # fmt: skip
KERNEL_INDEX = {name: k for k, name in enumerate(KERNEL_LAYOUT)}


def _from_mapping(cls, mapping: dict[str, Any], where: str):
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(mapping) - names)
    missing = sorted(names - set(mapping))
    if unknown or missing:
        raise KeyError(f"{where}: unknown keys {unknown}, missing keys {missing}")
    return cls(**{k: float(v) for k, v in mapping.items()})


@dataclass(frozen=True)
class DamperParams:
    """Modified Bouc-Wen damper (Spencer et al. 1997) with saturating current dependence.

    ``F = c1*ydot + k1*x + f0``, ``ydot = (alpha*z + c0*xdot + k0*(x - y)) / (c0 + c1)``,
    ``zdot = -gamma*|r|*z*|z|**(n-1) - beta*r*|z|**n + A*r`` with ``r = xdot - ydot``.
    Each of ``alpha``, ``c0``, ``c1`` depends on the effective current ``i`` as
    ``p(i) = p_a + p_b * i_sat * tanh(i / i_sat)``: slope ``p_b`` at zero current,
    saturating at ``p_a + p_b*i_sat``; a large ``i_sat`` recovers Spencer's linear law.

    Parameters
    ----------
    alpha_a, alpha_b : float
        Bouc-Wen stiffness at zero current [N/m] and its current slope [N/(m A)].
    c0_a, c0_b : float
        Post-yield viscous damping [N s/m] and its current slope [N s/(m A)].
    c1_a, c1_b : float
        Pre-yield (low-velocity roll-off) damping [N s/m] and its slope [N s/(m A)].
    k0 : float
        Stiffness in series with c0 [N/m].
    k1 : float
        Accumulator stiffness [N/m].
    f0 : float
        Accumulator force at ``x = 0``, ``-k1*x0`` in Spencer's notation [N].
    gamma, beta : float
        Bouc-Wen shape parameters [1/m**n].
    A : float
        Bouc-Wen scale parameter [-].
    n : float
        Bouc-Wen exponent [-].
    i_sat : float
        Saturation current scale of the current dependence [A].
    """

    alpha_a: float
    alpha_b: float
    c0_a: float
    c0_b: float
    c1_a: float
    c1_b: float
    k0: float
    k1: float
    f0: float
    gamma: float
    beta: float
    A: float
    n: float
    i_sat: float

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> DamperParams:
        return _from_mapping(cls, mapping, "testbed.damper")

    UNITS: ClassVar[dict[str, str]] = {
        "alpha_a": "N/m", "alpha_b": "N/(m A)", "c0_a": "N s/m", "c0_b": "N s/(m A)",
        "c1_a": "N s/m", "c1_b": "N s/(m A)", "k0": "N/m", "k1": "N/m", "f0": "N",
        "gamma": "1/m^n", "beta": "1/m^n", "A": "-", "n": "-", "i_sat": "A",
    }  # fmt: skip


@dataclass(frozen=True)
class DriverParams:
    """Coil current driver: first-order lag from commanded to effective current.

    Parameters
    ----------
    time_constant_s : float
        Time constant of the current response [s] (Spencer's eta = 190 1/s is 5.3 ms).
    """

    time_constant_s: float

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> DriverParams:
        return _from_mapping(cls, mapping, "testbed.driver")


@dataclass(frozen=True)
class ForceDynamicsParams:
    """Second-order lag of the fluid and force-sensor chain.

    ``F_out(s) = dc_gain * wn**2 / (s**2 + 2*zeta*wn*s + wn**2) * F_damper(s)``.

    Parameters
    ----------
    natural_frequency_rad_s : float
        Natural frequency ``wn`` [rad/s].
    damping_ratio : float
        Damping ratio ``zeta`` [-].
    dc_gain : float
        Static gain [-].
    """

    natural_frequency_rad_s: float
    damping_ratio: float
    dc_gain: float

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> ForceDynamicsParams:
        return _from_mapping(cls, mapping, "testbed.force_dynamics")

    def transfer_function_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Numerator and denominator of the continuous-time lag, highest power first."""
        wn, zeta = self.natural_frequency_rad_s, self.damping_ratio
        return np.array([self.dc_gain * wn**2]), np.array([1.0, 2 * zeta * wn, wn**2])


@dataclass(frozen=True)
class ThermalParams:
    """Lumped thermal model and temperature dependence of the MR fluid.

    ``C dT/dt = i**2 R_coil(T) + F*xdot - (T - T_ambient)/R_th`` with
    ``R_coil(T) = R_coil (1 + coil_temp_coeff (T - T_ref))``.  The yield term
    ``alpha`` scales by ``max(yield_floor, 1 - yield_temp_coeff (T - T_ref))`` and the
    viscous terms ``c0``, ``c1`` by ``exp(-viscous_temp_coeff (T - T_ref))``.

    Parameters
    ----------
    heat_capacity_J_K : float
        Heat capacity of damper body and fluid [J/K].
    thermal_resistance_K_W : float
        Thermal resistance from the damper to ambient air [K/W].
    coil_resistance_ohm : float
        Coil resistance at the reference temperature [ohm].
    coil_temp_coeff_1_K : float
        Temperature coefficient of the coil resistance [1/K] (copper: 0.00393).
    ambient_C : float
        Ambient (room) temperature [degC].
    reference_C : float
        Temperature at which the damper parameters hold [degC].
    yield_temp_coeff_1_K : float
        Relative fall of the yield term per kelvin [1/K].
    viscous_temp_coeff_1_K : float
        Exponential fall rate of the viscous terms [1/K].
    yield_floor : float
        Smallest yield factor the linear law may reach [-].
    """

    heat_capacity_J_K: float
    thermal_resistance_K_W: float
    coil_resistance_ohm: float
    coil_temp_coeff_1_K: float
    ambient_C: float
    reference_C: float
    yield_temp_coeff_1_K: float
    viscous_temp_coeff_1_K: float
    yield_floor: float

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> ThermalParams:
        return _from_mapping(cls, mapping, "testbed.thermal")

    def yield_factor(self, temperature_C):
        """Factor on the yield term at ``temperature_C`` [degC] (dimensionless)."""
        dT = np.asarray(temperature_C, dtype=float) - self.reference_C
        return np.maximum(self.yield_floor, 1.0 - self.yield_temp_coeff_1_K * dT)

    def viscous_factor(self, temperature_C):
        """Factor on the viscous terms at ``temperature_C`` [degC] (dimensionless)."""
        dT = np.asarray(temperature_C, dtype=float) - self.reference_C
        return np.exp(-self.viscous_temp_coeff_1_K * dT)


@dataclass(frozen=True)
class SensorParams:
    """Data acquisition: force sensor, displacement encoder, velocity estimate.

    Parameters
    ----------
    rate_Hz : float
        Data-acquisition (and current-command update) rate [Hz].
    force_noise_N : float
        Standard deviation of white force-sensor noise [N].
    force_offset_N : float
        Constant force-sensor offset [N].
    encoder_resolution_m : float
        Quantization step of the displacement encoder [m].
    velocity_cutoff_Hz : float
        Cut-off of the 2nd-order Butterworth filter on the differentiated displacement [Hz].
    """

    rate_Hz: float
    force_noise_N: float
    force_offset_N: float
    encoder_resolution_m: float
    velocity_cutoff_Hz: float

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> SensorParams:
        return _from_mapping(cls, mapping, "testbed.sensors")


@dataclass(frozen=True)
class IntegrationParams:
    """Internal integration of the testbed physics between DAQ samples.

    Each sample interval is split into ``max(ceil(dt/max_step_s), ceil(|dx|/max_travel_m))``
    classical Runge-Kutta steps: a time bound for the force lag, driver and the
    ``alpha*z`` coupling, a piston-travel bound for the Bouc-Wen variable ``z``,
    whose relaxation is rate independent (a length scale, not a time scale).

    Parameters
    ----------
    max_step_s : float
        Largest internal step [s].
    max_travel_m : float
        Largest piston travel per internal step [m].
    """

    max_step_s: float
    max_travel_m: float

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> IntegrationParams:
        return _from_mapping(cls, mapping, "testbed.integration")


def as_dict(obj) -> dict[str, float]:
    """Plain ``{name: value}`` of a parameter dataclass."""
    return dataclasses.asdict(obj)
