"""Entry points of the planner stage: `python -m coralplan.planner <command> ...`."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

from coralplan import layout
from coralplan.commands import Commands, json_object, threads
from coralplan.io import atomic_dir, read_parquet, write_json, write_parquet
from coralplan.planner import api
from coralplan.planner.controls import majority_plan
from coralplan.planner.data import (
    counterfactual_pairs,
    read_split,
    scorable,
    shuffled_images,
    training_records,
)
from coralplan.planner.diagnostics import write_diagnostics, write_probes
from coralplan.planner.model import build_tiny_base, setting_uses_image
from coralplan.planner.predict import parsed_table, run_planner
from coralplan.planner.pretrain import pretrain_model, write_corpus
from coralplan.planner.scores import score_all, write_counterfactual_table, write_planning_table
from coralplan.planner.targets import adapter_name, shuffle_name
from coralplan.planner.train import train_adapter
from coralplan.runtime import pin_threads

log = logging.getLogger("coralplan.planner")


def _threads(args) -> None:
    pin_threads(threads(args))
    import torch  # noqa: F401 (imported now so that pin_threads pins it)

    pin_threads(threads(args))  # now torch is imported: pin it, deterministic kernels


def cmd_pretrain_data(args) -> None:
    _threads(args)
    cfg = args.pretrain_json
    frame = write_corpus(cfg, args.out_dir)
    log.info("pretraining corpus: %s", frame["kind"].value_counts().to_dict())


def cmd_pretrain(args) -> None:
    """The tiny base: tokenizer on the pretraining corpus, random init, pretraining."""
    _threads(args)
    sizes = args.sizes_json
    cfg = args.pretrain_json
    corpus = read_parquet(args.corpus)
    root = Path(args.corpus).parent
    out = Path(args.out_dir)
    with atomic_dir(out) as tmp:
        summary = build_tiny_base(
            list(corpus["text"]),
            sizes,
            tmp,
            train=lambda model, proc: pretrain_model(model, proc, corpus, root, cfg),
        )
        # Wall times (every *seconds key) go to the log only: the base folder must be
        # byte-reproducible.
        kept = {k: v for k, v in summary.items() if not k.endswith("seconds")}
        write_json(tmp / "pretrain_summary.json", {"sizes": sizes, "pretrain": cfg, **kept})
    log.info("pretrained tiny base written to %s: %s", out, json.dumps(summary))


def cmd_majority(args) -> None:
    plan = majority_plan(read_split(args.train))
    log.info("majority plan of %s: %s", args.train, plan)
    write_json(args.out, plan)


def cmd_train(args) -> None:
    _threads(args)
    records = training_records(read_split(args.train), read_split(args.physical))
    train_cfg = args.train_json
    lora_cfg = args.lora_json
    resolved = {
        "base": args.base_dir,
        "train": train_cfg,
        "lora": lora_cfg,
        "threads": threads(args),
        "training_records": int(len(records)),
    }
    train_adapter(
        base_dir=args.base_dir,
        records=records,
        data_root=args.data_root,
        setting=args.setting,
        seed=args.seed,
        train_cfg=train_cfg,
        lora_cfg=lora_cfg,
        out_dir=args.out_dir,
        resolved=resolved,
    )


def cmd_predict(args) -> None:
    """All predictions of one adapter: its splits, shuffles (full) and probes."""
    _threads(args)
    infer = args.infer_json
    spec = {"name": adapter_name(args.setting, args.seed), "kind": "adapter"}
    spec.update(setting=args.setting, seed=args.seed)
    planner = api.load_planner(
        spec,
        args.base_dir,
        args.adapters_dir,
        **infer,
    )
    use_image = setting_uses_image(args.setting)
    meta = {"planner": {"setting": args.setting, "seed": args.seed, **infer}}
    loaded: dict = {}  # image path -> array, for every run_planner call of this job
    for split in args.splits:
        frame = scorable(read_split(layout.split_file(split, args.splits_dir)))
        texts = run_planner(planner, frame, args.data_root, use_image, loaded)
        out = layout.prediction_file(spec["name"], split, args.out_root)
        write_parquet(out, parsed_table(frame["record_id"], texts), metadata=meta)
        if args.setting == "full":
            for s in args.shuffle_seeds:
                # The split's name salts the draw so test and wild get unrelated shuffles.
                shuffled = shuffled_images(frame, s, salt=_salt(split))
                texts = run_planner(planner, shuffled, args.data_root, True, loaded)
                table = parsed_table(shuffled["record_id"], texts)
                table.insert(1, "image_record", shuffled["image_record"].to_numpy())
                name = shuffle_name(args.seed, s)
                write_parquet(layout.prediction_file(name, split, args.out_root), table, meta)
    if args.counterfactual_split:
        frame = scorable(read_split(layout.split_file(args.counterfactual_split, args.splits_dir)))
        pairs = counterfactual_pairs(frame, args.counterfactual_seed)
        texts = run_planner(planner, pairs, args.data_root, use_image, loaded)
        table = parsed_table(pairs["record_id"], texts)
        for col in ("probe", "image_record", "instruction_record"):
            table[col] = pairs[col].to_numpy()
        table["image_primitive"] = pairs["image_primitive"].to_numpy()
        table["instruction_primitive"] = pairs["instruction_primitive"].to_numpy()
        out = layout.counterfactual_file(spec["name"], args.out_root)
        write_parquet(out, table, metadata=meta)


def _salt(split: str) -> int:
    return int.from_bytes(split.encode()[:8], "little")


def cmd_predict_rules(args) -> None:
    planner = api.load_planner({"name": args.kind, "kind": args.kind}, None, args.adapters_dir)
    for split in args.splits:
        frame = scorable(read_split(layout.split_file(split, args.splits_dir)))
        texts = planner.predict([None] * len(frame), list(frame["instruction"]))
        out = layout.prediction_file(args.kind, split, args.out_root)
        write_parquet(
            out, parsed_table(frame["record_id"], texts), {"planner": {"kind": args.kind}}
        )


def cmd_score(args) -> None:
    score_all(args.config, args.splits_dir, args.out_root, args.out)


def cmd_table(args) -> None:
    write_planning_table(args.scores, args.stem, args.config)


def cmd_probes(args) -> None:
    _threads(args)
    write_probes(
        splits_dir=args.splits_dir,
        data_root=args.data_root,
        base_dir=args.base_dir,
        tiny_seed=args.tiny_seed,
        config=args.config,
        out=args.out,
    )


def cmd_diagnostics(args) -> None:
    _threads(args)
    write_diagnostics(
        scores_path=args.scores,
        probes_path=args.probes,
        splits_dir=args.splits_dir,
        data_root=args.data_root,
        base_dir=args.base_dir,
        stem=args.stem,
        config=args.config,
        adapters_dir=args.adapters_dir,
    )


def cmd_counterfactual(args) -> None:
    write_counterfactual_table(args.inputs, args.stem, args.config)


COMMANDS = Commands("planner")

p = COMMANDS.add("pretrain-data", cmd_pretrain_data, "render and write the pretraining corpus")
p.add_argument("--pretrain-json", type=json_object, required=True)
p.add_argument("--out-dir", required=True)

p = COMMANDS.add("pretrain", cmd_pretrain, "build and pretrain the tiny Qwen2.5-VL base")
p.add_argument("--corpus", required=True)
p.add_argument("--sizes-json", type=json_object, required=True)
p.add_argument("--pretrain-json", type=json_object, required=True)
p.add_argument("--out-dir", required=True)

p = COMMANDS.add("majority", cmd_majority, "per-slot majority plan of the training split")
p.add_argument("--train", required=True)
p.add_argument("--out", required=True)

p = COMMANDS.add("train", cmd_train, "LoRA adapter of one setting and seed")
for name in ("--base-dir", "--train", "--physical", "--data-root", "--setting"):
    p.add_argument(name, required=True)
p.add_argument("--seed", type=int, required=True)
p.add_argument("--train-json", type=json_object, required=True)
p.add_argument("--lora-json", type=json_object, required=True)
p.add_argument("--out-dir", required=True)

p = COMMANDS.add("predict", cmd_predict, "predictions, shuffles and probes of one adapter")
for name in ("--base-dir", "--adapters-dir", "--setting", "--splits-dir", "--data-root"):
    p.add_argument(name, required=True)
p.add_argument("--seed", type=int, required=True)
p.add_argument("--splits", nargs="+", required=True)
p.add_argument("--shuffle-seeds", type=int, nargs="*", default=[])
p.add_argument("--counterfactual-split", default="")
p.add_argument("--counterfactual-seed", type=int, default=0)
p.add_argument("--infer-json", type=json_object, required=True)
p.add_argument("--out-root", required=True)

p = COMMANDS.add("predict-rules", cmd_predict_rules, "majority / keyword predictions")
p.add_argument("--kind", choices=["majority", "keyword"], required=True)
p.add_argument("--adapters-dir", required=True)
p.add_argument("--splits-dir", required=True)
p.add_argument("--splits", nargs="+", required=True)
p.add_argument("--out-root", required=True)

p = COMMANDS.add("score", cmd_score, "one scored Parquet of every model and split", config=True)
p.add_argument("--splits-dir", required=True)
p.add_argument("--out-root", required=True)
p.add_argument("--out", required=True)

p = COMMANDS.add("table", cmd_table, "Table I from the scored Parquet", config=True)
p.add_argument("--scores", required=True)
p.add_argument("--stem", required=True)

p = COMMANDS.add("probes", cmd_probes, "linear probes of the frozen vision features", config=True)
for name in ("--splits-dir", "--data-root", "--base-dir", "--out"):
    p.add_argument(name, required=True)
p.add_argument("--tiny-seed", type=int, help="init seed of a tiny base (random-init probe)")

p = COMMANDS.add(
    "diagnostics", cmd_diagnostics, "per-slot accuracy, Exact ceiling, the probes", config=True
)
for name in ("--scores", "--probes", "--splits-dir", "--data-root", "--base-dir", "--stem"):
    p.add_argument(name, required=True)
p.add_argument("--adapters-dir", help="trained adapters (held-out phrasings); none: skipped")

p = COMMANDS.add("counterfactual", cmd_counterfactual, "counterfactual probe table", config=True)
p.add_argument("--inputs", nargs="+", required=True)
p.add_argument("--stem", required=True)
main = COMMANDS.main

if __name__ == "__main__":
    sys.exit(main())
