"""Least-squares identification of the linear block: ARX, ZOH inverse, output-error refinement."""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy import signal

from mrcascade.identification.linear_block import (
    ARXModel,
    QuasiStaticSettings,
    Record,
    SecondOrder,
    fit_arx,
    fit_output_error,
    identify_linear_block,
    order_trials,
    step_records,
    zoh_to_continuous,
)
from mrcascade.signals import current_step_test
from mrcascade.testbed.rig import Testbed

PAPER = SecondOrder(np.sqrt(579900.0), 671.5 / (2 * np.sqrt(579900.0)), 579800.0 / 579900.0)


def test_arx_fit_is_exact_on_noise_free_arx_data():
    rng = np.random.default_rng(0)
    true = ARXModel(np.array([-1.2, 0.5]), np.array([0.2, 0.1]), 1e-3)
    u = rng.normal(size=3000)
    y = signal.lfilter(np.concatenate([[0.0], true.b]), np.concatenate([[1.0], true.a]), u)
    rec = Record(u, y, 1e-3)
    fit = fit_arx([rec], 2)
    np.testing.assert_allclose(fit.a, true.a, atol=1e-10)
    np.testing.assert_allclose(fit.b, true.b, atol=1e-10)
    np.testing.assert_allclose(fit.free_run(rec), y, atol=1e-9)


def test_zoh_inverse_recovers_the_continuous_system():
    dt = 1e-3
    sys_d = control.sample_system(PAPER.tf(), dt, method="zoh")
    back = SecondOrder.from_tf(zoh_to_continuous(sys_d))
    assert back.natural_frequency_rad_s == pytest.approx(PAPER.natural_frequency_rad_s, rel=1e-8)
    assert back.damping_ratio == pytest.approx(PAPER.damping_ratio, rel=1e-8)
    assert back.dc_gain == pytest.approx(PAPER.dc_gain, rel=1e-8)


def test_paper_state_space_form_matches_equation_2():
    ss = PAPER.paper_state_space()
    np.testing.assert_allclose(ss.A, [[0.0, 1.0], [-579900.0, -671.5]], rtol=1e-12)
    np.testing.assert_allclose(ss.C, [[579800.0, 0.0]], rtol=1e-12)
    g = control.tf(ss)
    num = np.atleast_1d(np.squeeze(g.num))
    np.testing.assert_allclose(num[-1], 579800.0, rtol=1e-9)
    assert np.all(np.abs(num[:-1]) < 1e-6)  # no zeros
    np.testing.assert_allclose(np.squeeze(g.den), [1.0, 671.5, 579900.0], rtol=1e-9)


@pytest.fixture(scope="module")
def testbed_records(default_config):
    """Current-step tests of the testbed: Bouc-Wen force (input) -> force after the lag (output)."""
    tb = Testbed.from_config(default_config["testbed"])
    records = []
    for k, v in enumerate((0.052, 0.131, 0.262)):
        exc = current_step_test(f"s{k}", v, 0.05, 0.02, 3.0, np.linspace(0, 1, 11), (0.02, 0.1), 1000.0,
                                np.random.default_rng(k))  # fmt: skip
        f = tb.respond([exc]).frame
        records.append(Record(f["force_damper_N"].to_numpy(), f["force_true_N"].to_numpy(), 1e-3))
    return tb, records


def test_arx_and_output_error_recover_the_testbed_force_dynamics(testbed_records):
    tb, records = testbed_records
    truth = tb.force_dynamics
    arx = SecondOrder.from_tf(fit_arx(records[:2], 2).continuous_tf())
    # The ZOH assumption biases the ARX estimate (the input is not held between samples).
    assert arx.natural_frequency_rad_s == pytest.approx(truth.natural_frequency_rad_s, rel=0.05)
    assert arx.damping_ratio == pytest.approx(truth.damping_ratio, rel=0.10)
    refined = fit_output_error(records[:2], arx)
    assert refined.natural_frequency_rad_s == pytest.approx(truth.natural_frequency_rad_s, rel=0.01)
    # linear interpolation of the (curved) input between samples leaves about 1.6 % on zeta
    assert refined.damping_ratio == pytest.approx(truth.damping_ratio, rel=0.03)
    assert refined.dc_gain == pytest.approx(truth.dc_gain, rel=0.01)
    # free run on the held-out record
    held = records[2]
    err = refined.simulate(held) - held.y
    assert np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(held.y**2)) < 0.01


