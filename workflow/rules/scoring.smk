# Rules of the scoring stage for the simulated cohorts (see docs/contracts.md):
# every frozen episode log scored under each named setting of
# config["scoring"]["settings"] (a new setting adds only these rescoring and
# table jobs), Table II per planner, Table III and the extra sensitivity grids.
from coralplan import layout as L
from coralplan.sim import targets as ST

# Tables of the main setting; a rescoring job gets its own setting alone.
SC_CFG = scoring_job_json(config)
# Table III, the margins and the grids read every setting.
SC_ALL_CFG = scoring_job_json(config, *config["scoring"]["settings"])
SC_SENS_CFG = json.dumps(
    {**json.loads(SC_ALL_CFG), "sim": {"sensitivity": config["sim"]["sensitivity"]}},
    sort_keys=True,
)
SC_DEFAULT = ST.default_planner(config)
# The per-target table orders its levels as the config does.
SC_TARGETS_CFG = json.dumps(
    {
        **json.loads(SC_CFG),
        "sim": {k: config["sim"][k] for k in ("targets", "turbidity", "lighting")},
    },
    sort_keys=True,
)


wildcard_constraints:
    cohort=r"sim(-[A-Za-z0-9_-]+)?",
    score_setting=r"[A-Za-z][A-Za-z0-9_-]*",


localrules:
    scoring_sim_table_exec,
    scoring_sim_table_exec_planner,


# execution_margins.* and execution_targets.* would also match execution_{planner}.*
# (no planner may be named so: coralplan.sim.targets.planner_names).
ruleorder: scoring_sim_table_margins > scoring_sim_table_exec_planner
ruleorder: scoring_sim_table_targets > scoring_sim_table_exec_planner


rule scoring_sim:
    input:
        logs=lambda w: ST.cohort_logs(config, w.cohort),
    output:
        scores=L.score_file("{cohort}", "{score_setting}"),
    log:
        "results/logs/scoring/{cohort}/{score_setting}.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=lambda w: scoring_job_json(config, w.score_setting),
    shell:
        "python -m coralplan.scoring score --threads {threads} --config-json {params.cfg:q} --setting {wildcards.score_setting:q}"
        " --out {output.scores:q} --logs {input.logs:q} > {log:q} 2>&1"


rule scoring_sim_unlabelled:
    input:
        logs=lambda w: ST.cohort_logs(config, w.cohort),
    output:
        f"{L.SCORING_DIR}/{{cohort}}/excluded_unlabelled.csv",
    log:
        "results/logs/scoring/{cohort}/unlabelled.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=SC_CFG,
    shell:
        "python -m coralplan.scoring unlabelled --threads {threads} --config-json {params.cfg:q}"
        " --out {output:q} --logs {input.logs:q} > {log:q} 2>&1"


rule scoring_sim_table_exec:
    input:
        scores=ST.score_file(config, SC_DEFAULT, config["scoring"]["main_setting"]),
    output:
        tex=f"{L.TABLES_DIR}/execution.tex",
        md=f"{L.TABLES_DIR}/execution.md",
        csv=report(
            f"{L.TABLES_DIR}/execution.csv",
            caption="../report/table_execution.rst",
            category="Tables",
        ),
        counts=f"{L.SCORING_DIR}/sim/execution_counts.csv",
    log:
        "results/logs/scoring/execution.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=SC_CFG,
        planner=SC_DEFAULT,
        kind=ST.planner_spec(config, SC_DEFAULT)["kind"],
        stem=lambda w, output: os.path.splitext(output.tex)[0],
    shell:
        "python -m coralplan.scoring table-exec --threads {threads} --config-json {params.cfg:q} --scores {input.scores:q}"
        " --planner {params.planner:q} --kind {params.kind:q} --stem {params.stem:q} --counts {output.counts:q}"
        " > {log:q} 2>&1"


# Table II of every further planner in sim.planners: execution_<planner>.*
rule scoring_sim_table_exec_planner:
    input:
        scores=lambda w: ST.score_file(
            config, w.planner, config["scoring"]["main_setting"]
        ),
    output:
        tables=multiext(L.table_stem("execution_{planner}"), ".tex", ".md", ".csv"),
        counts=f"{L.SCORING_DIR}/sim-{{planner}}/execution_counts.csv",
    log:
        "results/logs/scoring/execution_{planner}.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=SC_CFG,
        kind=lambda w: ST.planner_spec(config, w.planner)["kind"],
        stem=lambda w, output: os.path.splitext(output.tables[0])[0],
    shell:
        "python -m coralplan.scoring table-exec --threads {threads} --config-json {params.cfg:q} --scores {input.scores:q}"
        " --planner {wildcards.planner:q} --kind {params.kind:q} --stem {params.stem:q} --counts {output.counts:q}"
        " --suffix > {log:q} 2>&1"


# How far each cohort's episodes lie from every threshold (all planners, one table).
rule scoring_sim_table_margins:
    input:
        logs=ST.all_episode_logs(config),
    output:
        tables=ST.margins_outputs(),
    log:
        "results/logs/scoring/margins.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    params:
        cfg=SC_ALL_CFG,
        planners=list(ST.planner_names(config)),
        stem=lambda w, output: os.path.splitext(output.tables[0])[0],
    shell:
        "python -m coralplan.scoring table-margins --threads {threads} --config-json {params.cfg:q} --stem {params.stem:q}"
        " --planners {params.planners:q} --logs {input.logs:q} > {log:q} 2>&1"


# Completion per target, turbidity and lighting level, executor-only and planners.
rule scoring_sim_table_targets:
    input:
        scores=[
            ST.score_file(config, p, config["scoring"]["main_setting"])
            for p in ST.planner_names(config)
        ],
    output:
        tables=ST.targets_outputs(),
    log:
        "results/logs/scoring/execution_targets.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=SC_TARGETS_CFG,
        planners=ST.planner_names(config),
        kinds=[ST.planner_spec(config, p)["kind"] for p in ST.planner_names(config)],
        stem=lambda w, output: os.path.splitext(output.tables[0])[0],
    shell:
        "python -m coralplan.scoring table-targets --threads {threads} --config-json {params.cfg:q}"
        " --stem {params.stem:q} --planners {params.planners:q} --kinds {params.kinds:q}"
        " --scores {input.scores:q} > {log:q} 2>&1"


rule scoring_sim_table_sensitivity:
    input:
        scores=[ST.score_file(config, SC_DEFAULT, s) for s in ST.settings(config)],
        logs=ST.episode_logs(config, SC_DEFAULT),
    output:
        **ST.sensitivity_outputs(
            csv_wrapper=lambda path: report(
                path, caption="../report/table_sensitivity.rst", category="Tables"
            )
        ),
    log:
        "results/logs/scoring/sensitivity.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=SC_SENS_CFG,
        stem=lambda w, output: os.path.splitext(output.tex)[0],
    shell:
        "python -m coralplan.scoring table-sens --threads {threads} --config-json {params.cfg:q} --stem {params.stem:q}"
        " --groups {output.groups:q} --grid {output.grid:q} --sweep {output.sweep:q}"
        " --scores {input.scores:q} --logs {input.logs:q} > {log:q} 2>&1"
