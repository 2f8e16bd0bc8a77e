# CoralPlan planner stage: tiny base, one LoRA adapter per (setting, seed),
# predictions of every model and control, scores, Table I and the probes.
from coralplan import layout as L
from coralplan.planner import targets as PT

P_CFG = config["planner"]
P_THREADS = P_CFG["threads"]
P_DIR = L.PLANNER_DIR
P_BASE = PT.base_dir(config)
P_SPLITS = P_CFG["eval_splits"]
P_CF_SPLIT = P_CFG["counterfactual"]["split"]
P_CF_SEED = P_CFG["counterfactual"]["seed"]
P_SPLIT_FILES = sorted({L.split_file(s) for s in [*P_SPLITS, P_CF_SPLIT]})
P_INFER = json.dumps(PT.inference_options(config), sort_keys=True)
# One adapter's folder (wildcards lora_setting, seed).
P_ADAPTER = L.adapter_dir("{lora_setting}", "{seed}")
# Tables and probes get the planner keys they read (planner.targets.job_config).
P_JOB = {
    job: json.dumps(PT.job_config(config, job), sort_keys=True)
    for job in ("score", "table", "counterfactual", "probes", "diagnostics")
}


wildcard_constraints:
    seed=r"\d+",


localrules:
    planner_majority,
    planner_rules_predict,
    planner_score,
    planner_table,
    planner_counterfactual_table,


rule planner_pretrain_data:
    output:
        corpus=f"{L.PRETRAIN_DIR}/corpus.parquet",
        images=directory(f"{L.PRETRAIN_DIR}/images"),
        tissue=directory(f"{L.PRETRAIN_DIR}/tissue"),
    log:
        "results/logs/planner/pretrain_data.log",
    benchmark:
        "results/benchmarks/planner/pretrain_data.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        cfg=json.dumps(PT.pretrain_data_config(config), sort_keys=True),
        out_dir=lambda wc: L.PRETRAIN_DIR,
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.planner --threads {threads}"
        " pretrain-data --pretrain-json {params.cfg:q} --out-dir {params.out_dir:q} > {log:q} 2>&1"


rule planner_pretrain:
    input:
        corpus=f"{L.PRETRAIN_DIR}/corpus.parquet",
        images=f"{L.PRETRAIN_DIR}/images",
        tissue=f"{L.PRETRAIN_DIR}/tissue",
    output:
        directory(L.TINY_BASE_DIR),
    log:
        "results/logs/planner/pretrain.log",
    benchmark:
        "results/benchmarks/planner/pretrain.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: P_CFG["pretrain"]["threads"]
    resources:
        mem_mb=3000,
        runtime=20,
    params:
        sizes=json.dumps(P_CFG["tiny"], sort_keys=True),
        cfg=json.dumps(PT.pretrain_train_config(config), sort_keys=True),
    shell:
        "python -m coralplan.planner --threads {threads} pretrain --corpus {input.corpus:q}"
        " --sizes-json {params.sizes:q} --pretrain-json {params.cfg:q} --out-dir {output:q}"
        " > {log:q} 2>&1"


rule planner_majority:
    input:
        train=L.split_file("train"),
    output:
        L.majority_plan(),
    log:
        "results/logs/planner/majority.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    shell:
        "python -m coralplan.planner majority --train {input.train:q} --out {output:q} > {log:q} 2>&1"


rule planner_train:
    input:
        base=P_BASE,
        train=L.split_file("train"),
        physical=L.split_file("physical"),
    output:
        adapter=f"{P_ADAPTER}/adapter_model.safetensors",
        config=f"{P_ADAPTER}/adapter_config.json",
        resolved=f"{P_ADAPTER}/resolved_config.json",
    log:
        "results/logs/planner/train_{lora_setting}_seed{seed}.log",
    benchmark:
        "results/benchmarks/planner/train/{lora_setting}-seed{seed}.tsv"
    wildcard_constraints:
        lora_setting="full|instruction_only|image_only",
    conda:
        "../envs/coralplan.yaml"
    threads: P_THREADS
    resources:
        mem_mb=P_CFG["resources"]["train_mem_mb"],
        runtime=P_CFG["resources"]["train_runtime"],
    params:
        train=json.dumps(
            {**P_CFG["train"], "compute": P_CFG["compute"]}, sort_keys=True
        ),
        lora=json.dumps(P_CFG["lora"], sort_keys=True),
        data_root=lambda wc: PT.data_root(config),
        out_dir=P_ADAPTER,
    shell:
        "python -m coralplan.planner --threads {threads} train --base-dir {input.base:q}"
        " --train {input.train:q} --physical {input.physical:q} --data-root {params.data_root:q}"
        " --setting {wildcards.lora_setting:q} --seed {wildcards.seed:q}"
        " --train-json {params.train:q} --lora-json {params.lora:q}"
        " --out-dir {params.out_dir:q} > {log:q} 2>&1"


