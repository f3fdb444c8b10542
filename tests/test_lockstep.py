"""Lockstep decisions on the real embedded models: llama.cpp multi-sequence batches, the shortlist grammar
sampler against llama.cpp's full grammar pass, the thread batcher, and sweeps played in lockstep.

Batched and sequential answers may differ in the last bits of a logit (a batch shape changes the kernels);
the tests ask for the same choices where the model's margin is clear, and exact equality where the arithmetic
is the same (one by one in any order, the sampler, DL-only rows, the rows' keys).
"""

from __future__ import annotations

import random
import threading

import numpy as np
import pytest

from nesyctl.errors import ConfigError
from nesyctl.experiments.grid import SweepConfig
from nesyctl.experiments.runner import run_sweep
from nesyctl.experiments.store import ResultStore
from nesyctl.llm import Request
from nesyctl.llm.constrained import ConstrainedGreedy
from nesyctl.llm.lockstep import LockstepBatcher
from nesyctl.relations import LABELS
from nesyctl.symbolic import CoordinateReasoner, RelationReasoner
from nesyctl.symbolic.prompt import coordinate_prompt, relation_prompt
from nesyctl.symbolic.schema import coordinate_grammar, parse_coordinates

INSTRUCTIONS = ("Move the red object to the right of the blue one", "Put red below blue",
                "Move the red object above the blue one", "Slide red to the left of blue")
CLEAR_MARGIN = 1.0  # nats between the best and second label: far beyond a batch shape's rounding
ROUNDING = 0.5  # largest log-prob difference accepted between a batch and a call alone (measured: about 0.3)
JOIN_TIMEOUT_S = 300.0


def _states(count: int, seed: int = 0) -> list[list[int]]:
    rng = random.Random(seed)
    return [[rng.randint(0, 800) for _ in range(4)] for _ in range(count)]


def _coordinate_requests(backend, count: int, red_moved_by: int = 0) -> list[Request]:
    """Coordinate prompts; ``red_moved_by`` px: the same episodes a step later (red moved, blue where it was)."""
    examples = CoordinateReasoner(backend)._examples
    states = [[min(800, x_r + red_moved_by), y_r, x_b, y_b] for x_r, y_r, x_b, y_b in _states(count)]
    return [Request(prompt=coordinate_prompt(INSTRUCTIONS[i % 4], state, examples), max_tokens=24,
                    temperature=0.0, stop=("\n",), grammar=coordinate_grammar())
            for i, state in enumerate(states)]


def _scoring_requests(backend, count: int) -> list[Request]:
    reasoner = RelationReasoner(backend)
    requests = []
    for i, state in enumerate(_states(count, seed=1)):
        text, shots = reasoner.prepare(INSTRUCTIONS[i % 4])
        requests.append(Request(prompt=relation_prompt(text, state, shots, with_answer_prefix=True),
                                choices=LABELS))
    return requests


def test_shortlist_sampler_picks_what_a_full_grammar_pass_picks(smollm2_backend):
    import llama_cpp

    llm = smollm2_backend.loaded.llm
    rng = np.random.default_rng(0)
    digits = [llm.tokenize(text.encode(), add_bos=False)[0] for text in "0123456789{}"]
    shortcuts = fallbacks = 0
    for stream in range(12):
        fast = ConstrainedGreedy(llama_cpp, llm._model.vocab, llm.n_vocab(), coordinate_grammar())
        full = ConstrainedGreedy(llama_cpp, llm._model.vocab, llm.n_vocab(), coordinate_grammar(), shortlist=False)
        try:
            for _ in range(16):
                logits = rng.normal(size=llm.n_vocab()).astype(np.float32)
                if stream % 2:  # make allowed tokens likely, so the shortlist usually holds the answer
                    logits[digits] += rng.uniform(0, 12, size=len(digits)).astype(np.float32)
                found = fast._best_of_shortlist(logits)
                shortcuts, fallbacks = shortcuts + (found is not None), fallbacks + (found is None)
                assert fast.pick(logits) == full.pick(logits)
        finally:
            fast.close()
            full.close()
    assert shortcuts and fallbacks  # both paths were exercised


