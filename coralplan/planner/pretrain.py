"""Pretraining of the tiny base: a vision-language prior before any LoRA run.

The paper adapts a pretrained Qwen2.5-VL-7B; a random-init tiny base frozen
under LoRA gives the adapter random visual features and no language beyond the
training instructions. `planner_pretrain_data` writes a corpus of its own and
`planner_pretrain` trains the whole tiny model (vision and language) on it:

images    procedurally rendered scenes (`coralplan.data.generator.sample_scene`,
          `coralplan.data.render.World`) from `planner.pretrain.seed`, a seed and
          colony meshes of their own, composed differently from CoralVLM: health
          and scene kind uniform and independent, no primitive or plan at all,
          a share in the pool. Each is captioned with what is visible (health,
          growth form, lesion, scene kind, background, range, viewpoint) from the
          lexicon in `resources/pretrain/lexicon.yaml`.
text      documents of inspection language from the same lexicon: definitions
          of the four behaviours, ways of asking for them, the other plan slots,
          with synonyms, several word orders, case and punctuation variation.

Nothing is read from the CoralVLM records: the corpus cannot contain a
validation or test record or image, and its templates are not the CoralVLM
grammar's (`coralplan.data.grammar`). The tokenizer is trained on this corpus
plus the interface text (prompt template and plan serialisation, `model.tokenizer_texts`).
Objectives, in order:
vision    linear heads on the mean-pooled vision output predict the renderer's own
          scene attributes (`ATTRIBUTES`: health, growth form, scene kind,
          background, viewpoint and range bins, lesion), and one on every merged
          token its shares of the renderer's tissue classes (`TISSUE_CLASSES`, from a
          segmentation render: where the bleached and dead patches are), of
          augmented renders (crop, flip, colour, water veil, noise): a direct image
          signal. Captioning alone
          gives the vision tower almost none (a template of which few words depend
          on the image, through a language model trained at the same time);
caption   image + a fixed question -> caption (loss on the caption), with the
          attribute loss kept on the same batches;
text      language modelling of the text documents (loss on every token).
"""

from __future__ import annotations

import functools
import logging
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from coralplan import vocab
from coralplan.data.generator import SCENE_KINDS, sample_scene, write_png
from coralplan.data.grammar import (
    draw,
    pick,
    range_bin,
    scene_background,
    scene_kind,
    scene_name,
    viewpoint_bin,
)
from coralplan.data.render import World
from coralplan.io import remove_folder_partials, write_parquet
from coralplan.layout import RESOURCES
from coralplan.planner.data import length_grouped_batches, load_image
from coralplan.planner.model import vision_tokens
from coralplan.planner.train import apply_gradients
from coralplan.world.corals import GROWTH_FORMS, POOL_TARGETS, TISSUES

log = logging.getLogger("coralplan.planner.pretrain")

LEXICON_PATH = RESOURCES / "pretrain" / "lexicon.yaml"
# Shares of the text documents: definitions of the behaviours, fixed request sentences,
# requests composed from verb, focus and manner in several word orders, other plan slots.
DOCUMENT_KINDS = {"definition": 0.25, "request": 0.25, "composed": 0.35, "other_slots": 0.15}
CORPUS_COLUMNS = [
    "doc_id",
    "kind",
    "image",
    "tissue_map",
    "text",
    "health",
    "growth_form",
    "scene",
    "viewpoint",
    "range",
]
# Scene attributes the vision stage predicts from the pooled vision output, their classes.
ATTRIBUTES = {
    "health": list(vocab.HEALTH),
    "growth_form": list(GROWTH_FORMS),
    "scene_kind": list(SCENE_KINDS),
    "background": ["sand", "reef", "pool"],
    "viewpoint": ["above", "oblique", "side"],
    "range": ["near", "mid", "far"],
    "lesion": ["no", "yes"],
}
# Per-pixel classes of the tissue maps: no coral, then each tissue (corals.TISSUES) of the
# scene's own colony, then each tissue of any other colony. The vision stage predicts
# each merged token's share of them: a dense signal where the image-level attributes
# give one label per image.
TISSUE_CLASSES = [
    "none",
    *(f"main_{t}" for t in TISSUES),
    *(f"other_{t}" for t in TISSUES),
]
# The vision stage's loss terms, in the order they are weighted (`attribute_weights`).
LOSS_TERMS = (*ATTRIBUTES, "tissue")


