from mrcascade.stages.identification import train_forward_withheld
from mrcascade.workflow_support import run_rule

run_rule(snakemake, train_forward_withheld)
