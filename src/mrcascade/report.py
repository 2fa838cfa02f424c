"""The one-page replication summary, ``results/REPLICATION.md``, built from the pipeline's tables.

Every number in the summary is read from a table the pipeline wrote (the
paper comparison and the claims table); the text around them only counts and
arranges them.  The errata and assumptions ledger is included in full.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from .data import atomic_write
from .tables import FLOAT_FORMAT

PAPER = (
    "Yu, Guo, Xu, Zhang, Lin (2024), *A cascaded control strategy for magneto-rheological dampers "
    "based on Hammerstein model*, Mechanical Systems and Signal Processing, "
    "[doi:10.1016/j.ymssp.2024.111748](https://doi.org/10.1016/j.ymssp.2024.111748)"
)


def _cell(v) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else FLOAT_FORMAT % v
    return str(v).replace("|", "\\|").replace("\n", " ")


def markdown_table(df: pd.DataFrame, columns: Sequence[str]) -> str:
    """The ``columns`` of ``df`` as a GitHub-flavoured Markdown table (the tables' float format)."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "|".join(" --- " for _ in columns) + "|"]
    for row in df[list(columns)].itertuples(index=False):
        lines.append("| " + " | ".join(_cell(v) for v in row) + " |")
    return "\n".join(lines)


def _true(series: pd.Series) -> pd.Series:
    return series.astype(str).str.lower() == "true"


def comparison_summary(comparison: pd.DataFrame) -> str:
    """One sentence: how many of the paper's numbers are within their tolerance band (an alternative reading of
    a number, kind ``alternative_reading``, is not another number: it is named apart)."""
    within = _true(comparison["within_tolerance"])
    compared = comparison["ours"].notna()
    alt = comparison["kind"] == "alternative_reading"
    out = comparison.loc[compared & ~within & ~alt, "id"].tolist()
    text = (f"{int((compared & within & ~alt).sum())} of {int((compared & ~alt).sum())} numbers the paper reports are "
            "within their band")  # fmt: skip
    if out:
        text += f"; outside: {', '.join(f'`{i}`' for i in out)}"
    if (compared & alt).any():
        rows = comparison[compared & alt]
        parts = [f"`{i}` {'within' if w else 'outside'}" for i, w in zip(rows["id"], _true(rows["within_tolerance"]),
                                                                          strict=True)]  # fmt: skip
        text += f". Read the other way (not counted): {', '.join(parts)}"
    return text + "."


MEASURES = {"max_error_kN": "maximum errors", "mse_kN2": "mean square errors", "error_pct": "error percentages",
            "normalised_mse": "normalised MSEs", "ours": "values"}  # fmt: skip
SYSTEMATIC_SHARE = 0.8  # a measure misses systematically when this share of its rows lie on one side ...
SYSTEMATIC_RATIO = 1.5  # ... and its median ratio is outside [1/r, r]
SYSTEMATIC_MIN_ROWS = 3


def systematic_misses(comparison: pd.DataFrame) -> pd.DataFrame:
    """The measures (``measure`` column) of the measured rows that miss systematically: at least
    :data:`SYSTEMATIC_MIN_ROWS` rows, :data:`SYSTEMATIC_SHARE` of them on one side of the paper's value,
    median ratio outside ``[1/SYSTEMATIC_RATIO, SYSTEMATIC_RATIO]``.  Columns ``measure, rows, above,
    median_ratio``, largest ``|log2(median_ratio)|`` first."""
    m = comparison[(comparison["kind"] == "measured") & comparison["ratio"].notna()]
    rows = []
    for measure, g in m.groupby("measure", sort=True):
        r = g["ratio"].astype(float)
        above, median = int((r > 1).sum()), float(r.median())
        one_side = max(above, len(r) - above) >= SYSTEMATIC_SHARE * len(r)
        if len(r) >= SYSTEMATIC_MIN_ROWS and one_side and not 1 / SYSTEMATIC_RATIO <= median <= SYSTEMATIC_RATIO:
            rows.append({"measure": measure, "rows": len(r), "above": above, "median_ratio": median})
    out = pd.DataFrame(rows, columns=["measure", "rows", "above", "median_ratio"])
    return out.iloc[np.argsort(-np.abs(np.log2(out["median_ratio"].to_numpy(float))), kind="stable")]


def headline(comparison: pd.DataFrame) -> str:
    """The first line of the summary: the measured rows only, within 2x and 3x of the paper's value,
    the median ``|log2(ours/paper)|``, and the measure that misses systematically."""
    m = comparison[(comparison["kind"] == "measured") & comparison["ours"].notna()]
    ratio = m["ratio"].astype(float)
    text = (f"**Of the {len(m)} measured numbers the paper reports, {int(_true(m['within_2x']).sum())} are within 2x "
            f"of the paper's value and {int(_true(m['within_3x']).sum())} within 3x; median |log2(ours/paper)| = "
            f"{float(np.median(np.abs(np.log2(ratio)))):.2f}** (rows whose agreement was put in by construction, "
            "and a printed value the paper contradicts, are not counted).")  # fmt: skip
    misses = systematic_misses(comparison)
    if misses.empty:
        return text + " No measure misses systematically."
    parts = []
    for s in misses.itertuples(index=False):
        side = "above" if s.median_ratio > 1 else "below"
        n_side = s.above if side == "above" else s.rows - s.above
        base = s.measure.removesuffix("_median")  # a seeded table's number is the median over the seeds
        label = MEASURES.get(base, s.measure) + (" (medians over the seeds)" if base != s.measure else "")
        parts.append(f"{label} (`{s.measure}`) are {side} the paper's in {n_side} of {s.rows} rows, median "
                     f"{s.median_ratio:.2g}x")  # fmt: skip
    return text + " Systematic: " + "; ".join(parts) + "."


BASELINE_SECTION = "baseline"  # claims of ours about the baseline controllers, not the paper's


def claims_summary(claims: pd.DataFrame) -> str:
    """One sentence: how many of the paper's claims hold, do not hold, or cannot be tested here, and how many
    of our claims about the baselines (section ``baseline``) hold."""
    ours = claims["section"].astype(str) == BASELINE_SECTION
    counts = claims.loc[~ours, "verdict"].value_counts()
    parts = [f"{int(counts.get(v, 0))} {v}" for v in ("holds", "does not hold", "not testable here")]
    text = f"Of the paper's {int((~ours).sum())} qualitative claims: " + ", ".join(parts) + "."
    if ours.any():
        held = int((claims.loc[ours, "verdict"] == "holds").sum())
        text += (f" Of the {int(ours.sum())} claims that the cascade tracks better than a baseline controller "
                 f"(ours, not the paper's): {held} hold.")  # fmt: skip
    return text


def figure_links(figures: Sequence[str | os.PathLike], page: str | os.PathLike) -> str:
    """A Markdown list linking every figure, relative to the folder of ``page``."""
    here = Path(page).parent.resolve()
    lines = []
    for f in figures:
        target = Path(os.path.relpath(Path(f).resolve(), here)).as_posix()
        lines.append(f"- [{Path(f).stem}]({target})")
    return "\n".join(lines)


def _demoted(markdown: str, levels: int = 1) -> str:
    """``markdown`` with every ATX heading moved ``levels`` deeper (outside code blocks)."""
    out, fenced = [], False
    for line in markdown.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        if not fenced and line.startswith("#"):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out)