rule planner_predict_full:
    input:
        base=P_BASE,
        adapter=f"{L.adapter_dir('full', '{seed}')}/adapter_model.safetensors",
        splits=P_SPLIT_FILES,
    output:
        preds=[
            L.prediction_file(model, split)
            for model in PT.full_model_names("{seed}", P_CFG["shuffle_seeds"])
            for split in P_SPLITS
        ],
        probes=L.counterfactual_file(PT.adapter_name("full", "{seed}")),
    log:
        "results/logs/planner/predict_full_seed{seed}.log",
    benchmark:
        "results/benchmarks/planner/predict_full/seed{seed}.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: P_THREADS
    resources:
        mem_mb=P_CFG["resources"]["predict_mem_mb"],
        runtime=P_CFG["resources"]["predict_runtime"],
    params:
        adapters_dir=lambda wc: L.ADAPTERS_DIR,
        splits_dir=lambda wc: L.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        infer=P_INFER,
        data_root=lambda wc: PT.data_root(config),
        splits=list(P_SPLITS),
        shuffles=[str(s) for s in P_CFG["shuffle_seeds"]],
        cf_split=P_CF_SPLIT,
        cf_seed=P_CF_SEED,
    shell:
        "python -m coralplan.planner --threads {threads} predict --base-dir {input.base:q}"
        " --adapters-dir {params.adapters_dir:q} --setting full --seed {wildcards.seed:q}"
        " --splits-dir {params.splits_dir:q} --data-root {params.data_root:q} --splits {params.splits:q}"
        " --shuffle-seeds {params.shuffles:q} --counterfactual-split {params.cf_split:q}"
        " --counterfactual-seed {params.cf_seed:q} --infer-json {params.infer:q}"
        " --out-root {params.out_root:q} > {log:q} 2>&1"


rule planner_predict:
    input:
        base=P_BASE,
        adapter=f"{P_ADAPTER}/adapter_model.safetensors",
        splits=P_SPLIT_FILES,
    output:
        preds=[
            L.prediction_file(PT.adapter_name("{lora_setting}", "{seed}"), s)
            for s in P_SPLITS
        ],
        probes=L.counterfactual_file(PT.adapter_name("{lora_setting}", "{seed}")),
    log:
        "results/logs/planner/predict_{lora_setting}_seed{seed}.log",
    benchmark:
        "results/benchmarks/planner/predict/{lora_setting}-seed{seed}.tsv"
    wildcard_constraints:
        lora_setting="instruction_only|image_only",
    conda:
        "../envs/coralplan.yaml"
    threads: P_THREADS
    resources:
        mem_mb=P_CFG["resources"]["predict_mem_mb"],
        runtime=P_CFG["resources"]["predict_runtime"],
    params:
        adapters_dir=lambda wc: L.ADAPTERS_DIR,
        splits_dir=lambda wc: L.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        infer=P_INFER,
        data_root=lambda wc: PT.data_root(config),
        splits=list(P_SPLITS),
        cf_split=P_CF_SPLIT,
        cf_seed=P_CF_SEED,
    shell:
        "python -m coralplan.planner --threads {threads} predict --base-dir {input.base:q}"
        " --adapters-dir {params.adapters_dir:q} --setting {wildcards.lora_setting:q}"
        " --seed {wildcards.seed:q} --splits-dir {params.splits_dir:q}"
        " --data-root {params.data_root:q} --splits {params.splits:q}"
        " --counterfactual-split {params.cf_split:q}"
        " --counterfactual-seed {params.cf_seed:q} --infer-json {params.infer:q}"
        " --out-root {params.out_root:q} > {log:q} 2>&1"


rule planner_rules_predict:
    input:
        splits=P_SPLIT_FILES,
        plan=lambda wc: ([L.majority_plan()] if wc.kind == "majority" else []),
    output:
        [L.prediction_file("{kind}", s) for s in P_SPLITS],
    log:
        "results/logs/planner/predict_{kind}.log",
    wildcard_constraints:
        kind="majority|keyword",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        adapters_dir=lambda wc: L.ADAPTERS_DIR,
        splits_dir=lambda wc: L.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        splits=list(P_SPLITS),
    shell:
        "python -m coralplan.planner predict-rules --kind {wildcards.kind:q}"
        " --adapters-dir {params.adapters_dir:q} --splits-dir {params.splits_dir:q}"
        " --splits {params.splits:q} --out-root {params.out_root:q} > {log:q} 2>&1"


