from mrcascade.pipeline import seat_temperature_sweep
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
seat_temperature_sweep(
    snakemake.input.testbed,
    snakemake.input.hot_state,
    snakemake.input.forward,
    snakemake.input.inverse,
    snakemake.input.linear,
    snakemake.params.control,
    snakemake.params.seat,
    snakemake.params.simulation,
    snakemake.params.model_sample_time_s,
    snakemake.params.seed,
    snakemake.output.table,
    snakemake.output.table_md,
)
