"""The paper's qualitative claims, checked on our result tables.

A claims spec (``resources/claims.csv``) is data: one row per claim (:data:`SPEC_COLUMNS`), either a
comparison ``lhs op factor * rhs`` whose operands read cells of the result tables (a cell, a
reduction ``min``/``max``/``mean``, every row ``all``, or ``argmin``/``argmax``) or a claim that is
not testable here, with the reason.  :func:`read_claims_spec` reads and checks a spec,
:func:`evaluate_claims` gives every claim a verdict (:data:`VERDICTS`) with its evidence.  Evaluation
is strict: a missing table, a failing query or an empty cell is an error naming the claim.

See ``docs/claims.md`` for the columns of a spec and the grammar of the operands.
"""

from __future__ import annotations

import math
import operator
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .seeds import share_verdict

__all__ = [
    "COLUMNS",
    "SPEC_COLUMNS",
    "VERDICTS",
    "Operand",
    "evaluate_claims",
    "parse_operand",
    "read_claims_spec",
    "referenced_tables",
]

SPEC_COLUMNS: tuple[str, ...] = ("id", "section", "claim", "check", "lhs", "op", "rhs", "factor", "why")
COLUMNS: tuple[str, ...] = (
    "id",
    "section",
    "claim",
    "verdict",
    "evidence",
    "verdict_nominal",
    "seeds_holding",
    "seeds",
    "ci_low",
    "ci_high",
)
VERDICTS: tuple[str, ...] = ("holds", "does not hold", "not testable here", "undecided")
CHECKS: tuple[str, ...] = ("compare", "not_testable")
OPS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge, "==": operator.eq}
AGGREGATES: tuple[str, ...] = ("value", "min", "max", "mean", "all", "argmin", "argmax")

_CALL = re.compile(r"^(?P<func>[a-z]+)\((?P<body>.*)\)$", re.DOTALL)
_REF = re.compile(r"^(?P<table>[\w.\-]+\.csv)(?:\[(?P<query>.*)\])?:(?P<column>\w+)$", re.DOTALL)
_TEXT = re.compile(r"^'(?P<text>[^']*)'$")
_COLUMN = re.compile(r"^\w+$")


@dataclass(frozen=True)
class Operand:
    """One side of a comparison.

    Attributes
    ----------
    kind : str
        ``"ref"`` (read from a table), ``"number"`` or ``"text"``.
    aggregate : str
        For a ``ref``: one of ``value``, ``min``, ``max``, ``mean``, ``all``, ``argmin``, ``argmax``.
    table, query, column : str
        For a ``ref``: the CSV file, the pandas query (empty: every row) and the column read.
    by : str
        For ``argmin``/``argmax``: the column whose value is returned.
    literal : float or str or None
        For a number or a text.
    """

    kind: str
    aggregate: str = "value"
    table: str = ""
    query: str = ""
    column: str = ""
    by: str = ""
    literal: float | str | None = None


def parse_operand(text: str) -> Operand:
    """Parse one operand of the grammar in ``docs/claims.md``.

    Parameters
    ----------
    text : str
        The operand, e.g. ``"max(table2.csv[controller == 'cascade']:mse_kN2)"``, ``"1e-4"`` or ``"'cascade'"``.

    Returns
    -------
    Operand

    Raises
    ------
    ValueError
        If ``text`` is empty or not an operand.
    """
    text = text.strip()
    if not text:
        raise ValueError("empty operand")
    if m := _TEXT.match(text):
        return Operand("text", literal=m["text"])
    try:
        number = float(text)
    except ValueError:
        pass
    else:
        if not math.isfinite(number):
            raise ValueError(f"{text!r} is not a finite number")
        return Operand("number", literal=number)
    func, body, by = "value", text, ""
    if m := _CALL.match(text):
        func, body = m["func"], m["body"]
        if func not in AGGREGATES[1:]:
            raise ValueError(f"unknown aggregate {func!r} (one of {', '.join(AGGREGATES[1:])})")
        if func in ("argmin", "argmax"):
            body, _, by = body.rpartition(",")
            by = by.strip()
            if not _COLUMN.match(by):
                raise ValueError(f"{func} needs a reference and a column: {func}(table.csv[query]:column, other)")
    ref = _REF.match(body.strip())
    if ref is None:
        raise ValueError(f"{text!r} is not a table reference table.csv[query]:column, a number or a 'text'")
    return Operand("ref", func, ref["table"], (ref["query"] or "").strip(), ref["column"], by)


