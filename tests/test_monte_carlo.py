"""The Monte Carlo study's parts: gains mapped to a rate, the statistics over seeds, the parameter
uncertainty file, and seeds that reproduce the nominal run when their randomness is switched off."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mrcascade.control import closed_loops
from mrcascade.control.rates import gains_at_rate
from mrcascade.control.section4 import TrackingSetup, table2_study
from mrcascade.control.section4_seeds import table2_seed_rows
from mrcascade.control.triple_step import TripleStepGains, TripleStepLaw, error_poles
from mrcascade.seeds import SeedTables, share_verdict, statistics_columns, wilson_interval, with_statistics
from mrcascade.settings import ReferenceSettings, from_mapping
from mrcascade.testbed.params import DamperParams
from mrcascade.testbed.rig import Testbed
from mrcascade.testbed.uncertainty import ParameterUncertainty

from .test_controllers import LOWER_LEVELS
from .test_section4 import COMPOSITE, LINEAR, LOOP, MOTION, SINE, _inverse_net, _law

PAPER = TripleStepGains(3994.0, 2496.0, 2000.0)  # the paper's gains (config control.gains)

# --------------------------------------------------------------------------- gains at another rate


def test_mapped_gains_keep_the_z_plane_poles_of_the_design():
    mapped = gains_at_rate(PAPER, "corrected", 10_000.0, 1_000.0)
    z_design = np.sort_complex(np.exp(error_poles(PAPER, "corrected") / 10_000.0))
    z_mapped = np.sort_complex(np.exp(error_poles(mapped, "corrected") / 1_000.0))
    np.testing.assert_allclose(z_mapped, z_design, rtol=1e-9)
    same = gains_at_rate(PAPER, "corrected", 10_000.0, 10_000.0)
    np.testing.assert_allclose([same.k0, same.k1, same.k2], [PAPER.k0, PAPER.k1, PAPER.k2], rtol=1e-9)


def test_the_mapped_law_is_stable_at_1kHz_where_the_design_gains_are_not():
    law = _law()
    plant = law.plant
    radius = {}
    for name, gains in (("paper", PAPER), ("mapped", gains_at_rate(PAPER, "corrected", 10_000.0, 1_000.0))):
        sampled = TripleStepLaw(plant=plant, gains=gains, dt=1e-3, form="corrected", output_gain="corrected")
        radius[name] = float(np.abs(closed_loops.sampled_closed_loop(sampled).poles()).max())
    assert radius["paper"] > 1.0 > radius["mapped"]


def test_gains_cannot_be_mapped_for_the_printed_form_or_a_bad_rate():
    with pytest.raises(ValueError, match="corrected form only"):
        gains_at_rate(PAPER, "printed", 10_000.0, 1_000.0)
    with pytest.raises(ValueError, match="positive and finite"):
        gains_at_rate(PAPER, "corrected", 10_000.0, 0.0)


# --------------------------------------------------------------------------- statistics over seeds


def test_wilson_interval_known_values():
    z2 = 1.959963984540054**2
    lo, hi = wilson_interval(0, 20, 0.95)
    assert lo == 0.0 and hi == pytest.approx(z2 / (20 + z2), rel=1e-12)  # k = 0: z^2 / (n + z^2)
    lo, hi = wilson_interval(5, 20, 0.95)
    assert (round(lo, 3), round(hi, 3)) == (0.112, 0.469)
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson_interval(21, 20, 0.95)


@given(n=st.integers(1, 500), data=st.data())
def test_wilson_interval_holds_the_share_and_mirrors(n, data):
    k = data.draw(st.integers(0, n))
    lo, hi = wilson_interval(k, n, 0.95)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    lo2, hi2 = wilson_interval(n - k, n, 0.95)
    assert lo == pytest.approx(1.0 - hi2, abs=1e-12) and hi == pytest.approx(1.0 - lo2, abs=1e-12)


@pytest.mark.parametrize(("k", "verdict"), [(20, "holds"), (15, "holds"), (14, "undecided"), (10, "undecided"),
                                            (6, "undecided"), (5, "does not hold"), (0, "does not hold")])  # fmt: skip
def test_a_share_of_seeds_decides_only_when_its_interval_is_clear_of_one_half(k, verdict):
    got, lo, hi = share_verdict(k, 20, 0.95)
    assert got == verdict
    assert (lo > 0.5) == (verdict == "holds") and (hi < 0.5) == (verdict == "does not hold")


def _mc(values: dict[int, list[float]]) -> pd.DataFrame:
    rows = []
    for seed, (sine, random) in values.items():
        for road, v in (("sine", sine), ("random", random)):
            rows.append({"study": "seat", "seed": seed, "condition": "room", "road": road, "controller": "cascade",
                         "max_error_kN": v, "mse_kN2": v * v})  # fmt: skip
        rows.append({"study": "seat", "seed": seed, "condition": "room", "road": "sine", "controller": "olc_im",
                     "max_error_kN": 9.0, "mse_kN2": 81.0})  # fmt: skip
    return pd.DataFrame(rows)


def test_with_statistics_adds_the_quantiles_over_the_seeds_of_each_key():
    mc = _mc({0: [1.0, 10.0], 1: [2.0, 20.0], 2: [4.0, 30.0], 3: [3.0, 40.0], 4: [5.0, 50.0]})
    nominal = pd.DataFrame({"road": ["sine", "random", "bump10"], "max_error_kN": [0.5, 0.6, 0.7]})
    out = with_statistics(nominal, mc, "table3.csv", ["max_error_kN"], roads=["sine", "random"])
    assert list(out.columns) == ["road", "max_error_kN", *statistics_columns(["max_error_kN"])]
    sine = np.array([1.0, 2.0, 4.0, 3.0, 5.0])
    row = out.set_index("road").loc["sine"]
    assert row["max_error_kN_median"] == 3.0  # the olc_im rows are not Table 3's
    assert row["max_error_kN_p05"] == pytest.approx(np.quantile(sine, 0.05))
    assert row["max_error_kN_p95"] == pytest.approx(np.quantile(sine, 0.95))
    assert out.set_index("road").loc["random", "max_error_kN_median"] == 30.0
    assert math.isnan(out.set_index("road").loc["bump10", "max_error_kN_median"])  # no seed has that key
    assert row["max_error_kN"] == 0.5  # the nominal column is kept as it is


def test_a_seed_view_is_the_nominal_table_of_that_seed():
    mc = _mc({0: [1.0, 10.0], 1: [2.0, 20.0]})
    seeds = SeedTables(mc, ("sine", "random"))
    assert seeds.seeds == [0, 1] and seeds.tables == {"table3.csv", "table4.csv", "table5.csv", "table6.csv",
                                                      "ride_comfort.csv"}  # fmt: skip
    view = seeds.view(1)
    assert view["table3.csv"][["road", "max_error_kN"]].to_dict("list") == {"road": ["sine", "random"],
                                                                            "max_error_kN": [2.0, 20.0]}  # fmt: skip
    assert view["table4.csv"]["max_error_kN"].tolist() == [9.0] and view["table5.csv"].empty
    assert seeds.view(1) is view  # built once


# --------------------------------------------------------------------------- the parameter uncertainty


def _uncertainty() -> ParameterUncertainty:
    names = ("c0_a", "alpha_a")
    cov = np.array([[0.01, 0.002], [0.002, 0.04]])
    return ParameterUncertainty(names, np.log([2.0e3, 1.0e4]), cov, {"beta": 59.0}, 53.7, 0.963, 1000)


def test_the_uncertainty_file_round_trips(tmp_path):
    u = _uncertainty()
    back = ParameterUncertainty.load(u.save(tmp_path / "u.json"))
    assert back.names == u.names and back.held == u.held and back.inflation == u.inflation
    np.testing.assert_array_equal(back.covariance, u.covariance)
    np.testing.assert_array_equal(back.theta, u.theta)


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d.pop("covariance"), "KeyError"),
    (lambda d: d.update(names=["c0_a", "no_such_parameter"]), "unknown or inconsistent parameters"),
    (lambda d: d.update(theta=[1.0]), "unknown or inconsistent parameters"),
    (lambda d: d.update(covariance=[[1.0, 0.0], [0.0, float("nan")]]), "unknown or inconsistent parameters"),
    (lambda d: d.update(samples="many"), "ValueError"),
])  # fmt: skip
def test_a_malformed_uncertainty_file_is_refused_naming_the_file(tmp_path, edit, message):
    d = _uncertainty().to_dict()
    edit(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=rf"{path}: .*{message}"):
        ParameterUncertainty.load(path)
    path.write_text("{not json")
    with pytest.raises(ValueError, match=rf"{path}: not a parameter-uncertainty file"):
        ParameterUncertainty.load(path)


def test_draws_perturb_only_the_uncertain_parameters_and_follow_the_covariance(default_config):
    tb = Testbed.from_config(default_config["testbed"])
    base = tb.damper
    u = _uncertainty()
    rng = np.random.default_rng(7)
    draws = [u.draw(tb, rng).damper for _ in range(4000)]
    theta = np.array([[math.log(d.c0_a), math.log(d.alpha_a)] for d in draws])
    np.testing.assert_allclose(np.cov(theta.T), u.covariance, rtol=0.1, atol=1.2e-3)  # about 4 standard errors
    np.testing.assert_allclose(theta.mean(axis=0), u.theta, atol=0.01)
    untouched = [n for n in DamperParams.UNITS if n not in u.names]
    assert all(getattr(d, n) == getattr(base, n) for d in draws[:50] for n in untouched)


# --------------------------------------------------------------------------- seeds without randomness


def test_a_seed_without_noise_reproduces_the_nominal_table2(random_frame, random_net):
    fwd = random_net(random_frame(), q=5, seed=3)
    references = {name: from_mapping(ReferenceSettings, {**spec, "duration_s": 0.3, "settle_s": 0.1})
                  for name, spec in (("fig11", SINE), ("fig12", COMPOSITE))}  # fmt: skip
    setup = TrackingSetup(fwd, _inverse_net(), LINEAR, _law(), 5, LOOP, MOTION, lower_levels=LOWER_LEVELS)
    ref = pd.DataFrame({"value": [0.0725]}, index=pd.Index(["table2_fig11_max_error"], name="id"))
    nominal = table2_study(setup, references, ref, noise_N=0.0, seed=1)
    chosen = nominal.motion[nominal.motion["chosen"]]
    leads = dict(zip(chosen["signal"], chosen["lead_ms"], strict=True))
    rows = pd.DataFrame(table2_seed_rows(setup, references, leads, 0.0, 1, [0, 1, 2]))
    assert len(rows) == 3 * len(nominal.table2)
    merged = rows.merge(nominal.table2, on=["signal", "controller"], suffixes=("", "_nominal"))
    for q in ("max_error_kN", "mse_kN2", "error_pct"):
        np.testing.assert_allclose(merged[q], merged[f"{q}_nominal"], rtol=1e-12, atol=0.0, err_msg=q)
    noisy = pd.DataFrame(table2_seed_rows(setup, references, leads, 5.0, 1, [0, 1]))
    differ = noisy.groupby(["signal", "controller"])["mse_kN2"].nunique()
    assert (differ.drop("olc_im", level="controller") == 2).all()  # the feedback laws see each seed's noise
    assert (differ.xs("olc_im", level="controller") == 1).all()  # the open loop never reads the force sensor
