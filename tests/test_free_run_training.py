"""Free-run training: exact trajectory sensitivities, agreement with the free-run simulator, recovery."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from mrcascade.data import DamperData
from mrcascade.identification.bpnet import BPNetwork, LMSettings, MinMaxScaler
from mrcascade.identification.features import FORWARD_INPUTS, forward_features, free_run
from mrcascade.identification.free_run_training import Trajectories, free_run_mse, simulate, train_free_run


def random_frame(n_tests=3, n=120, seed=0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n_tests):
        t = np.arange(n + 10 * k) * 1e-3
        frames.append(pd.DataFrame({
            "test_id": f"t{k}", "condition": "room", "kind": "sine", "time_s": t,
            "current_cmd_A": rng.uniform(0, 1) + 0 * t, "displacement_m": 0.05 * np.sin(3 * t + k),
            "velocity_m_s": 0.15 * np.cos(3 * t + k), "force_N": rng.normal(0, 500, len(t)),
        }))  # fmt: skip
    return DamperData.from_frames(frames).frame


def random_net(frame: pd.DataFrame, q=4, seed=1) -> BPNetwork:
    rng = np.random.default_rng(seed)
    X = forward_features(frame)
    return BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.4 * rng.normal(size=q), 0.2,
        MinMaxScaler.fit(X), MinMaxScaler.fit(frame["force_N"].to_numpy()), FORWARD_INPUTS, "force_N",
    )  # fmt: skip


def test_simulation_agrees_with_the_free_run_simulator():
    frame = random_frame()
    net = random_net(frame)
    traj = Trajectories.from_frame(frame)
    y_n = simulate(net, traj)
    physical = net.output_scaler.inverse(traj.flat(y_n))
    np.testing.assert_allclose(physical, free_run(net, frame), rtol=1e-10, atol=1e-8)


def test_trajectory_jacobian_equals_finite_differences():
    frame = random_frame(n=60)
    net = random_net(frame)
    traj = Trajectories.from_frame(frame)
    theta = net.parameter_vector()
    _, J = simulate(net, traj, theta, jacobian=True)
    h = 1e-6
    for j in range(0, len(theta), 5):
        step = np.zeros_like(theta)
        step[j] = h
        fd = (simulate(net, traj, theta + step) - simulate(net, traj, theta - step)) / (2 * h)
        np.testing.assert_allclose(J[..., j][traj.mask], fd[traj.mask], rtol=1e-5, atol=1e-8)


def test_free_run_training_recovers_a_recurrent_teacher():
    frame = random_frame(n_tests=4, n=200, seed=3)
    teacher = random_net(frame, q=4, seed=5)
    # the teacher's own free-run output becomes the "measured" force
    frame = frame.assign(force_N=free_run(teacher, frame))
    traj = Trajectories.from_frame(frame)
    rng = np.random.default_rng(9)
    student = teacher.with_parameters(teacher.parameter_vector() + 0.05 * rng.normal(size=teacher.n_parameters))
    before = free_run_mse(student, traj)
    result = train_free_run(student, traj, LMSettings(max_epochs=50))
    assert before > 1e-4
    assert result.train_mse < 1e-2 * before  # measured: 4.4e-3 -> 1.1e-5 in 50 epochs
    assert result.train_mse == pytest.approx(free_run_mse(result.network, traj))
