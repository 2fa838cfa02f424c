"""The informative protocol and its configuration: what the excitation holds, and bad values named by key."""

from __future__ import annotations

import numpy as np
import pytest

from mrcascade.config import ConfigError, validate_config
from mrcascade.informative import (
    CurrentProgramme,
    InformativeProtocol,
    Stroke,
    current_command,
    informative_excitations,
)
from mrcascade.settings import InformativeProtocolSettings, from_mapping


@pytest.fixture
def protocol(default_config) -> InformativeProtocol:
    spec = default_config["identification_study"]["protocol"]
    return InformativeProtocol.from_settings(from_mapping(InformativeProtocolSettings, spec, "protocol"))


def test_every_stroke_runs_under_every_programme(protocol):
    exc = informative_excitations(protocol, 1000.0, seed=3)
    assert len(exc) == len(protocol.strokes) * len(protocol.currents)
    assert len({e.test_id for e in exc}) == len(exc)
    by_stroke = {}
    for e in exc:
        by_stroke.setdefault(e.test_id.rsplit("_", 1)[0], []).append(e)
    for group in by_stroke.values():  # the same stroke under each programme, other currents
        np.testing.assert_array_equal(group[0].displacement_m, group[1].displacement_m)
        assert not np.array_equal(group[0].current_cmd_A, group[1].current_cmd_A)


def test_the_current_varies_within_its_range_during_every_stroke(protocol):
    for e in informative_excitations(protocol, 1000.0, seed=3):
        assert e.current_cmd_A.min() >= 0.0 and e.current_cmd_A.max() <= 1.0
        changes = np.count_nonzero(np.diff(e.current_cmd_A))
        assert changes >= 20, e.test_id  # steps every 10-200 ms, or a multisine: many changes in 6 s
        assert np.ptp(e.current_cmd_A) > 0.5, e.test_id


def test_the_strokes_reach_lockup_and_reverse_at_several_speeds(protocol):
    exc = {e.test_id: e for e in informative_excitations(protocol, 1000.0, seed=3)}
    lock = exc["info_lockup_steps"]
    assert np.abs(lock.velocity_m_s).max() == pytest.approx(2 * np.pi * 1e-3 * 1.0, rel=0.02)
    for name, speed in (("slow_legs", 0.01), ("fast_legs", 0.1)):
        v = exc[f"info_{name}_steps"].velocity_m_s
        assert np.abs(v).max() == pytest.approx(speed, rel=0.01)
        assert np.count_nonzero(np.diff(np.sign(v[np.abs(v) > 0.5 * speed])) != 0) >= 2  # reversals
    x = exc["info_random_steps"].displacement_m
    assert np.sqrt(np.mean(x[1000:] ** 2)) == pytest.approx(4e-3, rel=0.2)


def test_the_excitation_is_seeded():
    prog = CurrentProgramme("s", "steps", (0.0, 1.0), hold_s=(0.01, 0.2))
    t = np.arange(2000) * 1e-3
    a = current_command(prog, t, np.random.default_rng(4))
    np.testing.assert_array_equal(a, current_command(prog, t, np.random.default_rng(4)))
    assert not np.array_equal(a, current_command(prog, t, np.random.default_rng(5)))


def test_a_stroke_without_its_parameters_is_refused():
    with pytest.raises(ValueError, match="a sine stroke needs"):
        Stroke("x", "sine", amplitude_mm=1.0)
    with pytest.raises(ValueError, match="kind must be steps or multisine"):
        CurrentProgramme("y", "ramp")


@pytest.mark.parametrize(
    ("path", "value", "key", "words"),
    [
        (("protocol", "strokes", "small", "kind"), "square", "identification_study.protocol.strokes.small.kind",
         "is not one of"),
        (("protocol", "strokes", "small"), {"kind": "sine", "amplitude_mm": 4.0},
         "identification_study.protocol.strokes.small", "needs ['frequency_Hz']"),
        (("protocol", "currents", "steps", "hold_s"), [0.2, 0.01], "identification_study.protocol.currents.steps"
         ".hold_s", "first value must be below"),
        (("protocol", "currents", "multisine", "range_A"), [0.0, 2.5],
         "identification_study.protocol.currents.multisine.range_A[1]", "maximum"),
        (("protocol", "ramp_s"), 7.0, "identification_study.protocol.ramp_s", "below its duration_s"),
        (("training_kinds",), ["sine"], "identification_study.training_kinds", "does not contain"),
        (("structures", "gru", "check_every"), 5000, "identification_study.structures.gru.check_every",
         "must not exceed"),
        (("structures", "narx", "output_lags"), [0], "identification_study.structures.narx.output_lags[0]",
         "minimum"),
    ],
)  # fmt: skip
def test_bad_study_values_name_their_key(config, path, value, key, words):
    node = config["identification_study"]
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    with pytest.raises(ConfigError) as err:
        validate_config(config)
    assert f"config key {key}" in str(err.value)
    assert words in str(err.value)
