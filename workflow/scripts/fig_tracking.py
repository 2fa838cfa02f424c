import pandas as pd

from mrcascade.figures import tracking
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
tracking(pd.read_parquet(snakemake.input[0]), snakemake.params.signal, snakemake.params.title, paths)
