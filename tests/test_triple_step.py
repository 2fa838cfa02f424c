"""The triple-step law of Section 3.2: the expansion of (23), the output gain, stability and sampling."""

from __future__ import annotations

import math

import control
import numba
import numpy as np
import pytest

from mrcascade.control.closed_loops import closed_loop, sampled_closed_loop
from mrcascade.control.triple_step import (
    N_COEFFICIENTS,
    FeedbackCoefficients,
    PlantModel,
    TripleStepGains,
    TripleStepLaw,
    TripleStepState,
    error_dynamics,
    error_poles,
    feedback_coefficients,
    triple_step_update,
)
from mrcascade.identification.linear_block import SecondOrder

# The paper's numbers (Section 3.2 and Section 4)
A_PAPER, B_PAPER, C_PAPER = -579900.0, -671.5, 579800.0
PLANT = PlantModel(A_PAPER, B_PAPER, C_PAPER)
GAINS = TripleStepGains(3994.0, 2496.0, 2000.0)
AMPLITUDE_N, FREQUENCY_HZ = 2500.0, 5.0  # y* = 2.5 sin(2 pi 5 t) kN
OMEGA = 2 * math.pi * FREQUENCY_HZ


def reference(t):
    """y*, y*', y*'' of the 5 Hz test signal, shape (3, len(t)) [N, N/s, N/s^2]."""
    t = np.asarray(t, dtype=float)
    s, c = np.sin(OMEGA * t), np.cos(OMEGA * t)
    return np.vstack([AMPLITUDE_N * s, AMPLITUDE_N * OMEGA * c, -AMPLITUDE_N * OMEGA**2 * s])


def law_23(k0, k1, k2, e1, chi, de1):
    """Equation (23) evaluated step by step as printed: u2 = k1 e1' + (k0 + 1) e1 - k2 e3."""
    e2_star = -k1 * e1 - k0 * chi
    e3 = e2_star - de1
    return k1 * de1 + (k0 + 1.0) * e1 - k2 * e3


def lyapunov_terms(gains, x):
    """e3, V2 and dV2/dt along the corrected error dynamics for states x = (chi, e1, e1'), shape (3, n)."""
    k0, k1 = gains.k0, gains.k1
    k = feedback_coefficients(gains, "corrected")
    chi, e1, de1 = x
    dde1 = -(k.kp * e1 + k.ki * chi + k.kd * de1)
    e3 = -k1 * e1 - k0 * chi - de1
    de3 = -k1 * de1 - k0 * e1 - dde1
    v2 = 0.5 * e1**2 + 0.5 * k0 * chi**2 + 0.5 * e3**2
    dv2 = e1 * de1 + k0 * chi * e1 + e3 * de3
    return e3, v2, dv2


def run_sampled_loop(law, t_end, reference_fn=reference, u_limits=None, use_saturation_flag=True):
    """The law in a Python loop against the exact ZOH discretisation of the plant, from rest.

    Returns the sample times [s], the error e1 [N] and the integral chi [N s] at each sample; stops
    (NaN thereafter) once the error exceeds 1e30 N.
    """
    plant_d = control.c2d(law.plant.state_space(), law.dt, method="zoh")
    Ad, Bd = np.asarray(plant_d.A), np.asarray(plant_d.B)[:, 0]
    n = round(t_end / law.dt)
    t = np.arange(n) * law.dt
    r = reference_fn(t)
    e = np.full(n, np.nan)
    chi = np.full(n, np.nan)
    x = np.zeros(2)
    state = law.initial_state(r[0, 0], 0.0)
    saturated = False
    for k in range(n):
        y = law.plant.c * x[0]
        e[k], chi[k] = r[0, k] - y, state.chi
        if abs(e[k]) > 1e30:
            break
        state, out = law.step(state, r[0, k], r[1, k], r[2, k], x[0], x[1], y, saturated and use_saturation_flag)
        u = out.u if u_limits is None else min(max(out.u, u_limits[0]), u_limits[1])
        saturated = u != out.u
        x = Ad @ x + Bd * u
    return t, e, chi


