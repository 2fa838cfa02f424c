"""Model structures beside the paper's 4-12-1 network, each family's candidate selected on validation data only.

Families: ``paper`` (the 4-12-1 network trained as the pipeline trains it, E15), ``paper_study`` (the same
network with the study's training: per-test weights and the free run early-stopped on validation), ``narx``
(more input and force lags), ``latent`` (a second fed-back state, :mod:`.narx`) and ``gru`` (a recurrent
network in torch, :mod:`.gru`).  Every candidate of a family is trained on the training segments and scored
in free run on the validation segments; the one with the lowest validation score (the RMS over the
validation tests of each test's free-run NRMSE) is the family's selected structure, and only it is scored
on the test segments and on the evaluation sets (withheld frequency, other protocols, held-out files), once.
See ``docs/model_structures.md``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..data import DamperData
from ..metrics import nrmse
from ..settings import ForwardTraining, StructureSettings
from .features import contiguous_split, forward_features, free_run
from .forward import identify_forward
from .gru import GruSettings, gru_free_run, train_gru
from .lm import LMSettings
from .narx import NarxStructure, narx_free_run, narx_one_step, train_narx

__all__ = ["FAMILIES", "Candidate", "FamilyStudy", "FittedModel", "candidates", "family_study", "fit", "per_test_nrmse",
           "scores", "source_tests"]  # fmt: skip

FAMILIES = ("paper", "paper_study", "narx", "latent", "gru")


@dataclass(frozen=True)
class Candidate:
    """One structure of a family: a recurrent network of the BP family (``narx``) or a GRU (``gru``)."""

    family: str
    narx: NarxStructure | None = None
    gru: GruSettings | None = None

    @property
    def label(self) -> str:
        if self.gru is not None:
            return f"GRU h={self.gru.hidden}"
        return self.narx.label


def candidates(family: str, cfg: StructureSettings, n_hidden: int) -> list[Candidate]:
    """The candidates of ``family`` (``n_hidden``: the paper network's hidden size, for its two families)."""
    if family in ("paper", "paper_study"):
        return [Candidate(family, NarxStructure(1, 1, 0, n_hidden))]
    if family == "narx":
        g = cfg.narx
        return [Candidate(family, NarxStructure(nu, ny, 0, q)) for q in g.n_hidden for nu in g.exogenous_lags
                for ny in g.output_lags]  # fmt: skip
    if family == "latent":
        g = cfg.latent
        return [Candidate(family, NarxStructure(nu, 1, ns, q)) for q in g.n_hidden for nu in g.exogenous_lags
                for ns in g.latent_states]  # fmt: skip
    if family == "gru":
        g = cfg.gru
        return [Candidate(family, gru=GruSettings(h, g.window, g.epochs, g.learning_rate, g.check_every, cfg.seed))
                for h in g.hidden]  # fmt: skip
    raise ValueError(f"unknown structure family {family!r} (one of {FAMILIES})")


@dataclass(frozen=True, eq=False)
class FittedModel:
    """A trained candidate: its free-run and one-step predictors (``one_step`` None for a GRU), size and
    training record."""

    candidate: Candidate
    free_run: Callable[[pd.DataFrame], np.ndarray]
    one_step: Callable[[pd.DataFrame], np.ndarray] | None
    n_parameters: int
    epochs: int
    wall_time_s: float


def fit(cand: Candidate, data: DamperData, cfg: StructureSettings, training: ForwardTraining) -> FittedModel:
    """Train ``cand`` on the training segments of ``data`` (already at the model rate) under the split of
    ``training``; the ``paper`` family is trained by :func:`~.forward.identify_forward` with ``training``."""
    t0 = time.perf_counter()
    s = training.split
    split = contiguous_split(data, s.train_fraction, s.split_blocks, s.validation_fraction)
    train, val = split.segments(data, "train"), split.segments(data, "validation")
    if cand.family == "paper":
        ident = identify_forward(data, dataclasses.replace(training, decimate=1))  # data: already at the model rate
        net = ident.network
        return FittedModel(cand, lambda f: free_run(net, f), lambda f: net.predict(forward_features(f)),
                           net.n_parameters, ident.free_run.epochs, time.perf_counter() - t0)  # fmt: skip
    if cand.gru is not None:
        res = train_gru(train, val, cand.gru, weighted=cfg.weighted)
        n = sum(v.size for v in res.model.state.values())
        return FittedModel(cand, lambda f: gru_free_run(res.model, f), None, n, res.best_epoch, res.wall_time_s)
    res = train_narx(cand.narx, train, val, seed=cfg.seed, one_step=LMSettings.from_mapping(cfg.one_step),
                     free_run=LMSettings.from_mapping(cfg.free_run), weighted=cfg.weighted,
                     stop_on_validation=True)  # fmt: skip
    net = res.network
    return FittedModel(cand, lambda f: narx_free_run(net, f), lambda f: narx_one_step(net, f), net.n_parameters,
                       res.epochs, res.wall_time_s)  # fmt: skip


def source_tests(frame: pd.DataFrame) -> pd.Series:
    """The test each row was cut from (a segment ``"{test_id}/b{block}"`` belongs to ``test_id``)."""
    return frame["test_id"].astype(str).str.replace(r"/b\d+$", "", regex=True)


def scores(frame: pd.DataFrame, pred: np.ndarray) -> dict[str, float]:
    """``nrmse`` over every sample, and over the tests of ``frame`` (each test's segments pooled): ``median``,
    ``worst`` and ``score``, the RMS of the per-test NRMSE (the selection criterion); dimensionless."""
    y = frame["force_N"].to_numpy(dtype=float)
    src = source_tests(frame).to_numpy()
    per_test = [nrmse(pred[src == s], y[src == s]) for s in pd.unique(src)]
    if not np.all(np.isfinite(pred)):
        return {"nrmse": math.inf, "median": math.inf, "worst": math.inf, "score": math.inf}
    return {"nrmse": nrmse(pred, y), "median": float(np.median(per_test)), "worst": float(np.max(per_test)),
            "score": float(np.sqrt(np.mean(np.square(per_test))))}  # fmt: skip


def _rows(model: FittedModel, frame: pd.DataFrame, part: str, labels: Mapping) -> list[dict]:
    rows = []
    for mode, predict in (("free-run", model.free_run), ("one-step", model.one_step)):
        if predict is None:
            continue
        rows.append({**labels, "part": part, "mode": mode, **scores(frame, predict(frame))})
    return rows


def per_test_nrmse(frame: pd.DataFrame, pred: np.ndarray) -> pd.DataFrame:
    """Free-run NRMSE of every test of ``frame`` (its segments pooled): columns ``test_id``, ``nrmse``."""
    y, src = frame["force_N"].to_numpy(dtype=float), source_tests(frame).to_numpy()
    return pd.DataFrame([{"test_id": t, "nrmse": nrmse(pred[src == t], y[src == t])} for t in pd.unique(src)])


@dataclass(frozen=True, eq=False)
class FamilyStudy:
    """A family's scores (one row per candidate, part and mode), the selected structure's per-test free-run
    NRMSE on every evaluation set (column ``part``) and the training times (one row per training)."""

    scores: pd.DataFrame
    per_test: pd.DataFrame
    times: pd.DataFrame


def family_study(
    family: str, data: DamperData, cfg: StructureSettings, training: ForwardTraining,
    evaluations: Mapping[str, pd.DataFrame], withheld: tuple[DamperData, DamperData, float] | None = None,
) -> FamilyStudy:  # fmt: skip
    """Every candidate of ``family`` trained on ``data`` and scored on its validation segments; the selected
    one scored on the test segments and on every frame of ``evaluations`` (name -> frame), and, with
    ``withheld`` = (the data without one stroke frequency, the tests at it, the frequency [Hz]), retrained
    without that frequency and scored on the test segments of its tests (part ``test_withheld_frequency``).

    The test segments and the evaluation sets are read only for the selected structure, after the selection.
    """
    s = training.split
    split = contiguous_split(data, s.train_fraction, s.split_blocks, s.validation_fraction)
    val, test = split.segments(data, "validation"), split.segments(data, "test")
    rows, times, fitted = [], [], []
    for cand in candidates(family, cfg, training.forward.n_hidden):
        model = fit(cand, data, cfg, training)
        fitted.append(model)
        labels = {"family": family, "structure": cand.label, "n_parameters": model.n_parameters}
        rows += _rows(model, val, "validation", labels)
        times.append({**labels, "training": "all", "epochs": model.epochs, "wall_time_s": model.wall_time_s})
    table = pd.DataFrame(rows)
    val_free = table[(table["part"] == "validation") & (table["mode"] == "free-run")]
    best = fitted[int(np.argmin(val_free["score"].to_numpy()))]
    labels = {"family": family, "structure": best.candidate.label, "n_parameters": best.n_parameters}
    extra = _rows(best, test, "test", labels)
    per_test = []
    for name, frame in evaluations.items():
        extra += _rows(best, frame, name, labels)
        per_test.append(per_test_nrmse(frame, best.free_run(frame)).assign(part=name, **labels))
    if withheld is not None:
        kept, held, f_Hz = withheld
        model = fit(best.candidate, kept, cfg, training)
        hsplit = contiguous_split(held, s.train_fraction, s.split_blocks, s.validation_fraction)
        extra += _rows(model, hsplit.segments(held, "test"), "test_withheld_frequency", labels)
        times.append({**labels, "training": f"without {f_Hz:g} Hz", "epochs": model.epochs,
                      "wall_time_s": model.wall_time_s})  # fmt: skip
    table = pd.concat([table, pd.DataFrame(extra)], ignore_index=True)
    table.insert(3, "selected", table["structure"] == best.candidate.label)
    per = pd.concat(per_test, ignore_index=True) if per_test else pd.DataFrame(columns=["test_id", "nrmse", "part"])
    return FamilyStudy(table, per, pd.DataFrame(times))


PART_SLUGS = {  # evaluation sets -> the column prefix of the model-structures table
    "paper protocol, test segments": "paper_test", "informative protocol, test segments": "informative_test",
    "informative protocol, small strokes, test segments": "small_strokes_test",
    "current-step tests (whole)": "current_steps", "test_withheld_frequency": "withheld_frequency",
    "held-out files": "heldout_files",
}  # fmt: skip


def structures_table(scores: pd.DataFrame) -> pd.DataFrame:
    """One row per (``data``, family, structure): the validation score and NRMSEs of every candidate, and for
    the selected one its test NRMSEs and, per evaluation set (:data:`PART_SLUGS`), the pooled free-run NRMSE
    and the worst test's (the held-out files also their median); NaN where a structure was not scored."""
    keys = ["data", "family", "structure"]
    base = scores.drop_duplicates(keys)[[*keys, "n_parameters"]].reset_index(drop=True)
    sel = scores.groupby(keys, sort=False)["selected"].any().reset_index()
    out = base.merge(sel, on=keys)

    def column(part: str, mode: str, measure: str, name: str) -> None:
        nonlocal out
        rows = scores[(scores["part"] == part) & (scores["mode"] == mode)][[*keys, measure]]
        out = out.merge(rows.rename(columns={measure: name}), on=keys, how="left")

    column("validation", "free-run", "score", "validation_score")
    column("validation", "free-run", "nrmse", "validation_free_run")
    column("validation", "free-run", "worst", "validation_worst")
    column("validation", "one-step", "nrmse", "validation_one_step")
    column("test", "free-run", "nrmse", "test_free_run")
    column("test", "free-run", "worst", "test_worst")
    column("test", "one-step", "nrmse", "test_one_step")
    for part, slug in PART_SLUGS.items():
        if (scores["part"] == part).any():
            column(part, "free-run", "nrmse", f"{slug}_free_run")
            if part == "held-out files":
                column(part, "free-run", "median", f"{slug}_median")
            column(part, "free-run", "worst", f"{slug}_worst")
    return out
