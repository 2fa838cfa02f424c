from mrcascade.pipeline import calibration_fit_figure
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
calibration_fit_figure(snakemake.input.fit, snakemake.input.table, [snakemake.output.png, snakemake.output.pdf])
