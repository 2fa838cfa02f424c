"""The paper's cascaded controller: the triple-step law (Section 3.2) in front of the inverse model."""

from __future__ import annotations

import numpy as np
from numba import njit

from .. import kernels as kn
from .registry import ControllerContext, LowerLevel, register

CHI, E1_PREV, SATURATED = range(3)  # the state: error integral [N s], last error [N], saturation of the last current


def parameters(context: ControllerContext) -> np.ndarray:
    """The law's coefficient vector (:meth:`~mrcascade.control.triple_step.TripleStepLaw.coefficients`)."""
    return context.law.coefficients()


@njit(cache=True)
def start(p, s, sig):
    s[E1_PREV] = sig[kn.SIG_REF] - sig[kn.SIG_YMEAS]


@njit(cache=True)
def demand(p, s, sig, diag):
    u, u0, u1, u2, chi, e1 = kn.law_update(
        p, s[CHI], s[E1_PREV], sig[kn.SIG_REF], sig[kn.SIG_DREF], sig[kn.SIG_DDREF], sig[kn.SIG_X1H], sig[kn.SIG_X2H],
        sig[kn.SIG_YMEAS], s[SATURATED] != 0.0,
    )  # fmt: skip
    s[CHI], s[E1_PREV] = chi, e1
    diag[kn.DIAG_U0], diag[kn.DIAG_U1], diag[kn.DIAG_U2] = u0, u1, u2
    return u


@njit(cache=True)
def current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    i_now, saturated = kn.inverse_step(u, sig, Wi1, bi1, wi2, bi2)
    s[SATURATED] = 1.0 if saturated else 0.0
    diag[kn.DIAG_SAT] = s[SATURATED]
    return i_now


CASCADE = register(LowerLevel(name="cascade", label="cascaded control", n_state=3, parameters=parameters, start=start,
                              demand=demand, current=current, uses_reference_derivatives=True, color="C3",
                              linestyle="-"))  # fmt: skip
