"""Benchmark: planner training samples/s, inference records/s, RSS (prints figures).

Targets on 2 cores (default config, tiny base): >= 60 training samples/s; the
whole offline stage (9 trainings, all predictions, controls and probes) in
<= 8 min; no job over 3 GiB RSS. Runs on fixture records of the real split
sizes (1432 train + 96 physical, 180 test, 87 wild; random tinted PNGs), with
the planner sizes of the chosen config. From the measured rates it also
projects the offline stage: training (the one-off encoding of every record plus the
steps), inference, and the start-up of each job (a fresh interpreter importing the
stack and loading the base, timed here). Usage:
`.venv/bin/python benchmarks/planner.py [--configfile config/ci.yaml] [--steps 40]
[--records 64] [--quick] [--pretrain-fraction 0.25]`. `--quick` shrinks everything for a
smoke test. The pretraining part renders and pretrains a fraction of the configured
corpus and projects the whole (target: <= 2 min on 2 cores).
"""

from __future__ import annotations

import argparse
import copy
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config  # noqa: E402


def rss_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def job_startup_seconds(base_dir: Path, threads: int) -> float:
    """Wall time of a fresh interpreter that imports the planner stack and loads the base."""
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]);"
        "from coralplan.runtime import pin_threads; pin_threads(int(sys.argv[3]));"
        "from coralplan.planner import model as M; import peft; M.load_base(sys.argv[2])"
    )
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code, str(REPO), str(base_dir), str(threads)],
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - t0


