"""Speed of the virtual testbed.

Prints one table with

(a) the simulated seconds per wall-clock second of ``Testbed.respond`` over the
    full default protocol (sinusoids and current steps), best of 3 after a
    warm-up call that compiles the kernel;
(b) the wall time of ``generate_protocol`` for the room condition, sensor
    processing included;
(c) a baseline: the same physics (six states, continuous temperature ODE)
    integrated by ``scipy.integrate.solve_ivp`` (LSODA, rtol 1e-6) for one
    representative test (1.66 Hz, 1 A), against the compiled kernel on that
    same test, with the speed ratio and the largest force difference;
(d) the number of threads numba uses.

Usage::

    python benchmarks/testbed_speed.py [--config PATH]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import numba
import numpy as np

from mrcascade.config import load_config
from mrcascade.protocol import generate_protocol, protocol_excitations, sine_test_id
from mrcascade.settings import ProtocolSettings, from_mapping
from mrcascade.signals import Excitation, sine_stroke
from mrcascade.testbed import kernel
from mrcascade.testbed.reference import STATE_SCALES, reference_response
from mrcascade.testbed.rig import Testbed

ROOT = Path(__file__).resolve().parents[1]


def best_of(n: int, fn):
    """Smallest wall time of ``n`` calls of ``fn`` [s] and the last result."""
    best, out = math.inf, None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def simulated_duration(excitations) -> float:
    return float(sum(e.time_s[-1] - e.time_s[0] for e in excitations))


def scipy_response(tb: Testbed, exc: Excitation, rtol: float = 1e-6) -> tuple[np.ndarray, int]:
    """Force after the lag [N] at the samples of a constant-current sinusoidal test, by LSODA
    (the package's reference solution), and the number of right-hand-side evaluations.

    The piston motion is the analytic ``x = A sin(2 pi f t)`` of the test (its ``meta``).
    """
    amp = exc.meta["amplitude_m"]
    w = 2 * math.pi * exc.meta["frequency_Hz"]
    n = len(exc.time_s)
    states, _, nfev = reference_response(
        tb, exc, lambda t: amp * math.sin(w * t), lambda t: amp * w * math.cos(w * t),
        [(0, n - 1, float(exc.current_cmd_A[0]))], rtol=rtol, atol=rtol * STATE_SCALES,
    )  # fmt: skip
    return states[:, 2], nfev


def kernel_substeps(tb: Testbed, exc: Excitation) -> int:
    """Number of RK4 substeps the kernel takes on ``exc`` (the rule of ``kernel.advance_sample``)."""
    ig = tb.integration
    nt = np.ceil(np.diff(exc.time_s) / ig.max_step_s)
    nx = np.ceil(np.abs(np.diff(exc.displacement_m)) / ig.max_travel_m)
    return int(np.maximum(1, np.maximum(nt, nx)).sum())


def raw_kernel(tb: Testbed, excitations, T0: float):
    """The compiled batch call alone, without the DataFrame assembly of ``respond``."""
    lengths = np.array([len(e.time_s) for e in excitations])
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    cat = [np.concatenate([getattr(e, k) for e in excitations]).astype(float)
           for k in ("time_s", "displacement_m", "velocity_m_s", "current_cmd_A")]  # fmt: skip
    P = np.tile(tb.kernel_vector(), (len(excitations), 1))
    out = np.empty((offsets[-1], kernel.N_OUT))

    def call():
        kernel.simulate_batch(offsets, *cat, P, np.full(len(excitations), T0), out)
        return out

    return call


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(ROOT / "config" / "config.yaml"), help="workflow config (YAML)")
    args = parser.parse_args()

    cfg = load_config(args.config)
    tb = Testbed.from_config(cfg["testbed"])
    rate = cfg["testbed"]["sensors"]["rate_Hz"]
    T_amb = tb.thermal.ambient_C
    rows: list[tuple[str, str]] = []

    # Warm-up: compile (or load the cached) kernel on a short record.
    t0 = time.perf_counter()
    tb.respond([sine_stroke("warmup", 1.0, 0.01, 0.5, 0.1, rate)])
    rows.append(("warm-up call (compile or cache load)", f"{time.perf_counter() - t0:8.2f} s"))

    # (a) the full protocol through respond().
    protocol = from_mapping(ProtocolSettings, cfg["protocol"], "protocol")
    exc = protocol_excitations(protocol, rate, cfg["seed"])
    sim_s = simulated_duration(exc)
    n_samples = sum(len(e.time_s) for e in exc)
    wall, _ = best_of(3, lambda: tb.respond(exc, T_amb))
    rows.append(("protocol: tests / samples", f"{len(exc)} / {n_samples}"))
    rows.append(("protocol: simulated time", f"{sim_s:8.1f} s"))
    rows.append(("(a) respond(), best of 3", f"{wall:8.3f} s"))
    rows.append(("(a) simulated s per wall-clock s", f"{sim_s / wall:8.1f}"))

    # (b) generate_protocol, sensors included (one call; the kernel is warm).
    t0 = time.perf_counter()
    data = generate_protocol(tb, protocol, "room", cfg["seed"], T_amb)
    wall_gen = time.perf_counter() - t0
    rows.append(("(b) generate_protocol('room')", f"{wall_gen:8.3f} s  ({len(data.frame)} rows)"))

    # (c) one representative test: scipy LSODA against the compiled kernel.
    f_rep, i_rep = 1.66, 1.0
    test_id = sine_test_id(f_rep, i_rep)
    # Built without the protocol's ramp-in, so that the reference can use the analytic sine.
    sine = cfg["protocol"]["sine"]
    speeds = dict(zip(sine["frequencies_Hz"], sine["peak_speeds_m_s"], strict=True))
    v = speeds.get(f_rep, max(sine["peak_speeds_m_s"]))
    rep = sine_stroke(test_id, f_rep, v / (2 * math.pi * f_rep), i_rep, sine["cycles"], rate)
    rep_s = simulated_duration([rep])
    wall_scipy, (q_scipy, nfev) = best_of(1, lambda: scipy_response(tb, rep))
    wall_respond, resp = best_of(3, lambda: tb.respond([rep], T_amb))
    wall_kernel, _ = best_of(3, raw_kernel(tb, [rep], T_amb))
    q_kernel = resp.frame["force_true_N"].to_numpy()
    rows.append((f"(c) test {test_id}", f"{rep_s:8.2f} s simulated, {len(rep.time_s)} samples"))
    rows.append(("(c) scipy solve_ivp LSODA rtol 1e-6", f"{wall_scipy:8.4f} s  ({nfev} rhs evaluations)"))
    rows.append(("(c) compiled kernel, respond()", f"{wall_respond:8.4f} s  ({kernel_substeps(tb, rep)} RK4 substeps)"))
    rows.append(("(c) compiled kernel, simulate_batch", f"{wall_kernel:8.4f} s"))
    rows.append(("(c) speed ratio scipy / respond()", f"{wall_scipy / wall_respond:8.1f} x"))
    rows.append(("(c) speed ratio scipy / simulate_batch", f"{wall_scipy / wall_kernel:8.1f} x"))
    rows.append(("(c) max |force difference|", f"{np.abs(q_scipy - q_kernel).max():8.3f} N"))

    # (d) threads.
    try:
        layer = numba.threading_layer()
    except ValueError:
        layer = "not initialised"
    rows.append(("(d) numba threads (get_num_threads)", f"{numba.get_num_threads()}"))
    rows.append(("(d) NUMBA_NUM_THREADS / os.cpu_count", f"{numba.config.NUMBA_NUM_THREADS} / {os.cpu_count()}"))
    rows.append(("(d) numba threading layer", layer))

    width = max(len(k) for k, _ in rows)
    print(f"testbed speed ({Path(args.config).name}, {rate:g} Hz DAQ rate)")
    print("-" * (width + 40))
    for k, v in rows:
        print(f"{k:<{width}}  {v}")


if __name__ == "__main__":
    main()
