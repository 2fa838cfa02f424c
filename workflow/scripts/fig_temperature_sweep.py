import pandas as pd

from mrcascade.figures import temperature_sweep
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
temperature_sweep(pd.read_csv(snakemake.input[0]), paths)
