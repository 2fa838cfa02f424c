"""Figures of the passive sweep and of the Monte Carlo seeds: plotting only, from the tables the rules wrote."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .control.lower import controller, registered, style
from .figures import plt, save
from .seat.experiments import BEST_PASSIVE, CONDITIONS

__all__ = ["monte_carlo", "passive_sweep"]


def _style(name: str) -> dict:
    if name == BEST_PASSIVE:
        return {"label": "passive, best current", "ls": ":", "color": "0.45"}
    return style(name)


def passive_sweep(table: pd.DataFrame, paths: Sequence[str]) -> None:
    """Wk-weighted RMS seat acceleration and peak stroke of the passive seat against the constant current, per
    road (room temperature solid, hot dashed), the best current of each road ringed and the fixed setting marked."""
    fig, (ax_w, ax_s) = plt.subplots(1, 2, figsize=(10.0, 3.8), layout="constrained")
    for k, (road, sel) in enumerate(table.groupby("road", sort=False)):
        for condition, ls in zip(CONDITIONS, ("-", "--"), strict=True):
            run = sel[sel["condition"] == condition].sort_values("current_A")
            label = f"{road}, {condition}"
            ax_w.plot(run["current_A"], run["wk_rms_accel_m_s2"], ls=ls, marker=".", color=f"C{k}", label=label)
            ax_s.plot(run["current_A"], run["peak_stroke_m"] * 1e3, ls=ls, marker=".", color=f"C{k}", label=label)
            best = run[run["best_for_road"]]
            ax_w.plot(best["current_A"], best["wk_rms_accel_m_s2"], "o", mfc="none", ms=10, color=f"C{k}")
    fixed = float(table.loc[table["fixed_setting"], "current_A"].iloc[0])
    for ax in (ax_w, ax_s):
        ax.axvline(fixed, color="k", lw=0.8, ls=":", label=f"fixed setting {fixed:g} A")
        ax.set_xlabel("Passive current / A")
    ax_w.set(ylabel="Wk-weighted RMS seat acc. / m s$^{-2}$", yscale="log", title="(a) Ride comfort (ringed: best)")
    ax_s.set(ylabel="Peak stroke / mm", title="(b) Suspension stroke")
    ax_s.legend(fontsize="x-small", ncols=2)
    save(fig, paths)


def monte_carlo(mc: pd.DataFrame, paths: Sequence[str]) -> None:
    """Per road and temperature, the force-tracking MSE of each controller over the seeds (box: quartiles,
    whiskers: 5-95 %, dots: every seed)."""
    seat = mc[mc["study"] == "seat"]
    roads = list(dict.fromkeys(seat["road"]))
    names = [n for n in registered() if controller(n).tracks_force]
    fig, axes = plt.subplots(len(CONDITIONS), len(roads), figsize=(3.0 * len(roads), 3.2 * len(CONDITIONS) + 0.6),
                             layout="constrained", squeeze=False, sharey=True)  # fmt: skip
    rng = np.random.default_rng(0)  # the dots' horizontal jitter only
    for i, condition in enumerate(CONDITIONS):
        for j, road in enumerate(roads):
            ax = axes[i, j]
            sel = seat[(seat["condition"] == condition) & (seat["road"] == road)]
            data = [sel.loc[sel["controller"] == n, "mse_kN2"].to_numpy() for n in names]
            ax.boxplot(data, whis=(5, 95), showfliers=False, widths=0.6)
            for k, (n, d) in enumerate(zip(names, data, strict=True)):
                ax.plot(k + 1 + 0.12 * rng.standard_normal(d.size), d, ".", ms=3, color=_style(n).get("color", "C0"))
            ax.set(yscale="log", title=f"{road}, {condition}")
            ax.set_xticks(range(1, len(names) + 1), [_style(n)["label"] for n in names], rotation=60, ha="right",
                          fontsize="x-small")  # fmt: skip
        axes[i, 0].set_ylabel("Tracking MSE / kN$^2$")
    fig.suptitle(f"Force tracking on the seat rig over {mc['seed'].nunique()} seeds")
    save(fig, paths)
