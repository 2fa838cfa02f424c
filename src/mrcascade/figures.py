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


def hidden_layer_study(study: pd.DataFrame, paths: Sequence[str]) -> None:
    """Test NRMSE against the number of hidden neurons q, one step ahead and in free run; the free-run
    validation NRMSE the size is selected on, and the selected size."""
    fig, ax = plt.subplots(figsize=(5.5, 3.6), layout="constrained")
    q = study["n_hidden"]
    ax.plot(q, study["nrmse_one_step_trained_one_step"] * 100, "o-", label="one-step trained, one step ahead")
    ax.plot(q, study["nrmse_one_step_trained_free_run"] * 100, "s:", label="one-step trained, free run")
    ax.plot(q, study["nrmse_free_run_trained_free_run"] * 100, "^-", label="free-run trained, free run")
    ax.plot(q, study["nrmse_free_run_trained_free_run_validation"] * 100, "^--", color="C2", alpha=0.6, mfc="none",
            label="free-run trained, free run, validation")  # fmt: skip
    best = study[study["selected"].astype(bool)]
    ax.plot(best["n_hidden"], best["nrmse_free_run_trained_free_run_validation"] * 100, "o", ms=12, mfc="none",
            color="k", label=f"selected on validation: q = {int(best['n_hidden'].iloc[0])}")  # fmt: skip
    ax.set(xlabel="Hidden neurons q", ylabel="NRMSE / %", yscale="log", xticks=list(q),
           title="Forward network: error against q (test; validation dashed)")  # fmt: skip
    ax.legend(fontsize="small")
    save(fig, paths)


def fig06(ablation: pd.DataFrame, forward: pd.DataFrame, frequency_Hz: float, current_A: float,
          paths: Sequence[str]) -> None:  # fmt: skip
    """Fig. 6: modelling error (a) without and (b) with the previous-force input, one test, last cycle.

    (a) is the 3-input network (no feedback: its output is its free run); (b) the
    4-input network in free run (its own previous output fed back).
    """

    def pick(df):
        t = df[np.isclose(df["frequency_Hz"], frequency_Hz) & np.isclose(df["current_A"], current_A)]
        if t.empty:
            raise ValueError(f"no predictions at {frequency_Hz} Hz and {current_A} A")
        return last_cycle(t, frequency_Hz)

    a, b = pick(ablation), pick(forward)
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.0), sharex=True, sharey=True, layout="constrained")
    for ax, cyc, col, title in ((axes[0], a, "static_N", "(a) Without the damping force at the previous sample"),
                                (axes[1], b, "free_run_N", "(b) With the damping force at the previous sample, "
                                 "free run")):  # fmt: skip
        t = cyc["time_s"] - cyc["time_s"].iloc[0]
        err = (cyc[col] - cyc["force_N"]) * 1e-3
        ax.plot(t, err, color="C3", lw=1.0)
        ax.set(ylabel="Modelling error / kN", title=title)
        ax.text(0.99, 0.95, f"RMS {np.sqrt(np.mean(err**2)):.3f} kN, max {np.max(np.abs(err)):.3f} kN",
                transform=ax.transAxes, ha="right", va="top", fontsize="small")  # fmt: skip
    axes[1].set_xlabel("Time in the last cycle / s")
    fig.suptitle(f"Forward network error, {frequency_Hz:g} Hz, {current_A:g} A", fontsize="medium")
    save(fig, paths)


