"""Paraphrase grammar of operator instructions and the annotation of the plan slots.

The paper's annotation: GPT-4o proposed health and primitive from the image, then
wrote the instruction and the plan from image + primitive, and two prompt passes
(an initial and a perturbed prompt) were pooled. Modelled here as:

visible state   what the rendered image shows (`visible_state`): scene kind,
                elevation and range bins of the camera, growth form, health, and
                whether a lesion is in view (a close view of a bleached or dead
                colony);
intent          from the visible state and the primitive, view, priority and task
                type follow by fixed rules (`intent`), under one of two pooled
                conventions that differ in a few mappings (`CONVENTIONS`; each
                record is annotated under one, drawn with `CONVENTION_SHARE`);
slip            each of the three slots independently, with probability
                `SLOT_SLIP`, takes a uniformly drawn other value (an annotator's
                slip); the instruction is written from the plan after the slip, so
                its cues never contradict it;
instruction     [opener] CORE [purpose] [priority cue] [.] with CORE from one of
                three tiers for the primitive:
                    explicit   names the behaviour ("orbit the colony", ...);
                    implicit   only implies it ("inspect the colony from multiple
                               sides"); a few implicit phrases are shared by two
                               primitives;
                    ambiguous  the same generic phrases for every primitive;
                the purpose clause names the plan's task type, the priority cue its
                priority (probabilities `PURPOSE_PROB`, `PRIORITY_CUE_PROB`); the two
                conventions phrase openers and cues differently. Synthetic and
                pool records use `TIER_PROBS`; wild records (real photographs, where
                the writer sees a reef picture, not a flown manoeuvre) mostly do not
                name the behaviour (`WILD_TIER_PROBS`).

The rules and rates, with their reasoning, are in config/README.md ("CoralVLM
plan annotation"). Every draw uses the generator passed in, so a record's text is
fixed by its seed.
"""

from __future__ import annotations

import numpy as np

from coralplan import vocab

TIER_PROBS = {"explicit": 0.25, "implicit": 0.45, "ambiguous": 0.30}
WILD_TIER_PROBS = {"explicit": 0.10, "implicit": 0.30, "ambiguous": 0.60}
SLOT_SLIP = 0.05
PURPOSE_PROB = 0.35
PRIORITY_CUE_PROB = 0.45
CONVENTIONS = ("initial", "perturbed")
CONVENTION_SHARE = {"initial": 0.5, "perturbed": 0.5}
# Camera elevation (degrees, negative looks down) and range (metres) bins of the
# visible state (the pretraining captions use the same bins).
OVERHEAD_BELOW_DEG = -65.0
SIDE_ABOVE_DEG = -25.0
NEAR_BELOW_M = 0.5
FAR_ABOVE_M = 1.8
BLEACHED = ("partial_bleaching", "severe_bleaching")

_EXPLICIT = {
    "orbit": [
        "orbit {target}",
        "circle around {target}",
        "do a full orbit of {target}",
        "fly a circle around {target} keeping it in view",
        "orbit around {target} at a safe standoff",
        "make an arc around {target}",
    ],
    "patch": [
        "hover close to {lesion} on {target}",
        "do a close-range patch inspection of {target}",
        "hold a close standoff over {lesion}",
        "hover at close range on {lesion}",
        "do a patch hover on {target}",
    ],
    "survey": [
        "survey {area}",
        "run a transect along {area}",
        "fly a survey line over {area}",
        "do a transect across {area}",
        "survey along {area} in a straight line",
    ],
    "top_view": [
        "take a top-down view of {target}",
        "hover directly above {target} looking down",
        "get a nadir view of {target}",
        "hold a top view over {target}",
        "look straight down at {target} from above",
    ],
}

_IMPLICIT = {
    "orbit": [
        "inspect {target} from multiple sides",
        "capture {target} from all angles",
        "I need views of {target} from every side",
        "get the back of {target} as well",
        "show me the full structure of {target}",
        "collect views all the way round {target}",
        "document {target} thoroughly",
        "get a good look around {target}",
    ],
    "patch": [
        "get a close look at {lesion}",
        "look closely at {lesion} on {target}",
        "zoom in on {lesion}",
        "check the fine detail of {lesion}",
        "examine the surface of {target} up close",
        "check the condition of {target} in detail",
        "assess the damage around here",
        "check {lesion} on {target}",
    ],
    "survey": [
        "map {area}",
        "cover the whole reef section",
        "see how far the damage extends across {area}",
        "count the colonies along {area}",
        "scan {area} for damaged corals",
        "assess the damage around here",
        "get an overview of {area}",
        "get a good look around {target}",
    ],
    "top_view": [
        "check the upper surface of {target}",
        "photograph the top of {target}",
        "measure the extent of {target} in plan",
        "see the whole outline of {target}",
        "look at the top of {target}",
        "document {target} thoroughly",
        "get an overview of {target}",
        "check {lesion} on {target}",
    ],
}