# --- the expansion of (23) -------------------------------------------------------------------------------------------


def test_corrected_coefficients_equal_the_expansion_of_23():
    rng = np.random.default_rng(23)
    for _ in range(50):
        k0, k1, k2 = rng.uniform(0.1, 5000.0, size=3)
        e1, chi, de1 = rng.normal(size=3) * np.array([100.0, 1.0, 1e4])
        k = feedback_coefficients(TripleStepGains(k0, k1, k2), "corrected")
        expected = law_23(k0, k1, k2, e1, chi, de1)
        assert k.feedback(e1, chi, de1) == pytest.approx(expected, rel=1e-10, abs=1e-12 * abs(k.kp * e1))
        assert (k.kp, k.ki, k.kd) == pytest.approx((k0 + 1 + k1 * k2, k0 * k2, k1 + k2), rel=1e-14)


def test_printed_24_is_23_with_k2_replaced_by_k2_minus_k1():
    """Where (24) comes from: e1' replaced by e2* in the term k1 e1' of (23), i.e. k2 -> k2 - k1."""
    rng = np.random.default_rng(24)
    for _ in range(50):
        k0, k1, k2 = rng.uniform(0.1, 5000.0, size=3)
        e1, chi, de1 = rng.normal(size=3) * np.array([100.0, 1.0, 1e4])
        printed = feedback_coefficients(TripleStepGains(k0, k1, k2), "printed").feedback(e1, chi, de1)
        e2_star = -k1 * e1 - k0 * chi
        slip = k1 * e2_star + (k0 + 1.0) * e1 - k2 * (e2_star - de1)
        scale = abs(k1 * k2 * e1) + abs(k0 * k2 * chi) + abs(k2 * de1)
        assert printed == pytest.approx(slip, abs=1e-10 * scale)
        assert printed == pytest.approx(law_23(k0, k1, k2 - k1, e1, chi, de1), abs=1e-10 * scale)


def test_gains_and_choices_are_validated():
    for bad in ((0.0, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, math.nan)):
        with pytest.raises(ValueError, match="gain"):
            TripleStepGains(*bad)
    with pytest.raises(ValueError, match="form"):
        feedback_coefficients(GAINS, "typeset")
    with pytest.raises(ValueError, match="output_gain"):
        TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4, output_gain="dropped")
    with pytest.raises(ValueError, match="dt"):
        TripleStepLaw(plant=PLANT, gains=GAINS, dt=0.0)
    assert TripleStepGains.from_mapping({"k0": 3994, "k1": 2496, "k2": 2000}) == GAINS


def test_plant_model_from_the_identified_second_order_block():
    wn = math.sqrt(-A_PAPER)
    block = SecondOrder(wn, -B_PAPER / (2 * wn), C_PAPER / -A_PAPER)
    plant = PlantModel.from_second_order(block)
    assert (plant.a, plant.b, plant.c) == pytest.approx((A_PAPER, B_PAPER, C_PAPER), rel=1e-12)
    assert PlantModel.from_state_space(PLANT.state_space()) == PLANT
    with pytest.raises(ValueError, match="form"):
        PlantModel.from_state_space(control.ss(block.tf()))  # controllable canonical form: y = C x, C != [c, 0]
    assert PLANT.input_scale("corrected") == pytest.approx(1 / C_PAPER)
    assert PLANT.input_scale("printed") == 1.0


# --- stability of the error dynamics ---------------------------------------------------------------------------------


