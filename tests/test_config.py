"""Configuration validation: every bad value is rejected with a message naming its key."""

from __future__ import annotations

import pytest

from mrcascade.config import ConfigError, load_config, validate_config

from .conftest import ROOT


def test_default_and_reduced_configs_are_valid(default_config):
    reduced = load_config(ROOT / "config" / "config.yaml", ROOT / ".test" / "config.yaml")
    assert reduced["protocol"]["sine"]["frequencies_Hz"] != default_config["protocol"]["sine"]["frequencies_Hz"]
    assert reduced["testbed"] == default_config["testbed"]  # the merge keeps untouched blocks


@pytest.mark.parametrize(
    ("path", "value", "key", "words"),
    [
        (("testbed", "damper", "k0"), "abc", "testbed.damper.k0", "not of type 'number'"),
        (("protocol", "sine", "frequencies_Hz"), [-0.38, 0.8], "protocol.sine.frequencies_Hz[0]", "minimum"),
        (("protocol", "sine", "currents_A"), [0.0, 2.5], "protocol.sine.currents_A[1]", "maximum of 2"),
        (("protocol", "heating", "current_A"), -0.1, "protocol.heating.current_A", "minimum"),
        (("testbed", "sensors", "rate_Hz"), 0, "testbed.sensors.rate_Hz", "minimum"),
        (("testbed", "force_dynamics", "damping_ratio"), -0.4, "testbed.force_dynamics.damping_ratio", "minimum"),
        (("calibration", "parameters"), ["alpha_a", "alpha_z"], "calibration.parameters[1]", "is not one of"),
        (("seed",), 1.5, "seed", "not of type 'integer'"),
        (("control", "rate_Hz"), 3333.0, "control.rate_Hz", "whole number of control steps"),
        (("simulation", "current_range_A"), [1.0, 0.0], "simulation.current_range_A", "lowest current"),
        (("simulation", "references", "fig11", "settle_s"), 5.0, "simulation.references.fig11.settle_s", "below"),
        (("simulation", "five_frequency", "settle_cycles"), 9, "simulation.five_frequency.settle_cycles", "below"),
        (("simulation", "network_update"), "zoh", "simulation.network_update", "is not one of"),
        (("seat", "table_roads"), ["sine", "gravel"], "seat.table_roads", "['gravel'] not in seat.roads"),
        (("seat", "temperature_sweep", "road"), "gravel", "seat.temperature_sweep.road", "not in seat.roads"),
        (("seat", "roads", "sine", "settle_s"), 7.0, "seat.roads.sine.settle_s", "below its duration_s"),
        (("seat", "rig", "mass_kg"), -80.0, "seat.rig.mass_kg", "minimum"),
        (("seat", "sensors"), "perfect", "seat.sensors", "is not one of"),
        (("seat", "demand_definition"), "smoothed", "seat.demand_definition", "is not one of"),
        (("seat", "passive", "sweep_currents_A"), [0.0, 1.5], "seat.passive.sweep_currents_A", "current_range_A"),
        (("seat", "passive", "fixed_criterion"), "lowest_stroke", "seat.passive.fixed_criterion", "is not one of"),
        (("monte_carlo", "seeds"), 0, "monte_carlo.seeds", "minimum"),
        (("monte_carlo", "confidence"), 1.0, "monte_carlo.confidence", "maximum"),
        (("monte_carlo", "parameter_inflation"), "double", "monte_carlo.parameter_inflation", "is not one of"),
        (
            ("control", "lower_levels", "cascade_1kHz", "rate_Hz"),
            3000.0,
            "control.lower_levels.cascade_1kHz.rate_Hz",
            "whole",
        ),
        (("identification", "hidden_study", "seeds"), [1, 1], "identification.hidden_study.seeds", "non-unique"),
    ],
)
def test_bad_values_name_their_key(config, path, value, key, words):
    node = config
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    with pytest.raises(ConfigError) as err:
        validate_config(config)
    assert f"config key {key}:" in str(err.value)
    assert words in str(err.value)


def test_unknown_key_is_named(config):
    config["testbed"]["thermal"]["ambiant_C"] = 25.0
    with pytest.raises(ConfigError, match=r"config key testbed\.thermal\.ambiant_C: unknown key"):
        validate_config(config)


def test_missing_key_is_named(config):
    del config["protocol"]["sine"]["cycles"]
    with pytest.raises(ConfigError, match=r"config key protocol\.sine: 'cycles' is a required property"):
        validate_config(config)


def test_one_speed_per_frequency(config):
    config["protocol"]["sine"]["peak_speeds_m_s"] = [0.052, 0.131]
    with pytest.raises(ConfigError, match=r"protocol\.sine\.peak_speeds_m_s: needs one speed per entry"):
        validate_config(config)


def test_figure_frequency_must_be_generated(config):
    config["figures"]["fig02_frequency_Hz"] = 0.5
    with pytest.raises(ConfigError, match=r"figures\.fig02_frequency_Hz"):
        validate_config(config)


def test_yaml_exponent_pitfall_is_caught(tmp_path):
    # PyYAML reads 3.63e6 (no sign in the exponent) as a string; the schema must reject it.
    text = (ROOT / "config" / "config.yaml").read_text().replace("gamma: 3.63e+6", "gamma: 3.63e6", 1)
    assert "gamma: 3.63e6 " in text
    path = tmp_path / "config.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"testbed\.damper\.gamma: '3\.63e6' is not of type 'number'"):
        load_config(path)


def test_conda_environment_has_the_pip_pins():
    import yaml

    pins = {
        line.strip()
        for line in (ROOT / "envs" / "requirements.txt").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    }
    env = yaml.safe_load((ROOT / "envs" / "environment.yaml").read_text())
    pip_section = next(d["pip"] for d in env["dependencies"] if isinstance(d, dict))
    assert set(pip_section) == pins
    assert "torch==2.13.0" in pins
