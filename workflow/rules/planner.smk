# CoralPlan planner stage: tiny base, one LoRA adapter per (setting, seed),
# predictions of every model and control, scores, Table I and the probes.
from coralplan.planner import targets as PT

P_CFG = config["planner"]
P_THREADS = P_CFG["threads"]
P_DIR = PT.PLANNER_DIR
P_BASE = PT.base_dir(config)
P_SPLITS = P_CFG["eval_splits"]
P_CF_SPLIT = P_CFG["counterfactual"]["split"]
P_SPLIT_FILES = sorted(
    {f"{PT.SPLITS_DIR}/{s}.parquet" for s in [*P_SPLITS, P_CF_SPLIT]}
)
P_INFER = json.dumps(PT.inference_options(config), sort_keys=True)
P_TABLE_CFG = json.dumps({"data": config["data"], "planner": P_CFG}, sort_keys=True)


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
        corpus=f"{PT.PRETRAIN_DIR}/corpus.parquet",
        images=directory(f"{PT.PRETRAIN_DIR}/images"),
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
        out_dir=lambda wc: PT.PRETRAIN_DIR,
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.planner --threads {threads}"
        " pretrain-data --pretrain-json {params.cfg:q} --out-dir {params.out_dir} > {log} 2>&1"


rule planner_pretrain:
    input:
        corpus=f"{PT.PRETRAIN_DIR}/corpus.parquet",
        images=f"{PT.PRETRAIN_DIR}/images",
    output:
        directory(PT.TINY_BASE_DIR),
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
        "python -m coralplan.planner --threads {threads} pretrain --corpus {input.corpus}"
        " --sizes-json {params.sizes:q} --pretrain-json {params.cfg:q} --out-dir {output}"
        " > {log} 2>&1"


rule planner_majority:
    input:
        train=f"{PT.SPLITS_DIR}/train.parquet",
    output:
        f"{PT.ADAPTERS_DIR}/majority/plan.json",
    log:
        "results/logs/planner/majority.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    shell:
        "python -m coralplan.planner majority --train {input.train} --out {output} > {log} 2>&1"


rule planner_train:
    input:
        base=P_BASE,
        train=f"{PT.SPLITS_DIR}/train.parquet",
        physical=f"{PT.SPLITS_DIR}/physical.parquet",
    output:
        adapter=f"{PT.ADAPTERS_DIR}/{{setting}}/seed{{seed}}/adapter_model.safetensors",
        config=f"{PT.ADAPTERS_DIR}/{{setting}}/seed{{seed}}/adapter_config.json",
        resolved=f"{PT.ADAPTERS_DIR}/{{setting}}/seed{{seed}}/resolved_config.json",
    log:
        "results/logs/planner/train_{setting}_seed{seed}.log",
    benchmark:
        "results/benchmarks/planner/train/{setting}-seed{seed}.tsv"
    wildcard_constraints:
        setting="full|instruction_only|image_only",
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
        out_dir=f"{PT.ADAPTERS_DIR}/{{setting}}/seed{{seed}}",
    shell:
        "python -m coralplan.planner --threads {threads} train --base-dir {input.base}"
        " --train {input.train} --physical {input.physical} --data-root {params.data_root}"
        " --setting {wildcards.setting} --seed {wildcards.seed}"
        " --train-json {params.train:q} --lora-json {params.lora:q}"
        " --out-dir {params.out_dir} > {log} 2>&1"


rule planner_predict_full:
    input:
        base=P_BASE,
        adapter=f"{PT.ADAPTERS_DIR}/full/seed{{seed}}/adapter_model.safetensors",
        splits=P_SPLIT_FILES,
    output:
        preds=expand(
            f"{P_DIR}/predictions/full-seed{{{{seed}}}}{{shuffle}}/{{split}}.parquet",
            shuffle=["", *[f"-shuffle{s}" for s in P_CFG["shuffle_seeds"]]],
            split=P_SPLITS,
        ),
        probes=f"{P_DIR}/counterfactual/full-seed{{seed}}.parquet",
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
        adapters_dir=lambda wc: PT.ADAPTERS_DIR,
        splits_dir=lambda wc: PT.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        infer=P_INFER,
        data_root=lambda wc: PT.data_root(config),
        splits=" ".join(P_SPLITS),
        shuffles=" ".join(map(str, P_CFG["shuffle_seeds"])),
        cf=P_CFG["counterfactual"],
    shell:
        "python -m coralplan.planner --threads {threads} predict --base-dir {input.base}"
        " --adapters-dir {params.adapters_dir} --setting full --seed {wildcards.seed}"
        " --splits-dir {params.splits_dir} --data-root {params.data_root} --splits {params.splits}"
        " --shuffle-seeds {params.shuffles} --counterfactual-split {params.cf[split]}"
        " --counterfactual-seed {params.cf[seed]} --infer-json {params.infer:q}"
        " --out-root {params.out_root} > {log} 2>&1"


