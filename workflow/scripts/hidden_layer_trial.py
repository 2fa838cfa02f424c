from mrcascade.pipeline import hidden_layer_trial
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
hidden_layer_trial(
    snakemake.input.data,
    snakemake.params.identification,
    snakemake.params.free_run,
    snakemake.params.decimate,
    int(snakemake.wildcards.q),
    snakemake.output[0],
)
