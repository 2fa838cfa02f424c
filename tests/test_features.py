"""Model inputs, the contiguous split and the free-run simulation of the forward network."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from mrcascade.data import DamperData
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.features import FORWARD_INPUTS, contiguous_split, forward_features, free_run, previous
from mrcascade.identification.scaling import MinMaxScaler


def two_tests(n=100) -> DamperData:
    frames = []
    for k in range(2):
        t = np.arange(n) * 1e-3
        frames.append(pd.DataFrame({
            "test_id": f"t{k}", "condition": "room", "kind": "sine", "time_s": t,
            "displacement_m": np.sin(t + k), "velocity_m_s": np.cos(t + k), "current_cmd_A": 0.1 * k,
            "force_N": 1000.0 * k + np.arange(n, dtype=float),
        }))  # fmt: skip
    return DamperData.from_frames(frames)


def test_previous_force_never_crosses_a_test_boundary():
    data = two_tests()
    X = forward_features(data.frame)
    prev = X[:, 3]
    f = data.frame["force_N"].to_numpy()
    assert prev[0] == f[0] and prev[100] == f[100]  # each test's first sample repeats itself
    np.testing.assert_array_equal(prev[1:100], f[:99])
    np.testing.assert_array_equal(prev[101:], f[100:-1])
    assert forward_features(data.frame, feedback=False).shape == (200, 3)
    np.testing.assert_array_equal(previous(np.arange(4.0), np.array(["a", "a", "b", "b"])), [0, 0, 2, 2])


def test_contiguous_split_keeps_blocks_together():
    data = two_tests()
    split = contiguous_split(data, 0.75, n_blocks=2)
    assert split.train.sum() == 152 and split.test.sum() == 48  # round(0.75 * 50) = 38 per block
    assert not (split.train & split.test).any()
    # in each test: 38 train, 12 test, 38 train, 12 test: contiguous runs, never alternating samples
    runs = np.flatnonzero(np.diff(split.train[:100].astype(int))) + 1
    assert len(runs) == 3
    train, test = split.apply(data)
    assert len(train.frame) == 152 and set(test.test_ids) == {"t0", "t1"}
    with pytest.raises(ValueError, match="train_fraction"):
        contiguous_split(data, 1.0, 2)


def test_the_validation_rows_are_carved_from_the_training_part_of_every_block():
    data = two_tests()
    plain = contiguous_split(data, 0.75, n_blocks=2)
    split = contiguous_split(data, 0.75, n_blocks=2, validation_fraction=0.2)
    # the test rows are those of the split without validation; round(0.2 * 38) = 8 of each block's 38 validate
    np.testing.assert_array_equal(split.test, plain.test)
    np.testing.assert_array_equal(split.train | split.validation, plain.train)
    assert split.validation.sum() == 4 * 8 and not (split.train & split.validation).any()
    # each block: 30 train, 8 validation, 12 test, in that order
    first = np.select([split.train[:50], split.validation[:50]], [0, 1], 2)
    np.testing.assert_array_equal(first, [0] * 30 + [1] * 8 + [2] * 12)
    seg = split.segments(data, "validation")
    assert sorted(set(seg["test_id"])) == ["t0/b0", "t0/b1", "t1/b0", "t1/b1"] and len(seg) == 32
    with pytest.raises(ValueError, match="validation_fraction"):
        contiguous_split(data, 0.75, 2, validation_fraction=1.0)
    with pytest.raises(ValueError, match="part must be one of"):
        split.mask("tests")


def test_free_run_matches_a_step_by_step_reference_loop():
    data = two_tests(300)
    f = data.frame
    X = forward_features(f)
    rng = np.random.default_rng(1)
    q = 5
    net = BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.3 * rng.normal(size=q), 0.1,
        MinMaxScaler.fit(X), MinMaxScaler.fit(f["force_N"].to_numpy()), FORWARD_INPUTS, "force_N",
    )  # fmt: skip
    fast = free_run(net, f)
    reference = np.empty(len(f))
    for _, idx in f.groupby("test_id", sort=False).indices.items():
        prev = f["force_N"].to_numpy()[idx[0]]
        for k in idx:
            x = np.array([*X[k, :3], prev])
            prev = float(net.predict(x[None, :])[0])
            reference[k] = prev
    np.testing.assert_allclose(fast, reference, rtol=1e-12, atol=1e-9)
    # one step ahead (measured previous force) differs from free run after the first sample
    assert not np.allclose(net.predict(X), fast)


def test_segments_never_join_two_blocks():
    data = two_tests()
    split = contiguous_split(data, 0.75, n_blocks=2)
    seg = split.segments(data, "test")
    assert sorted(set(seg["test_id"])) == ["t0/b0", "t0/b1", "t1/b0", "t1/b1"]
    for _, rows in seg.groupby("test_id"):
        assert np.allclose(np.diff(rows["time_s"]), 1e-3)  # each segment is contiguous in time
