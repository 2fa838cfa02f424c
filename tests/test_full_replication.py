"""CI regenerates every committed number: the full default replication, from an empty ``results/``.

The checkout is copied to a temporary folder without its results (the tracked
files, or every file but the outputs where there is no git), the whole default
DAG runs there as ``python3 workflow/run.py replicate`` runs it, and every
committed CSV table, ``results/REPLICATION.md`` and every committed PNG must
come out identical.  A failure lists each changed table cell (table, row key,
column, committed value, produced value): a change that moves a number has to
commit the regenerated results, and ``git diff`` then shows what it did.

Skip it locally with ``-m "not full"`` (it takes the full replication's run
time, about 5 minutes on two cores).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mrcascade.regeneration import COMMITTED_PATTERNS, STUDY_RESULTS, committed_files, compare_results

from .conftest import ROOT

pytestmark = [pytest.mark.full, pytest.mark.workflow]

SNAKEMAKE = Path(sys.executable).parent / "snakemake"
SKIP = {".venv", ".snakemake", ".git", "logs", ".pytest_cache", ".ruff_cache", "__pycache__"}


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


def test_the_copy_holds_the_workflow_and_no_results(tmp_path):
    copy = copy_checkout(ROOT, tmp_path / "checkout")
    for needed in ("Snakefile", "config/config.yaml", "workflow/rules/common.smk", "resources/claims.csv"):
        assert (copy / needed).is_file(), needed
    assert committed_files(copy) == []
    assert committed_files(ROOT), f"nothing committed matches {COMMITTED_PATTERNS}"


@pytest.mark.timeout(2700)
def test_a_fresh_full_run_regenerates_every_committed_result(tmp_path):
    copy = copy_checkout(ROOT, tmp_path / "checkout")
    cmd = [str(SNAKEMAKE), "--snakefile", str(copy / "Snakefile"), "--directory", str(copy),
           "--profile", str(copy / "profiles" / "default")]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=2400)
    assert proc.returncode == 0, f"snakemake failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    comparison = compare_results(ROOT, copy)
    assert comparison.identical, "\n" + comparison.report()


STUDY_TESTS = "MRCASCADE_STUDY_TESTS"  # set to 1 to run the study targets' regeneration check


@pytest.mark.skipif(os.environ.get(STUDY_TESTS) != "1", reason=f"the study targets (identification study, model "
                    f"structures, hidden-layer seeds) train for about an hour on two cores, beyond CI's budget; "
                    f"{STUDY_TESTS}=1 runs them")  # fmt: skip
@pytest.mark.timeout(5400)
def test_a_fresh_run_of_the_study_targets_regenerates_the_study_tables(tmp_path):
    # the identification study is beyond the default DAG (ERRATA.md E40-E42): its own targets, its own check
    copy = copy_checkout(ROOT, tmp_path / "checkout")
    committed = [rel for rel in STUDY_RESULTS if (ROOT / rel).is_file()]
    assert committed, f"none of {STUDY_RESULTS} is committed"
    cmd = [str(SNAKEMAKE), "--snakefile", str(copy / "Snakefile"), "--directory", str(copy),
           "--profile", str(copy / "profiles" / "default"), *committed]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=5000)
    assert proc.returncode == 0, f"snakemake failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    comparison = compare_results(ROOT, copy, only=committed)
    assert comparison.identical, "\n" + comparison.report()
