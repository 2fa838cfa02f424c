from mrcascade.pipeline import validate_measured
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
validate_measured(
    snakemake.input.testbed,
    list(snakemake.input.files),
    list(snakemake.input.calibration_files),
    snakemake.output.csv,
    snakemake.output.md,
    snakemake.input.forward,
    snakemake.input.linear,
    snakemake.params.sample_time_s,
)
