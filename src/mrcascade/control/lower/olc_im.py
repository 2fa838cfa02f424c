"""OLC-IM: open-loop control by the inverse model, the paper's baseline (the desired force straight into
the inverse network behind the force band)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .. import kernels as kn
from .registry import ControllerContext, LowerLevel, register


def parameters(context: ControllerContext) -> np.ndarray:
    return np.zeros(0)


@njit(cache=True)
def start(p, s, sig):
    pass


@njit(cache=True)
def demand(p, s, sig, diag):
    return sig[kn.SIG_REF]


@njit(cache=True)
def current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    i_now, _ = kn.inverse_step(u, sig, Wi1, bi1, wi2, bi2)
    return i_now


OLC_IM = register(LowerLevel(name="olc_im", label="OLC-IM", n_state=1, parameters=parameters, start=start,
                             demand=demand, current=current, color="C0", linestyle=":"))  # fmt: skip
