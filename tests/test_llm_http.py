"""The OpenAI-compatible backend: against the real llama-cpp-python server (structured output, logprobs),
nothing listening, and a FAKE server that misbehaves on purpose (never a traceback, never a hang)."""

from __future__ import annotations

import json
import math
import socket
import threading

import pytest
from fake_openai_server import CUT_TEXT, JUNK_TEXT, SLOW_SECONDS, FakeOpenAIServer

from nesyctl.errors import BackendUnavailableError
from nesyctl.llm import Request, get_backend
from nesyctl.llm.grammars import choice_gbnf
from nesyctl.llm.openai_compat import score_choices
from nesyctl.relations import RELATIONS

RELATION_SCHEMA = {"type": "object", "properties": {"relation": {"type": "string", "enum": list(RELATIONS)}},
                   "required": ["relation"]}
QUESTION = "Move the red marker to the left of the blue one. Which relation? Answer in JSON."
SERVER_TIMEOUT_S = 120.0  # the real server shares two busy cores
SHORT_TIMEOUT_S = 0.5
HANG_GUARD_S = 20.0  # a call that has not returned by then is a hang, whatever the machine's load


def call_with_guard(backend, request):
    """Run ``backend.execute(request)`` in a thread; fail the test if it does not return (a hang)."""
    outcome: dict = {}

    def run() -> None:
        try:
            outcome["response"] = backend.execute(request)
        except Exception as error:  # noqa: BLE001 - the test inspects whatever came out
            outcome["error"] = error

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(HANG_GUARD_S)
    assert not worker.is_alive(), "the backend hung"
    return outcome


@pytest.fixture(scope="module")
def fake_url():
    with FakeOpenAIServer() as base_url:
        yield base_url


@pytest.fixture(scope="module")
def served(llama_server):
    return get_backend("llama-cpp-python:smollm2", base_url=llama_server, timeout_s=SERVER_TIMEOUT_S)


# ---- the real server ------------------------------------------------------------------------------------

@pytest.mark.slow
def test_real_server_structured_output_parses_on_both_endpoints(served):
    chat = served.execute(Request(messages=[{"role": "user", "content": QUESTION}],
                                  json_schema=RELATION_SCHEMA, max_tokens=24))
    assert json.loads(chat.text)["relation"] in RELATIONS
    completion = served.execute(Request(prompt=f"{QUESTION}\nJSON: ", json_schema=RELATION_SCHEMA,
                                        max_tokens=24))
    assert json.loads(completion.text)["relation"] in RELATIONS
    assert completion.prompt_tokens and completion.latency_ms > 0
    assert served.describe()["base_url"] == served.base_url


@pytest.mark.slow
def test_real_server_grammar_and_scored_choices(served):
    grammar = served.execute(Request(prompt=f"{QUESTION}\nRelation: ", grammar=choice_gbnf(RELATIONS)))
    assert grammar.text in RELATIONS
    scored = served.execute(Request(messages=[{"role": "user", "content": QUESTION}], choices=RELATIONS))
    assert scored.text in RELATIONS
    assert set(scored.choice_logprobs) == set(RELATIONS)
    assert math.isfinite(scored.choice_logprobs[scored.text])  # the answer's own tokens carry logprobs
    completion = served.execute(Request(prompt=f"{QUESTION}\nRelation: ", choices=RELATIONS))
    assert completion.text in RELATIONS and math.isfinite(completion.choice_logprobs[completion.text])


def test_choice_scores_follow_the_returned_tokens():
    trace = [(" left", -0.5, {" left": -0.5, " right": -1.5, "above": -3.0}), ("_of", -0.1, {"_of": -0.1})]
    scores = score_choices(("left_of", "right_of", "above", "below"), trace)
    assert scores["left_of"] == pytest.approx(-0.6)
    assert scores["right_of"] == pytest.approx(-1.5)  # departs at the first token; the rest is forced
    assert scores["above"] == pytest.approx(-3.0)
    assert scores["below"] == -math.inf  # nothing in the answer says anything about it


