"""Stage 4 entry points: the seat-suspension experiments of Section 5 on the virtual testbed (nominal runs)."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd

from ..data import atomic_write
from ..identification.hammerstein import load_linear_block
from ..seat.experiments import (
    RigSetup,
    build_roads,
    experiments,
    run_experiments,
    series_frame,
    temperature_sweep,
)
from ..seat.passive import PassiveChoice, passive_choice, passive_sweep
from ..settings import ControllerSettings, LoopSettings, SeatSettings, from_mapping, pick
from ..tables import write_table
from ..testbed.rig import Testbed
from .identification import forward_network, inverse_network

log = logging.getLogger(__name__)


def seat_settings(params) -> SeatSettings:
    """The typed ``seat`` settings of the params (a rule may carry only some of its keys)."""
    return from_mapping(SeatSettings, params.seat, "seat")


def rig_setup(input, params) -> RigSetup:
    """The testbed, the models and the controllers of ``input`` and ``params`` (``control``, ``seat``,
    ``simulation``, ``model_sample_time_s``)."""
    return RigSetup.build(
        Testbed.load(input.testbed), forward_network(input.forward), inverse_network(input.inverse),
        load_linear_block(input.linear), from_mapping(ControllerSettings, params.control, "control"),
        seat_settings(params).rig_settings, pick(LoopSettings, params.simulation, "simulation"),
        params.model_sample_time_s,
    )  # fmt: skip


def temperatures(testbed: Testbed, hot_state_path) -> dict[str, float]:
    """The damper temperature at the start of the room and hot experiments [degC]."""
    hot = json.loads(Path(hot_state_path).read_text())["final_temperature_C"]
    return {"room": float(testbed.thermal.ambient_C), "hot": float(hot)}


def read_passive_choice(path) -> PassiveChoice:
    """The passive baselines marked in a ``passive_sweep.csv`` (its ``fixed_setting`` and ``best_for_road``)."""
    sweep = pd.read_csv(path)
    missing = [c for c in ("condition", "road", "current_A", "fixed_setting", "best_for_road") if c not in sweep]
    if missing:
        raise ValueError(f"{path}: not a passive sweep (no column {missing[0]})")
    fixed = sweep.loc[sweep["fixed_setting"], "current_A"].unique()
    if fixed.size != 1:
        raise ValueError(f"{path}: column fixed_setting must mark one current, marks {fixed.tolist()}")
    best = sweep[sweep["best_for_road"]]
    return PassiveChoice(
        float(fixed[0]),
        {(c, r): float(i) for c, r, i in zip(best["condition"], best["road"], best["current_A"], strict=True)},
    )


def passive(input, output, params) -> None:
    """The passive seat at every current of ``seat.passive.sweep_currents_A``, every road, both temperatures; the
    fixed and the best passive currents marked."""
    setup = rig_setup(input, params)
    seat = seat_settings(params)
    roads = build_roads(seat.roads, float(params.control["rate_Hz"]), params.seed)
    sweep = passive_sweep(setup, roads, temperatures(setup.testbed, input.hot_state), params.seed,
                          seat.passive.sweep_currents_A, {n: r.settle_s for n, r in seat.roads.items()})  # fmt: skip
    choice, table = passive_choice(sweep, seat.passive.fixed_criterion)
    log.info("passive: fixed %.2f A (%s), best per road %s", choice.fixed_A, seat.passive.fixed_criterion,
             choice.best_A)  # fmt: skip
    write_table(table, output.table)


def experiments_stage(input, output, params) -> None:
    """Every road at room and high temperature with every lower level and both passive baselines on the testbed
    rig (the nominal experiment): one row of measures per experiment, and the time series (every
    ``seat.record_every``-th step)."""
    setup = rig_setup(input, params)
    seat = seat_settings(params)
    choice = read_passive_choice(input.passive)
    roads = build_roads(seat.roads, float(params.control["rate_Hz"]), params.seed)
    todo = experiments(list(seat.roads), choice.fixed_A, choice.best_A)
    settle = {name: r.settle_s for name, r in seat.roads.items()}
    frames, rows = run_experiments(setup, roads, temperatures(setup.testbed, input.hot_state), params.seed, todo,
                                   settle, seat.demand_definition)  # fmt: skip
    log.info("seat experiments:\n%s", rows[["condition", "road", "controller", "max_error_kN", "mse_kN2",
                                            "wk_rms_accel_m_s2"]].to_string())  # fmt: skip
    write_table(rows, output.nominal)
    with atomic_write(output.series) as tmp:
        series_frame(frames, seat.record_every).to_parquet(tmp, index=False)


def temperature_sweep_study(input, output, params) -> None:
    """Force tracking of the tracking controllers as the damper temperature rises from ambient to hot."""
    setup = rig_setup(input, params)
    seat = seat_settings(params)
    temps = temperatures(setup.testbed, input.hot_state)
    name = seat.temperature_sweep.road
    road = build_roads({name: seat.roads[name]}, float(params.control["rate_Hz"]), params.seed)[name]
    grid = np.linspace(temps["room"], temps["hot"], seat.temperature_sweep.steps)
    table = temperature_sweep(setup, road, grid, seat.roads[name].settle_s, params.seed, seat.demand_definition)
    write_table(table, output.table)
