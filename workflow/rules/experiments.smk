# Stage 4: the seat-suspension experiments of Section 5 on the virtual testbed: Tables 3-6, ride
# comfort, the paper's claims, Figs. 14-17, a temperature sweep, and their recordings.


rule passive_sweep:
    input:
        testbed="results/testbed/calibrated_testbed.json",
        hot_state="results/testbed/hot_state.json",
        forward="results/models/forward.npz",
        inverse="results/models/inverse.npz",
        linear="results/models/linear_block.json",
    output:
        table=report("results/tables/passive_sweep.csv", caption="../report/passive_sweep.rst", category="Experiments"),
    log:
        "logs/experiments/passive_sweep.log",
    params:
        control=CONTROL_SETTINGS,
        seat=SEAT_SWEEP_SETTINGS,
        simulation=SEAT_SIMULATION_SETTINGS,
        model_sample_time_s=MODEL_SAMPLE_TIME_S,
        seed=config["seed"],
    conda:
        "../../envs/environment.yaml"
    priority: 10  # on the critical path: the experiments and the seeds wait for the passive baselines
    threads: 2
    resources:
        mem_mb=1900,
        runtime=5,
    script:
        "../scripts/passive_sweep.py"


rule seat_experiments:
    input:
        testbed="results/testbed/calibrated_testbed.json",
        hot_state="results/testbed/hot_state.json",
        forward="results/models/forward.npz",
        inverse="results/models/inverse.npz",
        linear="results/models/linear_block.json",
        passive="results/tables/passive_sweep.csv",
    output:
        nominal="results/experiments/seat_nominal.csv",  # Tables 3-6 and ride comfort: results/tables/ (seed_tables)
        series="results/experiments/seat.parquet",
    log:
        "logs/experiments/seat_experiments.log",
    params:
        control=CONTROL_SETTINGS,
        seat=SEAT_SETTINGS,
        simulation=SEAT_SIMULATION_SETTINGS,
        model_sample_time_s=MODEL_SAMPLE_TIME_S,
        seed=config["seed"],
    conda:
        "../../envs/environment.yaml"
    threads: 2
    resources:
        mem_mb=3100,
        runtime=7,
    script:
        "../scripts/seat_experiments.py"


rule seat_temperature_sweep:
    input:
        testbed="results/testbed/calibrated_testbed.json",
        hot_state="results/testbed/hot_state.json",
        forward="results/models/forward.npz",
        inverse="results/models/inverse.npz",
        linear="results/models/linear_block.json",
    output:
        table="results/experiments/temperature_sweep_nominal.csv",  # with the seeds' statistics: results/tables/
    log:
        "logs/experiments/seat_temperature_sweep.log",
    params:
        control=CONTROL_SETTINGS,
        seat=SEAT_SWEEP_SETTINGS,
        simulation=SEAT_SIMULATION_SETTINGS,
        model_sample_time_s=MODEL_SAMPLE_TIME_S,
        seed=config["seed"],
    conda:
        "../../envs/environment.yaml"
    threads: 2
    resources:
        mem_mb=1900,
        runtime=5,
    script:
        "../scripts/seat_temperature_sweep.py"


rule fig14:
    input:
        "results/experiments/seat.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig14.pdf",
        png=report("paper_figs/fig14.png", caption="../report/fig14.rst", category="Figures"),
    log:
        "logs/figures/fig14.log",
    params:
        roads=config["seat"]["table_roads"],
        condition="room",
        title=config["figures"]["titles"]["fig14"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1400,
        runtime=5,
    script:
        "../scripts/fig_seat_tracking.py"


rule fig15:
    input:
        "results/experiments/seat.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig15.pdf",
        png=report("paper_figs/fig15.png", caption="../report/fig15.rst", category="Figures"),
    log:
        "logs/figures/fig15.log",
    params:
        roads=config["seat"]["table_roads"],
        condition="hot",
        title=config["figures"]["titles"]["fig15"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1400,
        runtime=5,
    script:
        "../scripts/fig_seat_tracking.py"


rule fig16:
    input:
        "results/experiments/seat.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig16.pdf",
        png=report("paper_figs/fig16.png", caption="../report/fig16.rst", category="Figures"),
    log:
        "logs/figures/fig16.log",
    params:
        road=config["seat"]["fig16_road"],
        condition="hot",
        title=config["figures"]["titles"]["fig16"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1200,
        runtime=5,
    script:
        "../scripts/fig_seat_bumps.py"


rule fig17:
    input:
        "results/experiments/seat.parquet",
        style="matplotlibrc",
    output:
        pdf="paper_figs/fig17.pdf",
        png=report("paper_figs/fig17.png", caption="../report/fig17.rst", category="Figures"),
    log:
        "logs/figures/fig17.log",
    params:
        road=config["seat"]["fig17_road"],
        condition="hot",
        title=config["figures"]["titles"]["fig17"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1200,
        runtime=5,
    script:
        "../scripts/fig_seat_bumps.py"


rule fig_temperature_sweep:
    input:
        "results/tables/temperature_sweep.csv",
        style="matplotlibrc",
    output:
        pdf="results/figures/temperature_sweep.pdf",
        png=report(
            "results/figures/temperature_sweep.png", caption="../report/fig_temperature_sweep.rst", category="Figures"
        ),
    log:
        "logs/figures/temperature_sweep.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig_temperature_sweep.py"


rule record_seat:
    input:
        "results/experiments/seat.parquet",
    output:
        "results/recordings/seat_experiments.rrd",
    log:
        "logs/recordings/seat_experiments.log",
    params:
        views=config["recordings"]["seat_views"],
        units=config["recordings"]["units"],
        conditions=config["recordings"]["conditions"],
        sample_time_s=SEAT_RECORDING_SAMPLE_TIME_S,
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/record_simulation.py"
