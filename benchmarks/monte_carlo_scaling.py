"""Wall time of the Monte Carlo study against the number of seeds, locally and through a local SLURM.

On top of a finished full replication (``--upstream DIR``, e.g. a run of ``python3 workflow/run.py
replicate`` in a clone; by default one is made first in a temporary folder), each case runs the Monte Carlo
gather (``results/tables/monte_carlo.csv``) in its own clone of that run (``mrcascade.regeneration.clone_run``)
with ``monte_carlo: {seeds: N, seeds_per_shard: S}``: locally on 2 cores (profiles/default) and through a
throwaway single-node SLURM (``mrcascade.slurm_local``, profiles/slurm with a 2 s first status check).  It
writes ``results/tables/scaling.csv`` (one row per case) and ``results/figures/scaling.png``, and prints the
fitted cost model and the projection of the README:

- per shard job, from Snakemake's job times: ``d(S) = f + S * t`` (least squares over the local cases): ``t``
  the wall seconds per seed of a shard job on its ``threads`` cores (``t * threads`` core-seconds per seed),
  ``f`` the fixed cost of a job (starting Python, loading the models and the compiled kernels);
- scheduler overhead per job: ``o = (T_slurm - T_local) / waves`` for the same N and S, where ``waves =
  ceil(jobs / slots)`` and ``slots`` the shard jobs the 2 cores run at once;
- on K nodes of c cores: ``T(N) = ceil(N / S / (K * c / threads)) * (f + o + S * t)``, and the overhead share
  ``(f + o) / (f + o + S * t)`` stays under 5 % for ``S >= 19 * (f + o) / t``.

Usage::

    python benchmarks/monte_carlo_scaling.py [--upstream DIR] [--seeds 20,100,500] [--shards 1,5,20]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from mrcascade.regeneration import clone_run, copy_checkout
from mrcascade.slurm_local import LocalSlurm, SlurmUnavailable

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"
TARGET = "results/tables/monte_carlo.csv"
SHARD_RULE = "monte_carlo_shard"
CORES = 2
SHARD_THREADS = 2  # the shard rule's threads: the shards run one at a time on 2 cores
FIELDS = ["executor", "seeds", "seeds_per_shard", "jobs", "wall_s", "seeds_per_s", "core_s_per_seed",
          "shard_job_s_mean", "overhead_per_job_s"]  # fmt: skip


def snakemake(workdir: Path, *args: str, timeout: float = 7200) -> float:
    cmd = [str(SNAKEMAKE), "--snakefile", str(workdir / "Snakefile"), "--directory", str(workdir), *args]
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"snakemake failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return wall


def upstream_run(path: str | None) -> Path:
    if path:
        return Path(path).resolve()
    copy = copy_checkout(ROOT, Path(tempfile.mkdtemp(prefix="mrcascade-scaling-")) / "checkout")
    print(f"full replication in {copy} ...", flush=True)
    wall = snakemake(copy, "--profile", str(copy / "profiles" / "default"))
    print(f"  {wall:.0f} s", flush=True)
    return copy


def shard_job_seconds(workdir: Path) -> list[float]:
    """Durations [s] of the shard jobs of the last run in ``workdir`` (Snakemake's metadata)."""
    jobs: dict[str, list[float]] = {}
    for f in (workdir / ".snakemake" / "metadata").iterdir():
        try:
            meta = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        if meta.get("rule") == SHARD_RULE and meta.get("starttime") and meta.get("endtime"):
            key = meta.get("job_hash", f.name)
            start, end = float(meta["starttime"]), float(meta["endtime"])
            old = jobs.get(key, [start, end])
            jobs[key] = [min(old[0], start), max(old[1], end)]
    return [end - start for start, end in jobs.values()]


def one_case(upstream: Path, scratch: Path, executor: str, seeds: int, per_shard: int) -> dict:
    work = clone_run(upstream, scratch / f"{executor}-{seeds}-{per_shard}")
    configfile = scratch / f"{executor}-{seeds}-{per_shard}.yaml"
    configfile.write_text(f"monte_carlo:\n  seeds: {seeds}\n  seeds_per_shard: {per_shard}\n")
    config = ["--configfile", str(configfile)]
    if executor == "local":
        profile = ["--profile", str(work / "profiles" / "default"), "--cores", str(CORES)]
    else:
        profile = ["--workflow-profile", str(work / "profiles" / "slurm"),
                   "--slurm-init-seconds-before-status-checks", "2", "--latency-wait", "5"]  # fmt: skip
    wall = snakemake(work, TARGET, *profile, *config)
    durations = shard_job_seconds(work)
    row = {"executor": executor, "seeds": seeds, "seeds_per_shard": per_shard, "jobs": len(durations),
           "wall_s": round(wall, 2), "seeds_per_s": round(seeds / wall, 4),
           "core_s_per_seed": round(SHARD_THREADS * sum(durations) / seeds, 4),
           "shard_job_s_mean": round(float(np.mean(durations)), 3) if durations else math.nan,
           "overhead_per_job_s": math.nan}  # fmt: skip
    print(f"  {executor:5s} N={seeds:4d} S={per_shard:3d}: {len(durations):3d} jobs, {wall:7.1f} s", flush=True)
    return row


def fit_and_project(rows: list[dict]) -> list[str]:
    """Fill in the overhead per job, fit the shard cost model, and the projection's lines."""
    local = {(r["seeds"], r["seeds_per_shard"]): r for r in rows if r["executor"] == "local"}
    overheads = []
    for r in rows:
        twin = local.get((r["seeds"], r["seeds_per_shard"]))
        if r["executor"] == "slurm" and twin and r["jobs"]:
            waves = math.ceil(r["jobs"] / (CORES // SHARD_THREADS))
            r["overhead_per_job_s"] = round((r["wall_s"] - twin["wall_s"]) / waves, 3)
            overheads.append(r["overhead_per_job_s"])
    sizes = np.array([r["seeds_per_shard"] for r in local.values() for _ in range(r["jobs"])], dtype=float)
    means = np.array([r["shard_job_s_mean"] for r in local.values() for _ in range(r["jobs"])], dtype=float)
    t, f = np.polyfit(sizes, means, 1) if len(set(sizes)) > 1 else (means.mean() / sizes.mean(), 0.0)
    o = float(np.median(overheads)) if overheads else 0.0
    s_min = math.ceil(19 * (f + o) / t)
    lines = [f"shard job: d(S) = {f:.2f} s + S * {t:.3f} s ({SHARD_THREADS} threads); SLURM overhead per job "
             f"o = {o:.2f} s "
             f"(median of {len(overheads)} cases)",
             f"overhead under 5 % for S >= 19 (f + o) / t = {s_min} seeds per shard"]  # fmt: skip
    for n in (10**4, 10**5):
        for nodes, cores in ((1, 32), (10, 32), (50, 32)):
            shard = max(s_min, 1)
            waves = math.ceil(n / shard / (nodes * cores // SHARD_THREADS))
            total = waves * (f + o + shard * t)
            lines.append(f"N = {n:>6d} on {nodes:2d} nodes x {cores} cores, S = {shard}: {total / 60:8.1f} min")
    return lines


def figure(rows: list[dict], path: Path) -> None:
    plt.style.use(str(ROOT / "matplotlibrc"))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8.0, 3.2))
    for executor, marker in (("local", "o"), ("slurm", "s")):
        for per_shard in sorted({r["seeds_per_shard"] for r in rows}):
            pts = sorted((r["seeds"], r["seeds_per_s"]) for r in rows
                         if r["executor"] == executor and r["seeds_per_shard"] == per_shard)  # fmt: skip
            if pts:
                ax1.plot(*zip(*pts, strict=True), marker=marker, label=f"{executor}, S = {per_shard}")
    ax1.set(xscale="log", xlabel="seeds N", ylabel="seeds per second", title="throughput (2 cores)")
    ax1.legend(fontsize="small")
    slurm = [r for r in rows if r["executor"] == "slurm" and not math.isnan(r["overhead_per_job_s"])]
    ax2.plot([r["jobs"] for r in slurm], [r["overhead_per_job_s"] for r in slurm], "s")
    ax2.set(xscale="log", xlabel="shard jobs", ylabel="scheduler overhead per job [s]", title="SLURM overhead")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, metadata={"Software": None})
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--upstream", help="a finished full replication to build on (default: run one)")
    ap.add_argument("--seeds", default="20,100,500")
    ap.add_argument("--shards", default="1,5,20", help="seeds per shard")
    ap.add_argument("--out", default=str(ROOT / "results"), help="folder for tables/scaling.csv, figures/")
    args = ap.parse_args(argv)
    seeds = [int(v) for v in args.seeds.split(",")]
    shards = [int(v) for v in args.shards.split(",")]
    upstream = upstream_run(args.upstream)
    scratch = Path(tempfile.mkdtemp(prefix="mrcascade-scaling-cases-"))
    cases = [(n, s) for n in seeds for s in shards if s <= n and n // s <= 100]
    rows = [one_case(upstream, scratch, "local", n, s) for n, s in cases]
    try:
        with LocalSlurm():
            rows += [one_case(upstream, scratch, "slurm", n, s) for n, s in cases]
    except SlurmUnavailable as e:
        print(f"no local SLURM ({e}): local cases only", flush=True)
    lines = fit_and_project(rows)
    out = Path(args.out)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    with open(out / "tables" / "scaling.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    figure(rows, out / "figures" / "scaling.png")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
