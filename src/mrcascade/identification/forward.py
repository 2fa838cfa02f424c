"""Identification of the forward static block (Section 2.2): one-step LM, then free-run LM.

The network of the paper (4 inputs, 12 tanh neurons, linear output) is
trained by Levenberg-Marquardt one step ahead on the measured previous force,
as the paper does.  A network trained one step ahead drifts when fed its own
output, so the network used downstream is trained by Levenberg-Marquardt on
the free-run residual of the training segments, starting by default from the
3-input network (no previous force; Fig. 6(a)) embedded with a zero
previous-force weight (ERRATA.md, E15).  The one-step trainings are
early-stopped on validation segments carved from the training blocks; the
networks are scored one step ahead and in free run on the training,
validation and test segments; the free-run test error, read once, is the one
the model is judged by.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..data import DamperData, decimation_factor
from ..metrics import mse, nrmse
from ..settings import ForwardTraining, SplitSettings
from .bpnet import BPNetwork
from .features import FORWARD_INPUTS, PARTS, Split, contiguous_split, forward_features, free_run
from .free_run_training import Trajectories, train_free_run
from .lm import LMSettings
from .scaling import MinMaxScaler
from .training import TrainingResult, train_lm


def model_data(data: DamperData, decimate: int, kinds: Sequence[str] = ("sine",)) -> DamperData:
    """The tests of ``data`` of the given kinds (measured files count as sinusoidal) at the model rate
    (every ``decimate``-th sample)."""
    wanted = set(kinds) | ({"measured"} if "sine" in kinds else set())
    f = data.frame[data.frame["kind"].isin(sorted(wanted))]
    if f.empty or ("sine" in kinds and not f["kind"].isin(("sine", "measured")).any()):
        raise ValueError(f"{data.source}: no sinusoidal tests to identify the model on")
    f = f.groupby("test_id", sort=False).nth(slice(None, None, int(decimate))).reset_index(drop=True)
    return DamperData(f, f"{data.source}[{'+'.join(kinds)}, every {decimate}]")


def at_sample_time(data: DamperData, sample_time_s: float) -> DamperData:
    """Every test of ``data`` at the sample time ``sample_time_s`` [s], by keeping every n-th sample.

    Raises ``ValueError`` naming the test when its sample time does not divide ``sample_time_s``.
    """
    parts = []
    for test_id, g in data.frame.groupby("test_id", sort=False):
        dt = float(np.median(np.diff(g["time_s"].to_numpy())))
        n = decimation_factor(dt, sample_time_s)
        if n is None:
            raise ValueError(f"{data.source}: test {test_id} is sampled every {dt:g} s, which does not divide "
                             f"the model's sample time {sample_time_s:g} s")  # fmt: skip
        parts.append(g.iloc[::n])
    return DamperData(pd.concat(parts, ignore_index=True), f"{data.source}[every {sample_time_s:g} s]")


@dataclass(frozen=True, eq=False)
class ForwardIdentification:
    """The trained networks, the data and split they were trained on.

    ``one_step``: the paper's 4-input network, trained one step ahead; ``static``: the 3-input
    network without the previous-force input (Fig. 6(a), and the default start of the free-run
    training); ``free_run``: the 4-input network refined on the free-run residual, used downstream.
    """

    data: DamperData
    split: Split
    one_step: TrainingResult
    static: TrainingResult
    free_run: TrainingResult
    free_run_start: str

    @property
    def network(self) -> BPNetwork:
        """The model used downstream: the free-run-trained network."""
        return self.free_run.network


FREE_RUN_STARTS = ("static", "one_step")


def with_feedback_input(static: BPNetwork, X: np.ndarray) -> BPNetwork:
    """The 4-input network that computes what the 3-input ``static`` network computes: zero weights on
    the previous-force input, whose scaler is fitted on the 4-input training features ``X``."""
    scaler = MinMaxScaler.fit(X, FORWARD_INPUTS)
    if not (
        np.allclose(scaler.lower[:3], static.input_scaler.lower)
        and np.allclose(scaler.upper[:3], static.input_scaler.upper)
    ):
        raise ValueError("the static network was scaled on other data than X")
    W1 = np.column_stack([static.W1, np.zeros(static.n_hidden)])
    return BPNetwork(W1, static.b1, static.w2, static.b2, scaler, static.output_scaler, FORWARD_INPUTS,
                     static.output_name)  # fmt: skip


def identify_forward(data: DamperData, cfg: ForwardTraining) -> ForwardIdentification:
    """Train the forward networks on ``data`` (see the class docstring) with the settings ``cfg``.

    The free-run Levenberg-Marquardt starts from the network named by ``forward.free_run_start``:
    ``"static"`` (the 3-input network with a zero previous-force weight, whose free run is its
    one-step output, ERRATA.md E15) or ``"one_step"`` (the paper's one-step network, which drifts in
    free run and leads the refinement to a worse minimum).
    """
    md = model_data(data, cfg.decimate, cfg.training_kinds)
    split = contiguous_split(md, cfg.train_fraction, cfg.split_blocks, cfg.validation_fraction)
    if not split.validation.any():
        raise ValueError("identification.validation_fraction leaves no validation rows to early-stop the training on")
    y = md.frame["force_N"].to_numpy()
    fwd = cfg.forward
    start_name = fwd.free_run_start
    if start_name not in FREE_RUN_STARTS:
        raise ValueError(f"identification.forward.free_run_start: {start_name!r} is not one of {FREE_RUN_STARTS}")
    results = {}
    for name, feedback in (("one_step", True), ("static", False)):
        X = forward_features(md.frame, feedback=feedback)
        results[name] = train_lm(
            X[split.train], y[split.train], n_hidden=fwd.n_hidden, seed=fwd.seed,
            settings=LMSettings.from_mapping(fwd.one_step), X_val=X[split.validation], y_val=y[split.validation],
            input_names=FORWARD_INPUTS if feedback else FORWARD_INPUTS[:3], output_name="force_N",
        )  # fmt: skip
    if start_name == "static":
        start = with_feedback_input(results["static"].network, forward_features(md.frame)[split.train])
    else:
        start = results["one_step"].network
    train_traj = Trajectories.from_frame(split.segments(md, "train"))
    refined = train_free_run(start, train_traj, LMSettings.from_mapping(fwd.free_run))
    return ForwardIdentification(md, split, results["one_step"], results["static"], refined, start_name)


def _error_row(net: BPNetwork, pred: np.ndarray, y: np.ndarray, **labels) -> dict:
    lo, hi = float(net.output_scaler.lower[0]), float(net.output_scaler.upper[0])
    return {**labels, "normalised_mse": mse(pred, y) / (hi - lo) ** 2, "mse_kN2": mse(pred, y) * 1e-6,
            "nrmse": nrmse(pred, y)}  # fmt: skip


def forward_errors(ident: ForwardIdentification) -> pd.DataFrame:
    """One-step and free-run errors of both networks on the training, validation and test segments.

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
        for part in PARTS:
            mask = ident.split.mask(part)
            seg = ident.split.segments(ident.data, part)
            y = seg["force_N"].to_numpy()
            for mode, pred in (("one-step", net.predict(X[mask])), ("free-run", free_run(net, seg))):
                rows.append(_error_row(net, pred, y, network=label, mode=mode, part=part))
    return pd.DataFrame(rows)


