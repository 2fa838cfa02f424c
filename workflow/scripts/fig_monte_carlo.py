import pandas as pd

from mrcascade.figures_seeds import monte_carlo
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
monte_carlo(pd.read_csv(snakemake.input[0]), [snakemake.output.pdf, snakemake.output.png])
