"""The CoralPlan output parser: every branch, the synonym map, the >= 3 rule, fuzz."""

import json
import logging

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coralplan import vocab
from coralplan.planner import parser
from coralplan.planner.parser import load_synonyms, normalise_value, parse_plan, plan_to_json


@pytest.fixture(autouse=True)
def nothing_caught():
    """Every test here: the catch-all of parse_plan caught nothing (no hidden _parse bug)."""
    parser.CAUGHT.clear()
    yield
    assert not parser.CAUGHT, f"parse_plan's catch-all caught {dict(parser.CAUGHT)}"


FULL = {
    "primitive": "orbit",
    "view": "oblique",
    "priority": "high",
    "task_type": "reconstruction",
}


def test_fenced_block_wins_over_later_bare_object():
    text = (
        "Here you go:\n```json\n" + json.dumps(FULL) + "\n```\n"
        'and also {"primitive": "survey", "view": "wide", "priority": "low"}'
    )
    plan = parse_plan(text)
    assert plan.method == "fenced"
    assert plan.slots() == FULL
    assert (plan.n_fields, plan.accepted, plan.executable) == (4, True, True)


def test_fence_without_language_tag():
    plan = parse_plan("```\n" + json.dumps(FULL) + "```")
    assert plan.method == "fenced" and plan.primitive == "orbit"


def test_invalid_fence_falls_back_to_bare_object():
    text = '```json\n{"primitive": orbit,}\n```\n{"primitive": "patch", "view": "close-up", "priority": "High"}'
    plan = parse_plan(text)
    assert plan.method == "bare"
    assert plan.slots() == {
        "primitive": "patch",
        "view": "close_up",
        "priority": "high",
        "task_type": None,
    }
    assert plan.n_fields == 3 and plan.accepted and plan.executable


def test_bare_object_in_prose_and_wrapped_plan():
    plan = parse_plan('The plan is {"plan": ' + json.dumps(FULL) + "} as requested.")
    assert plan.method == "bare" and plan.slots() == FULL


def test_nested_plan_beats_a_stray_outer_key():
    text = json.dumps({"task": "inspect", "plan": FULL})
    assert parse_plan(text).slots() == FULL


def test_regex_fallback_with_key_and_value_synonyms():
    text = "Primitive = Top-View; Viewpoint: nadir view, urgency: LOW, Task-Type: area mapping"
    plan = parse_plan(text)
    assert plan.method == "regex"
    assert plan.slots() == {
        "primitive": "top_view",
        "view": "nadir",
        "priority": "low",
        "task_type": "area_mapping",
    }
    # top-view is in the vocabulary but not supported by the motion interface.
    assert plan.accepted and not plan.executable


def test_json_without_any_slot_falls_back_to_regex():
    plan = parse_plan('{"answer": 1} primitive: survey, view: wide, priority: medium')
    assert plan.method == "regex" and plan.n_fields == 3 and plan.accepted


def test_three_field_rule():
    three = {k: FULL[k] for k in ("primitive", "view", "priority")}
    two = {k: FULL[k] for k in ("primitive", "view")}
    assert parse_plan(json.dumps(three)).accepted
    assert not parse_plan(json.dumps(two)).accepted
    # A non-accepted plan is never executable, even with a supported primitive.
    assert not parse_plan(json.dumps(two)).executable


def test_unknown_values_are_not_recovered_and_never_remapped():
    text = json.dumps(
        {"primitive": "spiral", "view": "oblique", "priority": "high", "task_type": "mapping"}
    )
    plan = parse_plan(text)
    assert plan.primitive is None  # not remapped to a supported primitive
    assert plan.n_fields == 3 and plan.accepted and not plan.executable
    two_known = json.dumps({"primitive": "orbit", "view": "sideways", "priority": "???"})
    assert parse_plan(two_known).n_fields == 1


