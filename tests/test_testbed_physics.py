"""Physics of the virtual MR-damper testbed (``mrcascade.testbed``) with the default configuration.

Covered:

* damper: the force grows with current, every stroke dissipates energy, the
  force-velocity loop is hysteretic, a hotter damper gives less force;
* driver: the effective current is the exact first-order lag of the command;
* force lag: the damper-force -> measured-force dynamics have the configured
  natural frequency, damping ratio and gain (identified in situ, and as the
  overshoot and peak time of an ideal step);
* integrator: the compiled RK4 kernel against a tight-tolerance ``solve_ivp``
  reference of the same six-state ODE, at constant current and across a
  current step, and its convergence with the substep bounds;
* sensors: force offset and noise, encoder quantization, filtered velocity,
  seeding of the noise;
* thermal: the heating programme heats the damper with a closed energy
  balance, and a resting damper cools with the lumped time constant ``C*R_th``.

Records are short (a few seconds at most) so that the whole module, first
numba compilation included, runs in well under half a minute.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import interpolate, optimize, signal
from scipy.integrate import cumulative_trapezoid

from mrcascade.config import load_config
from mrcascade.protocol import heating_excitation
from mrcascade.settings import HeatingSettings, from_mapping
from mrcascade.signals import Excitation, sine_stroke
from mrcascade.testbed.params import DriverParams
from mrcascade.testbed.reference import reference_response
from mrcascade.testbed.rig import Testbed

ROOT = Path(__file__).resolve().parents[1]
RATE_HZ = 1000.0  # the configured DAQ rate; asserted below so that the tests notice a change

# Operating points of the paper's protocol (Table 1): (frequency [Hz], peak piston speed [m/s]).
SLOW = (0.38, 0.131)
FAST = (1.66, 0.524)


# ---------------------------------------------------------------------- fixtures and helpers
@pytest.fixture(scope="module")
def cfg() -> dict:
    return load_config(ROOT / "config" / "config.yaml")


@pytest.fixture(scope="module")
def tb(cfg) -> Testbed:
    testbed = Testbed.from_config(cfg["testbed"])
    assert testbed.sensors.rate_Hz == RATE_HZ
    return testbed


def stroke(test_id: str, point: tuple[float, float], current_A: float, cycles: float, rate_Hz: float = RATE_HZ):
    """Sinusoidal stroke at a (frequency, peak speed) operating point."""
    f, v_max = point
    return sine_stroke(test_id, f, v_max / (2 * math.pi * f), current_A, cycles, rate_Hz)


def last_cycle(rows, frequency_Hz: float):
    t = rows["time_s"].to_numpy()
    return rows[t >= t[-1] - 1.0 / frequency_Hz - 1e-12]


def constant_speed_steps(
    test_id: str, speed_m_s: float, switch_times_s, levels_A, duration_s: float, rate_Hz: float
) -> Excitation:
    """Piston at constant speed (``x = -20 mm + v t``); the command takes ``levels_A[k]`` from
    ``switch_times_s[k-1]`` on (``levels_A[0]`` from the start).  Switch times fall on samples."""
    n = round(duration_s * rate_Hz) + 1
    t = np.arange(n) / rate_Hz
    i = np.full(n, float(levels_A[0]))
    for ts, level in zip(switch_times_s, levels_A[1:], strict=True):
        i[t >= ts - 0.5 / rate_Hz] = level
    return Excitation(test_id, "current_steps", t, -0.02 + speed_m_s * t, np.full(n, speed_m_s), i, {})


def peak_force(tb: Testbed, excitations, frequency_Hz: float, initial_temperature_C=None) -> np.ndarray:
    """Peak |force_true_N| over the last stroke cycle of each excitation [N]."""
    r = tb.respond(excitations, initial_temperature_C)
    return np.array([np.abs(last_cycle(r.test(e.test_id), frequency_Hz)["force_true_N"]).max() for e in excitations])


# ---------------------------------------------------------------------- damper
def test_peak_force_increases_strictly_with_current(tb):
    currents = [0.0, 0.25, 0.5, 0.75, 1.0]
    exc = [stroke(f"i{i:.2f}", SLOW, i, 1.5) for i in currents]
    peaks = peak_force(tb, exc, SLOW[0])
    assert np.all(np.diff(peaks) > 0), peaks
    # An MR damper's controllable range: the force at 1 A is a multiple of the 0 A force.
    assert peaks[-1] / peaks[0] > 2.0, peaks


@pytest.mark.parametrize("point", [SLOW, FAST], ids=["0.38Hz", "1.66Hz"])
def test_stroke_dissipates_energy_at_every_current(tb, point):
    f = point[0]
    currents = [0.0, 0.5, 1.0]
    exc = [stroke(f"i{i:.2f}", point, i, 2.0) for i in currents]
    r = tb.respond(exc)
    mean_power = []
    for e in exc:
        rows = r.test(e.test_id)
        t = rows["time_s"].to_numpy()
        # Exactly the second cycle [1/f, 2/f]; the first holds the start-up transient of z.
        m = (t >= 1.0 / f - 1e-12) & (t <= 2.0 / f + 1e-12)
        p = rows["force_true_N"].to_numpy()[m] * rows["velocity_true_m_s"].to_numpy()[m]
        mean_power.append(np.trapezoid(p, t[m]) / (t[m][-1] - t[m][0]))
    mean_power = np.array(mean_power)
    # The accumulator spring k1*x stores no net energy over a cycle, so the mean power is the
    # damping alone: positive at every current, and growing with current.
    assert np.all(mean_power > 0), mean_power
    assert np.all(np.diff(mean_power) > 0), mean_power


@pytest.mark.parametrize("point", [SLOW, FAST], ids=["0.38Hz", "1.66Hz"])
def test_force_velocity_loop_is_hysteretic(tb, point):
    """At the same velocity the force is higher while the velocity falls than while it rises.

    The second cycle of ``x = A sin(wt)`` is split into its falling-velocity branch (phase 0..pi)
    and its rising-velocity branch (pi..2pi), both read at the same velocities |v| <= 0.95 v_max.
    The elastic spring term ``k1*x + f0`` is removed first (in the force-velocity plane it would
    open a loop by itself), and the damper force before the lag (``force_damper_N``) is used so
    that the lag's phase shift does not count as hysteresis.  A viscous damper gives no opening.
    Where the opening is widest depends on the damper (near v = 0 when z saturates within a
    short travel, at mid velocity when the pre-yield element k0-c1 is slow), so the widest
    opening is tested, not the opening at one velocity.
    """
    f, v_max = point
    w = 2 * math.pi * f
    d = tb.damper
    currents = [0.0, 0.5, 1.0]
    r = tb.respond([stroke(f"i{i:.2f}", point, i, 2.0) for i in currents])
    v_grid = np.linspace(-0.95, 0.95, 39) * v_max
    phase_falling = np.arccos(v_grid / v_max)  # in (0, pi)
    phase_rising = 2 * math.pi - phase_falling  # in (pi, 2 pi)
    for i in currents:
        rows = r.test(f"i{i:.2f}")
        t = rows["time_s"].to_numpy()
        hyst = rows["force_damper_N"].to_numpy() - (d.k1 * rows["displacement_true_m"].to_numpy() + d.f0)
        opening = np.interp((2 * math.pi + phase_falling) / w, t, hyst) - np.interp(
            (2 * math.pi + phase_rising) / w, t, hyst
        )
        peak = np.abs(last_cycle(rows, f)["force_true_N"]).max()
        # The loop does not cross itself: nowhere is the rising branch above the falling one by
        # more than 2 % of the peak force (the branches meet near +-v_max).
        assert opening.min() > -0.02 * peak, (i, opening.min(), peak)
        # Clearly open: by more than 10 % of the peak force somewhere (about 17-34 % for
        # Bouc-Wen dampers with the yield force a sizeable part of the peak force).
        assert opening.max() > 0.10 * peak, (i, opening.max(), peak)


def test_hotter_damper_gives_lower_peak_force(tb):
    th = tb.thermal
    temps = np.array([th.ambient_C, th.ambient_C + 25.0, th.ambient_C + 50.0])
    for current in (0.0, 1.0):
        exc = [stroke(f"T{k}", SLOW, current, 1.5) for k in range(len(temps))]
        peaks = peak_force(tb, exc, SLOW[0], temps)
        assert np.all(np.diff(peaks) < 0), (current, peaks)
        # Each term of the force is scaled by the yield factor, by the (smaller) viscous factor
        # or not at all (the springs k0, k1): the peak force cannot fall by more than the
        # viscous factor says.
        ratio = peaks[1:] / peaks[0]
        assert np.all(ratio >= th.viscous_factor(temps[1:])), (current, ratio)


# ---------------------------------------------------------------------- driver
@pytest.mark.parametrize("tau_scale", [1.0, 3.0], ids=["configured_tau", "3x_tau"])
def test_effective_current_is_exact_first_order_lag_of_command(tb, tau_scale):
    tau = tb.driver.time_constant_s * tau_scale
    tbx = tb.replace(driver=DriverParams(tau))
    t_up, t_down = 0.05, 0.15
    exc = constant_speed_steps("steps", 0.052, [t_up, t_down], [0.0, 1.0, 0.0], 0.25, RATE_HZ)
    rows = tbx.respond([exc]).test("steps")
    t = rows["time_s"].to_numpy()
    i_eff = rows["current_eff_A"].to_numpy()
    up = (t >= t_up - 1e-9) & (t < t_down - 1e-9)
    down = t >= t_down - 1e-9
    expected = np.zeros_like(t)
    expected[up] = 1.0 - np.exp(-(t[up] - t_up) / tau)
    i_at_down = 1.0 - math.exp(-(t_down - t_up) / tau)
    expected[down] = i_at_down * np.exp(-(t[down] - t_down) / tau)
    # The kernel updates the current with the exact exponential (no discretisation error):
    # only rounding is left (measured 2e-15).
    np.testing.assert_allclose(i_eff, expected, rtol=0, atol=1e-9)
    # Time to 63.2 % of the step, by linear interpolation of the samples: tau, to 1 %
    # (the interpolation error of the exponential over a 1 ms grid is below 0.5 % of tau).
    t63 = np.interp(1.0 - math.exp(-1.0), i_eff[up], t[up]) - t_up
    assert abs(t63 - tau) < 0.01 * tau, (t63, tau)


# ---------------------------------------------------------------------- force lag
def _lag_response(fd_params, t, u):
    """Response of ``k*wn^2/(s^2 + 2 zeta wn s + wn^2)`` to ``u`` (linear between samples), settled at u[0]."""
    wn, zeta, k = fd_params
    sys = signal.StateSpace(*signal.tf2ss([k * wn**2], [1.0, 2 * zeta * wn, wn**2]))
    x0 = np.linalg.solve(-sys.A, sys.B[:, 0] * u[0])
    return signal.lsim(sys, u, t, X0=x0)[1]


def _resample_piecewise_cubic(t, u, k_break: int, factor: int):
    """``u`` on a grid ``factor`` times finer, by cubic splines on each side of sample ``k_break``.

    The damper force has a kink where the current command steps (the effective current's slope
    jumps from 0 to 1/tau there); one spline across it would ring, one on each side is smooth.
    """
    tf = np.linspace(t[0], t[-1], factor * (len(t) - 1) + 1)
    kf = factor * k_break
    uf = np.empty_like(tf)
    uf[:kf] = interpolate.CubicSpline(t[: k_break + 1], u[: k_break + 1])(tf[:kf])
    uf[kf:] = interpolate.CubicSpline(t[k_break:], u[k_break:])(tf[kf:])
    return tf, uf


@pytest.mark.parametrize(
    ("rate_Hz", "factor", "tolerance"), [(1000.0, 10, 0.02), (10000.0, 2, 0.002)], ids=["1kHz", "10kHz"]
)
def test_force_lag_identified_from_damper_force_to_measured_force(tb, rate_Hz, factor, tolerance):
    """Identify (wn, zeta, dc_gain) from the testbed's own input and output of the lag.

    A current step 0 -> 1 A with the piston at a constant 0.052 m/s makes the damper force
    rise by about a kilonewton within a few driver time constants, which excites the 121 Hz lag.
    The fit drives the continuous lag with ``force_damper_N`` interpolated between samples
    (piecewise cubic); that interpolation is the only model error, which is why 1 kHz (eight
    samples per period of the lag) gets a 2 % tolerance and 10 kHz a 0.2 % one.  Measured with
    Bouc-Wen start values of either kind (Spencer-type n = 2 and n = 1): below 0.4 % at 1 kHz,
    below 0.01 % at 10 kHz.  (Linear interpolation would leave up to 1.6 % at 1 kHz.)
    """
    fd = tb.force_dynamics
    t_step = 0.02
    exc = constant_speed_steps("step", 0.052, [t_step], [0.0, 1.0], 0.08, rate_Hz)
    rows = tb.respond([exc]).test("step")
    t = rows["time_s"].to_numpy()
    u = rows["force_damper_N"].to_numpy()
    y = rows["force_true_N"].to_numpy()
    assert u[-1] - u[0] > 500.0  # a real step of the lag's input
    tf, uf = _resample_piecewise_cubic(t, u, int(np.searchsorted(t, t_step - 1e-9)), factor)
    fit = optimize.least_squares(
        lambda p: _lag_response(p, tf, uf)[::factor] - y, x0=[500.0, 0.3, 0.9], x_scale=[100.0, 0.1, 0.1]
    )
    configured = np.array([fd.natural_frequency_rad_s, fd.damping_ratio, fd.dc_gain])
    np.testing.assert_allclose(fit.x, configured, rtol=tolerance)


def test_force_lag_ideal_step_has_configured_overshoot_and_peak_time(tb):
    """An ideal step of the lag's input, and the classical step-response figures of its output.

    With the default damper the damper force cannot step (the driver and the Bouc-Wen
    variable both take milliseconds), so this test uses a purely viscous damper:
    ``alpha = k0 = k1 = f0 = 0``, a huge ``c0`` and a linear current law (huge ``i_sat``), whence
    ``F = c0 c1 v/(c0 + c1) ~ c1_b i v``, and a driver 50 000 times faster than the lag.  At a
    constant piston speed a current step is then a force step of ``c1_b * v`` = 1000 N at a sample
    instant.  The record is sampled at 20 kHz so that the sampled peak is the true one.
    """
    fd = tb.force_dynamics
    viscous = dataclasses.replace(
        tb.damper, alpha_a=0.0, alpha_b=0.0, c0_a=1e9, c0_b=0.0, c1_a=0.0, c1_b=1e4, k0=0.0, k1=0.0, f0=0.0, i_sat=1e6
    )
    tbx = tb.replace(damper=viscous, driver=DriverParams(1e-7))
    rate, t_step = 20000.0, 0.005
    exc = constant_speed_steps("step", 0.1, [t_step], [0.0, 1.0], 0.03, rate)
    rows = tbx.respond([exc]).test("step")
    t = rows["time_s"].to_numpy()
    u = rows["force_damper_N"].to_numpy()
    y = rows["force_true_N"].to_numpy()
    after = t >= t_step - 1e-9
    du = u[-1] - u[0]
    assert abs(du - 1000.0) < 1.0
    # The input is a clean step: zero before, constant from the first sample after the switch
    # (to 0.1 %: the fluid warms by about 0.006 K over the record, c1 falls by 1e-4).
    assert np.ptp(u[~after]) == 0.0 and np.ptp(u[after][1:]) < 1e-3 * du

    wn, zeta, k = fd.natural_frequency_rad_s, fd.damping_ratio, fd.dc_gain
    wd = wn * math.sqrt(1 - zeta**2)
    s = t[after] - t_step
    analytic = k * du * (1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * s)))
    # Whole response within 0.5 % of the step (measured 0.18 %: the first RK4 stage of the first
    # substep still sees the old current, a shift of a few microseconds).
    np.testing.assert_allclose(y[after] - y[0], analytic, rtol=0, atol=0.005 * du)
    # Overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 21.4 % for zeta = 0.4409: to 0.5 percentage points.
    overshoot = (y[after] - y[0]).max() / (k * du) - 1
    assert abs(overshoot - math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))) < 0.005, overshoot
    # Peak time pi/wd = 4.60 ms, to two samples (0.1 ms).
    t_peak = s[np.argmax(y[after])]
    assert abs(t_peak - math.pi / wd) <= 2.0 / rate, (t_peak, math.pi / wd)
    # Settled on the static gain.
    assert abs((y[-1] - y[0]) / du - k) < 1e-3


# ---------------------------------------------------------------------- integrator accuracy
def _reference_solution(tb: Testbed, exc: Excitation, x_of_t, v_of_t, segments):
    """``solve_ivp`` (LSODA, rtol 1e-10) of the six-state ODE: states (n, 6) and damper force (n,)."""
    states, force, _ = reference_response(tb, exc, x_of_t, v_of_t, segments)
    return states, force


def _sine_case(current_step: bool):
    """1.5 cycles at 1.66 Hz, 50 mm amplitude (0.52 m/s peak); 1 A, or 0 -> 1 A at sample 300."""
    f, amp = 1.66, 0.05
    w = 2 * math.pi * f
    exc = sine_stroke("s", f, amp, 1.0, 1.5, RATE_HZ)
    n = len(exc.time_s)
    if current_step:
        k = 300
        exc = dataclasses.replace(exc, current_cmd_A=np.where(np.arange(n) >= k, 1.0, 0.0))
        segments = [(0, k, 0.0), (k, n - 1, 1.0)]
    else:
        segments = [(0, n - 1, 1.0)]
    return exc, (lambda t: amp * math.sin(w * t)), (lambda t: amp * w * math.cos(w * t)), segments


@pytest.mark.parametrize("current_step", [False, True], ids=["constant_1A", "step_0_to_1A"])
def test_kernel_matches_tight_tolerance_reference(tb, current_step):
    """The compiled kernel against LSODA at rtol 1e-10 (Radau and DOP853 agree with it to 1e-6 N).

    Measured 0.03-0.04 N with the Spencer-type start values (peak force 2.4 kN) and 0.20-0.25 N
    with an n = 1 set (peak 5 kN).  The larger part of it is the once-per-sample temperature
    update, which holds the temperature of the sample's start over the interval while the damper
    heats by several K/s; see the test below for the substep integration alone.
    """
    exc, x_of_t, v_of_t, segments = _sine_case(current_step)
    ref_states, ref_force = _reference_solution(tb, exc, x_of_t, v_of_t, segments)
    rows = tb.respond([exc]).test("s")
    assert np.abs(rows["force_true_N"].to_numpy() - ref_states[:, 2]).max() < 0.5
    assert np.abs(rows["force_damper_N"].to_numpy() - ref_force).max() < 0.5
    assert np.abs(rows["current_eff_A"].to_numpy() - ref_states[:, 4]).max() < 1e-9
    assert np.abs(rows["temperature_C"].to_numpy() - ref_states[:, 5]).max() < 1e-3  # measured < 1e-4 K
    assert ref_states[-1, 5] - ref_states[0, 5] > 0.5  # the temperature did change (by 1-3 K)


def test_kernel_error_shrinks_with_substep_bounds(tb):
    """With a temperature-independent fluid the error left is the RK4 substepping's.

    Default bounds (0.2 ms, 5 um of travel): measured 0.01-0.04 N; ten times finer bounds cut it
    by a factor of 50-140.
    """
    th = dataclasses.replace(tb.thermal, yield_temp_coeff_1_K=0.0, viscous_temp_coeff_1_K=0.0)
    tb_cold = tb.replace(thermal=th)
    ig = tb.integration
    tb_fine = tb_cold.replace(
        integration=dataclasses.replace(ig, max_step_s=ig.max_step_s / 10, max_travel_m=ig.max_travel_m / 10)
    )
    exc, x_of_t, v_of_t, segments = _sine_case(current_step=False)
    ref_states, _ = _reference_solution(tb_cold, exc, x_of_t, v_of_t, segments)
    errors = [
        np.abs(b.respond([exc]).test("s")["force_true_N"].to_numpy() - ref_states[:, 2]).max()
        for b in (tb_cold, tb_fine)
    ]
    assert errors[0] < 0.1, errors
    assert errors[1] < errors[0] / 10, errors


# ---------------------------------------------------------------------- sensors
@pytest.fixture(scope="module")
def measured_stroke(tb):
    """10 cycles at 1.66 Hz and 1 A (6025 samples) through the data-acquisition chain, seed 1."""
    exc = stroke("s", FAST, 1.0, 10.0)
    return exc, tb.run([exc], "room", 1).frame


def test_force_sensor_adds_offset_and_white_noise(tb, measured_stroke):
    _, f = measured_stroke
    s = tb.sensors
    e = (f["force_N"] - f["force_true_N"]).to_numpy()
    n = len(e)
    assert n > 6000
    # Mean to 10 % of the offset (0.3 N, 4.6 standard errors of the mean for 5 N noise).
    assert abs(e.mean() - s.force_offset_N) < 0.1 * s.force_offset_N, e.mean()
    # Standard deviation to 10 % (its standard error is 0.9 %).
    assert abs(e.std() - s.force_noise_N) < 0.1 * s.force_noise_N, e.std()
    # White: lag-1 autocorrelation within 4 standard errors (1/sqrt(n)) of zero.
    r1 = np.corrcoef(e[:-1], e[1:])[0, 1]
    assert abs(r1) < 4 / math.sqrt(n), r1


def test_encoder_quantizes_displacement(tb, measured_stroke):
    _, f = measured_stroke
    res = tb.sensors.encoder_resolution_m
    x = f["displacement_m"].to_numpy()
    counts = x / res
    assert np.abs(counts - np.round(counts)).max() < 1e-6
    # Rounding, not truncation: within half a step of the truth, and both signs occur.
    err = x - f["displacement_true_m"].to_numpy()
    assert np.abs(err).max() <= 0.5 * res * (1 + 1e-9)
    assert err.min() < -0.25 * res and err.max() > 0.25 * res
    # 100 mm of stroke at 50 um: the record visits about 2000 distinct counts.
    assert len(np.unique(np.round(counts))) > 1900


def test_velocity_estimate_tracks_true_velocity(tb, measured_stroke):
    _, f = measured_stroke
    v = f["velocity_m_s"].to_numpy()
    v_true = f["velocity_true_m_s"].to_numpy()
    # The 50 Hz Butterworth delays by about 5 ms, 3 degrees at 1.66 Hz: correlation 0.9987.
    assert np.corrcoef(v, v_true)[0, 1] > 0.99
    # Amplitude kept to 2 % (the filter's gain at 1.66 Hz is 1 to 1e-5).
    assert abs(np.std(v) / np.std(v_true) - 1) < 0.02
    # Differentiating the 50 um steps at 1 kHz gives 0.05 m/s jumps; the filter leaves less than that
    # on a 0.52 m/s stroke (measured 0.030 m/s worst case, mostly the delay).
    assert np.abs(v - v_true).max() < 0.05


def test_measurement_noise_is_seeded_and_independent_of_batch(tb, measured_stroke):
    exc, a = measured_stroke
    same = tb.run([exc], "room", 1).frame
    other_seed = tb.measure(tb.respond([exc]), "room", 2).frame
    other = stroke("other", SLOW, 0.5, 0.5)
    batched = tb.run([other, exc], "room", 1).frame
    assert a.equals(same)
    # A new seed redraws the force noise (every sample differs) and nothing else.
    assert np.all(a["force_N"].to_numpy() != other_seed["force_N"].to_numpy())
    for col in ("displacement_m", "velocity_m_s", "force_true_N", "temperature_C"):
        np.testing.assert_array_equal(a[col].to_numpy(), other_seed[col].to_numpy())
    # A test's noise depends on the seed and its id, not on the other tests run with it.
    np.testing.assert_array_equal(batched[batched["test_id"] == "s"]["force_N"].to_numpy(), a["force_N"].to_numpy())


# ---------------------------------------------------------------------- thermal
def test_heating_programme_raises_temperature_with_closed_energy_balance(tb, cfg):
    heating = from_mapping(HeatingSettings, {**cfg["protocol"]["heating"], "duration_s": 20.0})
    exc = heating_excitation(heating, RATE_HZ)
    rows = tb.respond([exc]).test("heating")
    th = tb.thermal
    t = rows["time_s"].to_numpy()
    T = rows["temperature_C"].to_numpy()
    assert T[0] == th.ambient_C
    # About 6-7 K in 20 s at 1 A (mechanical power 110-140 W, coil 5 W).
    assert T[-1] > T[0] + 1.0, T[-1]
    # Rising cycle by cycle (within a cycle the hysteresis makes F*v briefly negative).
    t_cycles = np.arange(0.0, t[-1] + 1e-9, 1.0 / heating.frequency_Hz)
    assert np.all(np.diff(np.interp(t_cycles, t, T)) > 0)
    # Energy balance C*(T - T0) = integral of (F*xdot + i^2 R_coil(T) - (T - T_amb)/R_th) dt,
    # the integral by the trapezoidal rule on the samples: to 0.1 % of the heat stored (measured 1e-5).
    i = rows["current_eff_A"].to_numpy()
    power = (
        rows["force_damper_N"].to_numpy() * rows["velocity_true_m_s"].to_numpy()
        + i**2 * th.coil_resistance_ohm * (1 + th.coil_temp_coeff_1_K * (T - th.reference_C))
        - (T - th.ambient_C) / th.thermal_resistance_K_W
    )
    stored = th.heat_capacity_J_K * (T - T[0])
    np.testing.assert_allclose(stored, cumulative_trapezoid(power, t, initial=0.0), rtol=0, atol=1e-3 * stored[-1])


@pytest.mark.parametrize("heat_capacity_J_K", [None, 20.0], ids=["configured_C", "C_20J_K"])
def test_resting_damper_cools_with_lumped_time_constant(tb, heat_capacity_J_K):
    """Zero current, piston at rest at x = 0: no heating, pure Newton cooling from 75 degC.

    120 s at 100 Hz; the configured C*R_th is 1200 s (a 10 % decay over the record), and a copy
    with C = 20 J/K has 60 s (two time constants), where the exponential shape is visible.
    """
    th = (
        tb.thermal
        if heat_capacity_J_K is None
        else dataclasses.replace(tb.thermal, heat_capacity_J_K=heat_capacity_J_K)
    )
    tbx = tb.replace(thermal=th)
    rate, duration, T0 = 100.0, 120.0, 75.0
    n = round(duration * rate) + 1
    t = np.arange(n) / rate
    zero = np.zeros(n)
    rows = tbx.respond([Excitation("cool", "heating", t, zero, zero, zero, {})], T0).test("cool")
    excess = rows["temperature_C"].to_numpy() - th.ambient_C
    tau = th.heat_capacity_J_K * th.thermal_resistance_K_W
    expected = (T0 - th.ambient_C) * np.exp(-t / tau)
    # Within 1 % of the excess temperature everywhere (explicit per-sample update: measured 2e-7 for
    # the configured C, 4e-5 for C = 20 J/K).
    np.testing.assert_allclose(excess, expected, rtol=0.01)
    # The time constant from a log-linear fit, to 1 %.
    tau_fit = -1.0 / np.polyfit(t, np.log(excess), 1)[0]
    assert abs(tau_fit / tau - 1) < 0.01, (tau_fit, tau)
    assert np.all(rows["force_true_N"].to_numpy() == 0.0)
