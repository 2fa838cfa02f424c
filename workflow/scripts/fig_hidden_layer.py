from mrcascade.pipeline import fig_hidden_layer
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig_hidden_layer(snakemake.input[0], [snakemake.output.pdf, snakemake.output.png])
