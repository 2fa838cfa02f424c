from mrcascade.pipeline import fig05
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig05(
    snakemake.input[0],
    snakemake.params.frequency_Hz,
    snakemake.params.currents_A,
    [snakemake.output.pdf, snakemake.output.png],
)