def test_error_poles_with_the_paper_gains():
    corrected = error_poles(GAINS, "corrected")
    printed = error_poles(GAINS, "printed")
    for form, poles in (("corrected", corrected), ("printed", printed)):
        k = feedback_coefficients(GAINS, form)
        np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(np.roots(k.characteristic_polynomial())))
    # corrected: -2494.40, -2000.00 and a slow integral pole -1.601 rad/s, all real
    assert np.all(corrected.real < 0)
    np.testing.assert_allclose(corrected, [-2494.3968, -2000.0020, -1.601187], rtol=1e-6)
    np.testing.assert_allclose(corrected.imag, 0.0, atol=1e-9)
    # printed: the e3 mode sits at k1 - k2 = +496 rad/s; its unit couplings to (chi, e1) move it by about
    # -1 / ((k1 - k2) + k1) = -3.3e-4 rad/s (measured 495.99967), hence the tolerance of 1e-2 rad/s
    unstable = printed[printed.real > 0]
    assert len(unstable) == 1
    assert abs(unstable[0].imag) < 1e-9
    assert unstable[0].real == pytest.approx(GAINS.k1 - GAINS.k2, abs=1e-2)
    assert feedback_coefficients(GAINS, "printed").ki < 0  # constant term k0 (k2 - k1) of the polynomial


def test_closed_loop_poles_follow_from_the_output_gain():
    for form in ("corrected", "printed"):
        # c divided out: the plant under the law has exactly the error dynamics' poles
        p = np.sort_complex(control.poles(closed_loop(PLANT, GAINS, form, "corrected")))
        np.testing.assert_allclose(p, np.sort_complex(error_poles(GAINS, form)), rtol=1e-6)
        # c dropped: e1'' = (1 - c) y*'' - c v, characteristic polynomial s^3 + c (kd s^2 + kp s + ki)
        k = feedback_coefficients(GAINS, form)
        expected = np.roots([1.0, C_PAPER * k.kd, C_PAPER * k.kp, C_PAPER * k.ki])
        p = np.sort_complex(control.poles(closed_loop(PLANT, GAINS, form, "printed")))
        np.testing.assert_allclose(p, np.sort_complex(expected), rtol=1e-6)


def test_lyapunov_function_decreases_as_designed():
    rng = np.random.default_rng(2)
    sys = error_dynamics(GAINS, "corrected")
    x0 = rng.normal(size=3) * np.array([1e-2, 10.0, 1e4])  # chi [N s], e1 [N], e1' [N/s]
    t = np.linspace(0.0, 5e-3, 5001)  # the fast modes settle within a few ms
    x = control.initial_response(sys, t, x0).outputs
    e3, v2, dv2 = lyapunov_terms(GAINS, x)
    assert np.all(np.diff(v2) <= 1e-12 * v2[0])
    assert v2[-1] < 0.5 * v2[0]
    designed = -GAINS.k1 * x[1] ** 2 - GAINS.k2 * e3**2
    np.testing.assert_allclose(dv2, designed, rtol=1e-9, atol=1e-9 * np.abs(designed).max())
    # the simulated V2 itself has that derivative (central differences, interior points)
    numeric = np.gradient(v2, t)[1:-1]
    np.testing.assert_allclose(numeric, designed[1:-1], atol=1e-3 * np.abs(designed).max())


def test_printed_form_has_v2_dot_with_k2_minus_k1():
    rng = np.random.default_rng(3)
    x = control.initial_response(
        error_dynamics(GAINS, "printed"), np.linspace(0, 2e-3, 201), rng.normal(size=3)
    ).outputs
    k0, k1, k2 = GAINS.k0, GAINS.k1, GAINS.k2
    k = feedback_coefficients(GAINS, "printed")
    chi, e1, de1 = x
    e3 = -k1 * e1 - k0 * chi - de1
    dv2 = e1 * de1 + k0 * chi * e1 + e3 * (-k1 * de1 - k0 * e1 + k.kp * e1 + k.ki * chi + k.kd * de1)
    expected = -k1 * e1**2 - (k2 - k1) * e3**2  # indefinite since k2 < k1
    np.testing.assert_allclose(dv2, expected, atol=1e-9 * np.abs(expected).max())


