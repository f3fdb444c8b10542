"""Forced text under a grammar (nesyctl.llm.constrained): told exactly, fed instead of generated, on real models."""

from __future__ import annotations

import random

import pytest

from nesyctl.llm import Request
from nesyctl.llm.constrained import ConstrainedGreedy, character_tokens, forcing_is_exact
from nesyctl.llm.grammars import choice_gbnf, schema_gbnf
from nesyctl.symbolic import CoordinateReasoner
from nesyctl.symbolic.prompt import coordinate_prompt
from nesyctl.symbolic.schema import COORDINATE_SCHEMA, coordinate_grammar, parse_coordinates, relation_grammar


def test_only_grammars_over_the_probed_characters_are_fast_forwarded():
    assert forcing_is_exact(coordinate_grammar()) and forcing_is_exact(relation_grammar())
    assert forcing_is_exact(choice_gbnf(["a.b", "[^x]"]))  # inside literals these are plain characters
    assert forcing_is_exact(schema_gbnf(COORDINATE_SCHEMA))  # integers and fixed keys only
    assert not forcing_is_exact(schema_gbnf({"type": "object", "properties": {"name": {"type": "string"}}}))
    assert not forcing_is_exact('root ::= "é" [0-9]\n') and not forcing_is_exact('root ::= [^"] .\n')


@pytest.mark.parametrize("backend_name", ["smollm2_backend", "gemma_backend"])
def test_forced_text_follows_the_coordinate_grammar(backend_name, request):
    import llama_cpp

    llm = request.getfixturevalue(backend_name).loaded.llm
    characters = character_tokens(llm)
    assert characters is not None and characters[","] != characters["{"]
    sampler = ConstrainedGreedy(llama_cpp, llm._model.vocab, llm.n_vocab(), coordinate_grammar(),
                                characters=characters)
    try:
        assert sampler.forced() == ('{"x":', False)  # the space is left to the model's next token
        for char in '{"x": 4':
            sampler.accept(characters[char])
        assert sampler.forced() == ("", False)  # a digit or the comma: two ways on
        for char in "12":
            sampler.accept(characters[char])
        assert sampler.forced() == (', "y":', False)  # three digits: only the comma can follow
        for char in ', "y": 7':
            sampler.accept(characters[char])
        assert sampler.forced() == ("", False)
        for char in "0}":
            sampler.accept(characters[char])
        assert sampler.forced() == ("", True)  # complete: nothing but the end is allowed
    finally:
        sampler.close()


def test_fast_forwarded_generation_is_valid_and_shorter(smollm2_backend):
    examples = CoordinateReasoner(smollm2_backend)._examples
    rng = random.Random(3)
    requests = [Request(prompt=coordinate_prompt("Put red below blue", [rng.randint(0, 800) for _ in range(4)],
                                                 examples), max_tokens=24, temperature=0.0, stop=("\n",),
                        grammar=coordinate_grammar()) for _ in range(8)]
    decoder = smollm2_backend.loaded.batch
    calls = []
    original = decoder._decode
    decoder._decode = lambda parts: calls.append(len(parts)) or original(parts)
    try:
        fast = smollm2_backend.execute_batch(requests)
        fast_decodes = len(calls)
        characters, decoder.characters = decoder.characters, None
        calls.clear()
        plain = smollm2_backend.execute_batch(requests)
        decoder.characters = characters
    finally:
        decoder._decode = original
    assert all(parse_coordinates(response.text) is not None for response in fast)
    assert all(response.finish_reason == "stop" for response in fast)
    assert fast_decodes < len(calls) / 2  # the JSON's fixed text is never generated token by token
    same = sum(a.text == b.text for a, b in zip(fast, plain, strict=True))
    assert same >= 4, [(a.text, b.text) for a, b in zip(fast, plain, strict=True)]  # mostly the same answers
