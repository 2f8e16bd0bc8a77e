# Rules of the report stage (see docs/contracts.md): the paper's figures from
# the stages' scored outputs, the comparison with the published paper, and the
# report(...) wrappers for `snakemake --report`. Every rule is defined; the
# target list (coralplan.report.targets.final_targets) builds the figures whose
# stages this run reads, and stages left out are "not available" in the comparison.

from coralplan import layout as L
from coralplan.report import targets as RT

# Each job gets the config keys it reads (report.targets.job_config): report.dpi
# reaches only the figures, a scoring setting only the jobs that show settings.
R_JOB = {
    job: json.dumps(RT.job_config(config, job), sort_keys=True)
    for job in ["compare", *RT.FIGURES]
}
R_COMPARE = RT.compare_inputs(config)


localrules:
    report_compare,


rule report_compare:
    input:
        **R_COMPARE,
    output:
        md=report(
            f"{L.COMPARE_STEM}.md",
            caption="../report/compare_to_paper.rst",
            category="Comparison with the paper",
        ),
        csv=f"{L.COMPARE_STEM}.csv",
    log:
        "results/logs/report/compare.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_JOB["compare"],
        args=RT.compare_args(config),
    shell:
        "python -m coralplan.report --threads {threads} compare --config-json {params.cfg:q}"
        " --published {input.published:q} {params.args:q}"
        " --out-md {output.md:q} --out-csv {output.csv:q} > {log:q} 2>&1"


rule report_fig_orbit_sweep:
    input:
        unpack(lambda wc: RT.figure_inputs(config, "orbit_sweep")),
    output:
        png=report(
            f"{L.FIG_DIR}/orbit_sweep.png",
            caption="../report/fig_orbit_sweep.rst",
            category="Figures",
        ),
        pdf=f"{L.FIG_DIR}/orbit_sweep.pdf",
    log:
        "results/logs/report/fig_orbit_sweep.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_JOB["orbit_sweep"],
        episodes=lambda wc, input: os.path.dirname(input.episodes[0]),
    shell:
        "python -m coralplan.report --threads {threads} fig-orbit --config-json {params.cfg:q}"
        " --scores {input.scores:q} --episodes-dir {params.episodes:q}"
        " --out {output.png:q} {output.pdf:q} > {log:q} 2>&1"


rule report_fig_trajectories:
    input:
        unpack(lambda wc: RT.figure_inputs(config, "trajectories")),
    output:
        png=report(
            f"{L.FIG_DIR}/trajectories.png",
            caption="../report/fig_trajectories.rst",
            category="Figures",
        ),
        pdf=f"{L.FIG_DIR}/trajectories.pdf",
    log:
        "results/logs/report/fig_trajectories.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_JOB["trajectories"],
        episodes=lambda wc, input: os.path.dirname(input.episodes[0]),
    shell:
        "python -m coralplan.report --threads {threads} fig-trajectories --config-json {params.cfg:q}"
        " --scores {input.scores:q} --episodes-dir {params.episodes:q}"
        " --out {output.png:q} {output.pdf:q} > {log:q} 2>&1"


rule report_fig_sensitivity:
    input:
        unpack(lambda wc: RT.figure_inputs(config, "sensitivity")),
    output:
        png=report(
            f"{L.FIG_DIR}/sensitivity.png",
            caption="../report/fig_sensitivity.rst",
            category="Figures",
        ),
        pdf=f"{L.FIG_DIR}/sensitivity.pdf",
    log:
        "results/logs/report/fig_sensitivity.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_JOB["sensitivity"],
        scores=lambda wc: [
            arg
            for s in RT.settings(config)
            for arg in ("--scores", f"{s}={RT.factorial_scores(config, s)}")
        ],
    shell:
        "python -m coralplan.report --threads {threads} fig-sensitivity --config-json {params.cfg:q}"
        " {params.scores:q}"
        " --out {output.png:q} {output.pdf:q} > {log:q} 2>&1"


rule report_fig_completion_by_condition:
    input:
        unpack(lambda wc: RT.figure_inputs(config, "completion_by_condition")),
    output:
        png=report(
            f"{L.FIG_DIR}/completion_by_condition.png",
            caption="../report/fig_completion_by_condition.rst",
            category="Figures",
        ),
        pdf=f"{L.FIG_DIR}/completion_by_condition.pdf",
    log:
        "results/logs/report/fig_completion_by_condition.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_JOB["completion_by_condition"],
    shell:
        "python -m coralplan.report --threads {threads} fig-conditions --config-json {params.cfg:q}"
        " --scores {input.scores:q}"
        " --out {output.png:q} {output.pdf:q} > {log:q} 2>&1"


rule report_fig_kc_panel:
    input:
        unpack(lambda wc: RT.figure_inputs(config, "kc_panel")),
    output:
        png=report(
            f"{L.FIG_DIR}/kc_panel.png",
            caption="../report/fig_kc_panel.rst",
            category="Figures",
        ),
        pdf=f"{L.FIG_DIR}/kc_panel.pdf",
    log:
        "results/logs/report/fig_kc_panel.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_JOB["kc_panel"],
    shell:
        "python -m coralplan.report --threads {threads} fig-kc --config-json {params.cfg:q}"
        " --paired {input.paired:q}"
        " --out {output.png:q} {output.pdf:q} > {log:q} 2>&1"


# A few failed episodes of each kind: masks of one frame (decoded from the logs' RLE)
# and the failing measure over time; reads the logs, never re-simulates.
rule report_fig_failures:
    input:
        unpack(lambda wc: RT.figure_inputs(config, "failures")),
    output:
        png=report(
            f"{L.FIG_DIR}/failures.png",
            caption="../report/fig_failures.rst",
            category="Figures",
        ),
        pdf=f"{L.FIG_DIR}/failures.pdf",
    log:
        "results/logs/report/fig_failures.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=1500,
    params:
        cfg=R_JOB["failures"],
        cohorts=RT.failure_args(config),
    shell:
        "python -m coralplan.report --threads {threads} fig-failures --config-json {params.cfg:q}"
        " {params.cohorts:q} --out {output.png:q} {output.pdf:q} > {log:q} 2>&1"


rule report_fig_confusion:
    input:
        unpack(lambda wc: RT.figure_inputs(config, "confusion_seed42")),
    output:
        png=report(
            f"{L.FIG_DIR}/confusion_seed42.png",
            caption="../report/fig_confusion.rst",
            category="Figures",
        ),
        pdf=f"{L.FIG_DIR}/confusion_seed42.pdf",
    log:
        "results/logs/report/fig_confusion.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_JOB["confusion_seed42"],
    shell:
        "python -m coralplan.report --threads {threads} fig-confusion --config-json {params.cfg:q}"
        " --predictions {input.predictions:q} --references {input.references:q}"
        " --out {output.png:q} {output.pdf:q} > {log:q} 2>&1"
