"""The in-process llama.cpp backend on the real embedded models: constrained generation always parses,
scoring is finite, deterministic and the same whether or not the prefix is already in the KV cache."""

from __future__ import annotations

import json
import math

import pytest

from nesyctl.errors import ConfigError
from nesyctl.llm import Request, get_backend
from nesyctl.llm.grammars import choice_gbnf
from nesyctl.relations import LABELS, RELATIONS

pytestmark = pytest.mark.slow

FEW_SHOT = "".join(
    f"Instruction: {instruction}\nRelation: {relation}\n\n" for instruction, relation in [
        ("Move the red marker to the left of the blue one.", "left_of"),
        ("Put the red block above the blue block.", "above"),
        ("Slide red to the right side of blue.", "right_of"),
        ("Bring the red marker below the blue marker.", "below"),
    ])
INSTRUCTIONS = ("Push the red marker to the right of the blue one.", "Place red just left of blue.",
                "Move the red block to the top of the blue block.", "Put red under blue.")
RELATION_SCHEMA = {"type": "object", "properties": {"relation": {"type": "string", "enum": list(RELATIONS)}},
                   "required": ["relation"]}
CACHE_TOLERANCE = 1e-3  # float rounding between the two score modes' different batches


def prompt_for(instruction: str) -> str:
    return f"{FEW_SHOT}Instruction: {instruction}\nRelation: "


def test_choice_grammar_generation_is_always_a_label(smollm2_backend):
    grammar = choice_gbnf(LABELS)
    for instruction in INSTRUCTIONS:
        response = smollm2_backend.execute(Request(prompt=prompt_for(instruction), grammar=grammar,
                                                   max_tokens=8))
        assert response.text in LABELS, response.text


def test_json_schema_generation_always_parses(smollm2_backend):
    for instruction in INSTRUCTIONS[:2]:
        completion = smollm2_backend.execute(Request(prompt=f"{instruction}\nJSON: ",
                                                     json_schema=RELATION_SCHEMA, max_tokens=24))
        assert json.loads(completion.text)["relation"] in RELATIONS
    chat = smollm2_backend.execute(Request(
        messages=[{"role": "user", "content": f"{INSTRUCTIONS[0]} Answer with the relation as JSON."}],
        json_schema=RELATION_SCHEMA, max_tokens=24))
    assert json.loads(chat.text)["relation"] in RELATIONS


def test_greedy_generation_is_deterministic(smollm2_backend):
    request = Request(prompt=prompt_for(INSTRUCTIONS[1]), max_tokens=6, seed=3)
    first = smollm2_backend.execute(request).text
    smollm2_backend.execute(Request(prompt="Something else entirely.", max_tokens=3))
    assert smollm2_backend.execute(request).text == first


def test_generation_after_scoring_sees_an_intact_cache(smollm2_backend):
    prompt = prompt_for(INSTRUCTIONS[2])
    smollm2_backend.execute(Request(prompt="Unrelated text to empty the cache.", max_tokens=2))
    from_scratch = smollm2_backend.execute(Request(prompt=prompt, max_tokens=6)).text
    smollm2_backend.execute(Request(prompt=prompt, choices=LABELS))  # leaves choice branches behind, if buggy
    after_scoring = smollm2_backend.execute(Request(prompt=prompt, max_tokens=6))
    assert after_scoring.text == from_scratch
    assert after_scoring.cached_tokens > 0


def test_scoring_is_finite_deterministic_and_independent_of_the_cache(smollm2_backend):
    request = Request(prompt=prompt_for(INSTRUCTIONS[0]), choices=LABELS)
    smollm2_backend.execute(Request(prompt="Unrelated text to empty the cache.", choices=("a", "b")))
    cold = smollm2_backend.execute(request)
    assert cold.cached_tokens == 0
    warm_other = smollm2_backend.execute(Request(prompt=prompt_for(INSTRUCTIONS[2]), choices=LABELS))
    assert warm_other.cached_tokens > len(FEW_SHOT) // 8  # the few-shot prefix was reused
    warm = smollm2_backend.execute(request)
    again = smollm2_backend.execute(request)
    assert set(cold.choice_logprobs) == set(LABELS)
    assert all(math.isfinite(value) and value < 0 for value in cold.choice_logprobs.values())
    assert again.choice_logprobs == warm.choice_logprobs == cold.choice_logprobs  # bit for bit (plain weights)
    assert cold.text == cold.best_choice and cold.finish_reason == "scored"
    assert sum(cold.choice_probabilities().values()) == pytest.approx(1.0)


def test_first_token_mode_shares_the_model_and_bounds_the_sum(smollm2_backend):
    first_token = get_backend("smollm2", score_mode="first_token")
    assert first_token.loaded is smollm2_backend.loaded  # same warm llama.cpp instance
    request = Request(prompt=prompt_for(INSTRUCTIONS[3]), choices=LABELS)
    summed = smollm2_backend.execute(request).choice_logprobs
    first = first_token.execute(request).choice_logprobs
    for label in LABELS:
        assert first[label] >= summed[label] - CACHE_TOLERANCE  # the sum only adds log-probs <= 0
    single_token = [label for label in LABELS
                    if first[label] == pytest.approx(summed[label], abs=CACHE_TOLERANCE)]
    assert single_token, "some labels are one token long, where both modes agree"


def test_chat_scoring_and_generation_use_the_template(smollm2_backend):
    messages = [{"role": "system", "content": "Answer with one of: left_of, right_of, above, below."},
                {"role": "user", "content": INSTRUCTIONS[1]}]
    scored = smollm2_backend.execute(Request(messages=messages, choices=RELATIONS))
    assert scored.text in RELATIONS and all(math.isfinite(v) for v in scored.choice_logprobs.values())
    generated = smollm2_backend.execute(Request(messages=messages, grammar=choice_gbnf(RELATIONS)))
    assert generated.text in RELATIONS


def test_an_invalid_grammar_is_an_error_not_a_crash(smollm2_backend):
    with pytest.raises(ConfigError, match="GBNF"):
        smollm2_backend.execute(Request(prompt="x", grammar="root ::= undefined-rule"))
    assert smollm2_backend.execute(Request(prompt="Say", max_tokens=2)).text is not None  # still alive


def test_a_prompt_longer_than_the_context_is_a_config_error(smollm2_backend):
    with pytest.raises(ConfigError, match="n_ctx"):
        smollm2_backend.execute(Request(prompt="word " * 5000, choices=("a", "b")))


def test_gemma_scores_and_generates_json(gemma_backend):
    scored = gemma_backend.execute(Request(prompt=prompt_for(INSTRUCTIONS[0]), choices=LABELS))
    assert all(math.isfinite(value) for value in scored.choice_logprobs.values())
    generated = gemma_backend.execute(Request(prompt=f"{INSTRUCTIONS[2]}\nJSON: ",
                                              json_schema=RELATION_SCHEMA, max_tokens=24))
    assert json.loads(generated.text)["relation"] in RELATIONS
    assert gemma_backend.describe()["sha256"]

