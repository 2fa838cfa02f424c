"""The multi-rate closed-loop engine against a per-step reference loop, the Hammerstein model and the
linear analysis."""

from __future__ import annotations

import control
import numpy as np
import pandas as pd
import pytest
from scipy import linalg

from mrcascade.control.engine import OUTPUTS, simulate_closed_loop
from mrcascade.control.observer import observer_gain, zoh_matrices
from mrcascade.control.triple_step import PlantModel, TripleStepGains, TripleStepLaw
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.hammerstein import HammersteinModel
from mrcascade.identification.inverse import INVERSE_INPUTS, INVERSE_OUTPUT
from mrcascade.identification.linear_block import SecondOrder
from mrcascade.identification.scaling import MinMaxScaler

LINEAR = SecondOrder(np.sqrt(579900.0), 671.5 / (2 * np.sqrt(579900.0)), 579800 / 579900)
PLANT = PlantModel.from_second_order(LINEAR)
GAINS = TripleStepGains(3994.0, 2496.0, 2000.0)


def _law(dt=1e-4) -> TripleStepLaw:
    return TripleStepLaw(plant=PLANT, gains=GAINS, dt=dt)


def _inverse_net(seed=2, q=4) -> BPNetwork:
    """A random inverse network whose output range [-0.2, 1.2] A exceeds [0, 1] A, so that it saturates."""
    rng = np.random.default_rng(seed)
    inputs = MinMaxScaler(np.array([-0.05, -0.15, -1500.0, 0.0]), np.array([0.05, 0.15, 1500.0, 1.0]))
    return BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.5 * rng.normal(size=q), 0.5, inputs,
        MinMaxScaler(np.array([-0.2]), np.array([1.2])), INVERSE_INPUTS, INVERSE_OUTPUT,
    )  # fmt: skip


def _excitation(n, dt, n_runs=1, seed=0, noise=5.0):
    """Motion, reference (with derivatives) and noise, shape (n_runs, n), different in every run."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    f = rng.uniform(1.0, 3.0, (n_runs, 1))
    fr = rng.uniform(3.0, 8.0, (n_runs, 1))
    amp = rng.uniform(400.0, 1000.0, (n_runs, 1))
    w, wr = 2 * np.pi * f, 2 * np.pi * fr
    return {
        "displacement_m": 0.04 * np.sin(w * t), "velocity_m_s": 0.04 * w * np.cos(w * t),
        "y_ref_N": amp * np.sin(wr * t), "dy_ref_N_s": amp * wr * np.cos(wr * t),
        "ddy_ref_N_s2": -amp * wr**2 * np.sin(wr * t), "noise_N": noise * rng.normal(size=(n_runs, n)),
    }  # fmt: skip


def _reference_loop(fwd, inv, law, n_factor, ex, controller, observer, force0, current0, factor=2.0,
                    update="hold", band=False):  # fmt: skip
    """The closed loop of one run, step by step in Python.

    ``update="hold"``: the networks run at the model samples and their outputs are held; ``"delay_line"``:
    they run at every step, their memory inputs taken from a Python list of the last ``n_factor`` outputs.
    ``band``: a desired force outside the forward network's forces at 0 and 1 A gets the nearer end current."""
    A = np.array([[0.0, 1.0], [PLANT.a, PLANT.b]])
    M = np.zeros((3, 3))
    M[:2, :2], M[1, 2] = A * law.dt, law.dt
    E = linalg.expm(M)
    Ad, Bd = E[:2, :2], E[:2, 2]
    C = np.array([PLANT.c, 0.0])
    L = observer_gain(law, factor).gain
    x = np.array([-force0 / PLANT.a, 0.0])
    xh = x.copy()
    F, i_prev, sat = force0, current0, False
    f_hist, i_hist = [force0] * n_factor, [current0] * n_factor  # outputs n_factor steps back come first
    n = ex["y_ref_N"].shape[1]
    yr, dyr, ddyr = (ex[k][0] for k in ("y_ref_N", "dy_ref_N_s", "ddy_ref_N_s2"))
    xm, vm, noise = ex["displacement_m"][0], ex["velocity_m_s"][0], ex["noise_N"][0]
    state = law.initial_state(yr[0], C @ x + noise[0])
    rows = []
    for k in range(n):
        y = float(C @ x)
        ym = y + noise[k]
        s = x if observer == "exact" else xh
        if controller == "cascade":
            state, out = law.step(state, yr[k], dyr[k], ddyr[k], s[0], s[1], ym, sat)
            u, u0, u1, u2 = out.u, out.u0, out.u1, out.u2
        else:
            u, u0, u1, u2 = yr[k], 0.0, 0.0, 0.0
        if update == "delay_line" or k % n_factor == 0:
            f_last, i_last = (f_hist[0], i_hist[0]) if update == "delay_line" else (F, i_prev)
            ends = [fwd.predict_sample(np.array([i, xm[k], vm[k], f_last])) for i in (0.0, 1.0)] if band else []
            if band and (u <= min(ends) or u >= max(ends)):
                # the end current whose force is nearer the (unreachable) desired force
                i_prev, sat = (0.0, 1.0)[int(np.argmin([abs(u - f) for f in ends]))], True
            else:
                raw = inv.predict_sample(np.array([xm[k], vm[k], u, i_last]))
                i_prev = min(max(raw, 0.0), 1.0)
                sat = i_prev != raw
            F = fwd.predict_sample(np.array([i_prev, xm[k], vm[k], f_last]))
            f_hist, i_hist = [*f_hist[1:], F], [*i_hist[1:], i_prev]
        rows.append((y, ym, yr[k] - y, u0, u1, u2, u, i_prev, F, s[0], s[1]))
        xh = Ad @ xh + Bd * F + L * (ym - C @ xh)
        x = Ad @ x + Bd * F
    return np.array(rows).T