def replication_summary(
    comparison: pd.DataFrame, claims: pd.DataFrame, errata: str, figures: Sequence[str | os.PathLike],
    page: str | os.PathLike,
) -> str:  # fmt: skip
    """The text of ``REPLICATION.md``.

    Parameters
    ----------
    comparison : pandas.DataFrame
        ``results/tables/paper_comparison.csv`` (one row per paper number).
    claims : pandas.DataFrame
        ``results/tables/claims.csv`` (one row per qualitative claim).
    errata : str
        The errata and assumptions ledger (Markdown), included in full.
    figures : sequence of path
        Every figure the DAG draws; linked relative to ``page``.
    page : path
        Where the summary is written (for the relative links).
    """
    comp_cols = ["source", "quantity", "unit", "paper", "ours", "ratio", "kind", "band", "tolerance_factor",
                 "within_tolerance", "within_2x", "within_3x"]  # fmt: skip
    return "\n".join([
        headline(comparison),
        "",
        "# Replication summary",
        "",
        f"Paper: {PAPER}.",
        "",
        "Generated by the workflow from its own tables (`results/tables/paper_comparison.csv`, "
        "`results/tables/claims.csv`); nothing on this page is typed by hand. The paper's measurements "
        "are confidential: every result comes from a virtual MR damper testbed calibrated on real measured "
        "damper data (see the ledger below, E2).",
        "",
        "## Paper against us",
        "",
        comparison_summary(comparison) + " The band of each number (a factor, or an upper bound) and its kind "
        "(`measured`, `by_construction`: agreement put in, such as a protocol setting or a coefficient the testbed "
        "is built on; `erratum`: a printed value the paper contradicts; `alternative_reading`: a number the paper does "
        "not say how it scored, read the other way than its own row, ERRATA.md E34) are data: "
        "`resources/paper_comparison.csv`. "
        "`within_2x` and `within_3x` apply a common band to every row (see the figure `paper_comparison`).",
        "",
        markdown_table(comparison, comp_cols),
        "",
        "## The paper's claims",
        "",
        claims_summary(claims),
        "",
        markdown_table(claims, ["section", "claim", "verdict", "evidence"]),
        "",
        "## Figures",
        "",
        figure_links(figures, page),
        "",
        "## Errata and assumptions",
        "",
        _demoted(errata.strip()),
        "",
    ])  # fmt: skip


def write_replication_summary(
    comparison_csv: str | os.PathLike, claims_csv: str | os.PathLike, errata_md: str | os.PathLike,
    figures: Sequence[str | os.PathLike], out: str | os.PathLike,
) -> None:  # fmt: skip
    """Read the tables and the ledger, write ``out`` atomically (see :func:`replication_summary`)."""
    text = replication_summary(
        pd.read_csv(comparison_csv), pd.read_csv(claims_csv), Path(errata_md).read_text(), figures, out
    )
    with atomic_write(out) as tmp:
        tmp.write_text(text)


__all__ = ["claims_summary", "comparison_summary", "figure_links", "headline", "markdown_table", "replication_summary",
           "systematic_misses", "write_replication_summary"]  # fmt: skip
