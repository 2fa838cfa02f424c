import pandas as pd

from mrcascade.figures import calibration_fit
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
paths = [snakemake.output.png, snakemake.output.pdf]  # the order of the earlier runs
calibration_fit(pd.read_parquet(snakemake.input.fit), pd.read_csv(snakemake.input.table), paths)
