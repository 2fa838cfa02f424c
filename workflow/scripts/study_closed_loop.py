from mrcascade.stages.identification_study import study_closed_loop
from mrcascade.workflow_support import run_rule

run_rule(snakemake, study_closed_loop)
