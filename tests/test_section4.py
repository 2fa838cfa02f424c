"""The Section 4 study layer: references, piston motion, achievable band, measures."""

from __future__ import annotations

import numpy as np
import pytest

from mrcascade.control.section4 import (
    TrackingSetup,
    achievable_band,
    choose_motion,
    outside_band_fraction,
    piston_motion,
    reference_signal,
    track_reference,
    tracking_metrics,
)
from mrcascade.control.triple_step import PlantModel, TripleStepGains, TripleStepLaw
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.inverse import INVERSE_INPUTS, INVERSE_OUTPUT
from mrcascade.identification.linear_block import SecondOrder
from mrcascade.identification.scaling import MinMaxScaler
from mrcascade.settings import LoopSettings, MotionSettings

LINEAR = SecondOrder(np.sqrt(579900.0), 671.5 / (2 * np.sqrt(579900.0)), 579800 / 579900)
SINE = {"kind": "sine", "amplitude_N": 2500.0, "frequency_Hz": 5.0}
COMPOSITE = {"kind": "composite", "offset_N": 1000.0, "amplitude_N": 2000.0, "frequencies_Hz": [0.5, 3.0]}
LOOP = LoopSettings(band_limit=True, current_range_A=(0.0, 1.0), observer_pole_factor=2.0)
MOTION = MotionSettings(peak_speed_m_s=0.262, max_stroke_m=0.05, leads_ms=(0.0, 3.0, 6.0))


def _law(dt=1e-4):
    return TripleStepLaw(plant=PlantModel.from_second_order(LINEAR), gains=TripleStepGains(3994, 2496, 2000), dt=dt)


def _inverse_net(seed=2, q=4) -> BPNetwork:
    rng = np.random.default_rng(seed)
    inputs = MinMaxScaler(np.array([-0.05, -0.3, -3000.0, 0.0]), np.array([0.05, 0.3, 3000.0, 1.0]))
    return BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.5 * rng.normal(size=q), 0.5, inputs,
        MinMaxScaler(np.array([-0.2]), np.array([1.2])), INVERSE_INPUTS, INVERSE_OUTPUT,
    )  # fmt: skip


@pytest.mark.parametrize("spec", [SINE, COMPOSITE], ids=["sine", "composite"])
def test_reference_derivatives_are_consistent(spec):
    dt = 1e-5
    t = np.arange(0.0, 2.0, dt)
    y, dy, ddy = reference_signal(spec, t)
    np.testing.assert_allclose(np.gradient(y, dt)[2:-2], dy[2:-2], atol=1e-4 * np.abs(dy).max())
    np.testing.assert_allclose(np.gradient(dy, dt)[2:-2], ddy[2:-2], atol=1e-4 * np.abs(ddy).max())


def test_composite_reference_peaks_below_the_percent_base():
    y = reference_signal(COMPOSITE, np.arange(0.0, 2.0, 1e-5))[0]
    assert y.max() == pytest.approx(2330.5, abs=1.0)  # the paper's percentages divide by 2.5 kN (E24)
    assert y.min() == pytest.approx(-1000.0, abs=0.01)
    with pytest.raises(ValueError, match="kind"):
        reference_signal({"kind": "square"}, [0.0])


@pytest.mark.parametrize("spec", [SINE, COMPOSITE], ids=["sine", "composite"])
def test_piston_motion_has_zero_net_travel_and_the_reference_sign(spec):
    dt, lead = 1e-4, 3e-3
    t = np.arange(0.0, 2.0, dt)
    m = piston_motion(spec, t, peak_speed_m_s=0.262, lead_s=lead, max_stroke_m=0.05)
    y_lead = reference_signal(spec, t + lead)[0]
    assert abs(m.velocity_m_s.mean()) < 1e-3 * m.peak_speed_m_s
    nz = np.abs(y_lead) > 1.0
    assert np.all(np.sign(m.velocity_m_s[nz]) == np.sign(y_lead[nz]))
    assert m.velocity_m_s.max() == pytest.approx(0.262 * m.stroke_scale)
    assert m.displacement_m.max() == pytest.approx(-m.displacement_m.min())  # centred
    np.testing.assert_allclose(np.gradient(m.displacement_m, dt)[1:-1], m.velocity_m_s[1:-1],
                               atol=2e-3 * m.peak_speed_m_s)  # fmt: skip


