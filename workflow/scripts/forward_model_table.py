from mrcascade.pipeline import forward_model_table
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
forward_model_table(
    snakemake.input.errors,
    snakemake.input.withheld,
    snakemake.params.identification,
    snakemake.params.frequency_Hz,
    snakemake.output.csv,
    snakemake.output.md,
)