def test_order_two_is_chosen_by_trial(testbed_records):
    _, records = testbed_records
    trials = {t.order: t for t in order_trials(records[:2], records[2:])}
    assert trials[2].free_run_rmse_N < 0.5 * trials[1].free_run_rmse_N
    assert trials[2].aic < trials[1].aic
    assert trials[3].free_run_rmse_N > 0.5 * trials[2].free_run_rmse_N  # a third order adds little
    assert all(t.one_step_rmse_N <= t.free_run_rmse_N + 1e-9 for t in trials.values())


def test_foh_response_matches_scipy_lsim():
    rng = np.random.default_rng(3)
    u = np.cumsum(rng.normal(size=400)) * 10.0
    ours = PAPER.response(u, 1e-3)
    wn, z = PAPER.natural_frequency_rad_s, PAPER.damping_ratio
    sys = signal.StateSpace([[0.0, 1.0], [-(wn**2), -2 * z * wn]], [[0.0], [1.0]], [[PAPER.dc_gain * wn**2, 0.0]], 0.0)
    _, ref, _ = signal.lsim(sys, u, np.arange(400) * 1e-3, X0=[u[0] / wn**2, 0.0], interp=True)
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-9 * np.abs(u).max())
    # segments restart from their own steady state
    two = PAPER.response(np.r_[np.full(50, 100.0), np.full(50, -40.0)], 1e-3, starts=np.array([0, 50]))
    np.testing.assert_allclose(two, np.r_[np.full(50, 100.0), np.full(50, -40.0)] * PAPER.dc_gain, rtol=1e-12)


@pytest.fixture(scope="module")
def measured_steps(default_config):
    """Current-step tests as the DAQ measures them: noisy force, filtered velocity, coil current."""
    tb = Testbed.from_config(default_config["testbed"])
    excs = [current_step_test(f"steps_{k}", v, 0.05, 0.02, 4.0, np.linspace(0, 1, 11), (0.02, 0.1), 1000.0,
                              np.random.default_rng(10 + k)) for k, v in enumerate((0.052, 0.131))]  # fmt: skip
    return tb, tb.run(excs, "room", seed=5).frame


def test_linear_block_from_measured_signals_recovers_the_testbed(measured_steps):
    """Only measured channels are used: the static block's output is reconstructed from the settled
    force, so the identification also works on a rig without access to the damper's internal force."""
    tb, frame = measured_steps
    ident = identify_linear_block(frame, QuasiStaticSettings())
    truth = tb.force_dynamics
    assert ident.model.natural_frequency_rad_s == pytest.approx(truth.natural_frequency_rad_s, rel=0.05)
    # The damper's own transient after a current change (the Bouc-Wen state settling, faster for the
    # calibrated damper) is lumped into G: on this uncalibrated default damper zeta comes out 6 % low.
    assert ident.model.damping_ratio == pytest.approx(truth.damping_ratio, rel=0.10)
    assert ident.model.dc_gain == pytest.approx(1.0, abs=0.01)
    assert ident.preferred_order >= 2
    # the static map fits the settled force to within a few load-cell noise levels (5 N)
    assert max(ident.records.map_rms_N.values()) < 30.0
    assert all(r.dt == pytest.approx(1e-3) for r in ident.records.records)


def test_linear_block_needs_the_measured_coil_current(measured_steps):
    _, frame = measured_steps
    broken = frame.copy()
    broken.loc[broken.index[10], "current_eff_A"] = np.nan
    with pytest.raises(ValueError, match="current_eff_A"):
        step_records(broken, QuasiStaticSettings())
