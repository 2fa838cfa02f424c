"""Writing tables: CSV with one float format, and a Markdown view made of the table and its caption.

The rows of every table are computed beside the science they describe; this module only formats and
writes them.  The prose of a table is stated once, in its report caption (``workflow/report/*.rst``),
which the Markdown view repeats.  The paper's and the literature's numbers are read from
``resources/reference_values.csv`` and printed beside ours, never used to compute anything.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from .data import atomic_write

FLOAT_FORMAT = "%.6g"

__all__ = ["FLOAT_FORMAT", "read_reference_values", "reference", "render_caption", "to_markdown", "write_markdown",
           "write_table"]  # fmt: skip


def read_reference_values(path: str | os.PathLike) -> pd.DataFrame:
    """The paper's and literature's numbers, indexed by ``id``."""
    ref = pd.read_csv(path)
    required = {"id", "source", "location", "quantity", "unit", "value"}
    missing = required - set(ref.columns)
    if missing:
        raise ValueError(f"{path}: missing column(s) {sorted(missing)}")
    if ref["id"].duplicated().any():
        raise ValueError(f"{path}: duplicated id(s) {sorted(ref.loc[ref['id'].duplicated(), 'id'])}")
    return ref.set_index("id")


def reference(ref: pd.DataFrame, key: str) -> float:
    """One reference value, NaN when the reference file has no such row."""
    return float(ref.loc[key, "value"]) if key in ref.index else math.nan


def to_markdown(df: pd.DataFrame, title: str | None = None, notes: str | None = None) -> str:
    """A GitHub-flavoured Markdown table with the same number formatting as the CSV."""

    def fmt(v) -> str:
        if isinstance(v, float | np.floating):
            return "" if math.isnan(v) else FLOAT_FORMAT % v
        return str(v)

    lines = []
    if title:
        lines += [f"# {title}", ""]
    lines.append("| " + " | ".join(map(str, df.columns)) + " |")
    lines.append("|" + "|".join(" --- " for _ in df.columns) + "|")
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(fmt(v) for v in row) + " |")
    if notes:
        lines += ["", notes]
    return "\n".join(lines) + "\n"


def write_table(df: pd.DataFrame, csv_path: str | os.PathLike) -> None:
    """Write ``df`` as CSV (fixed float format, no index), atomically."""
    with atomic_write(csv_path) as tmp:
        df.to_csv(tmp, index=False, float_format=FLOAT_FORMAT, lineterminator="\n")


def render_caption(text: str, config: Mapping | None = None) -> str:
    """A report caption as plain text: its Jinja expressions (``{{ snakemake.config[...] }}``) filled in
    from ``config``, its lines joined into one paragraph."""
    from types import SimpleNamespace

    import jinja2

    rendered = jinja2.Template(text).render(snakemake=SimpleNamespace(config=dict(config or {})))
    return " ".join(rendered.split())


def write_markdown(
    csv_path: str | os.PathLike, caption_path: str | os.PathLike, md_path: str | os.PathLike,
    config: Mapping | None = None,
) -> None:  # fmt: skip
    """The Markdown view of a written table: its name as the title, the table, and its report caption."""
    df = pd.read_csv(csv_path)
    caption = render_caption(Path(caption_path).read_text(), config)
    with atomic_write(md_path) as tmp:
        tmp.write_text(to_markdown(df, Path(csv_path).stem, caption))
