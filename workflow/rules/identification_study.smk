# The identification study (ours, not the paper's; ERRATA.md E40-E42): an informative protocol, the paper's networks
# trained on it, both models open and closed loop (identification_study.csv), and model structures beside the
# 4-12-1 network on the testbed and on the measured damper (model_structures.csv). Not in the default DAG.

STUDY = config["identification_study"]
STRUCTURE_FAMILIES = ["paper", "paper_study", "narx", "latent", "gru"]
STUDY_TABLES = ["identification_study", "model_structures", "measured_validation_structures", "measured_learning_curve"]
STUDY_DATA = {"room": "results/data/room.parquet", "informative": "results/data/informative.parquet"}
STUDY_MODELS = {
    "paper": {"forward": "results/models/forward.npz", "inverse": "results/models/inverse.npz"},
    "informative": {"forward": "results/models/forward_informative.npz", "inverse": "results/models/inverse_informative.npz"},
}
INVERSE_SETTINGS = subset(
    config["identification"], "decimate", "train_fraction", "validation_fraction", "split_blocks", "inverse"
)


CLOSED_LOOP_COMMON = {  # what both closed loops read beside the models of one protocol
    "linear": "results/models/linear_block.json", "testbed": "results/testbed/calibrated_testbed.json",
    "hot_state": "results/testbed/hot_state.json", "reference": "resources/reference_values.csv",
}


rule generate_informative_data:
    input:
        testbed="results/testbed/calibrated_testbed.json",
    output:
        "results/data/informative.parquet",
    log:
        "logs/study/generate_informative_data.log",
    params:
        protocol=STUDY["protocol"],
        seed=config["seed"],
    conda:
        "../../envs/environment.yaml"
    threads: 2
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/generate_informative_data.py"


