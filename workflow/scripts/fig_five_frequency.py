import pandas as pd

from mrcascade.figures import five_frequency
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.pdf, snakemake.output.png]
five_frequency(pd.read_csv(snakemake.input[0]), paths)
