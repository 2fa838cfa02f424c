from mrcascade.pipeline import seat_experiments
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
out = snakemake.output
seat_experiments(
    snakemake.input.testbed,
    snakemake.input.hot_state,
    snakemake.input.forward,
    snakemake.input.inverse,
    snakemake.input.linear,
    snakemake.input.reference,
    snakemake.params.control,
    snakemake.params.seat,
    snakemake.params.simulation,
    snakemake.params.model_sample_time_s,
    snakemake.params.seed,
    [out.table3, out.table3_md, out.table4, out.table4_md, out.table5, out.table5_md, out.table6, out.table6_md],
    out.comfort,
    out.comfort_md,
    out.claims,
    out.claims_md,
    out.series,
)
