"""Compiled building blocks of every closed loop: network evaluation, the observer, the law, the inverse step.

The Section 4 engine (:mod:`mrcascade.control.engine`) and the seat rig (:mod:`mrcascade.seat.rig`) are
built from these, and so is every lower-level controller (:mod:`mrcascade.control.lower`).  A loop hands
a controller the signals of one control step in a float64 vector indexed by the ``SIG_*`` constants and
reads what it reports from a vector indexed by ``DIAG_*`` (see ``docs/controllers.md``).
"""

from __future__ import annotations

import math

from numba import njit

from .triple_step import triple_step_update

__all__ = [
    "DIAG_NAMES",
    "SIG_NAMES",
    "fast_tanh",
    "forward_at",
    "forward_pre",
    "inverse_step",
    "inverse_with_band",
    "law_update",
    "network4",
    "no_start",
    "observer_step",
    "reference_demand",
]

# Signals of one control step, as a loop hands them to a controller (sig[SIG_*]), with units.
SIG_NAMES: tuple[str, ...] = (
    "ref_N",  # desired (reference) force y*
    "dref_N_s",  # its first derivative
    "ddref_N_s2",  # its second derivative
    "force_meas_N",  # measured force
    "displacement_m",  # piston displacement
    "velocity_m_s",  # piston velocity
    "x1_hat_Ns2",  # observer state x1 (or the plant's with exact states)
    "x2_hat_Ns",  # observer state x2
    "band_low_current_N",  # forward network's force at the lowest current, this sample
    "band_high_current_N",  # forward network's force at the highest current, this sample
    "current_last_A",  # the current of the last model period (the inverse network's memory input)
    "current_min_A",  # admissible current range
    "current_max_A",
    "band",  # 1.0: the band is in front of the inverse network
    "dt_s",  # control sample time
)
(SIG_REF, SIG_DREF, SIG_DDREF, SIG_YMEAS, SIG_X, SIG_V, SIG_X1H, SIG_X2H, SIG_FLO, SIG_FHI, SIG_ILAST, SIG_ILO, SIG_IHI,
 SIG_BAND, SIG_DT) = range(len(SIG_NAMES))  # fmt: skip

# What a controller reports for one control step (diag[DIAG_*]).
DIAG_NAMES: tuple[str, ...] = ("u_N", "u0_N", "u1_N", "u2_N", "saturated")
DIAG_U, DIAG_U0, DIAG_U1, DIAG_U2, DIAG_SAT = range(len(DIAG_NAMES))


@njit(cache=True, inline="always")
def fast_tanh(a):
    """``tanh(a)`` through one exp: about twice as fast as libm's, within 4e-16 of it (``exp(2a) = inf`` gives 1)."""
    return 1.0 - 2.0 / (math.exp(2.0 * a) + 1.0)


@njit(cache=True, inline="always")
def network4(W1, b1, w2, b2, x0, x1, x2, x3):
    """Output of a 4-input tanh network on physical inputs (weights with the scalers folded in)."""
    out = b2
    for j in range(W1.shape[0]):
        out += w2[j] * fast_tanh(b1[j] + W1[j, 0] * x0 + W1[j, 1] * x1 + W1[j, 2] * x2 + W1[j, 3] * x3)
    return out


@njit(cache=True, inline="always")
def forward_pre(W1, b1, x1, x2, x3, pre):
    """The forward network's hidden pre-activations without the current term, into ``pre``."""
    for j in range(W1.shape[0]):
        pre[j] = b1[j] + W1[j, 1] * x1 + W1[j, 2] * x2 + W1[j, 3] * x3


@njit(cache=True, inline="always")
def forward_at(W1, pre, w2, b2, current):
    """The forward network's output at ``current`` from the shared pre-activations."""
    out = b2
    for j in range(W1.shape[0]):
        out += w2[j] * fast_tanh(pre[j] + W1[j, 0] * current)
    return out


@njit(cache=True, inline="always")
def observer_step(Ao, Bo, L, c_o, o1, o2, force, y_meas):
    """One step of the predictor observer ``x_hat+ = Ao x_hat + Bo F + L (y - c x1_hat)``."""
    innov = y_meas - c_o * o1
    return (Ao[0, 0] * o1 + Ao[0, 1] * o2 + Bo[0] * force + L[0] * innov,
            Ao[1, 0] * o1 + Ao[1, 1] * o2 + Bo[1] * force + L[1] * innov)  # fmt: skip


law_update = njit(cache=True)(triple_step_update)


@njit(cache=True, inline="always")
def inverse_with_band(u, band, fa, fb, Wi1, bi1, wi2, bi2, x, v, i_last, i_lo, i_hi):
    """Current for the desired force ``u`` and whether it saturates: with ``band``, a force at or beyond an
    edge of ``[min(fa, fb), max(fa, fb)]`` (the forward network at ``i_lo``, ``i_hi``) gets that edge's
    current directly; otherwise the inverse network's current, clipped to ``[i_lo, i_hi]``."""
    if band:
        if u <= min(fa, fb):
            return (i_lo if fa <= fb else i_hi), True
        if u >= max(fa, fb):
            return (i_hi if fb >= fa else i_lo), True
    raw = network4(Wi1, bi1, wi2, bi2, x, v, u, i_last)
    i_now = min(max(raw, i_lo), i_hi)
    return i_now, i_now != raw


@njit(cache=True, inline="always")
def inverse_step(u, sig, Wi1, bi1, wi2, bi2):
    """:func:`inverse_with_band` for the desired force ``u`` on the signals ``sig`` of this control step."""
    return inverse_with_band(u, sig[SIG_BAND] != 0.0, sig[SIG_FLO], sig[SIG_FHI], Wi1, bi1, wi2, bi2, sig[SIG_X],
                             sig[SIG_V], sig[SIG_ILAST], sig[SIG_ILO], sig[SIG_IHI])  # fmt: skip


@njit(cache=True, inline="always")
def store(out, r, k, values):
    """Write one control step's outputs: ``out[j, r, k] = values[j]`` for every row ``j``."""
    for j in range(len(values)):
        out[j, r, k] = values[j]


@njit(cache=True)
def no_start(p, s, sig):
    """A controller's ``start`` that does nothing (its state stays zero)."""


@njit(cache=True)
def reference_demand(p, s, sig, diag):
    """A controller's ``demand`` that passes the desired force on unchanged [N]."""
    return sig[SIG_REF]
