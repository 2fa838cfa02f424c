"""Speed of the Monte Carlo seeds on the seat rig: batched runs against one run per call.

Runs the cascade on the random road at room temperature for ``--runs`` seeds, each on its own testbed drawn
from the calibration's uncertainty and with its own load-cell noise, as the shard jobs run them
(``monte_carlo.batch_runs`` runs per compiled call, parallel over runs on numba's threads), and prints

(a) the batched run-steps per second (runs x steps / wall time), best of ``--repeats``;
(b) the same seeds one run per call, on the first ``--serial-runs`` of them (the rate, not the total, is
    compared), best of ``--repeats``;
(c) the ratio (a) / (b), and the numba thread count.

A warm-up call compiles (or loads) the kernel first. Needs the workflow's testbed, models and calibration
uncertainty (``snakemake results/testbed/calibration_uncertainty.json``).

Usage::

    python benchmarks/monte_carlo.py [--runs N] [--serial-runs M] [--controller NAME] [--repeats R]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numba
import numpy as np

from mrcascade.config import load_config
from mrcascade.identification.hammerstein import load_linear_block
from mrcascade.seat.experiments import RigSetup, build_roads
from mrcascade.seat.seeds import seed_testbeds
from mrcascade.settings import Settings
from mrcascade.stages.identification import forward_network, inverse_network
from mrcascade.testbed.rig import Testbed
from mrcascade.testbed.uncertainty import ParameterUncertainty

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
NEEDED = ("testbed/calibrated_testbed.json", "testbed/calibration_uncertainty.json", "models/forward.npz",
          "models/inverse.npz", "models/linear_block.json")  # fmt: skip


def setup(config: dict) -> tuple[RigSetup, Settings]:
    missing = [p for p in NEEDED if not (RESULTS / p).is_file()]
    if missing:
        raise SystemExit(f"run the workflow first: missing {', '.join('results/' + p for p in missing)}")
    s = Settings.from_config(config)
    tb = Testbed.load(RESULTS / NEEDED[0])
    rig = RigSetup.build(tb, forward_network(RESULTS / NEEDED[2]), inverse_network(RESULTS / NEEDED[3]),
                         load_linear_block(RESULTS / NEEDED[4]), s.control, s.seat.rig_settings, s.simulation.loop,
                         s.model_sample_time_s)  # fmt: skip
    return rig, s


def rate(fn, runs: int, steps: int, repeats: int) -> float:
    """Run-steps per second of ``fn()``, best of ``repeats``."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return runs * steps / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--serial-runs", type=int, default=32)
    ap.add_argument("--controller", default="cascade")
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    config = load_config(args.config)
    rig, s = setup(config)
    seed = int(config["seed"])
    road = build_roads(s.seat.roads, s.control.rate_Hz, seed)["random"]
    base = rig.base_motion(road)
    steps = base.time_s.size
    seeds = list(range(args.runs))
    unc = ParameterUncertainty.load(RESULTS / NEEDED[1])
    beds = seed_testbeds(rig.testbed, unc, seed, seeds)
    noise = rig.noise([seed * 1000 + k for k in seeds], steps)
    temp = float(rig.testbed.thermal.ambient_C)
    batch = int(s.monte_carlo.batch_runs)
    outputs = ("force_meas", "f_des", "a_s", "stroke")

    def run(idx):
        return rig.run([base] * len(idx), args.controller, temp, noise[idx], testbeds=[beds[k] for k in idx],
                       outputs=outputs)  # fmt: skip

    run([0])  # compile or load the kernel
    batched = rate(lambda: [run(seeds[k : k + batch]) for k in range(0, args.runs, batch)], args.runs, steps,
                   args.repeats)  # fmt: skip
    m = min(args.serial_runs, args.runs)
    serial = rate(lambda: [run([k]) for k in range(m)], m, steps, args.repeats)
    print(json.dumps({"controller": args.controller, "road": "random", "steps_per_run": steps, "runs": args.runs,
                      "batch_runs": batch, "threads": numba.get_num_threads()}))  # fmt: skip
    print(f"batched ({args.runs} runs, {batch} per call): {batched / 1e6:8.2f} M run-steps/s")
    print(f"one run per call ({m} runs):        {serial / 1e6:8.2f} M run-steps/s")
    print(f"ratio batched / one by one:          {batched / serial:8.2f}")
    print(f"N = {args.runs} seeds of this experiment: {args.runs * steps / batched:.1f} s batched, "
          f"{args.runs * steps / serial:.1f} s one by one")  # fmt: skip


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
