from mrcascade.pipeline import calibrate_testbed
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
calibrate_testbed(
    list(snakemake.input),
    snakemake.params.testbed,
    snakemake.params.calibration,
    snakemake.output.testbed,
    snakemake.output.table,
    snakemake.output.md,
    snakemake.output.fit,
)
