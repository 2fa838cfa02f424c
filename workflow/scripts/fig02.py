from mrcascade.data import read_parquet
from mrcascade.figures import fig02
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
fig02(read_parquet(snakemake.input[0]), snakemake.params.frequency_Hz, snakemake.params.currents_A, paths)
