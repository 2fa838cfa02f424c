# Stage 5: every Section 4 simulation and seat experiment repeated over seeds (one shard of seeds per job), the
# seeds gathered, and the tables of Sections 4 and 5 with their statistics over the seeds (ERRATA.md, E35).

from mrcascade.rule_resources import shard_resources

# A shard's runtime and memory grow with its seeds (measured cost model, docs/slurm.md).
SHARD_RUNTIME_MIN, SHARD_MEM_MB = shard_resources(SETTINGS.monte_carlo.seeds, SETTINGS.monte_carlo.seeds_per_shard)


rule calibration_uncertainty:
    input:
        files=CALIBRATION_FILES,
        testbed="results/testbed/calibrated_testbed.json",
    output:
        uncertainty="results/testbed/calibration_uncertainty.json",
        table=report(
            "results/tables/calibration_uncertainty.csv", caption="../report/calibration_uncertainty.rst",
            category="Testbed",
        ),
    log:
        "logs/testbed/calibration_uncertainty.log",
    params:
        calibration=config["calibration"],
        inflation=config["monte_carlo"]["parameter_inflation"],
    conda:
        "../../envs/environment.yaml"
    threads: 2
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/calibration_uncertainty.py"


rule monte_carlo_shard:
    input:
        testbed="results/testbed/calibrated_testbed.json",
        hot_state="results/testbed/hot_state.json",
        uncertainty="results/testbed/calibration_uncertainty.json",
        forward="results/models/forward.npz",
        inverse="results/models/inverse.npz",
        linear="results/models/linear_block.json",
        passive="results/tables/passive_sweep.csv",
        section4_motion="results/tables/section4_motion.csv",  # the nominal runs' piston motions
        five_frequency="results/simulation/five_frequency_nominal.csv",
    output:
        "results/monte_carlo/shard_{shard}.parquet",
    log:
        "logs/monte_carlo/shard_{shard}.log",
    params:
        shard=lambda wildcards: int(wildcards.shard),
        control=CONTROL_SETTINGS,
        seat=SEAT_SWEEP_SETTINGS,
        simulation=MONTE_CARLO_SIMULATION_SETTINGS,
        monte_carlo=config["monte_carlo"],
        model_sample_time_s=MODEL_SAMPLE_TIME_S,
        seed=config["seed"],
    wildcard_constraints:
        shard=r"\d+",
    conda:
        "../../envs/environment.yaml"
    priority: 10  # the longest job: start it as soon as its inputs exist
    threads: 2
    resources:
        mem_mb=SHARD_MEM_MB,
        runtime=SHARD_RUNTIME_MIN,
    script:
        "../scripts/monte_carlo_shard.py"


rule monte_carlo:
    input:
        shards=expand("results/monte_carlo/shard_{shard}.parquet", shard=range(SETTINGS.monte_carlo.shards)),
    output:
        report("results/tables/monte_carlo.csv", caption="../report/monte_carlo.rst", category="Monte Carlo"),
    log:
        "logs/monte_carlo/gather.log",
    params:
        monte_carlo=config["monte_carlo"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/monte_carlo_gather.py"


rule seed_tables:
    input:
        monte_carlo="results/tables/monte_carlo.csv",
        table2="results/simulation/table2_nominal.csv",
        five_frequency="results/simulation/five_frequency_nominal.csv",
        seat="results/experiments/seat_nominal.csv",
        sweep="results/experiments/temperature_sweep_nominal.csv",
        reference="resources/reference_values.csv",
    output:
        table2=report("results/tables/table2.csv", caption="../report/table2.rst", category="Simulation"),
        five_frequency=report(
            "results/tables/five_frequency.csv", caption="../report/five_frequency.rst", category="Simulation"
        ),
        table3=report("results/tables/table3.csv", caption="../report/table3_6.rst", category="Experiments"),
        table4=report("results/tables/table4.csv", caption="../report/table3_6.rst", category="Experiments"),
        table5=report("results/tables/table5.csv", caption="../report/table3_6.rst", category="Experiments"),
        table6=report("results/tables/table6.csv", caption="../report/table3_6.rst", category="Experiments"),
        comfort=report("results/tables/ride_comfort.csv", caption="../report/ride_comfort.rst", category="Experiments"),
        sweep=report(
            "results/tables/temperature_sweep.csv", caption="../report/temperature_sweep.rst", category="Experiments"
        ),
    log:
        "logs/monte_carlo/seed_tables.log",
    params:
        table_roads=config["seat"]["table_roads"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1300,
        runtime=5,
    script:
        "../scripts/seed_tables.py"


rule fig_monte_carlo:
    input:
        "results/tables/monte_carlo.csv",
        style="matplotlibrc",
    output:
        pdf="results/figures/monte_carlo.pdf",
        png=report("results/figures/monte_carlo.png", caption="../report/fig_monte_carlo.rst", category="Figures"),
    log:
        "logs/figures/monte_carlo.log",
    params:
        roads=config["seat"]["table_roads"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig_monte_carlo.py"


rule fig_passive_sweep:
    input:
        "results/tables/passive_sweep.csv",
        style="matplotlibrc",
    output:
        pdf="results/figures/passive_sweep.pdf",
        png=report("results/figures/passive_sweep.png", caption="../report/fig_passive_sweep.rst", category="Figures"),
    log:
        "logs/figures/passive_sweep.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig_passive_sweep.py"
