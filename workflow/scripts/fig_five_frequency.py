from mrcascade.pipeline import fig_five_frequency
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig_five_frequency(snakemake.input[0], [snakemake.output.pdf, snakemake.output.png])
