"""The Section 5 experiments on the rig: roads, both temperatures, every lower level, and their tables.

Every experiment is one road at one damper temperature with one lower level (passive, OLC-IM,
cascade); the runs of one lower level at one temperature go through :func:`~mrcascade.seat.rig.simulate_rig`
in one batched call.  The tables compare the damping force with the desired force (Tables 3-6), and
the seat's ride comfort (ISO 2631-1) for every road and controller.
"""

from __future__ import annotations

import dataclasses
import zlib
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..comfort import ride_comfort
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
from .vehicle import BaseMotion, QuarterVehicle, cab_floor_motion

__all__ = [
    "PAPER_TABLES",
    "RigSetup",
    "build_roads",
    "comfort_table",
    "paper_table",
    "paper_tables",
    "run_experiments",
    "series_frame",
    "temperature_sweep",
    "tracking_row",
]

CONDITIONS: tuple[str, ...] = ("room", "hot")


def build_roads(roads: Mapping[str, RoadSettings], rate_Hz: float, seed: int) -> dict[str, RoadProfile]:
    """The roads (``seat.roads``: name -> :class:`~mrcascade.settings.RoadSettings`) sampled at ``rate_Hz``.

    Kinds: ``sine`` (``frequency_Hz``, ``amplitude_m``, ``ramp_s``), ``iso8608`` (``speed_m_s``,
    ``gd_n0_m3``; seeded from ``seed`` and the road's name), ``bumps`` (``speed_km_h``, ``heights_m``,
    ``length_m``, ``spacing_m``, ``start_m``); each with ``duration_s``.
    """
    out = {}
    for name, r in roads.items():
        if r.kind == "sine":
            road = sinusoidal_road(r.duration_s, rate_Hz, frequency_Hz=r.frequency_Hz, amplitude_m=r.amplitude_m,
                                   ramp_s=r.ramp_s)  # fmt: skip
        elif r.kind == "iso8608":
            road = iso8608_road(r.duration_s, rate_Hz, speed_m_s=r.speed_m_s, gd_n0_m3=r.gd_n0_m3,
                                seed=int(zlib.crc32(f"{seed}/{name}".encode())))  # fmt: skip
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
    settings: SeatRigSettings  # the rig, its base motion and upper level, the demand's shaping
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

    def base_motion(self, road: RoadProfile) -> BaseMotion:
        return cab_floor_motion(self.vehicle, road.time_s, road.elevation_m)

    def run(self, bases: list[BaseMotion], lower: str, temperature_C, seed: int) -> RigResponse:
        """One batched rig call: one run per base motion, all at ``temperature_C`` (or one each)."""
        n = bases[0].time_s.size
        sensors = self.testbed.sensors
        rng = np.random.default_rng([seed, 5, registered().index(lower)])
        noise = sensors.force_noise_N * rng.standard_normal((len(bases), n))
        loop, seat = self.loop, self.settings
        i_range = tuple(float(i) for i in loop.current_range_A)
        context = ControllerContext(self.law, i_range, float(seat.passive_current_A), self.lower_levels)
        return simulate_rig(
            self.testbed, self.rig, self.smc, self.law, self.forward_net, self.inverse_net, self.model_rate_factor,
            bases, lower=lower, initial_temperature_C=temperature_C,
            passive_current_A=float(seat.passive_current_A), i_range_A=i_range, band_limit=bool(loop.band_limit),
            reference_filter_Hz=float(seat.reference_filter_Hz), observer_pole_factor=float(loop.observer_pole_factor),
            force_noise_N=noise, force_offset_N=float(sensors.force_offset_N),
            project_desired=bool(seat.project_desired), desired_lag_s=float(seat.desired_lag_s), context=context,
        )  # fmt: skip


def _equal_length(roads: dict[str, RoadProfile]) -> list[list[str]]:
    """The road names grouped by run length: each group is one batched rig call."""
    groups: dict[int, list[str]] = {}
    for name, road in roads.items():
        groups.setdefault(road.time_s.size, []).append(name)
    return list(groups.values())


def run_experiments(setup: RigSetup, roads: dict[str, RoadProfile], temperatures: Mapping[str, float],
                    seed: int) -> dict[tuple[str, str, str], pd.DataFrame]:  # fmt: skip
    """Every (condition, road, lower level) experiment: its time series as a frame."""
    bases = {name: setup.base_motion(road) for name, road in roads.items()}
    out = {}
    for condition, temperature in temperatures.items():
        for lower in registered():
            for names in _equal_length(roads):
                resp = setup.run([bases[n] for n in names], lower, temperature, seed)
                for j, name in enumerate(names):
                    f = resp.frame(j)
                    f.insert(1, "road_m", roads[name].elevation_m)
                    out[(condition, name, lower)] = f
    return out