def test_synonym_map_covers_vocabulary_and_labels():
    _, values = load_synonyms()
    for slot in vocab.PLAN_SLOTS:
        for canonical in vocab.values(slot):
            assert normalise_value(slot, canonical) == canonical
            assert normalise_value(slot, vocab.label(slot, canonical).upper()) == canonical
        assert set(values[slot].values()) == set(vocab.values(slot))
    assert normalise_value("primitive", "Close-range hover") == "patch"
    assert normalise_value("task_type", "3D Reconstruction") == "reconstruction"
    assert normalise_value("primitive", "nadir") is None  # nadir is a view, not a primitive


def test_values_are_only_case_folded_and_trimmed_before_the_map():
    assert normalise_value("primitive", "  Top-View\n") == "top_view"
    assert normalise_value("primitive", "TOP_VIEW") == "top_view"
    # Anything beyond case and surrounding whitespace is not normalised away.
    for written in ("top  view", "top-view!", "top/view", "'orbit'", "orbit."):
        assert normalise_value("primitive", written) is None, written
    assert normalise_value("view", "close-up") == "close_up"  # the vocabulary label
    assert normalise_value("view", "close--up") is None
    plan = parse_plan('{"primitive": "Orbit.", "view": "oblique", "priority": "high"}')
    assert plan.primitive is None and plan.n_fields == 2 and not plan.accepted


@pytest.mark.parametrize("text", ["", "   ", "no plan here", "{", "```json\n```", None, 42, "{{}}"])
def test_garbage_is_a_clean_failure(text):
    plan = parse_plan(text)
    assert (plan.n_fields, plan.accepted, plan.executable) == (0, False, False)


def test_canonical_serialisation_round_trips():
    assert parse_plan(plan_to_json(FULL)).slots() == FULL


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.characters(), max_size=400))
def test_fuzz_never_raises(text):
    plan = parse_plan(text)
    assert 0 <= plan.n_fields <= 4
    assert plan.accepted == (plan.n_fields >= 3)
    for slot in vocab.PLAN_SLOTS:
        value = getattr(plan, slot)
        assert value is None or value in vocab.values(slot)


json_like = st.recursive(
    st.none() | st.booleans() | st.integers() | st.text(max_size=20),
    lambda children: (
        st.lists(children, max_size=4)
        | st.dictionaries(
            st.sampled_from([*vocab.PLAN_SLOTS, "x", "Task Type"]), children, max_size=5
        )
    ),
    max_leaves=12,
)


@settings(max_examples=200, deadline=None)
@given(json_like, st.sampled_from(["{}", "```json\n{}\n```", "prefix {} suffix"]))
def test_fuzz_structured_json(obj, wrapper):
    plan = parse_plan(wrapper.replace("{}", json.dumps(obj)))
    assert plan.executable <= plan.accepted


def test_catch_all_counts_and_logs_what_it_caught(monkeypatch, caplog):
    """A bug inside _parse is reported, not taken for a plan the model failed to write."""

    def broken(text):
        raise TypeError("list-valued field")

    monkeypatch.setattr(parser, "_parse", broken)
    with caplog.at_level(logging.WARNING, logger=parser.__name__):
        plan = parse_plan(json.dumps(FULL))
    assert plan == parser.ParsedPlan(None, None, None, None, 0, False, False, "none")
    assert plan.executable is False
    parse_plan("again")
    assert parser.CAUGHT == {"TypeError": 2}
    assert [r.getMessage() for r in caplog.records][0] == (
        "parse_plan: _parse raised TypeError('list-valued field'); the text counts as an empty plan"
    )
    parser.CAUGHT.clear()  # expected here; the autouse check guards every other test


# ---------------------------------------------------------------- boundaries


