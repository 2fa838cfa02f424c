"""Measured threads, runtime and memory of every rule, beside what the rules declare.

Runs the DAG from an empty ``results/`` in a fresh temporary folder (as ``pipeline_stages.py`` does), or
reads a finished run with ``--workdir DIR --no-run``, and prints one row per rule: its jobs, its declared
threads and the CPU time per wall second of its busiest job, the wall time and peak resident memory of its
largest job, the declared ``runtime`` and ``mem_mb``, and the values those measurements ask for
(``mrcascade.rule_resources.proposed``: 3x the wall time, at least 5 min; 1.5x the peak plus 500 MB for the
job's Snakemake, rounded up to 100 MB).  Every job's script logs its own use at exit, so any run's ``logs/``
can be read.  Exits 1, naming them, when a job used more than its rule declares.

Usage::

    python benchmarks/rule_resources.py [--configfile PATH] [--cores N] [--workdir DIR [--no-run]]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from pipeline_stages import ROOT, run

from mrcascade.rule_resources import JOB_OVERHEAD_MB, job_uses, shortfalls, table


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return format(value, spec)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configfile", help="config overriding config/config.yaml")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--workdir", help="work folder (default: a new temporary folder)")
    ap.add_argument("--no-run", action="store_true", help="only read the finished run in --workdir")
    args = ap.parse_args(argv)
    if args.no_run and not args.workdir:
        sys.exit("--no-run reads a finished run: give its --workdir")
    if args.workdir:
        workdir = Path(args.workdir).resolve()
    else:
        workdir = Path(tempfile.mkdtemp(prefix="mrcascade-resources-")) / "work"
        workdir.mkdir(parents=True)
        for name in ("config", "resources", "matplotlibrc", "ERRATA.md"):
            (workdir / name).symlink_to(ROOT / name)
    if not args.no_run:
        wall = run(workdir, args.configfile, args.cores)
        print(f"full run: {wall:.1f} s on {args.cores} cores in {workdir}")
    jobs = job_uses(workdir)
    print(f"{'rule':28s} {'jobs':>4s} {'thr':>3s} {'cpu/wall':>8s} {'wall_s':>7s} {'runtime':>7s} {'->':>3s} "
          f"{'rss_mb':>7s} {'mem_mb':>6s} {'->':>5s}")  # fmt: skip
    for r in table(jobs):
        cells = [f"{r['rule']:28s}", f"{r['jobs']:4d}", f"{r['threads']:3d}", _fmt(r["cpu_per_wall"], "8.2f"),
                 _fmt(r["wall_s"], "7.1f"), _fmt(r["runtime_min"], "7g"), _fmt(r["proposed_runtime_min"], "3d"),
                 _fmt(r["max_rss_mb"], "7.0f"), _fmt(r["mem_mb"], "6g"), _fmt(r["proposed_mem_mb"], "5d")]  # fmt: skip
        print(" ".join(cells))
    short = shortfalls(jobs)
    for line in short:
        print(f"SHORT: {line}")
    print(f"{len(jobs)} jobs; memory compared with {JOB_OVERHEAD_MB} MB added for the job's Snakemake")
    return 1 if short else 0


if __name__ == "__main__":
    sys.exit(main())
