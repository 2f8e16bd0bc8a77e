"""LoRA adaptation of the base model, one (setting, seed) per call.

LoRA goes on the language-model projections only (regex on `language_model`:
a plain name list would also hit the vision MLP, which uses the same names);
the vision encoder and every base weight stay frozen. The loss covers only the
answer tokens (the plan JSON and the closing <|im_end|>). Every record is
tokenised once, and the frozen vision tower encodes every image once before
the first step (`encode_examples`): it has no dropout and no adapter, so its
features are the same in every epoch, and recomputing them each step only costs
time. Training passes them to the real forward as `mm_encoder_outputs`, which
gives the same loss as passing the pixels (tested). Determinism: the
seed fixes the LoRA initialisation and the example order (batches of like lengths,
`data.length_grouped_batches`); with the same thread
count the adapter bytes are identical. The adapter is written into a temporary
folder that is renamed onto the destination at the very end, so a job killed
halfway leaves nothing that looks finished.
"""

from __future__ import annotations

import itertools
import json
import logging
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pandas as pd

from coralplan import vocab
from coralplan.io import atomic_dir, write_json
from coralplan.planner import model as M
from coralplan.planner.data import length_grouped_batches, load_images
from coralplan.planner.parser import plan_to_json

# torch is imported where it is used: it takes seconds, and every planner command imports
# this module.
if TYPE_CHECKING:
    import torch

log = logging.getLogger("coralplan.planner.train")

LORA_TARGET_REGEX = (
    r".*language_model.*\.(q_proj|k_proj|v_proj|o_proj|gate_proj|up_proj|down_proj)$"
)


VISION_CHUNK = 64  # images per frozen-encoder call when caching features


class Example(NamedTuple):
    """One tokenised training record; `features` are the frozen vision tower's output and
    `positions` its (3, len) M-RoPE position ids (None without an image)."""

    ids: list[int]
    labels: list[int]
    grid_thw: torch.Tensor | None
    features: torch.Tensor | None
    positions: torch.Tensor | None = None


def apply_gradients(optim, sched, loss) -> float:
    """Backpropagate `loss`, take one optimiser and one schedule step; returns the loss."""
    optim.zero_grad(set_to_none=True)
    loss.backward()
    optim.step()
    sched.step()
    return loss.item()


def optimiser_step(model, optim, sched, inputs) -> float:
    """One training step on a collated batch; returns its loss."""
    return apply_gradients(optim, sched, model(**inputs).loss)


def encode_examples(base, processor, images, prompts, answers) -> list[Example]:
    """Tokenise every record and encode every image once with the frozen vision tower."""
    grids: list[torch.Tensor | None] = [None] * len(prompts)
    features: list[torch.Tensor | None] = [None] * len(prompts)
    with_image = [i for i, im in enumerate(images) if im is not None]
    encoded = M.encode_images(base, processor, [images[i] for i in with_image], VISION_CHUNK)
    for i, g, f in zip(with_image, *encoded, strict=True):
        grids[i], features[i] = g, f.to("cpu")
    examples, positions = [], {}
    for i in range(len(prompts)):
        ids, labels = processor.tokenize(prompts[i], grids[i], answers[i], index=i)
        pos = (
            None if grids[i] is None else rope_positions(base, processor, ids, grids[i], positions)
        )
        examples.append(Example(ids, labels, grids[i], features[i], pos))
    return examples


def rope_positions(base, processor, ids: list[int], grid_thw, memo: dict) -> torch.Tensor:
    """The (3, len) M-RoPE position ids of one unpadded sequence, by the model's own
    `get_rope_index`. It numbers each row's unmasked tokens on their own (padding gets 0),
    so a batch's positions are these, left-padded with zeros: the tensor the forward
    would compute, without its per-sample Python loop at every step of every epoch. They
    depend only on where the image tokens are and on the grid (`memo` keys)."""
    import torch

    types = [int(t == processor.image_token_id) for t in ids]
    runs = tuple((k, len(list(g))) for k, g in itertools.groupby(types))
    key = (runs, tuple(int(x) for x in grid_thw))
    if key not in memo:
        input_ids = torch.tensor([ids], dtype=torch.long)
        pos, _ = base.model.get_rope_index(
            input_ids,
            mm_token_type_ids=torch.tensor([types], dtype=torch.int32),
            image_grid_thw=grid_thw[None],
            attention_mask=torch.ones_like(input_ids),
        )
        memo[key] = pos[:, 0]
    return memo[key]


def collate_examples(processor, examples: list[Example], model) -> dict[str, Any]:
    """Model inputs of one batch, image features passed as precomputed encoder outputs."""
    import torch
    from transformers.modeling_outputs import BaseModelOutputWithPooling

    inputs = M.to_device(processor.collate([(e.ids, e.labels) for e in examples], True), model)
    # Left padding puts every answer at the right end: the output layer runs on the last
    # positions only, the longest answer and the one position that predicts its first
    # token (the loss covers no other position, so it is unchanged).
    keep = int((inputs["labels"] != -100).sum(dim=1).max()) + 1
    inputs["labels"] = inputs["labels"][:, -keep:]
    inputs["logits_to_keep"] = keep
    with_image = [e for e in examples if e.features is not None]
    if with_image:
        inputs["image_grid_thw"] = torch.stack([e.grid_thw for e in with_image]).to(model.device)
        feats = tuple(e.features.to(model.device) for e in with_image)
        inputs["mm_encoder_outputs"] = {"image": BaseModelOutputWithPooling(pooler_output=feats)}
    if examples and all(e.positions is not None for e in examples):
        width = inputs["input_ids"].shape[1]
        pos = torch.zeros((3, len(examples), width), dtype=torch.long)
        for i, e in enumerate(examples):
            pos[:, i, width - e.positions.shape[1] :] = e.positions
        inputs["position_ids"] = pos.to(model.device)
    return inputs


