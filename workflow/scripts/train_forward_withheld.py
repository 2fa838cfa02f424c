from mrcascade.pipeline import train_forward_withheld
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
train_forward_withheld(
    snakemake.input.data, snakemake.params.identification, snakemake.params.frequency_Hz, snakemake.output[0]
)
