# Hardware stage: pool logs (real ones from hardware.logs_dir, else the emulated
# pool twin), their merge into episode logs, the 36 simulated counterparts and
# the paired scoring of Table IV. See resources/hardware/README.md.

from coralplan.hardware import targets as hwt

# Jobs get the sections they read (a change elsewhere does not rerun them); the
# table jobs also get the main scoring setting and what their provenance stamp reads.
HW_JOB = {k: config.get(k) for k in ("threads_per_job", "hardware", "sim", "planner")}
HW_JOB_JSON = json.dumps(HW_JOB, sort_keys=True, default=str)
HW_CFG_JSON = json.dumps(
    {
        **HW_JOB,
        "scoring": scoring_with(config),
        "data": provenance_keys(config)["data"],
    },
    sort_keys=True,
    default=str,
)
HW_PATHS = hwt.episode_paths(config) if config["hardware"]["enabled"] else {}


rule hardware_manifest:
    input:
        # The operator phrasings each pair's task text is drawn from.
        texts=config["sim"]["task_texts"],
    output:
        "results/hardware/pairs.csv",
    log:
        "results/logs/hardware/manifest.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=HW_JOB_JSON,
    shell:
        "python -m coralplan.hardware manifest --config-json {params.cfg:q}"
        " --out {output} > {log} 2>&1"


# One job renders every initial frame, one runs the planner batched over them
# (loading the model once), then one job per episode executes its plan.
rule hardware_frames:
    input:
        manifest="results/hardware/pairs.csv",
        logs=hwt.real_log_folders(config),
    output:
        frames=hwt.frame_paths(config) if config["hardware"]["enabled"] else [],
        index="results/hardware/frames/frames.parquet",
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
        cfg=HW_JOB_JSON,
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.hardware --threads {threads}"
        " frames --config-json {params.cfg:q} --out-dir results/hardware/frames > {log} 2>&1"


rule hardware_plans:
    input:
        frames=rules.hardware_frames.output.frames,
        index="results/hardware/frames/frames.parquet",
        planner=hwt.planner_files(config),
    output:
        "results/hardware/plans.parquet",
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
        cfg=HW_JOB_JSON,
    shell:
        "python -m coralplan.hardware --threads {threads} plans --config-json {params.cfg:q}"
        " --frames-dir results/hardware/frames --out {output} > {log} 2>&1"


if not hwt.uses_real_logs(config):

    rule hardware_emulate:
        input:
            plans="results/hardware/plans.parquet",
        output:
            directory("results/hardware/logs/hw-{pair_id}"),
        log:
            "results/logs/hardware/emulate/{pair_id}.log",
        benchmark:
            "results/benchmarks/hardware/emulate/{pair_id}.tsv"
        conda:
            "../envs/coralplan.yaml"
        threads: 1
        resources:
            mem_mb=3000,
            runtime=20,
        params:
            cfg=HW_JOB_JSON,
        shell:
            "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.hardware --threads {threads}"
            " emulate --config-json {params.cfg:q} --pair-id {wildcards.pair_id}"
            " --plans {input.plans}"
            " --out {output} > {log} 2>&1"


rule hardware_merge:
    input:
        hwt.log_folder_input(config),
    output:
        episode="results/hardware/episodes/{hw_id}.parquet",
        report="results/hardware/merge/{hw_id}.json",
    log:
        "results/logs/hardware/merge/{hw_id}.log",
    benchmark:
        "results/benchmarks/hardware/merge/{hw_id}.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        cfg=HW_JOB_JSON,
    shell:
        "python -m coralplan.hardware merge --config-json {params.cfg:q} --folder {input}"
        " --out {output.episode} --report {output.report} > {log} 2>&1"


rule hardware_simulate:
    input:
        plans="results/hardware/plans.parquet",
        # Real recordings fix the counterpart's start pose (target-relative).
        log=hwt.real_log_input(config),
    output:
        "results/hardware/sim/episodes/simhw-{pair_id}.parquet",
    log:
        "results/logs/hardware/simulate/{pair_id}.log",
    benchmark:
        "results/benchmarks/hardware/simulate/{pair_id}.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=20,
    params:
        cfg=HW_JOB_JSON,
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.hardware --threads {threads}"
        " simulate --config-json {params.cfg:q} --pair-id {wildcards.pair_id}"
        " --plans {input.plans}"
        " --out {output} > {log} 2>&1"


rule hardware_merge_report:
    input:
        HW_PATHS.get("merge", []),
    output:
        multiext("results/hardware/merge_report", ".md", ".csv"),
    log:
        "results/logs/hardware/merge_report.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=2,
    params:
        cfg=HW_CFG_JSON,
        unlabelled=hwt.unlabelled_recordings(config),
    shell:
        "python -m coralplan.hardware merge-report --config-json {params.cfg:q}"
        " --reports {input} --unlabelled {params.unlabelled}"
        " --out-stem results/hardware/merge_report > {log} 2>&1"


rule hardware_paired:
    input:
        manifest="results/hardware/pairs.csv",
        hw=HW_PATHS.get("hw", []),
        sim=HW_PATHS.get("sim", []),
    output:
        scores="results/hardware/paired_scores.parquet",
        tex="results/tables/paired.tex",
        md="results/tables/paired.md",
        csv=report(
            "results/tables/paired.csv",
            caption="../report/table_paired.rst",
            category="Tables",
        ),
        agreement=multiext("results/tables/paired_agreement", ".md", ".csv"),
        kc="results/tables/paired_kc.csv",
    log:
        "results/logs/hardware/paired.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    params:
        cfg=HW_CFG_JSON,
    shell:
        "python -m coralplan.hardware paired --config-json {params.cfg:q}"
        " --manifest {input.manifest} --hw {input.hw} --sim {input.sim}"
        " --out-scores {output.scores} --out-table results/tables/paired"
        " --out-agreement results/tables/paired_agreement --out-kc {output.kc} > {log} 2>&1"


localrules:
    hardware_manifest,
    hardware_merge_report,