@pytest.mark.parametrize(("n", "accepted"), [(2, False), (3, True), (4, True)])
def test_three_field_rule_at_its_boundary(n, accepted):
    """Accepted iff recovered >= 3: 2 (below) rejected, 3 (at) and 4 (above) accepted."""
    slots = {s: FULL[s] for s in vocab.PLAN_SLOTS[:n]}
    plan = parse_plan(json.dumps(slots))
    assert (plan.n_fields, plan.accepted, plan.executable) == (n, accepted, accepted)


DECOY = {"primitive": "survey", "view": "wide", "priority": "low", "task_type": "area_mapping"}


@pytest.mark.parametrize(
    ("n_outer", "n_inner", "winner"),
    [
        (2, 3, "inner"),  # inner names one slot more: inner
        (2, 2, "outer"),  # a tie: the outer object
        (3, 2, "outer"),  # outer names one slot more: outer
        (3, 3, "outer"),  # a tie at the acceptance boundary: still the outer object
    ],
)
def test_nested_plan_tie_rule(n_outer, n_inner, winner):
    """Fields come from the object or one dict nested in it, whichever names more slots;
    the outer one on a tie (its values are DECOY's, the nested one's FULL's)."""
    outer = {s: DECOY[s] for s in vocab.PLAN_SLOTS[:n_outer]}
    inner = {s: FULL[s] for s in vocab.PLAN_SLOTS[:n_inner]}
    plan = parse_plan(json.dumps({**outer, "plan": inner}))
    expected = outer if winner == "outer" else inner
    assert plan.slots() == {s: expected.get(s) for s in vocab.PLAN_SLOTS}


# ---------------------------------------------------------------- fuzzing the success path
# Valid plans are generated, written the ways a model writes them (fences, prose,
# any case, the map's synonyms for keys and values, extra and duplicate keys, a
# nested plan, truncation), and the parse must recover exactly the generated plan.

_RAW = parser.yaml.safe_load(parser.SYNONYMS_PATH.read_text(encoding="utf-8"))
KEY_NAMES = {s: sorted({s.replace("_", " "), *_RAW["keys"].get(s, [])}) for s in vocab.PLAN_SLOTS}
VALUE_NAMES = {
    s: {v: sorted({v, vocab.label(s, v), *_RAW["values"][s].get(v, [])}) for v in vocab.values(s)}
    for s in vocab.PLAN_SLOTS
}
PROSE = ["", "Sure.", "Here is the plan for the coral.", "I picked this because it fits the task!"]
EXTRA = {"reason": "the target is small", "confidence": 0.7, "notes": None, "steps": [1, 2]}


def _case(draw, text):
    return draw(st.sampled_from([str.lower, str.upper, str.title, str.swapcase, str]))(text)


