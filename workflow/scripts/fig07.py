from mrcascade.pipeline import fig07
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig07(snakemake.input[0], [snakemake.output.pdf, snakemake.output.png])
