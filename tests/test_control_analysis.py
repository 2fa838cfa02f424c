"""Linear analysis of the triple-step law: the pole table and the control-rate table."""

from __future__ import annotations

import numpy as np

from mrcascade.control.analysis import pole_table, rate_table, reference_signals
from mrcascade.control.triple_step import PlantModel, TripleStepGains
from mrcascade.identification.linear_block import SecondOrder

PLANT = PlantModel.from_second_order(SecondOrder(np.sqrt(579900.0), 671.5 / (2 * np.sqrt(579900.0)), 579800 / 579900))
GAINS = TripleStepGains(3994.0, 2496.0, 2000.0)


def test_pole_table_marks_the_printed_expansion_unstable():
    t = pole_table(PLANT, GAINS).set_index(["form", "output_gain"])
    assert t.loc[("corrected", "corrected"), "stable"]
    assert not t.loc[("printed", "corrected"), "stable"]
    assert abs(t.loc[("printed", "corrected"), "max_real_part_rad_s"] - 496.0) < 0.01
    assert len(t) == 4 and t["poles"].str.count("j").eq(3).all()


def test_rate_table_shows_the_1_kHz_loop_unstable_and_the_error_falling_with_the_rate():
    t = rate_table(PLANT, GAINS, [1000.0, 2000.0, 10000.0], amplitude_N=2500.0, frequency_Hz=5.0,
                   duration_s=0.6, settle_s=0.4).set_index("rate_Hz")  # fmt: skip
    assert not t.loc[1000.0, "stable"] and np.isnan(t.loc[1000.0, "max_error_N"])
    assert t.loc[1000.0, "spectral_radius"] > 3.0  # a pole at about z = -3.3
    assert t.loc[2000.0, "stable"] and t.loc[10000.0, "stable"]
    # measured: 1.56 N at 2 kHz, 0.44 N at 10 kHz, against a 2500 N reference
    assert t.loc[10000.0, "max_error_N"] < 0.5 * t.loc[2000.0, "max_error_N"] < 2.0


def test_reference_signals_are_consistent_derivatives():
    t = np.linspace(0.0, 1.0, 20001)
    r = reference_signals(t, 2.0, 3.0)
    np.testing.assert_allclose(np.gradient(r[0], t)[1:-1], r[1][1:-1], rtol=0, atol=2e-3 * np.abs(r[1]).max())
    np.testing.assert_allclose(np.gradient(r[1], t)[1:-1], r[2][1:-1], rtol=0, atol=2e-3 * np.abs(r[2]).max())
