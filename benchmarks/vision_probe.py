"""Linear probes of the tiny base's vision features, scored on the VALIDATION split.

Pretrains a tiny base's vision tower from the config's `planner.tiny` sizes and
`planner.pretrain` settings (with `--set key=value` overrides of `planner.pretrain`,
`--tiny key=value` of `planner.tiny`) on a pretraining corpus, then prints, for health
and primitive, the accuracy on the validation split (95 % bootstrap interval) of
probes fit on the training split: of the pretrained and of the random-init vision
features under each pooling of `--pools`, and of the raw colour statistics, with the
paired differences pretrained - random init and pretrained - colour, under two probes:
`diagnostics.probe_predictions` as `planner_diagnostics` uses it (C chosen by 5-fold
cross-validation on train, "CV") and the same at a fixed C = 1 ("C=1"), and the CV
probe's cross-validated accuracy on train itself ("train-CV", 1,432 records); also the
scene kind, through which alone the image tells the primitive. Never the test split:
choices made with it must not see test.

It also answers the in-domain question: the attribute heads' accuracy on held-out
PRETRAINING renders (`--holdout` of them never trained on), unaugmented.

`--stage vision` runs `pretrain.vision_stage` only (what matters when only the vision
stage changes); `--stage full` runs `pretrain.pretrain_model` (vision, then caption
and text) as the `planner_pretrain` job does. The corpus is `--corpus DIR` (a
`planner_pretrain_data` output folder) or, if that has no corpus.parquet, rendered
there from the (overridden) config. Usage:
`OMP_NUM_THREADS=1 .venv/bin/python benchmarks/vision_probe.py --corpus /tmp/vp-corpus
[--data results/data] [--stage vision] [--set vision_epochs=12] [--pools mean grid2]`,
or `--base results/planner/base` to probe a built base as it is.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config  # noqa: E402

POOLS = ("mean", "grid2", "tokens")


def parse_sets(items: list[str]) -> dict:
    return {k: yaml.safe_load(v) for k, v in (s.split("=", 1) for s in items)}


def pooled_features(model, processor, images, pool: str) -> np.ndarray:
    """Frozen vision features of `images` under one pooling of the merged tokens (row-major
    `rows x cols` grid): mean (what `diagnostics.vision_features` does), grid2 (means of
    the 2x2 quadrants, concatenated), tokens (every token, concatenated)."""
    import torch

    from coralplan.planner.model import encode_images

    out = []
    grids, tokens = encode_images(model, processor, images, chunk=64)
    for t, g in zip(tokens, grids, strict=True):
        rows, cols = int(g[1]) // 2, int(g[2]) // 2
        grid = t.float().reshape(rows, cols, -1)
        if pool == "mean":
            f = grid.mean(dim=(0, 1))
        elif pool == "grid2":
            h, w = rows // 2, cols // 2
            f = torch.cat(
                [
                    grid[:h, :w].mean((0, 1)),
                    grid[:h, w:].mean((0, 1)),
                    grid[h:, :w].mean((0, 1)),
                    grid[h:, w:].mean((0, 1)),
                ]
            )
        else:
            f = grid.reshape(-1)
        out.append(f.numpy())
    return np.stack(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--configfile", default=None)
    ap.add_argument("--corpus", required=True)
    ap.add_argument("--data", default=str(REPO / "results" / "data"))
    ap.add_argument("--stage", choices=("vision", "full"), default="vision")
    ap.add_argument("--set", nargs="*", default=[])
    ap.add_argument("--tiny", nargs="*", default=[])
    ap.add_argument("--pools", nargs="*", default=["mean"], choices=POOLS)
    ap.add_argument("--holdout", type=int, default=0)
    ap.add_argument("--save", default=None, help="write the pretrained base folder here")
    ap.add_argument("--base", default=None, help="probe this base folder, no pretraining")
    ap.add_argument("--no-augment", action="store_true", help="diagnosis: train on raw renders")
    args = ap.parse_args()

    config = load_config(args.configfile)
    cfg = {**config["planner"]["pretrain"], **parse_sets(args.set)}
    sizes = {**config["planner"]["tiny"], **parse_sets(args.tiny)}
    cfg["image_size"] = sizes["image_size"]
    from coralplan.runtime import pin_threads

    pin_threads(int(cfg["threads"]))
    import torch

    pin_threads(int(cfg["threads"]))
    from coralplan.data.grammar import scene_kind
    from coralplan.io import read_parquet
    from coralplan.planner import diagnostics as D
    from coralplan.planner import model as M
    from coralplan.planner import pretrain as P
    from coralplan.planner.data import load_image, load_images, read_split, scorable

    if args.no_augment:
        P.augment = lambda rng, image: image
    corpus_dir = Path(args.corpus)
    t0 = time.perf_counter()
    if not (corpus_dir / "corpus.parquet").exists():
        P.write_corpus(cfg, corpus_dir)
    print(f"corpus {time.perf_counter() - t0:.1f} s", flush=True)
    corpus = read_parquet(corpus_dir / "corpus.parquet")
    caps = corpus[corpus["kind"] == "caption"].reset_index(drop=True)
    n_train = len(caps) - args.holdout
    train_corpus = corpus.drop(corpus.index[corpus["kind"] == "caption"][n_train:])

    trained: dict = {}

    def run(model, processor):
        t = time.perf_counter()
        if args.stage == "full":
            trained["summary"] = P.pretrain_model(model, processor, train_corpus, corpus_dir, cfg)
        else:
            tr = caps.iloc[:n_train].reset_index(drop=True)
            images = [load_image(corpus_dir / rel) for rel in tr["image"]]
            maps = [P.load_tissue_map(corpus_dir / rel) for rel in tr["tissue_map"]]
            torch.manual_seed(int(cfg["seed"]))
            heads = P.attribute_heads(model)
            trained["summary"] = P.vision_stage(
                model, processor, images, maps, P.scene_attributes(tr), heads, cfg
            )
            trained["heads"] = heads
        trained["seconds"] = time.perf_counter() - t
        return trained["summary"]

    if args.base:  # an existing base folder (e.g. results/planner/base): probe it as is
        base_dir = Path(args.base)
    else:
        # A fresh folder per run: two runs started in the same second must not share one.
        base_dir = Path(args.save or tempfile.mkdtemp(prefix="vision-probe-base-"))
        M.build_tiny_base(list(corpus["text"]), sizes, base_dir, train=run)
        print(f"pretraining ({args.stage}) {trained['seconds']:.1f} s", flush=True)
        print(json.dumps(trained["summary"]), flush=True)
    model, proc = M.load_base(base_dir)
    init = M.random_init_like(base_dir, sizes["seed"])

    if args.holdout:
        held = caps.iloc[n_train:].reset_index(drop=True)
        images = [load_image(corpus_dir / rel) for rel in held["image"]]
        labels = P.scene_attributes(held)
        x = pooled_features(model, proc, images, "mean")
        if "heads" in trained:
            with torch.no_grad():
                feats = torch.as_tensor(x)
                accs = {
                    name: float(
                        (trained["heads"][name](feats).argmax(1).numpy() == labels[name]).mean()
                    )
                    for name in P.ATTRIBUTES
                }
            print("in-domain head accuracy (held-out pretraining renders):", json.dumps(accs))

    data = Path(args.data)
    train = scorable(read_split(data / "splits" / "train.parquet"))
    val = scorable(read_split(data / "splits" / "val.parquet"))
    tr_im, va_im = load_images(train, data), load_images(val, data)
    feats = {"colour": (D.colour_statistics(tr_im), D.colour_statistics(va_im))}
    for pool in args.pools:
        for name, m in (("pretrained", model), ("random-init", init)):
            feats[f"{name}/{pool}"] = tuple(
                pooled_features(m, proc, x, pool) for x in (tr_im, va_im)
            )
    # scene_kind (not a diagnostics row): how well each feature set reads what the image
    # says about the primitive (a probe on the true scene kind reaches the primitive's
    # ceiling from the image).
    for frame in (train, val):
        frame["scene_kind"] = frame["scene"].map(scene_kind)
    # The CV probe's cross-validated accuracy on train (n = the training split, eight times
    # val's): a less noisy guide between variants than val, and it never sees val.
    for target in ("health", "primitive", "scene_kind"):
        for name, (tr, _) in feats.items():
            score = D.fit_probe(tr, train[target]).best_score_
            print(f"train-CV {target:10s} {name:20s} {100 * score:5.1f}")
    probes = {
        "C=1": lambda tr, y, te: D.probe_predictions(tr, y, te, c=1.0),
        "CV": D.probe_predictions,
    }
    for target in ("health", "primitive", "scene_kind"):
        truth = val[target].to_numpy()
        for probe, predict in probes.items():
            hits = {
                name: predict(tr, train[target], va) == truth for name, (tr, va) in feats.items()
            }
            tag = f"val {target:10s} {probe:4s}"
            for name, h in hits.items():
                acc, lo, hi = D.bootstrap_interval(h)
                print(f"{tag} {name:20s} {100 * acc:5.1f} [{100 * lo:5.1f}, {100 * hi:5.1f}]")
            for pool in args.pools:
                for other in (f"random-init/{pool}", "colour"):
                    d, lo, hi = D.bootstrap_interval(hits[f"pretrained/{pool}"], hits[other])
                    print(
                        f"{tag} pretrained/{pool} - {other:14s} "
                        f"{100 * d:+5.1f} [{100 * lo:+5.1f}, {100 * hi:+5.1f}]"
                    )
    print(f"total {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    main()
