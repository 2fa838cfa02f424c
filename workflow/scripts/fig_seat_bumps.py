import pandas as pd

from mrcascade.figures import seat_bumps
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
seat_bumps(
    pd.read_parquet(snakemake.input[0]),
    snakemake.params.road,
    snakemake.params.condition,
    snakemake.params.title,
    paths,
)
