from mrcascade.pipeline import five_frequency_study
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
five_frequency_study(
    snakemake.input.forward,
    snakemake.input.inverse,
    snakemake.input.linear,
    snakemake.params.control,
    snakemake.params.simulation,
    snakemake.params.model_sample_time_s,
    snakemake.output.table,
    snakemake.output.table_md,
    snakemake.output.series,
)
