"""Excitation signals: strokes start at rest, velocities are the derivatives of displacements."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrcascade.protocol import protocol_excitations, sine_test_id
from mrcascade.settings import ProtocolSettings, from_mapping
from mrcascade.signals import Excitation, constant_speed_stroke, random_current_steps, sine_stroke


def test_sine_stroke_ramps_in_from_rest_then_runs_at_full_amplitude():
    f, amp = 0.38, 0.05
    exc = sine_stroke("s", f, amp, 1.0, cycles=2, rate_Hz=1000.0, ramp_cycles=1.0)
    t, x, v = exc.time_s, exc.displacement_m, exc.velocity_m_s
    assert t[-1] == pytest.approx(3 / f, abs=1e-3)
    assert x[0] == 0.0 and v[0] == 0.0
    after = t >= 1 / f
    np.testing.assert_allclose(x[after], amp * np.sin(2 * math.pi * f * t[after]), atol=1e-12)
    assert np.abs(x[~after]).max() < amp
    # the velocity is the derivative of the displacement (central differences, O(dt^2))
    np.testing.assert_allclose(np.gradient(x, t)[1:-1], v[1:-1], atol=2e-4 * amp * 2 * math.pi * f)


def test_constant_speed_stroke_starts_at_rest_and_keeps_its_speed():
    t = np.arange(0, 4.0, 1e-3)
    x, v = constant_speed_stroke(t, speed_m_s=0.131, amplitude_m=0.05, reversal_s=0.02)
    assert abs(v[0]) < 1e-9
    assert np.isclose(np.abs(v), 0.131).mean() > 0.9  # mostly at constant speed, both directions
    assert v.max() == pytest.approx(0.131) and v.min() == pytest.approx(-0.131)
    np.testing.assert_allclose(np.gradient(x, t)[1:-1], v[1:-1], atol=0.131 * 0.02)
    assert x.max() < 0.05 + 0.131 * 0.02 / math.pi + 1e-9


def test_random_current_steps_hold_levels_for_the_drawn_times():
    t = np.arange(0, 2.0, 1e-3)
    levels = np.linspace(0, 1, 11)
    i = random_current_steps(t, levels, (0.02, 0.1), np.random.default_rng(3))
    assert set(np.round(i, 12)) <= set(np.round(levels, 12))
    changes = np.flatnonzero(np.diff(i)) + 1
    holds = np.diff(np.concatenate([[0], changes]))
    assert holds.min() >= 20 and holds.max() <= 101  # samples at 1 kHz
    same = np.random.default_rng(3)
    np.testing.assert_array_equal(i, random_current_steps(t, levels, (0.02, 0.1), same))


def test_protocol_has_every_frequency_current_pair(default_config):
    protocol = from_mapping(ProtocolSettings, default_config["protocol"])
    exc = protocol_excitations(protocol, 1000.0, default_config["seed"])
    sine = default_config["protocol"]["sine"]
    ids = [e.test_id for e in exc]
    assert (
        len(ids)
        == len(set(ids))
        == len(sine["frequencies_Hz"]) * len(sine["currents_A"])
        + len(default_config["protocol"]["current_steps"]["speeds_m_s"])
    )
    assert sine_test_id(0.38, 1.0) in ids


def test_excitations_need_samples():
    with pytest.raises(ValueError, match="at least 2 samples"):
        Excitation("e", "sine", *[np.array([0.0])] * 4)
    with pytest.raises(ValueError, match="velocity_m_s has 2 samples, time has 3"):
        Excitation("e", "sine", np.arange(3.0), np.zeros(3), np.zeros(2), np.zeros(3))
