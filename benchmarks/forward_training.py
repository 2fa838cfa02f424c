"""Training of the forward static network: one-step LM, plain Adam, then free-run LM.

Prints, for the room-temperature sinusoidal tests of ``results/data/room.parquet``
(run the workflow first) at a chosen model rate:

* one-step (series-parallel) Levenberg-Marquardt: epochs, wall time, normalised
  train/test MSE, and plain full-batch Adam on the same data from the same start
  as the baseline;
* the free-run NRMSE per test of the one-step network (it drifts);
* free-run (output-error) LM continued from it: epochs, wall time, free-run
  normalised MSE on the training and test blocks, and the free-run NRMSE per test.

Usage::

    python benchmarks/forward_training.py [--data PATH] [--decimate 5] [--epochs 80] [--frequency 0.38]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from mrcascade.data import DamperData, read_parquet
from mrcascade.identification.bpnet import LMSettings, normalised_mse, train_adam, train_lm
from mrcascade.identification.features import FORWARD_INPUTS, contiguous_split, forward_features, free_run
from mrcascade.identification.free_run_training import Trajectories, free_run_mse, train_free_run
from mrcascade.metrics import nrmse

ROOT = Path(__file__).resolve().parents[1]


def per_test_nrmse(frame, predicted, frequency: float) -> list[tuple[str, float]]:
    y = frame["force_N"].to_numpy()
    out = []
    for test_id, idx in frame.groupby("test_id", sort=False).indices.items():
        if np.isclose(frame["frequency_Hz"].iloc[idx[0]], frequency):
            out.append((test_id, nrmse(predicted[idx], y[idx])))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=str(ROOT / "results" / "data" / "room.parquet"))
    ap.add_argument("--decimate", type=int, default=5, help="keep every n-th sample (5: 200 Hz from 1 kHz)")
    ap.add_argument("--epochs", type=int, default=80, help="free-run LM epochs")
    ap.add_argument("--frequency", type=float, default=0.38, help="stroke frequency of the per-test table [Hz]")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    room = read_parquet(args.data)
    f = room.frame[room.frame["kind"] == "sine"]
    f = f.groupby("test_id", sort=False).nth(slice(None, None, args.decimate)).reset_index(drop=True)
    data = DamperData(f, args.data)
    split = contiguous_split(data, 0.75, 4)
    X, y = forward_features(data.frame), data.frame["force_N"].to_numpy()
    Xtr, ytr, Xte, yte = X[split.train], y[split.train], X[split.test], y[split.test]
    print(f"{len(data.test_ids)} tests, {len(y)} samples, model rate {1000 / args.decimate:g} Hz")

    lm = train_lm(Xtr, ytr, n_hidden=12, seed=args.seed, settings=LMSettings(max_epochs=200), X_val=Xte, y_val=yte,
                  input_names=FORWARD_INPUTS, output_name="force_N")  # fmt: skip
    adam = train_adam(Xtr, ytr, n_hidden=12, seed=args.seed, epochs=lm.epochs, X_val=Xte, y_val=yte,
                      input_names=FORWARD_INPUTS, output_name="force_N")  # fmt: skip
    rows = [
        ("one-step LM: epochs / wall time", f"{lm.epochs} / {lm.wall_time_s:.1f} s ({lm.stop_reason})"),
        ("one-step LM: normalised MSE train / test", f"{lm.train_mse:.3g} / {lm.val_mse:.3g}"),
        ("Adam, same epochs: wall time", f"{adam.wall_time_s:.1f} s"),
        ("Adam, same epochs: normalised MSE train / test",
         f"{adam.train_mse:.3g} / {normalised_mse(adam.network, Xte, yte):.3g}"),
    ]  # fmt: skip
    drift = per_test_nrmse(data.frame, free_run(lm.network, data.frame), args.frequency)

    tr = Trajectories.from_frame(data.frame[split.train].reset_index(drop=True))
    te = Trajectories.from_frame(data.frame[split.test].reset_index(drop=True))
    t0 = time.perf_counter()
    fr = train_free_run(lm.network, tr, LMSettings(max_epochs=args.epochs, max_fail=10**6))
    rows += [
        ("free-run LM: epochs / wall time", f"{fr.epochs} / {time.perf_counter() - t0:.1f} s ({fr.stop_reason})"),
        ("free-run LM: free-run normalised MSE train / test",
         f"{fr.train_mse:.3g} / {free_run_mse(fr.network, te):.3g}"),
    ]  # fmt: skip
    after = per_test_nrmse(data.frame, free_run(fr.network, data.frame), args.frequency)
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
    print(f"\nfree-run NRMSE per test at {args.frequency:g} Hz (whole tests from their first measured force)")
    print(f"{'test':<24}{'one-step trained':>18}{'free-run trained':>18}")
    for (test_id, a), (_, b) in zip(drift, after, strict=True):
        print(f"{test_id:<24}{a:>18.4f}{b:>18.4f}")


if __name__ == "__main__":
    main()
