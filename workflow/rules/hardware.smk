# Hardware stage: pool logs (real ones from hardware.logs_dir, else the emulated
# pool twin), their merge into episode logs, the 36 simulated counterparts and
# the paired scoring of Table IV. See resources/hardware/README.md.

from coralplan import layout as L
from coralplan.hardware import targets as hwt
from coralplan.planner import targets as HW_PT

HW_ON = hwt.enabled(config)
# Each job gets what it reads (hardware.targets.job_config): a new training seed,
# scoring setting or report option reruns no hardware job.
HW_JOB = {
    job: json.dumps(hwt.job_config(config, job), sort_keys=True)
    for job in hwt.JOB_HARDWARE_KEYS
}
# Per-recording paths of the batched rules. With the stage off they are still known
# from the config alone (the twin's design), so naming one gets the guard's message.
HW_KNOWN = HW_ON or not hwt.uses_real_logs(config)
HW_PATHS = hwt.episode_paths(config) if HW_KNOWN else {}
HW_IDS = (
    {"hw": hwt.hw_episode_ids(config), "pairs": hwt.pair_ids(config)}
    if HW_KNOWN
    else {}
)
# The twin's pairs: those of the design (hardware.pairs), whatever logs_dir says.
HW_TWIN = {"pairs": hwt.twin_pair_ids(config), "folders": hwt.twin_log_folders(config)}
# The rules stay defined with the stage off; naming one of their outputs fails.
HW_GUARD = refuse_unless(HW_ON, "hardware.enabled is false: the hardware stage is off")
# With real recordings (hardware.logs_dir) the twin never runs; its folders lie in
# results/, never in hardware.logs_dir (checked with the config).
HW_TWIN_GUARD = refuse_unless(
    HW_ON and not hwt.uses_real_logs(config),
    "hardware.logs_dir is set: the recordings there are used, the twin does not run",
)


rule hardware_manifest:
    input:
        # The operator phrasings each pair's task text is drawn from.
        texts=config["sim"]["task_texts"],
        stage=HW_GUARD,
    output:
        L.HW_MANIFEST,
    log:
        "results/logs/hardware/manifest.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=HW_JOB["manifest"],
    shell:
        "python -m coralplan.hardware manifest --config-json {params.cfg:q}"
        " --out {output:q} > {log:q} 2>&1"


# One job renders every initial frame, one runs the planner batched over them
# (loading the model once), then one job per episode executes its plan.
rule hardware_frames:
    input:
        manifest=L.HW_MANIFEST,
        logs=hwt.real_log_folders(config),
        stage=HW_GUARD,
    output:
        # Read only by hardware_plans, which reruns whenever they are rebuilt: the
        # one intermediate safe to delete (Snakemake still sees a changed twin).
        frames=temp(hwt.frame_paths(config) if HW_ON else []),
        index=temp(f"{L.HW_FRAMES_DIR}/frames.parquet"),
    log:
        "results/logs/hardware/frames.log",
    benchmark:
        "results/benchmarks/hardware/frames.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        cfg=HW_JOB["frames"],
        out_dir=lambda wc, output: os.path.dirname(output.index),
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.hardware --threads {threads}"
        " frames --config-json {params.cfg:q} --out-dir {params.out_dir:q} > {log:q} 2>&1"


rule hardware_plans:
    input:
        frames=rules.hardware_frames.output.frames,
        index=rules.hardware_frames.output.index,
        planner=hwt.planner_files(config),
        stage=HW_GUARD,
    output:
        L.HW_PLANS,
    log:
        "results/logs/hardware/plans.log",
    benchmark:
        "results/benchmarks/hardware/plans.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: config["threads_per_job"]
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        cfg=HW_JOB["plans"],
        frames_dir=lambda wc, input: os.path.dirname(input.index),
        base=lambda wc: HW_PT.base_dir(config),
        adapters=lambda wc: L.ADAPTERS_DIR,
    shell:
        "python -m coralplan.hardware --threads {threads} plans --config-json {params.cfg:q}"
        " --frames-dir {params.frames_dir:q} --base-dir {params.base:q}"
        " --adapters-dir {params.adapters:q} --out {output:q} > {log:q} 2>&1"


