"""The planner API used by the simulation and hardware stages.

    planner = load_planner({"name": "coralplan", "kind": "adapter", "setting": "full",
                            "seed": 42}, base_dir, adapters_dir)
    texts = planner.predict(images, task_texts)          # raw model text
    plans = [parse_plan(t) for t in texts]               # coralplan.planner.parser

Kinds: `adapter` (the base model with the LoRA adapter of `setting`/`seed`),
`keyword` (resources/planner/keyword_rules.yaml, instruction only) and
`majority` (the per-slot majority plan of the training split, written by the
planner_majority rule to `<adapters_dir>/majority/plan.json`). The sim
stage's fourth kind, `reference` (the executor-only cohort), has no model: its
plans come from the manifest (`coralplan.sim.plans.reference_plans`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from coralplan import layout
from coralplan.planner import controls, model

DEFAULT_BATCH_SIZE = 32
DEFAULT_MAX_NEW_TOKENS = 64


def adapter_dir(adapters_dir: str | Path, setting: str, seed: int) -> Path:
    return Path(layout.adapter_dir(setting, int(seed), adapters_dir))


def majority_path(adapters_dir: str | Path) -> Path:
    return Path(layout.majority_plan(adapters_dir))


class Planner:
    name: str

    def predict(self, images: list[np.ndarray | None], texts: list[str | None]) -> list[str]:
        raise NotImplementedError


class KeywordPlanner(Planner):
    def __init__(self, name: str = "keyword"):
        self.name = name

    def predict(self, images, texts):
        _check_batch(images, texts, need_images=False)
        return [controls.keyword_answer(t) for t in texts]


class MajorityPlanner(Planner):
    def __init__(self, plan: dict[str, str], name: str = "majority"):
        self.name = name
        self.plan = plan

    def predict(self, images, texts):
        _check_batch(images, texts, need_images=False)
        return [controls.majority_answer(self.plan)] * len(texts)


class AdapterPlanner(Planner):
    """Base Qwen2.5-VL + one LoRA adapter; greedy, batched, constrained by default."""

    def __init__(
        self,
        base_dir,
        adapter_path,
        setting: str,
        *,
        name: str = "",
        constrained: bool = True,
        batch_size: int = DEFAULT_BATCH_SIZE,
        max_new_tokens: int = DEFAULT_MAX_NEW_TOKENS,
        compute: dict | None = None,
        base: tuple | None = None,
    ):
        """`base`: what another planner's `unload()` gave back (the base model, processor
        and vision cache), wrapped instead of loading `base_dir` again; it must come from
        the same folder and compute."""
        from peft import PeftModel

        model.setting_uses_image(setting)  # validates the name
        adapter_path = Path(adapter_path)
        if not (adapter_path / "adapter_model.safetensors").exists():
            raise FileNotFoundError(f"no adapter at {adapter_path} (adapter_model.safetensors)")
        if base is None:
            device, dtype = model.resolve_compute(compute)
            base = (*model.load_base(base_dir, dtype=dtype, device=device), model.VisionCache())
        # The vision cache holds the base's frozen-tower features (LoRA never reaches the
        # vision encoder), so it goes with the base from one adapter to the next.
        base, self.processor, self.vision = base
        self.model = PeftModel.from_pretrained(base, adapter_path)
        self.model.eval()
        model.lean_lora(self.model)  # same ops, fewer Python calls per layer
        self.setting = setting
        self.name = name or f"{setting}-{adapter_path.name}"
        self.constrained = constrained
        self.batch_size = batch_size
        self.max_new_tokens = max_new_tokens
        self.trie = model.PlanTrie(self.processor.tokenizer, self.processor.eos_id)
        self.prompts: dict[str | None, str] = {}  # instruction -> chat prompt

    def predict(self, images, texts):
        use_image = model.setting_uses_image(self.setting)
        _check_batch(images, texts, need_images=use_image)
        out: list[str] = []
        for start in range(0, len(texts), self.batch_size):
            ims = images[start : start + self.batch_size] if use_image else None
            txt = texts[start : start + self.batch_size]
            batch_images = [_as_rgb(im) for im in ims] if use_image else [None] * len(txt)
            prompts = [self._prompt(t, use_image) for t in txt]
            out.extend(
                model.generate(
                    self.model,
                    self.processor,
                    batch_images,
                    prompts,
                    constrained=self.constrained,
                    max_new_tokens=self.max_new_tokens,
                    trie=self.trie,
                    vision=self.vision,
                )
            )
        return out

    def unload(self) -> tuple:
        """(base model, processor, vision cache) with this adapter's layers taken out
        (peft's unload: the base layers put back, nothing merged), for the next adapter
        over the same base; this planner is unusable afterwards."""
        base = self.model.unload()
        self.model = None
        return base, self.processor, self.vision

    def _prompt(self, text: str | None, use_image: bool) -> str:
        if text not in self.prompts:
            self.prompts[text] = self.processor.prompt(self.setting, text, use_image)
        return self.prompts[text]


def _as_rgb(image: Any) -> np.ndarray:
    arr = np.asarray(image)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        raise ValueError(f"planner images must be HxWx3 uint8 arrays, got {arr.shape} {arr.dtype}")
    return arr


def _check_batch(images, texts, need_images: bool) -> None:
    if need_images and (images is None or len(images) != len(texts)):
        n = "none" if images is None else len(images)
        raise ValueError(f"planner got {n} images for {len(texts)} texts")


def load_planner(spec: dict[str, Any], base_dir, adapters_dir, **options) -> Planner:
    """Planner for one `sim.planners` entry ({name, kind, setting, seed}).

    `options` (constrained, batch_size, max_new_tokens, compute = {device, dtype}, base = an
    earlier adapter planner's `unload()`) go to the adapter planner; defaults are the planner
    stage's defaults.
    """
    kind = spec.get("kind")
    name = spec.get("name") or str(kind)
    if kind == "keyword":
        return KeywordPlanner(name)
    if kind == "majority":
        path = majority_path(adapters_dir)
        if not path.exists():
            raise FileNotFoundError(f"planner '{name}': no majority plan at {path}")
        return MajorityPlanner(model.read_json(path), name)
    if kind == "adapter":
        for key in ("setting", "seed"):
            if spec.get(key) is None:
                raise ValueError(f"planner '{name}': kind adapter needs '{key}'")
        return AdapterPlanner(
            base_dir,
            adapter_dir(adapters_dir, spec["setting"], spec["seed"]),
            spec["setting"],
            name=name,
            **options,
        )
    if kind == "reference":
        raise ValueError(
            f"planner '{name}': kind reference has no model to load; it executes the "
            "manifest's reference primitive (coralplan.sim.plans.reference_plans)"
        )
    raise ValueError(f"planner '{name}': unknown kind '{kind}' (adapter, keyword or majority)")
