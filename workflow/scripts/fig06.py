from mrcascade.pipeline import fig06
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig06(
    snakemake.input.ablation,
    snakemake.input.forward,
    snakemake.params.frequency_Hz,
    snakemake.params.current_A,
    [snakemake.output.pdf, snakemake.output.png],
)
