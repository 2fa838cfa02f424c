from mrcascade.pipeline import fig_seat_bumps
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig_seat_bumps(
    snakemake.input[0],
    snakemake.params.road,
    snakemake.params.condition,
    snakemake.params.title,
    [snakemake.output.pdf, snakemake.output.png],
)
