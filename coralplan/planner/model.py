"""Base model, processor, prompt and constrained decoding of CoralPlan.

The tiny base and a local Qwen2.5-VL-7B-Instruct folder go through the same
code path: `Qwen2_5_VLForConditionalGeneration.from_pretrained(folder)`,
`AutoTokenizer` and `AutoImageProcessor`. `AutoProcessor` (Qwen2_5_VLProcessor)
is not used because it cannot be built without torchvision (its video
processor imports it) and no CPU torchvision wheel installs beside torch 2.13
here; `PlanProcessor` below does the processor's job for images and text: it
expands each `<|image_pad|>` to `grid_thw.prod() // merge**2` copies and sets
`mm_token_type_ids` (without them Qwen2.5-VL silently falls back to 1D
positions).
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from coralplan import vocab
from coralplan.layout import RESOURCES
from coralplan.planner.parser import plan_to_json

# torch is imported where it is used: it takes seconds, and the simulator, the twin and the
# planner's cheap commands import this module.
if TYPE_CHECKING:
    import torch

PROMPT_PATH = RESOURCES / "planner" / "prompt.yaml"
# Side of the CoralVLM images (data.generator.image_size's default): the size a base that
# does not pin one (the 7B) is shown, so every frame gives the training images' grid.
TRAINING_IMAGE_SIDE = 112
SETTINGS = ("full", "instruction_only", "image_only")
IMAGE_PAD = "<|image_pad|>"
SPECIAL_TOKENS = [
    "<|endoftext|>",
    "<|im_start|>",
    "<|im_end|>",
    "<|vision_start|>",
    "<|vision_end|>",
    "<|image_pad|>",
    "<|video_pad|>",
]
# Qwen2-VL's chat template, reduced to what CoralPlan sends (no tools, no
# video); the 7B folder keeps its own template.
CHAT_TEMPLATE = (
    "{% for message in messages %}<|im_start|>{{ message['role'] }}\n"
    "{% if message['content'] is string %}{{ message['content'] }}{% else %}"
    "{% for content in message['content'] %}"
    "{% if content['type'] == 'image' %}<|vision_start|><|image_pad|><|vision_end|>"
    "{% elif content['type'] == 'text' %}{{ content['text'] }}{% endif %}"
    "{% endfor %}{% endif %}<|im_end|>\n{% endfor %}"
    "{% if add_generation_prompt %}<|im_start|>assistant\n{% endif %}"
)
# The tiny base's pre-tokenizer: whitespace is dropped, then words, digits and punctuation
# runs are separate pieces, so a word is the same token in prose (" orbit") and in a JSON
# value ('"orbit'); Qwen2's expression glues one leading space or quote to the word, which
# makes them different tokens (and under LoRA the embeddings and output layer stay frozen).
# Dropping the spaces rather than keeping them as pieces of their own halves the length of
# every sequence (and so the cost of every step). Decoding is lossy only in the spaces
# between pieces, which no output needs: a plan's JSON parses the same without them (no
# vocabulary value holds a space).
TINY_WHITESPACE = r"\s+"
TINY_PRETOKENIZE = r"\p{L}+|\p{N}|[^\s\p{L}\p{N}]+"


def pinned_side(image_processor) -> int | None:
    """The square side a processor pins every image to (the tiny base: shortest and longest
    edge both side**2 pixels), or None when it keeps a range of sizes (the 7B)."""
    size = getattr(image_processor, "size", None) or {}
    lo, hi = size.get("shortest_edge"), size.get("longest_edge")
    if lo is None or lo != hi:
        return None
    side = math.isqrt(int(hi))
    return side if side * side == int(hi) else None


def training_view(image: np.ndarray, side: int) -> np.ndarray:
    """The planner's one image path: centre-crop to the training images' square aspect,
    then resize to `side` x `side` (the CoralVLM image size). A 160x120 pool frame and a
    112x112 training image then give the same patch grid (4x4 merged tokens at 112);
    without this the processor keeps the frame's 4:3 aspect and makes a 3x4 grid that
    never occurs in training. Images already `side` x `side` pass unchanged."""
    from PIL import Image

    arr = np.asarray(image)
    h, w = arr.shape[:2]
    if (h, w) == (side, side):
        return arr
    m = min(h, w)
    top, left = (h - m) // 2, (w - m) // 2
    crop = np.ascontiguousarray(arr[top : top + m, left : left + m])
    if m == side:
        return crop
    return np.asarray(Image.fromarray(crop).resize((side, side), Image.Resampling.BICUBIC))


def exact_pixels(image_processor, views: list[np.ndarray]):
    """What `image_processor(images=views, return_tensors="pt")` returns, bit for bit, for
    the case every planner call is: transformers' Qwen2VLImageProcessorPil on same-shape
    uint8 RGB arrays its smart_resize keeps at their size. That processor walks each image
    through PIL (RGB conversion, a same-size resize, both copies) and numpy calls in
    Python (about 1 ms an image); here the batch takes its ops at once: float64 times the
    rescale factor, cast to float32, minus the float32 mean, over the float32 std (its
    rescale and normalise, elementwise, so the layout does not change a bit), then its
    patch order. None for anything else (the caller then runs the processor)."""
    from transformers import BatchFeature, Qwen2VLImageProcessorPil
    from transformers.models.qwen2_vl.image_processing_pil_qwen2_vl import smart_resize

    ip = image_processor
    if type(ip) is not Qwen2VLImageProcessorPil or not views:
        return None
    if not (ip.do_rescale and ip.do_normalize and ip.do_convert_rgb):
        return None
    shape = views[0].shape
    if any(not isinstance(v, np.ndarray) or v.dtype != np.uint8 or v.shape != shape for v in views):
        return None
    p, m, t = ip.patch_size, ip.merge_size, ip.temporal_patch_size
    if len(shape) != 3 or shape[2] != 3 or shape[0] in (1, 3, 4):
        return None  # not unambiguously channels-last RGB
    h, w = shape[:2]
    size = ip.size
    if ip.do_resize and smart_resize(
        h, w, factor=p * m, min_pixels=size["shortest_edge"], max_pixels=size["longest_edge"]
    ) != (h, w):
        return None
    if h % (p * m) or w % (p * m):
        return None
    mean = np.array(ip.image_mean, dtype=np.float32)
    std = np.array(ip.image_std, dtype=np.float32)
    if mean.shape != (3,) or std.shape != (3,):
        return None
    # The processor's per-pixel ops on the 256 values a channel can take, then looked up:
    # the same float32 results as computing them pixel by pixel.
    values = (np.arange(256, dtype=np.uint8).astype(np.float64) * ip.rescale_factor).astype(
        np.float32
    )
    table = (values[None, :] - mean[:, None]) / std[:, None]
    n, gh, gw = len(views), h // p, w // p
    # Its patch order, taken on the uint8 pixels: (image, row and column blocks, rows and
    # columns within a merge block, channel, patch row, patch column), each patch repeated
    # temporal_patch_size times.
    u = np.stack(views).reshape(n, gh // m, m, p, gw // m, m, p, 3)
    u = u.transpose(0, 1, 4, 2, 5, 7, 3, 6)
    out = np.empty((*u.shape[:5], 3, t, p, p), dtype=np.float32)
    for c in range(3):
        out[:, :, :, :, :, c] = table[c][u[:, :, :, :, :, c]][:, :, :, :, :, None]
    grids = np.array([[1, gh, gw]] * n, dtype=np.int64)
    return BatchFeature(
        data={"pixel_values": out.reshape(n * gh * gw, 3 * t * p * p), "image_grid_thw": grids},
        tensor_type="pt",
    )


@functools.cache
def load_prompt(path: str | None = None) -> dict[str, str]:
    with open(path or PROMPT_PATH, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def messages_for(setting: str, instruction: str | None, with_image: bool) -> list[dict]:
    """Chat messages of one record under a setting (full / instruction_only / image_only)."""
    prompt = load_prompt()
    if setting == "image_only" or instruction is None:
        text = prompt["user_without_instruction"]
    else:
        text = prompt["user_with_instruction"].format(instruction=instruction)
    content: list[dict] = [{"type": "image"}] if with_image else []
    content.append({"type": "text", "text": text})
    return [
        {"role": "system", "content": prompt["system"]},
        {"role": "user", "content": content},
    ]


def setting_uses_image(setting: str) -> bool:
    if setting not in SETTINGS:
        raise ValueError(f"unknown planner setting '{setting}' (expected one of {SETTINGS})")
    return setting != "instruction_only"


def all_plan_answers() -> list[str]:
    """Every well-formed plan in canonical serialisation (the constrained output space)."""
    slots = [vocab.values(s) for s in vocab.PLAN_SLOTS]
    return [
        plan_to_json(dict(zip(vocab.PLAN_SLOTS, combo, strict=True)))
        for combo in itertools.product(*slots)
    ]


# ---------------------------------------------------------------- tiny base


def prompt_texts() -> list[str]:
    """The text every prompt carries: the chat roles and the prompt template's fixed parts."""
    prompt = load_prompt()
    return [
        "system user assistant",
        prompt["system"],
        prompt["user_with_instruction"].replace("{instruction}", ""),
        prompt["user_without_instruction"],
    ]


