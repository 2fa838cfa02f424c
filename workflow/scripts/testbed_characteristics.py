from mrcascade.pipeline import testbed_characteristics
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
testbed_characteristics(
    snakemake.input.testbed,
    snakemake.input.hot_state,
    snakemake.input.room,
    snakemake.input.reference,
    snakemake.params.characteristics,
    snakemake.output.csv,
    snakemake.output.md,
)
