# Rules of the sim stage (see docs/contracts.md): the MJCF pool scene, the
# factorial manifest, the initial on-board frames, one planning job per planner
# (all episodes batched), then one job per episode writing its frozen log.
from coralplan import layout as L
from coralplan.planner import targets as S_PT
from coralplan.sim import targets as ST

# What the pool and the episodes read (sim.targets.episode_config): adding a
# planner or a grid value re-runs no existing episode.
S_EPISODE_CFG = json.dumps({"sim": ST.episode_config(config)}, sort_keys=True)

# The offline predictions' inference options, so sim plans decode the same way.
S_INFER = json.dumps(S_PT.inference_options(config), sort_keys=True)


wildcard_constraints:
    planner=r"[A-Za-z0-9_-]+",
    eid=r"[A-Za-z0-9_-]+",


localrules:
    sim_scene,
    sim_manifest,


rule sim_scene:
    output:
        ST.SCENE,
    log:
        "results/logs/sim/scene.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=S_EPISODE_CFG,
    shell:
        "python -m coralplan.sim scene --config-json {params.cfg:q} --out {output:q} > {log:q} 2>&1"


rule sim_manifest:
    input:
        # The operator phrasings the task texts are drawn from.
        texts=config["sim"]["task_texts"],
    output:
        ST.MANIFEST,
    log:
        "results/logs/sim/manifest.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=S_EPISODE_CFG,
    shell:
        "python -m coralplan.sim manifest --config-json {params.cfg:q} --out {output:q} > {log:q} 2>&1"


# One job renders every initial frame (rendering is cheap; the planner then
# runs batched in one job instead of loading a model per episode).
rule sim_frames:
    input:
        manifest=ST.MANIFEST,
        scene=ST.SCENE,
    output:
        ST.frames(config),
    log:
        "results/logs/sim/frames.log",
    benchmark:
        "results/benchmarks/sim/frames.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        cfg=S_EPISODE_CFG,
        out_dir=lambda w, output: os.path.dirname(output[0]),
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.sim frames --threads {threads} --config-json {params.cfg:q}"
        " --manifest {input.manifest:q} --scene {input.scene:q} --out-dir {params.out_dir:q} > {log:q} 2>&1"


rule sim_plans:
    input:
        manifest=ST.MANIFEST,
        frames=ST.frames(config),
        model=lambda w: ST.planner_model_inputs(config, w.planner),
    output:
        L.sim_plans("{planner}"),
    log:
        "results/logs/sim/{planner}/plans.log",
    benchmark:
        "results/benchmarks/sim/plans/{planner}.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: THREADS
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        spec=lambda w: json.dumps(ST.planner_spec(config, w.planner), sort_keys=True),
        infer=S_INFER,
        frames_dir=lambda w, input: os.path.dirname(input.frames[0]),
        base=S_PT.base_dir(config),
        adapters=L.ADAPTERS_DIR,
    shell:
        "python -m coralplan.sim plans --threads {threads} --manifest {input.manifest:q}"
        " --frames-dir {params.frames_dir:q} --spec-json {params.spec:q} --infer-json {params.infer:q} --base-dir {params.base:q}"
        " --adapters-dir {params.adapters:q} --out {output:q} > {log:q} 2>&1"


# Labelled episodes run in batches, one job per planner x target x reference
# primitive (turbidity x lighting episodes, 12 by default): a process start-up
# and scene compile cost about as much as an episode, so one per episode would
# double the stage. Each episode still writes its own frozen log at the same
# path; unlabelled recordings (U1, ...) run one job each (rule sim_episode).
ruleorder: sim_episode_batch > sim_episode


rule sim_episode_batch:
    input:
        manifest=ST.MANIFEST,
        scene=ST.SCENE,
        plans=L.sim_plans("{planner}"),
    output:
        ST.batch_outputs(config),
    log:
        "results/logs/sim/{planner}/episodes/{target}-{primitive}.log",
    benchmark:
        "results/benchmarks/sim/episode_batch/{planner}/{target}-{primitive}.tsv"
    wildcard_constraints:
        target=r"[A-Za-z0-9]+",
        primitive=r"[a-z_]+",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=2 * len(ST.batch_outputs(config)),
    params:
        cfg=S_EPISODE_CFG,
        episodes=lambda w: list(ST.batch_episode_ids(config, w.target, w.primitive)),
        out_dir=lambda w, output: os.path.dirname(output[0]),
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.sim episodes --threads {threads} --config-json {params.cfg:q}"
        " --manifest {input.manifest:q} --scene {input.scene:q} --plans {input.plans:q}"
        " --planner {wildcards.planner:q} --out-dir {params.out_dir:q} --episodes {params.episodes:q}"
        " > {log:q} 2>&1"


rule sim_episode:
    input:
        manifest=ST.MANIFEST,
        scene=ST.SCENE,
        plans=L.sim_plans("{planner}"),
    output:
        L.sim_episode_log("{planner}", "{eid}"),
    log:
        "results/logs/sim/{planner}/episodes/{eid}.log",
    benchmark:
        "results/benchmarks/sim/episode/{planner}/{eid}.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=S_EPISODE_CFG,
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.sim episode --threads {threads} --config-json {params.cfg:q}"
        " --manifest {input.manifest:q} --scene {input.scene:q} --plans {input.plans:q}"
        " --episode {wildcards.eid:q} --planner {wildcards.planner:q} --out {output:q} > {log:q} 2>&1"