def read_claims_spec(path: str | os.PathLike) -> pd.DataFrame:
    """Read and validate a claims spec.

    Parameters
    ----------
    path : str or path-like
        CSV file with the columns of :data:`SPEC_COLUMNS` (see ``docs/claims.md``).

    Returns
    -------
    pandas.DataFrame
        The spec, every column a string except ``factor`` (float, 1 where empty).

    Raises
    ------
    ValueError
        On a missing column, an empty or duplicated id, an unknown ``check`` or ``op``, a malformed
        operand, an ``lhs`` that reads no table, a bad factor or a ``not_testable`` row without a
        reason; the message names the file, the claim id and the column.
    """
    spec = pd.read_csv(path, dtype=str, keep_default_na=False).map(str.strip)
    missing = [c for c in SPEC_COLUMNS if c not in spec.columns]
    if missing:
        raise ValueError(f"{path}: missing column(s) {missing}")
    for k, row in enumerate(spec.itertuples(index=False)):
        name = row.id or f"<row {k + 2}>"
        if not row.id or (spec["id"] == row.id).sum() > 1:
            raise ValueError(f"{path}: claim {name!r}, column 'id': empty or duplicated id")
        if problem := _row_problem(row):
            raise ValueError(f"{path}: claim {name!r}, column {problem[0]!r}: {problem[1]}")
    return spec.assign(factor=[_factor(f) for f in spec["factor"]])


def referenced_tables(spec: pd.DataFrame) -> list[str]:
    """The table files the ``compare`` rows of ``spec`` read, sorted.

    Parameters
    ----------
    spec : pandas.DataFrame
        A spec from :func:`read_claims_spec`.

    Returns
    -------
    list of str
    """
    return sorted({op.table for op in _compare_operands(spec) if op.kind == "ref"})


def evaluate_claims(spec: pd.DataFrame, tables_dir: str | os.PathLike, seeds=None,
                    confidence: float = 0.95) -> pd.DataFrame:  # fmt: skip
    """Check every claim of ``spec`` on the tables of ``tables_dir``, and seed by seed where the seeds repeat them.

    Parameters
    ----------
    spec : pandas.DataFrame
        A spec from :func:`read_claims_spec`.
    tables_dir : str or path-like
        Folder of the result tables (``results/tables``); the evidence names files under it.
    seeds : SeedTables, optional
        Per-seed views of the tables the seeds repeat (:class:`mrcascade.seeds.SeedTables`: ``seeds``,
        ``tables``, ``view(seed)``).  A claim reading one of them is checked on every seed's view, its verdict
        then rests on the share of seeds where it holds (:func:`mrcascade.seeds.share_verdict`).
    confidence : float
        Of the Wilson interval of that share [-].

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`: ``verdict`` is one of :data:`VERDICTS`; ``evidence`` names the files and the
        numbers compared (4 significant digits), or says why the claim is not testable here;
        ``verdict_nominal`` is the verdict of the nominal tables alone; ``seeds_holding`` of ``seeds`` seeds and
        the interval ``ci_low``-``ci_high`` of that share (empty for a claim the seeds do not repeat).

    Raises
    ------
    FileNotFoundError
        If a referenced table is not in ``tables_dir`` (naming the claim).
    ValueError
        If a query fails or selects no row, a column is missing, a cell is empty, a bare reference
        selects several rows, row-by-row operands differ in length, or the values cannot be compared
        with ``op`` (naming the claim).
    """
    tables = _read_tables(spec, Path(tables_dir))
    views = {s: seeds.view(s) for s in seeds.seeds} if seeds is not None else {}
    seeded = seeds.tables if seeds is not None else set()
    rows = []
    for claim in spec.itertuples(index=False):
        row = _verdict_row(claim, tables, Path(tables_dir))
        row |= {"verdict_nominal": row["verdict"], "seeds_holding": "", "seeds": "", "ci_low": "", "ci_high": ""}
        if claim.check == "compare" and views and _claim_tables(claim) & seeded:
            k = sum(bool(_check(claim, tables | view)) for view in views.values())
            verdict, lo, hi = share_verdict(k, len(views), confidence)
            row |= {"verdict": verdict, "seeds_holding": k, "seeds": len(views), "ci_low": lo, "ci_high": hi,
                    "evidence": f"{row['evidence']}; holds in {k} of {len(views)} seeds "
                                f"({100 * confidence:g} % interval of the share {lo:.2f}-{hi:.2f})"}  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _claim_tables(claim) -> set[str]:
    return {t for t in (_parse(claim.lhs, claim.id).table, _parse(claim.rhs, claim.id).table) if t}