def split_frequency(data: DamperData, frequency_Hz: float) -> tuple[DamperData, DamperData]:
    """The tests of ``data`` at every other stroke frequency (and those without one), and the tests at
    ``frequency_Hz`` [Hz].  Raises ``ValueError`` when no test, or every test, is at that frequency."""
    f = data.frame
    at = np.isclose(f["frequency_Hz"].to_numpy(dtype=float), float(frequency_Hz))
    if not at.any():
        raise ValueError(f"{data.source}: no test at the withheld stroke frequency {frequency_Hz:g} Hz")
    if at.all():
        raise ValueError(f"{data.source}: every test is at {frequency_Hz:g} Hz, none would be left to train on")
    return (DamperData(f[~at].reset_index(drop=True), f"{data.source}[without {frequency_Hz:g} Hz]"),
            DamperData(f[at].reset_index(drop=True), f"{data.source}[{frequency_Hz:g} Hz]"))  # fmt: skip


WITHHELD_PART = "test_withheld_frequency"


def withheld_frequency_errors(
    ident: ForwardIdentification, withheld: DamperData, frequency_Hz: float, cfg: SplitSettings
) -> pd.DataFrame:  # fmt: skip
    """Errors of a network trained without the tests at ``frequency_Hz``: on its own training, validation
    and test segments (in distribution) and, as part ``test_withheld_frequency``, on the test segments of
    the withheld tests (``withheld``: the tests at that frequency, at the sample rate of the training
    data; the same contiguous split as for training, ``cfg``, so that both test errors are over segments
    of the same length at the same stroke phases), one step ahead and in free run.

    Only the network used downstream (free-run trained) is scored; columns of :func:`forward_errors`,
    ``network`` naming the withheld frequency.
    """
    label = f"free-run trained, {frequency_Hz:g} Hz withheld"
    errors = forward_errors(ident)
    errors = errors[errors["network"] == "free-run trained"].assign(network=label)
    net = ident.network
    split = contiguous_split(withheld, cfg.train_fraction, cfg.split_blocks, cfg.validation_fraction)
    seg = split.segments(withheld, "test")
    y = seg["force_N"].to_numpy()
    one_step = net.predict(forward_features(withheld.frame)[split.test])
    extra = [_error_row(net, pred, y, network=label, mode=mode, part=WITHHELD_PART)
             for mode, pred in (("one-step", one_step), ("free-run", free_run(net, seg)))]  # fmt: skip
    return pd.concat([errors, pd.DataFrame(extra)], ignore_index=True)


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


