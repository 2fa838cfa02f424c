"""The passive damper: a constant coil current, whatever the desired force (the paper's passive seat)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .registry import ControllerContext, LowerLevel, register


def parameters(context: ControllerContext) -> np.ndarray:
    return np.array([context.passive_current_A])


@njit(cache=True)
def current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    return p[0]


PASSIVE = register(LowerLevel(name="passive", label="passive", parameters=parameters,
                              current=current, tracks_force=False, uses_inverse=False,
                              initial_current=lambda context: context.passive_current_A, color="k",
                              linestyle="--"))  # fmt: skip
