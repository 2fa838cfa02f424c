"""Figures: plotting only, from files the computing rules wrote.

Styling comes from the repository's ``matplotlibrc`` (backend agg); every
figure function takes data and output paths and draws nothing else.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .data import DamperData, atomic_write


def save(fig, paths: Sequence[str | os.PathLike]) -> None:
    """Save ``fig`` to each path (format from the suffix), atomically, and close it."""
    for p in paths:
        p = Path(p)
        with atomic_write(p) as tmp:
            fig.savefig(
                tmp, format=p.suffix.lstrip("."), metadata={"CreationDate": None} if p.suffix == ".pdf" else None
            )
    plt.close(fig)


def last_cycle(test: pd.DataFrame, frequency_Hz: float) -> pd.DataFrame:
    """Rows of the last full stroke cycle of a sinusoidal test."""
    t = test["time_s"].to_numpy()
    return test[t >= t[-1] - 1.0 / frequency_Hz]


def fig02(room: DamperData, frequency_Hz: float, currents_A: Sequence[float], paths: Sequence[str]) -> None:
    """Fig. 2: force-stroke and force-velocity curves at one stroke frequency, one curve per current.

    Measured channels of the generated data (encoder displacement, filtered
    velocity, load-cell force), last stroke cycle of each test.
    """
    sine = room.frame[(room.frame["kind"] == "sine") & np.isclose(room.frame["frequency_Hz"], frequency_Hz)]
    fig, (ax_s, ax_v) = plt.subplots(1, 2, figsize=(9.0, 3.8), layout="constrained")
    cmap = plt.get_cmap("viridis")
    peak_speed = 0.0
    for k, i in enumerate(currents_A):
        test = sine[np.isclose(sine["current_level_A"], i)]
        if test.empty:
            raise ValueError(f"no sinusoidal test at {frequency_Hz} Hz and {i} A in {room.source}")
        cyc = last_cycle(test, frequency_Hz)
        color = cmap(k / max(1, len(currents_A) - 1))
        label = f"{i:.1f} A"
        ax_s.plot(cyc["displacement_m"] * 1e3, cyc["force_N"] * 1e-3, color=color, label=label)
        ax_v.plot(cyc["velocity_m_s"], cyc["force_N"] * 1e-3, color=color, label=label)
        peak_speed = max(peak_speed, float(np.abs(cyc["velocity_m_s"]).max()))
    ax_s.set(xlabel="Stroke / mm", ylabel="Damping force / kN", title="(a) Force-Stroke")
    ax_v.set(xlabel="Velocity / (m/s)", ylabel="Damping force / kN", title="(b) Force-Velocity")
    ax_v.legend(ncols=2, fontsize="small", loc="upper left")
    fig.suptitle(
        f"Virtual testbed, room temperature, {frequency_Hz:g} Hz stroke (peak speed {peak_speed:.3f} m/s)",
        fontsize="medium",
    )
    save(fig, paths)


def calibration_fit(fit: pd.DataFrame, table: pd.DataFrame, paths: Sequence[str]) -> None:
    """Force-velocity loops of every calibration file, measured against the calibrated testbed."""
    ids = list(dict.fromkeys(fit["test_id"]))
    ncol = 5
    nrow = int(np.ceil(len(ids) / ncol))
    fig, axs = plt.subplots(nrow, ncol, figsize=(2.6 * ncol, 2.2 * nrow), layout="constrained", squeeze=False)
    score = dict(zip(table["file"].str.removesuffix(".txt"), table["nrmse"], strict=True))
    for ax, tid in zip(axs.flat, ids, strict=False):
        rows = fit[fit["test_id"] == tid]
        half = rows.iloc[len(rows) // 2 :]
        ax.plot(half["velocity_m_s"], half["force_N"] * 1e-3, color="C0", lw=0.8, label="measured")
        ax.plot(half["velocity_m_s"], half["force_model_N"] * 1e-3, color="C3", lw=0.8, ls="--", label="testbed")
        ax.set_title(f"{tid}  NRMSE {score.get(tid, np.nan):.1%}", fontsize="small")
        ax.tick_params(labelsize="x-small")
    for ax in list(axs.flat)[len(ids) :]:
        ax.set_visible(False)
    axs.flat[0].legend(fontsize="x-small")
    fig.supxlabel("Velocity / (m/s)")
    fig.supylabel("Force / kN")
    fig.suptitle("Calibrated testbed against measured data (free run, second half of each record)", fontsize="medium")
    save(fig, paths)


def fig05(pred: pd.DataFrame, frequency_Hz: float, currents_A: Sequence[float], paths: Sequence[str]) -> None:
    """Fig. 5: force-displacement and force-velocity of the forward network against the data.

    Free-run output (each test from its first measured force, then the network's
    own previous output), last stroke cycle of each test at ``frequency_Hz``.
    """
    sel = pred[np.isclose(pred["frequency_Hz"], frequency_Hz)]
    fig, (ax_s, ax_v) = plt.subplots(1, 2, figsize=(9.0, 3.8), layout="constrained")
    for k, i in enumerate(currents_A):
        test = sel[np.isclose(sel["current_A"], i)]
        if test.empty:
            raise ValueError(f"no predictions at {frequency_Hz} Hz and {i} A")
        cyc = last_cycle(test, frequency_Hz)
        for ax, x, scale in ((ax_s, "displacement_m", 1e3), (ax_v, "velocity_m_s", 1.0)):
            ax.plot(cyc[x] * scale, cyc["force_N"] * 1e-3, color="C0", lw=1.0, label="data" if k == 0 else None)
            ax.plot(cyc[x] * scale, cyc["free_run_N"] * 1e-3, color="C3", lw=1.0, ls=":",
                    label="BP network, free run" if k == 0 else None)  # fmt: skip
    ax_s.set(xlabel="Displacement / mm", ylabel="Damping force / kN", title="(a) Force-displacement")
    ax_v.set(xlabel="Velocity / (m/s)", ylabel="Damping force / kN", title="(b) Force-velocity")
    ax_v.legend(fontsize="small", loc="upper left")
    fig.suptitle(
        f"Forward BP network (free run) against the virtual testbed, {frequency_Hz:g} Hz, "
        f"{len(currents_A)} currents {min(currents_A):g}-{max(currents_A):g} A",
        fontsize="medium",
    )
    save(fig, paths)
