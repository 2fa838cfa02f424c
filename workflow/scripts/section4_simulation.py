from mrcascade.pipeline import section4_simulation
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
section4_simulation(
    snakemake.input.forward,
    snakemake.input.inverse,
    snakemake.input.linear,
    snakemake.input.reference,
    snakemake.params.control,
    snakemake.params.simulation,
    snakemake.params.model_sample_time_s,
    snakemake.params.seed,
    snakemake.output.table2,
    snakemake.output.table2_md,
    snakemake.output.motion,
    snakemake.output.motion_md,
    snakemake.output.variants,
    snakemake.output.variants_md,
    snakemake.output.series,
)
