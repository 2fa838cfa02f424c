from mrcascade.stages.report import replication_summary
from mrcascade.workflow_support import run_rule

run_rule(snakemake, replication_summary)