@st.composite
def written_plans(draw):
    """(text, the slots the parse must recover, the method that must recover them)."""
    n = draw(st.integers(2, 4))
    slots = draw(st.permutations(vocab.PLAN_SLOTS))[:n]
    plan = {s: draw(st.sampled_from(vocab.values(s))) for s in slots}
    # A slot written as a synonym key (any separators, any case) and a synonym value.
    keys = {
        s: _case(
            draw, draw(st.sampled_from(KEY_NAMES[s])).replace(" ", draw(st.sampled_from(" _-")))
        )
        for s in slots
    }
    values = {s: _case(draw, draw(st.sampled_from(VALUE_NAMES[s][plan[s]]))) for s in slots}
    form = draw(st.sampled_from(["fenced", "bare", "nested", "duplicates", "regex", "truncated"]))
    before, after = draw(st.sampled_from(PROSE)), draw(st.sampled_from(PROSE))
    extra = draw(st.dictionaries(st.sampled_from(sorted(EXTRA)), st.none(), max_size=2))
    pairs = [(keys[s], values[s]) for s in slots] + [(k, EXTRA[k]) for k in extra]
    pairs = draw(st.permutations(pairs))
    expected = {s: plan.get(s) for s in vocab.PLAN_SLOTS}
    if form in ("regex", "truncated"):
        if form == "regex":
            sep = draw(st.sampled_from([", ", "; ", "\n"]))
            body = sep.join(
                f"{keys[s]}{draw(st.sampled_from([': ', '=', ' = ']))}{values[s]}" for s in slots
            )
        else:
            # A JSON object cut after its k-th pair: no object is left to decode, the
            # per-field expressions recover the slots of the complete pairs only.
            k = draw(st.integers(1, len(pairs)))
            body = "{" + ", ".join(f"{json.dumps(a)}: {json.dumps(b)}" for a, b in pairs[:k]) + ","
            kept = {a for a, _ in pairs[:k]}
            expected = {
                s: plan[s] if s in plan and keys[s] in kept else None for s in vocab.PLAN_SLOTS
            }
        method = "regex" if any(v is not None for v in expected.values()) else "none"
        return f"{before}\n{body}\n{after}", expected, method
    padded = [
        (a, f"{draw(st.sampled_from(['', ' ', '  ']))}{b}" if isinstance(b, str) else b)
        for a, b in pairs
    ]
    if form == "duplicates":
        # The same key twice: JSON keeps the last; a synonym key after the slot's first
        # key is ignored (the first key naming a slot wins).
        slot = draw(st.sampled_from(slots))
        other = next(v for v in vocab.values(slot) if v != plan[slot])
        synonym = draw(st.sampled_from([k for k in KEY_NAMES[slot] if k != keys[slot]]))
        padded = [(keys[slot], other), *padded, (synonym, other)]
    body = "{" + ", ".join(f"{json.dumps(a)}: {json.dumps(b)}" for a, b in padded) + "}"
    if form == "nested":
        # Fewer stray outer slots than the nested plan names: the nested plan wins.
        strays = draw(st.integers(0, n - 1))
        outer = ", ".join(f'"{s}": "{DECOY[s]}"' for s in vocab.PLAN_SLOTS[:strays])
        body = "{" + (outer + ", " if outer else "") + f'"plan": {body}' + "}"
    if form == "fenced":
        fence = draw(st.sampled_from(["```json\n", "```JSON\n", "```\n", "``` json\n"]))
        return f"{before}\n{fence}{body}\n```\n{after}", expected, "fenced"
    return f"{before} {body} {after}", expected, "bare"


@settings(max_examples=400, deadline=None)
@given(written_plans())
def test_fuzz_written_plans_are_recovered(case):
    text, expected, method = case
    plan = parse_plan(text)
    n = sum(v is not None for v in expected.values())
    assert plan.slots() == expected, text
    assert plan.method == method, text
    assert plan.n_fields == n
    assert plan.accepted == (n >= 3)
    assert plan.executable == (n >= 3 and expected["primitive"] in vocab.SUPPORTED_PRIMITIVES)


def test_regex_takes_the_first_known_value_of_a_slot():
    # An unknown value does not stop the search; a later known one does not override.
    text = "primitive: spiral\nprimitive: orbit\nprimitive: survey\nview: wide, priority: low"
    plan = parse_plan(text)
    assert plan.method == "regex" and plan.primitive == "orbit"
    assert (plan.view, plan.priority, plan.n_fields) == ("wide", "low", 3)


def test_a_non_string_is_parsed_as_its_text():
    # str() of a dict is no JSON (single quotes) but the per-field expressions read it.
    plan = parse_plan(dict(FULL))
    assert plan.method == "regex" and plan.slots() == FULL


def test_plan_serialisation_and_helpers():
    assert plan_to_json(FULL) == (
        '{"primitive": "orbit", "view": "oblique", "priority": "high", '
        '"task_type": "reconstruction"}'
    )
    plans = parser.parse_many([plan_to_json(FULL), "nothing"])
    assert [p.accepted for p in plans] == [True, False]
    assert plans[0].as_dict() == {
        **FULL, "n_fields": 4, "accepted": True, "executable": True, "method": "bare"
    }  # fmt: skip
