from mrcascade.pipeline import fig_temperature_sweep
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig_temperature_sweep(snakemake.input[0], [snakemake.output.pdf, snakemake.output.png])
