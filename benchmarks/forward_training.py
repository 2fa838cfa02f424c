"""Training of the forward static network: LM against plain Adam, and the two starts of the free-run LM.

Prints, for the sinusoidal tests of ``results/data/room.parquet`` (run the
workflow first) with the data, split and settings of ``config/config.yaml``:

* one-step (series-parallel) Levenberg-Marquardt of the 4-12-1 network: epochs,
  wall time, normalised train/test MSE; plain full-batch Adam on the same data
  from the same start and for the same number of epochs as the baseline;
* the 3-input network (no previous force), one-step LM;
* free-run (output-error) LM from the 3-input network (the pipeline's default)
  and from the one-step network, with the same budget: wall time, free-run
  normalised MSE on the training and test segments;
* the free-run NRMSE per test at one stroke frequency for the three 4-input networks.

Usage::

    python benchmarks/forward_training.py [--data PATH] [--config PATH] [--frequency 0.38]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mrcascade.config import load_config
from mrcascade.data import read_parquet
from mrcascade.identification.bpnet import normalised_mse
from mrcascade.identification.features import FORWARD_INPUTS, contiguous_split, forward_features, free_run
from mrcascade.identification.forward import model_data, with_feedback_input
from mrcascade.identification.free_run_training import Trajectories, free_run_mse, train_free_run
from mrcascade.identification.lm import LMSettings
from mrcascade.identification.training import train_adam, train_lm
from mrcascade.metrics import nrmse

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=str(ROOT / "results" / "data" / "room.parquet"))
    ap.add_argument("--config", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--frequency", type=float, default=0.38, help="stroke frequency of the per-test table [Hz]")
    args = ap.parse_args()
    cfg = load_config(args.config)["identification"]
    fwd = cfg["forward"]

    data = model_data(read_parquet(args.data), cfg["decimate"])
    split = contiguous_split(data, cfg["train_fraction"], cfg["split_blocks"])
    y = data.frame["force_N"].to_numpy()
    X4, X3 = forward_features(data.frame), forward_features(data.frame, feedback=False)
    tr, te = split.train, split.test
    rate = 1000 / cfg["decimate"]
    print(f"{len(data.test_ids)} tests, {len(y)} samples ({tr.sum()} training), model rate {rate:g} Hz")

    one_cfg = LMSettings.from_mapping(fwd["one_step"])
    kw = {"n_hidden": fwd["n_hidden"], "seed": fwd["seed"], "output_name": "force_N"}
    lm = train_lm(X4[tr], y[tr], settings=one_cfg, X_val=X4[te], y_val=y[te], input_names=FORWARD_INPUTS, **kw)
    adam = train_adam(X4[tr], y[tr], epochs=lm.epochs, X_val=X4[te], y_val=y[te], input_names=FORWARD_INPUTS, **kw)
    static = train_lm(X3[tr], y[tr], settings=one_cfg, X_val=X3[te], y_val=y[te], input_names=FORWARD_INPUTS[:3], **kw)
    train_traj = Trajectories.from_frame(split.segments(data, "train"))
    test_traj = Trajectories.from_frame(split.segments(data, "test"))
    fr_settings = LMSettings.from_mapping(fwd["free_run"])
    from_static = train_free_run(with_feedback_input(static.network, X4[tr]), train_traj, fr_settings)
    from_one = train_free_run(lm.network, train_traj, fr_settings)

    rows = [
        ("one-step LM: epochs / wall time", f"{lm.epochs} / {lm.wall_time_s:.1f} s ({lm.stop_reason})"),
        ("one-step LM: normalised MSE train / test", f"{lm.train_mse:.3g} / {lm.val_mse:.3g}"),
        ("Adam, same epochs: wall time", f"{adam.wall_time_s:.1f} s"),
        ("Adam, same epochs: normalised MSE train / test",
         f"{adam.train_mse:.3g} / {normalised_mse(adam.network, X4[te], y[te]):.3g}"),
        ("3-input LM: epochs / wall time", f"{static.epochs} / {static.wall_time_s:.1f} s ({static.stop_reason})"),
        ("3-input LM: normalised MSE train / test", f"{static.train_mse:.3g} / {static.val_mse:.3g}"),
    ]  # fmt: skip
    for label, r in (("free-run LM from 3-input", from_static), ("free-run LM from one-step", from_one)):
        rows += [
            (f"{label}: epochs / wall time", f"{r.epochs} / {r.wall_time_s:.1f} s ({r.stop_reason})"),
            (f"{label}: free-run normalised MSE train / test",
             f"{r.train_mse:.3g} / {free_run_mse(r.network, test_traj):.3g}"),
        ]  # fmt: skip
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")

    f = data.frame
    nets = {"one-step": lm.network, "free-run (3-input start)": from_static.network,
            "free-run (one-step start)": from_one.network}  # fmt: skip
    preds = {k: free_run(n, f) for k, n in nets.items()}
    print(f"\nfree-run NRMSE per whole test at {args.frequency:g} Hz (from the first measured force)")
    print(f"{'test':<24}" + "".join(f"{k:>28}" for k in nets))
    for test_id, idx in f.groupby("test_id", sort=False).indices.items():
        if abs(f["frequency_Hz"].iloc[idx[0]] - args.frequency) < 1e-9:
            print(f"{test_id:<24}" + "".join(f"{nrmse(p[idx], y[idx]):>28.4f}" for p in preds.values()))


if __name__ == "__main__":
    main()
