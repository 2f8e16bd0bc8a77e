# Rules of the report stage (see docs/contracts.md): the paper's figures from
# the stages' scored outputs, the comparison with the published paper, and the
# report(...) wrappers for `snakemake --report`. Stages not wired yet (see
# coralplan/report/targets.py) are listed as "not available" in the comparison.

from coralplan.report import targets as RT

# Figures and the comparison stamp the resolved config (provenance), so they
# get the whole of it.
R_CFG = json.dumps(config, sort_keys=True, default=str)
R_COMPARE = RT.compare_inputs(config)


localrules:
    report_compare,


rule report_compare:
    input:
        **R_COMPARE,
    output:
        md=report(
            "results/compare_to_paper.md",
            caption="../report/compare_to_paper.rst",
            category="Comparison with the paper",
        ),
        csv="results/compare_to_paper.csv",
    log:
        "results/logs/report/compare.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_CFG,
        args=RT.compare_args(config),
    shell:
        "python -m coralplan.report --threads {threads} compare --config-json {params.cfg:q}"
        " --published {input.published} {params.args}"
        " --out-md {output.md} --out-csv {output.csv} > {log} 2>&1"


if RT.enabled(config, "sim"):

    rule report_fig_orbit_sweep:
        input:
            scores=RT.factorial_scores(config, config["scoring"]["main_setting"]),
            episodes=RT.episode_logs(config),
        output:
            png=report(
                "results/figures/orbit_sweep.png",
                caption="../report/fig_orbit_sweep.rst",
                category="Figures",
            ),
            pdf="results/figures/orbit_sweep.pdf",
        log:
            "results/logs/report/fig_orbit_sweep.log",
        conda:
            "../envs/coralplan.yaml"
        threads: 1
        params:
            cfg=R_CFG,
            episodes=lambda wc, input: os.path.dirname(input.episodes[0]),
        shell:
            "python -m coralplan.report --threads {threads} fig-orbit --config-json {params.cfg:q}"
            " --scores {input.scores} --episodes-dir {params.episodes}"
            " --out {output.png} {output.pdf} > {log} 2>&1"

    rule report_fig_trajectories:
        input:
            **RT.trajectory_inputs(config),
        output:
            png=report(
                "results/figures/trajectories.png",
                caption="../report/fig_trajectories.rst",
                category="Figures",
            ),
            pdf="results/figures/trajectories.pdf",
        log:
            "results/logs/report/fig_trajectories.log",
        conda:
            "../envs/coralplan.yaml"
        threads: 1
        params:
            cfg=R_CFG,
            episodes=lambda wc, input: os.path.dirname(input.episodes[0]),
        shell:
            "python -m coralplan.report --threads {threads} fig-trajectories --config-json {params.cfg:q}"
            " --scores {input.scores} --episodes-dir {params.episodes}"
            " --out {output.png} {output.pdf} > {log} 2>&1"

    rule report_fig_sensitivity:
        input:
            scores=[RT.factorial_scores(config, s) for s in RT.settings(config)],
        output:
            png=report(
                "results/figures/sensitivity.png",
                caption="../report/fig_sensitivity.rst",
                category="Figures",
            ),
            pdf="results/figures/sensitivity.pdf",
        log:
            "results/logs/report/fig_sensitivity.log",
        conda:
            "../envs/coralplan.yaml"
        threads: 1
        params:
            cfg=R_CFG,
            scores=" ".join(
                f"--scores {s}={RT.factorial_scores(config, s)}"
                for s in RT.settings(config)
            ),
        shell:
            "python -m coralplan.report --threads {threads} fig-sensitivity --config-json {params.cfg:q}"
            " {params.scores} --out {output.png} {output.pdf} > {log} 2>&1"

    rule report_fig_completion_by_condition:
        input:
            scores=RT.factorial_scores(config, config["scoring"]["main_setting"]),
        output:
            png=report(
                "results/figures/completion_by_condition.png",
                caption="../report/fig_completion_by_condition.rst",
                category="Figures",
            ),
            pdf="results/figures/completion_by_condition.pdf",
        log:
            "results/logs/report/fig_completion_by_condition.log",
        conda:
            "../envs/coralplan.yaml"
        threads: 1
        params:
            cfg=R_CFG,
        shell:
            "python -m coralplan.report --threads {threads} fig-conditions --config-json {params.cfg:q}"
            " --scores {input.scores} --out {output.png} {output.pdf} > {log} 2>&1"


rule report_fig_kc_panel:
    input:
        paired=config["report"]["paired_scores"],
    output:
        png=report(
            "results/figures/kc_panel.png",
            caption="../report/fig_kc_panel.rst",
            category="Figures",
        ),
        pdf="results/figures/kc_panel.pdf",
    log:
        "results/logs/report/fig_kc_panel.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_CFG,
    shell:
        "python -m coralplan.report --threads {threads} fig-kc --config-json {params.cfg:q}"
        " --paired {input.paired} --out {output.png} {output.pdf} > {log} 2>&1"


rule report_fig_confusion:
    input:
        **RT.confusion_files(config),
    output:
        png=report(
            "results/figures/confusion_seed42.png",
            caption="../report/fig_confusion.rst",
            category="Figures",
        ),
        pdf="results/figures/confusion_seed42.pdf",
    log:
        "results/logs/report/fig_confusion.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=R_CFG,
    shell:
        "python -m coralplan.report --threads {threads} fig-confusion --config-json {params.cfg:q}"
        " --predictions {input.predictions} --references {input.references}"
        " --out {output.png} {output.pdf} > {log} 2>&1"
