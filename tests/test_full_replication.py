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
import subprocess

import pytest

from mrcascade.regeneration import (
    COMMITTED_PATTERNS,
    STUDY_RESULTS,
    clone_run,
    committed_files,
    compare_results,
    copy_checkout,
)
from mrcascade.rule_resources import job_uses, shortfalls

from .conftest import ROOT, SNAKEMAKE

pytestmark = [pytest.mark.full, pytest.mark.workflow]


def test_the_copy_holds_the_workflow_and_no_results(tmp_path):
    copy = copy_checkout(ROOT, tmp_path / "checkout")
    for needed in ("Snakefile", "config/config.yaml", "workflow/rules/common.smk", "resources/claims.csv"):
        assert (copy / needed).is_file(), needed
    assert committed_files(copy) == []
    assert committed_files(ROOT), f"nothing committed matches {COMMITTED_PATTERNS}"


@pytest.mark.timeout(2700)
def test_a_fresh_full_run_regenerates_every_committed_result(replicated_copy):
    comparison = compare_results(ROOT, replicated_copy)
    assert comparison.identical, "\n" + comparison.report()


@pytest.mark.timeout(2700)
def test_every_job_of_the_full_run_stayed_within_its_declared_resources(replicated_copy):
    """Every job logged what it used (wall time, CPU time, peak memory), and no job used more than its rule
    declares (``runtime``; ``mem_mb`` with the job's own Snakemake counted): the values a scheduler places
    the jobs by are measured, and stay sufficient when a rule changes."""
    jobs = job_uses(replicated_copy)
    assert len({j.rule for j in jobs}) >= 40, sorted({j.rule for j in jobs})
    assert not shortfalls(jobs), "\n".join(shortfalls(jobs))


STUDY_TESTS = "MRCASCADE_STUDY_TESTS"  # set to 1 to run the study targets' regeneration check


@pytest.mark.skipif(os.environ.get(STUDY_TESTS) != "1", reason=f"the study targets (identification study, model "
                    f"structures, hidden-layer seeds) train for about an hour on two cores, beyond CI's budget; "
                    f"{STUDY_TESTS}=1 runs them")  # fmt: skip
@pytest.mark.timeout(5400)
def test_a_fresh_run_of_the_study_targets_regenerates_the_study_tables(replicated_copy, tmp_path):
    # the identification study is beyond the default DAG (ERRATA.md E40-E42): its own targets, its own check,
    # on a clone of the session's full run (the upstream is not built a second time)
    copy = clone_run(replicated_copy, tmp_path / "checkout")
    committed = [rel for rel in STUDY_RESULTS if (ROOT / rel).is_file()]
    assert committed, f"none of {STUDY_RESULTS} is committed"
    cmd = [str(SNAKEMAKE), "--snakefile", str(copy / "Snakefile"), "--directory", str(copy),
           "--profile", str(copy / "profiles" / "default"), *committed]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=5000)
    assert proc.returncode == 0, f"snakemake failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    comparison = compare_results(ROOT, copy, only=committed)
    assert comparison.identical, "\n" + comparison.report()
