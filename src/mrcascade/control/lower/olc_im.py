"""OLC-IM: open-loop control by the inverse model, the paper's baseline (the desired force straight into
the inverse network behind the force band)."""

from __future__ import annotations

from numba import njit

from .. import kernels as kn
from .registry import LowerLevel, register


@njit(cache=True)
def current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    i_now, _ = kn.inverse_step(u, sig, Wi1, bi1, wi2, bi2)
    return i_now


OLC_IM = register(LowerLevel(name="olc_im", label="OLC-IM",
                             current=current, color="C0", linestyle=":"))  # fmt: skip
