from mrcascade.pipeline import hidden_layer_study
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
hidden_layer_study(list(snakemake.input), snakemake.output.csv, snakemake.output.md)
