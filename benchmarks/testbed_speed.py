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
from scipy.integrate import solve_ivp

from mrcascade.config import load_config
from mrcascade.protocol import generate_protocol, protocol_excitations, sine_test_id
from mrcascade.signals import Excitation, sine_stroke
from mrcascade.testbed import kernel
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
    """Force after the lag [N] at the samples of a constant-current sinusoidal test, by LSODA,
    and the number of right-hand-side evaluations.

    The piston motion is the analytic ``x = A sin(2 pi f t)`` of the test (its ``meta``).
    """
    d, th, fd = tb.damper, tb.thermal, tb.force_dynamics
    tau = tb.driver.time_constant_s
    wn, zeta, kdc = fd.natural_frequency_rad_s, fd.damping_ratio, fd.dc_gain
    amp = exc.meta["amplitude_m"]
    w = 2 * math.pi * exc.meta["frequency_Hz"]
    i_cmd = float(exc.current_cmd_A[0])

    def damper(t, s):
        y, z, _, _, i, T = s
        x, v = amp * math.sin(w * t), amp * w * math.cos(w * t)
        dT = T - th.reference_C
        fy = max(th.yield_floor, 1.0 - th.yield_temp_coeff_1_K * dT)
        fv = math.exp(-th.viscous_temp_coeff_1_K * dT)
        g = d.i_sat * math.tanh(i / d.i_sat)
        alpha, c0, c1 = (d.alpha_a + d.alpha_b * g) * fy, (d.c0_a + d.c0_b * g) * fv, (d.c1_a + d.c1_b * g) * fv
        ydot = (alpha * z + c0 * v + d.k0 * (x - y)) / (c0 + c1)
        return ydot, c1 * ydot + d.k1 * x + d.f0, v

    def rhs(t, s):
        _, z, q, qd, i, T = s
        ydot, F, v = damper(t, s)
        r = v - ydot
        az = abs(z)
        zdot = -d.gamma * abs(r) * z * az ** (d.n - 1) - d.beta * r * az**d.n + d.A * r
        qdd = wn**2 * (kdc * F - q) - 2 * zeta * wn * qd
        r_coil = th.coil_resistance_ohm * (1 + th.coil_temp_coeff_1_K * (T - th.reference_C))
        Tdot = (i * i * r_coil + F * v - (T - th.ambient_C) / th.thermal_resistance_K_W) / th.heat_capacity_J_K
        return [ydot, zdot, qd, qdd, (i_cmd - i) / tau, Tdot]

    t = exc.time_s
    s0 = np.array([0.0, 0.0, 0.0, 0.0, i_cmd, th.ambient_C])
    s0[2] = kdc * damper(t[0], s0)[1]
    # Absolute tolerances: rtol times the scale of each state (m, m, N, N/s, A, degC).
    atol = rtol * np.array([0.05, 3e-3, 5e3, 1e6, 1.0, 100.0])
    sol = solve_ivp(rhs, (t[0], t[-1]), s0, method="LSODA", t_eval=t, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y[2], sol.nfev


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
    exc = protocol_excitations(cfg["protocol"], rate, cfg["seed"])
    sim_s = simulated_duration(exc)
    n_samples = sum(len(e.time_s) for e in exc)
    wall, _ = best_of(3, lambda: tb.respond(exc, T_amb))
    rows.append(("protocol: tests / samples", f"{len(exc)} / {n_samples}"))
    rows.append(("protocol: simulated time", f"{sim_s:8.1f} s"))
    rows.append(("(a) respond(), best of 3", f"{wall:8.3f} s"))
    rows.append(("(a) simulated s per wall-clock s", f"{sim_s / wall:8.1f}"))

    # (b) generate_protocol, sensors included (one call; the kernel is warm).
    t0 = time.perf_counter()
    data = generate_protocol(tb, cfg["protocol"], "room", cfg["seed"], T_amb)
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
