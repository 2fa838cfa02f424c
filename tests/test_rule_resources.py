"""Reading what jobs used from a run's logs, the resources that asks for, and the test cluster's settings."""

from __future__ import annotations

import logging
import subprocess
import sys

import pytest
import yaml

from mrcascade import slurm_local
from mrcascade.rule_resources import (
    JOB_OVERHEAD_MB,
    job_uses,
    proposed,
    read_measurement,
    shard_resources,
    shortfalls,
    table,
)
from mrcascade.workflow_support import RESOURCES_LINE, log_resources

from .conftest import ROOT

SNAKEMAKE_LOG = """\
Building DAG of jobs...
[Tue Dec 15 11:35:52 2026]
rule fit:
    input: data.csv
    output: results/fit.json
    log: logs/fit.log
    jobid: 2
    reason: Missing output files: results/fit.json
    threads: 2
    resources: tmpdir=/tmp, mem_mb=1300, mem=1300 MB, slurm_account=, runtime=5
Finished jobid: 2 (Rule: fit)
[Tue Dec 15 11:35:53 2026]
rule draw:
    input: results/fit.json
    output: fig/a.png
    log: logs/draw/a.log, logs/draw/a.err
    jobid: 1
    wildcards: name=a
    resources: tmpdir=/tmp, mem_mb=700, runtime=5
[Tue Dec 15 11:35:54 2026]
localrule all:
    input: fig/a.png
    jobid: 0
"""


@pytest.fixture
def finished_run(tmp_path):
    (tmp_path / ".snakemake" / "log").mkdir(parents=True)
    (tmp_path / ".snakemake" / "log" / "2026-12-15T113552.snakemake.log").write_text(SNAKEMAKE_LOG)
    (tmp_path / "logs" / "draw").mkdir(parents=True)
    (tmp_path / "logs" / "fit.log").write_text(
        "x INFO mrcascade: resources: wall_s=90.00 cpu_s=170.0 max_rss_mb=500.0\n"
    )
    (tmp_path / "logs" / "draw" / "a.log").write_text(
        "x INFO mrcascade: resources: wall_s=2.5 cpu_s=2.0 max_rss_mb=150\n"
    )
    return tmp_path


def test_every_job_block_with_a_log_is_read_with_its_declared_and_used_resources(finished_run):
    fit, draw = job_uses(finished_run)
    assert (fit.rule, fit.log, fit.threads, fit.runtime_min, fit.mem_mb) == ("fit", "logs/fit.log", 2, 5, 1300)
    assert (fit.wall_s, fit.cpu_s, fit.max_rss_mb) == (90.0, 170.0, 500.0)
    assert (draw.rule, draw.log, draw.threads, draw.max_rss_mb) == ("draw", "logs/draw/a.log", 1, 150.0)
    rows = {r["rule"]: r for r in table([fit, draw])}
    assert rows["fit"]["cpu_per_wall"] == pytest.approx(170 / 90)
    assert (rows["fit"]["proposed_runtime_min"], rows["fit"]["proposed_mem_mb"]) == (5, 1300)
    assert not shortfalls([fit, draw])


def test_a_job_over_its_declared_time_or_memory_or_without_a_measurement_is_named(finished_run):
    (finished_run / "logs" / "fit.log").write_text("resources: wall_s=301.0 cpu_s=1.0 max_rss_mb=900.0\n")
    (finished_run / "logs" / "draw" / "a.log").write_text("no measurement\n")
    found = shortfalls(job_uses(finished_run))
    assert len(found) == 3, found
    assert "took 301 s, declares runtime=5 min" in found[0]
    assert f"peaked at 900 MB (+{JOB_OVERHEAD_MB} MB" in found[1]
    assert "draw (logs/draw/a.log): no measurement" in found[2]


@pytest.mark.parametrize(("wall_s", "rss_mb", "want"), [(1.0, 195.0, (5, 800)), (137.4, 1524.0, (7, 2800)),
                                                       (600.0, 100.0, (30, 700))])  # fmt: skip
