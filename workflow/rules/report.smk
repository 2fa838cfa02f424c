# Stage 5: the replication report: the paper's numbers and claims against ours, and the summary page.


rule paper_comparison:
    input:
        reference="resources/reference_values.csv",
        map="resources/paper_comparison.csv",
        tables=COMPARED_TABLES,
    output:
        table=report(
            "results/tables/paper_comparison.csv", caption="../report/paper_comparison.rst", category="Report"
        ),
    log:
        "logs/tables/paper_comparison.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/paper_comparison.py"


rule fig_paper_comparison:
    input:
        "results/tables/paper_comparison.csv",
        style="matplotlibrc",
    output:
        pdf="results/figures/paper_comparison.pdf",
        png=report(
            "results/figures/paper_comparison.png", caption="../report/fig_paper_comparison.rst", category="Report"
        ),
    log:
        "logs/figures/paper_comparison.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/fig_paper_comparison.py"


rule claims:
    input:
        spec="resources/claims.csv",
        tables=CLAIM_TABLES,
        monte_carlo="results/tables/monte_carlo.csv",
    output:
        table=report("results/tables/claims.csv", caption="../report/claims.rst", category="Report"),
    log:
        "logs/tables/claims.log",
    params:
        table_roads=config["seat"]["table_roads"],
        confidence=config["monte_carlo"]["confidence"],
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/claims.py"


rule table_markdown:
    input:
        table="results/tables/{name}.csv",
        caption=lambda wildcards: f"{REPORT_DIR}/{TABLE_CAPTIONS.get(wildcards.name, wildcards.name)}.rst",
    output:
        "results/tables/{name}.md",
    log:
        "logs/tables/{name}_markdown.log",
    params:
        # the values the captions quote; derived from the input (a function of it), so a config change alone
        # does not rewrite the views: a value that matters reruns the table itself, and with it its view
        config=lambda wildcards, input: config,
    wildcard_constraints:
        name="|".join(TABLES),
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/table_markdown.py"


rule replication_summary:
    input:
        comparison="results/tables/paper_comparison.csv",
        claims="results/tables/claims.csv",
        errata="ERRATA.md",
        figures=ancient(FIGURES),  # linked, not read: a redrawn figure does not rewrite the page
    output:
        report("results/REPLICATION.md", caption="../report/replication_summary.rst", category="Report"),
    log:
        "logs/report/replication_summary.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1100,
        runtime=5,
    script:
        "../scripts/replication_summary.py"
