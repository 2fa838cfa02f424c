# Stage 3: the cascaded controller and the Section 4 simulations. So far: linear analysis of the
# triple-step law on the identified linear block (its poles, and the effect of the control rate).


rule controller_analysis:
    input:
        linear="results/models/linear_block.json",
    output:
        poles=report(
            "results/tables/controller_poles.csv", caption="../report/controller_poles.rst", category="Controller"
        ),
        poles_md="results/tables/controller_poles.md",
        rate=report("results/tables/control_rate.csv", caption="../report/control_rate.rst", category="Controller"),
        rate_md="results/tables/control_rate.md",
    log:
        "logs/simulation/controller_analysis.log",
    params:
        gains=config["control"]["gains"],
        law=config["control"]["law"],
        rate_study=config["control"]["rate_study"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/controller_analysis.py"
