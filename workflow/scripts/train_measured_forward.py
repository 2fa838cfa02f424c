from mrcascade.stages.identification import train_measured_forward
from mrcascade.workflow_support import run_rule

run_rule(snakemake, train_measured_forward)