def ablation_errors(ident: ForwardIdentification) -> pd.DataFrame:
    """Errors of the 3-input network on the training, validation and test segments (columns of
    :func:`forward_errors`)."""
    X = forward_features(ident.data.frame, feedback=False)
    y = ident.data.frame["force_N"].to_numpy()
    net = ident.static.network
    rows = []
    for part in PARTS:
        mask = ident.split.mask(part)
        rows.append(_error_row(net, net.predict(X[mask]), y[mask], network="3 inputs (no previous force)",
                               mode="static (no feedback)", part=part))  # fmt: skip
    return pd.DataFrame(rows)


def ablation_predictions(ident: ForwardIdentification) -> pd.DataFrame:
    """Measured force and the 3-input network's force [N] on every whole test."""
    f = ident.data.frame
    return pd.DataFrame({
        "test_id": f["test_id"].to_numpy(), "frequency_Hz": f["frequency_Hz"].to_numpy(),
        "current_A": f["current_level_A"].to_numpy(), "time_s": f["time_s"].to_numpy(),
        "displacement_m": f["displacement_m"].to_numpy(), "velocity_m_s": f["velocity_m_s"].to_numpy(),
        "force_N": f["force_N"].to_numpy(),
        "static_N": ident.static.network.predict(forward_features(f, feedback=False)),
    })  # fmt: skip


def hidden_layer_table(trials: pd.DataFrame) -> pd.DataFrame:
    """One row per hidden-layer size from the trials' :func:`forward_errors` (with ``n_hidden`` and
    ``model_rate_Hz`` columns): NRMSE of both networks one step ahead and in free run on the test
    segments (``nrmse_*``) and on the validation segments (``*_validation``), the one-step normalised
    MSE, and ``selected``: the smallest free-run validation NRMSE of the free-run-trained network (the size
    is selected on validation data only)."""
    parts = []
    for part, suffix in (("test", ""), ("validation", "_validation")):
        rows = trials[trials["part"] == part]
        wide = rows.pivot_table(index="n_hidden", columns=["network", "mode"], values="nrmse")
        wide.columns = [f"nrmse_{'free_run_trained' if n.startswith('free') else 'one_step_trained'}_"
                        f"{m.replace('-', '_')}{suffix}" for n, m in wide.columns]  # fmt: skip
        nmse = rows[(rows["network"] == "one-step trained") & (rows["mode"] == "one-step")].set_index("n_hidden")
        wide[f"normalised_mse_one_step{suffix}"] = nmse["normalised_mse"]
        parts.append(wide)
    wide = pd.concat(parts, axis=1)
    wide["model_rate_Hz"] = trials.groupby("n_hidden")["model_rate_Hz"].first()
    wide = wide.reset_index().sort_values("n_hidden")
    best = int(wide.loc[wide["nrmse_free_run_trained_free_run_validation"].idxmin(), "n_hidden"])
    wide["selected"] = wide["n_hidden"] == best
    return wide


def hidden_layer_seed_table(trials: pd.DataFrame) -> pd.DataFrame:
    """The hidden-layer trial repeated over initial-weight seeds: for each size, the mean, standard deviation
    (ddof 1), minimum and maximum over the seeds of the free-run-trained network's free-run NRMSE on the
    validation and the test segments, and ``seeds_selected``: in how many seeds the size wins on validation
    (:func:`hidden_layer_table` per seed, with a ``seed`` column in ``trials``)."""
    per_seed = [hidden_layer_table(rows.drop(columns="seed")).assign(seed=seed)
                for seed, rows in trials.groupby("seed", sort=True)]  # fmt: skip
    runs = pd.concat(per_seed, ignore_index=True)
    out = runs.groupby("n_hidden").agg(seeds=("seed", "nunique"), seeds_selected=("selected", "sum"))
    for column, name in (("nrmse_free_run_trained_free_run_validation", "validation"),
                         ("nrmse_free_run_trained_free_run", "test")):  # fmt: skip
        stats = runs.groupby("n_hidden")[column].agg(["mean", "std", "min", "max"])
        out = out.join(stats.rename(columns=lambda c, n=name: f"nrmse_free_run_{n}_{c}"))
    return out.reset_index()
