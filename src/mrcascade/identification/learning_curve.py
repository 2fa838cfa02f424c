"""The learning curve of a measured-damper model: what more data of which kind would buy.

The structure selected on validation (the lowest validation score over every family, :mod:`.structures`) is
retrained on growing parts of the calibration files and scored, each time, on the held-out files: along
``conditions`` the stroke conditions (amplitude and frequency, every current of each) are added one at a
time in the order given; along ``duration`` every file is kept but cut to its first share of samples (fewer
cycles of the same conditions).  If the held-out error falls along ``conditions`` and not along
``duration``, new conditions are what the data miss, not more cycles.  See ``docs/model_structures.md``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import pandas as pd

from ..data import DamperData
from ..settings import ForwardTraining, StructureSettings
from .structures import Candidate, candidates, fit, per_test_nrmse, scores

__all__ = ["best_candidate", "learning_curve", "stroke_condition"]


def stroke_condition(test_id: str) -> str:
    """The stroke condition of a measured file's test id (``25mm0x1Hz0x5A`` -> ``25mm0x1Hz``)."""
    m = re.match(r"^(.*?Hz)", str(test_id))
    if m is None:
        raise ValueError(f"{test_id!r} is not a measured file's test id (amplitude, frequency, current)")
    return m.group(1)


def best_candidate(family_scores: pd.DataFrame, cfg: StructureSettings, n_hidden: int) -> Candidate:
    """The candidate with the lowest free-run validation score over every family of ``family_scores`` (the
    rows of :func:`.structures.family_study`)."""
    val = family_scores[(family_scores["part"] == "validation") & (family_scores["mode"] == "free-run")]
    row = val.iloc[int(val["score"].to_numpy().argmin())]
    for cand in candidates(str(row["family"]), cfg, n_hidden):
        if cand.label == row["structure"]:
            return cand
    raise ValueError(f"no candidate {row['structure']!r} in family {row['family']!r} of the configuration")


def _subset(data: DamperData, frame: pd.DataFrame, name: str) -> DamperData:
    return DamperData(frame.reset_index(drop=True), f"{data.source} ({name})")


def learning_curve(
    cand: Candidate, data: DamperData, heldout: pd.DataFrame, cfg: StructureSettings, training: ForwardTraining,
    order: Sequence[str], shares: Sequence[float] = (0.25, 0.5, 0.75, 1.0),
) -> pd.DataFrame:  # fmt: skip
    """``cand`` retrained on growing parts of ``data`` (the calibration files at the model rate), each scored
    in free run on ``heldout``: one row per (``axis``, ``step``) with the tests and samples used, the
    held-out pooled, median and worst NRMSE and each held-out test's NRMSE (columns ``nrmse_{test}``); the
    last row (``axis`` ``both``), every file whole, ends both curves."""
    frame = data.frame
    cond = frame["test_id"].map(stroke_condition)
    missing = sorted(set(cond) - set(order))
    if missing:
        raise ValueError(f"stroke conditions {missing} are not in the learning curve's order")
    parts = [("conditions", f"{k} of {len(order)}: +{order[k - 1]}", frame[cond.isin(order[:k]).to_numpy()])
             for k in range(1, len(order))]  # fmt: skip
    pos = frame.groupby("test_id", sort=False).cumcount().to_numpy()
    size = frame.groupby("test_id", sort=False)["test_id"].transform("size").to_numpy()
    for share in (s for s in shares if s < 1):
        parts.append(("duration", f"first {share:.0%} of every file", frame[pos < (share * size).round()]))
    parts.append(("both", "every condition, every sample", frame))  # the end of both curves, trained once
    rows = []
    for axis, step, part in parts:
        model = fit(cand, _subset(data, part, step), cfg, training)
        pred = model.free_run(heldout)
        s = scores(heldout, pred)
        row = {"axis": axis, "step": step, "structure": cand.label, "tests": int(part["test_id"].nunique()),
               "samples": len(part), "heldout_free_run": s["nrmse"], "heldout_median": s["median"],
               "heldout_worst": s["worst"]}  # fmt: skip
        for r in per_test_nrmse(heldout, pred).itertuples(index=False):
            row[f"nrmse_{r.test_id}"] = r.nrmse
        rows.append(row)
    return pd.DataFrame(rows)