@functools.cache
def load_lexicon(path: str | None = None) -> dict[str, Any]:
    with open(path or LEXICON_PATH, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def vary_surface(rng: np.random.Generator, text: str, lex: dict[str, Any]) -> str:
    """Case and final punctuation drawn from the lexicon's surface model."""
    case = draw(rng, lex["text"]["case"])
    body = text.rstrip(".!? ")
    if case == "lower":
        body = body.lower()
    elif case == "upper":
        body = body.upper()
    elif case == "title":
        body = body.title()
    else:
        body = body[0].upper() + body[1:]
    return body + draw(rng, lex["text"]["end_punctuation"])


# ------------------------------------------------------------------ captions


def caption(
    rng: np.random.Generator,
    lex: dict[str, Any],
    *,
    health: str,
    growth_form: str,
    kind: str,
    background: str,
    distance_m: float,
    elevation_deg: float,
) -> str:
    """A caption of what one rendered scene shows."""
    c = lex["caption"]
    words = {
        "health": pick(rng, c["health"][health]),
        "form": pick(rng, c["form"][growth_form]),
        "noun": pick(rng, c["noun"]),
        "scene": pick(rng, c["scene"][kind]).replace(
            "{background}", pick(rng, c["background"][background])
        ),
        "viewpoint": pick(rng, c["viewpoint"][viewpoint_bin(elevation_deg)]),
        "range": pick(rng, c["range"][range_bin(distance_m)]),
    }
    words["a"] = "an" if words["health"][0] in "aeiou" else "a"
    text = pick(rng, c["templates"])
    if "{a} {form}" in text:
        words["a"] = "an" if words["form"][0] in "aeiou" else "a"
    words["Viewpoint"] = words["viewpoint"][0].upper() + words["viewpoint"][1:]
    for key, value in words.items():
        text = text.replace("{" + key + "}", value)
    text = text[0].upper() + text[1:]
    if kind == "close_patch" and health in c["lesion"]:
        text += " " + pick(rng, c["lesion"][health]).capitalize() + "."
    return text


def plan_images(cfg: dict[str, Any]) -> list[dict[str, Any]]:
    """Identity and composition of every pretraining image, before rendering."""
    rng = np.random.default_rng([int(cfg["seed"]), 21])
    targets = list(POOL_TARGETS)
    out = []
    for i in range(int(cfg["images"])):
        rec: dict[str, Any] = {"doc_id": f"pre-img-{i + 1:05d}"}
        if rng.random() < float(cfg["pool_share"]):
            rec["domain"] = "physical_target"
            rec["target"] = pick(rng, targets)
            rec["health"] = POOL_TARGETS[rec["target"]].health
        else:
            rec["domain"] = "synthetic"
            rec["health"] = pick(rng, vocab.HEALTH)
        rec["kind"] = pick(rng, SCENE_KINDS)
        out.append(rec)
    return out


def tissue_map(world: World, scene, ids: np.ndarray, main: str) -> np.ndarray:
    """(H, W) uint8 index into TISSUE_CLASSES of what each pixel shows, from the geom ids
    of `World.render(..., segment=True)`; `main` is the scene's own colony's slot."""
    table = np.zeros(world.model.ngeom + 1, np.uint8)  # geom id + 1 -> class; -1: none
    if scene.region == "pool":
        colonies = {key: col.patches()[1] for key, col in POOL_TARGETS.items()}
    else:
        colonies = {p.key: p.tissue for p in scene.placements if p.tissue is not None}
    for key, tissue in colonies.items():
        offset = 1 if key == main else 1 + len(TISSUES)
        table[world.slots[key].geoms + 1] = offset + np.asarray(tissue, np.uint8)
    return table[ids + 1]


def render_images(cfg: dict[str, Any], out_dir: str | Path) -> pd.DataFrame:
    """Render and caption the pretraining images into `out_dir/images/`; return their rows."""
    lex = load_lexicon()
    out_dir = Path(out_dir)
    for folder in ("images", "tissue"):
        (out_dir / folder).mkdir(parents=True, exist_ok=True)
        remove_folder_partials(out_dir / folder)  # once, not once per image (write_png)
    seed = int(cfg["seed"])
    rows = []
    t0 = time.perf_counter()
    with World(seed, int(cfg["image_size"])) as world:
        for i, rec in enumerate(plan_images(cfg)):
            rng = np.random.default_rng([seed, 22, i])
            scene, form, background = sample_scene(rng, world, rec, rec["kind"], rec["domain"])
            image, tissue = f"images/{rec['doc_id']}.png", f"tissue/{rec['doc_id']}.png"
            rgb, ids = world.render(scene, segment=True)
            main = rec["target"] if scene.region == "pool" else scene.placements[0].key
            write_png(out_dir / image, rgb, clean=False)
            write_png(out_dir / tissue, tissue_map(world, scene, ids, main), clean=False)
            text = caption(
                rng,
                lex,
                health=rec["health"],
                growth_form=form,
                kind=rec["kind"],
                background=background,
                distance_m=scene.distance,
                elevation_deg=scene.elevation,
            )
            rows.append(
                {
                    "doc_id": rec["doc_id"],
                    "kind": "caption",
                    "image": image,
                    "tissue_map": tissue,
                    "text": text,
                    "health": rec["health"],
                    "growth_form": form,
                    "scene": scene_name(rec["kind"], background),
                    "viewpoint": viewpoint_bin(scene.elevation),
                    "range": range_bin(scene.distance),
                }
            )
    log.info("rendered %d pretraining images in %.1f s", len(rows), time.perf_counter() - t0)
    return pd.DataFrame(rows, columns=CORPUS_COLUMNS)


# ---------------------------------------------------------------------- text


def _fill(template: str, words: dict[str, str]) -> str:
    for key, value in words.items():
        template = template.replace("{" + key + "}", value)
    return template


def text_document(rng: np.random.Generator, lex: dict[str, Any]) -> str:
    """One document of inspection language (definition, request or another plan slot)."""
    t = lex["text"]
    kind = draw(rng, DOCUMENT_KINDS)
    if kind == "other_slots":
        template = pick(rng, t["templates"]["other_slots"])
        view = pick(rng, vocab.values("view"))
        prio = pick(rng, vocab.values("priority"))
        task = pick(rng, vocab.values("task_type"))
        words = {
            "slot_word": pick(rng, t["views"][view]),
            "view_name": vocab.label("view", view),
            "priority_name": vocab.label("priority", prio),
            "priority_reason": pick(rng, t["priority_reason"][prio]),
            "task_name": vocab.label("task_type", task),
            "task_reason": pick(rng, t["task_reason"][task]),
        }
        return vary_surface(rng, _fill(template, words), lex)
    prim = pick(rng, vocab.PRIMITIVES)
    if kind == "composed":
        words = {
            "verb": pick(rng, t["verb"][prim]),
            "focus": pick(rng, t["focus"][prim]),
            "manner": pick(rng, t["manner"][prim]),
            "name": pick(rng, t["names"][prim]),
            "link": pick(rng, t["link"]),
        }
        text = _fill(pick(rng, t["templates"]["composed"]), words)
        return vary_surface(rng, text, lex)
    words = {
        "name": pick(rng, t["names"][prim]),
        "meaning": pick(rng, t["meaning"][prim]),
        "request": pick(rng, t["request"][prim]).replace("{obj}", pick(rng, t["obj"])),
        "link": pick(rng, t["link"]),
        "ack": pick(rng, t["ack"]),
    }
    text = _fill(pick(rng, t["templates"][kind]), words)
    # Sentences inside a document keep their own capitalisation after a full stop.
    text = ". ".join(s[:1].upper() + s[1:] for s in text.split(". "))
    return vary_surface(rng, text, lex)


def text_corpus(cfg: dict[str, Any]) -> pd.DataFrame:
    lex = load_lexicon()
    rng = np.random.default_rng([int(cfg["seed"]), 23])
    rows = [
        {"doc_id": f"pre-txt-{i + 1:05d}", "kind": "text", "text": text_document(rng, lex)}
        for i in range(int(cfg["texts"]))
    ]
    return pd.DataFrame(rows, columns=CORPUS_COLUMNS)


def write_corpus(cfg: dict[str, Any], out_dir: str | Path) -> pd.DataFrame:
    """Render the images and write `out_dir/corpus.parquet` (captions, then text)."""
    frame = pd.concat([render_images(cfg, out_dir), text_corpus(cfg)], ignore_index=True)
    write_parquet(Path(out_dir) / "corpus.parquet", frame, metadata={"pretrain": cfg})
    return frame


# ------------------------------------------------------------------ training


def caption_prompt(tokenizer) -> str:
    messages = [
        {
            "role": "user",
            "content": [
                {"type": "image"},
                {"type": "text", "text": load_lexicon()["caption"]["prompt"]},
            ],
        }
    ]
    return tokenizer.apply_chat_template(messages, tokenize=False, add_generation_prompt=True)


# ------------------------------------------------------------ vision stage


def scene_attributes(captions: pd.DataFrame) -> dict[str, np.ndarray]:
    """Class index of every caption image for each attribute the renderer knows (what the
    caption says): health, growth form, scene kind, background, viewpoint and range bins,
    and whether a lesion sentence was written (close view of a bleached or dead colony)."""
    kind = captions["scene"].map(scene_kind)
    background = captions["scene"].map(scene_background)
    lesion = (kind == "close_patch") & captions["health"].isin(
        list(load_lexicon()["caption"]["lesion"])
    )
    values = {
        "health": captions["health"],
        "growth_form": captions["growth_form"],
        "scene_kind": kind,
        "background": background,
        "viewpoint": captions["viewpoint"],
        "range": captions["range"],
        "lesion": lesion.map({False: "no", True: "yes"}),
    }
    out = {}
    for name, column in values.items():
        classes = ATTRIBUTES[name]
        bad = sorted(set(column) - set(classes))
        if bad:
            raise ValueError(f"pretraining corpus: unknown {name} value(s) {bad}")
        out[name] = np.array([classes.index(v) for v in column])
    return out


def augment(
    rng: np.random.Generator,
    image: np.ndarray,
    tissue: np.ndarray | None = None,
    noise: np.ndarray | None = None,
):
    """Crop, flip, colour and water augmentation of one uint8 image (same size out): a
    random square crop of 70-100 % of the side resized back, a horizontal flip, channel
    gains and brightness, a blend towards a random water veil, and sensor noise (cut from
    a `noise_bank` if given). With a `tissue` map, returns (image, map), the map cropped
    and flipped alike (nearest)."""
    from PIL import Image

    side = image.shape[0]
    crop = int(round(side * rng.uniform(0.7, 1.0)))
    top, left = (int(rng.integers(0, side - crop + 1)) for _ in range(2))
    out = image[top : top + crop, left : left + crop]
    if tissue is not None:
        tissue = tissue[top : top + crop, left : left + crop]
    if crop != side:
        out = np.asarray(Image.fromarray(out).resize((side, side), Image.Resampling.BILINEAR))
        if tissue is not None:
            tissue = np.asarray(
                Image.fromarray(tissue).resize((side, side), Image.Resampling.NEAREST)
            )
    if rng.random() < 0.5:
        out = out[:, ::-1]
        if tissue is not None:
            tissue = tissue[:, ::-1]
    x = out.astype(np.float32) * rng.uniform(0.92, 1.08, 3) * rng.uniform(0.8, 1.2)
    if rng.random() < 0.5:
        veil = rng.uniform([0.05, 0.25, 0.25], [0.3, 0.6, 0.6]) * 255
        a = rng.uniform(0.0, 0.35)
        x = (1 - a) * x + a * veil
    sigma = rng.uniform(0, 4)
    if noise is None:
        x += rng.normal(0, sigma, x.shape).astype(np.float32)
    else:
        k, dy, dx = (int(rng.integers(n)) for n in (len(noise), side, side))
        x += sigma * noise[k, dy : dy + side, dx : dx + side]
    out = np.clip(np.round(x), 0, 255).astype(np.uint8)
    return out if tissue is None else (out, tissue)


def noise_bank(rng: np.random.Generator, side: int, fields: int = 4) -> np.ndarray:
    """Unit Gaussian noise fields of twice the image side, for `augment` to cut a random
    window from: drawing 3 x side^2 normals per image was half of its cost."""
    return rng.standard_normal((fields, 2 * side, 2 * side, 3), dtype=np.float32)


def load_tissue_map(path: Path) -> np.ndarray:
    from PIL import Image

    try:
        with Image.open(path) as im:
            tissue = np.asarray(im, dtype=np.uint8).copy()
    except (OSError, ValueError) as err:
        raise OSError(f"cannot read pretraining tissue map {path}: {err}") from err
    if tissue.ndim != 2 or tissue.max(initial=0) >= len(TISSUE_CLASSES):
        raise ValueError(f"pretraining tissue map {path}: not a 2-D map of TISSUE_CLASSES")
    return tissue


def token_shares(maps: list[np.ndarray], token_px: int) -> np.ndarray:
    """(images * tokens, classes) share of each TISSUE_CLASSES class in every merged
    token's `token_px` square, tokens row-major as the vision tower emits them."""
    stack = np.stack(maps)
    n, h, w = stack.shape
    rows, cols = h // token_px, w // token_px
    token = (np.arange(h)[:, None] // token_px) * cols + np.arange(w)[None, :] // token_px
    token = token[None] + (rows * cols) * np.arange(n)[:, None, None]
    k = len(TISSUE_CLASSES)
    counts = np.bincount((token * k + stack).ravel(), minlength=n * rows * cols * k)
    return (counts.reshape(-1, k) / float(token_px * token_px)).astype(np.float32)


def token_pixels(model) -> int:
    """Side in pixels of the square one merged vision token covers."""
    vc = model.config.vision_config
    return int(vc.patch_size * vc.spatial_merge_size)


def mean_pool(tokens):
    """Mean over each image's tokens, (images, hidden)."""
    import torch

    return torch.stack([f.mean(dim=0) for f in tokens])


def attribute_heads(model):
    """One linear head per scene attribute on the pooled vision output, and one on every
    merged token for its tissue shares (discarded after pretraining: the base keeps only
    what they taught the vision tower)."""
    import torch

    hidden = model.config.vision_config.out_hidden_size
    sizes = {name: len(classes) for name, classes in ATTRIBUTES.items()}
    sizes["tissue"] = len(TISSUE_CLASSES)
    return torch.nn.ModuleDict({name: torch.nn.Linear(hidden, k) for name, k in sizes.items()})


def attribute_weights(cfg: dict) -> dict[str, float]:
    """Weight of each of the LOSS_TERMS: `attribute_weights` of the config, 1 for a term
    it does not name."""
    given = dict(cfg.get("attribute_weights") or {})
    bad = sorted(set(given) - set(LOSS_TERMS))
    if bad:
        raise ValueError(
            f"planner.pretrain.attribute_weights: unknown attribute(s) {bad};"
            f" expected {list(LOSS_TERMS)}"
        )
    weights = {name: float(given.get(name, 1.0)) for name in LOSS_TERMS}
    if min(weights.values()) < 0 or sum(weights.values()) <= 0:
        raise ValueError(f"planner.pretrain.attribute_weights: {given} must be >= 0, not all 0")
    return weights


def attribute_loss(heads, tokens, labels: dict, idx, shares: np.ndarray, weights: dict):
    """Weighted mean (`attribute_weights`) of the image-level cross-entropies (one per
    attribute, on the mean-pooled tokens) and the tokens' cross-entropy against their
    tissue shares."""
    import torch

    pooled = mean_pool(tokens)
    losses = [
        torch.nn.functional.cross_entropy(heads[name](pooled), torch.as_tensor(labels[name][idx]))
        for name in ATTRIBUTES
    ]
    logp = torch.log_softmax(heads["tissue"](torch.cat(list(tokens))), dim=-1)
    losses.append(-(torch.as_tensor(shares) * logp).sum(dim=-1).mean())
    w = torch.tensor([weights[name] for name in LOSS_TERMS])
    return (torch.stack(losses) * w).sum() / w.sum()


def vision_stage(model, processor, images, tissue_maps, labels, heads, cfg: dict) -> dict:
    """Train the vision tower (and the heads) to predict the scene attributes and the
    tokens' tissue shares of augmented renders: a direct image signal the caption loss
    does not give."""
    import torch

    epochs, batch = int(cfg["vision_epochs"]), int(cfg["batch_size"])
    if epochs == 0:
        return {"vision_steps": 0}
    rng = np.random.default_rng([int(cfg["seed"]), 25])
    params = [*model.model.visual.parameters(), *heads.parameters()]
    total = epochs * math.ceil(len(images) / batch)
    optim = torch.optim.AdamW(params, lr=float(cfg["vision_lr"]), weight_decay=0.0)
    sched = _schedule(optim, total)
    token_px = token_pixels(model)
    weights = attribute_weights(cfg)
    noise = noise_bank(rng, images[0].shape[0])
    model.train()
    losses, t0, step = [], time.perf_counter(), 0
    for _ in range(epochs):
        order = rng.permutation(len(images))
        for first in range(0, len(order), batch):
            idx = order[first : first + batch]
            pairs = [augment(rng, images[i], tissue_maps[i], noise) for i in idx]
            vis = processor.pixels([image for image, _ in pairs])
            tokens = vision_tokens(model, vis["pixel_values"], vis["image_grid_thw"])
            shares = token_shares([tissue for _, tissue in pairs], token_px)
            loss = attribute_loss(heads, tokens, labels, idx, shares, weights)
            losses.append(apply_gradients(optim, sched, loss))
            step += 1
            if step % int(cfg["log_every"]) == 0 or step == total:
                log.info(
                    "vision step %d/%d attribute loss %.4f (%.1f s)",
                    step,
                    total,
                    losses[-1],
                    time.perf_counter() - t0,
                )
    return {
        "vision_steps": step,
        "vision_seconds": round(time.perf_counter() - t0, 3),
        "attribute_first_loss": losses[0],
        "attribute_final_loss": float(np.mean(losses[-10:])),
    }


def _schedule(optim, total: int):
    """Linear warm-up over the first 5 % of steps, then linear decay to zero."""
    import torch

    warmup = max(1, total // 20)
    return torch.optim.lr_scheduler.LambdaLR(
        optim, lambda s: min((s + 1) / warmup, max(0.0, (total - s) / max(total - warmup, 1)))
    )


def pretrain_model(model, processor, corpus: pd.DataFrame, root: str | Path, cfg: dict) -> dict:
    """Train every weight of `model`: first the vision tower on the scene attributes of
    augmented renders (`vision_stage`), then everything on the caption and text
    objectives, the attribute loss kept on the caption batches so the captioner does not
    wash the features out."""
    import torch  # here, not at module top: it takes seconds and every planner command imports us
    from transformers.modeling_outputs import BaseModelOutputWithPooling

    weights = attribute_weights(cfg)  # a bad key fails here, before any image is read
    captions = corpus[corpus["kind"] == "caption"].reset_index(drop=True)
    texts = corpus[corpus["kind"] == "text"].reset_index(drop=True)
    prompt = caption_prompt(processor.tokenizer)
    images = [load_image(Path(root) / rel) for rel in captions["image"]]
    tissue_maps = [load_tissue_map(Path(root) / rel) for rel in captions["tissue_map"]]
    labels = scene_attributes(captions)
    torch.manual_seed(int(cfg["seed"]))
    heads = attribute_heads(model)
    vision_summary = vision_stage(model, processor, images, tissue_maps, labels, heads, cfg)
    # Tissue shares of every unaugmented render, computed once like the pixel patches.
    shares = token_shares(tissue_maps, token_pixels(model))
    shares = shares.reshape(len(tissue_maps), -1, shares.shape[1])
    # Pixel patches of every image, computed once (the processor is deterministic).
    pixels, grids = [], []
    for first in range(0, len(images), 64):
        vis = processor.pixels(images[first : first + 64])
        per = vis["image_grid_thw"].prod(dim=1).tolist()
        pixels.extend(torch.split(vis["pixel_values"], per))
        grids.extend(vis["image_grid_thw"])
    cap_examples = [
        processor.tokenize(prompt, grids[i], text, index=i)
        for i, text in enumerate(captions["text"])
    ]
    tok = processor.tokenizer
    txt_examples = []
    for text in texts["text"]:
        ids = tok(text, add_special_tokens=False)["input_ids"] + [processor.eos_id]
        txt_examples.append((ids, list(ids)))
    batch = int(cfg["batch_size"])
    rng = np.random.default_rng([int(cfg["seed"]), 24])
    per_epoch = math.ceil(len(cap_examples) / batch) + math.ceil(len(txt_examples) / batch)
    total = per_epoch * int(cfg["epochs"])
    for param in model.parameters():
        param.requires_grad_(True)
    optim = torch.optim.AdamW(
        [*model.parameters(), *heads.parameters()], lr=float(cfg["lr"]), weight_decay=0.0
    )
    sched = _schedule(optim, total)
    model.train()
    step, t0, losses = 0, time.perf_counter(), {"caption": [], "text": []}
    for _ in range(int(cfg["epochs"])):
        chunks = []
        for kind, examples in (("caption", cap_examples), ("text", txt_examples)):
            lengths = [len(ids) for ids, _ in examples]
            chunks += [(kind, idx) for idx in length_grouped_batches(rng, lengths, batch)]
        for k in rng.permutation(len(chunks)):
            kind, idx = chunks[k]
            if kind == "caption":
                inputs = processor.collate([cap_examples[i] for i in idx], with_labels=True)
                inputs["image_grid_thw"] = torch.stack([grids[i] for i in idx])
                # One pass of the vision tower feeds both losses (gradients flow through
                # the encoder outputs as through the pixels).
                tokens = vision_tokens(
                    model, torch.cat([pixels[i] for i in idx]), inputs["image_grid_thw"]
                )
                inputs["mm_encoder_outputs"] = {
                    "image": BaseModelOutputWithPooling(pooler_output=tokens)
                }
                loss = model(**inputs).loss
                batch_shares = shares[idx].reshape(-1, shares.shape[2])
                loss = loss + attribute_loss(heads, tokens, labels, idx, batch_shares, weights)
            else:
                inputs = processor.collate([txt_examples[i] for i in idx], with_labels=True)
                loss = model(**inputs).loss
            losses[kind].append(apply_gradients(optim, sched, loss))
            step += 1
            if step % int(cfg["log_every"]) == 0 or step == total:
                log.info(
                    "step %d/%d %s loss %.4f (%.1f s)",
                    step,
                    total,
                    kind,
                    losses[kind][-1],
                    time.perf_counter() - t0,
                )
    model.eval()
    return {
        **vision_summary,
        "steps": step,
        "seconds": round(time.perf_counter() - t0, 3),
        "caption_records": len(cap_examples),
        "text_records": len(txt_examples),
        **{f"{k}_first_loss": v[0] for k, v in losses.items() if v},
        **{f"{k}_final_loss": float(np.mean(v[-10:])) for k, v in losses.items() if v},
    }
