"""Inverse network (Section 3.1): training data from the forward network, free run, force tracking."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.features import FORWARD_INPUTS, free_run
from mrcascade.identification.forward import identify_forward
from mrcascade.identification.free_run_training import simulate
from mrcascade.identification.inverse import (
    INVERSE_INPUTS,
    forward_force,
    identification_errors,
    identify_inverse,
    inverse_dataset,
    inverse_errors,
    inverse_free_run,
    random_current_profile,
    sample_time_s,
)
from mrcascade.identification.inverse_tracking import track_force, tracking_errors
from mrcascade.identification.scaling import MinMaxScaler
from mrcascade.metrics import nrmse, rms
from mrcascade.protocol import sine_amplitude_m
from mrcascade.settings import ForwardTraining, InverseNetwork, from_mapping
from mrcascade.signals import sine_stroke
from mrcascade.testbed.rig import Testbed

FORWARD_CFG = from_mapping(ForwardTraining, {
    "decimate": 5, "train_fraction": 0.75, "validation_fraction": 0.2, "split_blocks": 2,
    "forward": {"n_hidden": 12, "seed": 1, "one_step": {"max_epochs": 100, "max_fail": 6},
                "free_run": {"max_epochs": 15, "max_fail": 1000}},
})  # fmt: skip
INVERSE = {
    "n_hidden": 12, "seed": 2, "profile_seed": 4, "levels_A": [0.0, 1.0], "hold_s": [0.02, 0.1],
    "one_step": {"max_epochs": 100, "max_fail": 6}, "free_run": {"max_epochs": 30, "max_fail": 1000000},
}  # fmt: skip
INVERSE_CFG = from_mapping(InverseNetwork, INVERSE)


# --------------------------------------------------------------------------- synthetic data and networks


def motion_frame(n_tests: int = 3, n: int = 150, seed: int = 0) -> pd.DataFrame:
    """Sinusoidal piston motion at 200 Hz, tests of different lengths, random forces."""
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n_tests):
        t = np.arange(n + 17 * k) * 5e-3
        w = 2 * np.pi * (0.4 + 0.5 * k)
        frames.append(pd.DataFrame({
            "test_id": f"t{k}", "time_s": t, "displacement_m": 0.05 * np.sin(w * t),
            "velocity_m_s": 0.05 * w * np.cos(w * t), "current_cmd_A": rng.uniform(0, 1) + 0 * t,
            "force_N": rng.normal(0, 800, len(t)),
        }))  # fmt: skip
    return pd.concat(frames, ignore_index=True)


def random_net(names, lower, upper, out_range, q: int = 5, seed: int = 1, output_name: str = "y") -> BPNetwork:
    rng = np.random.default_rng(seed)
    return BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.6 * rng.normal(size=q), 0.5,
        MinMaxScaler(np.array(lower, float), np.array(upper, float)), MinMaxScaler(*map(np.atleast_1d, out_range)),
        names, output_name,
    )  # fmt: skip


def random_forward_net(seed: int = 1) -> BPNetwork:
    return random_net(FORWARD_INPUTS, [0, -0.05, -0.3, -2000], [1, 0.05, 0.3, 2000], (-2000.0, 2000.0), seed=seed,
                      output_name="force_N")  # fmt: skip


def random_inverse_net(seed: int = 2) -> BPNetwork:
    # output bounds wider than [0, 1] A, so that clipping is exercised
    return random_net(INVERSE_INPUTS, [-0.05, -0.3, -2000, 0], [0.05, 0.3, 2000, 1], (-0.6, 1.6), seed=seed,
                      output_name="current_A")  # fmt: skip


def runs(a: np.ndarray) -> list[tuple[float, int]]:
    """(value, length) of every run of equal consecutive values."""
    edges = np.flatnonzero(np.diff(a) != 0) + 1
    return [(float(s[0]), len(s)) for s in np.split(a, edges)]


# --------------------------------------------------------------------------- current profile and data set


def test_random_current_profile_respects_levels_and_holds():
    dt = 5e-3
    i = random_current_profile(3000, dt, (0.2, 0.9), (0.02, 0.1), rng=7)
    assert i.shape == (3000,)
    assert i.min() >= 0.2 and i.max() <= 0.9
    assert i.min() < 0.25 and i.max() > 0.85  # levels spread over the range
    lengths = [n for _, n in runs(i)]
    assert min(lengths[:-1]) == 4 and max(lengths[:-1]) == 20  # 0.02 s and 0.1 s at 5 ms
    assert lengths[-1] <= 20
    assert 8 < np.mean(lengths[:-1]) < 16  # uniform hold: mean 12 samples
    # seed-deterministic, and a seed equals a generator of that seed
    np.testing.assert_array_equal(i, random_current_profile(3000, dt, (0.2, 0.9), (0.02, 0.1), rng=7))
    gen = random_current_profile(3000, dt, (0.2, 0.9), (0.02, 0.1), rng=np.random.default_rng(7))
    np.testing.assert_array_equal(i, gen)
    assert not np.array_equal(i, random_current_profile(3000, dt, (0.2, 0.9), (0.02, 0.1), rng=8))
    fixed = random_current_profile(100, dt, (0.0, 1.0), (0.05, 0.05), rng=1)
    assert [n for _, n in runs(fixed)] == [10] * 10
    with pytest.raises(ValueError, match="hold times must be positive"):
        random_current_profile(10, dt, (0.0, 1.0), (0.0, 0.1), rng=1)
    with pytest.raises(ValueError, match="levels_A"):
        random_current_profile(10, dt, (1.0, 0.0), (0.02, 0.1), rng=1)


def test_inverse_dataset_is_the_forward_free_run_under_the_profile():
    frame = motion_frame()
    fwd = random_forward_net()
    assert sample_time_s(frame) == pytest.approx(5e-3)
    ds = inverse_dataset(fwd, frame, (0.1, 0.8), (0.02, 0.05), seed=(3, 0))
    assert len(ds) == len(frame) and ds.current_A.min() >= 0.1 and ds.current_A.max() <= 0.8
    np.testing.assert_array_equal(ds.force_N, free_run(fwd, frame.assign(current_cmd_A=ds.current_A)))
    np.testing.assert_array_equal(ds.force_N, forward_force(fwd, frame, ds.current_A))
    # one profile per test, each starting with a fresh hold
    again = inverse_dataset(fwd, frame, (0.1, 0.8), (0.02, 0.05), seed=(3, 0))
    np.testing.assert_array_equal(ds.current_A, again.current_A)
    other = inverse_dataset(fwd, frame, (0.1, 0.8), (0.02, 0.05), seed=(3, 1))
    assert not np.array_equal(ds.current_A, other.current_A)

    X = ds.features()
    starts = ds.offsets[:-1]
    np.testing.assert_array_equal(X[:, :3], np.column_stack([ds.displacement_m, ds.velocity_m_s, ds.force_N]))
    np.testing.assert_array_equal(X[starts, 3], ds.current_A[starts])  # first sample repeats itself
    inner = np.setdiff1d(np.arange(len(ds)), starts)
    np.testing.assert_array_equal(X[inner, 3], ds.current_A[inner - 1])

    traj = ds.trajectories()
    assert traj.U.shape == (int(np.diff(ds.offsets).max()), 3, 3)
    np.testing.assert_array_equal(traj.flat(traj.y), ds.current_A)
    np.testing.assert_array_equal(traj.flat(traj.U), X[:, :3])
    np.testing.assert_array_equal(traj.y0, ds.current_A[starts])
    pd.testing.assert_frame_equal(ds.frame()[["test_id", "time_s"]], frame[["test_id", "time_s"]])


# --------------------------------------------------------------------------- compiled loops against Python loops


def test_inverse_free_run_matches_a_python_loop_with_clipping():
    frame = motion_frame(seed=4)
    inv = random_inverse_net(seed=10)
    x, v, F = (frame[c].to_numpy() for c in ("displacement_m", "velocity_m_s", "force_N"))
    ids = frame["test_id"].to_numpy()
    i0 = np.array([-0.3, 0.5, 1.4])  # out-of-range starts are clipped too
    lo, hi = 0.1, 0.9
    got = inverse_free_run(inv, x, v, F, ids, i0, (lo, hi))

    ref = np.empty(len(frame))
    for j, idx in enumerate(frame.groupby("test_id", sort=False).indices.values()):
        prev = min(max(i0[j], lo), hi)
        for k in idx:
            prev = min(max(inv.predict(np.array([[x[k], v[k], F[k], prev]]))[0], lo), hi)
            ref[k] = prev
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    assert np.mean(got == lo) > 0.05 and np.mean(got == hi) > 0.05  # both bounds are hit
    assert np.mean((got > lo) & (got < hi)) > 0.2

    # without clipping the loop is the free-run simulator the inverse is trained with
    ds = inverse_dataset(random_forward_net(), frame, seed=5)
    wide = inverse_free_run(inv, ds.displacement_m, ds.velocity_m_s, ds.force_N, ds.test_id,
                            ds.current_A[ds.offsets[:-1]], (-1e9, 1e9))  # fmt: skip
    traj = ds.trajectories()
    np.testing.assert_allclose(wide, inv.output_scaler.inverse(traj.flat(simulate(inv, traj))), atol=1e-9)


def test_track_force_matches_a_python_loop():
    frame = motion_frame(seed=6)
    fwd, inv = random_forward_net(seed=3), random_inverse_net(seed=3)
    desired = 900.0 * np.sin(np.arange(len(frame)) * 0.05)
    lo, hi = 0.0, 1.0
    res = track_force(fwd, inv, frame, desired, (lo, hi))

    x, v = frame["displacement_m"].to_numpy(), frame["velocity_m_s"].to_numpy()
    grid = np.linspace(lo, hi, 101)
    cur, force, first = np.empty(len(frame)), np.empty(len(frame)), []
    for idx in frame.groupby("test_id", sort=False).indices.values():
        a = idx[0]
        pred0 = [fwd.predict(np.array([[g, x[a], v[a], desired[a]]]))[0] for g in grid]
        i_prev = grid[int(np.argmin(np.abs(np.array(pred0) - desired[a])))]
        first.append(i_prev)
        F_prev = desired[a]
        for k in idx:
            i_prev = min(max(inv.predict(np.array([[x[k], v[k], desired[k], i_prev]]))[0], lo), hi)
            F_prev = fwd.predict(np.array([[i_prev, x[k], v[k], F_prev]]))[0]
            cur[k], force[k] = i_prev, F_prev
    np.testing.assert_allclose(res.current0_A, first, atol=1e-12)
    np.testing.assert_allclose(res.current_A, cur, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.force_N, force, rtol=1e-10, atol=1e-7)
    np.testing.assert_array_equal(res.desired_N, desired)
    np.testing.assert_array_equal(res.time_s, frame["time_s"])
    assert np.mean(res.current_A == hi) > 0.05 and np.mean(res.current_A == lo) > 0.05  # clipping is active

    # the current alone is the inverse's free run; an explicit i(-1) overrides the rule
    np.testing.assert_allclose(
        res.current_A, inverse_free_run(inv, x, v, desired, frame["test_id"], res.current0_A, (lo, hi)), atol=1e-12
    )
    given = track_force(fwd, inv, frame, desired, (lo, hi), current0_A=0.3)
    np.testing.assert_array_equal(given.current0_A, [0.3, 0.3, 0.3])

    table = tracking_errors(res)
    assert list(table["test_id"]) == ["t0", "t1", "t2", "all"]
    t1 = (frame["test_id"] == "t1").to_numpy()
    assert table.loc[1, "nrmse"] == pytest.approx(nrmse(force[t1], desired[t1]))
    assert table.loc[1, "max_error_kN"] == pytest.approx(np.max(np.abs(force[t1] - desired[t1])) * 1e-3)
    assert table.loc[3, "mse_kN2"] == pytest.approx(np.mean((force - desired) ** 2) * 1e-6)


# --------------------------------------------------------------------------- identification on testbed data


@pytest.fixture(scope="module")
def forward(default_config):
    """Forward network identified on testbed sinusoids (2 frequencies, 5 currents, 2 cycles each)."""
    tb = Testbed.from_config(default_config["testbed"])
    exc = [sine_stroke(f"sine_f{f}_i{i}", f, sine_amplitude_m(f, v, None), i, 2, 1000.0, ramp_cycles=1.0)
           for f, v in ((0.38, 0.131), (1.66, 0.524)) for i in (0.0, 0.25, 0.5, 0.75, 1.0)]  # fmt: skip
    return identify_forward(tb.run(exc, "room", seed=3), FORWARD_CFG)


@pytest.fixture(scope="module")
def segments(forward):
    return tuple(forward.split.segments(forward.data, part) for part in ("train", "validation", "test"))


@pytest.fixture(scope="module")
def inverse(forward, segments):
    return identify_inverse(forward.network, *segments, INVERSE_CFG, profile_seed=4)


def test_identification_result_holds_networks_and_data(inverse, segments):
    assert inverse.network is inverse.free_run.network
    assert inverse.network.input_names == INVERSE_INPUTS and inverse.network.output_name == "current_A"
    assert inverse.network.n_hidden == 12
    assert len(inverse.train) == len(segments[0]) and len(inverse.validation) == len(segments[1])
    assert len(inverse.test) == len(segments[2])
    assert inverse.current_range_A == (0.0, 1.0)
    err = identification_errors(inverse)
    assert len(err) == 12 and (err["current_rmse_A"] > 0).all()
    assert (err["current_max_error_A"] >= err["current_rmse_A"]).all()


def test_inverse_inverts_the_forward_network_on_held_out_data(forward, segments, inverse):
    fwd = forward.network
    # held-out segments with a current profile neither training nor early stopping has seen
    fresh = inverse_dataset(fwd, segments[2], (0.0, 1.0), (0.02, 0.1), seed=(123, 9))
    err = inverse_errors(inverse.network, fresh).set_index("mode")
    one_step_net = inverse_errors(inverse.one_step.network, fresh).set_index("mode")
    rmse_fr = err.loc["free-run", "current_rmse_A"]
    baseline_i = rms(fresh.current_A - 0.5)  # constant mid-range current
    # measured: free-run current RMSE 0.154 A (one-step-trained network: 0.233 A), baseline 0.285 A;
    # most of the error is where the piston is nearly at rest and the force hardly depends on the current
    assert rmse_fr < 0.17
    assert rmse_fr < 0.6 * baseline_i
    assert rmse_fr < one_step_net.loc["free-run", "current_rmse_A"]

    # track the force the forward network produced with the known current
    res = track_force(fwd, inverse.network, fresh.frame(), fresh.force_N, (0.0, 1.0))
    track = tracking_errors(res).set_index("test_id").loc["all", "nrmse"]
    mid = nrmse(forward_force(fwd, fresh.frame(), np.full(len(fresh), 0.5)), fresh.force_N)
    # measured: force NRMSE 0.255 through the inverse (early-stopped on validation segments at epoch 9 of
    # 15), 0.411 with a constant 0.5 A
    assert track < 0.3
    assert track < 0.7 * mid


def test_identification_is_deterministic(forward, segments):
    cfg = from_mapping(InverseNetwork, {**INVERSE, "n_hidden": 4, "one_step": {"max_epochs": 8, "max_fail": 6},
                                        "free_run": {"max_epochs": 3, "max_fail": 1000}})  # fmt: skip
    a = identify_inverse(forward.network, *segments, cfg, profile_seed=11)
    b = identify_inverse(forward.network, *segments, cfg, profile_seed=11)
    np.testing.assert_array_equal(a.train.current_A, b.train.current_A)
    np.testing.assert_array_equal(a.one_step.network.parameter_vector(), b.one_step.network.parameter_vector())
    np.testing.assert_array_equal(a.network.parameter_vector(), b.network.parameter_vector())
    assert not np.array_equal(a.train.current_A[: len(a.test)], a.test.current_A)  # independent streams
    c = identify_inverse(forward.network, *segments, cfg, profile_seed=12)
    assert not np.array_equal(a.train.current_A, c.train.current_A)
