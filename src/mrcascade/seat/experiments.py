"""The Section 5 experiments on the rig: roads, both temperatures, every lower level, and their measures.

Every experiment is one road at one damper temperature with one lower level: every registered controller, and
the passive damper at its best current for that road (``passive_best``; the registered ``passive`` runs at the
fixed setting, :mod:`.passive`).  The runs of one lower level go through :func:`~mrcascade.seat.rig.simulate_rig`
in one batched call; :func:`run_measures` gives each run's force tracking against the three demands
(:data:`DEMANDS`) and its ride comfort (ISO 2631-1).  The repetitions over seeds are in :mod:`.seeds`.
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..comfort import ride_comfort_batch
from ..control.barrier_smc import BarrierSMC, BarrierSMCGains, SeatModel
from ..control.lower import ControllerContext, registered, tracking_controllers
from ..control.rates import model_rate_factor
from ..control.triple_step import PlantModel, TripleStepLaw
from ..identification.bpnet import BPNetwork
from ..identification.linear_block import SecondOrder
from ..roads import RoadProfile, bump_road, iso8608_road, sinusoidal_road
from ..settings import ControllerSettings, LoopSettings, RoadSettings, SeatRigSettings
from ..testbed.rig import Testbed
from .rig import RigResponse, SeatRig, simulate_rig
from .sensors import DaqChain
from .vehicle import BaseMotion, QuarterVehicle, cab_floor_motion

__all__ = [
    "BEST_PASSIVE",
    "CONDITIONS",
    "DEMANDS",
    "MEASURE_OUTPUTS",
    "PAPER_TABLES",
    "TRACKING_MEASURES",
    "Experiment",
    "RigSetup",
    "build_roads",
    "comfort_table",
    "experiments",
    "paper_table",
    "paper_tables",
    "run_experiments",
    "run_measures",
    "series_frame",
    "stream",
    "temperature_sweep",
]

CONDITIONS: tuple[str, ...] = ("room", "hot")
BEST_PASSIVE = "passive_best"  # the passive damper at the best current of each road and temperature
DEMANDS: dict[str, str] = {  # demand definition -> the rig's quantity (docs/seat_rig.md)
    "raw": "f_smc",  # the upper level's force
    "projected": "f_proj",  # limited to the force band
    "shaped": "f_des",  # shaped by the driver's lag, limited again: what the lower level tracks
}
MEASURE_OUTPUTS: tuple[str, ...] = ("a_s", "stroke", "piston_v", "force", "temperature", *DEMANDS.values())


def stream(*names: str) -> int:
    """A stable integer for a tuple of names (a random stream of one experiment, independent of the others)."""
    return zlib.crc32("/".join(names).encode())


def build_roads(roads: Mapping[str, RoadSettings], rate_Hz: float, seed: int,
                draw: int | None = None) -> dict[str, RoadProfile]:  # fmt: skip
    """The roads (``seat.roads``: name -> :class:`~mrcascade.settings.RoadSettings`) sampled at ``rate_Hz``.

    Kinds: ``sine`` (``frequency_Hz``, ``amplitude_m``, ``ramp_s``), ``iso8608`` (``speed_m_s``,
    ``gd_n0_m3``; seeded from ``seed``, the road's name and the Monte Carlo ``draw``, None for the nominal
    realisation), ``bumps`` (``speed_km_h``, ``heights_m``, ``length_m``, ``spacing_m``, ``start_m``); each with
    ``duration_s``.
    """
    out = {}
    for name, r in roads.items():
        if r.kind == "sine":
            road = sinusoidal_road(r.duration_s, rate_Hz, frequency_Hz=r.frequency_Hz, amplitude_m=r.amplitude_m,
                                   ramp_s=r.ramp_s)  # fmt: skip
        elif r.kind == "iso8608":
            key = f"{seed}/{name}" if draw is None else f"{seed}/{name}/draw{draw}"
            road = iso8608_road(r.duration_s, rate_Hz, speed_m_s=r.speed_m_s, gd_n0_m3=r.gd_n0_m3,
                                seed=int(zlib.crc32(key.encode())))  # fmt: skip
        elif r.kind == "bumps":
            road = bump_road(r.duration_s, rate_Hz, speed_m_s=r.speed_km_h / 3.6, heights_m=tuple(r.heights_m),
                             length_m=r.length_m, spacing_m=r.spacing_m, start_m=r.start_m)  # fmt: skip
        else:
            raise ValueError(f"seat.roads.{name}.kind: unknown road kind {r.kind!r}")
        out[name] = road
    return out


@dataclass(frozen=True)
class RigSetup:
    """The testbed, the models and the controllers of the experiments."""

    testbed: Testbed
    forward_net: BPNetwork
    inverse_net: BPNetwork
    linear: SecondOrder
    law: TripleStepLaw
    smc: BarrierSMC
    rig: SeatRig
    vehicle: QuarterVehicle | None
    model_rate_factor: int
    settings: SeatRigSettings  # the rig, its base motion and upper level, the demand's shaping, the sensors
    loop: LoopSettings  # band limit, current range, observer
    lower_levels: Mapping = dataclasses.field(default_factory=dict)  # per-controller settings (control.lower_levels)

    @classmethod
    def build(cls, testbed, forward_net, inverse_net, linear, control: ControllerSettings, seat: SeatRigSettings,
              loop: LoopSettings, model_sample_time_s: float) -> RigSetup:  # fmt: skip
        """The experiments' setup from the typed settings of the lower level, the rig and the loop."""
        law = TripleStepLaw.from_settings(PlantModel.from_second_order(linear), control)
        rig = SeatRig.from_mapping(seat.rig)
        smc = BarrierSMC(
            model=SeatModel(rig.mass_kg, rig.stiffness_N_m, rig.parasitic_damping_Ns_m),
            gains=BarrierSMCGains.from_mapping(seat.smc.gains), dt=law.dt, f_max=float(seat.smc.f_max_N),
            surface=seat.smc.surface, switching=seat.smc.switching,
        )  # fmt: skip
        vehicle = QuarterVehicle.from_mapping(seat.vehicle) if seat.base_motion == "vehicle" else None
        factor = model_rate_factor(model_sample_time_s, control.rate_Hz)
        return cls(testbed, forward_net, inverse_net, linear, law, smc, rig, vehicle, factor, seat, loop,
                   control.lower_levels)  # fmt: skip

    @property
    def daq(self) -> DaqChain:
        """What the models see (``seat.sensors``: the DAQ's signals, or the true motion)."""
        return DaqChain.from_sensors(self.testbed.sensors, measured=self.settings.sensors == "measured")

    def base_motion(self, road: RoadProfile) -> BaseMotion:
        return cab_floor_motion(self.vehicle, road.time_s, road.elevation_m)

    def noise(self, streams: Sequence[int], n: int) -> np.ndarray:
        """Load-cell noise [N] of one run per stream key, shape (runs, n)."""
        sd = float(self.testbed.sensors.force_noise_N)
        return np.vstack([sd * np.random.default_rng(int(s)).standard_normal(n) for s in streams])

    def run(self, bases: list[BaseMotion], lower: str, temperature_C, noise: np.ndarray, *,
            testbeds: Sequence[Testbed] | None = None, passive_current_A=math.nan,
            outputs: Sequence[str] | None = None) -> RigResponse:  # fmt: skip
        """One batched rig call: one run per base motion, at ``temperature_C`` (or one each), on the nominal
        testbed or one of ``testbeds`` each; the passive damper at ``passive_current_A`` (or one each)."""
        loop, seat = self.loop, self.settings
        i_range = tuple(float(i) for i in loop.current_range_A)
        context = ControllerContext(self.law, i_range, 0.0, self.lower_levels)
        passive = np.nan_to_num(np.asarray(passive_current_A, dtype=float), nan=i_range[0])
        return simulate_rig(
            self.testbed if testbeds is None else testbeds, self.rig, self.smc, self.law, self.forward_net,
            self.inverse_net, self.model_rate_factor, bases, lower=lower, initial_temperature_C=temperature_C,
            passive_current_A=passive, i_range_A=i_range, band_limit=bool(loop.band_limit),
            reference_filter_Hz=float(seat.reference_filter_Hz), observer_pole_factor=float(loop.observer_pole_factor),
            force_noise_N=noise, force_offset_N=float(self.testbed.sensors.force_offset_N),
            project_desired=bool(seat.project_desired), desired_lag_s=float(seat.desired_lag_s), context=context,
            sensors=self.daq, outputs=outputs,
        )  # fmt: skip


