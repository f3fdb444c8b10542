"""Relation and coordinate reasoners on the real embedded model, a real server and a fake junk server."""

from __future__ import annotations

import pytest
from fake_openai_server import FakeOpenAIServer

from nesyctl.llm import Request, get_backend
from nesyctl.relations import CANONICAL_INSTRUCTIONS, LABELS, NO_RELATION, WORKSPACE_SIZE
from nesyctl.symbolic import CoordinateReasoner, RelationReasoner
from nesyctl.symbolic.prompt import relation_prompt, relation_prompt_start, specialized_relation_prompt
from nesyctl.symbolic.schema import parse_relation

STATE = (370.0, 430.0, 400.0, 400.0)  # red just left of and below blue: no relation holds yet
NON_INSTRUCTIONS = ("Hello there", "What time is it?", "Paint the blue object green")
SERVER_TIMEOUT_S = 60.0


@pytest.fixture(scope="module")
def reasoner(smollm2_backend):
    return RelationReasoner(smollm2_backend)


@pytest.mark.slow
@pytest.mark.parametrize("relation", sorted(CANONICAL_INSTRUCTIONS))
def test_canonical_phrasings_are_read_right(reasoner, relation):
    decision = reasoner.decide(CANONICAL_INSTRUCTIONS[relation], STATE)
    assert decision.relation == relation
    assert decision.valid and decision.attempts == 1
    assert parse_relation(decision.raw) == relation
    assert 0.5 < decision.confidence <= 1.0


@pytest.mark.slow
@pytest.mark.parametrize("instruction", NON_INSTRUCTIONS)
def test_non_instructions_are_none(reasoner, instruction):
    assert reasoner.decide(instruction, STATE).relation == NO_RELATION


@pytest.mark.slow
def test_decisions_are_deterministic_and_follow_the_state(reasoner):
    instruction = "Slide the red cube to the left side of the blue cube"
    first = [reasoner.decide(instruction, (x, 300.0, 400.0, 400.0)) for x in (100.0, 200.0, 100.0)]
    again = reasoner.decide(instruction, (100.0, 300.0, 400.0, 400.0))
    assert first[0].relation == first[2].relation == again.relation == "left_of"
    assert first[0].confidence == pytest.approx(again.confidence, abs=1e-6)


@pytest.mark.parametrize("model", ["nesy_backend", "smollm2_backend"])
def test_a_new_reasoner_prefills_its_prompt_start_and_decides_as_from_a_cold_cache(request, model):
    backend = request.getfixturevalue(model)
    unrelated = Request(prompt="Unrelated text to empty the cache.", choices=("a", "b"))
    backend.execute(unrelated)
    reasoner = RelationReasoner(backend)
    start = backend._tokenize(relation_prompt_start(reasoner.format if reasoner.specialized else None))
    assert backend.loaded.llm._input_ids.tolist() == start
    text, shots = reasoner.prepare("do not put red below blue")
    prompt = (specialized_relation_prompt(text, STATE, fmt=reasoner.format) if reasoner.specialized
              else relation_prompt(text, STATE, shots))
    warm = backend.execute(Request(prompt=prompt, choices=LABELS))
    assert warm.cached_tokens >= len(start) - 1  # the last token may merge with the instruction's first
    cached = backend.loaded.llm.n_tokens
    RelationReasoner(backend)  # a cache that already starts with the prompt start is kept as it is
    assert backend.loaded.llm.n_tokens == cached
    backend.execute(unrelated)
    cold = backend.execute(Request(prompt=prompt, choices=LABELS))
    assert cold.cached_tokens < warm.cached_tokens
    assert cold.choice_logprobs == warm.choice_logprobs  # bit for bit: the prefill changes no decision


@pytest.mark.slow
def test_grammar_generation_gives_valid_json_and_the_scored_label(smollm2_backend, reasoner):
    generating = RelationReasoner(smollm2_backend, use_scoring=False)
    for relation, instruction in CANONICAL_INSTRUCTIONS.items():
        decision = generating.decide(instruction, STATE)
        assert decision.valid and parse_relation(decision.raw) == decision.relation == relation
        assert decision.confidence is None


@pytest.mark.slow
def test_truncated_output_is_retried_once_then_invalid(smollm2_backend):
    cut_short = RelationReasoner(smollm2_backend, use_scoring=False, max_tokens=2)
    decision = cut_short.decide(CANONICAL_INSTRUCTIONS["above"], STATE)
    assert not decision.valid and decision.attempts == 2
    assert decision.relation == NO_RELATION
    assert parse_relation(decision.raw) is None


@pytest.mark.slow
@pytest.mark.parametrize("use_scoring", [True, False])
def test_junk_from_a_server_is_counted_invalid(use_scoring):
    with FakeOpenAIServer() as base_url:
        backend = get_backend(f"openai:{base_url}#junk-text", timeout_s=SERVER_TIMEOUT_S)
        decision = RelationReasoner(backend, use_scoring=use_scoring).decide("Move red above blue", STATE)
    assert not decision.valid and decision.attempts == 2 and decision.relation == NO_RELATION


@pytest.mark.slow
def test_http_server_agrees_with_in_process(llama_server, reasoner):
    served = get_backend("llama-cpp-python:smollm2", base_url=llama_server, timeout_s=SERVER_TIMEOUT_S)
    over_http = RelationReasoner(served)
    instructions = [*CANONICAL_INSTRUCTIONS.values(), "Tuck the red chip under the blue chip", "Hello there"]
    for instruction in instructions:
        local, remote = reasoner.decide(instruction, STATE), over_http.decide(instruction, STATE)
        assert remote.valid and remote.relation == local.relation, instruction


@pytest.mark.slow
def test_coordinate_baseline_returns_an_in_range_target(smollm2_backend):
    decision = CoordinateReasoner(smollm2_backend).predict(CANONICAL_INSTRUCTIONS["right_of"], STATE)
    assert decision.valid and decision.attempts in (1, 2)
    x, y = decision.target
    assert 0 <= x <= WORKSPACE_SIZE and 0 <= y <= WORKSPACE_SIZE


def test_unknown_option_is_a_config_error(smollm2_backend):
    """Options are checked before anything is loaded or asked."""
    from nesyctl.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown RelationReasoner option"):
        RelationReasoner(smollm2_backend, exampels=3)
    with pytest.raises(ConfigError, match="min_confidence"):
        RelationReasoner(smollm2_backend, min_confidence=2.0)
