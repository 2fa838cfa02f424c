"""Road profiles: the ISO 8608 spectrum and variance, exact velocities, bump geometry, seeding."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import signal

from mrcascade.roads import RoadProfile, bump_road, iso8608_psd, iso8608_road, sinusoidal_road

GD_C = 256e-6  # ISO 8608 class C, Gd(n0) at n0 = 0.1 cycles/m [m^3]
SPEED = 20.0  # [m/s]
RATE = 200.0  # [Hz]; n_max V = 56.6 Hz is below the Nyquist frequency
BAND_EDGES = np.geomspace(0.05, 1.0, 9)  # eight log-spaced bands [cycles/m]


def _band_ratios(elevation_m, model_psd) -> np.ndarray:
    """Band-averaged ratio of the Welch estimate of the one-sided spatial PSD to the model."""
    f, p = signal.welch(elevation_m, fs=RATE, nperseg=4096)
    n, gd = f / SPEED, p * SPEED  # temporal [Hz] -> spatial [cycles/m]; Gd(n) = V Gz(n V)
    ratios = []
    for lo, hi in itertools.pairwise(BAND_EDGES):
        m = (n >= lo) & (n < hi)
        ratios.append(np.mean(gd[m] / model_psd(n[m])))
    return np.array(ratios)


def _filter_model_psd(n):
    return GD_C * 0.1**2 / (n**2 + 0.011**2)


# Tolerances chosen from 40 seeds at these settings (4 km of road, Welch segments of 4096):
# spectral method, band ratios within +-0.45 dB (std <= 0.16 dB), mean ratio within 2 %;
# filter method, band ratios within +-1.0 dB (std <= 0.43 dB), mean ratio within 6 %.
# A mean-ratio tolerance of 10 % rejects a profile with half or double the PSD.
@pytest.mark.parametrize(
    ("method", "model_psd", "band_tol_dB"),
    [("spectral", iso8608_psd, 1.0), ("filter", _filter_model_psd, 1.5)],
)
def test_iso8608_spectrum_matches_the_model_in_every_band(method, model_psd, band_tol_dB):
    road = iso8608_road(4000.0 / SPEED, RATE, speed_m_s=SPEED, seed=11, method=method)
    ratios = _band_ratios(road.elevation_m, model_psd)
    assert np.all(np.abs(10 * np.log10(ratios)) < band_tol_dB), 10 * np.log10(ratios)
    assert abs(ratios.mean() - 1) < 0.10
    # the one-sided / two-sided factor-2 pitfall: half or double the PSD fails the same check
    for scale in (1 / math.sqrt(2), math.sqrt(2)):
        assert abs(_band_ratios(scale * road.elevation_m, model_psd).mean() - 1) > 0.4


def test_iso8608_spectral_variance_is_the_integral_of_the_psd():
    road = iso8608_road(4000.0 / SPEED, RATE, speed_m_s=SPEED, seed=5)
    n_min, n_max, n0 = 0.011, 2.83, 0.1
    expected = GD_C * n0**2 * (1 / n_min - 1 / n_max)  # integral of Gd(n0) (n/n0)^-2 over [n_min, n_max]
    assert road.meta["variance_m2"] == pytest.approx(expected, rel=1e-12)
    # 40 seeds: measured / expected within 1.2 %, std 0.6 %
    assert np.var(road.elevation_m) == pytest.approx(expected, rel=0.03)
    assert abs(np.mean(road.elevation_m)) < 0.05 * math.sqrt(expected)


def test_iso8608_filter_variance_is_the_integral_of_its_psd():
    road = iso8608_road(20000.0 / SPEED, RATE, speed_m_s=SPEED, seed=5, method="filter")
    expected = math.pi * GD_C * 0.1**2 / (2 * 0.011)  # integral of Gd(n0) n0^2 / (n^2 + n_min^2) over n > 0
    assert road.meta["variance_m2"] == pytest.approx(expected, rel=1e-12)
    # the sample variance of 20 km scatters by about 3.5 % (1 std)
    assert np.var(road.elevation_m) == pytest.approx(expected, rel=0.15)


def test_iso8608_waviness_and_class_scale_the_spectrum():
    rough = iso8608_road(4000.0 / SPEED, RATE, speed_m_s=SPEED, seed=2, gd_n0_m3=4 * GD_C, waviness=2.5)
    ratios = _band_ratios(rough.elevation_m, lambda n: iso8608_psd(n, gd_n0_m3=4 * GD_C, waviness=2.5))
    assert np.all(np.abs(10 * np.log10(ratios)) < 1.0)


@pytest.mark.parametrize("method", ["spectral", "filter"])
def test_iso8608_is_determined_by_its_seed(method):
    a = iso8608_road(30.0, 500.0, speed_m_s=8.0, seed=42, method=method)
    b = iso8608_road(30.0, 500.0, speed_m_s=8.0, seed=42, method=method)
    c = iso8608_road(30.0, 500.0, speed_m_s=8.0, seed=43, method=method)
    np.testing.assert_array_equal(a.elevation_m, b.elevation_m)
    np.testing.assert_array_equal(a.velocity_m_s, b.velocity_m_s)
    assert not np.allclose(a.elevation_m, c.elevation_m)


def test_iso8608_short_record_at_low_speed():
    road = iso8608_road(5.0, 1000.0, speed_m_s=10 / 3.6, seed=0)
    assert road.time_s[-1] == pytest.approx(5.0)
    assert len(road.time_s) == len(road.elevation_m) == 5001
    assert road.speed_m_s == pytest.approx(10 / 3.6)
    assert np.all(np.isfinite(road.elevation_m)) and np.std(road.elevation_m) > 0


def _derivative_error(road: RoadProfile) -> float:
    """RMS of (central difference of elevation - velocity) relative to the RMS velocity, interior samples."""
    d = np.gradient(road.elevation_m, road.time_s)[1:-1] - road.velocity_m_s[1:-1]
    return float(np.sqrt(np.mean(d**2) / np.mean(road.velocity_m_s[1:-1] ** 2)))


def test_velocities_are_the_derivatives_of_the_elevations():
    sine = sinusoidal_road(4.0, 1000.0, frequency_Hz=2.5, amplitude_m=0.05, ramp_s=1.0)
    iso = iso8608_road(60.0, 1000.0, speed_m_s=10.0, seed=3)
    bumps = bump_road(3.0, 1000.0, speed_m_s=30 / 3.6)
    # central differences are O((2 pi f dt)^2 / 6): 4e-5 at 2.5 Hz, 0.5 % at n_max V = 28 Hz, 2e-3 for the bumps
    assert _derivative_error(sine) < 1e-4
    assert _derivative_error(iso) < 0.01
    assert _derivative_error(bumps) < 0.005
    # a velocity off by a constant factor would not pass
    wrong = RoadProfile("x", iso.time_s, iso.elevation_m, 1.1 * iso.velocity_m_s, iso.speed_m_s)
    assert _derivative_error(wrong) > 0.05
    # the filter form is not differentiable; its velocity is the central difference of its samples
    ou = iso8608_road(10.0, 1000.0, speed_m_s=10.0, seed=3, method="filter")
    np.testing.assert_allclose(ou.velocity_m_s, np.gradient(ou.elevation_m, ou.time_s))


def test_sinusoidal_road_ramps_in_from_rest_then_runs_at_full_amplitude():
    road = sinusoidal_road(4.0, 1000.0, frequency_Hz=2.5, amplitude_m=0.05, ramp_s=1.0)
    t = road.time_s
    assert road.elevation_m[0] == 0.0 and road.velocity_m_s[0] == 0.0
    after = t >= 1.0
    np.testing.assert_allclose(road.elevation_m[after], 0.05 * np.sin(2 * math.pi * 2.5 * t[after]), atol=1e-15)
    assert np.abs(road.elevation_m[~after]).max() < 0.05
    assert math.isnan(road.speed_m_s)
    flat = sinusoidal_road(2.0, 500.0)
    np.testing.assert_allclose(flat.velocity_m_s, 0.05 * 2 * math.pi * 2.5 * np.cos(2 * math.pi * 2.5 * flat.time_s))


@pytest.mark.parametrize("speed_kmh", [10.0, 30.0])
def test_bumps_reach_their_heights_and_arrive_on_time(speed_kmh):
    v = speed_kmh / 3.6
    road = bump_road(6.0, 1000.0, speed_m_s=v)  # defaults: 0.04 and 0.06 m, 1 m long, 10 m apart, first at 5 m
    t, z = road.time_s, road.elevation_m
    arrivals = np.array(road.meta["arrival_times_s"])
    np.testing.assert_allclose(arrivals, [5.0 / v, 15.0 / v])
    assert arrivals[0] <= 2.0
    # the road leaves zero exactly twice, each time within one sample after the arrival time
    raised = np.flatnonzero(z > 0)
    starts = raised[np.concatenate([[0], np.flatnonzero(np.diff(raised) > 1) + 1])]
    assert len(starts) == 2
    inside = np.zeros_like(t, dtype=bool)
    for h, t0, k in zip((0.04, 0.06), arrivals, starts, strict=True):
        assert t[k - 1] <= t0 + 1e-9 and t0 - 1e-9 <= t[k] <= t0 + 1e-3 + 1e-9
        m = (t >= t0) & (t <= t0 + 1.0 / v)
        inside |= m
        assert z[m].max() == pytest.approx(h, rel=1e-5)
    assert np.all(z[~inside] == 0.0) and np.all(road.velocity_m_s[~inside] == 0.0)


def test_half_sine_bumps():
    road = bump_road(3.0, 1000.0, speed_m_s=5.0, heights_m=(0.05,), length_m=0.5, start_m=2.0, shape="half_sine")
    assert road.elevation_m.max() == pytest.approx(0.05, rel=1e-6)
    on = (road.time_s > 0.4 + 1e-3) & (road.time_s < 0.5 - 1e-3)
    np.testing.assert_allclose(
        np.gradient(road.elevation_m, road.time_s)[on], road.velocity_m_s[on], atol=1e-3 * 0.05 * math.pi * 10
    )


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: sinusoidal_road(0.0, 1000.0), "duration_s"),
        (lambda: sinusoidal_road(1.0, -1.0), "rate_Hz"),
        (lambda: sinusoidal_road(1.0, 1000.0, frequency_Hz=600.0), "Nyquist"),
        (lambda: sinusoidal_road(1.0, 1000.0, ramp_s=2.0), "ramp_s"),
        (lambda: sinusoidal_road(1.0, 1000.0, amplitude_m=math.nan), "amplitude_m"),
        (lambda: iso8608_road(10.0, 1000.0, speed_m_s=0.0, seed=1), "speed_m_s"),
        (lambda: iso8608_road(10.0, 1000.0, speed_m_s=10.0, seed=1, n_min_cycles_m=3.0), "n_min_cycles_m"),
        (lambda: iso8608_road(10.0, 100.0, speed_m_s=20.0, seed=1), "Nyquist"),
        (lambda: iso8608_road(10.0, 1000.0, speed_m_s=10.0, seed=1, method="fft"), "method"),
        (lambda: iso8608_road(10.0, 1000.0, speed_m_s=10.0, seed=1, method="filter", waviness=2.5), "waviness"),
        (lambda: iso8608_road(10.0, 1000.0, speed_m_s=10.0, seed=None), "seed"),
        (lambda: iso8608_road(10.0, 1000.0, speed_m_s=10.0, seed=1, gd_n0_m3=-1.0), "gd_n0_m3"),
        (lambda: bump_road(10.0, 1000.0, speed_m_s=-3.0), "speed_m_s"),
        (lambda: bump_road(10.0, 1000.0, speed_m_s=3.0, heights_m=()), "heights_m"),
        (lambda: bump_road(10.0, 1000.0, speed_m_s=3.0, spacing_m=0.5), "spacing_m"),
        (lambda: bump_road(10.0, 1000.0, speed_m_s=3.0, start_m=-1.0), "start_m"),
        (lambda: bump_road(10.0, 1000.0, speed_m_s=3.0, shape="square"), "shape"),
        (lambda: bump_road(2.0, 1000.0, speed_m_s=3.0), "duration_s"),
        (lambda: iso8608_psd([0.1, -0.1]), "positive"),
    ],
)
def test_invalid_arguments_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()
