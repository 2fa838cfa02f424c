"""Calibration recovers a damper from data the testbed itself generated (sensor noise on)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mrcascade.data import DamperData
from mrcascade.metrics import nrmse
from mrcascade.protocol import sine_amplitude_m
from mrcascade.signals import sine_stroke
from mrcascade.testbed.calibration import (
    CalibrationSettings,
    ParameterSweep,
    calibrate,
    excitations_from_measured,
    simulate_measured,
)
from mrcascade.testbed.rig import Testbed

FITTED = ("alpha_a", "alpha_b", "c0_a", "c0_b", "c1_a", "c1_b")


@pytest.fixture(scope="module")
def truth_and_data(default_config):
    truth = Testbed.from_config(default_config["testbed"])
    excitations = true_excitations(truth)
    generated = truth.run(excitations, "room", seed=7)
    # Keep every 5th sample: 200 Hz, the rate of the real measured files.
    frame = generated.frame.groupby("test_id", sort=False).nth(slice(None, None, 5)).reset_index(drop=True)
    return truth, DamperData(frame, "generated")


def true_excitations(truth: Testbed):
    return [
        sine_stroke(f"f{f}_i{i}", f, sine_amplitude_m(f, v, None), i, 1.5, truth.sensors.rate_Hz)
        for f, v in ((0.38, 0.131), (1.66, 0.524))
        for i in (0.0, 0.5, 1.0)
    ]


def response_error(testbed: Testbed, truth: Testbed) -> float:
    """NRMSE of the testbed's force against the true damper's, both driven by the true motion."""
    exc = true_excitations(truth)
    model = testbed.respond(exc).frame["force_true_N"].to_numpy()
    return nrmse(model, truth.respond(exc).frame["force_true_N"].to_numpy())


def test_calibration_recovers_the_generating_damper(truth_and_data):
    truth, data = truth_and_data
    d = truth.damper
    start = dataclasses.replace(d, alpha_a=0.7 * d.alpha_a, alpha_b=1.3 * d.alpha_b, c0_b=0.6 * d.c0_b,
                                c1_a=1.5 * d.c1_a)  # fmt: skip
    perturbed = truth.replace(damper=start)
    assert response_error(perturbed, truth) > 0.05  # the start is clearly wrong
    settings = CalibrationSettings(FITTED, bound_factor=10.0, max_duration_s=60.0, max_nfev=40, tolerance=1e-8)
    result = calibrate(perturbed, data, settings)
    assert result.best.cost_final < result.best.cost_initial
    # Recovered: the calibrated damper responds like the true one (fitted on noisy, quantized,
    # 200 Hz data; checked on the true motion).
    assert response_error(result.testbed, truth) <= 0.03
    # The fit table is NRMSE against the measured force: the 0.05 mm encoder steps alone put
    # the true damper at about 5 % (its response to the quantized motion), so 8 % bounds it.
    assert result.table["nrmse"].max() < 0.08
    assert set(result.table["file"]) == {f"{t}.txt" for t in data.test_ids}
    # The parameters that matter at these currents come back near their true values.
    for name in ("alpha_b", "c0_b"):
        assert getattr(result.testbed.damper, name) == pytest.approx(getattr(d, name), rel=0.15), name


def test_calibration_rejects_unknown_parameters(truth_and_data):
    truth, data = truth_and_data
    with pytest.raises(KeyError, match="unknown damper parameter"):
        calibrate(truth, data, CalibrationSettings(("alpha_x",), 10.0, 1.0, 1, 1e-3))


def test_velocity_drive_is_the_derivative_of_the_displacement(truth_and_data):
    _, data = truth_and_data
    exc = excitations_from_measured(data)[0]
    np.testing.assert_allclose(exc.velocity_m_s, np.gradient(exc.displacement_m, exc.time_s))


def test_parameter_sweep_equals_separate_simulations(truth_and_data):
    truth, data = truth_and_data
    exc = excitations_from_measured(data)
    other = dataclasses.replace(truth.damper, alpha_b=1.2 * truth.damper.alpha_b)
    forces = ParameterSweep(truth, exc).forces([truth.damper, other])
    np.testing.assert_array_equal(forces[0], simulate_measured(truth, exc))
    np.testing.assert_array_equal(forces[1], simulate_measured(truth.replace(damper=other), exc))


def test_duplicated_test_ids_are_rejected(truth_and_data):
    truth, _ = truth_and_data
    exc = true_excitations(truth)[:1]
    with pytest.raises(ValueError, match="duplicated test id"):
        truth.respond(exc + exc)
