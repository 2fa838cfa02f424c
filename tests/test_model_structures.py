"""Model structures beside the 4-12-1 network: the NARX family's free run and exact sensitivities, the GRU,
honest selection and the tables."""

from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest

from mrcascade.data import DamperData
from mrcascade.identification.features import forward_features, free_run
from mrcascade.identification.gru import GruSettings, gru_free_run, train_gru
from mrcascade.identification.learning_curve import best_candidate, learning_curve, stroke_condition
from mrcascade.identification.lm import LMSettings
from mrcascade.identification.narx import (
    NarxNetwork,
    NarxStructure,
    NarxTrajectories,
    exogenous_features,
    free_run_sensitivities,
    loss_weights,
    narx_free_run,
    narx_one_step,
    train_narx,
)
from mrcascade.identification.scaling import MinMaxScaler
from mrcascade.identification.structures import Candidate, scores, source_tests, structures_table
from mrcascade.identification.study import study_table
from mrcascade.settings import ForwardTraining, StructureSettings, from_mapping, pick


def _random_narx(frame: pd.DataFrame, st: NarxStructure, seed: int = 0) -> NarxNetwork:
    rng = np.random.default_rng(seed)
    X = exogenous_features(frame, st.exogenous_lags)
    F = frame["force_N"].to_numpy()
    lo = np.concatenate([X.min(axis=0), np.full(st.output_lags, F.min()), np.zeros(st.latent_states)])
    hi = np.concatenate([X.max(axis=0), np.full(st.output_lags, F.max()), np.ones(st.latent_states)])
    q, m, r = st.n_hidden, st.n_inputs, 1 + st.latent_states
    return NarxNetwork(st, rng.normal(size=(q, m)), rng.normal(size=q), 0.5 * rng.normal(size=(r, q)),
                       0.1 * rng.normal(size=r), MinMaxScaler(lo, hi), MinMaxScaler.fit(F))  # fmt: skip