_AMBIGUOUS = [
    "inspect {target}",
    "take a look at {target}",
    "assess {target}",
    "check on {target}",
    "get imagery of {target}",
    "observe {target}",
    "have a look at this coral",
    "inspect the coral in front of you",
]

_OPENERS = {
    "initial": ["", "", "", "Please ", "ROV, ", "Next, ", "Could you ", "Now "],
    "perturbed": ["", "", "Task: ", "Pilot, ", "Okay, ", "Go ahead and ", "Could you "],
}

_FORM_WORDS = {
    "branching": ["branching coral", "branching colony", "staghorn-like colony"],
    "massive": ["massive coral", "boulder coral", "coral head"],
    "table": ["table coral", "plate coral", "tabular colony"],
    "encrusting": ["encrusting coral", "encrusting colony", "low coral patch"],
    "columnar": ["columnar coral", "pillar coral", "columnar colony"],
}
_HEALTH_WORDS = {
    "healthy": ["healthy", "pigmented"],
    "partial_bleaching": ["partly bleached", "patchy white"],
    "severe_bleaching": ["heavily bleached", "bleached"],
    "dead": ["dead", "algae-covered"],
}
_LESIONS = {
    "healthy": ["the tissue", "the polyps", "the colony surface"],
    "partial_bleaching": ["the white patch", "the bleached spot", "the pale area"],
    "severe_bleaching": ["the bleached tissue", "the white area", "the remaining tissue"],
    "dead": ["the algae-covered area", "the dead skeleton", "the turf patch"],
}
_AREAS = ["this reef section", "the reef", "the area around {target}", "the reef flat", "the site"]
_PURPOSE = {
    "initial": {
        "condition_assessment": ["to assess its condition", "to check for bleaching"],
        "structure_inspection": ["to inspect its structure", "to check its shape"],
        "reconstruction": ["for a 3D reconstruction", "for a 3D model"],
        "area_mapping": ["to map the area", "for the habitat map"],
    },
    "perturbed": {
        "condition_assessment": ["so we can judge its health", "for a health check"],
        "structure_inspection": ["so we can check the skeleton", "for a structural check"],
        "reconstruction": ["so we can model it in 3D", "for photogrammetry"],
        "area_mapping": ["so we can chart the site", "for the site map"],
    },
}
_PRIORITY = {
    "initial": {
        "high": ["urgently", "as a priority", "right away"],
        "medium": ["as part of the routine check", "when you get to it today"],
        "low": ["when there is time", "at low priority", "if time allows"],
    },
    "perturbed": {
        "high": ["this is urgent", "top priority", "before anything else"],
        "medium": ["normal priority", "during today's round"],
        "low": ["no rush", "whenever convenient", "low priority"],
    },
}


def viewpoint_bin(elevation_deg: float) -> str:
    """Camera elevation bin: above (overhead), oblique or side."""
    if elevation_deg < OVERHEAD_BELOW_DEG:
        return "above"
    return "side" if elevation_deg > SIDE_ABOVE_DEG else "oblique"


def range_bin(distance_m: float) -> str:
    if distance_m < NEAR_BELOW_M:
        return "near"
    return "far" if distance_m > FAR_ABOVE_M else "mid"


def scene_name(kind: str, background: str) -> str:
    """The `scene` column's value: "<kind>-<background>" (kinds and backgrounds hold no "-")."""
    return f"{kind}-{background}"


def scene_kind(scene: str) -> str:
    """The kind of a `scene` value (`scene_name`)."""
    return scene.split("-", 1)[0]


def scene_background(scene: str) -> str:
    """The background of a `scene` value (`scene_name`)."""
    return scene.split("-", 1)[1]


def visible_state(
    kind: str, elevation_deg: float, distance_m: float, growth_form: str, health: str
) -> dict[str, str | bool]:
    """What the record's image shows (the annotator's view of it)."""
    return {
        "kind": kind,
        "viewpoint": viewpoint_bin(elevation_deg),
        "range": range_bin(distance_m),
        "growth_form": growth_form,
        "health": health,
        "lesion": kind == "close_patch" and health != "healthy",
    }


