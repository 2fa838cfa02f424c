# Stage 1: the virtual testbed and the paper's data protocol (Section 2.1).


rule calibrate_testbed:
    input:
        CALIBRATION_FILES,
    output:
        testbed="results/testbed/calibrated_testbed.json",
        table=report("results/tables/testbed_calibration.csv", caption="../report/testbed_calibration.rst", category="Testbed"),
        fit="results/testbed/calibration_fit.parquet",
    log:
        "logs/testbed/calibrate_testbed.log",
    params:
        testbed=config["testbed"],
        calibration=config["calibration"],
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the studies and figures fill the other core
    threads: 2
    resources:
        mem_mb=1400,
        runtime=6,
    script:
        "../scripts/calibrate_testbed.py"


rule heat_testbed:
    input:
        testbed="results/testbed/calibrated_testbed.json",
    output:
        data="results/data/heating.parquet",
        state="results/testbed/hot_state.json",
    log:
        "logs/testbed/heat_testbed.log",
    params:
        heating=config["protocol"]["heating"],
        seed=config["seed"],
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the studies and figures fill the other core
    threads: 2
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/heat_testbed.py"


rule generate_data:
    input:
        unpack(generation_inputs),
    output:
        "results/data/{condition}.parquet",
    log:
        "logs/data/generate_{condition}.log",
    params:
        protocol=config["protocol"],
        seed=config["seed"],
        condition=lambda wildcards: wildcards.condition,
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the studies and figures fill the other core
    threads: 2
    resources:
        mem_mb=1500,
        runtime=5,
    script:
        "../scripts/generate_data.py"


rule record_data:
    input:
        "results/data/{dataset}.parquet",
    output:
        "results/recordings/{dataset}.rrd",
    log:
        "logs/recordings/{dataset}.log",
    params:
        views=config["recordings"]["views"],
        units=config["recordings"]["units"],
        conditions=config["recordings"]["conditions"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    script:
        "../scripts/record_data.py"


rule validate_measured:
    input:
        testbed="results/testbed/calibrated_testbed.json",
        files=VALIDATION_FILES,
        calibration_files=CALIBRATION_FILES,
        forward="results/models/measured_forward.npz",
        linear="results/models/linear_block.json",
    output:
        csv=report("results/tables/measured_validation.csv", caption="../report/measured_validation.rst", category="Testbed"),
    log:
        "logs/tables/measured_validation.log",
    params:
        sample_time_s=config["identification"]["measured"]["sample_time_s"],
    conda:
        "../../envs/environment.yaml"
    threads: 2
    resources:
        mem_mb=1400,
        runtime=5,
    script:
        "../scripts/validate_measured.py"


rule table1:
    input:
        data="results/data/room.parquet",
        reference="resources/reference_values.csv",
    output:
        csv=report("results/tables/table1.csv", caption="../report/table1.rst", category="Tables"),
    log:
        "logs/tables/table1.log",
    params:
        ramp_cycles=config["protocol"]["sine"]["ramp_cycles"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1400,
        runtime=5,
    script:
        "../scripts/table1.py"


rule testbed_characteristics:
    input:
        testbed="results/testbed/calibrated_testbed.json",
        hot_state="results/testbed/hot_state.json",
        room="results/data/room.parquet",
        reference="resources/reference_values.csv",
    output:
        csv=report(
            "results/tables/testbed_characteristics.csv",
            caption="../report/testbed_characteristics.rst",
            category="Testbed",
        ),
    log:
        "logs/tables/testbed_characteristics.log",
    params:
        characteristics=config["characteristics"],
    conda:
        "../../envs/environment.yaml"
    threads: 2
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/testbed_characteristics.py"


rule fig02:
    input:
        "results/data/room.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig02.pdf",
        png=report("paper_figs/fig02.png", caption="../report/fig02.rst", category="Figures"),
    log:
        "logs/figures/fig02.log",
    params:
        frequency_Hz=config["figures"]["fig02_frequency_Hz"],
        currents_A=config["figures"]["fig02_currents_A"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1200,
        runtime=5,
    script:
        "../scripts/fig02.py"


rule calibration_fit_figure:
    input:
        fit="results/testbed/calibration_fit.parquet",
        table="results/tables/testbed_calibration.csv",
        style="matplotlibrc",
    output:
        png=report("results/figures/calibration_fit.png", caption="../report/calibration_fit.rst", category="Testbed"),
        pdf="results/figures/calibration_fit.pdf",
    log:
        "logs/figures/calibration_fit.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/calibration_fit_figure.py"
