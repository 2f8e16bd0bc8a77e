# CoralVLM data stage: records (procedural generator or a release), wild
# screening, the balanced stratified split and the dHash near-duplicate check.
from coralplan import layout as L
from coralplan.data import targets as DT
from coralplan.planner.targets import pretrain_corpus_files


rule data_records:
    output:
        records=L.RECORDS,
        images=directory(f"{L.DATA_DIR}/images"),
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
        cfg=json.dumps(DT.job_config(config, "records"), sort_keys=True),
        out_dir=lambda wc, output: os.path.dirname(output.records),
    shell:
        "MUJOCO_GL=${{MUJOCO_GL:-egl}} python -m coralplan.data --threads {threads} records"
        " --config-json {params.cfg:q} --out-dir {params.out_dir:q} > {log:q} 2>&1"


rule data_splits:
    input:
        records=L.RECORDS,
    output:
        splits=[L.split_file(s) for s in L.SPLIT_NAMES],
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
        cfg=json.dumps(DT.job_config(config, "splits"), sort_keys=True),
        out_dir=lambda wc, output: os.path.dirname(output.md),
    shell:
        "python -m coralplan.data splits --records {input.records:q}"
        " --config-json {params.cfg:q} --out-dir {params.out_dir:q} > {log:q} 2>&1"


rule data_dhash:
    input:
        records=L.RECORDS,
        splits=[L.split_file(s) for s in ("train", "val", "test")],
        # The tiny base's pretraining images are checked against the test split too.
        pretrain=pretrain_corpus_files(config),
    output:
        hashes=L.DHASH,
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
        cfg=json.dumps(DT.job_config(config, "dhash"), sort_keys=True),
        pretrain=lambda wc, input: (
            ["--pretrain-corpus", *input.pretrain] if input.pretrain else []
        ),
        # The images lie under the data folder, beside the records.
        data_root=lambda wc, input: os.path.dirname(input.records),
        splits_dir=lambda wc, input: os.path.dirname(input.splits[0]),
        out_dir=lambda wc, output: os.path.dirname(output.hashes),
    shell:
        "python -m coralplan.data dhash --data-root {params.data_root:q} --splits-dir {params.splits_dir:q}"
        " {params.pretrain:q} --config-json {params.cfg:q} --out-dir {params.out_dir:q} > {log:q} 2>&1"