def test_proposed_resources_follow_the_stated_factors(wall_s, rss_mb, want):
    assert proposed(wall_s, rss_mb) == want
    runtime, mem = want
    assert runtime * 60 >= 3 * wall_s and mem >= 1.5 * rss_mb + JOB_OVERHEAD_MB


def test_a_script_logs_its_use_in_the_format_the_reader_parses(tmp_path):
    log = tmp_path / "job.log"
    code = (f"from mrcascade.workflow_support import log_to\nlog_to({str(log)!r})\n"
            "import numpy as np\nblock = np.ones((64, 1024, 1024))\n")  # fmt: skip
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
    wall, cpu, rss = read_measurement(log)
    assert 0 < wall < 60 and cpu > 0
    assert rss > 512, "the 512 MB array is in the peak"


def test_the_resources_line_round_trips(caplog):
    with caplog.at_level(logging.INFO, logger="test"):
        log_resources(logging.getLogger("test"))
    assert RESOURCES_LINE.split(":")[0] in caplog.text


def test_the_test_cluster_runs_without_cgroups_accounting_or_systemd(tmp_path):
    conf = slurm_local.slurm_conf(tmp_path, "node1", 2, 20000, 16817)
    settings = dict(line.split("=", 1) for line in conf.splitlines() if "=" in line and not line.startswith("#"))
    assert settings["ProctrackType"] == "proctrack/linuxproc" and settings["TaskPlugin"] == "task/none"
    assert settings["AccountingStorageType"] == "accounting_storage/none"
    assert settings["JobCompType"] == "jobcomp/filetxt"
    assert int(settings["MinJobAge"]) >= 3 * 20, "squeue must see a finished job until the profile's next check"
    assert settings["SlurmctldHost"] == "node1(127.0.0.1)"
    assert conf.startswith(slurm_local.MARKER)
    assert str(slurm_local.CONF) == "/etc/slurm/slurm.conf"


def test_without_root_a_missing_slurm_is_unavailable_with_the_reason(monkeypatch):
    monkeypatch.setattr(slurm_local, "which", lambda name: None)
    monkeypatch.setattr(slurm_local.os, "geteuid", lambda: 1000)
    with pytest.raises(slurm_local.SlurmUnavailable, match="needs root"):
        slurm_local.install_packages()


def test_a_configuration_not_written_here_is_left_alone(monkeypatch, tmp_path):
    conf = tmp_path / "slurm.conf"
    conf.write_text("ClusterName=production\n")
    monkeypatch.setattr(slurm_local, "CONF", conf)
    monkeypatch.setattr(slurm_local, "install_packages", lambda timeout: 0.0)
    with pytest.raises(slurm_local.SlurmUnavailable, match="not written here"), slurm_local.LocalSlurm():
        pass
    assert conf.read_text() == "ClusterName=production\n"


def test_the_profile_polls_with_squeue_within_what_squeue_remembers():
    profile = yaml.safe_load((ROOT / "profiles" / "slurm" / "config.yaml").read_text())
    assert profile["executor"] == "slurm" and profile["slurm-status-command"] == "squeue"
    assert 3 * profile["slurm-init-seconds-before-status-checks"] <= 300, "SLURM's default MinJobAge"
    assert set(profile["default-resources"]) == {"slurm_account", "slurm_partition"}
    assert "cores" not in profile, "cores would cap the jobs running at once on the whole cluster"


def test_a_shard_asks_for_more_as_it_holds_more_seeds_and_covers_what_was_measured():
    one, twenty, fifty = (shard_resources(10_000, s) for s in (1, 20, 50))
    assert one[0] * 60 >= 50 and one[1] >= 890 + JOB_OVERHEAD_MB  # the SLURM test's shards: at most 50 s, 890 MB
    assert twenty[0] * 60 >= 181 and twenty[1] >= 2330 + JOB_OVERHEAD_MB  # the full run's one shard of 20
    assert one < twenty < fifty
    assert shard_resources(2, 20) == shard_resources(2, 2), "a shard holds at most every seed"
