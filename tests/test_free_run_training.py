"""Free-run training: exact trajectory sensitivities, agreement with the free-run simulator, recovery."""

from __future__ import annotations

import numpy as np
import pytest

from mrcascade.identification.features import free_run
from mrcascade.identification.free_run_training import Trajectories, free_run_mse, simulate, train_free_run
from mrcascade.identification.lm import LMSettings


def test_simulation_agrees_with_the_free_run_simulator(random_frame, random_net):
    frame = random_frame()
    net = random_net(frame)
    traj = Trajectories.from_frame(frame)
    y_n = simulate(net, traj)
    physical = net.output_scaler.inverse(traj.flat(y_n))
    np.testing.assert_allclose(physical, free_run(net, frame), rtol=1e-10, atol=1e-8)


def test_trajectory_jacobian_equals_finite_differences(random_frame, random_net):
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


def test_free_run_training_recovers_a_recurrent_teacher(random_frame, random_net):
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
