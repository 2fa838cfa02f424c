"""Typed settings: built once from the validated config, derived quantities in one place, views of sections."""

from __future__ import annotations

import dataclasses

import pytest

from mrcascade.config import settings_of
from mrcascade.settings import (
    ForwardTraining,
    LoopSettings,
    ReferenceSettings,
    SeatSettings,
    Settings,
    SettingsError,
    as_params,
    from_mapping,
    pick,
)


def test_every_section_is_typed_and_frozen(default_config):
    s = settings_of(default_config)
    assert isinstance(s, Settings) and s.seed == default_config["seed"]
    assert s.protocol.sine.currents_A == tuple(default_config["protocol"]["sine"]["currents_A"])
    assert isinstance(s.simulation.references["fig12"], ReferenceSettings)
    assert s.seat.roads["random"].kind == "iso8608" and s.seat.roads["sine"].ramp_s == 0.5
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.seed = 1  # type: ignore[misc]


def test_the_derived_quantities_are_computed_once_from_their_keys(default_config):
    s = settings_of(default_config)
    ident, sensors, control = default_config["identification"], default_config["testbed"]["sensors"], s.control
    assert s.model_sample_time_s == ident["decimate"] / sensors["rate_Hz"]  # 2 ms
    assert s.model_rate_factor == round(s.model_sample_time_s * control.rate_Hz) == 20
    assert s.simulation_recording_sample_time_s == default_config["simulation"]["record_every"] / control.rate_Hz
    assert s.seat_recording_sample_time_s == default_config["seat"]["record_every"] / control.rate_Hz


def test_a_view_holds_exactly_the_keys_of_a_rules_params(default_config):
    ident = default_config["identification"]
    keys = ("decimate", "training_kinds", "train_fraction", "validation_fraction", "split_blocks", "forward")
    training = from_mapping(ForwardTraining, {k: ident[k] for k in keys}, "identification")
    assert training.split.split_blocks == ident["split_blocks"] and training.forward.n_hidden == 12
    assert training.forward.one_step["max_epochs"] == 200  # kept as given: an integer stays an integer
    loop = pick(LoopSettings, default_config["simulation"], "simulation")
    assert loop == LoopSettings(True, (0.0, 1.0), 2.0)
    # a rule may carry a part of a section: the seat rules leave out the figures' roads
    seat = from_mapping(SeatSettings, {k: v for k, v in default_config["seat"].items() if "fig" not in k}, "seat")
    assert seat.fig16_road == "" and seat.rig_settings.sensors == default_config["seat"]["sensors"] == "measured"
    assert seat.passive.sweep_currents_A == tuple(default_config["seat"]["passive"]["sweep_currents_A"])


def test_plain_params_round_trip(default_config):
    s = settings_of(default_config)
    again = from_mapping(Settings, as_params(s))
    assert again == s
    assert as_params(s.simulation.references["fig12"])["frequencies_Hz"] == [0.5, 3.0]
    assert s.simulation.references["fig12"].spec() == {
        "kind": "composite", "amplitude_N": 2000.0, "duration_s": 4.0, "settle_s": 2.0, "offset_N": 1000.0,
        "frequencies_Hz": [0.5, 3.0],
    }  # fmt: skip


@pytest.mark.parametrize(
    ("mapping", "message"),
    [
        ({"band_limit": True, "current_range_A": [0.0, 1.0]}, "config key simulation.observer_pole_factor: missing"),
        ({"band_limit": True, "current_range_A": [0, 1], "observer_pole_factor": 2, "extra": 1},
         "config key simulation.extra: unknown key of LoopSettings"),
        ({"band_limit": "yes", "current_range_A": [0, 1], "observer_pole_factor": 2},
         "config key simulation.band_limit: expected true or false"),
        ({"band_limit": True, "current_range_A": 1.0, "observer_pole_factor": 2},
         "config key simulation.current_range_A: expected a list"),
        ({"band_limit": True, "current_range_A": [0, "a"], "observer_pole_factor": 2},
         "config key simulation.current_range_A[1]: expected a number"),
    ],
)  # fmt: skip
def test_a_bad_value_names_its_key(mapping, message):
    with pytest.raises(SettingsError, match=message.replace("[", r"\[").replace("]", r"\]")):
        from_mapping(LoopSettings, mapping, "simulation")


def test_the_rules_between_keys_name_the_key(default_config, config):
    config["seat"]["table_roads"] = ["sine", "gravel"]
    with pytest.raises(SettingsError, match=r"config key seat.table_roads: \['gravel'\] not in seat.roads"):
        Settings.from_config(config)
    assert Settings.from_config(default_config).seat.table_roads == ("sine", "random")