def test_the_paper_structure_runs_as_the_paper_network(random_frame, random_net):
    frame = random_frame(3, 80, seed=2)
    net = random_net(frame, q=5)
    st = NarxStructure(1, 1, 0, 5)
    narx = NarxNetwork(st, np.asarray(net.W1), np.asarray(net.b1), np.asarray(net.w2)[None, :],
                       np.array([net.b2]), net.input_scaler, net.output_scaler)  # fmt: skip
    np.testing.assert_allclose(narx_free_run(narx, frame), free_run(net, frame), rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(narx_one_step(narx, frame), net.predict(forward_features(frame)), rtol=1e-10,
                               atol=1e-8)  # fmt: skip


@pytest.mark.parametrize("st", [NarxStructure(2, 3, 0, 4), NarxStructure(2, 1, 2, 4)], ids=lambda s: s.label)
def test_the_free_run_sensitivities_are_exact(random_frame, st):
    frame = random_frame(2, 40, seed=5)
    net = _random_narx(frame, st)
    traj = NarxTrajectories.from_frame(frame, st.exogenous_lags)
    y, J = free_run_sensitivities(net, traj)
    theta = net.parameter_vector()
    rng = np.random.default_rng(1)
    for k in rng.choice(theta.size, 12, replace=False):
        d = np.zeros_like(theta)
        d[k] = 1e-6
        up = free_run_sensitivities(net.with_parameters(theta + d), traj)[0][traj.mask]
        dn = free_run_sensitivities(net.with_parameters(theta - d), traj)[0][traj.mask]
        np.testing.assert_allclose(J[:, k], (up - dn) / 2e-6, rtol=1e-4, atol=1e-6)
    assert y.shape == traj.y.shape


def _first_order_frame(n_tests=4, n=300, seed=0) -> pd.DataFrame:
    """A damper-like system with memory: F(k) = 0.9 F(k-1) + 100 (1 + i) v(k) 10 (plus noise)."""
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n_tests):
        t = np.arange(n) * 5e-3
        v = 0.1 * np.sin(2 * np.pi * (0.5 + k) * t)
        i = np.repeat(rng.uniform(0, 1, n // 50 + 1), 50)[:n]
        F = np.zeros(n)
        for j in range(1, n):
            F[j] = 0.9 * F[j - 1] + 1000 * (1 + i[j]) * v[j] * 0.1
        frames.append(pd.DataFrame({"test_id": f"t{k}", "condition": "measured", "kind": "measured", "time_s": t,
                                    "current_cmd_A": i, "displacement_m": np.cumsum(v) * 5e-3,
                                    "velocity_m_s": v, "force_N": F + rng.normal(0, 1, n)}))  # fmt: skip
    return pd.concat(frames, ignore_index=True)


def test_free_run_training_fits_a_system_with_memory():
    frame = _first_order_frame()
    train, val = frame[frame["test_id"] != "t3"], frame[frame["test_id"] == "t3"]
    lm = LMSettings(max_epochs=30, max_fail=30)
    res = train_narx(NarxStructure(1, 1, 0, 6), train, val, seed=1, one_step=LMSettings(max_epochs=20),
                     free_run=lm, weighted=True, stop_on_validation=True)  # fmt: skip
    s = scores(val, narx_free_run(res.network, val))
    assert s["nrmse"] < 0.1, s
    assert res.epochs >= 1


def test_the_test_weights_count_each_test_by_its_nrmse():
    frame = pd.DataFrame({"test_id": ["a/b0", "a/b0", "a/b1", "b/b0"], "force_N": [1.0, -1.0, 1.0, 10.0]})
    w = loss_weights(frame)
    assert w.shape == (3,)  # one per segment
    assert w[0] == pytest.approx(w[1]) and w[0] / w[2] == pytest.approx(100.0)
    assert w.mean() == pytest.approx(1.0)
    assert list(source_tests(frame)) == ["a", "a", "a", "b"]


def test_the_gru_trains_deterministically_and_keeps_its_best_validation():
    frame = _first_order_frame(3, 200)
    train, val = frame[frame["test_id"] != "t2"], frame[frame["test_id"] == "t2"]
    cfg = GruSettings(hidden=4, window=50, epochs=30, learning_rate=0.02, check_every=10, seed=3)
    a, b = train_gru(train, val, cfg, weighted=True), train_gru(train, val, cfg, weighted=True)
    pa = gru_free_run(a.model, val)
    np.testing.assert_array_equal(pa, gru_free_run(b.model, val))
    assert a.best_epoch % 10 == 0 and 0 <= a.best_epoch <= 30
    assert np.isfinite(pa).all() and pa.shape == (len(val),)


def test_scores_are_per_test_and_infinite_when_the_run_diverges():
    frame = pd.DataFrame({"test_id": ["a/b0", "a/b1", "b/b0", "b/b0"], "force_N": [1.0, -1.0, 2.0, -2.0]})
    s = scores(frame, frame["force_N"].to_numpy() * 1.1)
    assert s["median"] == pytest.approx(s["worst"]) == pytest.approx(s["score"])
    assert scores(frame, np.array([1.0, np.nan, 2.0, 0.0]))["score"] == np.inf


def test_the_structures_table_reads_the_selected_structure_only_after_validation():
    rows = []
    for st, val, sel in (("A", 0.2, False), ("B", 0.1, True)):
        base = {"data": "testbed", "family": "narx", "structure": st, "n_parameters": 10, "selected": sel}
        rows.append({**base, "part": "validation", "mode": "free-run", "nrmse": val, "median": val, "worst": val,
                     "score": val})  # fmt: skip
        rows.append({**base, "part": "validation", "mode": "one-step", "nrmse": val / 2, "median": 0, "worst": 0,
                     "score": 0})  # fmt: skip
    rows.append({**rows[-1], "part": "test", "mode": "free-run", "nrmse": 0.3, "worst": 0.5})
    table = structures_table(pd.DataFrame(rows))
    assert list(table["structure"]) == ["A", "B"]
    assert table.loc[table["structure"] == "B", "test_free_run"].item() == 0.3
    assert np.isnan(table.loc[table["structure"] == "A", "test_free_run"].item())


def test_the_study_table_puts_the_models_side_by_side():
    rows = [{"model": m, "group": "g", "case": "c", "measure": "x", "unit": "-", "value": v}
            for m, v in (("paper", 0.2), ("informative", 0.1))]  # fmt: skip
    t = study_table(rows)
    assert t[["paper_protocol", "informative_protocol"]].values.tolist() == [[0.2, 0.1]]
    assert t["ratio"].item() == pytest.approx(0.5) and t["lower"].item() == "informative"


def test_a_measured_test_id_names_its_stroke_condition():
    assert stroke_condition("25mm0x1Hz0x5A") == "25mm0x1Hz"
    assert stroke_condition("2mm5Hz1A") == "2mm5Hz"
    with pytest.raises(ValueError, match="not a measured file"):
        stroke_condition("info_small_steps")


def _settings(default_config):
    cfg = copy.deepcopy(default_config["identification_study"]["structures"])
    cfg["one_step"], cfg["free_run"] = {"max_epochs": 5, "max_fail": 6}, {"max_epochs": 3, "max_fail": 20}
    ident = {**default_config["identification"], "decimate": 1}
    return (from_mapping(StructureSettings, cfg, "identification_study.structures"),
            pick(ForwardTraining, ident, "identification"))  # fmt: skip


def test_the_learning_curve_retrains_the_structure_selected_on_validation(default_config):
    cfg, training = _settings(default_config)
    rows = [{"family": f, "structure": s, "part": p, "mode": "free-run", "score": v}
            for f, s, p, v in (("narx", "NARX nu=2 ny=1 ns=0 q=12", "validation", 0.2),
                               ("latent", "NARX nu=1 ny=1 ns=1 q=12", "validation", 0.1),
                               ("narx", "NARX nu=1 ny=1 ns=0 q=12", "test", 0.01))]  # fmt: skip
    best = best_candidate(pd.DataFrame(rows), cfg, 12)
    assert best.family == "latent" and best.narx == NarxStructure(1, 1, 1, 12)  # the test row is not read
    frame = _first_order_frame(4, 200)
    frame["test_id"] = frame["test_id"].map({"t0": "5mm1Hz0A", "t1": "5mm1Hz1A", "t2": "9mm2Hz0A", "t3": "9mm2Hz1A"})
    held = frame[frame["test_id"] == "9mm2Hz1A"].assign(test_id="7mm1Hz1A")
    cand = Candidate("narx", NarxStructure(1, 1, 0, 3))
    data = DamperData.from_frames([frame], "t")
    held = DamperData.from_frames([held], "h").frame
    curve = learning_curve(cand, data, held, cfg, training,
                           ["5mm1Hz", "9mm2Hz"], shares=(0.5, 1.0))  # fmt: skip
    assert list(curve["axis"]) == ["conditions", "duration", "both"]
    assert list(curve["tests"]) == [2, 4, 4]
    assert curve["samples"].tolist() == [400, 400, 800]
    assert {"nrmse_7mm1Hz1A"} <= set(curve.columns) and curve["heldout_worst"].notna().all()
    with pytest.raises(ValueError, match=r"\['9mm2Hz'\] are not in"):
        learning_curve(cand, data, held, cfg, training, ["5mm1Hz"])
