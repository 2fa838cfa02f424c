"""What every job of a finished Snakemake run used, beside what its rule declares (threads, runtime, mem_mb).

Each rule script logs one line at exit (:func:`mrcascade.workflow_support.log_resources`): its wall time since
the process started, the CPU time of the process and its children, and the peak resident memory of the
largest of them.  The declared values are read from the run's own Snakemake log, where every job block lists
its ``log:``, ``threads:`` and ``resources:``.  :func:`proposed` turns measurements into the values a rule
should declare (the safety factors are its constants); the derivation is in ``docs/slurm.md``.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

MEASURED = re.compile(r"resources: wall_s=([\d.]+) cpu_s=([\d.]+) max_rss_mb=([\d.]+)")
JOB_START = re.compile(r"^(?:local)?rule (\w+):$")
FIELD = re.compile(r"^    (\w+): (.*)$")

# The declared values a measurement asks for: runtime = max(RUNTIME_MIN_MIN, ceil(RUNTIME_FACTOR x wall / 60))
# minutes; mem_mb = peak x MEMORY_FACTOR + JOB_OVERHEAD_MB, rounded up to 100 MB.  JOB_OVERHEAD_MB covers the
# Snakemake processes a cluster job runs the rule in (the batch step and its srun step, about 200 MB each).
RUNTIME_FACTOR = 3.0
RUNTIME_MIN_MIN = 5
MEMORY_FACTOR = 1.5
JOB_OVERHEAD_MB = 500


# A Monte Carlo shard job grows with its seeds S (``monte_carlo.seeds_per_shard``).  Measured on the 2-core
# machine (shared with other work) at S = 1 (the SLURM test's shards: 23-50 s, 760-890 MB) and S = 20 (the full
# run: 181 s, 2330 MB), rounded up: wall = 50 s + 9 s per seed on its 2 threads; peak = 890 MB + 76 MB per
# seed after the first (linear beyond S = 20 too, which errs on the large side).
SHARD_FIXED_S = 50.0
SHARD_PER_SEED_S = 9.0
SHARD_BASE_MB = 890.0
SHARD_PER_SEED_MB = 76.0


def shard_resources(seeds: int, seeds_per_shard: int) -> tuple[int, int]:
    """(runtime [min], mem_mb) of a Monte Carlo shard job: :func:`proposed` of its measured cost model."""
    s = max(1, min(seeds, seeds_per_shard))
    return proposed(SHARD_FIXED_S + s * SHARD_PER_SEED_S, SHARD_BASE_MB + (s - 1) * SHARD_PER_SEED_MB)


@dataclass(frozen=True)
class JobUse:
    """One job of a run: its rule, log file, what the rule declared and what the job used."""

    rule: str
    log: str
    threads: int
    runtime_min: float | None
    mem_mb: float | None
    wall_s: float | None
    cpu_s: float | None
    max_rss_mb: float | None

    @property
    def measured(self) -> bool:
        return self.wall_s is not None


def _resources(text: str) -> dict[str, str]:
    out = {}
    for item in text.split(", "):
        key, _, value = item.partition("=")
        out[key.strip()] = value.strip()
    return out


def _number(value: str | None) -> float | None:
    try:
        return float(value) if value is not None else None
    except ValueError:
        return None


def job_blocks(snakemake_log: Path) -> list[dict[str, str]]:
    """Every job block of a Snakemake log: ``rule`` and each indented ``key: value`` field."""
    blocks: list[dict[str, str]] = []
    current: dict[str, str] | None = None
    for line in snakemake_log.read_text(errors="replace").splitlines():
        start = JOB_START.match(line)
        if start:
            current = {"rule": start.group(1)}
            blocks.append(current)
            continue
        field = FIELD.match(line) if current is not None else None
        if field:
            current[field.group(1)] = field.group(2)
        else:
            current = None
    return blocks


def read_measurement(log: Path) -> tuple[float, float, float] | None:
    """(wall_s, cpu_s, max_rss_mb) from the last resources line of a rule's log, or None."""
    try:
        found = MEASURED.findall(log.read_text(errors="replace"))
    except OSError:
        return None
    return tuple(float(v) for v in found[-1]) if found else None


