"""Stage 5 entry points: the paper's numbers and claims against ours, the Markdown views of the tables, and
the one-page summary."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from .. import claims as claims_mod
from ..comparison import paper_comparison, read_comparison_map
from ..report import write_replication_summary
from ..seeds import SeedTables
from ..tables import read_reference_values, write_markdown, write_table

log = logging.getLogger(__name__)


def one_folder(paths, what: str) -> str:
    """The folder all ``paths`` are in (the tables a summary reads are found there by name)."""
    dirs = {str(Path(p).parent) for p in paths}
    if len(dirs) != 1:
        raise ValueError(f"{what} must share one folder, got {sorted(dirs)}")
    return dirs.pop()


def comparison(input, output, params) -> None:
    """Every paper number beside ours (``input.map``, ``resources/paper_comparison.csv``, says where ours is)."""
    folder = one_folder(list(input.tables), "the compared tables")
    table = paper_comparison(read_reference_values(input.reference), read_comparison_map(input.map), folder)
    counted = table[table["kind"] != "alternative_reading"]
    log.info("%d of %d paper numbers within their tolerance band", int(counted["within_tolerance"].sum()), len(counted))
    write_table(table, output.table)


def claims(input, output, params) -> None:
    """Every qualitative claim of the paper with our verdict (``input.spec``, ``resources/claims.csv``, says how
    to check it), seed by seed where the seeds (``input.monte_carlo``) repeat its tables."""
    folder = one_folder(list(input.tables), "the claims' tables")
    seeds = SeedTables(pd.read_csv(input.monte_carlo), tuple(params.table_roads))
    table = claims_mod.evaluate_claims(claims_mod.read_claims_spec(input.spec), folder, seeds, float(params.confidence))
    counts = table["verdict"].value_counts()
    log.info("claims: %s", ", ".join(f"{int(counts.get(v, 0))} {v}" for v in claims_mod.VERDICTS))
    write_table(table, output.table)


def table_markdown(input, output, params) -> None:
    """The Markdown view of one table: its rows and its report caption (``input.caption``)."""
    write_markdown(input.table, input.caption, output[0], params.config)


def replication_summary(input, output, params) -> None:
    """``results/REPLICATION.md`` from the comparison, the claims, the ledger and the figure list."""
    write_replication_summary(input.comparison, input.claims, input.errata, list(input.figures), output[0])