def _check(claim, tables: dict[str, pd.DataFrame]) -> bool:
    lhs = _side(_parse(claim.lhs, claim.id), tables, claim.id)
    rhs = _side(_parse(claim.rhs, claim.id), tables, claim.id)
    return bool(_holds(lhs, claim.op, rhs, _factor(claim.factor), claim.id).all())


# --------------------------------------------------------------------------- spec


def _factor(text: str) -> float:
    value = float(text) if str(text).strip() else 1.0
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"factor {text!r} must be a positive number")
    return value


def _row_problem(row) -> tuple[str, str] | None:
    """The first (column, problem) of one spec row, in column order; None for a valid row."""
    for column in ("section", "claim"):
        if not getattr(row, column):
            return (column, "empty")
    if row.check not in CHECKS:
        return ("check", f"{row.check!r} is not one of {', '.join(CHECKS)}")
    if row.check == "not_testable":
        filled = [c for c in ("lhs", "op", "rhs", "factor") if getattr(row, c)]
        if filled:
            return (filled[0], "must be empty for a not_testable claim")
        return None if row.why else ("why", "a not_testable claim needs a reason")
    if row.op not in OPS:
        return ("op", f"unknown op {row.op!r} (one of {' '.join(OPS)})")
    try:
        _factor(row.factor)
    except ValueError as exc:
        return ("factor", str(exc))
    operands = {}
    for column in ("lhs", "rhs"):
        try:
            operands[column] = parse_operand(getattr(row, column))
        except ValueError as exc:
            return (column, str(exc))
    if operands["lhs"].kind != "ref":
        return ("lhs", "must read a table: table.csv[query]:column")
    if operands["rhs"].kind == "text" and (row.op != "==" or _factor(row.factor) != 1):
        return ("rhs", "a text compares with == and no factor")
    return None


def _compare_operands(spec: pd.DataFrame) -> list[Operand]:
    compare = spec[spec["check"] == "compare"]
    return [parse_operand(text) for column in ("lhs", "rhs") for text in compare[column]]


# --------------------------------------------------------------------------- evaluation


@dataclass(frozen=True)
class _Side:
    """An evaluated operand: one value, or one per row (``rows``), with row labels for the evidence."""

    values: np.ndarray
    labels: tuple[str, ...]
    rows: bool
    text: str
    tables: tuple[str, ...]


def _read_tables(spec: pd.DataFrame, tables_dir: Path) -> dict[str, pd.DataFrame]:
    tables = {}
    for claim in spec[spec["check"] == "compare"].itertuples(index=False):
        for text in (claim.lhs, claim.rhs):
            name = _parse(text, claim.id).table
            if name and name not in tables:
                path = tables_dir / name
                if not path.is_file():
                    raise FileNotFoundError(f"claim {claim.id}: table {path} does not exist")
                tables[name] = pd.read_csv(path)
    return tables


def _parse(text: str, claim_id: str) -> Operand:
    try:
        return parse_operand(text)
    except ValueError as exc:
        raise ValueError(f"claim {claim_id}: {exc}") from exc


def _verdict_row(claim, tables: dict[str, pd.DataFrame], tables_dir: Path) -> dict[str, str]:
    head = {"id": claim.id, "section": str(claim.section), "claim": claim.claim}
    if claim.check == "not_testable":
        return head | {"verdict": VERDICTS[2], "evidence": claim.why}
    lhs = _side(_parse(claim.lhs, claim.id), tables, claim.id)
    rhs = _side(_parse(claim.rhs, claim.id), tables, claim.id)
    ok = _holds(lhs, claim.op, rhs, _factor(claim.factor), claim.id)
    files = ", ".join(str(tables_dir / t) for t in dict.fromkeys(lhs.tables + rhs.tables))
    detail = _detail(lhs, claim.op, rhs, _factor(claim.factor), ok)
    return head | {"verdict": VERDICTS[0] if ok.all() else VERDICTS[1], "evidence": f"{files} ({detail})"}


