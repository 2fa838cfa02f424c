from mrcascade.pipeline import validate_measured
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
validate_measured(
    snakemake.input.testbed,
    list(snakemake.input.files),
    snakemake.params.calibration_files,
    snakemake.output.csv,
    snakemake.output.md,
)
