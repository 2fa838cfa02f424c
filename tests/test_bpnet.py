"""BP network of Section 2.2: scaling, Jacobian, Levenberg-Marquardt training, persistence."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import torch

from mrcascade.identification.bpnet import BPNetwork, normalised_mse
from mrcascade.identification.lm import LMSettings, StopReason
from mrcascade.identification.scaling import MinMaxScaler
from mrcascade.identification.training import initial_parameters, network_output, output_jacobian, train_adam, train_lm
from mrcascade.metrics import mse

LOWER = np.array([-1.0, 0.0, -2.0, -500.0])
UPPER = np.array([1.0, 3.0, 2.0, 500.0])
NAMES = ("current", "displacement", "velocity", "force_prev")


def random_network(rng: np.random.Generator, m: int, q: int, weight_sd: float = 2.0) -> BPNetwork:
    """An m-q-1 network with random weights, inputs scaled on the box [LOWER, UPPER] (m = 4) or [0, 1]."""
    lo, hi = (LOWER, UPPER) if m == 4 else (np.zeros(m), np.ones(m))
    return BPNetwork(
        W1=rng.normal(0.0, weight_sd, (q, m)), b1=rng.normal(0.0, 1.0, q), w2=rng.normal(0.0, 1.0, q), b2=0.1,
        input_scaler=MinMaxScaler(lo, hi), output_scaler=MinMaxScaler([-1000.0], [1000.0]),
        input_names=NAMES[:m] if m == 4 else tuple(f"u{k}" for k in range(m)), output_name="force",
    )  # fmt: skip


@pytest.fixture(scope="module")
def teacher_problem():
    """A 4-6-1 teacher (seed 10), 400 training and 2000 test inputs uniform in the box, noise-free targets."""
    rng = np.random.default_rng(10)
    teacher = random_network(rng, 4, 6)
    X = rng.uniform(LOWER, UPPER, (400, 4))
    X_test = rng.uniform(LOWER, UPPER, (2000, 4))
    return teacher, X, teacher.predict(X), X_test, teacher.predict(X_test), rng


# The student seed is fixed: exact recovery of a 4-6-1 teacher by a 4-6-1 student depends on the start.
# On this teacher, 6 of 24 seeds (100..123) reach a normalised MSE below 1e-20; the others stall in local
# minima at 1e-8..1e-5, as MINPACK's LM (scipy.optimize.least_squares) does from the same starts.
STUDENT_SEED = 109


# --------------------------------------------------------------------------- scaler


def test_scaler_round_trip_and_unit_interval():
    rng = np.random.default_rng(0)
    X = rng.uniform(LOWER, UPPER, (200, 4))
    s = MinMaxScaler.fit(X)
    Z = s.transform(X)
    assert Z.min(axis=0) == pytest.approx(np.zeros(4), abs=0) and Z.max(axis=0) == pytest.approx(np.ones(4))
    np.testing.assert_allclose(s.inverse(Z), X, rtol=1e-12, atol=1e-12 * np.abs(X).max())
    back = MinMaxScaler.from_dict(json.loads(json.dumps(s.to_dict())))
    assert np.array_equal(back.lower, s.lower) and np.array_equal(back.upper, s.upper)
    y = X[:, 0]  # a 1-D series is one column and keeps its shape
    assert MinMaxScaler.fit(y).transform(y).shape == (200,)


def test_scaler_rejects_constant_and_nan_columns_by_index():
    X = np.random.default_rng(0).normal(size=(10, 4))
    X[:, 2] = 3.0
    with pytest.raises(ValueError, match=r"column 2 .*constant"):
        MinMaxScaler.fit(X)
    with pytest.raises(ValueError, match=r"column 2 \('velocity'\)"):
        MinMaxScaler.fit(X, NAMES)
    X[4, 1] = np.nan
    with pytest.raises(ValueError, match="column 1 contains NaN"):
        MinMaxScaler.fit(X)


# --------------------------------------------------------------------------- network


def test_parameter_vector_layout_and_count():
    net = random_network(np.random.default_rng(1), 4, 12)
    theta = net.parameter_vector()
    assert net.n_inputs == 4 and net.n_hidden == 12 and net.n_parameters == theta.size == 73
    np.testing.assert_array_equal(theta[:48], net.W1.ravel())
    assert theta[-1] == net.b2
    same = net.with_parameters(theta)
    assert np.array_equal(same.parameter_vector(), theta) and same.input_names == NAMES


def test_predict_matches_torch_forward_pass():
    net = random_network(np.random.default_rng(2), 4, 12)
    X = np.random.default_rng(3).uniform(LOWER, UPPER, (500, 4))
    model = torch.nn.Sequential(torch.nn.Linear(4, 12), torch.nn.Tanh(), torch.nn.Linear(12, 1)).double()
    with torch.no_grad():
        model[0].weight.copy_(torch.tensor(net.W1))
        model[0].bias.copy_(torch.tensor(net.b1))
        model[2].weight.copy_(torch.tensor(net.w2[None, :]))
        model[2].bias.fill_(net.b2)
        yn = model(torch.tensor(net.input_scaler.transform(X))).numpy()[:, 0]
    y = net.predict(X)
    assert y.shape == (500,)
    np.testing.assert_allclose(y, net.output_scaler.inverse(yn), rtol=1e-13, atol=1e-10)
    np.testing.assert_allclose([net.predict_sample(x) for x in X[:50]], y[:50], rtol=1e-12, atol=1e-9)


def test_analytic_jacobian_equals_autograd():
    gen = torch.Generator().manual_seed(0)
    m, q = 3, 5
    theta = torch.randn(q * (m + 2) + 1, generator=gen, dtype=torch.float64)
    Xn = torch.rand((40, m), generator=gen, dtype=torch.float64)
    J = output_jacobian(theta, Xn, n_inputs=m, n_hidden=q)
    J_ad = torch.autograd.functional.jacobian(lambda t: network_output(t, Xn, n_inputs=m, n_hidden=q), theta)
    assert J.shape == J_ad.shape == (40, 26)
    torch.testing.assert_close(J, J_ad, rtol=0, atol=1e-10)


# --------------------------------------------------------------------------- training


def test_lm_recovers_a_teacher_network(teacher_problem):
    _, X, y, X_test, y_test, _ = teacher_problem
    res = train_lm(X, y, n_hidden=6, seed=STUDENT_SEED, settings=LMSettings(), input_names=NAMES, output_name="force")
    # measured: 45 epochs, stop on min_grad, train 1.8e-18, test 3.8e-18 (normalised MSE)
    assert res.stop_reason is StopReason.MIN_GRAD and res.epochs < 200
    assert res.train_mse < 1e-14
    assert normalised_mse(res.network, X_test, y_test) < 1e-12
    assert res.history.train_mse.shape == res.history.mu.shape == (res.epochs + 1,)
    assert np.all(np.diff(res.history.train_mse) < 0)  # only loss-decreasing steps are accepted
    # with min_grad = 0 LM goes on to rounding level (measured 5.1e-33 after 52 epochs) and stops on mu_max
    deep = train_lm(X, y, n_hidden=6, seed=STUDENT_SEED, settings=LMSettings(min_grad=0.0))
    assert deep.stop_reason is StopReason.MU_MAX and deep.train_mse < 1e-28


def test_lm_with_output_noise_reaches_the_noise_floor(teacher_problem):
    _, X, y, X_test, y_test, rng = teacher_problem
    sigma = 1e-3 * np.ptp(y)
    y_noisy = y + rng.normal(0.0, sigma, y.shape)
    y_test_noisy = y_test + rng.normal(0.0, sigma, y_test.shape)
    res = train_lm(X, y_noisy, n_hidden=6, seed=STUDENT_SEED)
    # measured: test MSE / sigma^2 = 1.14 (expected about 1 + p/n = 1.09), train MSE / sigma^2 = 0.85
    ratio = mse(res.network.predict(X_test), y_test_noisy) / sigma**2
    assert 0.5 < ratio < 2.0
    assert mse(res.network.predict(X_test), y_test) < 0.5 * sigma**2  # closer to the teacher than the noise


def test_lm_beats_adam_at_equal_epochs(teacher_problem):
    _, X, y, _, _, _ = teacher_problem
    epochs = 50
    lm = train_lm(X, y, n_hidden=6, seed=STUDENT_SEED, settings=LMSettings(max_epochs=epochs, min_grad=0.0))
    adam = train_adam(X, y, n_hidden=6, seed=STUDENT_SEED, lr=1e-2, epochs=epochs)
    # measured after 50 epochs (normalised MSE): LM 5.7e-33; Adam 8.6e-3 (lr 1e-2; best of lr in 1e-3..1e-1: 3.3e-3)
    assert lm.epochs == adam.epochs == epochs
    assert adam.history.train_mse[0] == lm.history.train_mse[0]  # same initial network
    assert lm.train_mse < 1e-6 * adam.train_mse
    assert adam.stop_reason is StopReason.MAX_EPOCHS and np.all(np.isnan(adam.history.mu))


def test_training_is_deterministic_and_leaves_torch_state_alone(teacher_problem):
    _, X, y, _, _, _ = teacher_problem
    threads, det = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    settings = LMSettings(max_epochs=20)
    a = train_lm(X, y, n_hidden=6, seed=7, settings=settings).network.parameter_vector()
    b = train_lm(X, y, n_hidden=6, seed=7, settings=settings).network.parameter_vector()
    c = train_lm(X, y, n_hidden=6, seed=8, settings=settings).network.parameter_vector()
    assert a.tobytes() == b.tobytes()
    assert not np.allclose(a, c)
    assert np.array_equal(initial_parameters(4, 6, 7), initial_parameters(4, 6, 7))
    assert torch.get_num_threads() == threads and torch.are_deterministic_algorithms_enabled() == det


def test_validation_early_stop_keeps_the_best_validation_network():
    rng = np.random.default_rng(3)

    def f(X):
        return np.sin(3.0 * X[:, 0]) + X[:, 1] ** 2

    X, X_val = rng.uniform(-1.0, 1.0, (20, 2)), rng.uniform(-1.0, 1.0, (50, 2))
    y, y_val = f(X) + rng.normal(0.0, 0.3, 20), f(X_val) + rng.normal(0.0, 0.3, 50)
    settings = LMSettings(max_fail=6)
    res = train_lm(X, y, n_hidden=15, seed=0, settings=settings, X_val=X_val, y_val=y_val)  # 91 parameters, 20 points
    # measured: best validation at epoch 2 (normalised MSE 0.042), stop at epoch 8
    assert "validation" in res.stop_reason
    best = np.min(res.history.val_mse)
    assert res.val_mse == pytest.approx(best, rel=1e-15)
    assert normalised_mse(res.network, X_val, y_val) == pytest.approx(best, rel=1e-15)
    assert res.history.val_mse[res.best_epoch] == best and res.epochs == res.best_epoch + settings.max_fail
    assert res.train_mse == res.history.train_mse[res.best_epoch]
    assert res.history.train_mse[-1] < res.train_mse  # training went on improving the fit while overfitting


def test_settings_from_mapping():
    s = LMSettings.from_mapping({"max_epochs": 50, "mu0": 1e-2})
    assert s.max_epochs == 50 and s.mu0 == 1e-2 and s.mu_dec == 0.1 and s.mu_max == 1e10
    with pytest.raises(KeyError, match="mu_zero"):
        LMSettings.from_mapping({"mu_zero": 1.0})
    with pytest.raises(ValueError):
        LMSettings(mu_inc=0.5)


# --------------------------------------------------------------------------- persistence


@pytest.fixture
def saved(tmp_path, teacher_problem):
    _, X, y, _, _, _ = teacher_problem
    res = train_lm(X, y, n_hidden=6, seed=STUDENT_SEED, settings=LMSettings(max_epochs=10), input_names=NAMES)
    return res, res.save(tmp_path / "forward.npz"), X


def test_save_load_round_trip(saved):
    res, path, X = saved
    net = BPNetwork.load(path)
    assert np.array_equal(net.predict(X), res.network.predict(X))
    assert net.input_names == NAMES and net.output_name == "y"
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["n_hidden"] == 6 and meta["training"]["epochs"] == 10 and meta["training"]["method"] == "lm"
    before = path.read_bytes()
    net.save(path)
    assert path.read_bytes() == before  # equal weights give equal bytes
    assert not list(path.parent.glob(".*tmp-*"))


def test_corrupted_weights_are_rejected(saved):
    _, path, _ = saved
    blob = bytearray(path.read_bytes())
    blob[len(blob) // 2] ^= 0x01
    path.write_bytes(bytes(blob))
    with pytest.raises(ValueError, match=re.escape(str(path)) + ".*SHA-256"):
        BPNetwork.load(path)


def test_edited_sidecar_is_rejected(saved):
    _, path, _ = saved
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["n_hidden"] = 7
    side.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=re.escape(str(side)) + ".*n_hidden=7"):
        BPNetwork.load(path)


def test_sidecar_records_a_fingerprint_of_the_training_data(tmp_path, teacher_problem):
    import pandas as pd

    from mrcascade.identification.network_io import data_fingerprint

    _, X, y, _, _, _ = teacher_problem
    frame = pd.DataFrame(X, columns=list(NAMES)).assign(test_id="a", y=y)
    fp = data_fingerprint(frame, "teacher")
    assert fp["rows"] == len(y) and fp["columns"][-1] == "y" and len(fp["sha256"]) == 64
    changed = frame.copy()
    changed.iloc[3, 0] += 1e-12
    assert data_fingerprint(changed, "teacher")["sha256"] != fp["sha256"]
    assert data_fingerprint(frame.copy(), "teacher") == fp
    res = train_lm(X, y, n_hidden=3, seed=STUDENT_SEED, settings=LMSettings(max_epochs=2), input_names=NAMES)
    path = res.save(tmp_path / "net.npz", fp)
    assert json.loads(path.with_suffix(".json").read_text())["training"]["data"] == fp
