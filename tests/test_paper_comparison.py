"""The paper-against-us table: cells found by query, ratios, bands, and bad maps rejected."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from mrcascade.comparison import paper_comparison, read_comparison_map
from mrcascade.tables import read_reference_values

REF = """id,source,location,quantity,unit,value,note
a_max,paper,Table 9,max error,kN,0.1,
a_mse,paper,Table 9,mse,kN^2,1e-3,
b_bound,paper,Section 9,normalised mse,-,1e-4,
"""
MAP_HEADER = "id,table,query,column,aggregate,kind,band,tolerance_factor,note\n"


def _write(tmp_path, ref=REF, cmap=None):
    (tmp_path / "ref.csv").write_text(ref)
    (tmp_path / "map.csv").write_text(MAP_HEADER + (cmap or (
        "a_max,t.csv,road == 'sine',max_error_kN,value,measured,factor,3,\n"
        "a_mse,t.csv,road != '',mse_kN2,max,measured,factor,2,\n"
        "b_bound,t.csv,road == 'random',nmse,value,measured,upper_bound,3,stated as reached\n"
    )))  # fmt: skip
    pd.DataFrame({"road": ["sine", "random"], "max_error_kN": [0.25, 0.5], "mse_kN2": [1e-3, 3e-3],
                  "nmse": [1.0, 1e-6]}).to_csv(tmp_path / "t.csv", index=False)  # fmt: skip
    return read_reference_values(tmp_path / "ref.csv"), tmp_path / "map.csv"


def test_cells_ratios_and_bands(tmp_path):
    ref, path = _write(tmp_path)
    t = paper_comparison(ref, read_comparison_map(path), tmp_path).set_index("id")
    assert t.loc["a_max", "ours"] == 0.25 and t.loc["a_max", "ratio"] == pytest.approx(2.5)
    assert bool(t.loc["a_max", "within_tolerance"])  # 2.5 <= 3
    assert t.loc["a_mse", "ours"] == 3e-3 and not t.loc["a_mse", "within_tolerance"]  # max over rows; 3 > 2
    assert bool(t.loc["b_bound", "within_tolerance"])  # 1e-6 is far below the bound, as an upper bound allows
    assert t.loc["a_max", "source"] == "Table 9" and t.loc["b_bound", "note"] == "stated as reached"
    # the common bands: 2.5 is within 3x, not 2x; 3 (a_mse) is within 3x; an upper bound has no lower side
    assert not t.loc["a_max", "within_2x"] and t.loc["a_max", "within_3x"]
    assert not t.loc["a_mse", "within_2x"] and t.loc["a_mse", "within_3x"]
    assert (
        t.loc["b_bound", "within_2x"] and t.loc["b_bound", "measure"] == "nmse" and t.loc["a_max", "kind"] == "measured"
    )


def test_a_case_the_configuration_did_not_produce_is_nan(tmp_path):
    ref, path = _write(tmp_path, cmap="a_max,t.csv,road == 'bumps',max_error_kN,value,measured,factor,3,\n")
    t = paper_comparison(ref, read_comparison_map(path), tmp_path)
    assert math.isnan(t["ours"].iloc[0]) and not t["within_tolerance"].iloc[0]
    assert not t["within_2x"].iloc[0] and not t["within_3x"].iloc[0]


@pytest.mark.parametrize(
    ("cmap", "match"),
    [
        ("a_max,t.csv,road != '',max_error_kN,value,measured,factor,3,\n", "selects 2 rows"),
        ("a_max,t.csv,road == 'sine',max_err,value,measured,factor,3,\n", "no column 'max_err'"),
        ("zz,t.csv,road == 'sine',max_error_kN,value,measured,factor,3,\n", "'zz' is not in the reference values"),
        ("a_max,t.csv,road == 'sine',max_error_kN,mean,measured,factor,3,\n", "'aggregate' must be one of"),
        (
            "a_max,t.csv,road == 'sine',max_error_kN,value,measured,factor,0.5,\n",
            "'tolerance_factor' must be a number >= 1",
        ),
        ("a_max,t.csv,road == 'sine',max_error_kN,value,measured,loose,3,\n", "'band' must be factor or upper_bound"),
        ("a_max,t.csv,road == 'sine',max_error_kN,value,fitted,factor,3,\n", "'kind' must be one of"),
    ],
)
def test_bad_maps_are_rejected_naming_the_problem(tmp_path, cmap, match):
    ref, path = _write(tmp_path, cmap=cmap)
    with pytest.raises(ValueError, match=match):
        paper_comparison(ref, read_comparison_map(path), tmp_path)


def test_an_alternative_reading_is_compared_with_its_paper_number(tmp_path):
    """``{id}@{reading}`` reads the paper number ``id`` from another cell; it keeps its own id and kind."""
    ref, path = _write(tmp_path, cmap=(
        "a_max,t.csv,road == 'sine',max_error_kN,value,measured,factor,3,\n"
        "a_max@worst,t.csv,road != '',max_error_kN,max,alternative_reading,factor,3,the other reading\n"
    ))  # fmt: skip
    t = paper_comparison(ref, read_comparison_map(path), tmp_path).set_index("id")
    assert t.loc["a_max", "ours"] == 0.25 and t.loc["a_max@worst", "ours"] == 0.5
    assert t.loc["a_max@worst", "paper"] == 0.1 and t.loc["a_max@worst", "quantity"] == "max error"
    assert t.loc["a_max@worst", "kind"] == "alternative_reading" and t.loc["a_max", "kind"] == "measured"


@pytest.mark.parametrize(
    ("cmap", "match"),
    [
        ("a_max@worst,t.csv,road != '',max_error_kN,max,alternative_reading,factor,3,\n", "needs the row of its id"),
        ("a_max,t.csv,road != '',max_error_kN,max,alternative_reading,factor,3,\n", "holds an '@' exactly when"),
        (
            "a_max,t.csv,road == 'sine',max_error_kN,value,measured,factor,3,\n"
            "a_max@worst,t.csv,road != '',max_error_kN,max,measured,factor,3,\n",
            "holds an '@' exactly when",
        ),
    ],
)
def test_alternative_readings_are_tied_to_a_compared_number(tmp_path, cmap, match):
    _, path = _write(tmp_path, cmap=cmap)
    with pytest.raises(ValueError, match=match):
        read_comparison_map(path)
