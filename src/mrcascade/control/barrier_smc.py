"""The upper-level controller of the seat-suspension experiments: a barrier function-based adaptive
sliding mode controller (Obeid, Fridman, Laghrouche and Harmouche, Automatica 93 (2018) 540-544) that
computes the desired damping force ``F*`` of a one-degree-of-freedom seat suspension (:class:`SeatModel`).

``F*`` is the equivalent control on the sliding variable ``sigma = v_s + lam x_s`` (``surface="absolute"``)
or its relative counterpart, plus a switching part ``m K s(sigma)``, limited to ``[-f_max, f_max]``.  The
gain adapts as ``K_a' = Kbar |sigma|`` until ``|sigma| <= eps / 2``, then follows the barrier function
``eps |sigma| / (eps - |sigma|)`` (:func:`barrier_gain`).  :class:`BarrierSMC` runs the law every ``dt``
(:func:`barrier_smc_update`, numba-compatible), with ``sign`` or a smooth switching function.

See ``docs/barrier_smc.md`` for the derivation, the sampled law and its stability near the barrier.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

Surface = Literal["absolute", "relative"]
Switching = Literal["sign", "smooth"]

SURFACES: tuple[str, ...] = ("absolute", "relative")
SWITCHINGS: tuple[str, ...] = ("sign", "smooth")

F_MAX_PAPER = 1500.0  # [N], Remark 3 of the replicated paper

# Layout of the array returned by BarrierSMC.coefficients() and read by barrier_smc_update().
(
    COEF_M, COEF_K, COEF_CP, COEF_LAM, COEF_EPS, COEF_KBAR, COEF_SCALE, COEF_KMIN, COEF_DT, COEF_FMAX,
    COEF_DELTA, COEF_MARGIN, COEF_SURFACE, COEF_SWITCHING,
) = range(14)  # fmt: skip
N_COEFFICIENTS = 14


def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")


def _positive(name: str, value: Any) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def _non_negative(name: str, value: Any) -> float:
    value = float(value)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


@dataclass(frozen=True)
class SeatModel:
    """Nominal model of the seat suspension: ``m a_s = -k (x_s - x_b) - c_p (v_s - v_b) - F``.

    Parameters
    ----------
    mass : float
        Seat plus occupant mass ``m`` [kg]; must be > 0.
    stiffness : float
        Suspension spring ``k`` [N/m]; must be >= 0.
    parasitic_damping : float
        Damping ``c_p`` of the suspension without the MR damper [N s/m]; must be >= 0.
    """

    mass: float
    stiffness: float
    parasitic_damping: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "mass", _positive("mass", self.mass))
        object.__setattr__(self, "stiffness", _non_negative("stiffness", self.stiffness))
        object.__setattr__(self, "parasitic_damping", _non_negative("parasitic_damping", self.parasitic_damping))

    @classmethod
    def from_natural_frequency(cls, mass: float, frequency_hz: float, parasitic_damping: float = 0.0) -> SeatModel:
        """Model with the spring ``k = m (2 pi f_n)^2`` of a natural frequency ``frequency_hz`` [Hz]; ``mass`` [kg],
        ``parasitic_damping`` [N s/m]."""
        f_n = _positive("frequency_hz", frequency_hz)
        return cls(mass, _positive("mass", mass) * (2.0 * math.pi * f_n) ** 2, parasitic_damping)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float]) -> SeatModel:
        """Model from a mapping with keys ``mass`` [kg], ``stiffness`` [N/m] and optionally
        ``parasitic_damping`` [N s/m]."""
        return cls(float(mapping["mass"]), float(mapping["stiffness"]), float(mapping.get("parasitic_damping", 0.0)))

    @property
    def natural_frequency_hz(self) -> float:
        """Undamped natural frequency ``sqrt(k / m) / (2 pi)`` [Hz]."""
        return math.sqrt(self.stiffness / self.mass) / (2.0 * math.pi)


@dataclass(frozen=True)
class BarrierSMCGains:
    """Design parameters of the barrier function-based adaptive sliding mode law.

    Parameters
    ----------
    lam : float
        Slope ``lam`` of the sliding variable ``sigma = v + lam x`` [1/s]; must be > 0.
    eps : float
        Half-width of the barrier, ``|sigma| < eps`` after the band ``|sigma| <= eps / 2`` has been
        reached [m/s]; must be > 0.
    kbar : float
        Adaptation rate ``Kbar`` of the reaching phase, ``K_a' = Kbar |sigma|`` [1/s^2]; must be > 0.
    k_init : float
        Reaching-phase gain at the start, ``K_a(0)`` [m/s^2]; must be >= 0.
    k_min : float
        Floor of the gain, ``K >= k_min`` [m/s^2]; must be >= 0.  The paper has none (0).
    barrier_scale : float
        Factor of the barrier function, ``K = barrier_scale eps |sigma| / (eps - |sigma|)`` [1/s];
        must be > 0.  1 reproduces the paper's function in SI units.
    """

    lam: float
    eps: float
    kbar: float
    k_init: float = 0.0
    k_min: float = 0.0
    barrier_scale: float = 1.0

    def __post_init__(self):
        for name in ("lam", "eps", "kbar", "barrier_scale"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for name in ("k_init", "k_min"):
            object.__setattr__(self, name, _non_negative(name, getattr(self, name)))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float]) -> BarrierSMCGains:
        """Gains from a mapping with keys ``lam`` [1/s], ``eps`` [m/s], ``kbar`` [1/s^2] and optionally
        ``k_init`` [m/s^2], ``k_min`` [m/s^2], ``barrier_scale`` [1/s]."""
        return cls(
            float(mapping["lam"]), float(mapping["eps"]), float(mapping["kbar"]),
            float(mapping.get("k_init", 0.0)), float(mapping.get("k_min", 0.0)),
            float(mapping.get("barrier_scale", 1.0)),
        )  # fmt: skip


def barrier_gain(sigma: float, eps: float, scale: float = 1.0, margin: float = 1e-6) -> float:
    """The positive semi-definite barrier function ``scale eps |sigma| / (eps - |sigma|)`` [m/s^2]
    (numba-compatible).

    Parameters
    ----------
    sigma : float
        Sliding variable [m/s].
    eps : float
        Barrier half-width [m/s]; > 0.
    scale : float
        Factor ``barrier_scale`` [1/s].
    margin : float
        Relative clamp [-]: ``|sigma|`` is limited to ``(1 - margin) eps`` so that the gain stays
        finite on and beyond the barrier.

    Returns
    -------
    float
        The gain [m/s^2]; 0 at ``sigma = 0``.
    """
    s = min(abs(sigma), (1.0 - margin) * eps)
    return scale * eps * s / (eps - s)


def barrier_smc_update(
    coef: np.ndarray, k_a: float, reached: bool, x_s: float, v_s: float, x_b: float, v_b: float, a_b: float
) -> tuple[float, float, float, float, float, float, float, bool, bool]:
    """Desired force and next law state of one sample, in plain float arithmetic (numba-compatible).

    Parameters
    ----------
    coef : numpy.ndarray
        :meth:`BarrierSMC.coefficients`: ``m`` [kg], ``k`` [N/m], ``c_p`` [N s/m], ``lam`` [1/s],
        ``eps`` [m/s], ``kbar`` [1/s^2], ``barrier_scale`` [1/s], ``k_min`` [m/s^2], ``dt`` [s],
        ``f_max`` [N], ``delta`` [m/s], ``margin`` [-], surface flag [-] (0 absolute, 1 relative),
        switching flag [-] (0 sign, 1 smooth), at the indices ``COEF_*``.
    k_a : float
        Reaching-phase gain ``K_a`` at this sample [m/s^2].
    reached : bool
        Whether the band ``|sigma| <= eps / 2`` has been reached at an earlier sample.
    x_s, v_s : float
        Seat displacement [m] and velocity [m/s].
    x_b, v_b : float
        Base displacement [m] and velocity [m/s].
    a_b : float
        Base acceleration [m/s^2]; read by the relative surface only.

    Returns
    -------
    tuple
        ``(force, force_unsat, f_eq, f_sw, sigma, gain, k_a_next, reached_next, outside)``: the
        limited and the unlimited desired force, its equivalent and switching parts [N], the sliding
        variable [m/s], the gain of this sample [m/s^2], the reaching-phase gain for the next sample
        [m/s^2] (frozen once the band is reached), whether the band is reached at this sample or
        before, and whether ``|sigma| >= eps`` in the barrier phase (the barrier function clamped).
    """
    m, k, c_p, lam = coef[COEF_M], coef[COEF_K], coef[COEF_CP], coef[COEF_LAM]
    eps, kbar, scale, k_min = coef[COEF_EPS], coef[COEF_KBAR], coef[COEF_SCALE], coef[COEF_KMIN]
    dt, f_max, delta, margin = coef[COEF_DT], coef[COEF_FMAX], coef[COEF_DELTA], coef[COEF_MARGIN]
    if coef[COEF_SURFACE] == 0.0:
        x, v, a_ref = x_s, v_s, 0.0
    else:
        x, v, a_ref = x_s - x_b, v_s - v_b, a_b
    sigma = v + lam * x
    abs_sigma = abs(sigma)
    reached_next = reached or abs_sigma <= 0.5 * eps
    outside = False
    if reached_next:
        clamped = min(abs_sigma, (1.0 - margin) * eps)  # barrier_gain(), inlined for numba
        gain = scale * eps * clamped / (eps - clamped)
        outside = abs_sigma >= eps
        k_a_next = k_a
    else:
        gain = k_a
        k_a_next = k_a + dt * kbar * abs_sigma
    gain = max(gain, k_min)
    if coef[COEF_SWITCHING] == 0.0:
        s = 1.0 if sigma > 0.0 else (-1.0 if sigma < 0.0 else 0.0)
    else:
        s = sigma / (abs_sigma + delta)
    f_eq = -k * (x_s - x_b) - c_p * (v_s - v_b) + m * (lam * v - a_ref)
    f_sw = m * gain * s
    force_unsat = f_eq + f_sw
    force = min(max(force_unsat, -f_max), f_max)
    return force, force_unsat, f_eq, f_sw, sigma, gain, k_a_next, reached_next, outside


@dataclass(frozen=True)
class BarrierSMCState:
    """State of the discrete law between two samples.

    Parameters
    ----------
    k_a : float
        Reaching-phase gain ``K_a`` for the next sample [m/s^2]; frozen at its last value once the
        band has been reached.
    reached : bool
        Whether the band ``|sigma| <= eps / 2`` has been reached (the barrier phase).
    """

    k_a: float = 0.0
    reached: bool = False


@dataclass(frozen=True)
class BarrierSMCOutput:
    """Desired force of one sample and the quantities behind it.

    Parameters
    ----------
    force : float
        Desired damping force ``F*`` limited to ``[-f_max, f_max]`` [N].
    force_unsat : float
        ``F*`` before the limit, ``f_eq + f_sw`` [N].
    f_eq : float
        Equivalent control [N].
    f_sw : float
        Switching part ``m K s(sigma)`` [N].
    sigma : float
        Sliding variable [m/s].
    gain : float
        Gain ``K`` of this sample [m/s^2].
    saturated : bool
        Whether the limit is active, ``|force_unsat| > f_max``.
    outside : bool
        Whether ``|sigma| >= eps`` in the barrier phase (barrier function clamped).
    """

    force: float
    force_unsat: float
    f_eq: float
    f_sw: float
    sigma: float
    gain: float
    saturated: bool
    outside: bool


@dataclass(frozen=True)
class BarrierSMCStep:
    """Result of :meth:`BarrierSMC.step`; unpacks as ``state, output = law.step(...)``.

    Parameters
    ----------
    state : BarrierSMCState
        State for the next sample.
    output : BarrierSMCOutput
        Desired force of this sample [N].
    """

    state: BarrierSMCState
    output: BarrierSMCOutput

    def __iter__(self) -> Iterator[BarrierSMCState | BarrierSMCOutput]:
        return iter((self.state, self.output))


@dataclass(frozen=True, kw_only=True)
class BarrierSMC:
    """The barrier function-based adaptive sliding mode law sampled every ``dt``.

    At each sample the law reads the seat and base states and returns the desired damping force
    ``F*`` held over ``[t_k, t_k + dt)`` (see the module for the equations).

    Parameters
    ----------
    model : SeatModel
        Nominal seat: ``mass`` [kg], ``stiffness`` [N/m], ``parasitic_damping`` [N s/m].
    gains : BarrierSMCGains
        ``lam`` [1/s], ``eps`` [m/s], ``kbar`` [1/s^2], ``k_init`` [m/s^2], ``k_min`` [m/s^2],
        ``barrier_scale`` [1/s].
    dt : float
        Sample time [s]; must be > 0.
    f_max : float
        Force limit, ``|F*| <= f_max`` [N]; must be > 0.
    surface : {"absolute", "relative"}
        Sliding variable on the seat's absolute motion or on the seat-base relative motion.
    switching : {"sign", "smooth"}
        ``sign(sigma)`` or ``sigma / (|sigma| + delta)`` in the switching part.
    delta : float
        Smoothing width of ``"smooth"`` [m/s]; must be > 0 (read only by ``"smooth"``).
    margin : float
        Relative clamp of ``|sigma|`` inside the barrier function, ``(1 - margin) eps`` [-]; in (0, 1).
    """

    model: SeatModel
    gains: BarrierSMCGains
    dt: float
    f_max: float = F_MAX_PAPER
    surface: Surface = "absolute"
    switching: Switching = "sign"
    delta: float = 1e-3
    margin: float = 1e-6

    def __post_init__(self):
        _check_choice("surface", self.surface, SURFACES)
        _check_choice("switching", self.switching, SWITCHINGS)
        for name in ("dt", "f_max", "delta"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        margin = float(self.margin)
        if not (math.isfinite(margin) and 0.0 < margin < 1.0):
            raise ValueError(f"margin must be in (0, 1), got {margin}")
        object.__setattr__(self, "margin", margin)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> BarrierSMC:
        """Law from a mapping with keys ``seat`` (:meth:`SeatModel.from_mapping`), ``gains``
        (:meth:`BarrierSMCGains.from_mapping`), ``dt`` [s] and optionally ``f_max`` [N], ``surface``,
        ``switching``, ``delta`` [m/s], ``margin`` [-]."""
        return cls(
            model=SeatModel.from_mapping(mapping["seat"]), gains=BarrierSMCGains.from_mapping(mapping["gains"]),
            dt=float(mapping["dt"]), f_max=float(mapping.get("f_max", F_MAX_PAPER)),
            surface=mapping.get("surface", "absolute"), switching=mapping.get("switching", "sign"),
            delta=float(mapping.get("delta", 1e-3)), margin=float(mapping.get("margin", 1e-6)),
        )  # fmt: skip

    def coefficients(self) -> np.ndarray:
        """Per-sample coefficients for :func:`barrier_smc_update`, shape ``(N_COEFFICIENTS,)``: ``m``
        [kg], ``k`` [N/m], ``c_p`` [N s/m], ``lam`` [1/s], ``eps`` [m/s], ``kbar`` [1/s^2],
        ``barrier_scale`` [1/s], ``k_min`` [m/s^2], ``dt`` [s], ``f_max`` [N], ``delta`` [m/s],
        ``margin`` [-], surface flag (0 absolute, 1 relative) [-], switching flag (0 sign, 1 smooth) [-]."""
        p, g = self.model, self.gains
        return np.array([
            p.mass, p.stiffness, p.parasitic_damping, g.lam, g.eps, g.kbar, g.barrier_scale, g.k_min, self.dt,
            self.f_max, self.delta, self.margin, float(SURFACES.index(self.surface)),
            float(SWITCHINGS.index(self.switching)),
        ])  # fmt: skip

    def initial_state(self) -> BarrierSMCState:
        """State at the first sample: reaching phase, ``K_a = k_init`` [m/s^2]."""
        return BarrierSMCState(self.gains.k_init, False)

    def sliding_variable(self, x_s: float, v_s: float, x_b: float = 0.0, v_b: float = 0.0) -> float:
        """``sigma`` [m/s] of the chosen surface for the seat ``x_s`` [m], ``v_s`` [m/s] and the base
        ``x_b`` [m], ``v_b`` [m/s]."""
        if self.surface == "absolute":
            return float(v_s) + self.gains.lam * float(x_s)
        return float(v_s) - float(v_b) + self.gains.lam * (float(x_s) - float(x_b))

    def step(
        self, state: BarrierSMCState, x_s: float, v_s: float, x_b: float, v_b: float, a_b: float = 0.0
    ) -> BarrierSMCStep:
        """One sample of the law.

        Parameters
        ----------
        state : BarrierSMCState
            Reaching-phase gain [m/s^2] and band flag.
        x_s : float
            Seat displacement [m].
        v_s : float
            Seat velocity [m/s].
        x_b : float
            Base displacement [m].
        v_b : float
            Base velocity [m/s].
        a_b : float
            Base acceleration [m/s^2]; read by the relative surface only.

        Returns
        -------
        BarrierSMCStep
            Next state and this sample's desired force; unpacks as ``state, output``.
        """
        force, force_unsat, f_eq, f_sw, sigma, gain, k_a, reached, outside = barrier_smc_update(
            self.coefficients(), float(state.k_a), bool(state.reached), float(x_s), float(v_s), float(x_b),
            float(v_b), float(a_b),
        )  # fmt: skip
        output = BarrierSMCOutput(
            float(force), float(force_unsat), float(f_eq), float(f_sw), float(sigma), float(gain),
            bool(abs(force_unsat) > self.f_max), bool(outside),
        )  # fmt: skip
        return BarrierSMCStep(BarrierSMCState(float(k_a), bool(reached)), output)
