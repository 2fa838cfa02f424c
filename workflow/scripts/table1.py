from mrcascade.pipeline import table1
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
table1(
    snakemake.input.data,
    snakemake.input.reference,
    snakemake.params.ramp_cycles,
    snakemake.output.csv,
    snakemake.output.md,
)
