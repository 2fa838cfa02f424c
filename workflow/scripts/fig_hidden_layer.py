import pandas as pd

from mrcascade.figures import hidden_layer_study
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
hidden_layer_study(pd.read_csv(snakemake.input[0]), paths)
