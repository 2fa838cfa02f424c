"""The plant (3) under the triple-step law as python-control systems, for the linear analysis.

:func:`closed_loop` is the continuous loop with exact states, :func:`sampled_closed_loop` the loop of
:class:`~mrcascade.control.triple_step.TripleStepLaw` sampled every ``dt`` with the plant discretised
exactly under a zero-order hold; their poles are the tables of :mod:`mrcascade.control.analysis`.
See ``docs/triple_step.md`` for the law and its equations.
"""

from __future__ import annotations

import control
import numpy as np

from .triple_step import Form, OutputGain, PlantModel, TripleStepGains, TripleStepLaw, feedback_coefficients

__all__ = ["closed_loop", "sampled_closed_loop"]


def closed_loop(
    plant: PlantModel, gains: TripleStepGains, form: Form = "corrected", output_gain: OutputGain = "corrected"
) -> control.StateSpace:
    """The plant (3) under the triple-step law with exact states, continuous time.

    ``u = -a x1 + (g y*'' - b x2) + g v`` with ``v = kp e1 + ki chi + kd e1'``, ``e1 = y* - c x1``,
    ``e1' = y*' - c x2``, ``chi' = e1`` and ``g`` from :meth:`PlantModel.input_scale`.

    Parameters
    ----------
    plant : PlantModel
        ``a`` [1/s^2], ``b`` [1/s], ``c`` [1/s^2].
    gains : TripleStepGains
        ``k0`` [1/s^2], ``k1`` [1/s], ``k2`` [1/s].
    form : {"corrected", "printed"}
        Expansion of (23) (:func:`feedback_coefficients`).
    output_gain : {"corrected", "printed"}
        Whether the output gain ``c`` is divided out of the feedforward and the feedback.

    Returns
    -------
    control.StateSpace
        States ``x1`` [N s^2], ``x2`` [N s], ``chi`` [N s]; inputs the reference and its first two
        derivatives ``y_ref`` [N], ``dy_ref`` [N/s], ``ddy_ref`` [N/s^2]; outputs the force ``y`` [N],
        the error ``e1`` [N] and the plant input ``u`` [N].  Start it from ``x = 0`` for a plant at
        rest with the integral reset.
    """
    k = feedback_coefficients(gains, form)
    g = plant.input_scale(output_gain)
    a, b, c = plant.a, plant.b, plant.c
    # u = Ku x + Lu r, with x = (x1, x2, chi) and r = (y_ref, dy_ref, ddy_ref)
    Ku = np.array([-a - g * k.kp * c, -b - g * k.kd * c, g * k.ki])
    Lu = np.array([g * k.kp, g * k.kd, g])
    A = np.array([[0.0, 1.0, 0.0], [a, b, 0.0], [-c, 0.0, 0.0]])
    A[1] += Ku
    B = np.array([[0.0, 0.0, 0.0], Lu, [1.0, 0.0, 0.0]])
    C = np.array([[c, 0.0, 0.0], [-c, 0.0, 0.0], Ku])
    D = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], Lu])
    return control.ss(
        A, B, C, D, states=["x1", "x2", "chi"], inputs=["y_ref", "dy_ref", "ddy_ref"], outputs=["y", "e1", "u"],
        name=f"closed_loop_{form}_{output_gain}",
    )  # fmt: skip


def sampled_closed_loop(law: TripleStepLaw) -> control.StateSpace:
    """The plant (3), discretised exactly under a zero-order hold, with :class:`TripleStepLaw` unsaturated.

    Parameters
    ----------
    law : TripleStepLaw
        The law; its ``dt`` [s] is the sample time.

    Returns
    -------
    control.StateSpace
        Discrete-time, sample time ``law.dt``; states ``x1`` [N s^2], ``x2`` [N s], ``chi`` [N s],
        ``e1_prev`` [N]; inputs ``y_ref`` [N], ``dy_ref`` [N/s], ``ddy_ref`` [N/s^2]; outputs ``y``
        [N], ``e1`` [N], ``u`` [N].  Its poles tell whether the sampled loop is stable at ``dt``.
    """
    p, k, dt = law.plant, law.feedback, law.dt
    g = p.input_scale(law.output_gain)
    plant_d = control.c2d(p.state_space(), dt, method="zoh")
    Ad, Bd = np.asarray(plant_d.A, dtype=float), np.asarray(plant_d.B, dtype=float)[:, 0]
    # rows over x = (x1, x2, chi, e1_prev) and r = (y_ref, dy_ref, ddy_ref)
    e1_x, e1_r = np.array([-p.c, 0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    if law.derivative == "model":
        de1_x, de1_r = np.array([0.0, -p.c, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    else:
        de1_x, de1_r = (e1_x - np.array([0.0, 0.0, 0.0, 1.0])) / dt, e1_r / dt
    u_x = np.array([-p.a, -p.b, 0.0, 0.0]) + g * (k.kp * e1_x + k.ki * np.array([0.0, 0.0, 1.0, 0.0]) + k.kd * de1_x)
    u_r = g * (np.array([0.0, 0.0, 1.0]) + k.kp * e1_r + k.kd * de1_r)
    A = np.zeros((4, 4))
    A[:2, :2] = Ad
    A[:2] += np.outer(Bd, u_x)
    A[2] = np.array([0.0, 0.0, 1.0, 0.0]) + dt * e1_x
    A[3] = e1_x
    B = np.vstack([np.outer(Bd, u_r), dt * e1_r, e1_r])
    C = np.vstack([[p.c, 0.0, 0.0, 0.0], e1_x, u_x])
    D = np.vstack([np.zeros(3), e1_r, u_r])
    return control.ss(
        A, B, C, D, dt, states=["x1", "x2", "chi", "e1_prev"], inputs=["y_ref", "dy_ref", "ddy_ref"],
        outputs=["y", "e1", "u"], name=f"sampled_{law.form}_{law.output_gain}",
    )  # fmt: skip
