"""The identification study: the paper-protocol model against the informative-protocol model, open and closed loop.

Both models are the paper's 4-12-1 forward network (and its inverse network) trained by the same code; they
differ only in their training data.  Open loop, each is scored one step ahead and in free run on the test
segments of both protocols, on the informative tests with small strokes (where the seat works), on the
current-step tests (which neither was trained on) and, retrained without one stroke frequency, on that
frequency.  Closed loop, each runs Table 2 (on its own Hammerstein model, as Section 4 does) and the seat
experiments of Tables 3-6 (on the testbed).  :func:`study_table` lays the rows out side by side, one column
per model.  See ``docs/identification_study.md``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..data import DamperData
from ..metrics import nrmse
from ..seat.experiments import PAPER_TABLES
from ..settings import SplitSettings
from .bpnet import BPNetwork
from .features import contiguous_split, forward_features, free_run
from .structures import source_tests

__all__ = ["MODELS", "closed_loop_rows", "evaluation_sets", "open_loop_rows", "study_table"]

MODELS = {"paper": "paper_protocol", "informative": "informative_protocol"}  # model -> column of the study table


def evaluation_sets(sine: pd.DataFrame, informative: pd.DataFrame, steps: pd.DataFrame, split: SplitSettings,
                    small_strokes: tuple[str, ...]) -> dict[str, pd.DataFrame]:  # fmt: skip
    """The held-out frames (at the model rate): the test segments of each protocol (the contiguous split of
    the training), those of the informative tests whose stroke is in ``small_strokes``, and the whole
    current-step tests."""
    out = {}
    for name, frame in (("paper protocol, test segments", sine), ("informative protocol, test segments", informative)):
        data = DamperData(frame, name)
        cut = contiguous_split(data, split.train_fraction, split.split_blocks, split.validation_fraction)
        out[name] = cut.segments(data, "test")
    info = out["informative protocol, test segments"]
    small = source_tests(info).str.extract(r"^info_(.+)_[^_]+$")[0].isin(small_strokes)
    out["informative protocol, small strokes, test segments"] = info[small.to_numpy()].reset_index(drop=True)
    out["current-step tests (whole)"] = steps.reset_index(drop=True)
    return out


def _worst(frame: pd.DataFrame, pred: np.ndarray) -> float:
    y, src = frame["force_N"].to_numpy(), source_tests(frame).to_numpy()
    return float(max(nrmse(pred[src == s], y[src == s]) for s in pd.unique(src)))


def open_loop_rows(model: str, net: BPNetwork, sets: Mapping[str, pd.DataFrame], withheld: pd.DataFrame) -> list[dict]:
    """Free-run and one-step NRMSE of ``net`` on every frame of ``sets`` and the worst test's free-run NRMSE;
    the withheld-frequency rows from ``withheld`` (:func:`~.forward.withheld_frequency_errors`)."""
    rows = []
    for case, frame in sets.items():
        y = frame["force_N"].to_numpy()
        fr = free_run(net, frame)
        rows += [
            {"model": model, "group": "open loop", "case": case, "measure": "free-run NRMSE", "unit": "-",
             "value": nrmse(fr, y)},
            {"model": model, "group": "open loop", "case": case, "measure": "free-run NRMSE, worst test", "unit": "-",
             "value": _worst(frame, fr)},
            {"model": model, "group": "open loop", "case": case, "measure": "one-step NRMSE", "unit": "-",
             "value": nrmse(net.predict(forward_features(frame)), y)},
        ]  # fmt: skip
    held = withheld[(withheld["part"] == "test_withheld_frequency") & withheld["network"].str.startswith("free-run")]
    for mode in ("free-run", "one-step"):
        value = float(held.loc[held["mode"] == mode, "nrmse"].iloc[0])
        rows.append({"model": model, "group": "open loop", "case": "withheld stroke frequency, test segments",
                     "measure": f"{mode} NRMSE", "unit": "-", "value": value})  # fmt: skip
    return rows


def closed_loop_rows(model: str, table2: pd.DataFrame, seat: Mapping[str, pd.DataFrame],
                     comfort: pd.DataFrame) -> list[dict]:  # fmt: skip
    """Table 2 (cascade and OLC-IM), Tables 3-6 (``seat``: table name -> table) and the cascade's
    Wk-weighted RMS seat acceleration of every (condition, road) of ``comfort``."""
    rows = []
    for r in table2.itertuples(index=False):
        for q, unit in (("max_error_kN", "kN"), ("mse_kN2", "kN^2")):
            rows.append({"model": model, "group": "closed loop, Table 2 (Hammerstein model)",
                         "case": f"{r.signal}, {r.controller}", "measure": q, "unit": unit,
                         "value": getattr(r, q)})  # fmt: skip
    for name, table in seat.items():
        cond, lower = PAPER_TABLES.get(name, ("", ""))
        label = f"{name} ({lower}, {cond})" if lower else name
        for r in table.itertuples(index=False):
            for q, unit in (("max_error_kN", "kN"), ("mse_kN2", "kN^2")):
                rows.append({"model": model, "group": "closed loop, seat rig (testbed)", "case": f"{label}, {r.road}",
                             "measure": q, "unit": unit, "value": getattr(r, q)})  # fmt: skip
    casc = comfort[comfort["controller"] == "cascade"]
    for r in casc.itertuples(index=False):
        rows.append({"model": model, "group": "closed loop, seat rig (testbed)", "case": f"{r.condition}, {r.road}, "
                     "cascade", "measure": "Wk-weighted RMS seat acceleration", "unit": "m/s^2",
                     "value": r.wk_rms_accel_m_s2})  # fmt: skip
    return rows


def study_table(rows: list[dict]) -> pd.DataFrame:
    """One row per (group, case, measure), one column per model (:data:`MODELS`), their ratio informative /
    paper and ``lower``: the model with the smaller value (every measure is an error, lower is better)."""
    long = pd.DataFrame(rows)
    keys = ["group", "case", "measure", "unit"]
    order = long[keys].drop_duplicates()
    wide = long.pivot_table(index=keys, columns="model", values="value", aggfunc="first").reset_index()
    wide = order.merge(wide, on=keys, how="left")
    wide = wide.rename(columns=MODELS)[[*keys, *MODELS.values()]]
    a, b = wide["paper_protocol"], wide["informative_protocol"]
    wide["ratio"] = b / a
    wide["lower"] = np.where(b < a, "informative", np.where(a < b, "paper", "equal"))
    return wide
