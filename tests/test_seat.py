"""The seat rig: the cab-floor filter, the closed-loop kernel against a per-step Python loop, the passive
rig against the testbed's own integration, and the claims logic."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import signal

from mrcascade.claims import evaluate_claims, read_claims_spec
from mrcascade.control.barrier_smc import BarrierSMC, BarrierSMCGains, SeatModel
from mrcascade.control.observer import observer_gain, zoh_matrices
from mrcascade.control.triple_step import PlantModel, TripleStepGains, TripleStepLaw
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.inverse import INVERSE_INPUTS, INVERSE_OUTPUT
from mrcascade.identification.linear_block import SecondOrder
from mrcascade.identification.scaling import MinMaxScaler
from mrcascade.seat.experiments import run_measures
from mrcascade.seat.passive import passive_choice
from mrcascade.seat.rig import RigResponse, SeatRig, simulate_rig
from mrcascade.seat.sensors import DaqChain
from mrcascade.seat.vehicle import BaseMotion, QuarterVehicle, cab_floor_motion
from mrcascade.testbed import kernel as tk
from mrcascade.testbed.rig import Testbed

LINEAR = SecondOrder(math.sqrt(579900.0), 671.5 / (2 * math.sqrt(579900.0)), 579800 / 579900)
VEHICLE = QuarterVehicle(400.0, 40.0, 19107.0, 1659.0, 160000.0)
RIG = SeatRig(80.0, 2.0, 50.0)
DT = 1e-4


def _law():
    return TripleStepLaw(plant=PlantModel.from_second_order(LINEAR), gains=TripleStepGains(3994, 2496, 2000), dt=DT)


def _smc():
    return BarrierSMC(model=SeatModel(RIG.mass_kg, RIG.stiffness_N_m, RIG.parasitic_damping_Ns_m),
                      gains=BarrierSMCGains(lam=3.14, eps=0.3, kbar=50.0), dt=DT, f_max=1500.0)  # fmt: skip


def _inverse_net(seed=2, q=4) -> BPNetwork:
    rng = np.random.default_rng(seed)
    inputs = MinMaxScaler(np.array([-0.05, -0.3, -1500.0, 0.0]), np.array([0.05, 0.3, 1500.0, 1.0]))
    return BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.5 * rng.normal(size=q), 0.5, inputs,
        MinMaxScaler(np.array([-0.2]), np.array([1.2])), INVERSE_INPUTS, INVERSE_OUTPUT,
    )  # fmt: skip


def _base(n, seed=0, amplitude=0.01, f=2.5) -> BaseMotion:
    t = np.arange(n) * DT
    w = 2 * np.pi * f
    ph = np.random.default_rng(seed).uniform(0, 2 * np.pi)
    x = amplitude * (np.sin(w * t + ph) - np.sin(ph))
    return BaseMotion(t, x, amplitude * w * np.cos(w * t + ph), -amplitude * w * w * np.sin(w * t + ph))


def test_cab_floor_follows_the_quarter_vehicle_transmissibility():
    f, amp = 2.5, 0.05
    t = np.arange(0.0, 20.0, 1e-3)
    base = cab_floor_motion(VEHICLE, t, amp * np.sin(2 * np.pi * f * t))
    A, B = VEHICLE.state_space()
    H = np.linalg.solve(2j * np.pi * f * np.eye(4) - A, B)
    last = t >= 20.0 - 1.0 / f * 4
    assert np.abs(base.displacement_m[last]).max() == pytest.approx(amp * abs(H[0]), rel=2e-3)
    assert np.abs(base.velocity_m_s[last]).max() == pytest.approx(amp * abs(H[1]), rel=2e-3)
    np.testing.assert_allclose(np.gradient(base.velocity_m_s, 1e-3)[5:-5], base.acceleration_m_s2[5:-5],
                               atol=1e-3 * np.abs(base.acceleration_m_s2).max())  # fmt: skip
    assert VEHICLE.body_frequency_Hz == pytest.approx(1.04, abs=0.01)
    direct = cab_floor_motion(None, t, amp * np.sin(2 * np.pi * f * t))
    np.testing.assert_array_equal(direct.displacement_m, amp * np.sin(2 * np.pi * f * t))


def test_passive_rig_is_the_testbed_on_the_seat_motion(default_config):
    """With a constant current the damper force is the testbed's own integration along the rig's piston
    motion, and the seat obeys m a = -k stroke - c_p v_rel - F (semi-implicit Euler)."""
    tb = Testbed.from_config(default_config["testbed"])
    n = 3000
    base = _base(n, amplitude=0.02)
    fwd = _inverse_net(seed=5)  # any 4-input network: the passive lower level does not use it
    res = simulate_rig(tb, RIG, _smc(), _law(), fwd, _inverse_net(), 20, [base], lower="passive",
                       initial_temperature_C=25.0, passive_current_A=0.4)  # fmt: skip
    x, v = res["stroke"][0], res["piston_v"][0]
    out = np.empty((n, 6))
    tk.simulate_batch(np.array([0, n]), base.time_s, x, v, np.full(n, 0.4), tb.kernel_vector()[None, :],
                      np.array([25.0]), out)  # fmt: skip
    np.testing.assert_allclose(res["force"][0], out[:, 1], rtol=1e-12, atol=1e-9)
    m, k, c = RIG.mass_kg, RIG.stiffness_N_m, RIG.parasitic_damping_Ns_m
    np.testing.assert_allclose(res["a_s"][0], (-k * x - c * v - res["force"][0]) / m, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res["v_s"][0][1:], res["v_s"][0][:-1] + DT * res["a_s"][0][:-1], rtol=1e-12, atol=1e-15)
    assert np.all(res["current_cmd"][0] == 0.4) and np.abs(v).max() > 0.01


def _reference_rig(tb, fwd, inv, base, lower, noise, offset, wf_Hz=100.0, i_passive=0.3, T0=25.0, lag_s=0.0,
                   daq=None):  # fmt: skip
    """The rig's closed loop of one run, step by step in Python (networks by predict_sample).

    The networks' memories (their last output, the last current) change once per model period (N steps);
    the band is the forward network run on its own output at 0 A and 1 A; with ``daq`` the models see
    the encoder-quantised displacement and the filtered velocity of the DAQ, sampled every ``daq_every`` steps.
    """
    law, smc = _law(), _smc()
    N = 20
    p = tb.kernel_vector()
    m, k, c = RIG.mass_kg, RIG.stiffness_N_m, RIG.parasitic_damping_Ns_m
    Ao, Bo = zoh_matrices(law.plant, DT)
    L = observer_gain(law, 2.0).gain
    wf = 2 * np.pi * wf_Hz
    n = base.time_s.size
    x_s, v_s = base.displacement_m[0], base.velocity_m_s[0]
    i_cmd = i_passive if lower == "passive" else 0.0
    s = tk.initial_state(p, 0.0, 0.0, i_cmd, T0)
    q = s[2]
    mem = {"f": q, "i": i_cmd, "lo": q, "hi": q}  # the networks' memories over one model period
    F_hat, lo_run, hi_run = q, q, q
    if daq is not None:
        step, every, (b, a) = daq["step_m"], daq["every"], daq["filter"]
        zi, xq, vm_new = signal.lfilter_zi(b, a) * 0.0, 0.0, 0.0
    xo = np.array([-q / law.plant.a, 0.0])
    smc_state, law_state = smc.initial_state(), None
    rf = drf = f_lag = 0.0
    sat = False
    rows = []

    def fwd_at(i, xx, vv, fp):
        return fwd.predict_sample(np.array([i, xx, vv, fp]))

    xm = vm = 0.0
    for j in range(n):
        xb, vb, ab = base.displacement_m[j], base.velocity_m_s[j], base.acceleration_m_s2[j]
        x, v = x_s - xb, v_s - vb
        if daq is None:
            xm, vm = x, v
        elif j % every == 0 and j > 0:
            x_new = round(x / step) * step
            d, zi = signal.lfilter(b, a, [(x_new - xq) * daq["rate_Hz"]], zi=zi)
            xq, vm_new = x_new, d[0]
        if j % N == 0 and j > 0:
            mem = {"f": F_hat, "i": i_cmd, "lo": lo_run, "hi": hi_run}
        if daq is not None and j % N == 0:
            xm, vm = xq, vm_new
        ym = q + offset + noise[j]
        smc_state, so = smc.step(smc_state, x_s, v_s, xb, vb, ab)
        if daq is None or j % N == 0:
            lo_run, hi_run = fwd_at(0.0, xm, vm, mem["lo"]), fwd_at(1.0, xm, vm, mem["hi"])
        band = (min(lo_run, hi_run), max(lo_run, hi_run))  # one band: projection, shaping and saturation
        f_band = min(max(so.force, band[0]), band[1])
        gain = 1 - math.exp(-DT / lag_s) if lag_s else 1.0
        f_lag = f_band if law_state is None else f_lag + gain * (f_band - f_lag)
        f_des = min(max(f_lag, band[0]), band[1])
        if law_state is None:
            rf, law_state = f_des, law.initial_state(f_des, ym)
        ddrf = wf * wf * (f_des - rf) - 2 * wf * drf
        u = f_des
        if lower == "cascade":
            law_state, lo = law.step(law_state, f_des, drf, ddrf, xo[0], xo[1], ym, sat)
            u = lo.u
        if lower == "passive":
            i_cmd, sat = i_passive, False
        elif u <= band[0] or u >= band[1]:
            i_cmd, sat = (0.0, 1.0)[int(np.argmin([abs(u - lo_run), abs(u - hi_run)]))], True
        else:
            raw = inv.predict_sample(np.array([xm, vm, u, mem["i"]]))
            i_cmd = min(max(raw, 0.0), 1.0)
            sat = i_cmd != raw
        F_hat = fwd_at(i_cmd, xm, vm, mem["f"])
        a_s = (-k * (x_s - xb) - c * (v_s - vb) - q) / m
        rows.append((f_des, q, i_cmd, a_s, xo[0]))
        xo = Ao @ xo + Bo * F_hat + L * (ym - law.plant.c * xo[0])
        rf, drf = rf + DT * drf, drf + DT * ddrf
        if j + 1 < n:
            v_s += DT * a_s
            x_s += DT * v_s
            tk.advance_sample(p, s, x, v, x_s - base.displacement_m[j + 1], v_s - base.velocity_m_s[j + 1], i_cmd, DT)
            q = s[2]
    return np.array(rows).T


@pytest.mark.parametrize(
    ("lower", "lag_s", "sensors"),
    [("olc_im", 0.0, "ideal"), ("cascade", 0.0, "ideal"), ("cascade", 0.005, "ideal"), ("olc_im", 0.0, "measured"),
     ("cascade", 0.005, "measured")],
)  # fmt: skip
def test_rig_kernel_equals_a_per_step_python_loop(default_config, random_frame, random_net, lower, lag_s, sensors):
    tb = Testbed.from_config(default_config["testbed"])
    fwd, inv = random_net(random_frame(), q=5, seed=3), _inverse_net()
    n = 400
    base = _base(n, seed=1, amplitude=0.03)
    noise = 5.0 * np.random.default_rng(2).standard_normal(n)
    daq = DaqChain.from_sensors(tb.sensors, measured=True) if sensors == "measured" else None
    res = simulate_rig(tb, RIG, _smc(), _law(), fwd, inv, 20, [base], lower=lower, initial_temperature_C=25.0,
                       force_noise_N=noise[None, :], force_offset_N=3.0, desired_lag_s=lag_s, sensors=daq)  # fmt: skip
    spec = None
    if daq is not None:
        spec = {"step_m": daq.resolution_m, "every": round(1.0 / (DT * daq.rate_Hz)), "filter": (daq.b, daq.a),
                "rate_Hz": daq.rate_Hz}  # fmt: skip
    ref = _reference_rig(tb, fwd, inv, base, lower, noise, 3.0, lag_s=lag_s, daq=spec)
    for row, name in enumerate(("f_des", "force", "current_cmd", "a_s", "x1_hat")):
        np.testing.assert_allclose(res[name][0], ref[row], rtol=1e-8, atol=1e-8 * (np.abs(ref[row]).max() + 1e-12),
                                   err_msg=name)  # fmt: skip


def _t(road_values, max_e, mse):
    return pd.DataFrame({"road": road_values, "max_error_kN": max_e, "mse_kN2": mse})


def test_the_seat_claims_of_the_spec_follow_the_tables(tmp_path):
    """The Section 5 rows of resources/claims.csv, evaluated on made-up Tables 3-6 and comfort table."""
    roads = ["sine", "random"]
    made = {"table3": _t(roads, [0.1, 0.1], [1e-3, 1e-3]), "table4": _t(roads, [0.2, 0.2], [2e-3, 2e-3]),
            "table5": _t(roads, [0.1, 0.3], [1.2e-3, 1.3e-3]), "table6": _t(roads, [0.3, 0.2], [4e-3, 5e-3]),
            "ride_comfort": pd.DataFrame({"condition": "hot", "road": "bump30",
                                          "controller": ["passive", "olc_im", "cascade", "passive_best"],
                                          "wk_rms_accel_m_s2": [1.0, 1.2, 0.8, 0.85]})}  # fmt: skip
    for name, frame in made.items():
        frame.to_csv(tmp_path / f"{name}.csv", index=False)
    spec = read_claims_spec(Path(__file__).resolve().parents[1] / "resources" / "claims.csv")
    c = evaluate_claims(spec[spec["id"].str.startswith("seat_")], tmp_path).set_index("id")
    assert c["verdict"].tolist() == ["holds", "holds", "does not hold", "holds", "holds", "holds", "holds", "holds",
                                     "holds", "holds"]  # fmt: skip
    assert c.loc["seat_7_best_passive", "evidence"] == f"{tmp_path}/ride_comfort.csv (0.8 < 0.85)"
    assert c.loc["seat_3", "evidence"].endswith("(sine: 0.1 < 0.3; random: 0.3 < 0.2; holds on 1 of 2 rows)")
    assert c.loc["seat_5", "evidence"].startswith(f"{tmp_path}/table6.csv, {tmp_path}/table4.csv (")
    assert c.loc["seat_7", "evidence"] == f"{tmp_path}/ride_comfort.csv (0.8 < 1)"


@pytest.mark.parametrize("lower", ["olc_im", "cascade"])
def test_one_band_limits_the_demand_and_gives_the_edge_currents(default_config, random_frame, random_net, lower):
    """One band for every lower level: the demand is limited to the forward network's forces at 0 A and 1 A,
    and a demand at or beyond an edge of that same band gets exactly that edge's current (0 A at the 0 A
    edge: no bias left for a lower level without an integrator to remove)."""
    tb = Testbed.from_config(default_config["testbed"])
    fwd, inv = random_net(random_frame(), q=5, seed=3), _inverse_net()
    n = 3000
    base = _base(n, seed=4, amplitude=0.03)
    daq = DaqChain.from_sensors(tb.sensors, measured=True)
    res = simulate_rig(tb, RIG, _smc(), _law(), fwd, inv, 20, [base], lower=lower, initial_temperature_C=25.0,
                       sensors=daq)  # fmt: skip
    lo, hi, u, i, f_des = (res[k][0] for k in ("band_lo", "band_hi", "u", "current_cmd", "f_des"))
    low_edge, high_edge = np.minimum(lo, hi), np.maximum(lo, hi)
    assert np.all((f_des >= low_edge) & (f_des <= high_edge))
    below, above = u <= low_edge, u >= high_edge
    assert below.sum() > 20 and above.sum() > 20, "the run must reach both edges of the band"
    np.testing.assert_array_equal(i[below], np.where(lo <= hi, 0.0, 1.0)[below])
    np.testing.assert_array_equal(i[above], np.where(hi >= lo, 1.0, 0.0)[above])
    inside = ~(below | above)
    assert np.all((i[inside] >= 0.0) & (i[inside] <= 1.0))


def test_the_passive_baselines_follow_their_stated_criteria():
    rows = []
    wk = {("room", "sine"): [2.3, 2.0, 2.1], ("room", "bump30"): [0.8, 1.5, 1.6],
          ("hot", "sine"): [2.8, 2.1, 2.0], ("hot", "bump30"): [0.6, 1.2, 1.5]}  # fmt: skip
    for (condition, road), values in wk.items():
        for i, v in zip((0.0, 0.5, 1.0), values, strict=True):
            rows.append({"condition": condition, "road": road, "current_A": i, "wk_rms_accel_m_s2": v})
    sweep = pd.DataFrame(rows)
    room, out = passive_choice(sweep, "room_mean_wk_rms")
    assert room.fixed_A == 0.0  # room means 1.55, 1.75, 1.85
    assert room.best_A == {("room", "sine"): 0.5, ("room", "bump30"): 0.0, ("hot", "sine"): 1.0, ("hot", "bump30"): 0.0}
    assert out["fixed_setting"].sum() == 4 and out["best_for_road"].sum() == 4
    both, _ = passive_choice(sweep, "mean_wk_rms")
    assert both.fixed_A == 0.0  # means over both temperatures 1.625, 1.7, 1.8
    with pytest.raises(ValueError, match=r"seat\.passive\.fixed_criterion must be one of"):
        passive_choice(sweep, "best_looking")


def test_the_tracking_error_is_reported_against_every_demand_and_the_headline_names_one():
    n, t = 200, np.arange(200) * 1e-3
    force = np.zeros((1, n))
    signals = {"f_smc": np.full((1, n), 3000.0), "f_proj": np.full((1, n), 2000.0), "f_des": np.full((1, n), 1000.0),
               "force": force, "a_s": np.zeros((1, n)), "stroke": np.zeros((1, n)), "piston_v": np.zeros((1, n)),
               "temperature": np.full((1, n), 25.0)}  # fmt: skip
    resp = RigResponse(t, signals, np.zeros((1, n)), np.zeros((1, n)))
    for headline, want in (("raw", 3.0), ("projected", 2.0), ("shaped", 1.0)):
        (row,) = run_measures(resp, 0.05, headline)
        assert (row["max_error_raw_kN"], row["max_error_projected_kN"], row["max_error_shaped_kN"]) == (3.0, 2.0, 1.0)
        assert row["max_error_kN"] == want and row["mse_kN2"] == want * want