def tokenizer_texts(texts: list[str]) -> list[str]:
    """What the tiny base's tokenizer is trained on: `texts`, every plan once, and the prompt
    template as often as the texts (every prompt the base reads carries it), so the
    template's words are whole tokens rather than fragments repeated in every sequence."""
    return [*texts, *all_plan_answers(), *prompt_texts() * max(1, len(texts))]


def build_tokenizer(texts: list[str], vocab_size: int):
    from tokenizers import Regex, Tokenizer, decoders, models, normalizers, pre_tokenizers, trainers
    from transformers import PreTrainedTokenizerFast

    tok = Tokenizer(models.BPE())
    # Case and whitespace are normalised inside the tokenizer (saved with it in
    # tokenizer.json, so every later load gets them): "Orbit", "ORBIT" and "orbit" are one
    # token, and runs of spaces or newlines one space. Special tokens are not normalised.
    tok.normalizer = normalizers.Sequence(
        [normalizers.NFC(), normalizers.Lowercase(), normalizers.Replace(Regex(r"\s+"), " ")]
    )
    tok.pre_tokenizer = pre_tokenizers.Sequence(
        [
            pre_tokenizers.Split(Regex(TINY_WHITESPACE), behavior="removed"),
            pre_tokenizers.Split(Regex(TINY_PRETOKENIZE), behavior="isolated"),
            pre_tokenizers.ByteLevel(add_prefix_space=False, use_regex=False),
        ]
    )
    tok.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(
        vocab_size=vocab_size,
        special_tokens=SPECIAL_TOKENS,
        initial_alphabet=pre_tokenizers.ByteLevel.alphabet(),
        show_progress=False,
    )
    tok.train_from_iterator(texts, trainer=trainer)
    # The generic fast tokenizer keeps the pipeline as built; Qwen2Tokenizer would replace
    # the normalizer with its own (NFC only) on construction and on reload.
    tokenizer = PreTrainedTokenizerFast(
        tokenizer_object=tok,
        eos_token="<|im_end|>",
        pad_token="<|endoftext|>",
        additional_special_tokens=SPECIAL_TOKENS,
    )
    tokenizer.chat_template = CHAT_TEMPLATE
    return tokenizer


