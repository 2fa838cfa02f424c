# Stage 2: the Hammerstein model (Sections 2.2-3.1): forward static network, its hidden-layer study and
# 3-input ablation, the linear block, the composed model's validation, the inverse network.


rule train_forward_model:
    input:
        data=identification_data,
    output:
        model="results/models/forward.npz",
        sidecar="results/models/forward.json",
        errors="results/identification/forward_errors.csv",
        by_test=report(
            "results/tables/forward_model_by_test.csv", caption="../report/forward_model_by_test.rst",
            category="Identification",
        ),
        predictions="results/identification/forward_predictions.parquet",
        ablation=report(
            "results/tables/forward_ablation.csv", caption="../report/forward_ablation.rst", category="Identification"
        ),
        ablation_predictions="results/identification/ablation_predictions.parquet",
    log:
        "logs/identification/train_forward_model.log",
    params:
        identification=FORWARD_SETTINGS,
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the studies and figures fill the other core
    threads: 1
    resources:
        mem_mb=2100,
        runtime=6,
    script:
        "../scripts/train_forward_model.py"


rule train_forward_withheld:
    input:
        data=identification_data,
    output:
        "results/identification/forward_withheld_errors.csv",
    log:
        "logs/identification/train_forward_withheld.log",
    params:
        identification=FORWARD_SETTINGS,
        frequency_Hz=WITHHELD_FREQUENCY_HZ,
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=2100,
        runtime=5,
    script:
        "../scripts/train_forward_withheld.py"


rule forward_model_table:
    input:
        errors="results/identification/forward_errors.csv",
        withheld="results/identification/forward_withheld_errors.csv",
    output:
        csv=report("results/tables/forward_model.csv", caption="../report/forward_model.rst", category="Identification"),
    log:
        "logs/identification/forward_model_table.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/forward_model_table.py"


rule fig05:
    input:
        "results/identification/forward_predictions.parquet",
        style="matplotlibrc",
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
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig05.py"



rule hidden_layer_trial:
    input:
        data=identification_data,
    output:
        "results/identification/hidden_layer/q{q}.csv",
    log:
        "logs/identification/hidden_layer/q{q}.log",
    params:
        identification=FORWARD_SETTINGS,
        free_run=config["identification"]["hidden_study"]["free_run"],
        decimate=config["identification"]["hidden_study"]["decimate"],
        n_hidden=lambda wildcards: int(wildcards.q),
    wildcard_constraints:
        q=r"\d+",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1900,
        runtime=5,
    script:
        "../scripts/hidden_layer_trial.py"


rule hidden_layer_study:
    input:
        expand("results/identification/hidden_layer/q{q}.csv", q=HIDDEN_SIZES),
    output:
        csv=report(
            "results/tables/hidden_layer_study.csv", caption="../report/hidden_layer_study.rst", category="Identification"
        ),
    log:
        "logs/identification/hidden_layer_study.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/hidden_layer_study.py"


rule hidden_layer_trial_seeded:
    input:
        data=identification_data,
    output:
        "results/identification/hidden_layer/seed{seed}/q{q}.csv",
    log:
        "logs/identification/hidden_layer/seed{seed}/q{q}.log",
    params:
        identification=FORWARD_SETTINGS,
        free_run=config["identification"]["hidden_study"]["free_run"],
        decimate=config["identification"]["hidden_study"]["decimate"],
        n_hidden=lambda wildcards: int(wildcards.q),
        weight_seed=lambda wildcards: int(wildcards.seed),
    wildcard_constraints:
        q=r"\d+",
        seed=r"\d+",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:  # as hidden_layer_trial, whose script it runs (measured there)
        mem_mb=1900,
        runtime=5,
    script:
        "../scripts/hidden_layer_trial.py"


# Not in the default targets (about 4 CPU minutes per seed): snakemake results/tables/hidden_layer_seeds.csv
rule hidden_layer_seeds:
    input:
        expand(
            "results/identification/hidden_layer/seed{seed}/q{q}.csv",
            seed=config["identification"]["hidden_study"]["seeds"],
            q=HIDDEN_SIZES,
        ),
    output:
        csv=report(
            "results/tables/hidden_layer_seeds.csv", caption="../report/hidden_layer_seeds.rst", category="Identification"
        ),
    log:
        "logs/identification/hidden_layer_seeds.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:  # as hidden_layer_study, the same gather (measured there)
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/hidden_layer_seeds.py"


