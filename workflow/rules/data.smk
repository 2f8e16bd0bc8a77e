# CoralVLM data stage: records (procedural generator or a release), wild
# screening, the balanced stratified split and the dHash near-duplicate check.
from coralplan.planner.targets import pretrain_corpus_files


rule data_records:
    output:
        records="results/data/records.parquet",
        images=directory("results/data/images"),
    log:
        "results/logs/data/records.log",
    benchmark:
        "results/benchmarks/data/records.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    params:
        # Only what the records depend on: a new split seed does not regenerate them.
        cfg=json.dumps(records_config(config), sort_keys=True),
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.data --threads {threads} records"
        " --config-json {params.cfg:q} --out-dir results/data > {log} 2>&1"


rule data_splits:
    input:
        records="results/data/records.parquet",
    output:
        splits=expand("results/data/splits/{split}.parquet", split=SPLIT_NAMES),
        excluded="results/data/excluded_wild.csv",
        md="results/data/split_report.md",
        csv=report(
            "results/data/split_report.csv",
            caption="../report/split_report.rst",
            category="Data",
        ),
        tex="results/data/split_report.tex",
    log:
        "results/logs/data/splits.log",
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=json.dumps(config["data"], sort_keys=True),
    shell:
        "python -m coralplan.data splits --records {input.records}"
        " --config-json {params.cfg:q} --out-dir results/data > {log} 2>&1"


rule data_dhash:
    input:
        records="results/data/records.parquet",
        splits=expand(
            "results/data/splits/{split}.parquet", split=["train", "val", "test"]
        ),
        # The tiny base's pretraining images are checked against the test split too.
        pretrain=pretrain_corpus_files(config),
    output:
        hashes="results/data/dhash.parquet",
        near="results/data/near_duplicates.csv",
        histogram="results/data/dhash_histogram.csv",
        md="results/data/dhash_report.md",
        csv=report(
            "results/data/dhash_report.csv",
            caption="../report/split_report.rst",
            category="Data",
        ),
        tex="results/data/dhash_report.tex",
    log:
        "results/logs/data/dhash.log",
    benchmark:
        "results/benchmarks/data/dhash.tsv"
    conda:
        "../envs/coralplan.yaml"
    threads: 1
    params:
        cfg=json.dumps(config["data"], sort_keys=True),
        pretrain=lambda wc, input: (
            f"--pretrain-corpus {input.pretrain}" if input.pretrain else ""
        ),
    shell:
        "python -m coralplan.data dhash --data-root results/data --splits-dir results/data/splits"
        " {params.pretrain} --config-json {params.cfg:q} --out-dir results/data > {log} 2>&1"
