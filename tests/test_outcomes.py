"""A recorded outcome cannot mask a regression: each way a result can go wrong fails naming its row.

Every case doctors a copy of the committed tables (and, to fix the starting
point, the record of one row in a copy of ``resources/``), recomputes the
paper comparison and the claims row by row (:func:`mrcascade.outcomes.check_tables`)
and requires the problem that names the row.
"""

from __future__ import annotations

import re
import shutil

import numpy as np
import pandas as pd
import pytest
import yaml

from mrcascade import outcomes

from .conftest import ROOT

TABLES = ROOT / "results" / "tables"
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


@pytest.fixture
def copies(tmp_path):
    tables = tmp_path / "tables"
    resources = tmp_path / "resources"
    shutil.copytree(TABLES, tables)
    resources.mkdir()
    for name in ("expected_outcomes.csv", "reference_values.csv", "paper_comparison.csv", "claims.csv"):
        shutil.copy(ROOT / "resources" / name, resources / name)
    return tables, resources


def doctor(tables, name: str, query: str, column: str, value) -> None:
    """Set ``column`` of the rows of ``name`` selected by ``query`` to ``value``."""
    path = tables / name
    frame = pd.read_csv(path)
    rows = frame.query(query).index
    assert len(rows) == 1, (name, query)
    frame.loc[rows, column] = value
    frame.to_csv(path, index=False, float_format="%.6g", lineterminator="\n")


def drop_column(tables, name: str, column: str) -> None:
    path = tables / name
    pd.read_csv(path).drop(columns=[column]).to_csv(path, index=False, float_format="%.6g", lineterminator="\n")


def record(resources, kind: str, rid: str, expected: str, side: str = "") -> None:
    """Record ``expected`` (and ``side``) for one row in the copy of the expected outcomes."""
    path = resources / "expected_outcomes.csv"
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    hit = (frame["kind"] == kind) & (frame["id"] == rid)
    assert hit.sum() == 1, rid
    frame.loc[hit, ["expected", "side"]] = [expected, side]
    frame.to_csv(path, index=False, lineterminator="\n")


def problems(copies) -> list[str]:
    tables, resources = copies
    return outcomes.check_tables(tables, resources, CONFIG["seat"]["table_roads"], CONFIG["monte_carlo"]["confidence"])


PAPER_T3_SINE_MAX = float(
    pd.read_csv(ROOT / "resources" / "reference_values.csv").set_index("id").loc["table3_sine_max_error", "value"]
)
T3_SINE = ("table3.csv", "road == 'sine'", "max_error_kN_median")  # Tables 3-6 compare the median over the seeds


def test_the_undoctored_copies_have_no_problem(copies):
    assert problems(copies) == []


def test_a_nan_fails_naming_the_row(copies):
    doctor(copies[0], *T3_SINE, np.nan)
    found = problems(copies)
    assert "number table3_sine_max_error: ours is nan (no value was produced)" in found


def test_an_error_fails_naming_the_row(copies):
    drop_column(copies[0], "table4.csv", "mse_kN2_median")
    found = problems(copies)
    for rid in ("table4_sine_mse", "table4_random_mse"):
        assert any(p.startswith(f"number {rid}: error: ") and "mse_kN2_median" in p for p in found), found


def test_a_miss_moving_to_the_other_side_fails_naming_the_row(copies):
    tables, resources = copies
    record(resources, "number", "table3_sine_max_error", "outside", "below")
    doctor(tables, *T3_SINE, 0.1 * PAPER_T3_SINE_MAX)  # the recorded side: no problem
    assert not [p for p in problems(copies) if "table3_sine_max_error" in p]
    doctor(tables, *T3_SINE, 10 * PAPER_T3_SINE_MAX)  # the other side of the band
    found = [p for p in problems(copies) if p.startswith("number table3_sine_max_error")]
    assert len(found) == 1 and "outside (above), recorded outside (below)" in found[0], found


