"""The triple-step force controller of Section 3.2, equations (3)-(25).

The plant is the linear block in the paper's form (3), ``x1' = x2, x2' = a x1 + b x2 + u, y = c x1``
(:class:`PlantModel`); the law is ``u = u0 + u1 + u2``, a steady-state-like part, a feedforward of the
reference dynamics and an error feedback (:class:`TripleStepGains`, :func:`feedback_coefficients`), run
sample by sample by :class:`TripleStepLaw` (:func:`triple_step_update`, numba-compatible).  Two slips of
the paper, the output gain and the expansion of (23), are corrected and can be switched back
(``output_gain``, ``form``); :func:`error_poles` are the roots of the error's characteristic polynomial.

See ``docs/triple_step.md`` for the law, the two slips and the error dynamics.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Literal

import control
import numpy as np

from ..identification.linear_block import SecondOrder

Form = Literal["corrected", "printed"]
OutputGain = Literal["corrected", "printed"]
Derivative = Literal["model", "difference"]

FORMS: tuple[str, ...] = ("corrected", "printed")
OUTPUT_GAINS: tuple[str, ...] = ("corrected", "printed")
DERIVATIVES: tuple[str, ...] = ("model", "difference")

# Layout of the array returned by TripleStepLaw.coefficients() and read by triple_step_update().
COEF_A, COEF_B, COEF_C, COEF_G, COEF_KP, COEF_KI, COEF_KD, COEF_DT, COEF_DERIVATIVE = range(9)
N_COEFFICIENTS = 9


def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")


@dataclass(frozen=True)
class TripleStepGains:
    """Design gains of the triple-step law, Section 3.2.

    Parameters
    ----------
    k0 : float
        Weight of the integral of the error in ``V1`` (15) and in the virtual control
        ``e2* = -k1 e1 - k0 chi`` [1/s^2]; must be > 0.
    k1 : float
        Gain of the virtual control ``e2*`` on ``e1`` [1/s]; must be > 0.
    k2 : float
        Gain on ``e3 = e2* - e1'`` in (23) [1/s]; must be > 0.
    """

    k0: float
    k1: float
    k2: float

    def __post_init__(self):
        for name in ("k0", "k1", "k2"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"gain {name} must be finite and > 0, got {value}")
            object.__setattr__(self, name, value)

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float]) -> TripleStepGains:
        """Gains from a mapping with keys ``k0``, ``k1``, ``k2`` (config ``control.gains``)."""
        return cls(float(mapping["k0"]), float(mapping["k1"]), float(mapping["k2"]))


@dataclass(frozen=True)
class PlantModel:
    """The linear block in the paper's form (3): ``x1' = x2, x2' = a x1 + b x2 + u, y = c x1``.

    Parameters
    ----------
    a : float
        Stiffness-like coefficient, ``-wn^2`` [1/s^2].
    b : float
        Damping-like coefficient, ``-2 zeta wn`` [1/s].
    c : float
        Output gain, ``dc_gain wn^2`` [1/s^2]; must be nonzero.
    """

    a: float
    b: float
    c: float

    def __post_init__(self):
        for name in ("a", "b", "c"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"plant coefficient {name} must be finite, got {value}")
            object.__setattr__(self, name, value)
        if self.c == 0.0:
            raise ValueError("the output gain c must be nonzero")

    @classmethod
    def from_second_order(cls, model: SecondOrder) -> PlantModel:
        """Coefficients of an identified ``dc_gain wn^2 / (s^2 + 2 zeta wn s + wn^2)``."""
        return cls.from_state_space(model.paper_state_space())

    @classmethod
    def from_state_space(cls, sys: control.StateSpace) -> PlantModel:
        """Coefficients of a state-space system already in the form (3).

        Raises
        ------
        ValueError
            If ``sys`` is not ``A = [[0, 1], [a, b]]``, ``B = [[0], [1]]``, ``C = [[c, 0]]``, ``D = 0``.
        """
        A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (sys.A, sys.B, sys.C, sys.D))
        shapes_ok = A.shape == (2, 2) and B.shape == (2, 1) and C.shape == (1, 2) and D.shape == (1, 1)
        if not shapes_ok or not sys.isctime():
            raise ValueError("expected a continuous-time single-input single-output system with two states")
        a, b, c = A[1, 0], A[1, 1], C[0, 0]
        scale = max(1.0, abs(a), abs(b), abs(c))
        expected = (A[0, 0], A[0, 1] - 1.0, B[0, 0], B[1, 0] - 1.0, C[0, 1], D[0, 0])
        if max(abs(v) for v in expected) > 1e-12 * scale:
            raise ValueError("the system is not in the form x1' = x2, x2' = a x1 + b x2 + u, y = c x1")
        return cls(a, b, c)

    def state_space(self) -> control.StateSpace:
        """The plant (3) with states ``x1`` [N s^2], ``x2`` [N s], input ``u`` [N], output ``y`` [N]."""
        return control.ss(
            [[0.0, 1.0], [self.a, self.b]], [[0.0], [1.0]], [[self.c, 0.0]], [[0.0]],
            states=["x1", "x2"], inputs=["u"], outputs=["y"], name="plant",
        )  # fmt: skip

    def input_scale(self, output_gain: OutputGain = "corrected") -> float:
        """Factor ``g`` of the feedforward ``y*''`` and of the feedback ``v`` in ``u`` [s^2].

        ``1/c`` for ``"corrected"`` (the output gain divided out), ``1`` for ``"printed"`` (dropped,
        (9) and (24) as printed; the unit is then inconsistent).
        """
        _check_choice("output_gain", output_gain, OUTPUT_GAINS)
        return 1.0 / self.c if output_gain == "corrected" else 1.0


@dataclass(frozen=True)
class FeedbackCoefficients:
    """Coefficients of the error feedback ``v = kp e1 + ki chi + kd e1'``.

    Parameters
    ----------
    kp : float
        Coefficient of the error ``e1`` [1/s^2].
    ki : float
        Coefficient of its integral ``chi`` [1/s^3].
    kd : float
        Coefficient of its derivative ``e1'`` [1/s].
    """

    kp: float
    ki: float
    kd: float

    def feedback(self, e1: float, chi: float, de1: float) -> float:
        """The feedback ``v`` [N/s^2] for the error ``e1`` [N], its integral ``chi`` [N s] and its
        derivative ``de1`` [N/s]."""
        return self.kp * e1 + self.ki * chi + self.kd * de1

    def characteristic_polynomial(self) -> np.ndarray:
        """``[1, kd, kp, ki]``: the closed-loop error dynamics ``s^3 + kd s^2 + kp s + ki``."""
        return np.array([1.0, self.kd, self.kp, self.ki])


def feedback_coefficients(gains: TripleStepGains, form: Form = "corrected") -> FeedbackCoefficients:
    """Feedback coefficients of the law (23) in terms of ``e1``, ``chi`` and ``e1'``.

    Parameters
    ----------
    gains : TripleStepGains
        ``k0`` [1/s^2], ``k1`` [1/s], ``k2`` [1/s].
    form : {"corrected", "printed"}
        ``"corrected"``: the expansion of (23), ``kp = k0 + 1 + k1 k2``, ``ki = k0 k2``,
        ``kd = k1 + k2``.  ``"printed"``: (24) as printed, ``kp = k0 + 1 - k1^2 + k1 k2``,
        ``ki = k0 (k2 - k1)``, ``kd = k2``.  The ``1`` in ``k0 + 1`` comes from the unit weight of
        ``e3^2`` in ``V2`` and carries the unit 1/s^2.

    Returns
    -------
    FeedbackCoefficients
        ``kp`` [1/s^2], ``ki`` [1/s^3], ``kd`` [1/s].
    """
    _check_choice("form", form, FORMS)
    k0, k1, k2 = gains.k0, gains.k1, gains.k2
    if form == "corrected":
        return FeedbackCoefficients(k0 + 1.0 + k1 * k2, k0 * k2, k1 + k2)
    return FeedbackCoefficients(k0 + 1.0 - k1 * k1 + k1 * k2, k0 * (k2 - k1), k2)


def error_dynamics(gains: TripleStepGains, form: Form = "corrected") -> control.StateSpace:
    """Closed-loop error system ``e1'' = -(kp e1 + ki chi + kd e1') + d`` with ``chi' = e1``.

    This is the error of the plant (3) under the law with the corrected output gain (exact model,
    exact states), ``d`` standing for any unmodelled term in ``e1''``.

    Parameters
    ----------
    gains : TripleStepGains
        ``k0`` [1/s^2], ``k1`` [1/s], ``k2`` [1/s].
    form : {"corrected", "printed"}
        Expansion of (23) used for the feedback (:func:`feedback_coefficients`).

    Returns
    -------
    control.StateSpace
        States and outputs ``chi`` [N s], ``e1`` [N], ``de1`` (``e1'``) [N/s]; input ``d`` [N/s^2].
    """
    k = feedback_coefficients(gains, form)
    A = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-k.ki, -k.kp, -k.kd]]
    return control.ss(
        A, [[0.0], [0.0], [1.0]], np.eye(3), np.zeros((3, 1)),
        states=["chi", "e1", "de1"], inputs=["d"], outputs=["chi", "e1", "de1"], name=f"error_{form}",
    )  # fmt: skip


def error_poles(gains: TripleStepGains, form: Form = "corrected") -> np.ndarray:
    """Poles of :func:`error_dynamics`, the roots of ``s^3 + kd s^2 + kp s + ki`` [rad/s], sorted by
    real part (most negative first)."""
    p = np.asarray(control.poles(error_dynamics(gains, form)))
    return p[np.lexsort((p.imag, p.real))]


@dataclass(frozen=True)
class TripleStepState:
    """State of the discrete law between two samples.

    Parameters
    ----------
    chi : float
        Integral of the error ``e1`` up to the current sample (forward Euler) [N s].
    e1_prev : float
        Error at the previous sample, for the ``"difference"`` derivative [N].
    """

    chi: float = 0.0
    e1_prev: float = 0.0


@dataclass(frozen=True)
class ControlOutput:
    """Plant input of one sample and its three parts, all in N.

    Parameters
    ----------
    u : float
        Plant input ``u0 + u1 + u2`` [N].
    u0 : float
        Steady-state-like part (6), ``-a x1`` [N].
    u1 : float
        Feedforward of the reference dynamics (9), ``g y*'' - b x2`` [N].
    u2 : float
        Error feedback (23), ``g v`` [N].
    """

    u: float
    u0: float
    u1: float
    u2: float


@dataclass(frozen=True)
class LawStep:
    """Result of :meth:`TripleStepLaw.step`; unpacks as ``state, output = law.step(...)``.

    Parameters
    ----------
    state : TripleStepState
        State for the next sample.
    output : ControlOutput
        Plant input of this sample [N].
    """

    state: TripleStepState
    output: ControlOutput

    def __iter__(self) -> Iterator[TripleStepState | ControlOutput]:
        return iter((self.state, self.output))


def triple_step_update(
    coef: np.ndarray, chi: float, e1_prev: float, y_ref: float, dy_ref: float, ddy_ref: float,
    x1: float, x2: float, y: float, saturated: bool,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """Plant input and next law state of one sample, in plain float arithmetic (numba-compatible).

    Parameters
    ----------
    coef : numpy.ndarray
        :meth:`TripleStepLaw.coefficients`: ``a`` [1/s^2], ``b`` [1/s], ``c`` [1/s^2], ``g`` [s^2],
        ``kp`` [1/s^2], ``ki`` [1/s^3], ``kd`` [1/s], ``dt`` [s], derivative flag [-] (0: model, 1:
        difference), at the indices ``COEF_*``.
    chi : float
        Integral of the error up to this sample [N s].
    e1_prev : float
        Error at the previous sample [N].
    y_ref, dy_ref, ddy_ref : float
        Reference [N] and its first [N/s] and second [N/s^2] derivatives at this sample.
    x1, x2 : float
        Plant states at this sample [N s^2], [N s].
    y : float
        Force at this sample [N].
    saturated : bool
        Whether the actuator is saturated, i.e. the last input was not delivered in full.

    Returns
    -------
    tuple of float
        ``(u, u0, u1, u2, chi_next, e1)``: the plant input and its parts [N], the integral for the
        next sample [N s] and this sample's error [N] (the next call's ``e1_prev``).
    """
    a, b, c, g = coef[COEF_A], coef[COEF_B], coef[COEF_C], coef[COEF_G]
    kp, ki, kd, dt = coef[COEF_KP], coef[COEF_KI], coef[COEF_KD], coef[COEF_DT]
    e1 = y_ref - y
    if coef[COEF_DERIVATIVE] == 0.0:
        de1 = dy_ref - c * x2
    else:
        de1 = (e1 - e1_prev) / dt
    u0 = -a * x1
    u1 = g * ddy_ref - b * x2
    u2 = g * (kp * e1 + ki * chi + kd * de1)
    dchi = dt * e1
    # Conditional integration: while saturated, skip an update that would grow |u2| further.
    if saturated and g * ki * dchi * u2 > 0.0:
        dchi = 0.0
    return u0 + u1 + u2, u0, u1, u2, chi + dchi, e1


@dataclass(frozen=True, kw_only=True)
class TripleStepLaw:
    """The triple-step law sampled every ``dt``, for a closed loop run sample by sample.

    At each sample ``k`` the law reads the reference and its derivatives, the plant states and the
    force, and returns the input held over ``[t_k, t_k + dt)``::

        e1 = y* - y
        e1' = y*' - c x2                       (derivative="model")
            = (e1 - e1_prev) / dt              (derivative="difference")
        u  = -a x1 + (g y*'' - b x2) + g (kp e1 + ki chi + kd e1')
        chi_next = chi + dt e1                 (forward Euler; chi_0 = 0)

    The default derivative is the model's: ``y' = c x2`` holds exactly along (3), so
    ``y*' - c x2`` is the error derivative without the delay and the noise of a difference.

    Anti-windup is conditional integration: while ``saturated`` is True, the integral is frozen if
    its update would grow the magnitude of the feedback ``u2``; an update that shrinks it (the
    error has changed sign) still goes through.  The side of the saturation is not passed in: the
    sign of ``u2``, the correction the model-based parts ``u0 + u1`` leave to the feedback, stands
    for it.

    Parameters
    ----------
    plant : PlantModel
        ``a`` [1/s^2], ``b`` [1/s], ``c`` [1/s^2].
    gains : TripleStepGains
        ``k0`` [1/s^2], ``k1`` [1/s], ``k2`` [1/s].
    dt : float
        Sample time [s]; must be > 0.
    form : {"corrected", "printed"}
        Expansion of (23) (:func:`feedback_coefficients`).
    output_gain : {"corrected", "printed"}
        Whether ``c`` is divided out of the feedforward and the feedback (:meth:`PlantModel.input_scale`).
    derivative : {"model", "difference"}
        How ``e1'`` is obtained (see above).
    error_feedback : bool
        False drops the error feedback ``u2`` (``kp = ki = kd = 0``), leaving the model-based parts
        ``u0 + u1``: the ablation that shows what the feedback adds.
    """

    plant: PlantModel
    gains: TripleStepGains
    dt: float
    form: Form = "corrected"
    output_gain: OutputGain = "corrected"
    derivative: Derivative = "model"
    error_feedback: bool = True

    def __post_init__(self):
        _check_choice("form", self.form, FORMS)
        _check_choice("output_gain", self.output_gain, OUTPUT_GAINS)
        _check_choice("derivative", self.derivative, DERIVATIVES)
        dt = float(self.dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        object.__setattr__(self, "dt", dt)

    @classmethod
    def from_settings(cls, plant: PlantModel, settings) -> TripleStepLaw:
        """The law on ``plant`` from the typed ``control`` settings
        (:class:`~mrcascade.settings.ControllerSettings`): ``gains`` (``k0``, ``k1``, ``k2``), ``law``
        (``form``, ``output_gain``) and ``rate_Hz`` [Hz] (``dt = 1 / rate_Hz``)."""
        return cls(plant=plant, gains=TripleStepGains.from_mapping(settings.gains), dt=1.0 / float(settings.rate_Hz),
                   form=settings.law.form, output_gain=settings.law.output_gain)  # fmt: skip

    @property
    def feedback(self) -> FeedbackCoefficients:
        """``kp`` [1/s^2], ``ki`` [1/s^3], ``kd`` [1/s] of the chosen form."""
        return feedback_coefficients(self.gains, self.form)

    def coefficients(self) -> np.ndarray:
        """Per-sample coefficients for :func:`triple_step_update`, shape ``(N_COEFFICIENTS,)``:
        ``a`` [1/s^2], ``b`` [1/s], ``c`` [1/s^2], ``g`` [s^2], ``kp`` [1/s^2], ``ki`` [1/s^3],
        ``kd`` [1/s], ``dt`` [s], derivative flag (0 model, 1 difference) [-]."""
        k, p = self.feedback, self.plant
        flag = 0.0 if self.derivative == "model" else 1.0
        on = 1.0 if self.error_feedback else 0.0
        return np.array([p.a, p.b, p.c, p.input_scale(self.output_gain), on * k.kp, on * k.ki, on * k.kd, self.dt,
                         flag])  # fmt: skip

    def initial_state(self, y_ref: float = 0.0, y: float = 0.0) -> TripleStepState:
        """State at the first sample: integral reset, previous error set to the first error
        ``y_ref - y`` [N] so that a ``"difference"`` derivative starts at zero."""
        return TripleStepState(0.0, float(y_ref) - float(y))

    def step(
        self, state: TripleStepState, y_ref: float, dy_ref: float, ddy_ref: float, x1: float, x2: float, y: float,
        saturated: bool = False,
    ) -> LawStep:  # fmt: skip
        """One sample of the law.

        Parameters
        ----------
        state : TripleStepState
            Integral [N s] and previous error [N].
        y_ref : float
            Reference force [N].
        dy_ref : float
            Its first derivative [N/s].
        ddy_ref : float
            Its second derivative [N/s^2].
        x1 : float
            Plant state ``x1`` [N s^2].
        x2 : float
            Plant state ``x2`` [N s].
        y : float
            Force [N].
        saturated : bool
            Whether the actuator is saturated (conditional integration, see the class).

        Returns
        -------
        LawStep
            Next state and this sample's input; unpacks as ``state, output``.
        """
        u, u0, u1, u2, chi, e1 = triple_step_update(
            self.coefficients(), state.chi, state.e1_prev, y_ref, dy_ref, ddy_ref, x1, x2, y, bool(saturated)
        )
        return LawStep(TripleStepState(float(chi), float(e1)), ControlOutput(float(u), float(u0), float(u1), float(u2)))