rule fig_hidden_layer:
    input:
        "results/tables/hidden_layer_study.csv",
        style="matplotlibrc",
    output:
        pdf="results/figures/hidden_layer_study.pdf",
        png=report(
            "results/figures/hidden_layer_study.png", caption="../report/fig_hidden_layer.rst", category="Figures"
        ),
    log:
        "logs/figures/hidden_layer_study.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig_hidden_layer.py"


rule fig06:
    input:
        ablation="results/identification/ablation_predictions.parquet",
        forward="results/identification/forward_predictions.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig06.pdf",
        png=report("paper_figs/fig06.png", caption="../report/fig06.rst", category="Figures"),
    log:
        "logs/figures/fig06.log",
    params:
        frequency_Hz=config["figures"]["fig06_frequency_Hz"],
        current_A=config["figures"]["fig06_current_A"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig06.py"


rule identify_linear_block:
    input:
        data=identification_data,
        testbed="results/testbed/calibrated_testbed.json",
        reference="resources/reference_values.csv",
    output:
        model="results/models/linear_block.json",
        csv=report("results/tables/linear_block.csv", caption="../report/linear_block.rst", category="Identification"),
        orders_csv=report(
            "results/tables/linear_block_orders.csv", caption="../report/linear_block_orders.rst",
            category="Identification",
        ),
    log:
        "logs/identification/identify_linear_block.log",
    params:
        linear_block=config["identification"]["linear_block"],
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the studies and figures fill the other core
    threads: 1
    resources:
        mem_mb=1700,
        runtime=5,
    script:
        "../scripts/identify_linear_block.py"


rule hammerstein_validation:
    input:
        data=identification_data,
        forward="results/models/forward.npz",
        linear="results/models/linear_block.json",
        reference="resources/reference_values.csv",
    output:
        csv=report(
            "results/tables/hammerstein_validation.csv",
            caption="../report/hammerstein_validation.rst",
            category="Identification",
        ),
        predictions="results/identification/hammerstein_predictions.parquet",
    log:
        "logs/identification/hammerstein_validation.log",
    params:
        identification=subset(config["identification"], "decimate", "validation"),
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1700,
        runtime=5,
    script:
        "../scripts/hammerstein_validation.py"


rule fig07:
    input:
        "results/identification/hammerstein_predictions.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig07.pdf",
        png=report("paper_figs/fig07.png", caption="../report/fig07.rst", category="Figures"),
    log:
        "logs/figures/fig07.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig07.py"


rule record_identification:
    input:
        "results/identification/{name}_predictions.parquet",
    output:
        "results/recordings/identification_{name}.rrd",
    log:
        "logs/recordings/identification_{name}.log",
    params:
        views=config["recordings"]["identification_views"],
        units=config["recordings"]["units"],
        conditions=config["recordings"]["conditions"],
    wildcard_constraints:
        name="forward|ablation|hammerstein|inverse",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    script:
        "../scripts/record_identification.py"


rule train_measured_forward:
    input:
        files=CALIBRATION_FILES,
    output:
        model="results/models/measured_forward.npz",
        sidecar="results/models/measured_forward.json",
        errors=report(
            "results/tables/measured_forward_model.csv",
            caption="../report/measured_forward_model.rst",
            category="Identification",
        ),
    log:
        "logs/identification/train_measured_forward.log",
    params:
        identification=MEASURED_FORWARD_SETTINGS,
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1700,
        runtime=5,
    script:
        "../scripts/train_measured_forward.py"


rule train_inverse_model:
    input:
        data=identification_data,
        forward="results/models/forward.npz",
    output:
        model="results/models/inverse.npz",
        sidecar="results/models/inverse.json",
        errors=report("results/tables/inverse_model.csv", caption="../report/inverse_model.rst", category="Identification"),
        tracking=report(
            "results/tables/inverse_tracking.csv", caption="../report/inverse_tracking.rst", category="Identification"
        ),
        predictions="results/identification/inverse_predictions.parquet",
    log:
        "logs/identification/train_inverse_model.log",
    params:
        identification=subset(
            config["identification"], "decimate", "train_fraction", "validation_fraction", "split_blocks", "inverse"
        ),
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the studies and figures fill the other core
    threads: 1
    resources:
        mem_mb=2200,
        runtime=8,
    script:
        "../scripts/train_inverse_model.py"


rule fig09:
    input:
        "results/identification/inverse_predictions.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig09.pdf",
        png=report("paper_figs/fig09.png", caption="../report/fig09.rst", category="Figures"),
    log:
        "logs/figures/fig09.log",
    params:
        test_id=config["figures"]["fig09_test"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig09.py"
