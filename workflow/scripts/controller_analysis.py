from mrcascade.pipeline import controller_analysis
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
controller_analysis(
    snakemake.input.linear,
    snakemake.params.gains,
    snakemake.params.law,
    snakemake.params.rate_study,
    snakemake.output.poles,
    snakemake.output.poles_md,
    snakemake.output.rate,
    snakemake.output.rate_md,
)