def test_gemma_answers_the_same_whatever_it_evaluated_before(gemma_backend):
    """With plain (not repacked) weights a prompt's logits do not depend on which prefix the cache held, so
    greedy answers and scores are bit-identical in any order. (With repacked Q4_K weights, 3 of 12 of
    gemma3-270m-nesy's answers to other prompts differed; these 8 agree either way on an AVX2-only CPU, so this
    guards the property rather than reproducing that fault.)"""
    requests = _coordinate_requests(gemma_backend, 8)
    forward = [gemma_backend.execute(request).text for request in requests]
    backward = [gemma_backend.execute(request).text for request in reversed(requests)][::-1]
    assert forward == backward
    scoring = _scoring_requests(gemma_backend, 4)
    first = [gemma_backend.execute(request).choice_logprobs for request in scoring]
    second = [gemma_backend.execute(request).choice_logprobs for request in reversed(scoring)][::-1]
    assert first == second


@pytest.mark.parametrize("model", ["gemma_backend", "nesy_backend"])
def test_batched_generation_writes_what_one_by_one_writes(model, request):
    """40 prompts (more than one llama.cpp batch holds: 30) in lockstep answer exactly as each alone does: one KV
    stream per sequence, decodes of equal-length parts, every run of consecutive sequences (a ubatch) with two
    rows and two logits rows at least, no one-token prompt piece and the K-quant tiled matmul off
    (llamacpp_batch). Before, 7 to 10 of 40 answers differed near a tie; with the adapter's F16 matrices, 3 of 40
    (prompts 18, 27 and 29) while a lone row was still computed alone."""
    backend = request.getfixturevalue(model)
    requests = _coordinate_requests(backend, 40)
    batched = backend.execute_batch(requests)
    alone = [backend.execute(request) for request in requests[::3]]
    assert all(parse_coordinates(response.text) is not None for response in batched)
    assert [response.text for response in alone] == [response.text for response in batched[::3]]


def test_the_next_batch_continues_each_episodes_cells_and_answers_as_alone(gemma_backend, monkeypatch):
    """A lockstep batch leaves its sequences held; the next step's prompts (red moved) continue them, evaluating
    from red's coordinates on instead of from what all prompts share, and still answer as each alone does - also
    after a scoring call has cut the cells (llama-cpp-python's eval cuts every sequence)."""
    decoder = gemma_backend.loaded.batch
    places: list[list[tuple[int, int]]] = []

    def spy(prompts):  # the real placement, recorded
        places.append(type(decoder)._place(decoder, prompts))
        return places[-1]

    monkeypatch.setattr(decoder, "_place", spy)
    gemma_backend.execute_batch(_coordinate_requests(gemma_backend, 12))
    moved = _coordinate_requests(gemma_backend, 12, red_moved_by=37)
    batched = gemma_backend.execute_batch(moved)
    before_red = [len(gemma_backend._tokenize(r.prompt[:r.prompt.rindex(" red ")])) for r in moved]
    assert all(start >= head for (_, start), head in zip(places[-1], before_red, strict=True))
    gemma_backend.execute(_scoring_requests(gemma_backend, 1)[0])
    later = _coordinate_requests(gemma_backend, 12, red_moved_by=74)
    again = gemma_backend.execute_batch(later)
    assert [gemma_backend.execute(r).text for r in moved[::3]] == [r.text for r in batched[::3]]
    assert [gemma_backend.execute(r).text for r in later[::3]] == [r.text for r in again[::3]]


def test_scoring_in_a_batch_is_scoring_alone(smollm2_backend):
    requests = _scoring_requests(smollm2_backend, 6)
    alone = [smollm2_backend.execute(request).choice_logprobs for request in requests]
    assert [response.choice_logprobs for response in smollm2_backend.execute_batch(requests)] == alone


