"""The lower-level controller plug-in: a new controller in a few lines runs through the Section 4 study;
the two classic baselines follow their laws."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from numba import njit

from mrcascade.control import kernels as kn
from mrcascade.control.engine import simulate_closed_loop
from mrcascade.control.lower import (
    ControllerContext,
    LowerLevel,
    controller,
    register,
    registered,
    tracking_controllers,
    unregister,
)
from mrcascade.control.lower.inverse_pi import pi_gains
from mrcascade.control.section4 import TrackingSetup, table2_study
from mrcascade.control.triple_step import PlantModel
from mrcascade.settings import ReferenceSettings, from_mapping

from .test_section4 import COMPOSITE, LINEAR, LOOP, MOTION, SINE, _inverse_net, _law

LOWER_LEVELS = {"heaviside": {}, "inverse_pi": {"driver_time_constant_s": 0.005263, "crossover_plant_phase_deg": -45.0,
                                                "phase_margin_deg": 60.0},
                "cascade_1kHz": {"rate_Hz": 1000.0}}  # fmt: skip

# --------------------------------------------------------------------------- a controller in a few lines


@njit(cache=True)
def _start(p, s, sig):
    pass


@njit(cache=True)
def _demand(p, s, sig, diag):
    return sig[kn.SIG_REF]


@njit(cache=True)
def _current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    return p[0]  # a constant current: the simplest controller there is


@pytest.fixture
def half_amp():
    entry = register(LowerLevel(name="half_amp", label="0.5 A", n_state=1, parameters=lambda ctx: np.array([0.5]),
                                start=_start, demand=_demand, current=_current, uses_inverse=False))  # fmt: skip
    yield entry
    unregister("half_amp")


def test_a_registered_controller_runs_through_the_section4_study(half_amp, random_frame, random_net):
    assert registered()[-1] == "half_amp" and "half_amp" in tracking_controllers()
    fwd = random_net(random_frame(), q=5, seed=3)
    references = {name: from_mapping(ReferenceSettings, {**spec, "duration_s": 0.3, "settle_s": 0.1})
                  for name, spec in (("fig11", SINE), ("fig12", COMPOSITE))}  # fmt: skip
    setup = TrackingSetup(fwd, _inverse_net(), LINEAR, _law(), 5, LOOP, MOTION, lower_levels=LOWER_LEVELS)
    ref = pd.DataFrame({"value": [0.0725]}, index=pd.Index(["table2_fig11_max_error"], name="id"))
    result = table2_study(setup, references, ref, noise_N=0.0, seed=1)
    assert list(result.table2["controller"].unique()[:2]) == ["cascade", "olc_im"]  # the paper's two first
    rows = result.table2[result.table2["controller"] == "half_amp"]
    assert list(rows["signal"]) == ["fig11", "fig12"] and rows["mse_kN2"].notna().all()
    run = result.series[result.series["test_id"] == "fig11/half_amp"]
    np.testing.assert_array_equal(run["current_A"].to_numpy(), 0.5)
    assert set(result.variants["signal"]) == {"fig11", "fig12"}  # the variants are the cascade's


def test_unknown_and_duplicate_controllers_are_named():
    with pytest.raises(ValueError, match=r"no controller named 'nope'; registered: \["):
        controller("nope")
    with pytest.raises(ValueError, match="a controller named 'cascade' is registered already"):
        register(controller("cascade"))


# --------------------------------------------------------------------------- the baselines


def test_the_heaviside_law_switches_on_the_sign_of_the_force_error_times_the_force(random_frame, random_net):
    fwd, law = random_net(random_frame(), q=5, seed=3), _law()
    n = 600
    t = np.arange(n) * law.dt
    y_ref = 5000.0 * np.sin(2 * np.pi * 5.0 * t)
    res = simulate_closed_loop(fwd, None, LINEAR, law, 5, displacement_m=0.01 * np.sin(2 * np.pi * 2.0 * t),
                               velocity_m_s=0.126 * np.cos(2 * np.pi * 2.0 * t), y_ref_N=y_ref,
                               force0_N=300.0, controller="heaviside", network_update="delay_line")  # fmt: skip
    f = res.y_meas[0]
    want = np.where((y_ref - f) * f > 0.0, 1.0, 0.0)
    np.testing.assert_array_equal(res.current[0], want)  # i = i_max H((F* - F) F), every control step
    assert 0 < res.current[0].mean() < 1


def test_the_pi_design_rule_gives_its_margin_at_its_crossover():
    import control

    plant = PlantModel.from_second_order(LINEAR)
    tau = 0.005263
    kp, ki, wc = pi_gains(plant, tau, -45.0, 60.0)
    G = control.tf([plant.c], [1.0, -plant.b, -plant.a]) * control.tf([1.0], [tau, 1.0])
    L = control.tf([kp, ki], [1.0, 0.0]) * G
    _, pm, _, _, w_gain_crossover, _ = control.stability_margins(L)
    assert w_gain_crossover == pytest.approx(wc, rel=1e-6) and pm == pytest.approx(60.0, abs=1e-6)
    phase = np.angle(G(1j * wc), deg=True)
    assert phase == pytest.approx(-45.0, abs=1e-9) and kp > 0 and ki > 0
    with pytest.raises(ValueError, match="no PI with positive gains"):
        pi_gains(plant, tau, -20.0, 60.0)


def test_the_inverse_pi_controller_integrates_the_error_and_stops_while_saturated(random_frame, random_net):
    fwd, law = random_net(random_frame(), q=5, seed=3), _law()
    ctx = ControllerContext(law, (0.0, 1.0), 0.0, LOWER_LEVELS)
    kp, ki = controller("inverse_pi").parameter_vector(ctx)
    n = 400
    t = np.arange(n) * law.dt
    res = simulate_closed_loop(fwd, _inverse_net(), LINEAR, law, 5, displacement_m=0.01 * np.sin(12.6 * t),
                               velocity_m_s=0.126 * np.cos(12.6 * t), y_ref_N=600.0 + 0 * t, controller="inverse_pi",
                               network_update="delay_line", band_limit=True, context=ctx)  # fmt: skip
    e = res.y_ref[0] - res.y_meas[0]
    u2 = res.u2[0]
    np.testing.assert_allclose(res.u[0], res.y_ref[0] + u2)  # u = F* + kp e + ki integral
    integral = (u2 - kp * e) / ki
    step = np.diff(integral)
    # the integral grows by dt e, except where the current saturates and e would wind it further
    held = np.isclose(step, 0.0, atol=1e-12)
    np.testing.assert_allclose(step[~held], law.dt * e[:-1][~held], rtol=1e-9, atol=1e-12)
    assert math.isfinite(res.y[0, -1])