@pytest.mark.parametrize("controller", ["cascade", "olc_im"])
@pytest.mark.parametrize("observer", ["model", "exact"])
@pytest.mark.parametrize(("update", "band"), [("hold", False), ("delay_line", False), ("delay_line", True)])
def test_kernel_equals_a_per_step_python_loop(random_frame, random_net, controller, observer, update, band):
    fwd, inv, law = random_net(random_frame(), q=5, seed=3), _inverse_net(), _law()
    ex = _excitation(600, law.dt, seed=4)
    res = simulate_closed_loop(fwd, inv, LINEAR, law, 5, **ex, force0_N=120.0, current0_A=0.4,
                               controller=controller, observer=observer, network_update=update,
                               band_limit=band)  # fmt: skip
    ref = _reference_loop(fwd, inv, law, 5, ex, controller, observer, 120.0, 0.4, update=update, band=band)
    for k, name in enumerate(OUTPUTS):
        got = getattr(res, name)[0]
        np.testing.assert_allclose(got, ref[k], rtol=1e-9, atol=1e-9 * np.abs(ref[k]).max(), err_msg=name)
    at_end = np.mean(res.current[0] == 1.0) + np.mean(res.current[0] == 0.0)
    if controller == "cascade" and not band:
        assert 0 < at_end < 1  # some saturation
    if band:
        assert at_end > 0  # the band's edges were reached (random networks: a narrow band)
    held = np.all(res.force[0].reshape(-1, 5) == res.force[0, ::5, None])
    assert held == (update == "hold")  # held between model samples, or updated at every step


