"""Stage 4 entry points: the seat-suspension experiments of Section 5 on the virtual testbed."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from ..data import atomic_write
from ..identification.hammerstein import load_linear_block
from ..seat.experiments import (
    RigSetup,
    build_roads,
    comfort_table,
    paper_tables,
    run_experiments,
    series_frame,
    temperature_sweep,
)
from ..settings import ControllerSettings, LoopSettings, SeatSettings, from_mapping
from ..tables import read_reference_values, write_table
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
        seat_settings(params).rig_settings, from_mapping(LoopSettings, params.simulation, "simulation"),
        params.model_sample_time_s,
    )  # fmt: skip


def temperatures(testbed: Testbed, hot_state_path) -> dict[str, float]:
    """The damper temperature at the start of the room and hot experiments [degC]."""
    hot = json.loads(Path(hot_state_path).read_text())["final_temperature_C"]
    return {"room": float(testbed.thermal.ambient_C), "hot": float(hot)}


def experiments(input, output, params) -> None:
    """Every road at room and high temperature with every lower level on the testbed rig: Tables 3-6, the
    ride-comfort table and the time series (every ``seat.record_every``-th step)."""
    setup = rig_setup(input, params)
    seat = seat_settings(params)
    temps = temperatures(setup.testbed, input.hot_state)
    roads = build_roads(seat.roads, float(params.control["rate_Hz"]), params.seed)
    runs = run_experiments(setup, roads, temps, params.seed)
    settle = {name: r.settle_s for name, r in seat.roads.items()}
    ref = read_reference_values(input.reference)
    for key, table in paper_tables(runs, list(seat.table_roads), settle, ref).items():
        log.info("%s:\n%s", key, table.to_string())
        write_table(table, getattr(output, key))
    write_table(comfort_table(runs, settle), output.comfort)
    with atomic_write(output.series) as tmp:
        series_frame(runs, seat.record_every).to_parquet(tmp, index=False)


def temperature_sweep_study(input, output, params) -> None:
    """Force tracking of the tracking controllers as the damper temperature rises from ambient to hot."""
    setup = rig_setup(input, params)
    seat = seat_settings(params)
    temps = temperatures(setup.testbed, input.hot_state)
    name = seat.temperature_sweep.road
    road = build_roads({name: seat.roads[name]}, float(params.control["rate_Hz"]), params.seed)[name]
    grid = np.linspace(temps["room"], temps["hot"], seat.temperature_sweep.steps)
    write_table(temperature_sweep(setup, road, grid, seat.roads[name].settle_s, params.seed), output.table)
