"""Tiny base and LoRA adapters: save/reload, determinism, answer-only loss, API."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from coralplan.planner import model as M
from coralplan.planner.api import load_planner
from coralplan.planner.data import read_split, training_records
from coralplan.planner.parser import parse_plan
from coralplan.planner.train import train_adapter

from .fixtures import make_splits

SIZES = dict(
    seed=0,
    vocab_size=512,
    hidden_size=64,
    num_layers=1,
    num_heads=2,
    num_kv_heads=1,
    intermediate_size=128,
    vision_hidden_size=32,
    vision_depth=1,
    vision_heads=2,
    vision_intermediate_size=64,
    image_size=56,
    initializer_range=0.1,
)
TRAIN = {"lr": 3e-3, "epochs": 1, "batch_size": 4, "max_steps": 3, "log_every": 1}
LORA = {"r": 16, "alpha": 32, "dropout": 0.0}


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("planner")
    make_splits(root, {"train": 16, "test": 6, "physical": 4}, size=56)
    records = training_records(
        read_split(root / "splits/train.parquet"), read_split(root / "splits/physical.parquet")
    )
    M.build_tiny_base(list(records["instruction"]), SIZES, root / "base")
    return root, records


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def train(world, out, seed=42, setting="full"):
    root, records = world
    train_adapter(
        base_dir=root / "base",
        records=records,
        data_root=root,
        setting=setting,
        seed=seed,
        train_cfg=TRAIN,
        lora_cfg=LORA,
        out_dir=out,
        resolved={"test": True},
    )
    return out


def test_tiny_base_reloads_with_identical_logits_and_rebuilds_identically(world, tmp_path):
    root, records = world
    model, proc = M.load_base(root / "base")
    image = np.random.default_rng(0).integers(0, 255, (56, 56, 3), dtype=np.uint8)
    inputs = proc([image, None], [proc.prompt("full", "look", True), proc.prompt("x", "y", False)])
    with torch.no_grad():
        a = model(**inputs).logits
    again, proc2 = M.load_base(root / "base")
    with torch.no_grad():
        b = again(
            **proc2(
                [image, None], [proc.prompt("full", "look", True), proc.prompt("x", "y", False)]
            )
        ).logits
    assert torch.equal(a, b)
    # The build is deterministic: same records and seed -> same weights and tokenizer.
    M.build_tiny_base(list(records["instruction"]), SIZES, tmp_path / "base")
    for name in ("model.safetensors", "tokenizer.json"):
        assert sha(tmp_path / "base" / name) == sha(root / "base" / name)
    cfg = json.loads((root / "base/config.json").read_text())
    assert cfg["architectures"] == ["Qwen2_5_VLForConditionalGeneration"]


def test_processor_expands_image_tokens_and_masks_the_prompt(world):
    root, _ = world
    _, proc = M.load_base(root / "base")
    image = np.zeros((56, 56, 3), np.uint8)
    prompts = [proc.prompt("full", "look closely", True)]
    inputs = proc([image], prompts, answers=['{"primitive": "orbit"}'])
    n_img = int(inputs["image_grid_thw"][0].prod()) // 4
    assert int(inputs["mm_token_type_ids"].sum()) == n_img
    assert int((inputs["input_ids"] == proc.image_token_id).sum()) == n_img
    labelled = inputs["labels"][0][inputs["labels"][0] != -100].tolist()
    answer = proc.tokenizer('{"primitive": "orbit"}', add_special_tokens=False)["input_ids"]
    assert labelled == answer + [proc.eos_id]  # loss only on the answer and its end token


def test_cached_vision_features_and_answer_only_logits_give_the_pixel_paths_loss(world):
    # collate_examples also keeps the output layer to the answer positions (logits_to_keep).
    from coralplan.planner.train import collate_examples, encode_examples, lora_model

    root, _ = world
    base, proc = M.load_base(root / "base")
    model = lora_model(base, LORA, seed=3)
    rng = np.random.default_rng(5)
    images = [rng.integers(0, 255, (56, 56, 3), dtype=np.uint8) for _ in range(3)] + [None]
    prompts = [proc.prompt("full", f"look at colony {i}", True) for i in range(3)]
    prompts.append(proc.prompt("instruction_only", "map the reef", False))
    answers = ['{"primitive": "orbit"}', '{"primitive": "survey"}', "{}", '{"view": "top"}']
    examples = encode_examples(base, proc, images, prompts, answers)
    assert examples[3].features is None and examples[0].features.shape[0] == 4

    def loss_and_grads(inputs):
        model.zero_grad(set_to_none=True)
        loss = model(**inputs).loss
        loss.backward()
        grads = [p.grad.clone() for p in model.parameters() if p.requires_grad]
        return loss.detach(), grads

    pixel_loss, pixel_grads = loss_and_grads(proc(images, prompts, answers))
    cached_loss, cached_grads = loss_and_grads(collate_examples(proc, examples, model))
    assert torch.allclose(pixel_loss, cached_loss, rtol=1e-6, atol=1e-7)
    for a, b in zip(pixel_grads, cached_grads, strict=True):
        assert torch.allclose(a, b, rtol=1e-5, atol=1e-7)


def test_training_is_deterministic_and_adapter_reloads_identically(world, tmp_path):
    root, _ = world
    a = train(world, tmp_path / "a")
    b = train(world, tmp_path / "b")
    assert sha(a / "adapter_model.safetensors") == sha(b / "adapter_model.safetensors")
    assert sorted(p.name for p in a.iterdir()) == [
        "adapter_config.json",
        "adapter_model.safetensors",
        "resolved_config.json",
    ]
    assert {oct(f.stat().st_mode & 0o777) for f in a.iterdir()} == {"0o644"}
    c = train(world, tmp_path / "c", seed=43)
    assert sha(c / "adapter_model.safetensors") != sha(a / "adapter_model.safetensors")
    cfg = json.loads((a / "adapter_config.json").read_text())
    assert "language_model" in cfg["target_modules"]

    adapters = tmp_path / "adapters"
    (adapters / "full").mkdir(parents=True)
    (a).rename(adapters / "full" / "seed42")
    spec = {"name": "p", "kind": "adapter", "setting": "full", "seed": 42}
    images = [
        np.random.default_rng(i).integers(0, 255, (56, 56, 3), dtype=np.uint8) for i in range(3)
    ]
    texts = ["Inspect the colony from multiple sides.", "Map the reef area.", "Look from above."]
    p1 = load_planner(spec, root / "base", adapters, batch_size=3)
    p2 = load_planner(spec, root / "base", adapters, batch_size=1)
    out1 = p1.predict(images, texts)
    assert out1 == p2.predict(images, texts)  # reload + batched == one at a time
    assert p1.predict(images[:1], texts[:1]) == out1[:1]
    for text in out1:  # constrained decoding: always a complete plan
        plan = parse_plan(text)
        assert plan.accepted and plan.n_fields == 4
    free = load_planner(spec, root / "base", adapters, constrained=False, max_new_tokens=24)
    assert all(isinstance(t, str) for t in free.predict(images, texts))
    with pytest.raises(ValueError, match="images"):
        p1.predict(images[:2], texts)
    # A base handed on by unload() (adapter layers out, nothing merged) serves the next
    # adapter as a freshly loaded one does.
    c.rename(adapters / "full" / "seed43")
    other = {**spec, "seed": 43}
    fresh = load_planner(other, root / "base", adapters, batch_size=3).predict(images, texts)
    handed = p1.unload()
    assert not any("lora_" in n for n, _ in handed[0].named_parameters())
    p3 = load_planner(other, root / "base", adapters, batch_size=3, base=handed)
    assert p3.predict(images, texts) == fresh
    p4 = load_planner(spec, root / "base", adapters, batch_size=3, base=p3.unload())
    assert p4.predict(images, texts) == out1


def test_bfloat16_training_and_inference_run_end_to_end(world, tmp_path):
    # The paper profile's dtype; on CPU here, so the dtype handling of the cached vision
    # features, the pixel values and generation is exercised without a GPU.
    root, records = world
    compute = {"device": "cpu", "dtype": "bfloat16"}
    train_adapter(
        base_dir=root / "base",
        records=records,
        data_root=root,
        setting="full",
        seed=42,
        train_cfg={**TRAIN, "compute": compute},
        lora_cfg=LORA,
        out_dir=tmp_path / "adapters" / "full" / "seed42",
        resolved={},
    )
    spec = {"name": "p", "kind": "adapter", "setting": "full", "seed": 42}
    planner = load_planner(spec, root / "base", tmp_path / "adapters", compute=compute)
    assert planner.model.dtype == torch.bfloat16
    image = np.random.default_rng(1).integers(0, 255, (56, 56, 3), dtype=np.uint8)
    (text,) = planner.predict([image], ["Map the reef area."])
    assert parse_plan(text).accepted


def test_lora_is_on_the_language_model_only(world):
    from coralplan.planner.train import lora_model

    root, _ = world
    base, _ = M.load_base(root / "base")
    model = lora_model(base, LORA, seed=1)
    trainable = [n for n, p in model.named_parameters() if p.requires_grad]
    assert trainable and all("language_model" in n and "lora_" in n for n in trainable)
    kinds = {n.split(".lora_")[0].rsplit(".", 1)[-1] for n in trainable}
    assert kinds == {"q_proj", "k_proj", "v_proj", "o_proj", "gate_proj", "up_proj", "down_proj"}


def test_lean_lora_gives_peft_bits_and_gradients(world):
    # The lean forward must be peft's ops in peft's order: the same output bits, the same
    # gradient bits; a layer in a state it does not cover (adapters disabled) keeps peft's.
    from peft.tuners.lora.layer import Linear as LoraLinear

    from coralplan.planner.train import lora_model

    root, _ = world
    runs = []
    for lean in (False, True):
        base, _ = M.load_base(root / "base")
        model = lora_model(base, LORA, seed=5)
        for name, p in model.named_parameters():
            if "lora_B" in name:  # B starts at zero: give it values so the LoRA term counts
                with torch.no_grad():
                    p.copy_(torch.randn(p.shape, generator=torch.Generator().manual_seed(1)))
        layers = [m for m in model.modules() if type(m) is LoraLinear]
        n = M.lean_lora(model) if lean else 0
        assert n == (len(layers) if lean else 0) and layers
        ids = torch.tensor([[3, 5, 7, 9, 11, 13]])
        out = model(input_ids=ids, attention_mask=torch.ones_like(ids)).logits
        out.sum().backward()
        grads = [p.grad.clone() for p in model.parameters() if p.requires_grad]
        with torch.no_grad(), model.disable_adapter():
            plain = model(input_ids=ids, attention_mask=torch.ones_like(ids)).logits
        runs.append((out.detach(), grads, plain))
    (out0, grads0, plain0), (out1, grads1, plain1) = runs
    assert torch.equal(out0, out1) and torch.equal(plain0, plain1)
    assert not torch.equal(out0, plain0)
    assert all(torch.equal(a, b) for a, b in zip(grads0, grads1, strict=True))


def test_linear_patch_embedding_is_the_convolution(world):
    # The loaded base's patch embedding is the matrix product; the Conv3d it replaces
    # (transformers' forward) gives the same numbers up to float summation order, and the
    # weight gradient likewise.
    root, _ = world
    model, _ = M.load_base(root / "base")
    embed = model.model.visual.patch_embed
    pixels = torch.randn(
        40, embed.proj.weight[0].numel(), generator=torch.Generator().manual_seed(3)
    )
    ours = embed(pixels)
    conv = type(embed).forward(embed, pixels)
    assert ours.shape == conv.shape == (40, embed.embed_dim)
    assert torch.allclose(ours, conv, atol=1e-5, rtol=1e-5) and not torch.equal(ours, 0 * ours)
    grads = []
    for out in (ours, conv):
        embed.proj.weight.grad = None
        (out**2).sum().backward(retain_graph=True)
        grads.append(embed.proj.weight.grad.clone())
    assert torch.allclose(*grads, atol=1e-4, rtol=1e-4)


def test_constrained_trie_covers_every_plan(world):
    root, _ = world
    _, proc = M.load_base(root / "base")
    trie = M.PlanTrie(proc.tokenizer, proc.eos_id)
    answers = M.all_plan_answers()
    assert len(answers) == 4 * 5 * 3 * 4
    ids = proc.tokenizer(answers[7], add_special_tokens=False)["input_ids"]
    for k in range(len(ids)):
        assert ids[k] in trie.allowed(ids[:k])
    assert trie.allowed(ids) == [proc.eos_id]


def test_precomputed_rope_positions_are_the_models_own(world):
    # Training passes each example's M-RoPE positions, computed once; they must be the
    # tensor the forward computes from the padded batch (get_rope_index).
    from coralplan.planner.train import collate_examples, encode_examples, lora_model

    root, _ = world
    base, proc = M.load_base(root / "base")
    model = lora_model(base, LORA, seed=3)
    rng = np.random.default_rng(6)
    images = [rng.integers(0, 255, (56, 56, 3), dtype=np.uint8) for _ in range(3)]
    prompts = [proc.prompt("full", "look " * (2 * i + 1), True) for i in range(3)]
    examples = encode_examples(base, proc, images, prompts, ["{}", '{"view": "top"}', "{}"])
    inputs = collate_examples(proc, examples, model)
    want, _ = base.model.get_rope_index(
        inputs["input_ids"],
        mm_token_type_ids=inputs["mm_token_type_ids"],
        image_grid_thw=inputs["image_grid_thw"],
        attention_mask=inputs["attention_mask"],
    )
    assert torch.equal(inputs["position_ids"], want)
    # Without an image there are no 3D positions to pass: the model numbers them itself.
    text_only = encode_examples(
        base, proc, [None], [proc.prompt("instruction_only", "x", False)], ["{}"]
    )
    assert "position_ids" not in collate_examples(proc, text_only, model)


def test_constrained_logits_step_the_trie_as_walking_it_does(world):
    root, _ = world
    _, proc = M.load_base(root / "base")
    trie = M.PlanTrie(proc.tokenizer, proc.eos_id)
    answers = M.all_plan_answers()
    seqs = [proc.tokenizer(a, add_special_tokens=False)["input_ids"] for a in answers[:3]]
    seqs[2] = seqs[2][:4] + [proc.pad_id] * 40  # leaves the tree: only <|im_end|> after
    width = max(map(len, seqs)) + 1
    ids = torch.tensor([(s + [proc.eos_id] * width)[:width] for s in seqs])
    prompt = torch.zeros((3, 5), dtype=torch.long)
    vocab = len(proc.tokenizer)
    for calls in (range(width), [0, 3, 4, 9]):  # in sequence, and out of sequence
        proc_ = M.ConstrainedPlanLogits(trie, prompt_len=5)
        for n in calls:
            scores = torch.randn(3, vocab)
            got = proc_(torch.cat([prompt, ids[:, :n]], dim=1), scores)
            for row in range(3):
                mask = torch.full((vocab,), float("-inf"))
                mask[trie.allowed(ids[row, :n].tolist())] = 0.0
                assert torch.equal(got[row], scores[row] + mask)


def test_vision_cache_gives_the_pixel_paths_answers(world, tmp_path):
    root, _ = world
    base, proc = M.load_base(root / "base")
    rng = np.random.default_rng(8)
    images = [rng.integers(0, 255, (56, 56, 3), dtype=np.uint8) for _ in range(4)]
    prompts = [proc.prompt("full", f"inspect colony {i}", True) for i in range(4)]
    cache = M.VisionCache(max_items=3)
    kw = dict(constrained=True, max_new_tokens=40)
    plain = M.generate(base, proc, images, prompts, **kw)
    assert M.generate(base, proc, images, prompts, vision=cache, **kw) == plain
    # Seen images in another order and batch; the bound empties the cache and re-encodes.
    order = [3, 1, 0, 2]
    again = M.generate(base, proc, [images[i] for i in order], prompts, vision=cache, **kw)
    assert again == M.generate(base, proc, [images[i] for i in order], prompts, **kw)
    assert len(cache.items) <= 4


@pytest.mark.parametrize("setting", ["full", "instruction_only"])
@pytest.mark.parametrize("constrained", [True, False])
@pytest.mark.parametrize("max_new_tokens", [40, 6])
def test_greedy_decode_gives_generates_tokens(world, setting, constrained, max_new_tokens):
    # The hand-written loop (forced runs of the trie fed in one forward) must choose the
    # tokens transformers' greedy generate chooses with the constrained logits processor.
    from transformers import LogitsProcessorList

    root, _ = world
    base, proc = M.load_base(root / "base")
    rng = np.random.default_rng(11)
    with_image = M.setting_uses_image(setting)
    images = [
        rng.integers(0, 255, (56, 56, 3), dtype=np.uint8) if with_image else None for _ in range(5)
    ]
    prompts = [proc.prompt(setting, "inspect " * (i + 1), with_image) for i in range(5)]
    inputs = M.to_device(proc(images, prompts), base)
    trie = M.PlanTrie(proc.tokenizer, proc.eos_id)
    procs = LogitsProcessorList([M.ConstrainedPlanLogits(trie, inputs["input_ids"].shape[1])])
    with torch.no_grad():
        want = base.generate(
            **inputs,
            max_new_tokens=max_new_tokens,
            do_sample=False,
            logits_processor=procs if constrained else LogitsProcessorList(),
            eos_token_id=proc.eos_id,
            pad_token_id=proc.pad_id,
        )[:, inputs["input_ids"].shape[1] :]
        got = M.greedy_decode(
            base,
            inputs,
            max_new_tokens=max_new_tokens,
            eos_id=proc.eos_id,
            pad_id=proc.pad_id,
            trie=trie if constrained else None,
        )
    assert got == want.tolist()
