# Stage 3: the cascaded controller and the Section 4 simulations: linear analysis of the
# triple-step law on the identified linear block (its poles, the effect of the control rate), then Table 2,
# Figs. 11-12 and the five-frequency study on the Hammerstein model, with their recordings.


rule controller_analysis:
    input:
        linear="results/models/linear_block.json",
    output:
        poles=report(
            "results/tables/controller_poles.csv", caption="../report/controller_poles.rst", category="Controller"
        ),
        rate=report("results/tables/control_rate.csv", caption="../report/control_rate.rst", category="Controller"),
    log:
        "logs/simulation/controller_analysis.log",
    params:
        gains=config["control"]["gains"],
        law=config["control"]["law"],
        rate_Hz=config["control"]["rate_Hz"],
        lower_levels=subset(config["control"]["lower_levels"], "cascade_1kHz"),
        rate_study=config["control"]["rate_study"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/controller_analysis.py"


rule section4_simulation:
    input:
        forward="results/models/forward.npz",
        inverse="results/models/inverse.npz",
        linear="results/models/linear_block.json",
        reference="resources/reference_values.csv",
    output:
        table2="results/simulation/table2_nominal.csv",  # with the seeds' statistics: results/tables/table2.csv
        motion=report(
            "results/tables/section4_motion.csv", caption="../report/section4_motion.rst", category="Simulation"
        ),
        variants=report(
            "results/tables/section4_variants.csv", caption="../report/section4_variants.rst", category="Simulation"
        ),
        series="results/simulation/section4.parquet",
    log:
        "logs/simulation/section4_simulation.log",
    params:
        control=CONTROL_SETTINGS,
        simulation=SECTION4_SETTINGS,
        model_sample_time_s=MODEL_SAMPLE_TIME_S,
        seed=config["seed"],
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the studies and figures fill the other core
    threads: 1
    resources:
        mem_mb=1900,
        runtime=5,
    script:
        "../scripts/section4_simulation.py"


rule five_frequency_study:
    input:
        forward="results/models/forward.npz",
        inverse="results/models/inverse.npz",
        linear="results/models/linear_block.json",
    output:
        table="results/simulation/five_frequency_nominal.csv",  # with the seeds' statistics: results/tables/
        series="results/simulation/five_frequency.parquet",
    log:
        "logs/simulation/five_frequency_study.log",
    params:
        control=CONTROL_SETTINGS,
        simulation=FIVE_FREQUENCY_SETTINGS,
        model_sample_time_s=MODEL_SAMPLE_TIME_S,
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1800,
        runtime=5,
    script:
        "../scripts/five_frequency_study.py"


rule fig11:
    input:
        "results/simulation/section4.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig11.pdf",
        png=report("paper_figs/fig11.png", caption="../report/fig11.rst", category="Figures"),
    log:
        "logs/figures/fig11.log",
    params:
        signal="fig11",
        title=config["figures"]["titles"]["fig11"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1200,
        runtime=5,
    script:
        "../scripts/fig_tracking.py"


rule fig12:
    input:
        "results/simulation/section4.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig12.pdf",
        png=report("paper_figs/fig12.png", caption="../report/fig12.rst", category="Figures"),
    log:
        "logs/figures/fig12.log",
    params:
        signal="fig12",
        title=config["figures"]["titles"]["fig12"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1200,
        runtime=5,
    script:
        "../scripts/fig_tracking.py"


rule fig_five_frequency:
    input:
        "results/tables/five_frequency.csv",
        style="matplotlibrc",
    output:
        pdf="results/figures/five_frequency.pdf",
        png=report("results/figures/five_frequency.png", caption="../report/fig_five_frequency.rst", category="Figures"),
    log:
        "logs/figures/five_frequency.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig_five_frequency.py"


rule record_simulation:
    input:
        "results/simulation/{name}.parquet",
    output:
        "results/recordings/simulation_{name}.rrd",
    log:
        "logs/recordings/simulation_{name}.log",
    params:
        views=config["recordings"]["simulation_views"],
        units=config["recordings"]["units"],
        conditions=config["recordings"]["conditions"],
        sample_time_s=RECORDING_SAMPLE_TIME_S,
    wildcard_constraints:
        name="section4|five_frequency",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1600,
        runtime=5,
    script:
        "../scripts/record_simulation.py"
