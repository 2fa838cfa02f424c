"""The cascade at the DAQ's 1 kHz: the paper's triple-step law and inverse model, run every millisecond.

The paper's gains make the law unstable when sampled at 1 kHz (``control_rate.csv``).  Here the gains are
mapped so that the sampled error dynamics keep the z-plane poles the paper's design has at the loop's rate:
every continuous error pole is scaled by the ratio of the rates (:func:`~mrcascade.control.rates.gains_at_rate`).
Its settings: ``control.lower_levels.cascade_1kHz.rate_Hz`` (see ``docs/controllers.md``).
"""

from __future__ import annotations

import dataclasses

from ..rates import gains_at_rate
from ..triple_step import TripleStepLaw
from .cascade import current, demand, start
from .registry import ControllerContext, LowerLevel, register

NAME = "cascade_1kHz"


def law(context: ControllerContext) -> TripleStepLaw:
    """The law at ``control.lower_levels.cascade_1kHz.rate_Hz`` with the mapped gains."""
    cfg = context.settings.get(NAME, {})
    if "rate_Hz" not in cfg:
        raise ValueError(f"controller {NAME} needs the setting control.lower_levels.{NAME}.rate_Hz")
    base, rate = context.law, float(cfg["rate_Hz"])
    gains = gains_at_rate(base.gains, base.form, 1.0 / base.dt, rate)
    return dataclasses.replace(base, gains=gains, dt=1.0 / rate)


def parameters(context: ControllerContext):
    """The coefficient vector of :func:`law`."""
    return law(context).coefficients()


CASCADE_1KHZ = register(LowerLevel(name=NAME, label="cascaded control, 1 kHz", n_state=3, parameters=parameters,
                                   start=start, demand=demand, current=current,
                                   uses_reference_derivatives=True, law=law, color="C1",
                                   linestyle="-"))  # fmt: skip
