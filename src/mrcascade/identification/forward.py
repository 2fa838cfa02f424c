"""Identification of the forward static block (Section 2.2): one-step LM, then free-run LM.

The network of the paper (4 inputs, 12 tanh neurons, linear output) is
trained by Levenberg-Marquardt one step ahead on the measured previous force,
as the paper does, and then refined by Levenberg-Marquardt on the free-run
residual of the training segments, since a network trained one step ahead
drifts when fed its own output (ERRATA.md, E15).  Both networks are scored
one step ahead and in free run on the training and test segments; the
free-run test error is the one the model is judged by.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..data import DamperData
from ..metrics import mse, nrmse
from .bpnet import BPNetwork, LMSettings, TrainingResult, train_lm
from .features import FORWARD_INPUTS, Split, contiguous_split, forward_features, free_run
from .free_run_training import Trajectories, train_free_run


def model_data(data: DamperData, decimate: int) -> DamperData:
    """The sinusoidal tests of ``data`` at the model rate (every ``decimate``-th sample)."""
    f = data.frame[data.frame["kind"] == "sine"]
    if f.empty:
        raise ValueError(f"{data.source}: no sinusoidal tests to identify the model on")
    f = f.groupby("test_id", sort=False).nth(slice(None, None, int(decimate))).reset_index(drop=True)
    return DamperData(f, f"{data.source}[sine, every {decimate}]")


@dataclass(frozen=True, eq=False)
class ForwardIdentification:
    """The two trained networks, the data and split they were trained on."""

    data: DamperData
    split: Split
    one_step: TrainingResult
    free_run: TrainingResult

    @property
    def network(self) -> BPNetwork:
        """The model used downstream: the free-run-trained network."""
        return self.free_run.network


def identify_forward(data: DamperData, cfg: dict) -> ForwardIdentification:
    """Train the forward network on ``data`` (``identification`` config block)."""
    md = model_data(data, cfg["decimate"])
    split = contiguous_split(md, cfg["train_fraction"], cfg["split_blocks"])
    X, y = forward_features(md.frame), md.frame["force_N"].to_numpy()
    fwd = cfg["forward"]
    one = train_lm(
        X[split.train], y[split.train], n_hidden=fwd["n_hidden"], seed=fwd["seed"],
        settings=LMSettings.from_mapping(fwd["one_step"]), X_val=X[split.test], y_val=y[split.test],
        input_names=FORWARD_INPUTS, output_name="force_N",
    )  # fmt: skip
    train_traj = Trajectories.from_frame(split.segments(md, "train"))
    refined = train_free_run(one.network, train_traj, LMSettings.from_mapping(fwd["free_run"]))
    return ForwardIdentification(md, split, one, refined)


def forward_errors(ident: ForwardIdentification) -> pd.DataFrame:
    """One-step and free-run errors of both networks on the training and test segments.

    Columns: ``network`` (one-step trained or free-run trained), ``mode`` (one-step:
    measured previous force; free-run: each segment from its first measured force,
    then the network's own output), ``part``, ``normalised_mse`` (the network's
    output scaling, dimensionless), ``mse_kN2`` [kN^2] and ``nrmse`` (RMS error over
    RMS force, dimensionless).
    """
    X = forward_features(ident.data.frame)  # one step ahead: the measured previous sample, also at block starts
    rows = []
    for label, result in (("one-step trained", ident.one_step), ("free-run trained", ident.free_run)):
        net = result.network
        lo, hi = float(net.output_scaler.lower[0]), float(net.output_scaler.upper[0])
        for part in ("train", "test"):
            mask = ident.split.train if part == "train" else ident.split.test
            seg = ident.split.segments(ident.data, part)
            y = seg["force_N"].to_numpy()
            for mode, pred in (("one-step", net.predict(X[mask])), ("free-run", free_run(net, seg))):
                rows.append({
                    "network": label, "mode": mode, "part": part,
                    "normalised_mse": mse(pred, y) / (hi - lo) ** 2,
                    "mse_kN2": mse(pred, y) * 1e-6, "nrmse": nrmse(pred, y),
                })  # fmt: skip
    return pd.DataFrame(rows)


def free_run_by_test(ident: ForwardIdentification) -> pd.DataFrame:
    """Free-run error of the downstream network on every whole test (from its first measured force)."""
    f = ident.data.frame
    pred = free_run(ident.network, f)
    y = f["force_N"].to_numpy()
    rows = []
    for test_id, idx in f.groupby("test_id", sort=False).indices.items():
        rows.append({
            "test_id": test_id, "frequency_Hz": float(f["frequency_Hz"].iloc[idx[0]]),
            "current_A": float(f["current_level_A"].iloc[idx[0]]),
            "max_error_kN": float(np.max(np.abs(pred[idx] - y[idx]))) * 1e-3,
            "mse_kN2": mse(pred[idx], y[idx]) * 1e-6, "nrmse": nrmse(pred[idx], y[idx]),
        })  # fmt: skip
    return pd.DataFrame(rows)


def predictions(ident: ForwardIdentification) -> pd.DataFrame:
    """Measured force and the downstream network's one-step and free-run force [N] on every whole test."""
    f = ident.data.frame
    net = ident.network
    return pd.DataFrame({
        "test_id": f["test_id"].to_numpy(), "frequency_Hz": f["frequency_Hz"].to_numpy(),
        "current_A": f["current_level_A"].to_numpy(), "time_s": f["time_s"].to_numpy(),
        "displacement_m": f["displacement_m"].to_numpy(), "velocity_m_s": f["velocity_m_s"].to_numpy(),
        "force_N": f["force_N"].to_numpy(), "one_step_N": net.predict(forward_features(f)),
        "free_run_N": free_run(net, f),
    })  # fmt: skip
