"""The committed results of the full default replication, checked without rerunning it.

``results/tables/*.csv``, ``results/REPLICATION.md`` and the PNG figures are
committed (a reader sees the results without running anything; a changed
number shows in review).  These tests check

- each paper number against its tolerance band (the band is data:
  ``resources/paper_comparison.csv``), and each claim's verdict, against the
  outcome recorded in ``resources/expected_outcomes.csv``; a recorded miss is
  an expected failure, and one that starts to pass fails the run, so the record
  cannot go stale;
- that the committed comparison, claims table and summary page are exactly what
  the package computes from the committed tables;
- that every figure the summary links is committed.

That a fresh full run reproduces the committed tables byte for byte is
``tests/test_full_replication.py`` (opt-in, ``--full``: it takes the full
replication's run time).
"""

from __future__ import annotations

import csv

import pandas as pd
import pytest

from mrcascade import claims as claims_mod
from mrcascade import report, tables

from .conftest import ROOT

TABLES = ROOT / "results" / "tables"
RESOURCES = ROOT / "resources"
OUTCOMES = {"within", "outside", "holds", "does not hold", "not testable here"}


def _read_rows(path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _expected() -> dict[tuple[str, str], dict[str, str]]:
    rows = _read_rows(RESOURCES / "expected_outcomes.csv")
    bad = [r for r in rows if r["kind"] not in ("number", "claim") or r["expected"] not in OUTCOMES]
    assert not bad, f"resources/expected_outcomes.csv: bad kind or expected outcome in {bad}"
    return {(r["kind"], r["id"]): r for r in rows}


EXPECTED = _expected()


NOT_TESTABLE = {r["id"] for r in _read_rows(RESOURCES / "claims.csv") if r["check"] == "not_testable"}


def _params(kind: str, rows: list[dict[str, str]], passing: str) -> list:
    """One case per committed row; its expected outcome: recorded, else not testable (claims the spec
    marks so), else ``passing``."""
    out = []
    for row in rows:
        default = "not testable here" if kind == "claim" and row["id"] in NOT_TESTABLE else passing
        exp = EXPECTED.get((kind, row["id"]), {"expected": default, "reason": ""})
        marks = []
        if exp["expected"] not in (passing, "not testable here"):
            marks = [pytest.mark.xfail(reason=f"recorded {exp['expected']}: {exp['reason']}", strict=True)]
        out.append(pytest.param(row, exp["expected"], id=row["id"], marks=marks))
    return out


MAP = {r["id"]: r for r in _read_rows(RESOURCES / "paper_comparison.csv")}
COMPARISON = _read_rows(TABLES / "paper_comparison.csv")
CLAIMS = _read_rows(TABLES / "claims.csv")


def test_every_recorded_outcome_names_a_committed_row():
    ids = {("number", r["id"]) for r in COMPARISON} | {("claim", r["id"]) for r in CLAIMS}
    assert set(EXPECTED) <= ids, sorted(set(EXPECTED) - ids)


@pytest.mark.parametrize(("row", "expected"), _params("number", COMPARISON, "within"))
def test_paper_number_is_within_its_band(row, expected):
    band = MAP[row["id"]]
    paper, ours, f = float(row["paper"]), float(row["ours"]), float(band["tolerance_factor"])
    assert band["band"] in ("factor", "upper_bound")
    inside = ours <= paper * f if band["band"] == "upper_bound" else paper / f <= ours <= paper * f
    assert (row["within_tolerance"] == "True") == inside, "the committed flag disagrees with the band"
    assert inside, f"ours {ours:.4g} against the paper's {paper:.4g} ({band['band']}, factor {f:g})"


@pytest.mark.parametrize(("row", "expected"), _params("claim", CLAIMS, "holds"))
def test_claim_verdict(row, expected):
    if expected == "not testable here":
        assert row["verdict"] == "not testable here"
    else:
        assert row["verdict"] == "holds", row["evidence"]


def test_committed_comparison_is_computed_from_the_committed_tables(tmp_path):
    table = tables.paper_comparison(
        tables.read_reference_values(RESOURCES / "reference_values.csv"),
        tables.read_comparison_map(RESOURCES / "paper_comparison.csv"),
        TABLES,
    )
    tables.write_table(table, tmp_path / "comparison.csv")
    assert (tmp_path / "comparison.csv").read_bytes() == (TABLES / "paper_comparison.csv").read_bytes()


def test_committed_claims_are_computed_from_the_committed_tables(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the evidence names the tables as the workflow does: results/tables/NAME
    spec = claims_mod.read_claims_spec("resources/claims.csv")
    table = claims_mod.evaluate_claims(spec, "results/tables", seat_claims=pd.read_csv(TABLES / "claims_seat.csv"))
    tables.write_table(table, tmp_path / "claims.csv")
    assert (tmp_path / "claims.csv").read_bytes() == (TABLES / "claims.csv").read_bytes()


def test_committed_summary_page_is_computed_from_the_committed_tables():
    page = ROOT / "results" / "REPLICATION.md"
    text = page.read_text()
    figures = [ROOT / p for p in _linked_figures(text)]
    expected = report.replication_summary(
        pd.read_csv(TABLES / "paper_comparison.csv"), pd.read_csv(TABLES / "claims.csv"),
        (ROOT / "ERRATA.md").read_text(), figures, page,
    )  # fmt: skip
    assert text == expected


def _linked_figures(text: str) -> list[str]:
    section = text.split("## Figures", 1)[1].split("\n## ", 1)[0]
    links = [line.split("](", 1)[1].rstrip(")") for line in section.splitlines() if line.startswith("- [")]
    return [str((ROOT / "results" / link).resolve().relative_to(ROOT)) for link in links]


def test_every_linked_figure_is_committed():
    figures = _linked_figures((ROOT / "results" / "REPLICATION.md").read_text())
    assert len(figures) >= 15
    missing = [f for f in figures if not (ROOT / f).is_file()]
    assert not missing
