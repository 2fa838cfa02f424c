"""The recorded outcome of every paper number and every claim, and the check of a result against it.

``resources/expected_outcomes.csv`` has one row per paper number (``kind``
``number``: verdict ``within`` or ``outside`` its band and, for a miss, the
side it lies on, ``below`` or ``above``) and one per claim (``kind`` ``claim``:
``holds``, ``does not hold`` or ``not testable here``).  A result is checked
against its record directly: a NaN, an error, a miss moving to the other side
and a verdict flipping either way are each a problem naming the row.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

COLUMNS = ("kind", "id", "expected", "side", "reason")
NUMBER_VERDICTS = ("within", "outside")
SIDES = ("below", "above")
CLAIM_VERDICTS = ("holds", "does not hold", "not testable here")


class OutcomeError(ValueError):
    """A malformed record of expected outcomes (the message names the file and the row)."""


@dataclass(frozen=True)
class Expected:
    kind: str
    id: str
    expected: str
    side: str
    reason: str


def read_expected_outcomes(path: str | os.PathLike) -> dict[tuple[str, str], Expected]:
    """The records of ``path``, keyed by ``(kind, id)``; :class:`OutcomeError` naming the row when a row is
    malformed (unknown kind or verdict, a side on a row that is not a miss, a miss without a side,
    a duplicate)."""
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    missing = [c for c in COLUMNS if c not in frame.columns]
    if missing:
        raise OutcomeError(f"{path}: missing column(s) {missing}")
    out: dict[tuple[str, str], Expected] = {}
    for line, row in enumerate(frame.itertuples(index=False), start=2):
        rec = Expected(*(str(getattr(row, c)).strip() for c in COLUMNS))
        where = f"{path}, line {line} ({rec.kind} {rec.id!r})"
        if rec.kind == "number":
            if rec.expected not in NUMBER_VERDICTS:
                raise OutcomeError(f"{where}: expected must be one of {NUMBER_VERDICTS}, got {rec.expected!r}")
            if rec.expected == "outside" and rec.side not in SIDES:
                raise OutcomeError(f"{where}: a miss needs its side, one of {SIDES}, got {rec.side!r}")
            if rec.expected == "within" and rec.side:
                raise OutcomeError(f"{where}: a number within its band has no side, got {rec.side!r}")
        elif rec.kind == "claim":
            if rec.expected not in CLAIM_VERDICTS:
                raise OutcomeError(f"{where}: expected must be one of {CLAIM_VERDICTS}, got {rec.expected!r}")
            if rec.side:
                raise OutcomeError(f"{where}: a claim has no side, got {rec.side!r}")
        else:
            raise OutcomeError(f"{where}: kind must be number or claim, got {rec.kind!r}")
        if (rec.kind, rec.id) in out:
            raise OutcomeError(f"{where}: recorded twice")
        out[(rec.kind, rec.id)] = rec
    return out


def number_outcome(row) -> tuple[str, str]:
    """``(verdict, side)`` of one row of the paper comparison (``paper``, ``ours``, ``band``,
    ``tolerance_factor``): ``within`` with side ``""``, or ``outside`` with ``below``/``above``.

    Raises ``ValueError`` naming the row when ``ours`` or the ratio is not a finite number.
    """
    paper, ours, f = float(row["paper"]), float(row["ours"]), float(row["tolerance_factor"])
    if not math.isfinite(ours):
        raise ValueError(f"number {row['id']}: ours is {ours} (no value was produced)")
    if paper == 0 or not math.isfinite(paper):
        raise ValueError(f"number {row['id']}: the paper's value {paper} gives no ratio")
    ratio = ours / paper
    low = 0.0 if row["band"] == "upper_bound" else 1.0 / f
    if ratio > f:
        return "outside", "above"
    if ratio < low:
        return "outside", "below"
    return "within", ""


def number_problem(row, expected: Expected | None) -> str | None:
    """What is wrong with one comparison row against its record, or None."""
    if expected is None:
        return f"number {row['id']}: no outcome is recorded in resources/expected_outcomes.csv"
    try:
        verdict, side = number_outcome(row)
    except ValueError as err:
        return str(err)
    if str(row.get("within_tolerance", verdict == "within")).lower() != str(verdict == "within").lower():
        return f"number {row['id']}: the table's within_tolerance flag disagrees with its band"
    if (verdict, side) != (expected.expected, expected.side):
        got = verdict + (f" ({side})" if side else "")
        want = expected.expected + (f" ({expected.side})" if expected.side else "")
        band = f"{row['band']}, factor {float(row['tolerance_factor']):g}"
        return (f"number {row['id']}: {got}, recorded {want}: ours {float(row['ours']):.4g} against the "
                f"paper's {float(row['paper']):.4g} ({band})")  # fmt: skip
    return None


def claim_problem(row, expected: Expected | None) -> str | None:
    """What is wrong with one claims row against its record, or None."""
    if expected is None:
        return f"claim {row['id']}: no outcome is recorded in resources/expected_outcomes.csv"
    if row["verdict"] != expected.expected:
        return f"claim {row['id']}: {row['verdict']}, recorded {expected.expected} (evidence: {row['evidence']})"
    return None


def coverage_problems(comparison: pd.DataFrame, claims: pd.DataFrame, expected: dict) -> list[str]:
    """Records that name no row of the results, and rows without a record."""
    rows = {("number", i) for i in comparison["id"]} | {("claim", i) for i in claims["id"]}
    out = [f"{k} {i}: recorded but not in the results" for k, i in sorted(set(expected) - rows)]
    out += [f"{k} {i}: no outcome is recorded" for k, i in sorted(rows - set(expected))]
    return out


def check_tables(tables_dir: str | os.PathLike, resources_dir: str | os.PathLike, table_roads=(),
                 confidence: float = 0.95) -> list[str]:  # fmt: skip
    """Recompute the paper comparison and the claims from the tables of ``tables_dir`` row by row and
    check every row against ``resources_dir/expected_outcomes.csv``.  An error computing a row (a
    missing table or column, a failing query) is a problem naming the row, as is every mismatch.
    Where ``tables_dir`` holds ``monte_carlo.csv`` the claims are judged over its seeds, as the workflow
    judges them (``table_roads``: the roads of Tables 3-6; ``confidence``: of the share's interval).
    """
    from . import claims as claims_mod
    from . import comparison, tables
    from .seeds import SeedTables

    mc_path = Path(tables_dir) / "monte_carlo.csv"
    seeds = SeedTables(pd.read_csv(mc_path), tuple(table_roads)) if mc_path.is_file() else None

    res = Path(resources_dir)
    expected = read_expected_outcomes(res / "expected_outcomes.csv")
    ref = tables.read_reference_values(res / "reference_values.csv")
    cmap = comparison.read_comparison_map(res / "paper_comparison.csv")
    problems, comparison_rows = [], []
    for k in range(len(cmap)):
        rid = cmap["id"].iloc[k]
        try:
            row = comparison.paper_comparison(ref, cmap.iloc[[k]], tables_dir).iloc[0]
        except (ValueError, KeyError, OSError) as err:
            problems.append(f"number {rid}: error: {err}")
            comparison_rows.append({"id": rid})
            continue
        comparison_rows.append(row.to_dict())
        problem = number_problem(row, expected.get(("number", rid)))
        if problem:
            problems.append(problem)
    spec = claims_mod.read_claims_spec(res / "claims.csv")
    claim_ids = list(spec["id"])
    for k in range(len(spec)):
        cid = spec["id"].iloc[k]
        try:
            row = claims_mod.evaluate_claims(spec.iloc[[k]], tables_dir, seeds, confidence).iloc[0]
        except (ValueError, KeyError, OSError) as err:
            problems.append(f"claim {cid}: error: {err}")
            continue
        problem = claim_problem(row, expected.get(("claim", cid)))
        if problem:
            problems.append(problem)
    problems += coverage_problems(pd.DataFrame(comparison_rows), pd.DataFrame({"id": claim_ids}), expected)
    return problems
