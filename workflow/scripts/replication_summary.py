from mrcascade.report import write_replication_summary
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
write_replication_summary(
    snakemake.input.comparison,
    snakemake.input.claims,
    snakemake.input.errata,
    list(snakemake.input.figures),
    snakemake.output[0],
)
