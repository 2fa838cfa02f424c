from mrcascade.pipeline import claims
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
claims(
    snakemake.input.spec,
    list(snakemake.input.tables),
    snakemake.input.seat,
    snakemake.output.table,
    snakemake.output.table_md,
)
