"""Committed results against a fresh regeneration: which files and which table cells changed.

The tables, the summary page and the PNG figures of the full default run are
committed.  CI regenerates them from the code and compares: a CSV table cell
by cell (table, row key, column, committed value, produced value), any other
file byte for byte.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

COMMITTED_PATTERNS = ("results/tables/*.csv", "results/REPLICATION.md", "results/figures/*.png", "paper_figs/*.png")
# Committed, but measured wall times that no run of the DAG writes (benchmarks/monte_carlo_scaling.py does).
MEASURED_FILES = ("results/tables/scaling.csv", "results/figures/scaling.png")
# Not copied with a checkout: environments, caches, Snakemake's state, logs.
SKIP = {".venv", ".snakemake", ".git", "logs", ".pytest_cache", ".ruff_cache", "__pycache__"}
# Committed tables of targets beyond the default DAG (the identification study, ERRATA.md E40-E42): a default run
# does not produce them, a run of these targets does (tests/test_full_replication.py runs both).
STUDY_RESULTS = (
    "results/tables/identification_study.csv",
    "results/tables/model_structures.csv",
    "results/tables/measured_validation_structures.csv",
    "results/tables/measured_learning_curve.csv",
)
# Columns that hold a wall-clock time: they depend on the machine and its load, and are not compared.
VOLATILE_COLUMNS = frozenset({"training_time_s"})


@dataclass(frozen=True)
class CellChange:
    """One cell of a CSV table that differs: ``row`` is the row's key (``column=value`` of the key
    columns), ``column`` the column; a row or column that exists on one side only has ``""`` on the
    other."""

    table: str
    row: str
    column: str
    committed: str
    produced: str


def _read(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return [], []
    return rows[0], rows[1:]


def row_key_columns(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[int]:
    """The fewest leading columns whose values identify every row (at most 4; none when no such prefix
    exists, the rows are then keyed by their number).

    Columns that hold a number in every row are skipped unless nothing else identifies the rows, so
    that a changed number does not change the key of its own row.
    """

    def numeric(k: int) -> bool:
        try:
            for r in rows:
                float(r[k])
        except (ValueError, IndexError):
            return False
        return True

    candidates = [k for k in range(len(header)) if not numeric(k)]
    for pool in (candidates, list(range(len(header)))):
        for n in range(1, min(4, len(pool)) + 1):
            cols = pool[:n]
            keys = [tuple(r[k] if k < len(r) else "" for k in cols) for r in rows]
            if len(set(keys)) == len(keys):
                return cols
    return []


def _keyed(header, rows, cols) -> dict[str, list[str]]:
    if not cols:
        return {f"row {i + 1}": r for i, r in enumerate(rows)}
    return {", ".join(f"{header[k]}={r[k] if k < len(r) else ''}" for k in cols): r for r in rows}


def diff_tables(committed: str | os.PathLike, produced: str | os.PathLike, name: str | None = None) -> list[CellChange]:
    """Every cell that differs between two CSV tables, rows matched by the key of the committed table
    (:func:`row_key_columns`), columns by name."""
    name = name or Path(committed).name
    h0, r0 = _read(Path(committed))
    h1, r1 = _read(Path(produced))
    cols = row_key_columns(h0, r0)
    if cols and (max(cols) >= len(h1) or [h1[k] for k in cols] != [h0[k] for k in cols]):
        cols = []
    a, b = _keyed(h0, r0, cols), _keyed(h1, r1, cols)
    changes = []
    for col in [c for c in h0 if c not in h1]:
        changes.append(CellChange(name, "(every row)", col, "column present", ""))
    for col in [c for c in h1 if c not in h0]:
        changes.append(CellChange(name, "(every row)", col, "", "column present"))
    shared = [c for c in h0 if c in h1 and c not in VOLATILE_COLUMNS]
    for key, row in a.items():
        if key not in b:
            changes.append(CellChange(name, key, "(row)", ",".join(row), ""))
            continue
        other = b[key]
        for col in shared:
            v0 = row[h0.index(col)] if h0.index(col) < len(row) else ""
            v1 = other[h1.index(col)] if h1.index(col) < len(other) else ""
            if v0 != v1:
                changes.append(CellChange(name, key, col, v0, v1))
    for key, row in b.items():
        if key not in a:
            changes.append(CellChange(name, key, "(row)", "", ",".join(row)))
    return changes


def committed_files(root: str | os.PathLike) -> list[str]:
    """Paths (relative to ``root``, sorted) of the committed results: tables, summary page, figures."""
    root = Path(root)
    found = {str(p.relative_to(root)) for pattern in COMMITTED_PATTERNS for p in root.glob(pattern)}
    return sorted(found - set(MEASURED_FILES))


def tracked_files(root: Path) -> list[str] | None:
    """The files git tracks under ``root`` (relative paths), or None outside a git checkout."""
    if not (root / ".git").exists() or shutil.which("git") is None:
        return None
    proc = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True, check=False)
    if proc.returncode != 0:
        return None
    return [p for p in proc.stdout.decode().split("\0") if p]


def copy_checkout(root: Path, dest: Path) -> Path:
    """``root``'s files without the committed results (and without environments and caches) in ``dest``."""
    outputs = set(committed_files(root))
    files = tracked_files(root)
    if files is None:
        files = [str(p.relative_to(root)) for p in root.rglob("*")
                 if p.is_file() and not SKIP & set(p.relative_to(root).parts)]  # fmt: skip
    for rel in files:
        if rel in outputs or (rel.startswith(("results/", "paper_figs/")) and not rel.endswith("README.md")):
            continue
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / rel, target)
    return dest


