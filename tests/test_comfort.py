"""ISO 2631-1 weighting Wk and the vibration measures built on it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import signal

from mrcascade.comfort import (
    WK_MIN_RATE_HZ,
    RideComfort,
    crest_factor,
    ride_comfort,
    vdv,
    weighted_rms,
    wk_analog,
    wk_filter,
    wk_magnitude,
    wk_sos,
)

# ISO 2631-1:1997 Table 3, principal weighting Wk: one-third-octave nominal centre frequency [Hz]
# and weighting factor x 1000, as printed (three significant figures).
WK_TABLE_3 = [
    (0.1, "31.2"), (0.125, "48.6"), (0.16, "79.0"), (0.2, "121"), (0.25, "182"), (0.315, "263"),
    (0.4, "352"), (0.5, "418"), (0.63, "459"), (0.8, "477"), (1.0, "482"), (1.25, "484"),
    (1.6, "494"), (2.0, "531"), (2.5, "631"), (3.15, "804"), (4.0, "967"), (5.0, "1039"),
    (6.3, "1054"), (8.0, "1036"), (10.0, "988"), (12.5, "902"), (16.0, "768"), (20.0, "636"),
    (25.0, "513"), (31.5, "405"), (40.0, "314"), (50.0, "246"), (63.0, "186"), (80.0, "132"),
    (100.0, "88.7"), (125.0, "54.0"), (160.0, "28.5"), (200.0, "15.2"), (250.0, "7.90"),
    (315.0, "3.98"), (400.0, "1.95"),
]  # fmt: skip


@pytest.mark.parametrize(("f_Hz", "printed"), WK_TABLE_3)
def test_wk_magnitude_reproduces_iso_2631_table_3(f_Hz, printed):
    """|Wk| of the Annex A formula against ISO 2631-1:1997 Table 3 (weighting factors x 1000).

    The table is the formula evaluated at the nominal band centre frequencies and rounded to
    three significant figures; the formula reproduces every entry from 0.1 to 400 Hz to within
    one unit of the last printed digit (at most 0.7 units, at 16 Hz).  The tolerance is tight
    enough to be informative: evaluated at the exact centre frequencies 10**(k/10) instead,
    21 of the 37 entries fall outside it.
    """
    unit = 10.0 ** -(len(printed.split(".")[1]) if "." in printed else 0)
    assert 1000 * wk_magnitude(f_Hz) == pytest.approx(float(printed), abs=unit)


def test_wk_shape():
    f = np.array([0.01, 1.0, 6.3, 1000.0])
    w = wk_magnitude(f)
    assert isinstance(wk_magnitude(1.0), float) and w.shape == (4,)
    assert w[0] < 1e-3 and w[-1] < 1e-2  # band-limited at both ends
    assert w[2] == pytest.approx(wk_magnitude(np.geomspace(1, 100, 2001)).max(), rel=0.01)  # peak near 6 Hz
    # the polynomial form is the same transfer function
    analog = wk_analog()
    s = 2j * math.pi * f
    h = np.polyval(analog.numerator, s) / np.polyval(analog.denominator, s)
    np.testing.assert_allclose(np.abs(h), w, rtol=1e-9)
    np.testing.assert_allclose(np.abs(analog.response(f)), w, rtol=1e-12)
    assert len(analog.poles_rad_s) == 8 and np.all(analog.poles_rad_s.real < 0)


def _steady_state_gain(f_Hz: float, rate_Hz: float) -> float:
    """Amplitude of the filtered unit sinusoid over the last 5 s of 25 s (transients have decayed)."""
    t = np.arange(round(25.0 * rate_Hz)) / rate_Hz
    y = wk_filter(np.sin(2 * math.pi * f_Hz * t), rate_Hz)
    m = t >= 20.0
    basis = np.column_stack([np.sin(2 * math.pi * f_Hz * t[m]), np.cos(2 * math.pi * f_Hz * t[m])])
    coef, *_ = np.linalg.lstsq(basis, y[m], rcond=None)
    return float(np.hypot(*coef))


@pytest.mark.parametrize(
    ("rate_Hz", "frequencies_Hz"),
    [
        (1000.0, [1.0, 4.0, 8.0, 16.0, 31.5, 63.0, 80.0]),
        (WK_MIN_RATE_HZ, [0.5, 1.0, 4.0, 8.0, 16.0, 31.5]),
        (10000.0, [1.0, 8.0, 80.0]),
    ],
)
def test_discrete_wk_has_the_analog_gain_on_sinusoids(rate_Hz, frequencies_Hz):
    for f in frequencies_Hz:
        assert _steady_state_gain(f, rate_Hz) == pytest.approx(wk_magnitude(f), rel=0.02), f


def test_discrete_wk_frequency_response():
    f = np.geomspace(0.5, 80.0, 40)
    _, h = signal.sosfreqz(wk_sos(1000.0), worN=f, fs=1000.0)
    np.testing.assert_allclose(np.abs(h), wk_magnitude(f), rtol=0.015)
    _, h = signal.sosfreqz(wk_sos(400.0), worN=f[f <= 16.0], fs=400.0)
    np.testing.assert_allclose(np.abs(h), wk_magnitude(f[f <= 16.0]), rtol=0.002)


def test_rms_vdv_and_crest_factor_of_a_sinusoid():
    amplitude, f, rate = 1.3, 2.0, 1000.0
    duration = 5.0  # ten whole periods
    t = np.arange(round(duration * rate)) / rate
    a = amplitude * np.sin(2 * math.pi * f * t)
    assert vdv(a, rate, weighted=False) == pytest.approx(amplitude * (3 * duration / 8) ** 0.25, rel=1e-9)
    assert crest_factor(a, rate, weighted=False) == pytest.approx(math.sqrt(2), rel=1e-9)
    # weighted: after the first seconds the filter output is |Wk(f)| times the input
    long_t = np.arange(round(60.0 * rate)) / rate
    x = amplitude * np.sin(2 * math.pi * 5.0 * long_t)
    assert weighted_rms(x, rate) == pytest.approx(wk_magnitude(5.0) * amplitude / math.sqrt(2), rel=0.01)
    assert vdv(x, rate) == pytest.approx(wk_magnitude(5.0) * amplitude * (3 * 60.0 / 8) ** 0.25, rel=0.01)


def test_ride_comfort_collects_the_measures():
    rate = 1000.0
    t = np.arange(round(20.0 * rate)) / rate
    accel = 0.8 * np.sin(2 * math.pi * 4.0 * t) + 0.3 * np.sin(2 * math.pi * 11.0 * t)
    stroke = 0.01 * np.sin(2 * math.pi * 1.5 * t)
    rc = ride_comfort(t, accel, stroke)
    assert rc.rms_accel_m_s2 == pytest.approx(math.sqrt((0.8**2 + 0.3**2) / 2), rel=1e-3)
    assert rc.wk_rms_accel_m_s2 == pytest.approx(weighted_rms(accel, rate), rel=1e-9)
    assert rc.vdv_m_s175 == pytest.approx(vdv(accel, rate), rel=1e-9)
    assert rc.wk_crest_factor == pytest.approx(crest_factor(accel, rate), rel=1e-9)
    assert rc.peak_stroke_m == pytest.approx(0.01, rel=1e-6)
    assert rc.rms_stroke_m == pytest.approx(0.01 / math.sqrt(2), rel=1e-6)
    d = rc.as_dict()
    assert list(d) == [f.name for f in dataclasses.fields(RideComfort)]
    assert d["vdv_m_s175"] == rc.vdv_m_s175
    with pytest.raises(dataclasses.FrozenInstanceError):
        rc.vdv_m_s175 = 0.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: wk_filter(np.ones(100), 300.0), "below 400"),
        (lambda: wk_sos(0.0), "rate_Hz"),
        (lambda: weighted_rms(np.ones(100), math.nan), "rate_Hz"),
        (lambda: wk_filter(np.array([]), 1000.0), "non-empty"),
        (lambda: wk_filter(np.ones((2, 3)), 1000.0), "1-D"),
        (lambda: vdv(np.array([1.0, math.inf]), 1000.0, weighted=False), "non-finite"),
        (lambda: vdv(np.ones(10), -5.0, weighted=False), "rate_Hz"),
        (lambda: crest_factor(np.zeros(100), 1000.0, weighted=False), "zero"),
        (lambda: wk_magnitude([-1.0]), "non-negative"),
        (lambda: ride_comfort(np.arange(10) / 1000, np.ones(10), np.ones(9)), "samples"),
        (lambda: ride_comfort(np.array([0.0, 0.001, 0.003]), np.ones(3), np.ones(3)), "constant step"),
        (lambda: ride_comfort(np.arange(10) / 100, np.ones(10), np.ones(10)), "below 400"),
    ],
)
def test_invalid_arguments_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()
