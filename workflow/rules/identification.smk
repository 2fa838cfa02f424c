# Stage 2: the Hammerstein model (Sections 2.2-3.1). So far: the forward static network.


rule train_forward_model:
    input:
        data=identification_data,
    output:
        model="results/models/forward.npz",
        sidecar="results/models/forward.json",
        errors=report(
            "results/tables/forward_model.csv", caption="../report/forward_model.rst", category="Identification"
        ),
        errors_md="results/tables/forward_model.md",
        by_test="results/tables/forward_model_by_test.csv",
    log:
        "logs/identification/train_forward_model.log",
    params:
        identification=config["identification"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=20,
    script:
        "../scripts/train_forward_model.py"
