# SLURM profile (snakemake-executor-plugin-slurm, pinned in envs/): every job of the DAG is an sbatch job
# asking for its rule's threads, mem_mb and runtime (measured, see benchmarks/rule_resources.py).  Run it
# from a login node of the cluster, in a clone on a file system the compute nodes share:
#
#   python3 workflow/run.py replicate --workflow-profile profiles/slurm
#
# (--workflow-profile, not --profile: it replaces profiles/default, whose `cores: 2` would otherwise win.)
executor: slurm
jobs: 100                   # jobs queued or running at once
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
latency-wait: 60            # a shared file system may show a job's outputs to the login node late

# The two user settings.  Empty: sbatch gets no -A / -p, so SLURM's defaults apply (the plugin tries to
# guess the account from your recent jobs).  List yours with `sacctmgr show assoc user=$USER format=account`
# and `sinfo -s`.  On the command line, `--default-resources slurm_account=ACCOUNT slurm_partition=PARTITION`
# replaces this mapping (every rule declares its own threads, mem_mb and runtime).
default-resources:
  slurm_account: ""
  slurm_partition: ""

# Status checks.  squeue works on a cluster without an accounting database (where sacct, the plugin's
# default, fails and Snakemake would wait for ever) as well as on one with it; it sees a finished job for
# MinJobAge seconds (`scontrol show config | grep MinJobAge`, SLURM's default 300), which must be at least 3x
# the first check's delay.  Where it is shorter and sacct is present the plugin switches to sacct by itself.
# The delay grows by 10 s after every check that finds no job finished (up to 180 s) and falls back to this
# value when one has finished: the polling, not the jobs, sets the pace of short jobs.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 20