def latest_log(workdir: Path) -> Path:
    logs = sorted((workdir / ".snakemake" / "log").glob("*.snakemake.log"))
    if not logs:
        raise FileNotFoundError(f"no Snakemake log under {workdir / '.snakemake' / 'log'}")
    return logs[-1]


def job_uses(workdir: Path, snakemake_logs: list[Path] | None = None) -> list[JobUse]:
    """Every job that ran (in the given Snakemake logs of ``workdir``, by default its latest)."""
    jobs = []
    for snakemake_log in snakemake_logs or [latest_log(workdir)]:
        for block in job_blocks(snakemake_log):
            if "log" not in block:  # the target rule (all) and other rules without a log run no script
                continue
            log = block["log"].split(", ")[0]
            resources = _resources(block.get("resources", ""))
            measured = read_measurement(workdir / log)
            wall, cpu, rss = measured if measured else (None, None, None)
            jobs.append(JobUse(block["rule"], log, int(block.get("threads", "1")), _number(resources.get("runtime")),
                               _number(resources.get("mem_mb")), wall, cpu, rss))  # fmt: skip
    return jobs


def proposed(wall_s: float, max_rss_mb: float) -> tuple[int, int]:
    """(runtime [min], mem_mb) a rule whose slowest job took ``wall_s`` and peaked at ``max_rss_mb`` declares."""
    runtime = max(RUNTIME_MIN_MIN, math.ceil(RUNTIME_FACTOR * wall_s / 60.0))
    mem_mb = int(math.ceil((MEMORY_FACTOR * max_rss_mb + JOB_OVERHEAD_MB) / 100.0) * 100)
    return runtime, mem_mb


def shortfalls(jobs: list[JobUse]) -> list[str]:
    """Each job that used more than its rule declares (the job overhead counted on memory), or has no
    measurement or no declared value."""
    out = []
    for j in jobs:
        if not j.measured or j.runtime_min is None or j.mem_mb is None:
            out.append(f"{j.rule} ({j.log}): no measurement or no declared runtime/mem_mb")
            continue
        if j.wall_s > 60.0 * j.runtime_min:
            out.append(f"{j.rule} ({j.log}): took {j.wall_s:.0f} s, declares runtime={j.runtime_min:g} min")
        if j.max_rss_mb + JOB_OVERHEAD_MB > j.mem_mb:
            out.append(f"{j.rule} ({j.log}): peaked at {j.max_rss_mb:.0f} MB (+{JOB_OVERHEAD_MB} MB for the job's "
                       f"Snakemake), declares mem_mb={j.mem_mb:g}")  # fmt: skip
    return out


def table(jobs: list[JobUse]) -> list[dict[str, object]]:
    """One row per rule: jobs, the largest measurements, the declared and the proposed values."""
    by_rule: dict[str, list[JobUse]] = defaultdict(list)
    for j in jobs:
        by_rule[j.rule].append(j)
    rows = []
    for rule, items in sorted(by_rule.items()):
        done = [j for j in items if j.measured]
        wall = max((j.wall_s for j in done), default=math.nan)
        rss = max((j.max_rss_mb for j in done), default=math.nan)
        cores = max((j.cpu_s / j.wall_s for j in done if j.wall_s > 0), default=math.nan)
        runtime, mem = proposed(wall, rss) if done else (None, None)
        rows.append({"rule": rule, "jobs": len(items), "threads": items[0].threads, "cpu_per_wall": cores,
                     "wall_s": wall, "runtime_min": items[0].runtime_min, "proposed_runtime_min": runtime,
                     "max_rss_mb": rss, "mem_mb": items[0].mem_mb, "proposed_mem_mb": mem})  # fmt: skip
    return rows