# --- continuous-time closed loop, exact states ------------------------------------------------------------------------


def test_continuous_closed_loop_tracking():
    t = np.arange(0.0, 0.6 + 1e-5, 2e-5)
    # corrected law: the error is the initial-condition response (plant at rest, y*'(0) = 78.5 kN/s)
    e = control.forced_response(closed_loop(PLANT, GAINS), t, reference(t)).outputs[1]
    assert 5.0 < np.abs(e).max() < 20.0  # measured 12.9 N within the first ms
    late = np.abs(e[t >= 0.2]).max()
    assert late < 0.03  # measured 0.018 N: the tail of the slow integral pole (-1.6 rad/s)
    # that tail decays at the slow pole's rate
    slow = error_poles(GAINS)[-1].real
    assert np.abs(e[t >= 0.5]).max() / late == pytest.approx(math.exp(slow * 0.3), rel=0.05)


def test_printed_expansion_diverges_in_closed_loop():
    t = np.arange(0.0, 0.1 + 1e-5, 2e-5)
    e = control.forced_response(closed_loop(PLANT, GAINS, "printed"), t, reference(t)).outputs[1]
    assert abs(e[-1]) > 1e3 * AMPLITUDE_N  # measured 9e22 N at 0.1 s
    rate = math.log(abs(e[-1]) / abs(e[t >= 0.05][0])) / 0.05
    assert rate == pytest.approx(GAINS.k1 - GAINS.k2, rel=0.01)


def test_dropped_output_gain_is_stable_in_continuous_time_with_a_feedforward_error():
    """With c dropped the feedforward is c times too large and the loop gain c times too high: poles at
    -2.6e9, -1110 and -1.6 rad/s, stable in continuous time; the error is the mismatch (1 - c) y*''
    filtered by the stiff loop, E = (1 - c) s^3 Y* / (s^3 + c (kd s^2 + kp s + ki))."""
    t = np.arange(0.0, 0.6 + 1e-5, 2e-5)
    e = control.forced_response(closed_loop(PLANT, GAINS, "corrected", "printed"), t, reference(t)).outputs[1]
    k = feedback_coefficients(GAINS)
    s = 1j * OMEGA
    predicted = abs((1 - C_PAPER) * s**3 / (s**3 + C_PAPER * (k.kd * s**2 + k.kp * s + k.ki))) * AMPLITUDE_N
    assert predicted == pytest.approx(0.50, abs=0.01)
    # measured 0.504 N: the steady amplitude plus the tail (about 0.01 N) of the slow integral pole
    assert np.abs(e[t >= 0.4]).max() == pytest.approx(predicted, rel=0.05)
    # with the printed expansion as well, the +496 rad/s mode survives (moved to +619 rad/s)
    assert np.max(control.poles(closed_loop(PLANT, GAINS, "printed", "printed")).real) > 600


def test_closed_loop_input_is_the_sampled_law_at_the_same_state():
    rng = np.random.default_rng(5)
    for form, gain in (("corrected", "corrected"), ("printed", "printed"), ("corrected", "printed")):
        sys = closed_loop(PLANT, GAINS, form, gain)
        law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4, form=form, output_gain=gain)
        x = rng.normal(size=3) * np.array([1e-3, 0.1, 1.0])
        r = rng.normal(size=3) * np.array([1e3, 1e5, 1e7])
        y, e1, u = np.asarray(sys.C) @ x + np.asarray(sys.D) @ r
        _, out = law.step(TripleStepState(x[2], 0.0), r[0], r[1], r[2], x[0], x[1], C_PAPER * x[0])
        assert y == pytest.approx(C_PAPER * x[0])
        assert e1 == pytest.approx(r[0] - y)
        assert u == pytest.approx(out.u, rel=1e-9)
        assert out.u == pytest.approx(out.u0 + out.u1 + out.u2)


