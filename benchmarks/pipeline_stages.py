"""Wall time of the whole replication and of every stage.

Runs the DAG from an empty ``results/`` in a work folder (by default a fresh
temporary one holding links to the repository's config, resources and
matplotlibrc, as the workflow tests do), then runs ``snakemake`` once more with
everything up to date, and prints

(a) the wall time of the full run and of the up-to-date run;
(b) per stage (the rules file a rule is defined in): number of jobs, the summed
    job time (the cores a stage keeps busy, in seconds) and the stage's span
    (first job start to last job end, stages overlap);
(c) the ten longest jobs.

Job times come from Snakemake's own metadata (``.snakemake/metadata``).

Usage::

    python benchmarks/pipeline_stages.py [--configfile PATH] [--workdir DIR] [--cores N] [--repeat K]

``--workdir .`` runs in the repository itself (its ``results/`` must be empty
or absent; nothing is deleted).  ``--repeat K`` runs the full replication K
times, each in a fresh temporary folder, prints (a)-(c) for each and then the
minimum, median and maximum wall time of the K full runs.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"


def rule_stages() -> dict[str, str]:
    """Rule name -> stage (the rules file that defines it, without ``.smk``)."""
    stages = {}
    for smk in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        for name in re.findall(r"^rule (\w+):", smk.read_text(), flags=re.M):
            stages[name] = smk.stem
    return stages


def job_times(workdir: Path) -> list[tuple[str, float, float]]:
    """(rule, start, end) of every job of the last run in ``workdir`` [s since the epoch].

    Snakemake keeps one metadata record per output file; the outputs of one job share its
    ``job_hash``; the job started with its first output record and ended with its last.
    """
    jobs: dict[tuple[str, int], list[float]] = {}
    for f in (workdir / ".snakemake" / "metadata").iterdir():
        try:
            meta = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        if meta.get("starttime") and meta.get("endtime"):
            key = (meta["rule"], meta.get("job_hash", f.name))
            start, end = float(meta["starttime"]), float(meta["endtime"])
            old = jobs.get(key, [start, end])
            jobs[key] = [min(old[0], start), max(old[1], end)]
    return sorted(((rule, se[0], se[1]) for (rule, _), se in jobs.items()), key=lambda j: j[1])


def run(workdir: Path, configfile: str | None, cores: int) -> float:
    cmd = [str(SNAKEMAKE), "--snakefile", str(ROOT / "Snakefile"), "--directory", str(workdir),
           "--profile", str(ROOT / "profiles" / "default"), "--cores", str(cores)]  # fmt: skip
    if configfile:
        cmd += ["--configfile", str(Path(configfile).resolve())]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"snakemake failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configfile", help="config overriding config/config.yaml (e.g. .test/config.yaml)")
    ap.add_argument("--workdir", help="work folder (default: a new temporary folder)")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1, help="full runs, each in a fresh temporary folder")
    args = ap.parse_args(argv)
    if args.repeat > 1:
        if args.workdir:
            sys.exit("--repeat runs each replication in a fresh temporary folder: drop --workdir")
        walls = [one_run(None, args.configfile, args.cores) for _ in range(args.repeat)]
        print(f"full runs from an empty results/ ({args.repeat}): min {min(walls):.1f} s, median "
              f"{statistics.median(walls):.1f} s, max {max(walls):.1f} s "
              f"({min(walls) / 60:.1f} / {statistics.median(walls) / 60:.1f} / {max(walls) / 60:.1f} min)")  # fmt: skip
        return 0
    one_run(args.workdir, args.configfile, args.cores)
    return 0


def one_run(workdir_arg: str | None, configfile: str | None, cores: int) -> float:
    """One full run and one up-to-date run, with the report (a)-(c); returns the full run's wall time [s]."""
    if workdir_arg:
        workdir = Path(workdir_arg).resolve()
    else:
        workdir = Path(tempfile.mkdtemp(prefix="mrcascade-bench-")) / "work"
        workdir.mkdir(parents=True)
        for name in ("config", "resources", "matplotlibrc", "ERRATA.md"):
            (workdir / name).symlink_to(ROOT / name)
    if (workdir / "results").exists() and any(p.is_file() and p.name != "README.md"
                                              for p in (workdir / "results").rglob("*")):  # fmt: skip
        sys.exit(f"{workdir / 'results'} is not empty: the benchmark times a run from scratch")

    full = run(workdir, configfile, cores)
    noop = run(workdir, configfile, cores)
    stages = rule_stages()
    jobs = job_times(workdir)
    t_first = min(j[1] for j in jobs)

    print(f"work folder: {workdir}")
    print(f"config: config/config.yaml{' + ' + configfile if configfile else ''}, {cores} cores")
    print(f"full run from an empty results/: {full:8.1f} s ({full / 60:.1f} min), {len(jobs)} jobs")
    print(f"up-to-date run:                  {noop:8.1f} s")
    print()
    per_stage: dict[str, list[tuple[str, float, float]]] = defaultdict(list)
    for rule, start, end in jobs:
        per_stage[stages.get(rule, "?")].append((rule, start, end))
    print(f"{'stage':16s} {'jobs':>5s} {'job time [s]':>13s} {'span [s]':>9s} {'from [s]':>9s} {'to [s]':>8s}")
    for stage, items in sorted(per_stage.items(), key=lambda kv: min(j[1] for j in kv[1])):
        busy = sum(e - s for _, s, e in items)
        first, last = min(s for _, s, _ in items), max(e for _, _, e in items)
        print(f"{stage:16s} {len(items):5d} {busy:13.1f} {last - first:9.1f} {first - t_first:9.1f} "
              f"{last - t_first:8.1f}")  # fmt: skip
    total = sum(e - s for _, s, e in jobs)
    print(f"{'all':16s} {len(jobs):5d} {total:13.1f}")
    print()
    print("longest jobs:")
    for rule, start, end in sorted(jobs, key=lambda j: j[1] - j[2])[:10]:
        print(f"  {rule:32s} {end - start:7.1f} s  (start {start - t_first:7.1f} s)")
    print(flush=True)
    return full


if __name__ == "__main__":
    sys.exit(main())
