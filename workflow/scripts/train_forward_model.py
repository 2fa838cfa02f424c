from mrcascade.pipeline import train_forward_model
from mrcascade.workflow_support import log_to

log_to(snakemake.log[0])
train_forward_model(
    snakemake.input.data,
    snakemake.params.identification,
    snakemake.output.model,
    snakemake.output.errors,
    snakemake.output.by_test,
    snakemake.output.predictions,
    snakemake.output.ablation,
    snakemake.output.ablation_md,
    snakemake.output.ablation_predictions,
)
