import pandas as pd

from mrcascade.figures import fig06
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
fig06(
    pd.read_parquet(snakemake.input.ablation),
    pd.read_parquet(snakemake.input.forward),
    snakemake.params.frequency_Hz,
    snakemake.params.current_A,
    paths,
)