def run_measures(resp: RigResponse, settle_s, headline: str) -> list[dict[str, float]]:
    """Each run's measures after ``settle_s`` [s] (one for all runs, or one each): the tracking error against
    every demand of :data:`DEMANDS` (``max_error_<d>_kN`` [kN], ``mse_<d>_kN2`` [kN^2]; ``max_error_kN``,
    ``mse_kN2``: the ``headline`` one), ride comfort (:func:`~mrcascade.comfort.ride_comfort_batch`), the
    piston's speed and the end temperature."""
    settle = np.broadcast_to(np.asarray(settle_s, dtype=float), (resp.n_runs,))
    rows: list[dict[str, float]] = [{} for _ in range(resp.n_runs)]
    rate = 1.0 / float(resp.time_s[1] - resp.time_s[0])
    for value in np.unique(settle):
        runs = np.flatnonzero(settle == value)
        sel = resp.time_s >= value

        def part(q, runs=runs, sel=sel):
            return resp[q][runs][:, sel]

        out: dict[str, np.ndarray] = {}
        for name, quantity in DEMANDS.items():
            e = (part(quantity) - part("force")) * 1e-3
            out[f"max_error_{name}_kN"], out[f"mse_{name}_kN2"] = np.abs(e).max(axis=1), np.mean(e * e, axis=1)
        out.update(ride_comfort_batch(rate, part("a_s"), part("stroke")))
        v = part("piston_v")
        out.update(
            {
                "piston_speed_max_m_s": np.abs(v).max(axis=1),
                "piston_velocity_min_m_s": v.min(axis=1),
                "piston_velocity_max_m_s": v.max(axis=1),
                "temperature_end_C": resp["temperature"][runs, -1],
                "max_error_kN": out[f"max_error_{headline}_kN"],
                "mse_kN2": out[f"mse_{headline}_kN2"],
            }
        )
        for j, r in enumerate(runs):
            rows[r] = {k: float(a[j]) for k, a in out.items()}
    return rows