def test_piston_motion_respects_the_stroke_limit():
    t = np.arange(0.0, 4.0, 1e-4)
    slow = {**SINE, "frequency_Hz": 0.5}  # 0.262 m/s at 0.5 Hz would need 83 mm
    m = piston_motion(slow, t, peak_speed_m_s=0.262, lead_s=0.0, max_stroke_m=0.05)
    assert m.stroke_m == pytest.approx(0.05)
    assert m.stroke_scale == pytest.approx(0.05 * 2 * np.pi * 0.5 / 0.262, rel=1e-3)
    with pytest.raises(ValueError, match="change sign"):
        piston_motion({**COMPOSITE, "offset_N": 5000.0}, t, peak_speed_m_s=0.2, lead_s=0.0, max_stroke_m=0.05)


def test_tracking_metrics_by_hand():
    ref = np.array([0.0, 1000.0, -1000.0, 500.0])
    y = np.array([10.0, 950.0, -1000.0, 530.0])
    m = tracking_metrics(ref, y, percent_base_N=2500.0)
    assert m["max_error_kN"] == pytest.approx(0.05)
    assert m["error_pct"] == pytest.approx(2.0)
    assert m["mse_kN2"] == pytest.approx((0.01**2 + 0.05**2 + 0.03**2) / 4)
    masked = tracking_metrics(ref, y, percent_base_N=2500.0, mask=np.array([True, False, True, True]))
    assert masked["max_error_kN"] == pytest.approx(0.03)
    assert outside_band_fraction(ref, ref - 1, ref + 1) == 0.0
    assert outside_band_fraction(ref, ref + 1, ref + 2) == 1.0


def test_motion_choice_reports_the_band_share_of_the_chosen_motion(random_frame, random_net):
    fwd, law = random_net(random_frame(), q=5, seed=3), _law()
    t = np.arange(0.0, 0.4, law.dt)
    motion, table = choose_motion(SINE, t, fwd, LINEAR, law, 5, peak_speed_m_s=0.262, leads_s=[0.0, 3e-3, 6e-3],
                                  max_stroke_m=0.05, settle_s=0.2)  # fmt: skip
    assert table["chosen"].sum() == 1
    best = table.loc[table["chosen"]].iloc[0]
    assert best["outside_band_pct"] == table["outside_band_pct"].min()
    assert motion.lead_s == pytest.approx(1e-3 * best["lead_ms"])
    lo, hi = achievable_band(fwd, LINEAR, law, 5, motion)
    y = reference_signal(SINE, t)[0]
    # the table's share is the band of the returned motion, measured after the settle time
    assert 100.0 * outside_band_fraction(y, lo, hi, t >= 0.2) == pytest.approx(best["outside_band_pct"])
    assert np.any(lo < hi)


def test_track_reference_runs_both_controllers_on_one_motion(random_frame, random_net):
    fwd, law = random_net(random_frame(), q=5, seed=3), _law()
    setup = TrackingSetup(fwd, _inverse_net(), LINEAR, law, 5, LOOP, MOTION)
    cases, cand = track_reference(setup, "fig11", SINE, 0.3, 0.1)
    assert [c.controller for c in cases] == ["cascade", "olc_im"]
    assert list(cand["signal"].unique()) == ["fig11"]
    for c in cases:
        f = c.frame()
        assert set(f["test_id"]) == {f"fig11/{c.controller}"}
        assert {"band_low_N", "band_high_N", "displacement_m", "velocity_m_s", "u0_N", "x1_hat_Ns2"} <= set(f)
        m = c.metrics(2500.0)
        assert 0.0 <= m["outside_band_pct"] <= 100.0 and m["max_error_kN"] >= m["max_error_in_band_kN"]
    np.testing.assert_array_equal(cases[0].motion.velocity_m_s, cases[1].motion.velocity_m_s)
    assert np.all(cases[1].response.u0 == 0.0) and np.any(cases[0].response.u0 != 0.0)
