import pandas as pd

from mrcascade.figures_seeds import passive_sweep
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
passive_sweep(pd.read_csv(snakemake.input[0]), [snakemake.output.pdf, snakemake.output.png])
