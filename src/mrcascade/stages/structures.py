"""Entry points of the model-structure study (ours): each family on the testbed (both protocols) and on the
measured damper, and the tables built from them (``model_structures.csv``,
``measured_validation_structures.csv``; the training times in a file of their own, machine-dependent)."""

from __future__ import annotations

import logging

import pandas as pd

from ..data import read_measured_files
from ..identification.forward import at_sample_time, model_data, split_frequency
from ..identification.learning_curve import best_candidate, learning_curve, stroke_condition
from ..identification.structures import family_study, structures_table
from ..identification.study import evaluation_sets
from ..settings import ForwardTraining, StructureSettings, from_mapping, pick
from ..tables import write_table
from .identification_study import SMALL_STROKES, study_data

log = logging.getLogger(__name__)


def _structure_settings(params) -> StructureSettings:
    return from_mapping(StructureSettings, params.structures, "identification_study.structures")


def testbed_family(input, output, params) -> None:
    """One structure family (``params.family``) trained on both protocols of the testbed (``input.room``,
    ``input.informative``) at the study's model rate, selected on validation; the selected structure scored on
    each protocol's test segments, the current-step tests and, retrained without one stroke frequency, on it."""
    cfg = _structure_settings(params)
    kinds = tuple(params.training_kinds)
    training = from_mapping(ForwardTraining, {**params.identification, "decimate": cfg.decimate,
                                              "training_kinds": list(kinds)}, "identification")  # fmt: skip
    data = model_data(study_data(input), cfg.decimate, kinds)
    room = data.frame[data.frame["kind"] == "sine"].reset_index(drop=True)
    info = data.frame[data.frame["kind"] == "informative"].reset_index(drop=True)
    steps = model_data(study_data(input), cfg.decimate, ("current_steps",)).frame
    sets = evaluation_sets(room, info, steps, training.split, SMALL_STROKES)
    kept, held = split_frequency(data, params.frequency_Hz)
    study = family_study(params.family, data, cfg, training, sets, (kept, held, params.frequency_Hz))
    _write(study, output, "testbed")


def measured_family(input, output, params) -> None:
    """One structure family trained on the measured calibration files (``input.calibration_files``) at
    ``params.sample_time_s``, selected on their validation segments; the selected structure scored on their
    test segments and on the held-out files (``input.validation_files``)."""
    cfg, training, data, heldout = _measured(input, params)
    study = family_study(params.family, data, cfg, training, {"held-out files": heldout})
    _write(study, output, "measured")


def _measured(input, params):
    cfg = _structure_settings(params)
    training = pick(ForwardTraining, {**params.identification, "decimate": 1}, "identification")
    dt = float(params.sample_time_s)
    data = model_data(at_sample_time(read_measured_files(list(input.calibration_files)), dt), 1)
    heldout = model_data(at_sample_time(read_measured_files(list(input.validation_files)), dt), 1).frame
    return cfg, training, data, heldout


def measured_learning_curve_table(input, output, params) -> None:
    """``measured_learning_curve.csv``: the measured structure with the lowest validation score over every
    family (``input.scores``) retrained on growing parts of the calibration files, the stroke conditions in
    the order of the files, and scored on the held-out files (:func:`~.learning_curve.learning_curve`)."""
    cfg, training, data, heldout = _measured(input, params)
    cand = best_candidate(pd.concat([pd.read_csv(p) for p in input.scores], ignore_index=True), cfg,
                          training.forward.n_hidden)  # fmt: skip
    order = list(dict.fromkeys(stroke_condition(t) for t in data.test_ids))
    log.info("learning curve of %s over %s", cand.label, order)
    curve = learning_curve(cand, data, heldout, cfg, training, order)
    log.info("learning curve:\n%s", curve.to_string())
    write_table(curve, output[0])


def _write(study, output, data: str) -> None:
    for name, frame in (("scores", study.scores), ("per_test", study.per_test), ("times", study.times)):
        frame.insert(0, "data", data)
        write_table(frame, getattr(output, name))
    for r in study.times.itertuples(index=False):
        log.info("%s %s (%s): %d epochs, %.1f s", data, r.structure, r.training, r.epochs, r.wall_time_s)


def model_structures_table(input, output, params) -> None:
    """``model_structures.csv`` from every family's scores, with each structure's epochs and training time
    [s] (wall clock, one thread; not compared between runs); ``measured_validation_structures.csv``: the rows
    and columns of ``measured_validation.csv`` (``input.measured_validation``) and one free-run NRMSE column
    per family's selected structure; every training's time (``output.times``, the withheld-frequency
    retrainings included)."""
    scores = pd.concat([pd.read_csv(p) for p in input.scores], ignore_index=True)
    times = pd.concat([pd.read_csv(p) for p in input.times], ignore_index=True)
    full = times[times["training"] == "all"].rename(columns={"wall_time_s": "training_time_s"})
    keys = ["data", "family", "structure"]
    table = structures_table(scores).merge(full[[*keys, "epochs", "training_time_s"]], on=keys, how="left")
    write_table(table, output.csv)
    per = pd.concat([pd.read_csv(p) for p in input.per_test], ignore_index=True)
    per = per[(per["data"] == "measured") & (per["part"] == "held-out files")]
    wide = per.pivot_table(index="test_id", columns="family", values="nrmse", aggfunc="first")
    wide.columns = [f"nrmse_{family}_free_run" for family in wide.columns]
    wide.index = [f"{t}.txt" for t in wide.index]
    measured = pd.read_csv(input.measured_validation)
    order = [f"nrmse_{f}_free_run" for f in params.families if f"nrmse_{f}_free_run" in wide.columns]
    write_table(measured.merge(wide[order], left_on="file", right_index=True, how="left"), output.measured)
    write_table(times, output.times)
    log.info("model structures:\n%s", table.to_string())
