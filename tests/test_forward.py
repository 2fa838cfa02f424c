"""Forward static network identification on testbed data: one-step LM, then free-run LM."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.forward import (
    forward_errors,
    free_run_by_test,
    hidden_layer_seed_table,
    identify_forward,
    model_data,
)
from mrcascade.protocol import sine_amplitude_m
from mrcascade.settings import ForwardTraining, from_mapping
from mrcascade.signals import sine_stroke
from mrcascade.testbed.rig import Testbed

CFG = from_mapping(ForwardTraining, {
    "decimate": 5, "train_fraction": 0.75, "validation_fraction": 0.2, "split_blocks": 2,
    "forward": {"n_hidden": 6, "seed": 1, "one_step": {"max_epochs": 100, "max_fail": 6},
                "free_run": {"max_epochs": 15, "max_fail": 1000}},
})  # fmt: skip


@pytest.fixture(scope="module")
def ident(default_config):
    tb = Testbed.from_config(default_config["testbed"])
    exc = [sine_stroke(f"sine_f{f}_i{i}", f, sine_amplitude_m(f, v, None), i, 2, 1000.0, ramp_cycles=1.0)
           for f, v in ((0.38, 0.131), (1.66, 0.524)) for i in (0.2, 0.6, 1.0)]  # fmt: skip
    return identify_forward(tb.run(exc, "room", seed=3), CFG)


def test_model_data_keeps_sine_tests_at_the_model_rate(ident):
    dt = np.diff(ident.data.test(ident.data.test_ids[0])["time_s"].to_numpy())
    np.testing.assert_allclose(dt, 5e-3, rtol=1e-9)
    assert set(ident.data.frame["kind"]) == {"sine"}


def test_free_run_training_improves_the_free_run_test_error(ident):
    err = forward_errors(ident).set_index(["network", "mode", "part"])
    one = err.loc[("one-step trained", "free-run", "test"), "nrmse"]
    refined = err.loc[("free-run trained", "free-run", "test"), "nrmse"]
    assert refined < one
    # one step ahead the measured previous force makes the error small whatever the training
    assert err.loc[("one-step trained", "one-step", "test"), "nrmse"] < 0.1
    assert len(err) == 12 and (err["mse_kN2"] >= 0).all()


def test_per_test_table_and_model_round_trip(ident, tmp_path):
    table = free_run_by_test(ident)
    assert list(table["test_id"]) == ident.data.test_ids
    assert (table["nrmse"] > 0).all() and (table["max_error_kN"] > 0).all()
    path = ident.free_run.save(tmp_path / "forward.npz")
    back = BPNetwork.load(path)
    X = np.random.default_rng(0).uniform(0, 1, size=(10, 4))
    np.testing.assert_array_equal(back.predict(X), ident.network.predict(X))


def test_predictions_hold_one_step_and_free_run_outputs(ident):
    from mrcascade.identification.forward import predictions

    pred = predictions(ident)
    assert len(pred) == len(ident.data.frame)
    np.testing.assert_array_equal(pred["force_N"], ident.data.frame["force_N"])
    assert not np.allclose(pred["one_step_N"], pred["free_run_N"])


def test_model_data_needs_sine_tests(ident):
    from mrcascade.data import DamperData

    steps = ident.data.frame.assign(kind="current_steps")
    with pytest.raises(ValueError, match="no sinusoidal tests"):
        model_data(DamperData(steps), 5)


def test_model_data_can_add_the_current_step_tests(ident):
    from mrcascade.data import DamperData

    f = ident.data.frame
    steps = f[f["test_id"] == ident.data.test_ids[0]].assign(test_id="steps_x", kind="current_steps")
    both = DamperData(pd.concat([f, steps], ignore_index=True))
    assert set(model_data(both, 1).frame["kind"]) == {"sine"}
    assert set(model_data(both, 1, ("sine", "current_steps")).frame["kind"]) == {"sine", "current_steps"}
    with pytest.raises(ValueError, match="no sinusoidal tests"):
        model_data(DamperData(steps.reset_index(drop=True)), 1, ("sine", "current_steps"))


def test_static_start_is_the_3_input_network_with_zero_feedback_weight(ident):
    from mrcascade.identification.features import forward_features
    from mrcascade.identification.forward import with_feedback_input

    f = ident.data.frame
    start = with_feedback_input(ident.static.network, forward_features(f)[ident.split.train])
    np.testing.assert_allclose(start.predict(forward_features(f)), ident.static.network.predict(
        forward_features(f, feedback=False)), rtol=1e-12, atol=1e-9)  # fmt: skip
    assert ident.free_run_start == "static"
    # the free-run LM only lowers the training loss from that start
    err = forward_errors(ident).set_index(["network", "mode", "part"])
    assert (
        err.loc[("free-run trained", "free-run", "train"), "nrmse"]
        < err.loc[("one-step trained", "free-run", "train"), "nrmse"]
    )


def _trial_rows(seed: int, q: int, validation: float, test: float) -> list[dict]:
    rows = []
    for part, free in (("validation", validation), ("test", test)):
        for network in ("one-step trained", "free-run trained"):
            for mode in ("one-step", "free-run"):
                nrmse = free if (network, mode) == ("free-run trained", "free-run") else 0.5
                rows.append({"seed": seed, "n_hidden": q, "network": network, "mode": mode, "part": part,
                             "nrmse": nrmse, "normalised_mse": 1e-5, "model_rate_Hz": 200.0})  # fmt: skip
    return rows


def test_the_hidden_layer_trial_over_seeds_counts_the_selections_and_spreads():
    # seed 1 selects q = 12, seed 2 selects q = 11, seed 3 selects q = 12 (all on validation)
    val = {1: {11: 0.05, 12: 0.04}, 2: {11: 0.03, 12: 0.06}, 3: {11: 0.09, 12: 0.02}}
    test = {1: {11: 0.5, 12: 0.1}, 2: {11: 0.01, 12: 0.2}, 3: {11: 0.5, 12: 0.3}}  # never read for the choice
    trials = pd.DataFrame([r for s in val for q in val[s] for r in _trial_rows(s, q, val[s][q], test[s][q])])
    table = hidden_layer_seed_table(trials).set_index("n_hidden")
    assert table["seeds"].tolist() == [3, 3] and table["seeds_selected"].to_dict() == {11: 1, 12: 2}
    assert table.loc[12, "nrmse_free_run_validation_mean"] == pytest.approx(0.04)
    assert table.loc[12, "nrmse_free_run_validation_std"] == pytest.approx(np.std([0.04, 0.06, 0.02], ddof=1))
    assert table.loc[11, "nrmse_free_run_test_min"] == 0.01 and table.loc[11, "nrmse_free_run_test_max"] == 0.5