@pytest.mark.parametrize(("recorded", "side", "factor", "got"), [
    ("within", "", 10.0, "outside (above), recorded within"),
    ("outside", "above", 1.0, "within, recorded outside (above)"),
])  # fmt: skip
def test_a_number_verdict_flipping_either_way_fails_naming_the_row(copies, recorded, side, factor, got):
    tables, resources = copies
    record(resources, "number", "table3_sine_max_error", recorded, side)
    doctor(tables, *T3_SINE, factor * PAPER_T3_SINE_MAX)
    found = [p for p in problems(copies) if p.startswith("number table3_sine_max_error")]
    assert len(found) == 1 and got in found[0], found


# s23_previous_force_one_step: forward_model.csv[one-step trained, one-step, test]:mse_kN2 < forward_ablation.csv[test]
CLAIM = "s23_previous_force_one_step"
LHS = ("forward_model.csv", "network == 'one-step trained' and mode == 'one-step' and part == 'test'", "mse_kN2")


@pytest.mark.parametrize(("recorded", "lhs", "got"), [
    ("holds", 1e9, "does not hold, recorded holds"),
    ("does not hold", 0.0, "holds, recorded does not hold"),
])  # fmt: skip
def test_a_claim_verdict_flipping_either_way_fails_naming_the_claim(copies, recorded, lhs, got):
    tables, resources = copies
    record(resources, "claim", CLAIM, recorded)
    doctor(tables, *LHS, lhs)
    found = [p for p in problems(copies) if p.startswith(f"claim {CLAIM}:")]
    assert len(found) == 1 and got in found[0], found


def test_a_claim_judged_over_the_seeds_flips_with_the_seeds_naming_the_claim(copies):
    """seat_3 holds in the nominal tables but in too few seeds: the seeds, not the nominal run, decide."""
    tables = copies[0]
    assert not [p for p in problems(copies) if p.startswith("claim seat_3:")]
    path = tables / "monte_carlo.csv"
    mc = pd.read_csv(path)
    hot = (mc["study"] == "seat") & (mc["condition"] == "hot") & (mc["controller"] == "cascade")
    mc.loc[hot, "max_error_kN"] = 1e-3  # the cascade's hot maximum error far below OLC-IM's in every seed
    mc.to_csv(path, index=False, float_format="%.6g", lineterminator="\n")
    found = [p for p in problems(copies) if p.startswith("claim seat_3:")]
    assert len(found) == 1 and "holds, recorded does not hold" in found[0] and "holds in 20 of 20 seeds" in found[0]


def test_a_claim_that_cannot_be_evaluated_fails_naming_the_claim(copies):
    drop_column(copies[0], "forward_ablation.csv", "mse_kN2")
    found = problems(copies)
    assert any(p.startswith(f"claim {CLAIM}: error: ") for p in found), found


@pytest.mark.parametrize(("line", "message"), [
    ("number,x,inside,,", "expected must be one of ('within', 'outside')"),
    ("number,x,outside,,", "a miss needs its side"),
    ("number,x,within,above,", "a number within its band has no side"),
    ("claim,x,holds,below,", "a claim has no side"),
    ("claim,x,maybe,,", "expected must be one of ('holds'"),
    ("figure,x,holds,,", "kind must be number or claim"),
])  # fmt: skip
def test_a_malformed_record_is_refused_naming_file_and_line(tmp_path, line, message):
    path = tmp_path / "expected_outcomes.csv"
    path.write_text("kind,id,expected,side,reason\nnumber,ok,within,,\n" + line + "\n")
    with pytest.raises(outcomes.OutcomeError, match=rf"line 3 .*{re.escape(message)}"):
        outcomes.read_expected_outcomes(path)


def test_a_row_recorded_twice_is_refused(tmp_path):
    path = tmp_path / "expected_outcomes.csv"
    path.write_text("kind,id,expected,side,reason\nclaim,a,holds,,\nclaim,a,holds,,\n")
    with pytest.raises(outcomes.OutcomeError, match=r"line 3 .*recorded twice"):
        outcomes.read_expected_outcomes(path)