rule planner_score:
    input:
        PT.prediction_files(config),
    output:
        L.PLANNER_SCORES,
    log:
        "results/logs/planner/score.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        splits_dir=lambda wc: L.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        cfg=P_JOB["score"],
    shell:
        "python -m coralplan.planner score --config-json {params.cfg:q}"
        " --splits-dir {params.splits_dir:q} --out-root {params.out_root:q} --out {output:q} > {log:q} 2>&1"


rule planner_table:
    input:
        L.PLANNER_SCORES,
    output:
        tex=f"{L.TABLES_DIR}/planning.tex",
        md=f"{L.TABLES_DIR}/planning.md",
        csv=report(
            f"{L.TABLES_DIR}/planning.csv",
            caption="../report/table_planning.rst",
            category="Tables",
        ),
    log:
        "results/logs/planner/table.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        stem=lambda wc, output: os.path.splitext(output.tex)[0],
        cfg=P_JOB["table"],
    shell:
        "python -m coralplan.planner table --scores {input:q} --config-json {params.cfg:q}"
        " --stem {params.stem:q} > {log:q} 2>&1"


rule planner_counterfactual_table:
    input:
        PT.counterfactual_files(config),
    output:
        multiext(L.table_stem("counterfactual"), ".tex", ".md", ".csv"),
    log:
        "results/logs/planner/counterfactual.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        stem=lambda wc, output: os.path.splitext(output[0])[0],
        cfg=P_JOB["counterfactual"],
    shell:
        "python -m coralplan.planner counterfactual --inputs {input:q} --config-json {params.cfg:q}"
        " --stem {params.stem:q} > {log:q} 2>&1"


rule planner_probes:
    input:
        base=P_BASE,
        splits=[L.split_file("train"), L.split_file("test")],
    output:
        L.PLANNER_PROBES,
    log:
        "results/logs/planner/probes.log",
    benchmark:
        "results/benchmarks/planner/probes.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: P_THREADS
    resources:
        mem_mb=P_CFG["resources"]["predict_mem_mb"],
        runtime=15,
    params:
        splits_dir=lambda wc: L.SPLITS_DIR,
        data_root=lambda wc: PT.data_root(config),
        tiny_seed=(
            ["--tiny-seed", str(P_CFG["tiny"]["seed"])]
            if P_CFG["base"] == "tiny"
            else []
        ),
        cfg=P_JOB["probes"],
    shell:
        "python -m coralplan.planner --threads {threads} probes"
        " --splits-dir {params.splits_dir:q} --data-root {params.data_root:q}"
        " --base-dir {input.base:q} {params.tiny_seed:q} --out {output:q}"
        " --config-json {params.cfg:q} > {log:q} 2>&1"


rule planner_diagnostics:
    input:
        scores=L.PLANNER_SCORES,
        probes=L.PLANNER_PROBES,
        base=P_BASE,
        splits=sorted({L.split_file(s) for s in ["train", "test", *P_SPLITS]}),
        adapters=PT.heldout_adapter_files(config),
    output:
        multiext(L.table_stem("planner_diagnostics"), ".tex", ".md", ".csv"),
    log:
        "results/logs/planner/diagnostics.log",
    benchmark:
        "results/benchmarks/planner/diagnostics.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: P_THREADS
    resources:
        mem_mb=P_CFG["resources"]["predict_mem_mb"],
        runtime=15,
    params:
        stem=lambda wc, output: os.path.splitext(output[0])[0],
        splits_dir=lambda wc: L.SPLITS_DIR,
        data_root=lambda wc: PT.data_root(config),
        cfg=P_JOB["diagnostics"],
        adapters_dir=lambda wc: L.ADAPTERS_DIR,
    shell:
        "python -m coralplan.planner --threads {threads} diagnostics --scores {input.scores:q}"
        " --probes {input.probes:q}"
        " --splits-dir {params.splits_dir:q} --data-root {params.data_root:q}"
        " --base-dir {input.base:q} --stem {params.stem:q}"
        " --adapters-dir {params.adapters_dir:q}"
        " --config-json {params.cfg:q} > {log:q} 2>&1"