# --- the sampled law -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("dt", "bound"), [(1e-4, 0.6), (2e-4, 1.1)])
def test_sampled_law_tracks_at_high_rates(dt, bound):
    """Measured steady error (max over 0.4-0.6 s): 0.44 N at 0.1 ms, 0.80 N at 0.2 ms, roughly
    proportional to dt (the input is held over each interval)."""
    law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=dt)
    t, e, _ = run_sampled_loop(law, 0.6)
    steady = np.abs(e[t >= 0.4]).max()
    assert 0.5 * bound < steady < bound
    # the loop agrees with the linear sampled closed loop
    sys = sampled_closed_loop(law)
    e_lin = control.forced_response(sys, t, reference(t)).outputs[1]
    np.testing.assert_allclose(e, e_lin, atol=1e-6 * np.abs(e).max())
    poles = np.asarray(control.poles(sys))
    assert np.abs(poles).max() < 1.0


def test_sampled_law_is_unstable_at_1_kHz():
    """At 1 ms one of the fast poles (designed at -2000 and -2494 rad/s) leaves the unit circle: a real
    pole at z = -3.32, so the error alternates in sign and grows 3.32 times per sample.  The loop is
    stable only for dt below 0.513 ms (about 1.95 kHz); at 0.5 ms it rings (z = -0.94)."""
    law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-3)
    poles = np.asarray(control.poles(sampled_closed_loop(law)))
    worst = poles[np.argmax(np.abs(poles))]
    assert abs(worst.imag) < 1e-9 and worst.real == pytest.approx(-3.32, abs=0.02)
    _, e, _ = run_sampled_loop(law, 0.04)
    assert np.abs(e[-1]) > 1e6 * AMPLITUDE_N
    growth = np.abs(e[-10:] / e[-11:-1])
    np.testing.assert_allclose(growth, abs(worst), rtol=0.01)
    assert np.all(np.sign(e[-10:]) == -np.sign(e[-11:-1]))
    # the stability limit of the sample time
    radius = {dt: np.abs(control.poles(sampled_closed_loop(TripleStepLaw(plant=PLANT, gains=GAINS, dt=dt)))).max()
              for dt in (5.0e-4, 5.25e-4)}  # fmt: skip
    assert radius[5.0e-4] < 1.0 < radius[5.25e-4]


def test_sampled_law_with_dropped_output_gain_is_unstable_at_any_rate():
    for dt in (1e-3, 1e-4, 1e-5):
        law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=dt, output_gain="printed")
        assert np.abs(control.poles(sampled_closed_loop(law))).max() > 1e3


def test_difference_derivative_tracks_at_10_kHz_but_needs_a_faster_loop():
    law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4, derivative="difference")
    t, e, _ = run_sampled_loop(law, 0.6)
    assert np.abs(e[t >= 0.4]).max() < 0.6  # measured 0.47 N
    e_lin = control.forced_response(sampled_closed_loop(law), t, reference(t)).outputs[1]
    np.testing.assert_allclose(e, e_lin, atol=1e-6 * np.abs(e).max())
    # unstable already at 0.5 ms (spectral radius 1.21), where the model derivative is still stable
    slow = TripleStepLaw(plant=PLANT, gains=GAINS, dt=5e-4, derivative="difference")
    assert np.abs(control.poles(sampled_closed_loop(slow))).max() > 1.1


# --- anti-windup and the plain-float kernel ---------------------------------------------------------------------------