def test_batched_scoring_agrees_with_scoring_alone(smollm2_backend, monkeypatch):
    monkeypatch.setattr(smollm2_backend, "batch_scoring", True)  # first-token scorings in one batch
    requests = _scoring_requests(smollm2_backend, 24)
    alone = [smollm2_backend.execute(request) for request in requests]
    order = list(range(len(requests)))
    random.Random(2).shuffle(order)
    shuffled = smollm2_backend.execute_batch([requests[i] for i in order])
    batched = [None] * len(requests)
    for position, index in enumerate(order):
        batched[index] = shuffled[position]
    clear = 0
    for one, many in zip(alone, batched, strict=True):
        assert max(abs(one.choice_logprobs[c] - many.choice_logprobs[c]) for c in LABELS) < ROUNDING
        ranked = sorted(one.choice_logprobs.values(), reverse=True)
        if ranked[0] - ranked[1] > CLEAR_MARGIN:
            clear += 1
            assert one.best_choice == many.best_choice
    assert clear >= len(requests) // 2


def test_a_request_that_does_not_fit_fails_alone(smollm2_backend, monkeypatch):
    monkeypatch.setattr(smollm2_backend, "batch_scoring", True)
    requests = _scoring_requests(smollm2_backend, 3)
    too_long = Request(prompt="blue " * 3000, choices=LABELS)
    outcomes = smollm2_backend.execute_batch([requests[0], too_long, requests[1]])
    assert isinstance(outcomes[1], ConfigError) and "n_ctx=" in str(outcomes[1])
    assert outcomes[0].best_choice in LABELS and outcomes[2].best_choice in LABELS


def test_lockstep_batcher_batches_threads_and_lets_each_finish(smollm2_backend):
    requests = _scoring_requests(smollm2_backend, 6)
    alone = [smollm2_backend.execute(request) for request in requests]
    batcher = LockstepBatcher(smollm2_backend)
    answers: dict[tuple[int, int], str] = {}
    errors: list[BaseException] = []

    def member(index: int) -> None:  # member i makes i calls, then leaves (member 0 makes none)
        with batcher.leaving():
            view = batcher.view(order=index)
            for call in range(index):
                try:
                    answers[index, call] = view.execute(requests[(index + call) % 6]).best_choice
                except BaseException as error:  # noqa: BLE001 - reported by the assert below
                    errors.append(error)

    threads = [threading.Thread(target=member, args=(i,)) for i in range(6)]
    with batcher.members(len(threads)):
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(JOIN_TIMEOUT_S)
    assert not errors and not any(thread.is_alive() for thread in threads)
    assert len(answers) == batcher.requests == sum(range(6))
    assert batcher.batches == 5  # lockstep: the i-th batch holds every member with more than i calls
    for (index, call), answer in answers.items():
        one = alone[(index + call) % 6]
        ranked = sorted(one.choice_logprobs.values(), reverse=True)
        assert answer == one.best_choice or ranked[0] - ranked[1] < CLEAR_MARGIN


@pytest.mark.slow
def test_a_lockstep_sweep_stores_the_sequential_rows(tmp_path):
    config = SweepConfig(models=("gemma3-270m-nesy",), methods=("dl", "llm+dl", "llm"),
                         relations=("right_of", "below"), episodes=4)
    sequential = run_sweep(config, tmp_path / "sequential", lockstep=1)
    lockstep = run_sweep(config, tmp_path / "lockstep", lockstep=3)  # waves of 3 and 1 in each cell
    assert sequential.ran == lockstep.ran == 3 * 2 * 4 and not lockstep.failed_cells
    one, many = (ResultStore(tmp_path / name).records() for name in ("sequential", "lockstep"))
    key = ("method", "model", "relation", "episode")
    assert [tuple(r[k] for k in key) for r in one] == [tuple(r[k] for k in key) for r in many]  # same order
    for a, b in zip(one, many, strict=True):
        if a["method"] == "dl":
            assert a["trajectory"] == b["trajectory"] and a["actions"] == b["actions"]
        if a["method"] == "llm+dl":
            assert a["relations"] == b["relations"] and a["success"] == b["success"]
    manifest = ResultStore(tmp_path / "lockstep").manifest()
    assert manifest["runs"][-1]["lockstep"] == 3
