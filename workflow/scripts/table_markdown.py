from mrcascade.stages.report import table_markdown
from mrcascade.workflow_support import run_rule

run_rule(snakemake, table_markdown)