def fig07(pred: pd.DataFrame, paths: Sequence[str]) -> None:
    """Fig. 7: Hammerstein model (free run and one step ahead) against the testbed force at every current, and
    the error of each mode (the paper does not say which it shows, ERRATA.md E34)."""
    fig, (ax_f, ax_e, ax_o) = plt.subplots(3, 1, figsize=(8.0, 7.4), sharex=True, layout="constrained")
    for k, (_, test) in enumerate(pred.groupby("test_id", sort=False)):
        t = test["time_s"]
        ax_f.plot(t, test["force_N"] * 1e-3, color="C3", lw=1.0, label="testbed" if k == 0 else None)
        ax_f.plot(t, test["hammerstein_N"] * 1e-3, color="C0", lw=1.0, ls=":",
                  label="Hammerstein model, free run" if k == 0 else None)  # fmt: skip
        ax_f.plot(t, test["one_step_N"] * 1e-3, color="C2", lw=0.8, ls="--",
                  label="Hammerstein model, one step ahead" if k == 0 else None)  # fmt: skip
        ax_e.plot(t, (test["hammerstein_N"] - test["force_N"]) * 1e-3, lw=0.8)
        ax_o.plot(t, (test["one_step_N"] - test["force_N"]) * 1e-3, lw=0.8)
    currents = sorted(pred["current_level_A"].unique())
    ax_f.set(ylabel="Damping force / kN",
             title=f"(a) Damping force, {len(currents)} currents {currents[0]:g}-{currents[-1]:g} A")  # fmt: skip
    fig.legend(*ax_f.get_legend_handles_labels(), loc="outside upper center", ncols=3, fontsize="small")
    ax_e.set(ylabel="Error / kN", title="(b) Model error in free run (one line per current)")
    ax_o.set(xlabel="Time / s", ylabel="Error / kN",
             title="(c) Model error one step ahead: the measured previous force as input")  # fmt: skip
    save(fig, paths)


def fig09(pred: pd.DataFrame, test_id: str, paths: Sequence[str]) -> None:
    """Fig. 9: forward network in series with the inverse network tracking a desired force.

    The held-out segments of one test (``{test_id}/b{block}``), each at its own time.
    """
    sel = pred[pred["test_id"].str.startswith(f"{test_id}/")]
    if sel.empty:
        raise ValueError(f"no tracking segments of test {test_id!r}")
    fig, (ax_f, ax_e, ax_i) = plt.subplots(3, 1, figsize=(8.0, 7.0), sharex=True, layout="constrained")
    for k, (_, seg) in enumerate(sel.groupby("test_id", sort=False)):
        t = seg["time_s"]
        ax_f.plot(t, seg["desired_N"] * 1e-3, color="C3", lw=1.0, label="desired" if k == 0 else None)
        ax_f.plot(t, seg["force_N"] * 1e-3, color="C0", lw=1.0, ls=":",
                  label="model with inverse compensation" if k == 0 else None)  # fmt: skip
        ax_e.plot(t, (seg["force_N"] - seg["desired_N"]) * 1e-3, color="C3", lw=0.8)
        ax_i.plot(
            t, seg["current_true_A"], color="0.4", lw=1.0, label="current behind the desired force" if k == 0 else None
        )
        ax_i.plot(t, seg["current_A"], color="C0", lw=1.0, ls=":", label="inverse network" if k == 0 else None)
    ax_f.set(ylabel="Damping force / kN", title=f"(a) Force tracking, held-out segments of {test_id}")
    ax_f.legend(fontsize="small", loc="upper right")
    ax_e.set(ylabel="Error / kN", title="(b) Tracking error")
    ax_i.set(xlabel="Time / s", ylabel="Current / A", title="(c) Current")
    ax_i.legend(fontsize="small", loc="upper right")
    save(fig, paths)


def tracking(series: pd.DataFrame, signal: str, title: str, paths: Sequence[str]) -> None:
    """Figs. 11-12: desired and output force of the cascade, and the tracking error.

    Panel (a) also shades the force band the damper can reach along the piston motion; panel (b) shows
    the open-loop inverse model's error (OLC-IM) beside the cascade's.
    """
    runs = {c: series[series["test_id"] == f"{signal}/{c}"] for c in ("cascade", "olc_im")}
    if runs["cascade"].empty:
        raise ValueError(f"no cascade run of signal {signal!r}")
    cas = runs["cascade"]
    t = cas["time_s"].to_numpy()
    fig, (ax_f, ax_e) = plt.subplots(2, 1, figsize=(8.0, 5.5), sharex=True, layout="constrained")
    ax_f.fill_between(t, cas["band_low_N"] * 1e-3, cas["band_high_N"] * 1e-3, color="0.9", lw=0,
                      label="achievable (0-1 A)")  # fmt: skip
    ax_f.plot(t, cas["force_ref_N"] * 1e-3, color="C3", lw=1.2, label="desired")
    ax_f.plot(t, cas["force_N"] * 1e-3, color="C0", lw=1.2, ls=":", label="cascaded control")
    ax_f.set(ylabel="Damping force / kN", title=f"(a) {title}")
    ax_f.legend(fontsize="small", loc="upper right", ncols=3)
    if not runs["olc_im"].empty:
        ax_e.plot(t, runs["olc_im"]["error_N"] * 1e-3, color="0.6", lw=0.8, label="OLC-IM")
    ax_e.plot(t, cas["error_N"] * 1e-3, color="C0", lw=1.0, label="cascaded control")
    ax_e.set(xlabel="Time / s", ylabel="Error / kN", title="(b) Tracking error")
    ax_e.legend(fontsize="small", loc="upper right")
    save(fig, paths)


