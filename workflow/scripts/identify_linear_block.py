from mrcascade.pipeline import identify_linear_block
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
identify_linear_block(
    snakemake.input.data,
    snakemake.input.testbed,
    snakemake.input.reference,
    snakemake.params.linear_block,
    snakemake.output.model,
    snakemake.output.csv,
    snakemake.output.md,
    snakemake.output.orders_csv,
    snakemake.output.orders_md,
)
