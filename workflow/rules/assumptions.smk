# Assumption sensitivity beyond the paper (results/tables/assumptions.*; not in the
# default target): for every value of every `assumptions.entries` item, the
# executor-only suite is rerun through the sim and scoring rules themselves
# (`use rule ... with:`), each job getting the sim config with that one key set
# (coralplan.sim.targets.assumption_episode_config). A value equal to the
# config's own reuses the default run's executor-only cohort.
from coralplan import layout as L
from coralplan.sim import targets as ST
from coralplan.workflow import sim_key_value

A_DIR = L.assumption_dir("{assumption}", "{value}")
A_JOB = lambda w: json.dumps(
    ST.assumption_episode_config(config, w.assumption, w.value), sort_keys=True
)
# The table reads every setting (Table III) and what it reports of the config.
A_TABLE_CFG = json.dumps(
    {
        **json.loads(scoring_job_json(config, *config["scoring"]["settings"])),
        "assumptions": config.get("assumptions", {}),
        "sim_values": {
            e["name"]: sim_key_value(config["sim"], e["key"])
            for e in ST.assumption_entries(config)
        },
    },
    sort_keys=True,
)


wildcard_constraints:
    assumption=r"[A-Za-z0-9_]+",
    value=r"[A-Za-z0-9._-]+",


localrules:
    assumption_scene,
    assumption_manifest,
    assumption_plans,
    assumption_table,


use rule sim_scene as assumption_scene with:
    output:
        f"{A_DIR}/scene.xml",
    log:
        "results/logs/sim/assumptions/{assumption}/{value}/scene.log",
    params:
        cfg=A_JOB,


use rule sim_manifest as assumption_manifest with:
    output:
        f"{A_DIR}/manifest.parquet",
    log:
        "results/logs/sim/assumptions/{assumption}/{value}/manifest.log",
    params:
        cfg=A_JOB,


# Executor-only plans from the cohort's manifest: no model and no frames.
use rule sim_plans as assumption_plans with:
    input:
        manifest=f"{A_DIR}/manifest.parquet",
    output:
        f"{A_DIR}/{{planner}}/plans.parquet",
    log:
        "results/logs/sim/assumptions/{assumption}/{value}/{planner}/plans.log",
    benchmark:
        "results/benchmarks/sim/assumptions/{assumption}/{value}/{planner}/plans.tsv"
    wildcard_constraints:
        planner="reference",
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        spec=lambda w: json.dumps(ST.assumption_planner_spec(w.planner), sort_keys=True),
        frames_dir=lambda w, input: os.path.dirname(input.manifest),


use rule sim_episode_batch as assumption_episode_batch with:
    input:
        manifest=f"{A_DIR}/manifest.parquet",
        scene=f"{A_DIR}/scene.xml",
        plans=f"{A_DIR}/{{planner}}/plans.parquet",
    output:
        ST.assumption_batch_outputs(config),
    log:
        "results/logs/sim/assumptions/{assumption}/{value}/{planner}/episodes/{target}-{primitive}.log",
    benchmark:
        "results/benchmarks/sim/assumptions/{assumption}/{value}/{planner}/{target}-{primitive}.tsv"
    wildcard_constraints:
        planner="reference",
        target=r"[A-Za-z0-9]+",
        primitive=r"[a-z_]+",
    params:
        cfg=A_JOB,


use rule scoring_sim as assumption_scoring with:
    input:
        logs=lambda w: ST.assumption_logs(config, w.assumption, w.value),
    output:
        scores=L.assumption_score_file("{assumption}", "{value}", "{score_setting}"),
    log:
        "results/logs/scoring/assumptions/{assumption}/{value}/{score_setting}.log",


rule assumption_table:
    input:
        scores=[path for *_, path in ST.assumption_cohorts(config)],
    output:
        tables=ST.assumptions_outputs(),
    log:
        "results/logs/scoring/assumptions.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=A_TABLE_CFG,
        cohorts=ST.assumption_cohort_args(config),
        stem=lambda w, output: os.path.splitext(output.tables[0])[0],
    shell:
        "python -m coralplan.scoring table-assumptions --threads {threads} --config-json {params.cfg:q}"
        " --stem {params.stem:q} {params.cohorts} > {log:q} 2>&1"
