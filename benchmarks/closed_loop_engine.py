"""Speed of the closed-loop engine.

Prints, for the cascade (triple-step law, model observer, inverse and forward networks) at the
configured control rate (10 kHz), the networks trained at the configured model rate (DAQ 1 kHz /
``identification.decimate``) and run as ``simulation.network_update`` and ``simulation.band_limit`` say:

(a) the wall time of a call and of its kernel (the call less the set-up time of a one-sample call),
    and the kernel's control steps per second, for one 10 s run, best of 3 after a warm-up call that
    compiles (or loads) the kernel;
(b) the same for a batch of 16 runs (different excitations), over the runs' total steps;
(c) a baseline: a per-step Python loop calling ``torch.nn.Sequential`` copies of the networks, for a
    shorter horizon (0.2 s), its steps per second, the largest difference from the kernel's force
    over that horizon, and the speed ratio kernel / baseline (single run);
(d) the number of threads numba uses.

The networks and the linear block come from ``results/models`` when the workflow has written them,
otherwise random networks and the paper's linear block are used.

Usage::

    python benchmarks/closed_loop_engine.py [--config PATH] [--duration S] [--baseline-duration S]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numba
import numpy as np
import torch

from mrcascade.config import load_config
from mrcascade.control.engine import simulate_closed_loop
from mrcascade.control.observer import observer_gain, zoh_matrices
from mrcascade.control.triple_step import PlantModel, TripleStepGains, TripleStepLaw, triple_step_update
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.features import FORWARD_INPUTS
from mrcascade.identification.hammerstein import load_linear_block
from mrcascade.identification.inverse import INVERSE_INPUTS, INVERSE_OUTPUT
from mrcascade.identification.linear_block import SecondOrder
from mrcascade.identification.scaling import MinMaxScaler

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "results" / "models"
DAQ_RATE_HZ = 1000.0


def random_networks(q: int = 12, seed: int = 0) -> tuple[BPNetwork, BPNetwork]:
    """Random 4-q-1 forward and inverse networks scaled to the damper's ranges."""
    rng = np.random.default_rng(seed)
    fwd = BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.4 * rng.normal(size=q), 0.5,
        MinMaxScaler(np.array([0.0, -0.055, -0.53, -4700.0]), np.array([1.0, 0.055, 0.53, 4900.0])),
        MinMaxScaler(np.array([-4700.0]), np.array([4900.0])), FORWARD_INPUTS, "force_N",
    )  # fmt: skip
    inv = BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.4 * rng.normal(size=q), 0.5,
        MinMaxScaler(np.array([-0.055, -0.53, -4300.0, 0.0]), np.array([0.055, 0.53, 5200.0, 1.0])),
        MinMaxScaler(np.array([0.0]), np.array([1.0])), INVERSE_INPUTS, INVERSE_OUTPUT,
    )  # fmt: skip
    return fwd, inv


def load_models() -> tuple[BPNetwork, BPNetwork, SecondOrder, str]:
    """The workflow's networks and linear block if present, else random networks and the paper's block."""
    files = [MODELS / "forward.npz", MODELS / "inverse.npz", MODELS / "linear_block.json"]
    if all(f.exists() for f in files):
        try:
            return BPNetwork.load(files[0]), BPNetwork.load(files[1]), load_linear_block(files[2]), "results/models"
        except ValueError as err:
            print(f"could not read the workflow's models ({err}); using random networks")
    wn = math.sqrt(579900.0)
    return (*random_networks(), SecondOrder(wn, 671.5 / (2 * wn), 579800 / 579900), "random")