def test_integral_stops_in_the_saturating_direction():
    law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4)
    # e1 = 100 N > 0 with u2 > 0: integrating would grow u2
    args = (1000.0, 0.0, 0.0, 900.0 / C_PAPER, 0.0, 900.0)
    free, out = law.step(TripleStepState(0.5, 0.0), *args, saturated=False)
    held, out_sat = law.step(TripleStepState(0.5, 0.0), *args, saturated=True)
    assert out.u2 > 0 and out_sat == out  # the flag changes the integral only
    assert free.chi == pytest.approx(0.5 + 1e-4 * 100.0)
    assert held.chi == 0.5
    # e1 = -100 N with u2 still > 0 (the integral dominates): unwinding goes on while saturated
    args = (800.0, 0.0, 0.0, 900.0 / C_PAPER, 0.0, 900.0)
    unwind, out = law.step(TripleStepState(100.0, 0.0), *args, saturated=True)
    assert out.u2 > 0
    assert unwind.chi == pytest.approx(100.0 - 1e-4 * 100.0)
    # negative side: e1 < 0 and u2 < 0
    args = (-1000.0, 0.0, 0.0, -900.0 / C_PAPER, 0.0, -900.0)
    held, out = law.step(TripleStepState(-0.5, 0.0), *args, saturated=True)
    assert out.u2 < 0 and held.chi == -0.5


def test_anti_windup_in_a_saturated_loop():
    """Reference of 2000 N for 0.3 s with the input clipped at +-1000 N, then 500 N: without the flag the
    integral winds up and the slow integral pole (-1.6 rad/s) keeps the error large afterwards."""

    def steps(t):
        r = np.zeros((3, len(t)))
        r[0] = np.where(t < 0.3, 2000.0, 500.0)
        return r

    law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4)
    runs = {flag: run_sampled_loop(law, 0.6, steps, (-1000.0, 1000.0), flag) for flag in (True, False)}
    t = runs[True][0]
    at_release = np.searchsorted(t, 0.3)
    chi_with, chi_without = runs[True][2][at_release], runs[False][2][at_release]
    assert chi_without == pytest.approx(0.3 * 1000.0, rel=0.02)  # e1 about 1000 N all along
    assert abs(chi_with) < 0.02 * chi_without
    after = t >= 0.35
    err_with, err_without = np.abs(runs[True][1][after]).max(), np.abs(runs[False][1][after]).max()
    assert err_with < 1.0 and err_without > 100 * err_with


def test_kernel_compiles_with_numba_and_matches_step():
    law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4, derivative="difference")
    coef = law.coefficients()
    assert coef.shape == (N_COEFFICIENTS,) and coef.dtype == np.float64
    compiled = numba.njit(triple_step_update)
    rng = np.random.default_rng(7)
    for saturated in (False, True):
        chi, e1p, r0, r1, r2, y = rng.normal(size=6) * np.array([1.0, 10.0, 1e3, 1e5, 1e7, 1e3])
        x1, x2 = y / C_PAPER, rng.normal() * 0.1
        got = compiled(coef, chi, e1p, r0, r1, r2, x1, x2, y, saturated)
        state, out = law.step(TripleStepState(chi, e1p), r0, r1, r2, x1, x2, y, saturated)
        np.testing.assert_allclose(got, (out.u, out.u0, out.u1, out.u2, state.chi, state.e1_prev), rtol=1e-12)


def test_feedback_coefficients_are_a_response_object():
    k = feedback_coefficients(GAINS)
    assert isinstance(k, FeedbackCoefficients)
    with pytest.raises(AttributeError):
        k.kp = 0.0  # frozen
    np.testing.assert_allclose(k.characteristic_polynomial(), [1.0, 4496.0, 4995995.0, 7988000.0])


def test_the_ablation_without_error_feedback_keeps_only_the_model_based_parts():
    """error_feedback=False zeroes kp, ki, kd and nothing else: the sampled law then returns u0 + u1."""
    law = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4)
    ablated = TripleStepLaw(plant=PLANT, gains=GAINS, dt=1e-4, error_feedback=False)
    full, cut = law.coefficients(), ablated.coefficients()
    assert np.array_equal(cut[[0, 1, 2, 3, 7, 8]], full[[0, 1, 2, 3, 7, 8]])
    assert np.array_equal(cut[4:7], np.zeros(3)) and np.all(full[4:7] > 0)