@dataclass(frozen=True)
class Experiment:
    """One experiment of the study: its label in the tables and the registered controller it runs."""

    condition: str
    road: str
    controller: str  # a registered controller, or BEST_PASSIVE
    passive_current_A: float = math.nan

    @property
    def lower(self) -> str:
        return "passive" if self.controller == BEST_PASSIVE else self.controller


def experiments(roads: Sequence[str], passive_fixed_A: float,
                passive_best_A: Mapping[tuple[str, str], float]) -> list[Experiment]:  # fmt: skip
    """Every (condition, road, controller) experiment: the registered controllers (the passive one at the fixed
    current) and the passive damper at the best current of each road and condition (``passive_best_A``)."""
    out = []
    for condition in CONDITIONS:
        for controller in (*registered(), BEST_PASSIVE):
            for road in roads:
                current = {"passive": passive_fixed_A, BEST_PASSIVE: passive_best_A.get((condition, road))}.get(
                    controller, math.nan
                )
                out.append(Experiment(condition, road, controller, math.nan if current is None else float(current)))
    return out


def run_experiments(setup: RigSetup, roads: dict[str, RoadProfile], temperatures: Mapping[str, float], seed: int,
                    todo: Sequence[Experiment], settle: Mapping[str, float],
                    headline: str) -> tuple[dict[Experiment, pd.DataFrame], pd.DataFrame]:  # fmt: skip
    """The nominal experiments ``todo``: each one's time series as a frame, and one row of measures each
    (:func:`run_measures`) with ``condition``, ``road``, ``controller`` and ``passive_current_A``."""
    bases = {name: setup.base_motion(road) for name, road in roads.items()}
    frames, rows = {}, []
    groups: dict[tuple, list[Experiment]] = {}
    for e in todo:  # one batched call per condition, controller and run length
        groups.setdefault((e.condition, e.controller, roads[e.road].time_s.size), []).append(e)
    for (condition, _, n), group in groups.items():
        noise = setup.noise([stream(str(seed), "nominal", e.condition, e.road, e.controller) for e in group], n)
        resp = setup.run([bases[e.road] for e in group], group[0].lower, temperatures[condition], noise,
                         passive_current_A=[e.passive_current_A for e in group])  # fmt: skip
        measures = run_measures(resp, [settle[e.road] for e in group], headline)
        for j, e in enumerate(group):
            f = resp.frame(j)
            f.insert(1, "road_m", roads[e.road].elevation_m)
            frames[e] = f
            rows.append({"condition": e.condition, "road": e.road, "controller": e.controller,
                         "passive_current_A": e.passive_current_A, **measures[j]})  # fmt: skip
    order = {(e.condition, e.road, e.controller): k for k, e in enumerate(todo)}
    table = pd.DataFrame(rows)
    table["_order"] = [order[key] for key in zip(table["condition"], table["road"], table["controller"], strict=True)]
    frames = {e: frames[e] for e in todo}
    return frames, table.sort_values("_order").drop(columns="_order").reset_index(drop=True)


