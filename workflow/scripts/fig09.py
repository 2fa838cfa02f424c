from mrcascade.pipeline import fig09
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
fig09(snakemake.input[0], snakemake.params.test_id, [snakemake.output.pdf, snakemake.output.png])