# ---- nothing listening ---------------------------------------------------------------------------------

def test_nothing_listening_is_one_clear_line():
    with socket.socket() as probe:  # a port that was free a moment ago, with nobody listening
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    backend = get_backend("ollama:mistral", base_url=f"http://127.0.0.1:{port}", timeout_s=SHORT_TIMEOUT_S)
    outcome = call_with_guard(backend, Request(prompt="hello"))
    error = outcome.get("error")
    assert isinstance(error, BackendUnavailableError)
    message = str(error)
    assert f"127.0.0.1:{port}/v1" in message and "ollama serve" in message and "\n" not in message


# ---- a fake server that misbehaves on purpose -------------------------------------------------------------

def test_fake_server_answering_past_the_timeout(fake_url):
    backend = get_backend(f"openai:{fake_url}#slow", timeout_s=SHORT_TIMEOUT_S)
    assert SLOW_SECONDS > SHORT_TIMEOUT_S
    error = call_with_guard(backend, Request(prompt="hello")).get("error")
    assert isinstance(error, BackendUnavailableError)
    assert "did not answer within 0.5 s" in str(error) and fake_url in str(error)


@pytest.mark.parametrize(("model", "expected"), [("junk-text", JUNK_TEXT), ("empty-text", ""),
                                                  ("cut-text", CUT_TEXT), ("no-choices", "")])
@pytest.mark.parametrize("chat", [False, True])
def test_fake_server_bad_text_is_returned_as_is(fake_url, model, expected, chat):
    backend = get_backend(f"openai:{fake_url}#{model}", timeout_s=SHORT_TIMEOUT_S * 10)
    request = (Request(messages=[{"role": "user", "content": "hi"}], json_schema=RELATION_SCHEMA) if chat
               else Request(prompt="hi", json_schema=RELATION_SCHEMA))
    outcome = call_with_guard(backend, request)
    assert "error" not in outcome, outcome.get("error")
    assert outcome["response"].text == expected
    if model == "cut-text":
        assert outcome["response"].finish_reason == "length"


@pytest.mark.parametrize(("model", "fragment"), [("html-body", "Bad Gateway"),
                                                  ("bad-json", '"text": "left_of"')])
def test_fake_server_body_that_is_not_an_answer_is_returned_as_text(fake_url, model, fragment):
    backend = get_backend(f"openai:{fake_url}#{model}", timeout_s=SHORT_TIMEOUT_S * 10)
    outcome = call_with_guard(backend, Request(prompt="hi"))
    assert "error" not in outcome, outcome.get("error")
    response = outcome["response"]
    assert fragment in response.text and response.finish_reason == "invalid_body"
    assert response.choice_logprobs is None


@pytest.mark.parametrize(("model", "phrase"), [("http-500", "HTTP 500"), ("cut-body", "failed")])
def test_fake_server_errors_are_backend_unavailable(fake_url, model, phrase):
    backend = get_backend(f"openai:{fake_url}#{model}", timeout_s=SHORT_TIMEOUT_S * 10)
    error = call_with_guard(backend, Request(prompt="hi")).get("error")
    assert isinstance(error, BackendUnavailableError)
    assert phrase in str(error) and fake_url in str(error) and "\n" not in str(error)


def test_scoring_on_a_server_without_logprobs_is_refused_early():
    backend = get_backend("lmstudio:any")
    assert not backend.supports_scoring
    with pytest.raises(ValueError, match="supports_scoring"):
        backend.execute(Request(prompt="hi", choices=("a", "b")))


def test_probe_tells_a_listening_server_from_a_closed_port(fake_url):
    from nesyctl.llm.registry import server_answers

    assert server_answers(fake_url)
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    assert not server_answers(f"http://127.0.0.1:{port}/v1")