def comfort_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Ride comfort, piston motion and force tracking (headline demand) of every experiment."""
    keep = [
        "condition",
        "road",
        "controller",
        "passive_current_A",
        "rms_accel_m_s2",
        "wk_rms_accel_m_s2",
        "vdv_m_s175",
        "wk_crest_factor",
        "peak_stroke_m",
        "rms_stroke_m",
        "piston_speed_max_m_s",
        "piston_velocity_min_m_s",
        "piston_velocity_max_m_s",
        "temperature_end_C",
        "max_error_kN",
        "mse_kN2",
    ]
    return rows[keep].reset_index(drop=True)


PAPER_TABLES: dict[str, tuple[str, str]] = {  # Tables 3-6: table -> (condition, lower level)
    "table3": ("room", "cascade"), "table4": ("room", "olc_im"),
    "table5": ("hot", "cascade"), "table6": ("hot", "olc_im"),
}  # fmt: skip
TRACKING_MEASURES: tuple[str, ...] = ("max_error_kN", "mse_kN2", *(f"{q}_{d}_{u}" for d in DEMANDS
                                      for q, u in (("max_error", "kN"), ("mse", "kN2"))))  # fmt: skip


def paper_table(rows: pd.DataFrame, condition: str, lower: str, roads: Sequence[str]) -> pd.DataFrame:
    """Table 3-6 of the nominal experiment: one row per road, the tracking error against each demand
    (:data:`TRACKING_MEASURES`; the paper's values are added with the seeds' statistics)."""
    sel = rows[(rows["condition"] == condition) & (rows["controller"] == lower)].set_index("road")
    return sel.loc[list(roads), list(TRACKING_MEASURES)].reset_index()


def paper_tables(rows: pd.DataFrame, roads: Sequence[str]) -> dict[str, pd.DataFrame]:
    """Tables 3-6 (:data:`PAPER_TABLES`) of the nominal experiment's measure rows."""
    return {key: paper_table(rows, cond, lower, roads) for key, (cond, lower) in PAPER_TABLES.items()}


def temperature_sweep(setup: RigSetup, road: RoadProfile, temperatures_C, settle_s: float, seed: int,
                      headline: str) -> pd.DataFrame:  # fmt: skip
    """Force tracking of every tracking controller (OLC-IM and the cascade first) on one road as the damper
    temperature rises (one batched call per controller, one run per temperature)."""
    base = setup.base_motion(road)
    temps = np.asarray(temperatures_C, dtype=float)
    rows = []
    for lower in tracking_controllers(("olc_im", "cascade")):
        noise = setup.noise([stream(str(seed), "sweep", f"{T:.6g}", lower) for T in temps], base.time_s.size)
        resp = setup.run([base] * temps.size, lower, temps, noise, outputs=MEASURE_OUTPUTS)
        for T, m in zip(temps, run_measures(resp, settle_s, headline), strict=True):
            rows.append({"temperature_C": float(T), "controller": lower,
                         **{q: m[q] for q in TRACKING_MEASURES}})  # fmt: skip
    return pd.DataFrame(rows)


def series_frame(frames: Mapping[Experiment, pd.DataFrame], every: int) -> pd.DataFrame:
    """Every experiment's time series, every ``every``-th loop step, ``test_id`` = ``condition/road/controller``."""
    out = []
    for e, f in frames.items():
        f = f.iloc[::every].copy()
        f.insert(0, "test_id", f"{e.condition}/{e.road}/{e.controller}")
        out.append(f)
    return pd.concat(out, ignore_index=True)
