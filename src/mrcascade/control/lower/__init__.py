"""Lower-level force-tracking controllers: the protocol, the registry, and the built-in controllers.

A controller is one module defining a :class:`LowerLevel` (its name, legend label, state size, parameters
from the settings, and three compiled functions) and calling :func:`register` with it.  Every closed loop
(the Section 4 engine, the seat rig) runs any registered controller by name; the studies run every
registered controller.  The protocol, with a worked example, is in ``docs/controllers.md``.
"""

from __future__ import annotations

from .registry import (
    ControllerContext,
    LowerLevel,
    controller,
    keyed_call,
    lower_current,
    lower_demand,
    lower_start,
    register,
    registered,
    style,
    tracking_controllers,
    unregister,
)

# The built-in controllers register themselves on import, in this order (the order of the tables' rows).
# isort: off
from . import passive, olc_im, cascade, heaviside, inverse_pi, cascade_1khz  # noqa: F401
# isort: on

__all__ = [
    "ControllerContext",
    "LowerLevel",
    "controller",
    "keyed_call",
    "lower_current",
    "lower_demand",
    "lower_start",
    "register",
    "registered",
    "style",
    "tracking_controllers",
    "unregister",
]