rule train_informative_forward:
    input:
        **STUDY_DATA,
    output:
        model="results/models/forward_informative.npz",
        sidecar="results/models/forward_informative.json",
        errors="results/identification/study/forward_informative_errors.csv",
    log:
        "logs/study/train_informative_forward.log",
    params:
        identification=FORWARD_SETTINGS,
        training_kinds=STUDY["training_kinds"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    script:
        "../scripts/train_informative_forward.py"


rule train_informative_withheld:
    input:
        **STUDY_DATA,
    output:
        "results/identification/study/forward_informative_withheld_errors.csv",
    log:
        "logs/study/train_informative_withheld.log",
    params:
        identification=FORWARD_SETTINGS,
        training_kinds=STUDY["training_kinds"],
        frequency_Hz=WITHHELD_FREQUENCY_HZ,
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    script:
        "../scripts/train_informative_withheld.py"


rule train_informative_inverse:
    input:
        **STUDY_DATA,
        forward="results/models/forward_informative.npz",
    output:
        model="results/models/inverse_informative.npz",
        sidecar="results/models/inverse_informative.json",
        errors="results/identification/study/inverse_informative_errors.csv",
    log:
        "logs/study/train_informative_inverse.log",
    params:
        identification=INVERSE_SETTINGS,
        training_kinds=STUDY["training_kinds"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    script:
        "../scripts/train_informative_inverse.py"


rule study_closed_loop:
    input:
        unpack(lambda wildcards: {**STUDY_MODELS[wildcards.model], **CLOSED_LOOP_COMMON}),
    output:
        "results/identification/study/closed_loop_{model}.csv",
    log:
        "logs/study/closed_loop_{model}.log",
    params:
        model=lambda wildcards: wildcards.model,
        control=CONTROL_SETTINGS,
        simulation=SECTION4_SETTINGS,
        seat_simulation=SEAT_SIMULATION_SETTINGS,
        seat=SEAT_SETTINGS,
        model_sample_time_s=MODEL_SAMPLE_TIME_S,
        seed=config["seed"],
    wildcard_constraints:
        model="|".join(STUDY_MODELS),
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    script:
        "../scripts/study_closed_loop.py"


rule identification_study:
    input:
        **STUDY_DATA,
        paper_forward="results/models/forward.npz",
        informative_forward="results/models/forward_informative.npz",
        paper_withheld="results/identification/forward_withheld_errors.csv",
        informative_withheld="results/identification/study/forward_informative_withheld_errors.csv",
        paper_closed_loop="results/identification/study/closed_loop_paper.csv",
        informative_closed_loop="results/identification/study/closed_loop_informative.csv",
    output:
        csv=report(
            "results/tables/identification_study.csv", caption="../report/identification_study.rst",
            category="Identification study",
        ),
        summary="results/identification/study/summary.json",
    log:
        "logs/study/identification_study.log",
    params:
        identification=FORWARD_SETTINGS,
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=10,
    script:
        "../scripts/identification_study.py"


rule testbed_structure_family:
    input:
        **STUDY_DATA,
    output:
        scores="results/identification/structures/testbed/{family}.csv",
        per_test="results/identification/structures/testbed/{family}_per_test.csv",
        times="results/identification/structures/testbed/{family}_times.csv",
    log:
        "logs/study/structures/testbed_{family}.log",
    params:
        family=lambda wildcards: wildcards.family,
        structures=STUDY["structures"],
        identification=FORWARD_SETTINGS,
        training_kinds=STUDY["training_kinds"],
        frequency_Hz=WITHHELD_FREQUENCY_HZ,
    wildcard_constraints:
        family="|".join(STRUCTURE_FAMILIES),
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    script:
        "../scripts/testbed_structure_family.py"


rule measured_structure_family:
    input:
        calibration_files=CALIBRATION_FILES,
        validation_files=VALIDATION_FILES,
    output:
        scores="results/identification/structures/measured/{family}.csv",
        per_test="results/identification/structures/measured/{family}_per_test.csv",
        times="results/identification/structures/measured/{family}_times.csv",
    log:
        "logs/study/structures/measured_{family}.log",
    params:
        family=lambda wildcards: wildcards.family,
        structures=STUDY["structures"],
        identification=MEASURED_FORWARD_SETTINGS,
        sample_time_s=config["identification"]["measured"]["sample_time_s"],
    wildcard_constraints:
        family="|".join(STRUCTURE_FAMILIES),
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    script:
        "../scripts/measured_structure_family.py"


rule model_structures:
    input:
        scores=expand("results/identification/structures/{data}/{family}.csv", data=["testbed", "measured"],
                      family=STRUCTURE_FAMILIES),
        per_test=expand("results/identification/structures/{data}/{family}_per_test.csv",
                        data=["testbed", "measured"], family=STRUCTURE_FAMILIES),
        times=expand("results/identification/structures/{data}/{family}_times.csv", data=["testbed", "measured"],
                     family=STRUCTURE_FAMILIES),
        measured_validation="results/tables/measured_validation.csv",
    output:
        csv=report(
            "results/tables/model_structures.csv", caption="../report/model_structures.rst",
            category="Identification study",
        ),
        measured=report(
            "results/tables/measured_validation_structures.csv",
            caption="../report/measured_validation_structures.rst", category="Identification study",
        ),
        times="results/identification/structures/training_times.csv",
    log:
        "logs/study/model_structures.log",
    params:
        families=STRUCTURE_FAMILIES,
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/model_structures.py"


rule measured_learning_curve:
    input:
        calibration_files=CALIBRATION_FILES,
        validation_files=VALIDATION_FILES,
        scores=expand("results/identification/structures/measured/{family}.csv", family=STRUCTURE_FAMILIES),
    output:
        report(
            "results/tables/measured_learning_curve.csv", caption="../report/measured_learning_curve.rst",
            category="Identification study",
        ),
    log:
        "logs/study/measured_learning_curve.log",
    params:
        structures=STUDY["structures"],
        identification=MEASURED_FORWARD_SETTINGS,
        sample_time_s=config["identification"]["measured"]["sample_time_s"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    script:
        "../scripts/measured_learning_curve.py"


rule study_table_markdown:
    input:
        table="results/tables/{name}.csv",
        caption=lambda wildcards: f"{REPORT_DIR}/{wildcards.name}.rst",
    output:
        "results/tables/{name}.md",
    log:
        "logs/tables/{name}_markdown.log",
    params:
        config=lambda wildcards, input: config,
    wildcard_constraints:
        name="|".join(STUDY_TABLES),
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/table_markdown.py"
