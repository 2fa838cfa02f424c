"""The summary page's headline: measured rows only, the common bands, and the systematic misses."""

from __future__ import annotations

import numpy as np
import pandas as pd

from mrcascade import report


def _comparison(rows):
    cols = ["id", "ratio", "ours", "measure", "kind", "within_2x", "within_3x"]
    return pd.DataFrame([dict(zip(cols, r, strict=True)) for r in rows])


ROWS = [
    ("a1", 2.4, 1.0, "max_error_kN", "measured", False, True),
    ("a2", 2.2, 1.0, "max_error_kN", "measured", False, True),
    ("a3", 2.6, 1.0, "max_error_kN", "measured", False, True),
    ("m1", 0.5, 1.0, "mse_kN2", "measured", True, True),
    ("m2", 2.0, 1.0, "mse_kN2", "measured", True, True),
    ("m3", 1.1, 1.0, "mse_kN2", "measured", True, True),
    ("c1", 1.0, 1.0, "ours", "by_construction", True, True),
    ("e1", 2.6, 1.0, "amplitude_mm", "erratum", False, True),
]


def test_the_headline_counts_measured_rows_only_and_names_the_systematic_miss():
    text = report.headline(_comparison(ROWS))
    assert text.startswith("**Of the 6 measured numbers the paper reports, 3 are within 2x")
    assert "and 6 within 3x" in text
    # median |log2| over the 6 measured ratios
    med = np.median(np.abs(np.log2([2.4, 2.2, 2.6, 0.5, 2.0, 1.1])))
    assert f"median |log2(ours/paper)| = {med:.2f}" in text
    assert "maximum errors (`max_error_kN`) are above the paper's in 3 of 3 rows, median 2.4x" in text
    assert "mse_kN2" not in text.split("Systematic:")[1]  # both sides of 1: not systematic


def test_a_measure_on_both_sides_or_near_one_is_not_systematic():
    rows = [(f"x{k}", r, 1.0, "mse_kN2", "measured", True, True) for k, r in enumerate((1.4, 1.3, 1.2))]
    rows += [(f"y{k}", r, 1.0, "max_error_kN", "measured", True, True) for k, r in enumerate((3.0, 0.3, 2.5, 0.4))]
    rows += [("z1", 9.0, 1.0, "error_pct", "measured", False, False), ("z2", 9.0, 1.0, "error_pct", "measured",
                                                                        False, False)]  # fmt: skip
    misses = report.systematic_misses(_comparison(rows))
    assert misses.empty  # median 1.3 within 1.5; two sides; only two rows
    assert report.headline(_comparison(rows)).endswith("No measure misses systematically.")


def test_systematic_misses_are_ordered_by_their_distance_from_the_paper():
    rows = [(f"a{k}", 2.0, 1.0, "max_error_kN", "measured", True, True) for k in range(3)]
    rows += [(f"b{k}", 0.1, 1.0, "mse_kN2", "measured", False, False) for k in range(4)]
    misses = report.systematic_misses(_comparison(rows))
    assert misses["measure"].tolist() == ["mse_kN2", "max_error_kN"]
    assert misses["above"].tolist() == [0, 3]
    assert "mean square errors (`mse_kN2`) are below the paper's in 4 of 4 rows" in report.headline(_comparison(rows))


def test_the_claims_sentence_counts_the_papers_claims_apart_from_ours_about_the_baselines():
    claims = pd.DataFrame({
        "section": ["2.1", "4", "5", "baseline", "baseline"],
        "verdict": ["holds", "does not hold", "not testable here", "holds", "does not hold"],
    })  # fmt: skip
    text = report.claims_summary(claims)
    assert text.startswith("Of the paper's 3 qualitative claims: 1 holds, 1 does not hold, 1 not testable here.")
    assert text.endswith("Of the 2 claims that the cascade tracks better than a baseline controller (ours, not the "
                         "paper's): 1 hold.")  # fmt: skip
    assert report.claims_summary(claims[claims["section"] != "baseline"]).count("Of the") == 1


def test_an_alternative_reading_is_named_beside_the_count_not_in_it():
    comparison = pd.DataFrame({
        "id": ["a", "a@free_run", "b"], "ours": [1.0, 9.0, 1.0], "kind": ["measured", "alternative_reading", "erratum"],
        "within_tolerance": [True, False, False],
    })  # fmt: skip
    text = report.comparison_summary(comparison)
    assert text.startswith("1 of 2 numbers the paper reports are within their band; outside: `b`")
    assert text.endswith("Read the other way (not counted): `a@free_run` outside.")


def test_a_median_over_the_seeds_keeps_the_name_of_its_measure():
    rows = [(f"t{k}", r, 1.0, "max_error_kN_median", "measured", True, True) for k, r in enumerate((2.4, 2.2, 2.6))]
    text = report.headline(_comparison(rows))
    assert "maximum errors (medians over the seeds) (`max_error_kN_median`) are above the paper's in 3 of 3" in text