def lora_model(base, lora_cfg: dict[str, Any], seed: int):
    import torch
    from peft import LoraConfig, get_peft_model

    for param in base.parameters():
        param.requires_grad_(False)
    config = LoraConfig(
        r=lora_cfg["r"],
        lora_alpha=lora_cfg["alpha"],
        lora_dropout=lora_cfg["dropout"],
        target_modules=LORA_TARGET_REGEX,
        bias="none",
    )
    torch.manual_seed(seed)  # LoRA A matrices are drawn here
    return get_peft_model(base, config)


def train_adapter(
    *,
    base_dir: str | Path,
    records: pd.DataFrame,
    data_root: str | Path,
    setting: str,
    seed: int,
    train_cfg: dict[str, Any],
    lora_cfg: dict[str, Any],
    out_dir: str | Path,
    resolved: dict[str, Any],
) -> dict[str, Any]:
    """Train one adapter and write it to `out_dir`; return the training summary."""
    import torch

    use_image = M.setting_uses_image(setting)
    device, dtype = M.resolve_compute(train_cfg.get("compute"))
    base, processor = M.load_base(base_dir, dtype=dtype, device=device)
    model = lora_model(base, lora_cfg, seed)
    M.lean_lora(model)  # peft's ops in peft's order, fewer Python calls: same gradients
    trainable = sum(p.numel() for p in model.parameters() if p.requires_grad)
    names = [n for n, p in model.named_parameters() if p.requires_grad]
    if any("visual" in n for n in names):
        raise RuntimeError("LoRA reached the vision encoder; check LORA_TARGET_REGEX")
    log.info("setting=%s seed=%d records=%d trainable=%d", setting, seed, len(records), trainable)

    images = load_images(records, data_root) if use_image else [None] * len(records)
    prompts = [processor.prompt(setting, r.instruction, use_image) for r in records.itertuples()]
    answers = [
        plan_to_json({s: getattr(r, s) for s in vocab.PLAN_SLOTS}) for r in records.itertuples()
    ]
    t0 = time.perf_counter()
    examples = encode_examples(base, processor, images, prompts, answers)
    encode_seconds = time.perf_counter() - t0
    log.info("encoded %d records once (%.1f s)", len(examples), encode_seconds)
    batch = int(train_cfg["batch_size"])
    steps_per_epoch = math.ceil(len(records) / batch)
    total = steps_per_epoch * int(train_cfg["epochs"])
    if train_cfg.get("max_steps"):
        total = min(total, int(train_cfg["max_steps"]))
    params = [p for p in model.parameters() if p.requires_grad]
    # foreach: one kernel per update op for all LoRA tensors (the same bytes as the
    # per-tensor loop, fewer calls)
    optim = torch.optim.AdamW(params, lr=float(train_cfg["lr"]), weight_decay=0.0, foreach=True)
    sched = torch.optim.lr_scheduler.LambdaLR(optim, lambda step: 1.0 - step / max(total, 1))
    rng = np.random.default_rng(seed)
    model.train()
    step, start, losses = 0, time.perf_counter(), []
    log_every = max(1, int(train_cfg["log_every"]))
    lengths = [len(e.ids) for e in examples]
    while step < total:
        for idx in length_grouped_batches(rng, lengths, batch):
            if step >= total:
                break
            inputs = collate_examples(processor, [examples[i] for i in idx], model)
            losses.append(optimiser_step(model, optim, sched, inputs))
            step += 1
            if step % log_every == 0 or step == total:
                rate = step * batch / (time.perf_counter() - start)
                log.info("step %d/%d loss %.4f (%.1f samples/s)", step, total, losses[-1], rate)
    elapsed = time.perf_counter() - start
    summary = {
        "steps": step,
        "samples": step * batch,
        "seconds": round(elapsed, 3),
        "encode_seconds": round(encode_seconds, 3),
        "final_loss": losses[-1] if losses else None,
        "first_loss": losses[0] if losses else None,
        "trainable_parameters": trainable,
    }
    log.info("done: %s", json.dumps(summary))
    model.eval()
    save_adapter(model, out_dir, {**resolved, "setting": setting, "seed": seed})
    return summary


def save_adapter(model, out_dir: str | Path, resolved: dict[str, Any]) -> None:
    """save_pretrained into a temporary sibling folder, then rename it into place."""
    with atomic_dir(out_dir) as tmp:
        model.save_pretrained(tmp, safe_serialization=True)
        # peft's model-card stub, not part of the contract
        (tmp / "README.md").unlink(missing_ok=True)
        write_json(tmp / "resolved_config.json", resolved)