def intent(primitive: str, state: dict, convention: str) -> dict[str, str]:
    """View, priority and task type that follow from the visible state and the primitive
    under one annotation convention (the rules of config/README.md)."""
    if primitive not in vocab.PRIMITIVES:
        raise ValueError(f"unknown primitive {primitive!r}")
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown annotation convention {convention!r}")
    health, perturbed = state["health"], convention == "perturbed"
    # View: the primitive's camera geometry; an orbit is side-on (lateral) when the
    # image is a side view (initial) or the colony is tall (perturbed), else oblique.
    if primitive == "orbit":
        tall = state["growth_form"] in ("columnar", "branching")
        side = tall if perturbed else state["viewpoint"] == "side"
        view = "lateral" if side else "oblique"
    else:
        view = {"patch": "close_up", "survey": "wide", "top_view": "nadir"}[primitive]
    # Priority follows health and the lesion in view.
    if health == "severe_bleaching":
        priority = "high"
    elif health == "partial_bleaching":
        priority = "high" if (perturbed or state["lesion"]) else "medium"
    elif health == "dead":
        priority = "medium" if perturbed else "low"
    else:
        priority = "low"
    # Task type: the primitive's purpose, condition assessment where bleaching is seen
    # (initial: for a top view; perturbed: for an orbit).
    task = {
        "orbit": "reconstruction",
        "patch": "condition_assessment",
        "survey": "area_mapping",
        "top_view": "structure_inspection",
    }[primitive]
    if health in BLEACHED and primitive == ("orbit" if perturbed else "top_view"):
        task = "condition_assessment"
    return {"view": view, "priority": priority, "task_type": task}


def pick(rng: np.random.Generator, options):
    """One of `options`, uniformly."""
    return options[int(rng.integers(len(options)))]


def draw(rng: np.random.Generator, dist: dict[str, float]) -> str:
    """One key of `dist`, with probability proportional to its weight."""
    keys = list(dist)
    p = np.array([dist[k] for k in keys], float)
    return keys[int(rng.choice(len(keys), p=p / p.sum()))]


def _slip(rng: np.random.Generator, field: str, value: str, rate: float) -> str:
    if rng.random() < rate:
        return pick(rng, [v for v in vocab.values(field) if v != value])
    return value


def sample_plan(
    rng: np.random.Generator,
    primitive: str,
    state: dict,
    convention: str,
    slip: float = SLOT_SLIP,
) -> dict[str, str]:
    """The reference plan: the primitive plus the intent's slots, each slipping with
    probability `slip`."""
    planned = intent(primitive, state, convention)
    return {
        "primitive": primitive,
        **{
            slot: _slip(rng, slot, planned[slot], slip)
            for slot in ("view", "priority", "task_type")
        },
    }


def draw_convention(rng: np.random.Generator) -> str:
    return draw(rng, CONVENTION_SHARE)


def _target_phrase(rng: np.random.Generator, growth_form: str, health: str) -> str:
    u = rng.random()
    if u < 0.4:
        return pick(rng, ["the colony", "this coral", "the coral", "this colony", "the target"])
    if u < 0.7:
        return "the " + pick(rng, _FORM_WORDS[growth_form])
    return f"the {pick(rng, _HEALTH_WORDS[health])} {pick(rng, ['colony', 'coral'])}"


def instruction(
    rng: np.random.Generator,
    primitive: str,
    state: dict,
    plan: dict[str, str],
    convention: str,
    wild: bool = False,
) -> tuple[str, str]:
    """An operator instruction written from the record's plan; returns (text, tier)."""
    tier = draw(rng, WILD_TIER_PROBS if wild else TIER_PROBS)
    if tier == "explicit":
        core = pick(rng, _EXPLICIT[primitive])
    elif tier == "implicit":
        core = pick(rng, _IMPLICIT[primitive])
    else:
        core = pick(rng, _AMBIGUOUS)
    health = state["health"]
    target = _target_phrase(rng, state["growth_form"], health)
    core = core.replace("{area}", pick(rng, _AREAS))
    core = core.replace("{lesion}", pick(rng, _LESIONS[health]))
    core = core.replace("{target}", target)
    parts = [core]
    if rng.random() < PURPOSE_PROB:
        parts.append(pick(rng, _PURPOSE[convention][plan["task_type"]]))
    if rng.random() < PRIORITY_CUE_PROB:
        parts.append(pick(rng, _PRIORITY[convention][plan["priority"]]))
    opener = pick(rng, _OPENERS[convention])
    text = " ".join(parts)
    first = text[0] if text.startswith("I ") else (text[0].lower() if opener else text[0].upper())
    text = opener + first + text[1:]
    if opener in ("Could you ",):
        return text + "?", tier
    return text + ".", tier


def indeterminate_instruction(rng: np.random.Generator) -> str:
    """Task text of an indeterminate wild record (no reliable reference plan)."""
    core = pick(rng, _AMBIGUOUS).replace("{target}", pick(rng, ["the colony", "this coral"]))
    return core[0].upper() + core[1:] + "."