def five_frequency(table: pd.DataFrame, paths: Sequence[str]) -> None:
    """Max error, error percentage and MSE of the sinusoidal reference against frequency, per controller."""
    fig, axes = plt.subplots(1, 3, figsize=(10.0, 3.4), layout="constrained")
    for c, sel in table.groupby("controller", sort=False):
        sel = sel.sort_values("frequency_Hz")
        for ax, col in zip(axes, ("max_error_kN", "error_pct", "mse_kN2"), strict=True):
            ax.plot(sel["frequency_Hz"], sel[col], marker="o", **_style(c))
    for ax, ylabel in zip(axes, ("Max error / kN", "Error percentage / %", "MSE / kN$^2$"), strict=True):
        ax.set(xscale="log", xlabel="Reference frequency / Hz", ylabel=ylabel)
    axes[2].set_yscale("log")
    axes[0].legend(fontsize="small")
    save(fig, paths)


def _style(lower: str) -> dict:
    """Label, line style and color of a lower-level controller, from its registry entry."""
    from .control.lower import style

    return style(lower)


def seat_tracking(series: pd.DataFrame, roads: Sequence[str], condition: str, title: str,
                  paths: Sequence[str]) -> None:  # fmt: skip
    """Figs. 14-15: desired and output damping force of both controllers, one panel per road."""
    fig, axes = plt.subplots(len(roads), 1, figsize=(8.0, 3.0 * len(roads)), layout="constrained", squeeze=False)
    for ax, road, letter in zip(axes[:, 0], roads, "abcdef", strict=False):
        for lower in ("cascade", "olc_im"):
            run = series[series["test_id"] == f"{condition}/{road}/{lower}"]
            if run.empty:
                raise ValueError(f"no run {condition}/{road}/{lower}")
            style = _style(lower)
            if lower == "cascade":
                ax.plot(run["time_s"], run["force_desired_N"] * 1e-3, color="C1", lw=1.0, label="desired (cascade run)")
            ax.plot(run["time_s"], run["force_N"] * 1e-3, color=style["color"], ls=style["ls"], lw=1.0,
                    label=style["label"])  # fmt: skip
        ax.set(ylabel="Damping force / kN", title=f"({letter}) {road} road")
        ax.legend(fontsize="small", loc="upper right", ncols=3)
    axes[-1, 0].set_xlabel("Time / s")
    fig.suptitle(title)
    save(fig, paths)


def seat_bumps(series: pd.DataFrame, road: str, condition: str, title: str, paths: Sequence[str]) -> None:
    """Figs. 16-17: road, seat acceleration, damping force against desired, suspension stroke."""
    fig, axes = plt.subplots(4, 1, figsize=(8.0, 9.0), sharex=True, layout="constrained")
    runs = {
        lower: series[series["test_id"] == f"{condition}/{road}/{lower}"] for lower in ("cascade", "olc_im", "passive")
    }
    if any(r.empty for r in runs.values()):
        raise ValueError(f"missing runs of {condition}/{road}")
    ref = runs["cascade"]
    axes[0].plot(ref["time_s"], ref["road_m"], color="0.3", lw=1.0, label="road")
    axes[0].plot(ref["time_s"], ref["base_displacement_m"], color="0.6", lw=1.0, ls="--", label="cab floor")
    for lower, run in runs.items():
        st = _style(lower)
        axes[1].plot(run["time_s"], run["seat_acceleration_m_s2"], color=st["color"], ls=st["ls"], lw=1.0,
                     label=st["label"])  # fmt: skip
        axes[3].plot(run["time_s"], run["stroke_m"] * 1e3, color=st["color"], ls=st["ls"], lw=1.0, label=st["label"])
        if lower != "passive":
            axes[2].plot(run["time_s"], run["force_N"] * 1e-3, color=st["color"], ls=st["ls"], lw=1.0,
                         label=st["label"])  # fmt: skip
            axes[2].plot(run["time_s"], run["force_desired_N"] * 1e-3, color="C4", ls=":", lw=0.8,
                         label=f"desired ({st['label']} run)")  # fmt: skip
    axes[0].set(ylabel="Height / m", title="(a) Road and cab floor")
    axes[1].set(ylabel="Seat acc. / m s$^{-2}$", title="(b) Seat acceleration")
    axes[2].set(ylabel="Force / kN", title="(c) Damping force")
    axes[3].set(xlabel="Time / s", ylabel="Stroke / mm", title="(d) Suspension stroke")
    for ax in axes:
        ax.legend(fontsize="x-small", loc="upper right", ncols=2)
    fig.suptitle(title)
    save(fig, paths)