def adapter_job_seconds(root: Path, cfg: dict, threads: int) -> float:
    """Wall time of one real `planner train` job (the command the planner_train rule runs)
    on the fixture records with the configured recipe, from interpreter start to exit."""
    import json

    train_cfg = {**cfg["train"], "compute": cfg["compute"]}
    cmd = [
        *(sys.executable, "-m", "coralplan.planner", "--threads", str(threads), "train"),
        *("--base-dir", str(root / "base"), "--train", str(root / "splits/train.parquet")),
        *("--physical", str(root / "splits/physical.parquet"), "--data-root", str(root)),
        *("--setting", "full", "--seed", "42", "--train-json", json.dumps(train_cfg)),
        *("--lora-json", json.dumps(cfg["lora"]), "--out-dir", str(root / "job-adapter")),
    ]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=REPO)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--configfile")
    ap.add_argument("--steps", type=int, default=40, help="training steps to time")
    ap.add_argument("--records", type=int, default=64, help="records to time inference on")
    ap.add_argument("--quick", action="store_true", help="tiny smoke run")
    ap.add_argument(
        "--pretrain-fraction",
        type=float,
        default=0.25,
        help="share of the pretraining corpus to render and pretrain on (0: skip)",
    )
    args = ap.parse_args()
    config = load_config(args.configfile)
    cfg = config["planner"]
    threads = cfg["threads"]
    slots = max(1, (os.cpu_count() or 1) // threads)  # planner jobs Snakemake runs side by side

    from coralplan.runtime import pin_threads

    pin_threads(threads)
    import torch

    pin_threads(threads)
    from coralplan.planner import model as M
    from coralplan.planner.api import load_planner
    from coralplan.planner.data import read_split, shuffled_images, training_records
    from coralplan.planner.predict import run_planner
    from coralplan.planner.train import train_adapter
    from tests.planner.fixtures import make_splits

    sizes = {"train": 1432, "test": 180, "wild": 87, "physical": 96}
    if args.quick:
        sizes = {"train": 48, "test": 16, "wild": 8, "physical": 8}
        args.steps, args.records = 4, 16
        args.pretrain_fraction = min(args.pretrain_fraction, 0.02)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        make_splits(root, sizes, size=cfg["tiny"]["image_size"])
        records = training_records(
            read_split(root / "splits/train.parquet"), read_split(root / "splits/physical.parquet")
        )
        print(f"fixture records: {len(records)} training ({time.perf_counter() - t0:.1f} s)")
        t0 = time.perf_counter()
        M.build_tiny_base(list(records["instruction"]), cfg["tiny"], root / "base")
        print(f"tiny base build: {time.perf_counter() - t0:.1f} s")

        train_cfg = copy.deepcopy(cfg["train"])
        train_cfg.update(max_steps=args.steps, log_every=max(1, args.steps // 4))
        train_cfg["compute"] = cfg["compute"]
        summary = train_adapter(
            base_dir=root / "base",
            records=records,
            data_root=root,
            setting="full",
            seed=42,
            train_cfg=train_cfg,
            lora_cfg=cfg["lora"],
            out_dir=root / "adapters/full/seed42",
            resolved={},
        )
        train_rate = summary["samples"] / summary["seconds"]
        encode_s = summary["encode_seconds"]
        print(
            f"training: {summary['samples']} samples in {summary['seconds']:.1f} s = "
            f"{train_rate:.1f} samples/s (target >= 60), {threads} threads; one-off "
            f"encoding of {len(records)} records {encode_s:.1f} s"
        )
        adapter_job_s = adapter_job_seconds(root, cfg, threads)
        startup_s = job_startup_seconds(root / "base", threads)
        print(f"job start-up (interpreter, imports, base load): {startup_s:.1f} s")

        planner = load_planner(
            {"name": "bench", "kind": "adapter", "setting": "full", "seed": 42},
            root / "base",
            root / "adapters",
            constrained=cfg["constrained"],
            batch_size=cfg["inference"]["batch_size"],
            max_new_tokens=cfg["inference"]["max_new_tokens"],
            compute=cfg["compute"],
        )
        test = read_split(root / "splits/test.parquet").head(args.records)
        loaded: dict = {}
        t0 = time.perf_counter()
        run_planner(planner, test, root, use_image=True, loaded=loaded)
        infer_rate = len(test) / (time.perf_counter() - t0)
        print(
            f"inference: {len(test)} records = {infer_rate:.1f} records/s "
            f"(batch {cfg['inference']['batch_size']}, constrained={cfg['constrained']})"
        )
        # A prediction job shows the same split images again (shuffles, probes): those
        # passes read no image and run no vision tower (VisionCache, run_planner's `loaded`).
        t0 = time.perf_counter()
        run_planner(planner, shuffled_images(test, 0), root, use_image=True, loaded=loaded)
        repeat_rate = len(test) / (time.perf_counter() - t0)
        print(f"inference, a shuffle of the same images: {repeat_rate:.1f} records/s")
        step_overheads(planner, root / "base", records, root)

    n_seeds, n_set = len(cfg["seeds"]), len(cfg["settings"])
    epochs_samples = len(records) * cfg["train"]["epochs"]
    if cfg["train"]["max_steps"]:
        epochs_samples = min(epochs_samples, cfg["train"]["max_steps"] * cfg["train"]["batch_size"])
    print(
        f"one adapter job ({len(records)} records, {cfg['train']['epochs']} epochs), start to "
        f"exit: {adapter_job_s:.1f} s measured"
    )
    n_eval = 180 + 87
    per_seed = n_eval * (n_set + len(cfg["shuffle_seeds"])) + 2 * 180 * n_set
    train_s = n_seeds * n_set * (encode_s + epochs_samples / train_rate)
    infer_s = n_seeds * per_seed / infer_rate
    n_jobs = 1 + 2 * n_seeds * n_set  # base, one training and one prediction job per model
    startup_total = n_jobs * startup_s
    total = train_s + infer_s + startup_total
    print(
        f"projected offline stage ({n_seeds} seeds x {n_set} settings): training "
        f"{train_s / 60:.1f} min + inference {infer_s / 60:.1f} min + start-up of {n_jobs} "
        f"jobs {startup_total / 60:.1f} min = {total / 60:.1f} min of {threads}-thread jobs, "
        f"{total / slots / 60:.1f} min on {slots} job slot(s) of {os.cpu_count()} cores "
        "(target <= 8 min; measured with the full setting, the slowest of the three, and "
        "one job alone: jobs side by side slow each other a little)"
    )
    print(f"peak RSS of this process: {rss_gib():.2f} GiB (target <= 3 GiB per job)")
    if args.pretrain_fraction > 0:
        pretrain_benchmark(config, args.pretrain_fraction)
    del torch


def step_overheads(planner, base_dir: Path, records, data_root: Path) -> None:
    """Per-step costs the code avoids: the forward's M-RoPE loop (get_rope_index) on one
    training batch, which training replaces by positions computed once per example, and
    the constrained-decoding mask of one decoding step of a batch of 32."""
    import torch

    from coralplan.planner import model as M
    from coralplan.planner.data import load_images
    from coralplan.planner.train import collate_examples, encode_examples

    base, proc = M.load_base(base_dir)
    few = records.head(8)
    prompts = [proc.prompt("full", r.instruction, True) for r in few.itertuples()]
    examples = encode_examples(base, proc, load_images(few, data_root), prompts, ["{}"] * 8)
    inputs = collate_examples(proc, examples, base)
    n = 50
    t0 = time.perf_counter()
    for _ in range(n):
        base.model.get_rope_index(
            inputs["input_ids"],
            mm_token_type_ids=inputs["mm_token_type_ids"],
            image_grid_thw=inputs["image_grid_thw"],
            attention_mask=inputs["attention_mask"],
        )
    rope_ms = (time.perf_counter() - t0) / n * 1e3
    t0 = time.perf_counter()
    for _ in range(n):
        collate_examples(proc, examples, base)
    collate_ms = (time.perf_counter() - t0) / n * 1e3
    print(
        f"training step: get_rope_index {rope_ms:.2f} ms per batch of 8 (not run: positions "
        f"are computed once per example); collate with them {collate_ms:.2f} ms"
    )
    trie = planner.trie
    answer = proc.tokenizer(M.all_plan_answers()[0], add_special_tokens=False)["input_ids"]
    ids = torch.tensor([answer] * 32)
    vocab = len(proc.tokenizer)
    t0 = time.perf_counter()
    logits = M.ConstrainedPlanLogits(trie, prompt_len=0)
    for k in range(len(answer)):
        logits(ids[:, :k], torch.zeros(32, vocab))
    mask_ms = (time.perf_counter() - t0) / len(answer) * 1e3
    t0 = time.perf_counter()
    for k in range(len(answer)):  # what each step did before: walk every row from the root
        mask = torch.full((32, vocab), float("-inf"))
        for row in range(32):
            mask[row, trie.allowed(ids[row, :k].tolist())] = 0.0
    walk_ms = (time.perf_counter() - t0) / len(answer) * 1e3
    print(
        f"constrained decoding mask: {mask_ms:.2f} ms per step of a batch of 32 "
        f"(walking each row from the root: {walk_ms:.2f} ms)"
    )
    # Forwards of one decoded batch: forced trie runs go through one forward each, so a
    # batch takes fewer forwards than it decodes tokens (generate took one per token).
    batch = records.head(32)
    prompts = [proc.prompt("full", r.instruction, True) for r in batch.itertuples()]
    inputs = M.to_device(proc(load_images(batch, data_root), prompts), base)
    forwards = []
    hook = base.register_forward_pre_hook(lambda mod, args: forwards.append(1))
    t0 = time.perf_counter()
    with torch.no_grad():
        out = M.greedy_decode(
            base, inputs, max_new_tokens=64, eos_id=proc.eos_id, pad_id=proc.pad_id, trie=trie
        )
    decode_ms = (time.perf_counter() - t0) * 1e3
    hook.remove()
    print(
        f"constrained decoding of {len(batch)} records: {len(out[0])} tokens per row in "
        f"{len(forwards)} forwards, {decode_ms:.0f} ms (base model, no adapter)"
    )


def pretrain_benchmark(config: dict, fraction: float) -> None:
    """Render and pretrain a `fraction` of the configured corpus and project the whole
    (target: planner_pretrain <= 2 min on 2 cores). Runs with planner.pretrain.threads."""
    from coralplan.planner import model as M
    from coralplan.planner import targets as PT
    from coralplan.planner.pretrain import pretrain_model, write_corpus
    from coralplan.runtime import pin_threads

    full_data = PT.pretrain_data_config(config)
    data = {**full_data}
    data["images"] = max(8, int(full_data["images"] * fraction))
    data["texts"] = max(16, int(full_data["texts"] * fraction))
    train = PT.pretrain_train_config(config)
    pin_threads(config["planner"]["pretrain"]["threads"])
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        corpus = write_corpus({**data}, root)
        render_s = time.perf_counter() - t0
        summary = M.build_tiny_base(
            list(corpus["text"]),
            config["planner"]["tiny"],
            root / "base",
            train=lambda model, proc: pretrain_model(model, proc, corpus, root, train),
        )
    scale = (full_data["images"] + full_data["texts"]) / (data["images"] + data["texts"])
    print(
        f"pretraining corpus: {data['images']} images rendered in {render_s:.1f} s; "
        f"pretraining {summary['steps']} steps in {summary['seconds']:.1f} s with "
        f"{config['planner']['pretrain']['threads']} threads; projected to the configured "
        f"{full_data['images']} images + {full_data['texts']} texts: rendering "
        f"{render_s * full_data['images'] / data['images'] / 60:.1f} min, pretraining "
        f"{summary['seconds'] * scale / 60:.1f} min (target <= 2 min)"
    )


if __name__ == "__main__":
    main()
