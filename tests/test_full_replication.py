"""A fresh run of the full default replication reproduces the committed tables exactly.

Opt-in (``python3 workflow/run.py test --full tests/test_full_replication.py``): it runs
the whole default DAG from an empty ``results/`` in a temporary folder, which
takes the full replication's run time (see ``benchmarks/pipeline_stages.py``).
CI runs the reduced configuration and ``tests/test_committed_results.py`` instead.
"""

from __future__ import annotations

import pytest

from .conftest import ROOT
from .test_workflow import make_workdir, snakemake_default

pytestmark = [pytest.mark.full, pytest.mark.workflow]


def test_a_fresh_full_run_reproduces_every_committed_table(tmp_path):
    work = make_workdir(tmp_path / "full")
    snakemake_default(work, timeout=3 * 3600)
    committed = sorted((ROOT / "results" / "tables").glob("*.csv"))
    produced = sorted((work / "results" / "tables").glob("*.csv"))
    assert [p.name for p in produced] == [p.name for p in committed]
    differ = [p.name for p in committed if (work / "results" / "tables" / p.name).read_bytes() != p.read_bytes()]
    assert not differ, f"tables that differ from the committed ones: {differ}"
    page = "results/REPLICATION.md"
    assert (work / page).read_text() == (ROOT / page).read_text()