def clone_run(run: Path, dest: Path) -> Path:
    """A copy of the finished run ``run`` in ``dest`` that Snakemake sees as up to date, and that a run in
    ``dest`` cannot change: its outputs are hard links (a job removes or renames its outputs before writing,
    never writes into them), everything else (Snakemake's metadata, logs) is copied."""
    linked = {"results", "paper_figs"}
    for path in sorted(run.rglob("*")):
        rel = path.relative_to(run)
        target = dest / rel
        if path.is_dir() and not path.is_symlink():
            target.mkdir(parents=True, exist_ok=True)
        elif rel.parts[0] in linked and not path.is_symlink():
            os.link(path, target)
        elif rel.parts[:2] != (".snakemake", "locks"):
            shutil.copy2(path, target, follow_symlinks=False)
    return dest


@dataclass(frozen=True)
class Comparison:
    """Outcome of :func:`compare_results`: cell changes of the CSV tables, other files that differ,
    and files on one side only."""

    cells: list[CellChange]
    differing: list[str]
    only_committed: list[str]
    only_produced: list[str]

    @property
    def identical(self) -> bool:
        return not (self.cells or self.differing or self.only_committed or self.only_produced)

    def report(self, limit: int = 200) -> str:
        """A readable account of every difference: a table of the changed cells, then the files."""
        lines = []
        if self.cells:
            head = ("table", "row", "column", "committed", "produced")
            shown = [(c.table, c.row, c.column, c.committed, c.produced) for c in self.cells[:limit]]
            widths = [min(60, max(len(str(r[k])) for r in [head, *shown])) for k in range(5)]

            def fmt(r):
                return " | ".join(str(v)[:60].ljust(w) for v, w in zip(r, widths, strict=True)).rstrip()

            lines += [f"{len(self.cells)} table cell(s) differ from the committed results:", fmt(head),
                      "-+-".join("-" * w for w in widths), *(fmt(r) for r in shown)]  # fmt: skip
            if len(self.cells) > limit:
                lines.append(f"... and {len(self.cells) - limit} more")
        for title, items in (("files that differ (bytes)", self.differing),
                             ("committed but not produced", self.only_committed),
                             ("produced but not committed", self.only_produced)):  # fmt: skip
            if items:
                lines.append(f"{title}: {', '.join(items)}")
        return "\n".join(lines)


def compare_results(
    committed_root: str | os.PathLike, produced_root: str | os.PathLike, only: Sequence[str] | None = None
) -> Comparison:
    """Compare the committed results under ``committed_root`` with a regeneration under ``produced_root``:
    the results of the default DAG (every committed file but :data:`STUDY_RESULTS`), or with ``only`` those
    files (paths relative to the roots)."""
    a, b = Path(committed_root), Path(produced_root)

    def selected(files: list[str]) -> list[str]:
        return [f for f in files if f in only] if only is not None else [f for f in files if f not in STUDY_RESULTS]

    mine, theirs = selected(committed_files(a)), selected(committed_files(b))
    cells, differing = [], []
    for rel in sorted(set(mine) & set(theirs)):
        if (a / rel).read_bytes() == (b / rel).read_bytes():
            continue
        if rel.endswith(".csv"):
            found = diff_tables(a / rel, b / rel, rel)
            cells += found
            if not found and not VOLATILE_COLUMNS & set(_read(a / rel)[0]):  # same cells, other bytes
                differing.append(rel)
        else:
            differing.append(rel)
    return Comparison(cells, differing, sorted(set(mine) - set(theirs)), sorted(set(theirs) - set(mine)))
