"""The committed results of the full default replication, checked against their recorded outcomes.

``results/tables/*.csv``, ``results/REPLICATION.md`` and the PNG figures are
committed, and ``tests/test_full_replication.py`` regenerates them and fails on
any difference.  These tests check

- each paper number (its verdict against its band and, for a miss, the side
  of the band it lies on) and each claim's verdict against the outcome recorded
  in ``resources/expected_outcomes.csv``, directly: a NaN, an error, a miss
  moving to the other side and a verdict flipping either way each fail naming
  the row (``tests/test_outcomes.py`` shows each on doctored tables);
- that the committed comparison, claims table and summary page are exactly what
  the package computes from the committed tables;
- that every figure the summary links is committed.
"""

from __future__ import annotations

import csv

import pandas as pd
import pytest
import yaml

from mrcascade import claims as claims_mod
from mrcascade import comparison, outcomes, report, tables
from mrcascade.seeds import SeedTables

from .conftest import ROOT

TABLES = ROOT / "results" / "tables"
RESOURCES = ROOT / "resources"
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def _read_rows(path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


EXPECTED = outcomes.read_expected_outcomes(RESOURCES / "expected_outcomes.csv")
COMPARISON = _read_rows(TABLES / "paper_comparison.csv")
CLAIMS = _read_rows(TABLES / "claims.csv")


def test_every_row_has_a_recorded_outcome_and_every_record_a_row():
    problems = outcomes.coverage_problems(pd.DataFrame(COMPARISON), pd.DataFrame(CLAIMS), EXPECTED)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("row", COMPARISON, ids=[r["id"] for r in COMPARISON])
def test_paper_number_has_its_recorded_outcome(row):
    problem = outcomes.number_problem(row, EXPECTED.get(("number", row["id"])))
    assert problem is None, problem


@pytest.mark.parametrize("row", CLAIMS, ids=[r["id"] for r in CLAIMS])
def test_claim_has_its_recorded_verdict(row):
    problem = outcomes.claim_problem(row, EXPECTED.get(("claim", row["id"])))
    assert problem is None, problem


def test_every_row_recomputed_from_the_committed_tables_has_its_recorded_outcome():
    problems = outcomes.check_tables(
        TABLES, RESOURCES, CONFIG["seat"]["table_roads"], CONFIG["monte_carlo"]["confidence"]
    )
    assert not problems, "\n".join(problems)


def test_committed_comparison_is_computed_from_the_committed_tables(tmp_path):
    table = comparison.paper_comparison(
        tables.read_reference_values(RESOURCES / "reference_values.csv"),
        comparison.read_comparison_map(RESOURCES / "paper_comparison.csv"),
        TABLES,
    )
    tables.write_table(table, tmp_path / "comparison.csv")
    assert (tmp_path / "comparison.csv").read_bytes() == (TABLES / "paper_comparison.csv").read_bytes()


def test_committed_claims_are_computed_from_the_committed_tables(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the evidence names the tables as the workflow does: results/tables/NAME
    spec = claims_mod.read_claims_spec("resources/claims.csv")
    seeds = SeedTables(pd.read_csv("results/tables/monte_carlo.csv"), tuple(CONFIG["seat"]["table_roads"]))
    table = claims_mod.evaluate_claims(spec, "results/tables", seeds, CONFIG["monte_carlo"]["confidence"])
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
    assert len(figures) >= 16
    missing = [f for f in figures if not (ROOT / f).is_file()]
    assert not missing


def test_the_summary_opens_with_the_measured_rows_only():
    first = (ROOT / "results" / "REPLICATION.md").read_text().splitlines()[0]
    comparison = pd.read_csv(TABLES / "paper_comparison.csv")
    measured = comparison[(comparison["kind"] == "measured") & comparison["ours"].notna()]
    assert f"Of the {len(measured)} measured numbers the paper reports, {int(measured['within_2x'].sum())} are" in first
    assert f"and {int(measured['within_3x'].sum())} within 3x" in first