def tracking_row(frame: pd.DataFrame, settle_s: float) -> dict[str, float]:
    """Force tracking of one experiment after ``settle_s``: ``max_error_kN`` [kN], ``mse_kN2`` [kN^2]."""
    sel = frame[frame["time_s"] >= settle_s]
    e = (sel["force_desired_N"] - sel["force_N"]).to_numpy() * 1e-3
    return {"max_error_kN": float(np.abs(e).max()), "mse_kN2": float(np.mean(e * e))}


def paper_table(runs, condition: str, lower: str, roads: list[str], settle: Mapping[str, float], ref, key: str):
    """Table 3-6: rows per road with our ``max_error_kN``, ``mse_kN2`` beside the paper's and the ratios."""
    from ..tables import reference

    rows = []
    for road in roads:
        m = tracking_row(runs[(condition, road, lower)], settle[road])
        pmax, pmse = reference(ref, f"{key}_{road}_max_error"), reference(ref, f"{key}_{road}_mse")
        rows.append({"road": road, **m, "paper_max_error_kN": pmax, "paper_mse_kN2": pmse,
                     "ratio_max_error_kN": m["max_error_kN"] / pmax, "ratio_mse_kN2": m["mse_kN2"] / pmse})  # fmt: skip
    return pd.DataFrame(rows)


def comfort_table(runs, settle: Mapping[str, float]) -> pd.DataFrame:
    """Ride comfort and piston motion of every experiment (after each road's settle time)."""
    rows = []
    for (condition, road, lower), f in runs.items():
        sel = f[f["time_s"] >= settle[road]]
        rc = ride_comfort(sel["time_s"].to_numpy(), sel["seat_acceleration_m_s2"].to_numpy(),
                          sel["stroke_m"].to_numpy()).as_dict()  # fmt: skip
        v = sel["piston_velocity_m_s"].to_numpy()
        rows.append({
            "condition": condition, "road": road, "controller": lower, **rc,
            "piston_speed_max_m_s": float(np.abs(v).max()), "piston_velocity_min_m_s": float(v.min()),
            "piston_velocity_max_m_s": float(v.max()), "temperature_end_C": float(sel["temperature_C"].iloc[-1]),
            **tracking_row(f, settle[road]),
        })  # fmt: skip
    return pd.DataFrame(rows)


def temperature_sweep(setup: RigSetup, road: RoadProfile, temperatures_C, settle_s: float, seed: int) -> pd.DataFrame:
    """Force tracking of every tracking controller (OLC-IM and the cascade first) on one road as the damper
    temperature rises (one batched call per controller, one run per temperature)."""
    base = setup.base_motion(road)
    temps = np.asarray(temperatures_C, dtype=float)
    rows = []
    for lower in tracking_controllers(("olc_im", "cascade")):
        resp = setup.run([base] * temps.size, lower, temps, seed)
        for j, T in enumerate(temps):
            rows.append({"temperature_C": float(T), "controller": lower, **tracking_row(resp.frame(j), settle_s)})
    return pd.DataFrame(rows)


PAPER_TABLES: dict[str, tuple[str, str]] = {  # Tables 3-6: table -> (condition, lower level)
    "table3": ("room", "cascade"), "table4": ("room", "olc_im"),
    "table5": ("hot", "cascade"), "table6": ("hot", "olc_im"),
}  # fmt: skip


def paper_tables(runs, roads: list[str], settle: Mapping[str, float], ref) -> dict[str, pd.DataFrame]:
    """Tables 3-6 (:data:`PAPER_TABLES`) from the experiments ``runs`` (:func:`run_experiments`)."""
    return {key: paper_table(runs, cond, lower, roads, settle, ref, key)
            for key, (cond, lower) in PAPER_TABLES.items()}  # fmt: skip


def series_frame(runs, every: int) -> pd.DataFrame:
    """Every experiment's time series, every ``every``-th control step, ``test_id`` = ``condition/road/lower``."""
    frames = []
    for (cond, road, lower), f in runs.items():
        f = f.iloc[::every].copy()
        f.insert(0, "test_id", f"{cond}/{road}/{lower}")
        frames.append(f)
    return pd.concat(frames, ignore_index=True)