def _selected_rows(op: Operand, tables: dict[str, pd.DataFrame], claim_id: str) -> pd.DataFrame:
    table = tables[op.table]
    where = f"{op.table}[{op.query}]" if op.query else op.table
    try:
        rows = table.query(op.query) if op.query else table
    except Exception as exc:
        raise ValueError(f"claim {claim_id}: query {where} failed: {exc}") from exc
    for column in (op.column, op.by):
        if column and column not in rows.columns:
            raise ValueError(f"claim {claim_id}: {op.table} has no column {column!r}")
    if rows.empty:
        raise ValueError(f"claim {claim_id}: {where} selects no row")
    if op.aggregate == "value" and len(rows) > 1:
        raise ValueError(f"claim {claim_id}: {where} selects {len(rows)} rows; use an aggregate such as all(...)")
    return rows


def _cells(series: pd.Series, claim_id: str) -> np.ndarray:
    """Float cells for a numeric (or boolean) column, strings otherwise; an empty cell is an error."""
    if series.isna().any():
        raise ValueError(f"claim {claim_id}: column {series.name!r} has an empty cell among the selected rows")
    if pd.api.types.is_numeric_dtype(series):
        return series.to_numpy(dtype=float)
    return series.astype(str).to_numpy(dtype=object)


def _row_labels(rows: pd.DataFrame) -> tuple[str, ...]:
    """The text columns that vary over the selected rows, joined by '/'; else the first column."""
    counts = rows.select_dtypes(exclude=["number", "bool"]).nunique()
    varying = list(counts.index[counts.to_numpy() > 1])
    if not varying:
        return tuple(_fmt(v) for v in rows.iloc[:, 0].tolist())
    return tuple("/".join(str(v) for v in r) for r in zip(*(rows[c].tolist() for c in varying), strict=True))


def _side(op: Operand, tables: dict[str, pd.DataFrame], claim_id: str) -> _Side:
    if op.kind != "ref":
        return _Side(np.array([op.literal], dtype=object if op.kind == "text" else float), (), False, "", ())
    rows = _selected_rows(op, tables, claim_id)
    cells = _cells(rows[op.column], claim_id)
    if op.aggregate in ("value", "all"):
        return _Side(cells, _row_labels(rows), op.aggregate == "all", "", (op.table,))
    if cells.dtype == object:
        raise ValueError(f"claim {claim_id}: {op.aggregate} needs a numeric column, {op.column!r} is text")
    if op.aggregate in ("argmin", "argmax"):
        at = int(np.argmin(cells) if op.aggregate == "argmin" else np.argmax(cells))
        value = _cells(rows[op.by].iloc[[at]], claim_id)
        return _Side(value, (), False, f"{op.by} at {op.aggregate[3:]} {op.column}: ", (op.table,))
    value = {"min": np.min, "max": np.max, "mean": np.mean}[op.aggregate](cells)
    return _Side(np.array([value]), (), False, f"{op.aggregate} ", (op.table,))


def _holds(lhs: _Side, op: str, rhs: _Side, factor: float, claim_id: str) -> np.ndarray:
    """One boolean per compared pair."""
    if lhs.rows and rhs.rows:
        if len(lhs.values) != len(rhs.values):
            raise ValueError(f"claim {claim_id}: {len(lhs.values)} rows compared row by row with {len(rhs.values)}")
        if lhs.labels != rhs.labels:
            pair = next((a, b) for a, b in zip(lhs.labels, rhs.labels, strict=True) if a != b)
            raise ValueError(f"claim {claim_id}: the rows do not line up ({pair[0]!r} against {pair[1]!r})")
    text = (lhs.values.dtype == object, rhs.values.dtype == object)
    if any(text) and (not all(text) or op != "==" or factor != 1):
        raise ValueError(f"claim {claim_id}: text compares with text only, by == and with no factor")
    right = rhs.values if text[1] else rhs.values * factor
    return np.asarray(OPS[op](lhs.values, right), dtype=bool)


def _fmt(value) -> str:
    return f"{value:.4g}" if isinstance(value, float | np.floating | int | np.integer) else str(value)


def _detail(lhs: _Side, op: str, rhs: _Side, factor: float, ok: np.ndarray) -> str:
    scale = "" if factor == 1 else f"{_fmt(factor)} x "
    pairs = np.broadcast_arrays(lhs.values, rhs.values)
    sides = [f"{lhs.text}{_fmt(a)} {op} {rhs.text}{scale}{_fmt(b)}" for a, b in zip(*pairs, strict=True)]
    if not (lhs.rows or rhs.rows):
        return sides[0]
    labels = lhs.labels if lhs.rows else rhs.labels
    detail = "; ".join(f"{label}: {s}" for label, s in zip(labels, sides, strict=True))
    return detail if ok.all() else f"{detail}; holds on {int(ok.sum())} of {ok.size} rows"
