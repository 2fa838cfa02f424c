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
        table_md="results/tables/paper_comparison.md",
    log:
        "logs/tables/paper_comparison.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1000,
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
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/fig_paper_comparison.py"


rule claims:
    input:
        spec="resources/claims.csv",
        tables=CLAIM_TABLES,
        seat="results/tables/claims_seat.csv",
    output:
        table=report("results/tables/claims.csv", caption="../report/claims.rst", category="Report"),
        table_md="results/tables/claims.md",
    log:
        "logs/tables/claims.log",
    conda:
        "../../envs/environment.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/claims.py"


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
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/replication_summary.py"