def test_open_loop_plant_equals_the_hammerstein_static_block_and_a_zoh_linear_block(random_frame, random_net):
    """With a constant current, the static force at the model samples is the forward network's free
    run (HammersteinModel.simulate, static part), held in between, and the force at the model samples
    is that held force through G discretised at the model rate (an independent ZOH at dt_m)."""
    fwd, law, N = random_net(random_frame(), q=5, seed=5), _law(), 50
    n = 40 * N
    ex = _excitation(n, law.dt, n_runs=2, seed=6, noise=0.0)
    current = np.array([[0.3], [0.8]]) + np.zeros((2, n))
    force0 = np.array([200.0, -350.0])
    res = simulate_closed_loop(fwd, None, LINEAR, law, N, **ex, current_A=current, force0_N=force0, inverse="none")
    dt_m = N * law.dt
    sys_m = LINEAR.paper_state_space().sample(dt_m, method="zoh")
    for r in range(2):
        frame = pd.DataFrame({
            "test_id": "t", "time_s": np.arange(n // N) * dt_m, "current_cmd_A": current[r, ::N],
            "displacement_m": ex["displacement_m"][r, ::N], "velocity_m_s": ex["velocity_m_s"][r, ::N],
            "force_N": force0[r],
        })  # fmt: skip
        static = HammersteinModel(fwd, LINEAR).simulate(frame).static_N
        np.testing.assert_allclose(res.force[r, ::N], static, rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(res.force[r], np.repeat(res.force[r, ::N], N))
        x0 = [-force0[r] / PLANT.a, 0.0]
        y_m = control.forced_response(sys_m, np.arange(n // N) * dt_m, static, X0=x0).outputs
        np.testing.assert_allclose(res.y[r, ::N], y_m, rtol=1e-9, atol=1e-9 * np.abs(y_m).max())
    np.testing.assert_array_equal(res.current, current)


def test_a_batch_equals_single_runs(random_frame, random_net):
    fwd, inv, law = random_net(random_frame(), q=5, seed=7), _inverse_net(seed=8), _law()
    ex = _excitation(500, law.dt, n_runs=3, seed=9)
    force0, current0 = np.array([0.0, 100.0, -50.0]), np.array([0.1, 0.5, 0.9])
    batch = simulate_closed_loop(fwd, inv, LINEAR, law, 10, **ex, force0_N=force0, current0_A=current0)
    for r in range(3):
        single = simulate_closed_loop(fwd, inv, LINEAR, law, 10, **{k: a[r] for k, a in ex.items()},
                                      force0_N=force0[r], current0_A=current0[r])  # fmt: skip
        for name in OUTPUTS:
            np.testing.assert_array_equal(getattr(batch, name)[r], getattr(single, name)[0], err_msg=name)
    f = batch.frame(2)
    assert len(f) == 500 and f["time_s"].iloc[1] == pytest.approx(1e-4)
    np.testing.assert_array_equal(f["current_A"], batch.current[2])


def _linear_run(dt, duration=1.0, observer="model"):
    t = np.arange(round(duration / dt)) * dt
    w = 2 * np.pi * 5.0
    ref = {"y_ref_N": 2500 * np.sin(w * t), "dy_ref_N_s": 2500 * w * np.cos(w * t),
           "ddy_ref_N_s2": -2500 * w**2 * np.sin(w * t)}  # fmt: skip
    res = simulate_closed_loop(None, None, LINEAR, _law(dt), 1, displacement_m=0 * t, velocity_m_s=0 * t, **ref,
                               current_A=0 * t, inverse="none", static="pass", observer=observer)  # fmt: skip
    return t, res


@pytest.mark.parametrize("observer", ["model", "exact"])
def test_unit_static_block_tracks_at_10_kHz_and_diverges_at_1_kHz(observer):
    t, res = _linear_run(1e-4, observer=observer)
    err = np.abs(res.e[0, t >= 0.4]).max()
    assert err < 1.0  # 0.43 N, as the sampled linear analysis (0.44 N at 10 kHz)
    _, slow = _linear_run(1e-3, observer=observer)
    assert not np.all(np.isfinite(slow.e)) or np.abs(slow.e).max() > 1e6


def test_observer_gain_places_the_poles():
    law = _law()
    d = observer_gain(law, 3.0)
    A = np.array([[0.0, 1.0], [PLANT.a, PLANT.b]])
    Ad = linalg.expm(A * law.dt)
    eig = np.sort_complex(np.linalg.eigvals(Ad - np.outer(d.gain, [PLANT.c, 0.0])))
    np.testing.assert_allclose(eig, np.sort_complex(d.discrete_poles), rtol=1e-8)
    assert np.all(np.abs(d.continuous_poles) > 3 * 1900.0)


def test_invalid_arguments_are_rejected(random_frame, random_net):
    fwd, inv, law = random_net(random_frame()), _inverse_net(), _law()
    ex = _excitation(100, law.dt)
    with pytest.raises(ValueError, match="integer"):
        simulate_closed_loop(fwd, inv, LINEAR, law, 2.5, **ex)
    with pytest.raises(ValueError, match=">= 1"):
        simulate_closed_loop(fwd, inv, LINEAR, law, 0, **ex)
    with pytest.raises(ValueError, match="inverse_net"):
        simulate_closed_loop(fwd, None, LINEAR, law, 5, **ex)
    with pytest.raises(ValueError, match="current_A"):
        simulate_closed_loop(fwd, inv, LINEAR, law, 5, **ex, inverse="none")
    with pytest.raises(ValueError, match="velocity_m_s"):
        simulate_closed_loop(fwd, inv, LINEAR, law, 5, **{**ex, "velocity_m_s": ex["velocity_m_s"][:, :-1]})
    with pytest.raises(ValueError, match="dy_ref_N_s"):
        simulate_closed_loop(fwd, inv, LINEAR, law, 5, **{**ex, "dy_ref_N_s": None})
    with pytest.raises(ValueError, match="observer"):
        simulate_closed_loop(fwd, inv, LINEAR, law, 5, **ex, observer="kalman")
    with pytest.raises(ValueError, match="forward_net is required"):  # the band needs the forward network
        simulate_closed_loop(None, inv, LINEAR, law, 5, **ex, static="pass", band_limit=True)


def test_observer_converges_from_a_wrong_state():
    """The predictor observer of the engine, started at zero while the plant is loaded, converges to the
    plant's states at the designed rate: the estimation error is (Ad - L c)^k e0."""
    law = _law()
    design = observer_gain(law, 2.0)
    Ad, Bd = zoh_matrices(PLANT, law.dt)
    C = np.array([PLANT.c, 0.0])
    x, xh = np.array([-800.0 / PLANT.a, 0.3]), np.zeros(2)
    e0 = x - xh
    M = Ad - np.outer(design.gain, C)
    for k in range(1, 201):
        F = 800.0 + 300.0 * np.sin(2 * np.pi * 5.0 * k * law.dt)
        y = C @ x
        xh = Ad @ xh + Bd * F + design.gain * (y - C @ xh)
        x = Ad @ x + Bd * F
        np.testing.assert_allclose(x - xh, np.linalg.matrix_power(M, k) @ e0, atol=1e-9 * np.abs(e0).max())
    assert abs(C @ (x - xh)) < 1e-6 * abs(C @ e0)  # 20 ms: well below a micro-fraction of the start error
