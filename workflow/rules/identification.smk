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
        predictions="results/identification/forward_predictions.parquet",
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


rule fig05:
    input:
        "results/identification/forward_predictions.parquet",
    output:
        pdf="paper_figs/fig05.pdf",
        png=report("paper_figs/fig05.png", caption="../report/fig05.rst", category="Figures"),
    log:
        "logs/figures/fig05.log",
    params:
        frequency_Hz=config["figures"]["fig05_frequency_Hz"],
        currents_A=config["figures"]["fig05_currents_A"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/fig05.py"

