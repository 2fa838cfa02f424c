from mrcascade.pipeline import record_simulation
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
record_simulation(snakemake.input[0], snakemake.params.views, snakemake.params.sample_time_s, snakemake.output[0])
