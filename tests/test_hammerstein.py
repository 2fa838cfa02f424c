"""The composed Hammerstein model: agreement with a step-by-step reference, linear-block files, test selection."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from mrcascade.identification.hammerstein import (
    HammersteinModel,
    load_linear_block,
    peak_speed_tests,
    save_linear_block,
    validation_errors,
)
from mrcascade.identification.linear_block import SecondOrder

G = SecondOrder(761.5, 0.44, 0.999)


def reference_loop(net, block: SecondOrder, frame: pd.DataFrame):
    """Per sample: the network on its own previous output, then the exact FOH recursion of G."""
    static, force = np.empty(len(frame)), np.empty(len(frame))
    Phi, G0, G1, C = block.foh_matrices(1e-3)
    for _, idx in frame.groupby("test_id", sort=False).indices.items():
        prev = frame["force_N"].iloc[idx[0]]
        for k in idx:
            row = frame.iloc[k]
            prev = net.predict_sample([row["current_cmd_A"], row["displacement_m"], row["velocity_m_s"], prev])
            static[k] = prev
        x = np.array([static[idx[0]] / block.natural_frequency_rad_s**2, 0.0])
        for j, k in enumerate(idx):
            force[k] = C @ x
            if j + 1 < len(idx):
                x = Phi @ x + G0 * static[k] + G1 * (static[idx[j + 1]] - static[k])
    return static, force


def test_simulation_matches_a_step_by_step_reference(random_frame, random_net):
    frame = random_frame(n_tests=3, n=150)
    net = random_net(frame)
    resp = HammersteinModel(net, G).simulate(frame)
    static, force = reference_loop(net, G, frame)
    np.testing.assert_allclose(resp.static_N, static, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(resp.force_N, force, rtol=1e-10, atol=1e-8)
    # G is not the identity: the composed output lags the static output
    assert np.max(np.abs(resp.force_N - resp.static_N)) > 1.0


def test_linear_block_file_round_trip_and_rejection(tmp_path):
    path = save_linear_block(G, tmp_path / "g.json", {"legs": 4})
    assert load_linear_block(path) == G
    doc = json.loads(path.read_text())
    doc["linear_block"]["damping_ratio"] = -0.1
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"g\.json.*stable"):
        load_linear_block(path)
    path.write_text("{")
    with pytest.raises(ValueError, match=r"g\.json: not a linear-block file"):
        load_linear_block(path)


def test_peak_speed_selection_and_errors(random_frame, random_net):
    frame = random_frame(n_tests=3, n=100)
    frame["frequency_Hz"] = np.repeat([0.38, 0.8, 0.38], [100, 110, 120])
    frame["amplitude_m"] = 0.131 / (2 * np.pi * 0.38)
    frame["current_level_A"] = frame["current_cmd_A"]
    sel = peak_speed_tests(frame, 0.131)
    assert sel["test_id"].unique().tolist() == ["t0", "t2"]
    with pytest.raises(ValueError, match=r"0\.5 m/s"):
        peak_speed_tests(frame, 0.5)
    net = random_net(sel)
    model = HammersteinModel(net, G)
    errors = validation_errors(sel, model.simulate(sel), model.one_step(sel))
    assert errors["test_id"].tolist() == ["t0", "t2"]
    for suffix in ("", "_one_step"):
        mse, top = errors[f"mse_kN2{suffix}"], errors[f"max_error_kN{suffix}"]
        assert (mse > 0).all() and (top**2 >= mse).all()


def test_one_step_feeds_the_measured_previous_force(random_frame, random_net):
    """One step ahead the static block reads the measured force of the sample before (the first sample of a
    test reads its own), and G filters that output from steady state; free run feeds the output back."""
    frame = random_frame(n_tests=2, n=80)
    net = random_net(frame)
    model = HammersteinModel(net, G)
    static = np.empty(len(frame))
    for _, idx in frame.groupby("test_id", sort=False).indices.items():
        for j, k in enumerate(idx):
            row, prev = frame.iloc[k], frame["force_N"].iloc[idx[max(j - 1, 0)]]
            static[k] = net.predict_sample([row["current_cmd_A"], row["displacement_m"], row["velocity_m_s"], prev])
    ids = frame["test_id"].to_numpy()
    starts = np.flatnonzero(np.concatenate([[True], ids[1:] != ids[:-1]]))
    expected = G.response(static, 1e-3, starts)
    np.testing.assert_allclose(model.one_step(frame), expected, rtol=1e-10, atol=1e-8)
    assert np.max(np.abs(model.one_step(frame) - model.simulate(frame).force_N)) > 1.0