# The twin, the merge and the counterparts run batched: one job each over every
# recording, as the simulator batches its episodes (a process start-up and its
# imports cost about as much as one recording's work, and there are 36 of each).
# Each recording still has its own output at the same path and its own log.
rule hardware_emulate:
    input:
        plans=L.HW_PLANS,
        stage=HW_TWIN_GUARD,
    output:
        [directory(folder) for folder in HW_TWIN["folders"]],
    log:
        job="results/logs/hardware/emulate.log",
        pairs=hwt.recording_logs("emulate", HW_TWIN["pairs"]),
    benchmark:
        "results/benchmarks/hardware/emulate.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=10 + 2 * len(HW_TWIN["pairs"]),
    params:
        cfg=HW_JOB["emulate"],
        pairs=HW_TWIN["pairs"],
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.hardware --threads {threads}"
        " emulate --config-json {params.cfg:q} --pair-id {params.pairs:q}"
        " --plans {input.plans:q} --out {output:q} --log {log.pairs:q} > {log.job:q} 2>&1"


rule hardware_merge:
    input:
        folders=HW_PATHS.get("folders", []),
        stage=HW_GUARD,
    output:
        episodes=HW_PATHS.get("hw", []),
        reports=HW_PATHS.get("merge", []),
    log:
        job="results/logs/hardware/merge.log",
        recordings=hwt.recording_logs("merge", HW_IDS.get("hw", [])),
    benchmark:
        "results/benchmarks/hardware/merge.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10 + len(HW_IDS.get("hw", [])),
    params:
        cfg=HW_JOB["merge"],
    shell:
        "python -m coralplan.hardware merge --config-json {params.cfg:q} --folder {input.folders:q}"
        " --out {output.episodes:q} --report {output.reports:q} --log {log.recordings:q}"
        " > {log.job:q} 2>&1"


rule hardware_simulate:
    input:
        plans=L.HW_PLANS,
        # Real recordings fix the counterparts' start poses (target-relative).
        logs=hwt.real_log_folders(config) if HW_KNOWN else [],
        stage=HW_GUARD,
    output:
        HW_PATHS.get("sim", []),
    log:
        job="results/logs/hardware/simulate.log",
        pairs=hwt.recording_logs("simulate", HW_IDS.get("pairs", [])),
    benchmark:
        "results/benchmarks/hardware/simulate.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=10 + 2 * len(HW_IDS.get("pairs", [])),
    params:
        cfg=HW_JOB["simulate"],
        pairs=HW_IDS.get("pairs", []),
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.hardware --threads {threads}"
        " simulate --config-json {params.cfg:q} --pair-id {params.pairs:q}"
        " --plans {input.plans:q} --out {output:q} --log {log.pairs:q} > {log.job:q} 2>&1"


rule hardware_merge_report:
    input:
        reports=HW_PATHS.get("merge", []),
        stage=HW_GUARD,
    output:
        multiext(f"{L.HW_DIR}/merge_report", ".md", ".csv"),
    log:
        "results/logs/hardware/merge_report.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=HW_JOB["merge_report"],
        unlabelled=hwt.unlabelled_recordings(config) if HW_ON else [],
        stem=lambda wc, output: os.path.splitext(output[0])[0],
    shell:
        "python -m coralplan.hardware merge-report --config-json {params.cfg:q}"
        " --reports {input.reports:q} --unlabelled {params.unlabelled:q}"
        " --out-stem {params.stem:q} > {log:q} 2>&1"


rule hardware_paired:
    input:
        manifest=L.HW_MANIFEST,
        hw=HW_PATHS.get("hw", []),
        sim=HW_PATHS.get("sim", []),
        stage=HW_GUARD,
    output:
        scores=f"{L.HW_DIR}/paired_scores.parquet",
        tex=f"{L.TABLES_DIR}/paired.tex",
        md=f"{L.TABLES_DIR}/paired.md",
        csv=report(
            f"{L.TABLES_DIR}/paired.csv",
            caption="../report/table_paired.rst",
            category="Tables",
        ),
        agreement=multiext(L.table_stem("paired_agreement"), ".md", ".csv"),
        kc=f"{L.TABLES_DIR}/paired_kc.csv",
    log:
        "results/logs/hardware/paired.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    params:
        cfg=HW_JOB["paired"],
        table=lambda wc, output: os.path.splitext(output.tex)[0],
        agreement=lambda wc, output: os.path.splitext(output.agreement[0])[0],
    shell:
        "python -m coralplan.hardware paired --config-json {params.cfg:q}"
        " --manifest {input.manifest:q} --hw {input.hw:q} --sim {input.sim:q}"
        " --out-scores {output.scores:q} --out-table {params.table:q}"
        " --out-agreement {params.agreement:q} --out-kc {output.kc:q} > {log:q} 2>&1"


localrules:
    hardware_manifest,
    hardware_merge_report,