def temperature_sweep(table: pd.DataFrame, paths: Sequence[str]) -> None:
    """Force-tracking MSE and max error of both controllers against the damper temperature."""
    fig, (ax_m, ax_e) = plt.subplots(1, 2, figsize=(9.0, 3.4), layout="constrained")
    for lower, sel in table.groupby("controller", sort=False):
        st = _style(lower)
        ax_m.plot(sel["temperature_C"], sel["mse_kN2"], marker="o", color=st["color"], ls=st["ls"], label=st["label"])
        ax_e.plot(sel["temperature_C"], sel["max_error_kN"], marker="o", color=st["color"], ls=st["ls"],
                  label=st["label"])  # fmt: skip
    ax_m.set(xlabel="Damper temperature / °C", ylabel="MSE / kN$^2$", yscale="log")
    ax_e.set(xlabel="Damper temperature / °C", ylabel="Max error / kN")
    ax_m.legend(fontsize="small")
    save(fig, paths)


def paper_comparison(comparison: pd.DataFrame, paths: Sequence[str]) -> None:
    """Every paper number's ratio ours / paper on a log axis, grouped by table, the 2x and 3x bands
    shaded; measured rows in the left panel, rows that agree by construction, a printed erratum or an alternative
    reading of a measured number in the right one."""
    comp = comparison[comparison["ours"].notna()].copy()
    comp["group"] = comp["source"].str.replace(r"\s*\(.*$", "", regex=True)
    panels = [("measured", comp[comp["kind"] == "measured"]), ("by construction / erratum / other reading",
              comp[comp["kind"] != "measured"])]  # fmt: skip
    heights = [max(1, len(p)) for _, p in panels]
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 0.26 * max(heights) + 1.6), layout="constrained", sharex=True)
    styles = {"measured": ("o", "C0"), "by_construction": ("s", "0.45"), "erratum": ("X", "C3"),
              "alternative_reading": ("D", "C1")}  # fmt: skip
    for ax, (title, rows) in zip(axes, panels, strict=True):
        ax.axvspan(1 / 3, 3, color="C2", alpha=0.10, lw=0, label="within 3x")
        ax.axvspan(1 / 2, 2, color="C2", alpha=0.18, lw=0, label="within 2x")
        ax.axvline(1.0, color="k", lw=0.8)
        y = (max(heights) - 1) - np.arange(len(rows))  # top-aligned in both panels
        upper = (rows["band"] == "upper_bound").to_numpy()
        for kind, (marker, color) in styles.items():
            for bound in (False, True):
                sel = (rows["kind"] == kind).to_numpy() & (upper == bound)
                if sel.any():
                    label = kind.replace("_", " ") + (", paper states an upper bound" if bound else "")
                    ax.plot(rows["ratio"].to_numpy(float)[sel], y[sel], "<" if bound else marker, color=color,
                            ls="none", ms=6, mfc=color if kind == "measured" else "none", label=label)  # fmt: skip
        ax.set_yticks(y, rows["id"].tolist(), fontsize="x-small")
        groups = rows["group"].to_numpy()
        for k in range(1, len(rows)):
            if groups[k] != groups[k - 1]:
                ax.axhline(y[k] + 0.5, color="0.8", lw=0.6)
        ax.set(xscale="log", xlabel="ours / paper", title=title, ylim=(-0.7, max(heights) - 0.3))
    axes[0].set_xlim(min(0.1, comp["ratio"].min() / 1.5), max(10.0, comp["ratio"].max() * 1.5))
    handles = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    fig.legend(handles.values(), handles.keys(), loc="outside lower center", ncol=4, fontsize="small")
    fig.suptitle("The paper's numbers against ours", fontsize="medium")
    save(fig, paths)
