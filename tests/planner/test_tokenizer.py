"""The tiny base's tokenizer: case and whitespace normalised, prose and JSON share tokens."""

from transformers import AutoTokenizer

from coralplan import vocab
from coralplan.planner import model as M
from coralplan.planner.parser import parse_plan, plan_to_json


def _contains(seq: list[int], sub: list[int]) -> bool:
    return any(seq[i : i + len(sub)] == sub for i in range(len(seq) - len(sub) + 1))


def test_normalisation_is_saved_with_the_tokenizer_and_json_shares_prose_tokens(tmp_path):
    texts = ["please orbit the colony and survey the reef", "hover close to the patch"] * 20
    M.build_tokenizer(M.tokenizer_texts(texts), 512).save_pretrained(tmp_path)
    tok = AutoTokenizer.from_pretrained(tmp_path)  # what inference loads

    def ids(text):
        return tok(text, add_special_tokens=False)["input_ids"]

    assert ids("Orbit the colony") == ids("orbit the colony") == ids("ORBIT  the\n colony")
    assert ids("  Survey\tthe REEF ") == ids(" survey the reef ")
    plan = dict(
        zip(vocab.PLAN_SLOTS, ("top_view", "close_up", "high", "area_mapping"), strict=True)
    )
    answer = ids(plan_to_json(plan))
    for slot in vocab.PLAN_SLOTS:
        for value in vocab.values(slot):
            for word in value.split("_"):
                prose = ids(f"Please, {word.upper()} now")
                assert _contains(prose, ids(word)), (slot, word)
    for value in plan.values():
        for word in value.split("_"):
            assert _contains(answer, ids(word)), word
    # Special tokens are left alone.
    assert tok.convert_ids_to_tokens(ids("<|im_start|>user"))[0] == "<|im_start|>"


def test_spaces_are_dropped_the_template_is_whole_words_and_plans_decode_to_json(tmp_path):
    texts = ["please orbit the colony and survey the reef", "hover close to the patch"] * 20
    M.build_tokenizer(M.tokenizer_texts(texts), 512).save_pretrained(tmp_path)
    tok = AutoTokenizer.from_pretrained(tmp_path)

    def pieces(text):
        return tok.convert_ids_to_tokens(tok(text, add_special_tokens=False)["input_ids"])

    assert pieces("orbit the colony") == ["orbit", "the", "colony"]
    for word in ("system", "user", "assistant", "instruction", "underwater", "planner"):
        assert pieces(word) == [word], pieces(word)
    for answer in M.all_plan_answers()[::37]:
        ids = tok(answer, add_special_tokens=False)["input_ids"]
        assert parse_plan(tok.decode(ids)) == parse_plan(answer), answer
