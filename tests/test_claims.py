"""The claims grammar: verdicts and evidence on small tables, and bad specs and tables rejected by claim id."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from mrcascade.claims import VERDICTS, evaluate_claims, parse_operand, read_claims_spec, referenced_tables

ROOT = Path(__file__).resolve().parents[1]
HEADER = "id,section,claim,check,lhs,op,rhs,factor,why\n"
CAS = "t.csv[controller == 'cascade']"
OLC = "t.csv[controller == 'olc_im']"


@pytest.fixture
def tables(tmp_path) -> Path:
    pd.DataFrame({
        "signal": ["fig11", "fig11", "fig12", "fig12"], "controller": ["cascade", "olc_im"] * 2,
        "max_error_kN": [0.1, 0.2, 0.3, 0.25], "mse_kN2": [1e-4, 2e-3, 2e-4, 3e-3],
    }).to_csv(tmp_path / "t.csv", index=False)  # fmt: skip
    pd.DataFrame({"n_hidden": [3, 4, 12], "nrmse": [0.3, 0.2, 0.1]}).to_csv(tmp_path / "h.csv", index=False)
    return tmp_path


def _spec(tmp_path: Path, *rows: str) -> Path:
    path = tmp_path / "claims.csv"
    path.write_text(HEADER + "".join(r + "\n" for r in rows))
    return path


def _evaluate(tables: Path, *rows: str) -> pd.DataFrame:
    return evaluate_claims(read_claims_spec(_spec(tables, *rows)), tables).set_index("id")


def test_a_holding_and_a_failing_claim_with_their_evidence(tables):
    out = _evaluate(
        tables,
        "ok,4,cascade beats OLC-IM at 5 Hz,compare,t.csv[controller == 'cascade' and signal == 'fig11']:mse_kN2,<,"
        "t.csv[controller == 'olc_im' and signal == 'fig11']:mse_kN2,,",
        "bad,4,the composite max error is below 0.2 kN,compare,max(t.csv[signal == 'fig12']:max_error_kN),<,0.2,,",
    )
    assert out.loc["ok", "verdict"] == "holds"
    assert out.loc["ok", "evidence"] == f"{tables / 't.csv'} (0.0001 < 0.002)"
    assert out.loc["bad", "verdict"] == "does not hold"
    assert out.loc["bad", "evidence"].endswith("(max 0.3 < 0.2)")
    assert out.loc["ok", "section"] == "4" and out.loc["ok", "claim"] == "cascade beats OLC-IM at 5 Hz"


def test_not_testable_gives_its_reason_as_evidence(tables):
    out = _evaluate(tables, "hw,5,the real rig works,not_testable,,,,,the hardware is not here")
    assert out.loc["hw", "verdict"] == "not testable here"
    assert out.loc["hw", "evidence"] == "the hardware is not here"


def test_all_rows_are_compared_row_by_row_and_named(tables):
    out = _evaluate(
        tables,
        f"mse,4,smaller MSE on every signal,compare,all({CAS}:mse_kN2),<,all({OLC}:mse_kN2),,",
        f"max,4,smaller max error on every signal,compare,all({CAS}:max_error_kN),<,all({OLC}:max_error_kN),,",
    )
    assert out.loc["mse", "verdict"] == "holds"
    assert out.loc["mse", "evidence"].endswith("(fig11: 0.0001 < 0.002; fig12: 0.0002 < 0.003)")
    assert out.loc["max", "verdict"] == "does not hold"
    assert out.loc["max", "evidence"].endswith("fig12: 0.3 < 0.25; holds on 1 of 2 rows)")


def test_a_number_rhs_is_scaled_by_the_factor(tables):
    out = _evaluate(
        tables,
        f"f,4,every cascade error is below twice 0.16 kN,compare,all({CAS}:max_error_kN),<,0.16,2,",
        f"g,4,every cascade error is below 0.16 kN,compare,all({CAS}:max_error_kN),<,0.16,,",
    )
    assert out.loc["f", "verdict"] == "holds" and "0.3 < 2 x 0.16" in out.loc["f", "evidence"]
    assert out.loc["g", "verdict"] == "does not hold"


def test_argmin_and_text_equality(tables):
    out = _evaluate(
        tables,
        'q,2.2,12 hidden neurons is best,compare,"argmin(h.csv:nrmse, n_hidden)",==,12,,',
        "c,4,cascade has the smallest 5 Hz error,compare,\"argmin(t.csv[signal == 'fig11']:max_error_kN, controller)\","
        "==,'cascade',,",
        "w,4,OLC-IM has the largest 5 Hz error,compare,\"argmax(t.csv[signal == 'fig11']:max_error_kN, controller)\","
        "==,'cascade',,",
    )
    assert out.loc["q", "verdict"] == "holds" and out.loc["q", "evidence"].endswith("(n_hidden at min nrmse: 12 == 12)")
    assert out.loc["c", "verdict"] == "holds"
    assert out.loc["w", "verdict"] == "does not hold" and "olc_im == cascade" in out.loc["w", "evidence"]


def test_the_seat_claims_are_rows_of_the_spec_evaluated_like_the_others():
    """Section 5's claims are data too: in the repository's spec, checked on the seat tables."""
    spec = read_claims_spec(ROOT / "resources" / "claims.csv").set_index("id")
    seat = spec[spec.index.str.startswith("seat_")]
    expected = [f"seat_{k}" for k in range(1, 9)]
    expected[7:7] = ["seat_7_best_passive"]
    assert list(seat.index) == [*expected, "seat_8_best_passive"] and set(seat["section"]) == {"5"}
    assert set(seat["check"]) == {"compare"}
    tables = {op.table for row in seat.itertuples() for op in (parse_operand(row.lhs), parse_operand(row.rhs))}
    assert tables == {"table3.csv", "table4.csv", "table5.csv", "table6.csv", "ride_comfort.csv"}


@pytest.mark.parametrize(
    ("row", "match"),
    [
        ("x,4,c,compare,t.csv:mse_kN2,=<,1,,", r"claim 'x', column 'op': unknown op '=<'"),
        ("x,4,c,compare,t.csv[signal == 'fig11'],<,1,,", r"claim 'x', column 'lhs': .* is not a table reference"),
        ("x,4,c,compare,[signal == 'fig11']:mse_kN2,<,1,,", r"claim 'x', column 'lhs'"),
        ("x,4,c,compare,0.5,<,1,,", r"claim 'x', column 'lhs': must read a table"),
        ("x,4,c,compare,median(t.csv:mse_kN2),<,1,,", r"claim 'x', column 'lhs': unknown aggregate 'median'"),
        ("x,4,c,compare,t.csv:mse_kN2,<,'cascade',,", r"claim 'x', column 'rhs': a text compares with =="),
        ("x,4,c,compare,t.csv:mse_kN2,<,1,-2,", r"claim 'x', column 'factor'"),
        ("x,4,c,maybe,t.csv:mse_kN2,<,1,,", r"claim 'x', column 'check'"),
        ("x,4,c,not_testable,,,,,", r"claim 'x', column 'why'"),
        ("x,4,c,not_testable,t.csv:mse_kN2,,,,because", r"claim 'x', column 'lhs': must be empty"),
    ],
)
def test_bad_specs_are_rejected_naming_file_id_and_column(tables, row, match):
    path = _spec(tables, row)
    with pytest.raises(ValueError, match=match) as err:
        read_claims_spec(path)
    assert str(path) in str(err.value)


def test_missing_and_duplicated_spec_columns_and_ids(tables):
    path = tables / "claims.csv"
    path.write_text("id,section,claim\nx,4,c\n")
    with pytest.raises(ValueError, match=r"missing column\(s\) \['check'"):
        read_claims_spec(path)
    dup = "x,4,c,not_testable,,,,,because"
    with pytest.raises(ValueError, match=r"claim 'x', column 'id': empty or duplicated"):
        read_claims_spec(_spec(tables, dup, dup))


def test_a_missing_table_is_an_error_naming_the_claim(tables):
    spec = read_claims_spec(_spec(tables, "gone,4,c,compare,table9.csv:mse_kN2,<,1,,"))
    with pytest.raises(FileNotFoundError, match=r"claim gone: table .*table9\.csv does not exist"):
        evaluate_claims(spec, tables)


@pytest.mark.parametrize(
    ("row", "match"),
    [
        ("e,4,c,compare,t.csv[signal == 'fig9']:mse_kN2,<,1,,", r"claim e: t\.csv\[signal == 'fig9'\] selects no row"),
        ("e,4,c,compare,t.csv[sig == 'fig11']:mse_kN2,<,1,,", r"claim e: query .* failed"),
        ("e,4,c,compare,t.csv[signal == 'fig11']:mse,<,1,,", r"claim e: t\.csv has no column 'mse'"),
        ("e,4,c,compare,t.csv[signal == 'fig11']:mse_kN2,<,1,,", r"claim e: .* selects 2 rows"),
        (f"e,4,c,compare,all({CAS}:mse_kN2),<,all(t.csv:mse_kN2),,", r"claim e: 2 rows compared row by row with 4"),
        (f"e,4,c,compare,all({CAS}:mse_kN2),<,all(h.csv[n_hidden > 3]:nrmse),,", r"claim e: the rows do not line up"),
        ("e,4,c,compare,max(t.csv:signal),<,1,,", r"claim e: max needs a numeric column"),
        ("e,4,c,compare,max(t.csv:max_error_kN),==,'cascade',,", r"claim e: text compares with text only"),
    ],
)
def test_bad_references_are_errors_naming_the_claim(tables, row, match):
    spec = read_claims_spec(_spec(tables, row))
    with pytest.raises(ValueError, match=match):
        evaluate_claims(spec, tables)


def test_an_empty_cell_is_an_error_not_a_verdict(tables):
    pd.DataFrame({"road": ["sine"], "mse_kN2": [float("nan")]}).to_csv(tables / "n.csv", index=False)
    spec = read_claims_spec(_spec(tables, "nan,5,c,compare,n.csv:mse_kN2,<,1,,"))
    with pytest.raises(ValueError, match=r"claim nan: column 'mse_kN2' has an empty cell"):
        evaluate_claims(spec, tables)


def test_operands_parse_with_brackets_and_commas_in_the_query():
    op = parse_operand("argmax(r.csv[road in ['bump10', 'bump30']]:wk_rms, controller)")
    assert (op.aggregate, op.table, op.query, op.column, op.by) == (
        "argmax", "r.csv", "road in ['bump10', 'bump30']", "wk_rms", "controller",
    )  # fmt: skip
    assert parse_operand("1e-4").literal == 1e-4 and parse_operand("'cascade'").literal == "cascade"
    with pytest.raises(ValueError, match="not a finite number"):
        parse_operand("nan")


def test_the_repository_spec_on_the_last_results():
    spec = read_claims_spec(ROOT / "resources" / "claims.csv")
    tables_dir = ROOT / "results" / "tables"
    missing = [t for t in referenced_tables(spec) if not (tables_dir / t).is_file()]
    if missing:
        pytest.skip(f"results/tables lacks {', '.join(missing)} (run the workflow first)")
    out = evaluate_claims(spec, tables_dir)
    assert list(out["id"]) == list(spec["id"])
    assert set(out["verdict"]) <= set(VERDICTS)
    assert (out["verdict"] == "not testable here").equals(spec["check"] == "not_testable")
