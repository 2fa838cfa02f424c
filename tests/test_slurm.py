"""The workflow through a real SLURM: ``--executor slurm`` with ``profiles/slurm`` on a throwaway cluster.

``mrcascade.slurm_local.LocalSlurm`` installs SLURM from the distribution's packages where it is missing
(root, apt and a network needed; the test skips, saying which is missing, otherwise), starts a single-node
cluster, and stops it by PID afterwards.  The reduced Monte Carlo (``.test/monte_carlo_shards.yaml``: 2 seeds,
one per shard job) runs on top of the session's full replication (``replicated_copy``), each time in its own
clone of it: once locally, once through SLURM; the gathered tables must be identical byte for byte.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest

from mrcascade.regeneration import clone_run
from mrcascade.slurm_local import LocalSlurm, SlurmFailed, SlurmUnavailable, install_packages

from .conftest import ROOT, SNAKEMAKE

pytestmark = [pytest.mark.full, pytest.mark.workflow, pytest.mark.slurm]

# What runs through SLURM on the finished replication: the shard jobs of the reduced Monte Carlo, the gather
# and the tables with the statistics over the seeds.
CONFIG = ROOT / ".test" / "monte_carlo_shards.yaml"
SHARDS = 2
OUTPUTS = ["results/tables/monte_carlo.csv", "results/tables/table2.csv", "results/tables/five_frequency.csv",
           *(f"results/tables/table{k}.csv" for k in (3, 4, 5, 6)), "results/tables/ride_comfort.csv",
           "results/tables/temperature_sweep.csv"]  # fmt: skip
JOBS = SHARDS + 2  # the shards, monte_carlo, seed_tables
RUN_TIMEOUT_S = 900


@pytest.fixture(scope="session")
def slurm_packages() -> float:
    """The SLURM packages installed (seconds it took), or the test skipped with the reason."""
    try:
        return install_packages()
    except SlurmUnavailable as e:
        pytest.skip(f"no local SLURM: {e}")


def run_bounded(cmd: list[str], timeout: float) -> subprocess.CompletedProcess:
    """Run ``cmd``; past ``timeout`` stop it with SIGINT (on SIGTERM Snakemake waits for its running jobs,
    on SIGINT it cancels them), then SIGKILL, and fail with what it printed."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
        raise AssertionError(f"timed out after {timeout:.0f} s: {' '.join(cmd)}\n{out[-4000:]}") from None
    return subprocess.CompletedProcess(cmd, proc.returncode, out, "")


def snakemake_in(workdir: Path, *args: str) -> list[str]:
    return [str(SNAKEMAKE), "--snakefile", str(workdir / "Snakefile"), "--directory", str(workdir), *OUTPUTS,
            "--configfile", str(CONFIG), *args]  # fmt: skip


@pytest.mark.timeout(3600)  # the session's full replication may run in this test's setup
def test_the_reduced_monte_carlo_through_slurm_gives_the_local_tables_byte_for_byte(
    slurm_packages, replicated_copy, tmp_path
):
    local = clone_run(replicated_copy, tmp_path / "local")
    proc = run_bounded(snakemake_in(local, "--profile", str(local / "profiles" / "default")), RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stdout[-4000:]

    remote = clone_run(replicated_copy, tmp_path / "slurm")
    cmd = snakemake_in(remote, "--workflow-profile", str(remote / "profiles" / "slurm"),
                       "--slurm-init-seconds-before-status-checks", "2", "--latency-wait", "5")  # fmt: skip
    start = time.monotonic()
    try:
        with LocalSlurm() as cluster:
            proc = run_bounded(cmd, RUN_TIMEOUT_S)
            logs = cluster.logs()
            jobs = subprocess.run(["sacct", "-c", "-X", "-n", "-P", "-o", "JobID,JobName,State"],
                                  capture_output=True, text=True, timeout=30, check=False)  # fmt: skip
    except SlurmFailed as e:
        pytest.fail(str(e))
    wall = time.monotonic() - start
    assert proc.returncode == 0, f"{proc.stdout[-4000:]}\n{logs}"
    assert cluster.running() == [] and cluster.stepd_pids() == [], "a SLURM daemon outlived the cluster"
    assert "submitted with SLURM jobid" in proc.stdout, proc.stdout[-3000:]
    states = [line.split("|")[-1] for line in jobs.stdout.splitlines() if line]
    assert len(states) == JOBS and set(states) == {"COMPLETED"}, jobs.stdout + jobs.stderr
    assert len(list((remote / "results" / "monte_carlo").glob("shard_*.parquet"))) == SHARDS

    for rel in OUTPUTS:
        assert (remote / rel).read_bytes() == (local / rel).read_bytes(), f"{rel} differs from the local run"
        assert (remote / rel).stat().st_ino != (replicated_copy / rel).stat().st_ino, f"{rel} was not rewritten"
    seeds = pd.read_csv(remote / "results/tables/monte_carlo.csv")["seed"]
    assert sorted(seeds.unique()) == list(range(SHARDS)), "the gathered table holds every seed, from every shard"
    print(f"SLURM: {len(states)} jobs in {wall:.1f} s (install {slurm_packages:.1f} s, start {cluster.start_s:.1f} s)")