def excitations(n: int, dt: float, n_runs: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Sinusoidal motion and references, shape (n_runs, n), one frequency pair per run."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    w = 2 * np.pi * rng.uniform(0.5, 2.0, (n_runs, 1))
    wr = 2 * np.pi * rng.uniform(1.0, 5.0, (n_runs, 1))
    amp = rng.uniform(500.0, 2000.0, (n_runs, 1))
    return {
        "displacement_m": 0.03 * np.sin(w * t), "velocity_m_s": 0.03 * w * np.cos(w * t),
        "y_ref_N": amp * np.sin(wr * t), "dy_ref_N_s": amp * wr * np.cos(wr * t),
        "ddy_ref_N_s2": -amp * wr**2 * np.sin(wr * t), "noise_N": np.zeros((n_runs, n)),
    }  # fmt: skip


def torch_module(net: BPNetwork) -> torch.nn.Sequential:
    """A float64 ``Linear-Tanh-Linear`` copy of ``net`` in physical units (scalers folded in)."""
    f = net.folded
    m = torch.nn.Sequential(torch.nn.Linear(4, net.n_hidden), torch.nn.Tanh(), torch.nn.Linear(net.n_hidden, 1))
    m = m.double()
    with torch.no_grad():
        m[0].weight.copy_(torch.from_numpy(f.W1))
        m[0].bias.copy_(torch.from_numpy(f.b1))
        m[2].weight.copy_(torch.from_numpy(f.w2[None, :]))
        m[2].bias.fill_(f.b2)
    return m.eval()


def python_loop(fwd, inv, linear, law, n_factor, ex, i_range=(0.0, 1.0), update="delay_line", band=True):
    """The cascade with the model observer, one control step at a time in Python, networks in torch.

    ``update`` and ``band`` as the engine's ``network_update`` and ``band_limit``. Returns the plant
    force [N] of the first run.
    """
    tf, ti = torch_module(fwd), torch_module(inv)
    plant = PlantModel.from_second_order(linear)
    Ad, Bd = (a.tolist() for a in zoh_matrices(plant, law.dt))
    Ao, Bo = (a.tolist() for a in zoh_matrices(law.plant, law.dt))
    L = observer_gain(law).gain.tolist()
    coef = law.coefficients()
    c_p, c_o = plant.c, law.plant.c
    x, v, yr, dyr, ddyr = (ex[k][0].tolist() for k in ("displacement_m", "velocity_m_s", "y_ref_N",
                                                        "dy_ref_N_s", "ddy_ref_N_s2"))  # fmt: skip
    p1 = p2 = o1 = o2 = 0.0
    F, i_prev, sat, chi, e1_prev = 0.0, i_range[0], False, 0.0, yr[0]
    f_mem, i_mem = [F] * n_factor, [i_prev] * n_factor
    lo, hi = i_range
    out = []
    with torch.no_grad():
        for k in range(len(x)):
            y = c_p * p1
            u, _, _, _, chi, e1_prev = triple_step_update(coef, chi, e1_prev, yr[k], dyr[k], ddyr[k], o1, o2, y, sat)
            if update == "delay_line" or k % n_factor == 0:
                slot = k % n_factor if update == "delay_line" else 0
                f_prev, i_last = f_mem[slot], i_mem[slot]
                edge = None
                if band:
                    fa = float(tf(torch.tensor([lo, x[k], v[k], f_prev], dtype=torch.float64)))
                    fb = float(tf(torch.tensor([hi, x[k], v[k], f_prev], dtype=torch.float64)))
                    if u <= min(fa, fb):
                        edge = lo if fa <= fb else hi
                    elif u >= max(fa, fb):
                        edge = hi if fb >= fa else lo
                if edge is not None:
                    i_prev, sat = edge, True
                else:
                    raw = float(ti(torch.tensor([x[k], v[k], u, i_last], dtype=torch.float64)))
                    i_prev = min(max(raw, lo), hi)
                    sat = i_prev != raw
                F = float(tf(torch.tensor([i_prev, x[k], v[k], f_prev], dtype=torch.float64)))
                f_mem[slot], i_mem[slot] = F, i_prev
            out.append(y)
            innov = y - c_o * o1
            o1, o2 = (Ao[0][0] * o1 + Ao[0][1] * o2 + Bo[0] * F + L[0] * innov,
                      Ao[1][0] * o1 + Ao[1][1] * o2 + Bo[1] * F + L[1] * innov)  # fmt: skip
            p1, p2 = Ad[0][0] * p1 + Ad[0][1] * p2 + Bd[0] * F, Ad[1][0] * p1 + Ad[1][1] * p2 + Bd[1] * F
    return np.array(out)


def best_of(n: int, fn) -> float:
    """Smallest wall time of ``n`` calls of ``fn`` [s]."""
    best = math.inf
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "config.yaml")
    parser.add_argument("--duration", type=float, default=10.0, help="kernel horizon [s]")
    parser.add_argument("--baseline-duration", type=float, default=0.2, help="Python-loop horizon [s]")
    parser.add_argument("--batch", type=int, default=16, help="runs in the batch")
    args = parser.parse_args()

    full = load_config(args.config)
    cfg = full["control"]
    fwd, inv, linear, source = load_models()
    rate = float(cfg["rate_Hz"])
    dt = 1.0 / rate
    n_factor = round(rate / (DAQ_RATE_HZ / full["identification"]["decimate"]))
    law = TripleStepLaw(plant=PlantModel.from_second_order(linear), gains=TripleStepGains.from_mapping(cfg["gains"]),
                        dt=dt, form=cfg["law"]["form"], output_gain=cfg["law"]["output_gain"])  # fmt: skip

    sim = full["simulation"]
    update, band = sim["network_update"], bool(sim["band_limit"])

    def run(ex):
        return simulate_closed_loop(fwd, inv, linear, law, n_factor, **ex, network_update=update, band_limit=band)

    n = round(args.duration / dt)
    single = excitations(n, dt, 1)
    batch = excitations(n, dt, args.batch, seed=1)
    t_warm, _ = timed(lambda: run(excitations(10 * n_factor, dt, 2)))
    # set-up (validation, discretisation, observer design) of a call: a one-sample run
    t_setup_one = best_of(5, lambda: run(excitations(1, dt, 1)))
    t_setup_batch = best_of(5, lambda: run(excitations(1, dt, args.batch)))
    t_one = best_of(3, lambda: run(single))
    t_batch = best_of(3, lambda: run(batch))
    k_one, k_batch = t_one - t_setup_one, t_batch - t_setup_batch

    nb = round(args.baseline_duration / dt)
    short = {k: a[:, :nb] for k, a in single.items()}
    t_py, y_py = timed(lambda: python_loop(fwd, inv, linear, law, n_factor, short, update=update, band=band))
    diff = float(np.max(np.abs(y_py - run(short).y[0])))

    sps_one, sps_batch, sps_py = n / k_one, args.batch * n / k_batch, nb / t_py
    print(f"networks: {source}; control rate {rate:g} Hz, model rate {rate / n_factor:g} Hz (N = {n_factor}); "
          f"network update {update}, band limit {band}")  # fmt: skip
    print(f"warm-up call (compile or cache load): {t_warm:.2f} s; set-up per call {1e3 * t_setup_one:.1f} ms")
    print(f"{'case':<34}{'steps':>10}{'call [s]':>11}{'kernel [s]':>12}{'steps/s':>12}")
    rows = [(f"kernel, 1 run x {args.duration:g} s", n, t_one, k_one, sps_one),
            (f"kernel, {args.batch} runs x {args.duration:g} s", args.batch * n, t_batch, k_batch, sps_batch),
            (f"Python loop + torch, {args.baseline_duration:g} s", nb, t_py, t_py, sps_py)]  # fmt: skip
    for name, steps, call, kern, sps in rows:
        print(f"{name:<34}{steps:>10d}{call:>11.4f}{kern:>12.4f}{sps:>12.3e}")
    print(f"speed ratio kernel/Python (steps/s): {sps_one / sps_py:.0f} (1 run), {sps_batch / sps_py:.0f} (batch)")
    print(f"largest force difference kernel vs Python loop over {args.baseline_duration:g} s: {diff:.3e} N")
    print(f"numba threads: {numba.get_num_threads()}")


if __name__ == "__main__":
    main()
