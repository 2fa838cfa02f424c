"""The clipped-optimal (Heaviside) law of Dyke, Spencer, Sain and Carlson (1996), a classic MR baseline.

``i = i_max H((F* - F) F)``: the highest current while the measured force ``F`` must grow in magnitude in
its own direction to reach the desired force ``F*``, the lowest otherwise.  It needs no model of the
damper (no inverse network, no force band); ``F`` is the load cell's reading (see ``docs/controllers.md``).
"""

from __future__ import annotations

from numba import njit

from .. import kernels as kn
from .registry import LowerLevel, register


@njit(cache=True)
def current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    f = sig[kn.SIG_YMEAS]
    return sig[kn.SIG_IHI] if (u - f) * f > 0.0 else sig[kn.SIG_ILO]


HEAVISIDE = register(LowerLevel(name="heaviside", label="clipped-optimal (Heaviside)",
                                current=current,
                                uses_inverse=False, color="C2", linestyle="-."))  # fmt: skip