rule planner_predict:
    input:
        base=P_BASE,
        adapter=f"{PT.ADAPTERS_DIR}/{{setting}}/seed{{seed}}/adapter_model.safetensors",
        splits=P_SPLIT_FILES,
    output:
        preds=expand(
            f"{P_DIR}/predictions/{{{{setting}}}}-seed{{{{seed}}}}/{{split}}.parquet",
            split=P_SPLITS,
        ),
        probes=f"{P_DIR}/counterfactual/{{setting}}-seed{{seed}}.parquet",
    log:
        "results/logs/planner/predict_{setting}_seed{seed}.log",
    benchmark:
        "results/benchmarks/planner/predict/{setting}-seed{seed}.tsv"
    wildcard_constraints:
        setting="instruction_only|image_only",
    conda:
        "../envs/coralplan.yaml"
    threads: P_THREADS
    resources:
        mem_mb=P_CFG["resources"]["predict_mem_mb"],
        runtime=P_CFG["resources"]["predict_runtime"],
    params:
        adapters_dir=lambda wc: PT.ADAPTERS_DIR,
        splits_dir=lambda wc: PT.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        infer=P_INFER,
        data_root=lambda wc: PT.data_root(config),
        splits=" ".join(P_SPLITS),
        cf=P_CFG["counterfactual"],
    shell:
        "python -m coralplan.planner --threads {threads} predict --base-dir {input.base}"
        " --adapters-dir {params.adapters_dir} --setting {wildcards.setting}"
        " --seed {wildcards.seed} --splits-dir {params.splits_dir}"
        " --data-root {params.data_root} --splits {params.splits}"
        " --counterfactual-split {params.cf[split]}"
        " --counterfactual-seed {params.cf[seed]} --infer-json {params.infer:q}"
        " --out-root {params.out_root} > {log} 2>&1"


rule planner_rules_predict:
    input:
        splits=P_SPLIT_FILES,
        plan=lambda wc: (
            [f"{PT.ADAPTERS_DIR}/majority/plan.json"] if wc.kind == "majority" else []
        ),
    output:
        expand(f"{P_DIR}/predictions/{{{{kind}}}}/{{split}}.parquet", split=P_SPLITS),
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
        adapters_dir=lambda wc: PT.ADAPTERS_DIR,
        splits_dir=lambda wc: PT.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        splits=" ".join(P_SPLITS),
    shell:
        "python -m coralplan.planner predict-rules --kind {wildcards.kind}"
        " --adapters-dir {params.adapters_dir} --splits-dir {params.splits_dir}"
        " --splits {params.splits} --out-root {params.out_root} > {log} 2>&1"


rule planner_score:
    input:
        PT.prediction_files(config),
    output:
        f"{P_DIR}/scores.parquet",
    log:
        "results/logs/planner/score.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        splits_dir=lambda wc: PT.SPLITS_DIR,
        out_root=lambda wc: P_DIR,
        cfg=P_TABLE_CFG,
    shell:
        "python -m coralplan.planner score --config-json {params.cfg:q}"
        " --splits-dir {params.splits_dir} --out-root {params.out_root} --out {output} > {log} 2>&1"


rule planner_table:
    input:
        f"{P_DIR}/scores.parquet",
    output:
        tex=f"{PT.TABLES_DIR}/planning.tex",
        md=f"{PT.TABLES_DIR}/planning.md",
        csv=report(
            f"{PT.TABLES_DIR}/planning.csv",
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
        cfg=P_TABLE_CFG,
    shell:
        "python -m coralplan.planner table --scores {input} --config-json {params.cfg:q}"
        " --stem {params.stem} > {log} 2>&1"


rule planner_counterfactual_table:
    input:
        PT.counterfactual_files(config),
    output:
        multiext(f"{PT.TABLES_DIR}/counterfactual", ".tex", ".md", ".csv"),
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
        cfg=P_TABLE_CFG,
    shell:
        "python -m coralplan.planner counterfactual --inputs {input} --config-json {params.cfg:q}"
        " --stem {params.stem} > {log} 2>&1"


rule planner_diagnostics:
    input:
        scores=f"{P_DIR}/scores.parquet",
        base=P_BASE,
        splits=sorted(
            {f"{PT.SPLITS_DIR}/{s}.parquet" for s in ["train", "test", *P_SPLITS]}
        ),
    output:
        multiext(f"{PT.TABLES_DIR}/planner_diagnostics", ".tex", ".md", ".csv"),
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
        splits_dir=lambda wc: PT.SPLITS_DIR,
        data_root=lambda wc: PT.data_root(config),
        tiny_seed=(
            f"--tiny-seed {P_CFG['tiny']['seed']}" if P_CFG["base"] == "tiny" else ""
        ),
        cfg=P_TABLE_CFG,
    shell:
        "python -m coralplan.planner --threads {threads} diagnostics --scores {input.scores}"
        " --splits-dir {params.splits_dir} --data-root {params.data_root}"
        " --base-dir {input.base} {params.tiny_seed} --stem {params.stem}"
        " --config-json {params.cfg:q} > {log} 2>&1"
