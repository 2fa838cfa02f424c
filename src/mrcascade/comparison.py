"""The paper's numbers beside ours: the map from each paper number to the cell of our tables that answers it."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pandas as pd

__all__ = ["KINDS", "paper_comparison", "read_comparison_map", "reference_id"]

_AGGREGATES = ("value", "max", "min")
KINDS = ("measured", "by_construction", "erratum", "alternative_reading")


def reference_id(row_id: str) -> str:
    """The paper number a comparison row answers: its ``id``, or for an alternative reading
    (``"{id}@{reading}"``) the part before the ``@``."""
    return str(row_id).partition("@")[0]


def read_comparison_map(path: str | os.PathLike) -> pd.DataFrame:
    """The map from each paper number (``id`` of the reference values) to the cell of our tables that
    answers it: ``table`` (a file in ``results/tables``), ``query`` (a pandas query selecting the
    rows), ``column``, ``aggregate`` (``value``: exactly one row; ``max`` or ``min`` over the rows),
    ``kind`` (``measured``: a result; ``by_construction``: agreement put in, e.g. a protocol setting or
    a coefficient the testbed is built on; ``erratum``: a printed value the paper contradicts;
    ``alternative_reading``: a paper number that the paper does not say how it scored, read the other way
    than in its own row, shown beside it and not counted; its id is ``"{id}@{reading}"``), ``band`` and
    ``tolerance_factor`` (the band ``paper / f <= ours <= paper f``)."""
    cmap = pd.read_csv(path, keep_default_na=False)
    required = {"id", "table", "query", "column", "aggregate", "kind", "band", "tolerance_factor"}
    missing = required - set(cmap.columns)
    if missing:
        raise ValueError(f"{path}: missing column(s) {sorted(missing)}")
    bad = cmap.loc[~cmap["aggregate"].isin(_AGGREGATES), "id"].tolist()
    if bad:
        raise ValueError(f"{path}: column 'aggregate' must be one of {_AGGREGATES} (rows {bad})")
    bad = cmap.loc[~cmap["kind"].isin(KINDS), "id"].tolist()
    if bad:
        raise ValueError(f"{path}: column 'kind' must be one of {KINDS} (rows {bad})")
    bad = cmap.loc[~cmap["band"].isin(("factor", "upper_bound")), "id"].tolist()
    if bad:
        raise ValueError(f"{path}: column 'band' must be factor or upper_bound (rows {bad})")
    factors = pd.to_numeric(cmap["tolerance_factor"], errors="coerce")
    if factors.isna().any() or (factors < 1).any():
        raise ValueError(f"{path}: column 'tolerance_factor' must be a number >= 1")
    alt = cmap["kind"] == "alternative_reading"
    tagged = cmap["id"].astype(str).str.contains("@", regex=False)
    bad = cmap.loc[alt != tagged, "id"].tolist()
    if bad:
        raise ValueError(f"{path}: an id holds an '@' exactly when its kind is alternative_reading (rows {bad})")
    bad = [i for i in cmap.loc[alt, "id"] if reference_id(i) not in set(cmap.loc[~alt, "id"])]
    if bad:
        raise ValueError(f"{path}: an alternative reading '{{id}}@{{reading}}' needs the row of its id (rows {bad})")
    if cmap["id"].duplicated().any():
        raise ValueError(f"{path}: duplicated id(s) {sorted(cmap.loc[cmap['id'].duplicated(), 'id'])}")
    return cmap.assign(tolerance_factor=factors)


def _within(ratio: float, band: str, f: float) -> bool:
    low = 0.0 if band == "upper_bound" else 1.0 / f
    return bool(math.isfinite(ratio) and low <= ratio <= f)


def paper_comparison(ref: pd.DataFrame, cmap: pd.DataFrame, table_dir: str | os.PathLike) -> pd.DataFrame:
    """One row per paper number: ``id, source, quantity, unit, paper, ours, ratio, measure, kind, band,
    tolerance_factor, within_tolerance, within_2x, within_3x, table, note``; ``ours`` read from the mapped
    cell of our tables, NaN where the query selects no row (the configuration did not produce that case);
    ``measure``: the column of our table it is read from; ``within_Nx``: ``paper / N <= ours <= paper N``
    (``ours <= paper N`` for an upper bound)."""
    rows, cache = [], {}
    for m in cmap.itertuples(index=False):
        key = reference_id(m.id)
        if key not in ref.index:
            raise ValueError(f"comparison map: id {key!r} is not in the reference values")
        path = Path(table_dir) / m.table
        if path not in cache:
            cache[path] = pd.read_csv(path)
        sel = cache[path].query(m.query)
        if m.column not in sel.columns:
            raise ValueError(f"{path}: no column {m.column!r} (comparison map, id {m.id})")
        if m.aggregate == "value" and len(sel) > 1:
            raise ValueError(f"{path}: query {m.query!r} selects {len(sel)} rows, expected 1 (id {m.id})")
        vals = sel[m.column].astype(float)
        if sel.empty:  # the configuration did not produce this case (e.g. a reduced protocol): not compared
            ours = math.nan
        else:
            ours = float(vals.iloc[0] if m.aggregate == "value" else getattr(vals, m.aggregate)())
        r = ref.loc[key]
        paper = float(r["value"])
        ratio = ours / paper if paper != 0 else math.nan
        f = float(m.tolerance_factor)
        rows.append({
            "id": m.id, "source": r["location"], "quantity": r["quantity"], "unit": r["unit"], "paper": paper,
            "ours": ours, "ratio": ratio, "measure": m.column, "kind": m.kind, "band": m.band, "tolerance_factor": f,
            "within_tolerance": _within(ratio, m.band, f), "within_2x": _within(ratio, m.band, 2.0),
            "within_3x": _within(ratio, m.band, 3.0), "table": m.table, "note": getattr(m, "note", ""),
        })  # fmt: skip
    return pd.DataFrame(rows)
