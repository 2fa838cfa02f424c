import pandas as pd

from mrcascade.figures import fig07
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
fig07(pd.read_parquet(snakemake.input[0]), paths)
