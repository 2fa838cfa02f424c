from mrcascade.pipeline import paper_comparison
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paper_comparison(
    snakemake.input.reference,
    snakemake.input.map,
    list(snakemake.input.tables),
    snakemake.output.table,
    snakemake.output.table_md,
)
