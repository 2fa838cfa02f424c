"""The barrier function-based adaptive sliding mode law of the seat experiments (Obeid et al. 2018)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from mrcascade.control.barrier_smc import (
    F_MAX_PAPER,
    N_COEFFICIENTS,
    BarrierSMC,
    BarrierSMCGains,
    BarrierSMCState,
    SeatModel,
    barrier_gain,
    barrier_smc_update,
)

compiled_update = njit(cache=True)(barrier_smc_update)

# The seat of the closed-loop checks: 80 kg on a 2 Hz spring, 2 Hz / 10 mm base motion
MASS, F_N, C_P = 80.0, 2.0, 20.0
BASE_AMPLITUDE, BASE_OMEGA = 0.01, 2.0 * math.pi * 2.0
# The unknown disturbance force d(t) [N], |d| <= D1 + D2
D1, W1, D2, W2, PHI2 = 30.0, 2.0 * math.pi * 3.3, 15.0, 2.0 * math.pi * 0.7, 1.0
D_BOUND = D1 + D2
LAM, EPS, KBAR = 5.0, 0.05, 200.0
DT, N_SUB = 1e-3, 10  # law sample time; plant steps per sample (RK4 at 1e-4 s)
X0, V0 = 0.02, 0.0  # seat initially displaced: sigma(0) = lam x0 = 0.1 m/s > eps / 2

MODEL = SeatModel.from_natural_frequency(MASS, F_N, C_P)
GAINS = BarrierSMCGains(lam=LAM, eps=EPS, kbar=KBAR)


def make_law(**kwargs) -> BarrierSMC:
    options = {"model": MODEL, "gains": GAINS, "dt": DT, "f_max": 1e6} | kwargs
    return BarrierSMC(**options)


@njit
def base_motion(t):
    """Base displacement [m], velocity [m/s], acceleration [m/s^2]."""
    s, c = math.sin(BASE_OMEGA * t), math.cos(BASE_OMEGA * t)
    return BASE_AMPLITUDE * s, BASE_AMPLITUDE * BASE_OMEGA * c, -BASE_AMPLITUDE * BASE_OMEGA**2 * s


@njit
def disturbance(t):
    """The disturbance force on the seat [N], unknown to the law."""
    return D1 * math.sin(W1 * t) + D2 * math.sin(W2 * t + PHI2)


@njit
def seat_acceleration(m, k, c_p, t, x, v, force):
    """m a_s = -k (x_s - x_b) - c_p (v_s - v_b) - F + d, written out independently of the law."""
    x_b, v_b, _ = base_motion(t)
    return (-k * (x - x_b) - c_p * (v - v_b) - force + disturbance(t)) / m


@njit
def plant_sample(m, k, c_p, t, x, v, force, dt, n_sub):
    """The seat over one sample under the held force, RK4 with n_sub steps."""
    h = dt / n_sub
    for j in range(n_sub):
        tj = t + j * h
        k1x, k1v = v, seat_acceleration(m, k, c_p, tj, x, v, force)
        k2x, k2v = (
            v + 0.5 * h * k1v,
            seat_acceleration(m, k, c_p, tj + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v, force),
        )
        k3x, k3v = (
            v + 0.5 * h * k2v,
            seat_acceleration(m, k, c_p, tj + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v, force),
        )
        k4x, k4v = v + h * k3v, seat_acceleration(m, k, c_p, tj + h, x + h * k3x, v + h * k3v, force)
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return x, v


# Columns of the closed-loop record
T, SIGMA, GAIN, REACHED, FORCE, FORCE_UNSAT, OUTSIDE, ACC, XS, VS, KA = range(11)


@njit
def compiled_closed_loop(coef, m, k, c_p, k_init, x0, v0, n, dt, n_sub):
    """The closed loop with the compiled law, as a closed-loop kernel would run it."""
    out = np.zeros((n, 11))
    x, v, k_a, reached = x0, v0, k_init, False
    for i in range(n):
        t = i * dt
        x_b, v_b, a_b = base_motion(t)
        force, force_unsat, _, _, sigma, gain, k_a, reached, outside = compiled_update(
            coef, k_a, reached, x, v, x_b, v_b, a_b
        )
        out[i, T], out[i, SIGMA], out[i, GAIN], out[i, REACHED] = t, sigma, gain, reached
        out[i, FORCE], out[i, FORCE_UNSAT], out[i, OUTSIDE] = force, force_unsat, outside
        out[i, ACC], out[i, XS], out[i, VS], out[i, KA] = seat_acceleration(m, k, c_p, t, x, v, force), x, v, k_a
        x, v = plant_sample(m, k, c_p, t, x, v, force, dt, n_sub)
    return out


def python_closed_loop(law: BarrierSMC, n: int) -> np.ndarray:
    """The same closed loop with the Python class."""
    m, k, c_p = law.model.mass, law.model.stiffness, law.model.parasitic_damping
    out = np.zeros((n, 11))
    x, v, state = X0, V0, law.initial_state()
    for i in range(n):
        t = i * law.dt
        x_b, v_b, a_b = base_motion(t)
        state, o = law.step(state, x, v, x_b, v_b, a_b)
        acc = seat_acceleration(m, k, c_p, t, x, v, o.force)
        out[i] = (t, o.sigma, o.gain, state.reached, o.force, o.force_unsat, o.outside, acc, x, v, state.k_a)
        x, v = plant_sample(m, k, c_p, t, x, v, o.force, law.dt, N_SUB)
    return out


def run_compiled(law: BarrierSMC, duration: float) -> np.ndarray:
    m = law.model
    n = round(duration / law.dt)
    return compiled_closed_loop(
        law.coefficients(), m.mass, m.stiffness, m.parasitic_damping, law.gains.k_init, X0, V0, n, law.dt, N_SUB
    )


def passive_rms_acceleration(model: SeatModel, c: float) -> float:
    """Steady-state RMS seat acceleration [m/s^2] under a passive damper F = c (v_s - v_b), from the
    frequency responses to the base motion and to the disturbance."""
    m, k, c_tot = model.mass, model.stiffness, model.parasitic_damping + c

    def den(w):
        return k - m * w**2 + 1j * c_tot * w

    base = abs((k + 1j * c_tot * BASE_OMEGA) / den(BASE_OMEGA)) * BASE_AMPLITUDE * BASE_OMEGA**2
    dist = [abs(-(w**2) / den(w)) * d for d, w in ((D1, W1), (D2, W2))]
    return math.sqrt((base**2 + dist[0] ** 2 + dist[1] ** 2) / 2.0)


# --------------------------------------------------------------------------- the adaptation law


def test_reaching_phase_gain_integrates_sigma():
    """Outside the band, K_a grows by dt Kbar |sigma| per sample (forward Euler of K_a' = Kbar |sigma|)."""
    law = make_law(gains=BarrierSMCGains(lam=LAM, eps=EPS, kbar=KBAR, k_init=0.3))
    i = np.arange(200)
    sigma = (-1.0) ** i * (0.1 + 0.05 * np.sin(0.3 * i))  # |sigma| >= 0.05 > eps / 2, both signs
    state = law.initial_state()
    assert state == BarrierSMCState(0.3, False)
    for j, s in enumerate(sigma):
        state, out = law.step(state, 0.0, s, 0.0, 0.0)  # x_s = 0: sigma = v_s
        expected = 0.3 + KBAR * DT * np.abs(sigma[:j]).sum()
        assert out.sigma == pytest.approx(s, abs=1e-15)
        assert out.gain == pytest.approx(expected, rel=1e-12)
        assert out.f_sw == pytest.approx(MASS * expected * math.copysign(1.0, s), rel=1e-12)
        assert state.k_a == pytest.approx(expected + KBAR * DT * abs(s), rel=1e-12)
        assert not state.reached
    # a constant sigma: K_a(t) = k_init + Kbar sigma t, exact for forward Euler
    state = law.initial_state()
    for _ in range(500):
        state, out = law.step(state, 0.0, 0.2, 0.0, 0.0)
    assert state.k_a == pytest.approx(0.3 + KBAR * 0.2 * 500 * DT, rel=1e-12)


def test_band_switch_then_barrier_gain():
    """The barrier phase starts at the first sample with |sigma| <= eps / 2; from then on
    K = eps |sigma| / (eps - |sigma|), also for eps / 2 < |sigma| < eps, and K_a is frozen."""
    law = make_law()
    state = law.initial_state()
    for s in (0.1, -0.08, 0.5 * EPS * (1.0 + 1e-9)):  # just above the half band: still reaching
        state, out = law.step(state, 0.0, s, 0.0, 0.0)
        assert not state.reached
    k_a = state.k_a
    assert k_a == pytest.approx(KBAR * DT * (0.1 + 0.08 + 0.5 * EPS * (1.0 + 1e-9)), rel=1e-12)
    state, out = law.step(state, 0.0, -0.5 * EPS, 0.0, 0.0)  # |sigma| = eps / 2 exactly
    assert state.reached
    assert out.gain == pytest.approx(EPS, rel=1e-12)  # K_pb(eps / 2) = eps: a jump from K_a
    assert out.gain != pytest.approx(k_a)
    rng = np.random.default_rng(3)
    for s in np.concatenate([rng.uniform(-0.999 * EPS, 0.999 * EPS, 300), [0.0, 0.7 * EPS, -0.9 * EPS]]):
        state, out = law.step(state, 0.0, s, 0.0, 0.0)
        assert state.reached and not out.outside
        assert state.k_a == k_a
        assert out.gain == pytest.approx(EPS * abs(s) / (EPS - abs(s)), rel=1e-12, abs=1e-300)
        assert out.f_sw == pytest.approx(MASS * EPS * s / (EPS - abs(s)), rel=1e-12, abs=1e-300)


def test_barrier_is_clamped_beyond_eps():
    """On or past the barrier the gain is clamped at |sigma| = (1 - margin) eps: finite, flagged, the
    force at its limit; the law does not go back to the reaching phase."""
    law = make_law(f_max=F_MAX_PAPER, margin=1e-6)
    state = BarrierSMCState(0.0, True)
    k_edge = EPS * (1.0 - 1e-6) / 1e-6
    for s in (EPS, 1.5 * EPS, -3.0 * EPS):
        state, out = law.step(state, 0.0, s, 0.0, 0.0)
        assert state.reached and out.outside and out.saturated
        assert out.gain == pytest.approx(k_edge, rel=1e-9)
        assert out.force == math.copysign(F_MAX_PAPER, s)
    state, out = law.step(state, 0.0, 0.5 * EPS, 0.0, 0.0)
    assert not out.outside and out.gain == pytest.approx(EPS, rel=1e-12)
    assert barrier_gain(0.0, EPS) == 0.0
    assert barrier_gain(-0.25 * EPS, EPS, scale=40.0) == pytest.approx(40.0 * EPS / 3.0, rel=1e-12)
    assert barrier_gain(2.0 * EPS, EPS, margin=1e-3) == pytest.approx(EPS * 0.999 / 1e-3, rel=1e-12)


def test_gain_floor_and_barrier_scale():
    law = make_law(gains=BarrierSMCGains(lam=LAM, eps=EPS, kbar=KBAR, k_min=0.02, barrier_scale=30.0))
    state = BarrierSMCState(0.0, False)
    state, out = law.step(state, 0.0, 0.1, 0.0, 0.0)
    assert out.gain == 0.02  # K_a = 0 < k_min
    state, out = law.step(state, 0.0, 0.0, 0.0, 0.0)
    assert state.reached and out.gain == 0.02  # K_pb(0) = 0 < k_min
    state, out = law.step(state, 0.0, 0.03, 0.0, 0.0)
    assert out.gain == pytest.approx(30.0 * EPS * 0.03 / (EPS - 0.03), rel=1e-12)


@pytest.mark.parametrize("surface", ["absolute", "relative"])
@pytest.mark.parametrize("switching", ["sign", "smooth"])
def test_equivalent_control_cancels_the_nominal_model(surface, switching):
    """With F = F* on the nominal seat (d = 0), sigma' = -K s(sigma) exactly."""
    law = make_law(surface=surface, switching=switching, delta=0.004, f_max=1e12)
    m, k, c_p = MODEL.mass, MODEL.stiffness, MODEL.parasitic_damping
    rng = np.random.default_rng(7)
    for reached in (False, True):
        state = BarrierSMCState(0.7, reached)
        for x_s, v_s, x_b, v_b, a_b in rng.normal(0.0, [0.01, 0.03, 0.01, 0.05, 1.0], (50, 5)):
            _, out = law.step(state, x_s, v_s, x_b, v_b, a_b)
            a_s = (-k * (x_s - x_b) - c_p * (v_s - v_b) - out.force) / m
            if surface == "absolute":
                sigma, dsigma = v_s + LAM * x_s, a_s + LAM * v_s
            else:
                sigma, dsigma = v_s - v_b + LAM * (x_s - x_b), a_s - a_b + LAM * (v_s - v_b)
            s = np.sign(sigma) if switching == "sign" else sigma / (abs(sigma) + 0.004)
            assert out.sigma == pytest.approx(sigma, rel=1e-12, abs=1e-15)
            assert law.sliding_variable(x_s, v_s, x_b, v_b) == pytest.approx(sigma, rel=1e-12, abs=1e-15)
            barrier = reached or abs(sigma) <= EPS / 2
            assert out.gain == (pytest.approx(barrier_gain(sigma, EPS), rel=1e-12) if barrier else 0.7)
            assert dsigma == pytest.approx(-out.gain * s, rel=1e-9, abs=1e-9)
            assert out.force == out.f_eq + out.f_sw


def test_force_never_exceeds_f_max():
    """|F*| <= f_max over a closed loop that saturates and over random states; F* = clip(f_eq + f_sw)."""
    f_max = 120.0  # below the ~126 N spring force of the base motion: the limit is hit
    law = make_law(f_max=f_max)
    run = run_compiled(law, 3.0)
    assert np.all(np.abs(run[:, FORCE]) <= f_max)
    assert np.any(np.abs(run[:, FORCE_UNSAT]) > f_max)
    np.testing.assert_array_equal(run[:, FORCE], np.clip(run[:, FORCE_UNSAT], -f_max, f_max))
    rng = np.random.default_rng(11)
    for switching in ("sign", "smooth"):
        law = make_law(f_max=F_MAX_PAPER, switching=switching)
        for reached in (False, True):
            state = BarrierSMCState(50.0, reached)
            for x_s, v_s, x_b, v_b in rng.normal(0.0, [0.05, 0.5, 0.05, 0.5], (200, 4)):
                _, out = law.step(state, x_s, v_s, x_b, v_b)
                assert abs(out.force) <= F_MAX_PAPER
                assert out.saturated == (abs(out.force_unsat) > F_MAX_PAPER)
                assert out.force == (
                    out.force_unsat if not out.saturated else math.copysign(F_MAX_PAPER, out.force_unsat)
                )


# --------------------------------------------------------------------------- the closed loop


def test_closed_loop_reaches_the_band_and_stays_within_eps():
    """Nominal 80 kg / 2 Hz seat, 2 Hz / 10 mm base motion, unknown bounded disturbance: sigma enters
    |sigma| <= eps / 2 in finite time and stays below eps, without saturation, and the seat
    acceleration is far below the passive damper's."""
    law = make_law(f_max=1e6)
    run = run_compiled(law, 4.0)
    reached = run[:, REACHED].astype(bool)
    assert reached.any() and not reached[0]
    i_bar = int(np.argmax(reached))
    t_bar = run[i_bar, T]
    assert 0.0 < t_bar < 0.5
    assert np.all(reached[i_bar:])  # the switch is never undone
    assert np.all(np.abs(run[:i_bar, SIGMA]) > EPS / 2) and abs(run[i_bar, SIGMA]) <= EPS / 2
    assert np.all(np.diff(run[:i_bar, KA]) > 0.0)  # the reaching-phase gain grows up to the switch,
    assert np.all(run[i_bar:, KA] == run[i_bar - 1, KA])  # then is frozen
    assert np.abs(run[i_bar:, SIGMA]).max() < EPS
    assert not run[:, OUTSIDE].any()
    assert np.abs(run[:, FORCE_UNSAT]).max() < law.f_max
    # no overestimation: the barrier gain stays below the disturbance bound |d| / m
    assert run[i_bar:, GAIN].max() < D_BOUND / MASS
    # the seat acceleration in steady state against a passive damper of 25 % critical damping
    c_passive = 2.0 * 0.25 * math.sqrt(MODEL.stiffness * MODEL.mass)
    steady = run[:, T] >= 2.0
    rms_smc = math.sqrt(np.mean(run[steady, ACC] ** 2))
    rms_passive = passive_rms_acceleration(MODEL, c_passive)
    assert rms_passive > 2.0  # resonant base excitation: the passive seat amplifies the 1.6 m/s^2 base
    assert rms_smc < 0.2 * rms_passive
    # the seat itself is brought to rest up to the band: |x_s| <= eps / lam after the transient
    assert np.abs(run[steady, XS]).max() < EPS / LAM


def test_smooth_switching_closed_loop():
    """The smooth sign gives the same confinement, with a force that does not switch across sigma = 0."""
    law = make_law(switching="smooth", delta=0.002)
    run = run_compiled(law, 3.0)
    reached = run[:, REACHED].astype(bool)
    i_bar = int(np.argmax(reached))
    assert reached.any() and run[i_bar, T] < 0.5
    assert np.abs(run[i_bar:, SIGMA]).max() < EPS
    # the force is smooth from sample to sample except for the gain's jump at the switch
    jumps = np.abs(np.diff(run[:, FORCE]))
    assert int(np.argmax(jumps)) == i_bar - 1
    assert np.delete(jumps, i_bar - 1).max() < 5.0


def test_compiled_update_matches_the_class():
    """njit(cache=True)(barrier_smc_update) inside a compiled closed loop gives the class's run."""
    for kwargs in ({}, {"switching": "smooth", "surface": "relative", "f_max": 150.0}):
        law = make_law(**kwargs)
        assert law.coefficients().shape == (N_COEFFICIENTS,)
        n = 1500
        python = python_closed_loop(law, n)
        compiled = run_compiled(law, n * law.dt)
        assert python[:, REACHED].any()
        np.testing.assert_allclose(compiled, python, rtol=1e-9, atol=1e-12)


# --------------------------------------------------------------------------- parameters


def test_from_mapping():
    law = BarrierSMC.from_mapping({
        "seat": {"mass": 80.0, "stiffness": 12000.0, "parasitic_damping": 15.0},
        "gains": {"lam": 4.0, "eps": 0.04, "kbar": 150.0, "k_init": 0.1},
        "dt": 1e-4, "switching": "smooth", "delta": 5e-4,
    })  # fmt: skip
    assert law.model == SeatModel(80.0, 12000.0, 15.0)
    assert law.gains == BarrierSMCGains(4.0, 0.04, 150.0, k_init=0.1)
    assert (law.dt, law.f_max, law.surface, law.switching, law.delta) == (1e-4, F_MAX_PAPER, "absolute", "smooth", 5e-4)
    assert law.initial_state() == BarrierSMCState(0.1, False)
    assert SeatModel.from_natural_frequency(80.0, 2.0).natural_frequency_hz == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize(
    ("factory", "name"),
    [
        (lambda: BarrierSMCGains(lam=0.0, eps=EPS, kbar=KBAR), "lam"),
        (lambda: BarrierSMCGains(lam=LAM, eps=-0.1, kbar=KBAR), "eps"),
        (lambda: BarrierSMCGains(lam=LAM, eps=EPS, kbar=0.0), "kbar"),
        (lambda: BarrierSMCGains(lam=LAM, eps=EPS, kbar=math.nan), "kbar"),
        (lambda: BarrierSMCGains(lam=LAM, eps=EPS, kbar=KBAR, k_init=-1.0), "k_init"),
        (lambda: BarrierSMCGains(lam=LAM, eps=EPS, kbar=KBAR, k_min=-0.1), "k_min"),
        (lambda: BarrierSMCGains(lam=LAM, eps=EPS, kbar=KBAR, barrier_scale=0.0), "barrier_scale"),
        (lambda: SeatModel(0.0, 1.0), "mass"),
        (lambda: SeatModel(80.0, -1.0), "stiffness"),
        (lambda: SeatModel(80.0, 1.0, -2.0), "parasitic_damping"),
        (lambda: SeatModel.from_natural_frequency(80.0, 0.0), "frequency_hz"),
        (lambda: make_law(dt=0.0), "dt"),
        (lambda: make_law(f_max=-1.0), "f_max"),
        (lambda: make_law(f_max=math.inf), "f_max"),
        (lambda: make_law(delta=0.0), "delta"),
        (lambda: make_law(margin=1.0), "margin"),
        (lambda: make_law(surface="skyhook"), "surface"),
        (lambda: make_law(switching="tanh"), "switching"),
        (lambda: BarrierSMCGains.from_mapping({"lam": 1.0, "eps": 0.0, "kbar": 1.0}), "eps"),
    ],
)
def test_invalid_parameters(factory, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        factory()
