from mrcascade.pipeline import record_predictions
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
record_predictions(snakemake.input[0], snakemake.params.views, snakemake.output[0])