def tiny_config(tokenizer, sizes: dict[str, Any]):
    from transformers import Qwen2_5_VLConfig

    hidden, heads = sizes["hidden_size"], sizes["num_heads"]
    head_dim = hidden // heads
    # mrope_section (temporal, height, width) must sum to head_dim / 2.
    half = head_dim // 2
    mrope = [half - 2 * (half * 3 // 8), half * 3 // 8, half * 3 // 8]
    ids = {t: tokenizer.convert_tokens_to_ids(t) for t in SPECIAL_TOKENS}
    text = dict(
        vocab_size=len(tokenizer),
        hidden_size=hidden,
        intermediate_size=sizes["intermediate_size"],
        num_hidden_layers=sizes["num_layers"],
        num_attention_heads=heads,
        num_key_value_heads=sizes["num_kv_heads"],
        max_position_embeddings=2048,
        rope_parameters={"rope_type": "default", "rope_theta": 10000.0, "mrope_section": mrope},
        initializer_range=sizes["initializer_range"],
        tie_word_embeddings=False,
        bos_token_id=None,
        eos_token_id=ids["<|im_end|>"],
        pad_token_id=ids["<|endoftext|>"],
    )
    vision = dict(
        depth=sizes["vision_depth"],
        hidden_size=sizes["vision_hidden_size"],
        intermediate_size=sizes["vision_intermediate_size"],
        num_heads=sizes["vision_heads"],
        out_hidden_size=hidden,
        fullatt_block_indexes=[sizes["vision_depth"] - 1],  # must name an existing layer
        patch_size=14,
        spatial_merge_size=2,
        temporal_patch_size=2,
        window_size=112,
        initializer_range=sizes["initializer_range"],
    )
    return Qwen2_5_VLConfig(
        text_config=text,
        vision_config=vision,
        image_token_id=ids["<|image_pad|>"],
        video_token_id=ids["<|video_pad|>"],
        vision_start_token_id=ids["<|vision_start|>"],
        vision_end_token_id=ids["<|vision_end|>"],
        eos_token_id=ids["<|im_end|>"],
        pad_token_id=ids["<|endoftext|>"],
        tie_word_embeddings=False,
    )


def build_tiny_base(
    texts: list[str],
    sizes: dict[str, Any],
    out_dir: str | Path,
    train: Callable[[Any, PlanProcessor], dict] | None = None,
) -> dict | None:
    """Tokenizer trained on `tokenizer_texts(texts)`, image processor and a Qwen2.5-VL
    initialised from `sizes["seed"]`; `train(model, processor)` (pretraining) runs before
    the folder is written. Returns what `train` returned."""
    import torch
    from transformers import Qwen2_5_VLForConditionalGeneration

    tokenizer = build_tokenizer(tokenizer_texts(texts), sizes["vocab_size"])
    config = tiny_config(tokenizer, sizes)
    torch.manual_seed(sizes["seed"])
    model = linear_patch_embed(Qwen2_5_VLForConditionalGeneration(config))
    model.eval()
    image_processor = tiny_image_processor(sizes["image_size"])
    summary = train(model, PlanProcessor(tokenizer, image_processor)) if train else None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model.save_pretrained(out, safe_serialization=True)
    tokenizer.save_pretrained(out)
    image_processor.save_pretrained(out)
    return summary


def tiny_image_processor(side: int):
    """The tiny base's image processor: every image resized to `side` x `side` pixels."""
    from transformers import Qwen2VLImageProcessorPil

    pixels = side**2
    return Qwen2VLImageProcessorPil(
        size={"shortest_edge": pixels, "longest_edge": pixels}, patch_size=14, merge_size=2
    )


def random_init_like(base_dir: str | Path, seed: int):
    """The random initialisation a tiny base started from (its config, torch seed `seed`)."""
    import torch
    from transformers import AutoConfig, Qwen2_5_VLForConditionalGeneration

    config = AutoConfig.from_pretrained(base_dir)
    torch.manual_seed(seed)
    model = linear_patch_embed(Qwen2_5_VLForConditionalGeneration(config))
    return model.eval()


# ----------------------------------------------------------------- loading


def load_base(base_dir: str | Path, dtype: torch.dtype | None = None, device: str = "cpu"):
    """(model, PlanProcessor) from a `save_pretrained` folder: the tiny base or the 7B;
    `dtype` None is float32."""
    import torch
    from transformers import AutoImageProcessor, AutoTokenizer, Qwen2_5_VLForConditionalGeneration

    dtype = torch.float32 if dtype is None else dtype

    base_dir = Path(base_dir)
    if not (base_dir / "config.json").exists():
        raise FileNotFoundError(
            f"planner base folder {base_dir} has no config.json "
            "(build it with the planner_base rule or point planner.base at "
            "a local Qwen2.5-VL folder)"
        )
    tokenizer = AutoTokenizer.from_pretrained(base_dir)
    image_processor = AutoImageProcessor.from_pretrained(base_dir)
    model = Qwen2_5_VLForConditionalGeneration.from_pretrained(base_dir, dtype=dtype)
    linear_patch_embed(model)
    model.to(device)
    model.eval()
    return model, PlanProcessor(tokenizer, image_processor)


def linear_patch_embed(model):
    """Give the vision tower's patch embedding the matrix product its Conv3d computes: the
    kernel is the whole patch and the stride the kernel, so the convolution is one dot
    product per patch and filter. The same weights and the same function (not the same
    float sums); on CPU the Conv3d is a third of a vision training step (mkldnn's
    backward), the product a few per cent. Returns `model`."""
    embed = model.model.visual.patch_embed
    embed.forward = functools.partial(_linear_patch_embed_forward, embed)
    return model


def _linear_patch_embed_forward(embed, hidden_states):
    from torch.nn.functional import linear

    weight = embed.proj.weight
    flat = weight.reshape(weight.shape[0], -1)
    return linear(hidden_states.to(dtype=weight.dtype).reshape(-1, flat.shape[1]), flat)


def lean_lora(peft_model) -> int:
    """Give each LoRA linear layer of `peft_model` a forward with fewer Python calls that
    computes peft's own ops in peft's order (`base_layer(x) + lora_B(lora_A(x)) * scaling`,
    F.linear being what nn.Linear calls), so the tokens and every output byte stay the
    same; the weights are not merged (merging rounds differently). It saves peft's
    per-call bookkeeping, about 40 us a layer call (measured; small beside a forward).
    A layer in any other state (merged,
    adapters disabled, dropout, a variant, several adapters, other dtypes or arguments)
    keeps peft's forward. Returns the number of layers given the lean forward."""
    import torch
    from peft.tuners.lora.layer import Linear as LoraLinear

    n = 0
    for module in peft_model.modules():
        if type(module) is not LoraLinear:
            continue
        names = [a for a in module.active_adapters if a in module.lora_A.keys()]
        if len(names) != 1 or names[0] in module.lora_variant:
            continue
        name = names[0]
        base, lora_a, lora_b = module.base_layer, module.lora_A[name], module.lora_B[name]
        plain = all(type(m) is torch.nn.Linear for m in (base, lora_a, lora_b))
        if not plain or lora_a.bias is not None or lora_b.bias is not None:
            continue
        if type(module.lora_dropout[name]) is not torch.nn.Identity:
            continue
        module.forward = functools.partial(
            _lean_lora_forward, module, base, lora_a, lora_b, module.scaling[name]
        )
        n += 1
    return n


def _lean_lora_forward(module, base, lora_a, lora_b, scaling, x, *args, **kwargs):
    from torch.nn.functional import linear

    weight = lora_a.weight
    # One dtype throughout: peft's input cast and its cast of the sum back are no-ops.
    same = x.dtype == weight.dtype == base.weight.dtype == lora_b.weight.dtype
    if args or kwargs or module.merged or module.disable_adapters or not same:
        return type(module).forward(module, x, *args, **kwargs)
    return linear(x, base.weight, base.bias) + linear(linear(x, weight), lora_b.weight) * scaling


class PlanProcessor:
    """Images + chat prompts -> model inputs (left-padded), and answer labels."""

    def __init__(self, tokenizer, image_processor, image_side: int | None = None):
        self.tokenizer = tokenizer
        self.image_processor = image_processor
        # Every image (training, prediction, sim, twin, real logs) is brought to this side
        # by `training_view` before the image processor.
        self.image_side = image_side or pinned_side(image_processor) or TRAINING_IMAGE_SIDE
        if tokenizer.chat_template is None:
            tokenizer.chat_template = CHAT_TEMPLATE
        self.image_token_id = tokenizer.convert_tokens_to_ids(IMAGE_PAD)
        self.eos_id = tokenizer.convert_tokens_to_ids("<|im_end|>")
        self.pad_id = tokenizer.pad_token_id if tokenizer.pad_token_id is not None else self.eos_id
        self.merge = getattr(image_processor, "merge_size", 2)

    def prompt(self, setting: str, instruction: str | None, with_image: bool) -> str:
        return self.tokenizer.apply_chat_template(
            messages_for(setting, instruction, with_image),
            tokenize=False,
            add_generation_prompt=True,
        )

    def __call__(
        self,
        images: list[np.ndarray | None],
        prompts: list[str],
        answers: list[str] | None = None,
    ) -> dict[str, torch.Tensor]:
        present = [im for im in images if im is not None]
        out: dict[str, torch.Tensor] = {}
        grids = iter(())
        if present:
            vis = self.pixels(present)
            out["pixel_values"] = vis["pixel_values"]
            out["image_grid_thw"] = vis["image_grid_thw"]
            grids = iter(vis["image_grid_thw"])
        encoded = []
        for i, (image, prompt) in enumerate(zip(images, prompts, strict=True)):
            grid = next(grids) if image is not None else None
            answer = answers[i] if answers is not None else None
            encoded.append(self.tokenize(prompt, grid, answer, index=i))
        out.update(self.collate(encoded, with_labels=answers is not None))
        return out

    def pixels(self, images: list[np.ndarray]) -> dict[str, torch.Tensor]:
        """pixel_values and image_grid_thw of images, through the one image path."""
        views = [training_view(im, self.image_side) for im in images]
        fast = exact_pixels(self.image_processor, views)
        return fast if fast is not None else self.image_processor(images=views, return_tensors="pt")

    def image_tokens(self, grid_thw: torch.Tensor) -> int:
        """How many <|image_pad|> tokens one image of this patch grid takes."""
        return int(grid_thw.prod()) // self.merge**2

    def tokenize(
        self,
        prompt: str,
        grid_thw: torch.Tensor | None,
        answer: str | None = None,
        index: int = 0,
    ) -> tuple[list[int], list[int]]:
        """(input ids, labels) of one prompt; labels are -100 except on the answer and the
        closing <|im_end|>. `grid_thw` is the image's patch grid, None without an image."""
        if grid_thw is not None:
            if prompt.count(IMAGE_PAD) != 1:
                raise ValueError(f"prompt {index} must hold exactly one {IMAGE_PAD}")
            prompt = prompt.replace(IMAGE_PAD, IMAGE_PAD * self.image_tokens(grid_thw))
        elif IMAGE_PAD in prompt:
            raise ValueError(f"prompt {index} holds {IMAGE_PAD} but no image was given")
        ids = self.tokenizer(prompt, add_special_tokens=False)["input_ids"]
        labels = [-100] * len(ids)
        if answer is not None:
            ans = self.tokenizer(answer, add_special_tokens=False)["input_ids"]
            ans = ans + [self.eos_id]  # learn to stop
            ids, labels = ids + ans, labels + ans
        return ids, labels

    def collate(
        self, encoded: list[tuple[list[int], list[int]]], with_labels: bool
    ) -> dict[str, torch.Tensor]:
        """Left-padded input_ids, attention_mask, mm_token_type_ids (and labels)."""
        import torch

        width = max(len(ids) for ids, _ in encoded)
        input_ids = torch.full((len(encoded), width), self.pad_id, dtype=torch.long)
        attention = torch.zeros((len(encoded), width), dtype=torch.long)
        label_t = torch.full((len(encoded), width), -100, dtype=torch.long)
        for i, (ids, lab) in enumerate(encoded):
            input_ids[i, width - len(ids) :] = torch.tensor(ids)
            attention[i, width - len(ids) :] = 1
            label_t[i, width - len(lab) :] = torch.tensor(lab)
        out = {
            "input_ids": input_ids,
            "attention_mask": attention,
            "mm_token_type_ids": (input_ids == self.image_token_id).to(torch.int32),
        }
        if with_labels:
            out["labels"] = label_t
        return out


# ------------------------------------------------------ constrained decoding


class PlanTrie:
    """Token-level prefix tree of every canonical plan answer followed by <|im_end|>."""

    OFF = -1  # the state of a sequence that left the tree: only <|im_end|> is allowed

    def __init__(self, tokenizer, eos_id: int):
        self.eos_id = eos_id
        # Numbered states (0 is the root): children[state] maps a token to the next state,
        # so decoding steps each row one token at a time instead of walking from the root.
        self.children: list[dict[int, int]] = [{}]
        for answer in all_plan_answers():
            state = 0
            for tok in tokenizer(answer, add_special_tokens=False)["input_ids"] + [eos_id]:
                if tok not in self.children[state]:
                    self.children[state][tok] = len(self.children)
                    self.children.append({})
                state = self.children[state][tok]

    def walk(self, generated: list[int]) -> int:
        """The state `generated` leads to from the root."""
        state = 0
        for tok in generated:
            state = self.step(state, tok)
        return state

    def allowed(self, generated: list[int]) -> list[int]:
        return self.allowed_in(self.walk(generated))

    def step(self, state: int, tok: int) -> int:
        return self.OFF if state == self.OFF else self.children[state].get(tok, self.OFF)

    def allowed_in(self, state: int) -> list[int]:
        """`allowed` of the sequence that led to `state` (the same list, in the same order)."""
        return [self.eos_id] if state == self.OFF else list(self.children[state]) or [self.eos_id]


class ConstrainedPlanLogits:
    """LogitsProcessor: only tokens that continue some well-formed plan are allowed.

    Each row's place in the trie is kept between steps and advanced by its last token;
    each state's mask row (0 on its allowed tokens, -inf elsewhere) is built once."""

    def __init__(self, trie: PlanTrie, prompt_len: int):
        self.trie = trie
        self.prompt_len = prompt_len
        self._states: list[int] = []
        self._seen = -1  # generated tokens the states account for
        self._rows: dict[int, torch.Tensor] = {}

    def __call__(self, input_ids: torch.LongTensor, scores: torch.FloatTensor) -> torch.FloatTensor:
        n = input_ids.shape[1] - self.prompt_len
        if n > 0 and len(self._states) == input_ids.shape[0] and self._seen == n - 1:
            last = input_ids[:, -1].tolist()
            self._states = [self.trie.step(s, t) for s, t in zip(self._states, last, strict=True)]
        else:  # first step, or a call out of sequence: from the root
            self._states = [self.trie.walk(g) for g in input_ids[:, self.prompt_len :].tolist()]
        self._seen = n
        return self.masked(scores, self._states)

    def masked(self, scores: torch.FloatTensor, states: list[int]) -> torch.FloatTensor:
        """`scores` with -inf on every token the trie does not allow in each row's state."""
        import torch

        rows = []
        for state in states:
            row = self._rows.get(state)
            if row is None:
                row = torch.full_like(scores[0], float("-inf"))
                row[self.trie.allowed_in(state)] = 0.0
                self._rows[state] = row
            rows.append(row)
        return scores + torch.stack(rows)


def vision_tokens(model, pixel_values, grid_thw):
    """The vision tower's merged output, one (tokens, hidden) tensor per image."""
    return model.get_image_features(pixel_values, grid_thw, return_dict=True).pooler_output


def encode_images(model, processor: PlanProcessor, images: list[np.ndarray], chunk: int = 0):
    """(image_grid_thw rows, vision tokens) per image from the frozen tower, `chunk` images
    per pass (0: all in one)."""
    import torch

    step = chunk or max(len(images), 1)
    grids, tokens = [], []
    with torch.no_grad():
        for first in range(0, len(images), step):
            vis = processor.pixels(images[first : first + step])
            grid = vis["image_grid_thw"]
            pixels = vis["pixel_values"].to(model.device, model.dtype)
            grids.extend(grid)
            tokens.extend(vision_tokens(model, pixels, grid.to(model.device)))
    return grids, tokens


class VisionCache:
    """The frozen vision tower's output per image, by content: the offline predictions of
    one adapter show the same split images several times (the split, its shuffles, the
    probes). The tower encodes each image on its own (its attention never crosses images),
    so an image's features do not depend on the batch it came in (tested); the cache only
    skips repeated work. Bounded: it is emptied before a batch would take it past
    `max_items` (8 KB each for the tiny base)."""

    def __init__(self, max_items: int = 4096):
        self.max_items = max_items
        self.items: dict[bytes, tuple[torch.Tensor, torch.Tensor]] = {}

    @staticmethod
    def key(image: np.ndarray) -> bytes:
        import hashlib

        arr = np.ascontiguousarray(image)
        h = hashlib.blake2b(str((arr.shape, arr.dtype.str)).encode(), digest_size=16)
        h.update(arr.tobytes())
        return h.digest()

    def encode(self, model, processor: PlanProcessor, images: list[np.ndarray]):
        """(image_grid_thw, per-image features) of `images`, encoding only unseen ones."""
        import torch

        keys = [self.key(im) for im in images]
        missing = list(dict.fromkeys(k for k in keys if k not in self.items))
        if len(self.items) + len(missing) > self.max_items:
            self.items.clear()
            missing = list(dict.fromkeys(keys))
        if missing:
            first = {k: im for k, im in zip(keys, images, strict=True)}
            grids, feats = encode_images(model, processor, [first[k] for k in missing])
            self.items.update(zip(missing, zip(grids, feats, strict=True), strict=True))
        grids = torch.stack([self.items[k][0] for k in keys])
        return grids, tuple(self.items[k][1] for k in keys)


def generate(
    model,
    processor: PlanProcessor,
    images,
    prompts,
    *,
    constrained: bool,
    max_new_tokens: int,
    trie: PlanTrie | None = None,
    vision: VisionCache | None = None,
) -> list[str]:
    """Greedy batched generation; returns the raw decoded answers. With `vision`, image
    features come from (and go to) that cache instead of the pixels of this batch."""
    import torch

    present = [im for im in images if im is not None]
    if vision is not None and present:
        from transformers.modeling_outputs import BaseModelOutputWithPooling

        grids, feats = vision.encode(model, processor, present)
        grid_iter = iter(grids)
        encoded = [
            processor.tokenize(p, next(grid_iter) if im is not None else None, index=i)
            for i, (im, p) in enumerate(zip(images, prompts, strict=True))
        ]
        inputs = to_device(processor.collate(encoded, with_labels=False), model)
        inputs["image_grid_thw"] = grids.to(model.device)
        pooled = BaseModelOutputWithPooling(pooler_output=feats)
        inputs["mm_encoder_outputs"] = {"image": pooled}
    else:
        inputs = to_device(processor(images, prompts), model)
    if constrained:
        trie = trie or PlanTrie(processor.tokenizer, processor.eos_id)
    with torch.no_grad():
        out = greedy_decode(
            model,
            inputs,
            max_new_tokens=max_new_tokens,
            eos_id=processor.eos_id,
            pad_id=processor.pad_id,
            trie=trie if constrained else None,
        )
    return processor.tokenizer.batch_decode(out, skip_special_tokens=True)


def greedy_decode(
    model,
    inputs: dict[str, Any],
    *,
    max_new_tokens: int,
    eos_id: int,
    pad_id: int,
    trie: PlanTrie | None = None,
) -> list[list[int]]:
    """The new tokens of greedy search over the KV cache, per row (finished rows padded
    with `pad_id`), masked by `trie` when given.

    It is `model.generate(do_sample=False)` with `ConstrainedPlanLogits` (tested to give
    the same tokens) without generate's per-step bookkeeping, and each forward gets
    generate's inputs: the prompt's 4-row M-RoPE positions (`_prepare_position_ids_for_
    generation`, text positions first), then the new tokens only, positions and attention
    mask extended by one per token, `mm_token_type_ids` by zeros, `logits_to_keep=1`, the
    vision inputs in the prefill only. One change: when every unfinished row is in a trie
    state that allows a single token (most of a plan's JSON), those tokens need no logits,
    so the run of them is fed in one forward instead of one forward each."""
    import torch
    from transformers import DynamicCache

    base = model.get_base_model() if hasattr(model, "get_base_model") else model
    ids = inputs["input_ids"]
    batch = ids.shape[0]
    extra = {k: v for k, v in inputs.items() if k != "input_ids"}
    position = base._prepare_position_ids_for_generation(ids, extra)
    mask = extra.pop("attention_mask")
    token_types = extra.pop("mm_token_type_ids")
    prefill_only = ("pixel_values", "mm_encoder_outputs")
    later = {k: v for k, v in extra.items() if k not in prefill_only}
    cache = DynamicCache(config=base.config.get_text_config(decoder=True))
    masks = ConstrainedPlanLogits(trie, 0) if trie is not None else None
    states = [0] * batch  # each row's trie state after its tokens so far
    finished = [False] * batch
    generated: list[list[int]] = [[] for _ in range(batch)]
    feed = ids
    while True:
        n = feed.shape[1]
        out = model(
            input_ids=feed,
            attention_mask=mask,
            position_ids=position[..., -n:],
            mm_token_type_ids=token_types[..., -n:],
            cache=cache,
            use_cache=True,
            logits_to_keep=1,
            return_dict=True,
            **(extra if feed is ids else later),
        )
        cache = out.cache
        scores = out.logits[:, -1].to(copy=True, dtype=torch.float32)
        del out
        if masks is not None:
            scores = masks.masked(scores, states)
        chosen = torch.argmax(scores, dim=-1).tolist()
        run: list[list[int]] = []
        while chosen is not None:
            step = [pad_id if done else tok for done, tok in zip(finished, chosen, strict=True)]
            run.append(step)
            for i, tok in enumerate(step):
                generated[i].append(tok)
                if not finished[i]:
                    if trie is not None:
                        states[i] = trie.step(states[i], tok)
                    finished[i] = tok == eos_id
            if all(finished) or len(generated[0]) >= max_new_tokens:
                return generated
            chosen = _forced(trie, states, finished, pad_id)
        k = len(run)
        feed = torch.tensor(run, dtype=ids.dtype, device=ids.device).T.contiguous()
        mask = torch.cat([mask, mask.new_ones((batch, k))], dim=-1)
        token_types = torch.cat([token_types, token_types.new_zeros((batch, k))], dim=-1)
        ahead = torch.arange(1, k + 1, dtype=position.dtype, device=position.device)
        position = torch.cat([position, position[..., -1:] + ahead], dim=-1)


def _forced(trie: PlanTrie | None, states: list[int], finished: list[bool], pad_id: int):
    """The next token of every row when none has a choice (finished rows: pad), else None."""
    if trie is None:
        return None
    out = []
    for state, done in zip(states, finished, strict=True):
        if done:
            out.append(pad_id)
            continue
        allowed = trie.allowed_in(state)
        if len(allowed) != 1:
            return None
        out.append(allowed[0])
    return out


def resolve_compute(compute: dict[str, Any] | None) -> tuple[str, torch.dtype]:
    """(device, dtype) from the `planner.compute` config section."""
    import torch

    compute = compute or {}
    device = compute.get("device", "auto")
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise RuntimeError("planner.compute.device is 'cuda' but no CUDA device is available")
    dtype = {"float32": torch.float32, "bfloat16": torch.bfloat16}[compute.get("dtype", "float32")]
    return device, dtype


def to_device(inputs: dict[str, torch.Tensor], model) -> dict[str, torch.Tensor]:
    out = {k: v.to(model.device) for k, v in inputs.items()}
    if "pixel_values" in out:
        out["pixel_values"] = out["pixel_values"].to(model.dtype)
    return out


def read_json(path: str | Path) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)
