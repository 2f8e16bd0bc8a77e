"""Planner diagnostics (beyond the paper): `results/tables/planner_diagnostics.{md,csv,tex}`.

Three parts, one table:

per-slot accuracy   every Table I family and split, mean over seeds (shuffles averaged
                    within a seed first, as Table I), from `scores.parquet`'s `acc_{slot}`;
Exact ceiling       what the generator's own annotation model allows (`coralplan.data.
                    grammar`): given the record's primitive and visible state, view,
                    priority and task type follow the rules of one of two pooled
                    conventions, each slot slipping to a uniform other value with
                    probability SLOT_SLIP; the best any planner can do is the mode of each
                    slot's distribution (conventions pooled, or the record's own when
                    "convention known"). With the instruction's cues (a priority cue with
                    probability PRIORITY_CUE_PROB, a purpose clause with PURPOSE_PROB, both
                    naming the plan's own value) the Bayes decision reads the cue when
                    present. All assume the primitive is known; averaged over the split's
                    records (none for a release, which has no visible-state columns);
linear probe        logistic regression (scikit-learn, fixed seed, L2 strength chosen by
                    5-fold cross-validation on train) on the frozen vision
                    tower's mean-pooled features, fit on the training split and scored on
                    the synthetic test split, for health and primitive, for the base and
                    (tiny base) the random initialisation it started from, and on 54 raw
                    colour statistics of the same images (the baseline a vision tower
                    must beat); 95 % percentile bootstrap intervals over test records,
                    and paired differences between the feature sets; for the primitive
                    also the rule that knows each record's true scene kind (the most
                    any image feature can tell it in a generated release);
held-out phrasings  primitive accuracy of the full and instruction-only adapters (mean
                    over seeds) on operator phrasings of resources/planner/
                    heldout_phrasings.yaml, never used for any choice, each paired with
                    test-split images of its primitive.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
import pandas as pd
import yaml

from coralplan import layout, vocab
from coralplan.data import grammar
from coralplan.io import read_parquet, write_parquet
from coralplan.layout import RESOURCES
from coralplan.planner import model as M
from coralplan.planner.api import load_planner
from coralplan.planner.data import load_images, read_split, scorable
from coralplan.planner.metrics import seed_aggregate
from coralplan.planner.parser import parse_plan
from coralplan.planner.scores import LAYOUT, SPLIT_LABELS
from coralplan.planner.targets import HELDOUT_SETTINGS, inference_options
from coralplan.provenance import provenance
from coralplan.tables import Table, fmt_num, write_table

PROBE_TARGETS = ("health", "primitive")
COLOUR_BASELINE = "raw colour statistics"
SCENE_KIND_RULE = "true scene kind"
BOOTSTRAP = 2000  # resamples of the test records for the probes' 95 % intervals
HELDOUT_PATH = RESOURCES / "planner" / "heldout_phrasings.yaml"
HELDOUT_IMAGES = 3  # test images paired with each held-out phrasing


# ------------------------------------------------------------ Exact ceiling

STATE_COLUMNS = ("scene", "viewpoint", "range", "growth_form", "health", "convention")
CEILINGS = (
    ("no cues", False, False),
    ("with cues", True, False),
    ("with cues, convention known", True, True),
)


def _slipped(value: str, slot: str, slip: float) -> dict[str, float]:
    """The slot's distribution after `grammar._slip`: the intent's value w.p. 1-slip, else
    a uniform other value."""
    others = len(vocab.values(slot)) - 1
    return {v: (1 - slip) if v == value else slip / others for v in vocab.values(slot)}


def slot_distributions(
    primitive: str, state: dict, convention: str | None = None
) -> dict[str, dict[str, float]]:
    """P(slot value | primitive, visible state[, convention]) of `grammar.sample_plan`, slip
    included; convention None pools both conventions by `grammar.CONVENTION_SHARE`."""
    shares = grammar.CONVENTION_SHARE if convention is None else {convention: 1.0}
    total = sum(shares.values())
    out: dict[str, dict[str, float]] = {}
    for conv, share in shares.items():
        planned = grammar.intent(primitive, state, conv)
        for slot, value in planned.items():
            dist = out.setdefault(slot, dict.fromkeys(vocab.values(slot), 0.0))
            for v, p in _slipped(value, slot, grammar.SLOT_SLIP).items():
                dist[v] += share / total * p
    return out


def slot_ceilings(
    primitive: str, state: dict, with_cues: bool, convention: str | None = None
) -> dict[str, float]:
    """Best accuracy per slot when the primitive (and the visible state) is known. A cue
    names the plan's own value (the instruction is written from the plan), so with cues
    a slot is right whenever its cue is present, else the mode."""
    dists = slot_distributions(primitive, state, convention)
    out = {slot: max(d.values()) for slot, d in dists.items()}
    if with_cues:
        for slot, prob in (
            ("priority", grammar.PRIORITY_CUE_PROB),
            ("task_type", grammar.PURPOSE_PROB),
        ):
            out[slot] = prob + (1 - prob) * out[slot]
    return out


def record_state(row) -> dict:
    """The visible state of one record from its generator columns."""
    kind = grammar.scene_kind(str(row["scene"]))
    return {
        "kind": kind,
        "viewpoint": row["viewpoint"],
        "range": row["range"],
        "growth_form": row["growth_form"],
        "health": row["health"],
        "lesion": kind == "close_patch" and row["health"] != "healthy",
    }


def exact_ceiling(
    references: pd.DataFrame, with_cues: bool, convention_known: bool = False
) -> dict[str, float] | None:
    """Mean per-slot and Exact ceilings over the records (None for records without the
    generator's state columns, e.g. a release)."""
    if any(c not in references or references[c].isna().any() for c in STATE_COLUMNS):
        return None
    rows = []
    for _, row in references.iterrows():
        conv = row["convention"] if convention_known else None
        c = slot_ceilings(row["primitive"], record_state(row), with_cues, conv)
        rows.append({**c, "exact": math.prod(c.values())})
    return pd.DataFrame(rows).mean().to_dict()


# ------------------------------------------------------------- linear probe


def vision_features(model, processor, images: list[np.ndarray]) -> np.ndarray:
    """Mean over image tokens of the vision tower's (merged) output, one row per image."""
    _, tokens = M.encode_images(model, processor, images, chunk=64)
    return np.stack([f.float().mean(dim=0).cpu().numpy() for f in tokens])


def colour_statistics(images: list[np.ndarray]) -> np.ndarray:
    """54 raw colour statistics per image (the baseline a vision tower must beat): channel
    means and standard deviations, and the mean colour of each cell of a 4x4 grid."""
    rows = []
    for image in images:
        x = np.asarray(image, dtype=np.float64) / 255.0
        h, w = x.shape[:2]
        cells = [
            x[i * h // 4 : (i + 1) * h // 4, j * w // 4 : (j + 1) * w // 4].mean(axis=(0, 1))
            for i in range(4)
            for j in range(4)
        ]
        rows.append(np.concatenate([x.mean(axis=(0, 1)), x.std(axis=(0, 1)), *cells]))
    return np.stack(rows)


PROBE_C_GRID = tuple(float(c) for c in np.logspace(-3, 1, 9))  # inverse L2 strengths tried
PROBE_FOLDS = 5


def scene_kind_rule(train: pd.DataFrame, test: pd.DataFrame) -> np.ndarray | None:
    """The primitive of each test record predicted from its true scene kind alone: the
    training split's most frequent primitive of that kind (its most frequent overall for
    a kind train lacks). A generated image tells the primitive only through the scene
    kind (`generator.SCENE_GIVEN_PRIMITIVE`), so this is the most a probe of any image
    features can reach there. None where a split has no scene for some record (a real
    release: its `scene` column is null)."""
    if any("scene" not in f or f["scene"].isna().any() for f in (train, test)):
        return None
    train_kind, test_kind = (f["scene"].map(grammar.scene_kind) for f in (train, test))
    rule = train["primitive"].groupby(train_kind).agg(lambda s: s.mode().iloc[0])
    return test_kind.map(rule).fillna(train["primitive"].mode().iloc[0]).to_numpy()


def fit_probe(train_x, train_y, seed: int = 0, c: float | None = None):
    """A standardised logistic regression fit on train. Its L2 strength is chosen per
    feature set and target from PROBE_C_GRID by 5-fold cross-validated accuracy on the
    training split alone (`c` fixes it instead): one fixed C over-fits the primitive's
    label noise (the image tells the primitive only through the scene kind, 0.6 of the
    time) the more the more features a set has. The search's `best_score_` is that
    cross-validated accuracy."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GridSearchCV, StratifiedKFold
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    clf = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000, random_state=seed))
    if c is not None:
        return clf.set_params(logisticregression__C=c).fit(train_x, train_y)
    grid = {"logisticregression__C": list(PROBE_C_GRID)}
    search = GridSearchCV(clf, grid, cv=StratifiedKFold(PROBE_FOLDS), scoring="accuracy")
    return search.fit(train_x, train_y)


def probe_predictions(
    train_x, train_y, test_x, seed: int = 0, c: float | None = None
) -> np.ndarray:
    """`fit_probe`'s predictions on test."""
    return fit_probe(train_x, train_y, seed, c).predict(test_x)


def probe_accuracy(train_x, train_y, test_x, test_y, seed: int = 0) -> float:
    return float((probe_predictions(train_x, train_y, test_x, seed) == np.asarray(test_y)).mean())


def bootstrap_interval(
    correct: np.ndarray, baseline: np.ndarray | None = None, n: int = BOOTSTRAP, seed: int = 0
) -> tuple[float, float, float]:
    """Accuracy (or, with `baseline`, the paired difference of accuracies) with its 95 %
    percentile bootstrap interval over the test records."""
    correct = np.asarray(correct, dtype=float)
    diff = correct - (0.0 if baseline is None else np.asarray(baseline, dtype=float))
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(diff), (n, len(diff)))
    means = diff[idx].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return float(diff.mean()), float(lo), float(hi)


def linear_probes(
    bases: dict[str, Any], processor, train: pd.DataFrame, test: pd.DataFrame, data_root
) -> list[dict[str, Any]]:
    """Per feature set (each base's frozen vision features, raw colour statistics) and
    target: accuracy on test with its bootstrap interval, and each base's paired
    difference to every other feature set; for the primitive also `scene_kind_rule` and
    its difference to colour (how much room the image leaves a probe over colour)."""
    train_images, test_images = load_images(train, data_root), load_images(test, data_root)
    features = {
        name: tuple(vision_features(model, processor, x) for x in (train_images, test_images))
        for name, model in bases.items()
    }
    features[COLOUR_BASELINE] = (colour_statistics(train_images), colour_statistics(test_images))
    rows = []
    for target in PROBE_TARGETS:
        truth = test[target].to_numpy()
        correct = {
            name: probe_predictions(tr, train[target], te) == truth
            for name, (tr, te) in features.items()
        }
        majority = float((truth == train[target].mode().iloc[0]).mean())
        ceiling = scene_kind_rule(train, test) if target == "primitive" else None
        if ceiling is not None:
            correct[SCENE_KIND_RULE] = ceiling == truth
        for name, hits in correct.items():
            acc, lo, hi = bootstrap_interval(hits)
            rows.append(
                {
                    "base": name,
                    "target": target,
                    "accuracy": acc,
                    "lo": lo,
                    "hi": hi,
                    "majority": majority,
                    "difference": False,
                }
            )
        pairs = [  # the base against the rest; the ceiling's headroom over colour
            *((name, other) for name in bases if name != "random-init" for other in correct),
            *([(SCENE_KIND_RULE, COLOUR_BASELINE)] if ceiling is not None else []),
        ]
        for name, other in pairs:
            if other != name:
                d, lo, hi = bootstrap_interval(correct[name], correct[other])
                rows.append(
                    {
                        "base": f"{name} - {other}",
                        "target": target,
                        "accuracy": d,
                        "lo": lo,
                        "hi": hi,
                        "majority": majority,
                        "difference": True,
                    }
                )
    return rows


# ------------------------------------------------------ held-out phrasings


@functools.cache
def heldout_phrasings(path: str | None = None) -> dict[str, list[str]]:
    with open(path or HELDOUT_PATH, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def heldout_pairs(test: pd.DataFrame, images_per_phrasing: int = HELDOUT_IMAGES, seed: int = 0):
    """Each held-out phrasing with `images_per_phrasing` test-split images of its own
    primitive, drawn without replacement, deterministically."""
    rng = np.random.default_rng(seed)
    rows = []
    for prim, phrasings in heldout_phrasings().items():
        pool = test[test["primitive"] == prim]
        if len(pool) == 0:
            raise ValueError(f"held-out phrasings: the test split has no '{prim}' record")
        for text in phrasings:
            take = rng.choice(len(pool), min(images_per_phrasing, len(pool)), replace=False)
            for i in sorted(take):
                rows.append(
                    {"instruction": text, "primitive": prim, "image": pool["image"].iloc[i]}
                )
    return pd.DataFrame(rows)


def heldout_accuracy(planner, pairs: pd.DataFrame, data_root, images=None) -> dict[str, float]:
    """Primitive accuracy of one planner on the held-out pairs: overall and per primitive;
    `images` are the pairs' images when the caller read them already."""
    images = load_images(pairs, data_root) if images is None else images
    texts = planner.predict(images, list(pairs["instruction"]))
    hit = np.array([parse_plan(t).primitive for t in texts]) == pairs["primitive"].to_numpy()
    out = {"all": float(hit.mean())}
    for prim in dict.fromkeys(pairs["primitive"]):
        out[prim] = float(hit[pairs["primitive"].to_numpy() == prim].mean())
    return out


# -------------------------------------------------------------------- table


def slot_accuracy(scores: pd.DataFrame) -> pd.DataFrame:
    """Per family and split: mean over seeds of each slot's accuracy (percent)."""
    rows = []
    for (family, split), group in scores.groupby(["family", "split"], sort=False):
        row = {"family": family, "split": split}
        for slot in vocab.PLAN_SLOTS:
            if group["seed"].notna().any():
                mean, _, _ = seed_aggregate(group, f"acc_{slot}")
            else:
                mean = float(group[f"acc_{slot}"].iloc[0])
            row[slot] = 100.0 * mean
        rows.append(row)
    return pd.DataFrame(rows)


def _with_interval(p: dict[str, Any] | None) -> str:
    if p is None:
        return ""
    if "lo" not in p:
        return fmt_num(100 * p["accuracy"])
    return f"{fmt_num(100 * p['accuracy'])} [{fmt_num(100 * p['lo'])}, {fmt_num(100 * p['hi'])}]"


def diagnostics_table(
    acc: pd.DataFrame,
    ceilings: dict[str, dict[str, dict[str, float]]],
    probes: list[dict],
    heldout: dict[str, dict[str, float]] | None = None,
):
    labels = {family: label for family, label, *_ in LAYOUT}
    table = Table(
        name="planner_diagnostics",
        caption=(
            "Planner diagnostics (beyond the paper). Per-slot accuracy (%) of every setting "
            "and split (mean over seeds; a rejected parse is wrong on every slot); the Exact "
            "ceiling (%) the CoralVLM generator's own plan model allows when the primitive "
            "and the image's visible state are known (mode of each slot under the pooled "
            f"conventions, slip {grammar.SLOT_SLIP}; with cues: the instruction's priority "
            "and purpose cues read when present; convention known: the record's own "
            "convention's mode); linear probes (%, 95 % bootstrap interval) of the frozen "
            "vision features and of raw colour statistics (and, for the primitive, the true "
            "scene kind's rule), fit on train, scored on the "
            "synthetic test split; primitive accuracy (%) on held-out operator phrasings."
        ),
        columns=[
            "Part",
            "Row",
            "Split",
            "Primitive",
            "View",
            "Priority",
            "Task type",
            "Exact",
            "Health",
        ],
    )
    table.section("Per-slot accuracy", rule_before=False)
    for r in acc.itertuples():
        cells = [fmt_num(getattr(r, s)) for s in vocab.PLAN_SLOTS]
        split = SPLIT_LABELS.get(r.split, r.split)
        table.add("accuracy", labels.get(r.family, r.family), split, *cells, "", "")
    table.section("Exact ceiling of the generator's annotation model (primitive known)")
    for variant, by_split in ceilings.items():
        for split, c in by_split.items():
            if c is None:
                continue
            cells = [fmt_num(100 * c[s]) for s in ("view", "priority", "task_type")]
            split = SPLIT_LABELS.get(split, split)
            table.add("ceiling", variant, split, "100.0", *cells, fmt_num(100 * c["exact"]), "")
    table.section("Linear probe of the frozen vision features")
    names = dict.fromkeys(p["base"] for p in probes if not p.get("difference"))
    for name in [*names, "majority answer"]:
        got = {p["target"]: p for p in probes if p["base"] == name}
        if name == "majority answer":
            got = {p["target"]: {"accuracy": p["majority"]} for p in probes}
        plain = ("majority answer", COLOUR_BASELINE, SCENE_KIND_RULE)
        label = name if name in plain else f"{name} base"
        prim, health = _with_interval(got.get("primitive")), _with_interval(got.get("health"))
        table.add("probe", label, "Synth", prim, "", "", "", "", health)
    for name in dict.fromkeys(p["base"] for p in probes if p.get("difference")):
        got = {p["target"]: p for p in probes if p["base"] == name}
        prim, health = _with_interval(got.get("primitive")), _with_interval(got.get("health"))
        table.add("probe difference", name, "Synth", prim, "", "", "", "", health)
    if heldout:
        table.section("Held-out operator phrasings (primitive accuracy, mean over seeds)")
        for setting, acc_by in heldout.items():
            for key, value in acc_by.items():
                split = "all" if key == "all" else vocab.label("primitive", key)
                table.add(
                    "held-out",
                    labels.get(setting, setting),
                    split,
                    fmt_num(100 * value),
                    "",
                    "",
                    "",
                    "",
                    "",
                )
    table.notes = [
        "Probe rows: accuracy of a standardised logistic regression on the mean-pooled "
        "frozen vision features (or on 54 raw colour statistics: channel means and SDs and "
        "a 4x4 grid of mean colours) for the primitive and for health, with the 95 % "
        f"percentile bootstrap interval over test records ({BOOTSTRAP} resamples); "
        "'a - b' rows: paired difference of accuracies (points); 'majority answer' always "
        "answers the training split's most frequent value; 'true scene kind' answers the "
        "training split's most frequent primitive of the record's true scene kind, the "
        "most a probe of any image features can reach on a generated release (its images "
        "tell the primitive only through the scene kind).",
        "Held-out rows: resources/planner/heldout_phrasings.yaml, each phrasing with "
        f"{HELDOUT_IMAGES} test-split images of its primitive; never used for any choice.",
    ]
    return table


def heldout_table(
    pairs: pd.DataFrame, data_root, base_dir, adapters_dir, seeds, settings, options
) -> dict[str, dict[str, float]]:
    """Mean over seeds of each adapter setting's held-out accuracies."""
    out = {}
    images = load_images(pairs, data_root)  # read once for every setting and seed
    base = None  # loaded by the first planner, then handed on (adapters unloaded, not merged)
    for setting in [s for s in HELDOUT_SETTINGS if s in settings]:
        runs = []
        for seed in seeds:
            spec = {
                "name": f"{setting}-{seed}",
                "kind": "adapter",
                "setting": setting,
                "seed": int(seed),
            }
            planner = load_planner(spec, base_dir, adapters_dir, base=base, **options)
            runs.append(heldout_accuracy(planner, pairs, data_root, images))
            base = planner.unload()
        out[setting] = {k: float(np.mean([r[k] for r in runs])) for k in runs[0]}
    return out


PROBE_COLUMNS = ["base", "target", "accuracy", "lo", "hi", "majority", "difference"]


def write_probes(
    *, splits_dir, data_root, base_dir, tiny_seed: int | None, config: dict[str, Any], out
) -> None:
    """The linear probes' rows (`linear_probes`) as `out` (Parquet, PROBE_COLUMNS). A job of
    its own: the probes read only the base and the data, so they run beside the adapters'
    training instead of at the end of the run."""
    device, dtype = M.resolve_compute(config["planner"].get("compute"))
    base, processor = M.load_base(base_dir, dtype=dtype, device=device)
    bases = {"pretrained" if tiny_seed is not None else "given": base}
    if tiny_seed is not None:
        bases = {"random-init": M.random_init_like(base_dir, tiny_seed).to(device), **bases}
    train = scorable(read_split(layout.split_file("train", splits_dir)))
    test = scorable(read_split(layout.split_file("test", splits_dir)))
    rows = linear_probes(bases, processor, train, test, data_root)
    write_parquet(out, pd.DataFrame(rows, columns=PROBE_COLUMNS), metadata=provenance(config))


def write_diagnostics(
    *,
    scores_path,
    probes_path,
    splits_dir,
    data_root,
    base_dir,
    stem,
    config: dict[str, Any],
    adapters_dir=None,
) -> None:
    scores = read_parquet(scores_path)
    cfg = config["planner"]
    splits = cfg["eval_splits"]
    refs = {s: scorable(read_split(layout.split_file(s, splits_dir))) for s in splits}
    ceilings = {
        name: {s: exact_ceiling(refs[s], cues, known) for s in splits}
        for name, cues, known in CEILINGS
    }
    probes = read_parquet(probes_path).to_dict("records")
    heldout = None
    if adapters_dir is not None:
        test = scorable(read_split(layout.split_file("test", splits_dir)))
        heldout = heldout_table(
            heldout_pairs(test),
            data_root,
            base_dir,
            adapters_dir,
            cfg["seeds"],
            cfg["settings"],
            inference_options(config),
        )
    table = diagnostics_table(slot_accuracy(scores), ceilings, probes, heldout)
    write_table(stem, table, provenance(config))


__all__ = [
    "exact_ceiling",
    "heldout_pairs",
    "linear_probes",
    "slot_ceilings",
    "write_diagnostics",
    "write_probes",
]
