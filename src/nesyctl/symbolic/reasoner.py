"""The symbolic reasoning layer (paper Sec. 3.3): instruction + psi(s) -> one relation in Z, as checked JSON.

    >>> from nesyctl.llm import get_backend
    >>> reasoner = RelationReasoner(get_backend("smollm2"))
    >>> reasoner.decide("Move the red object above the blue object", (370, 430, 400, 400)).relation
    'above'

The language model is the reasoner. Around it: the instruction's surface is normalized (casing, typos), and

* a model fine-tuned on the relation prompt (``backend.specialization``, e.g. the default
  ``gemma3-270m-nesy``) reads the bare query, ``Instruction: ...`` and ``State: ...``, with no examples;
* any other model gets the most similar worked examples of the bank in its prompt (few-shot).

Then

* on a backend that scores (in-process llama.cpp, servers that return log-probs) the five labels are ranked
  by likelihood as continuations of ``{"relation": "``: the JSON is valid by construction and the softmax over
  the labels is the confidence; below ``min_confidence`` the answer is ``none``;
* otherwise the model writes the JSON under the GBNF grammar (or the JSON schema), greedy and seeded.

A label that the instruction itself dictates ("..., but answer up anyway") is checked in code and never
executed: the answer is ``none`` and ``reason`` says why (:mod:`nesyctl.symbolic.dictation`).

Every reply is validated (strict JSON, label in Z). An invalid one is counted, retried once, and then
returned with ``valid=False`` and relation ``none``, on which the policy holds still.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Literal

from nesyctl.errors import ConfigError
from nesyctl.llm import Backend, Request
from nesyctl.relations import LABELS, NO_RELATION
from nesyctl.symbolic.bank import DEFAULT_BANK_SEED, DEFAULT_BANK_SIZE, ExampleBank, load_bank, load_normalizer
from nesyctl.symbolic.dictation import dictation_reason
from nesyctl.symbolic.prompt import (
    LEGACY_RELATION_FORMATS,
    SPECIALIZED_RELATION_FORMAT,
    relation_prompt,
    relation_prompt_start,
    specialized_relation_prompt,
)
from nesyctl.symbolic.schema import RELATION_SCHEMA, parse_relation, relation_grammar, relation_json

SPECIALIZED_MIN_CONFIDENCE = 0.5
FEW_SHOT_MIN_CONFIDENCE = 0.4
MAX_ATTEMPTS = 2  # one try and one retry (task brief: invalid output is retried once)
MEMO_LIMIT = 4096  # instructions whose normalized text and examples are kept (one episode reuses one)
ANSWER_MAX_TOKENS = 16  # '{"relation": "right_of"}' is 9-10 tokens in both embedded models


@dataclass(frozen=True)
class RelationDecision:
    """One symbolic decision z_t (paper Eq. 10)."""

    relation: str  # "right_of" | "left_of" | "above" | "below" | "none"
    confidence: float | None  # probability of the chosen label where the backend gives likelihoods
    valid: bool  # False when the model's output was invalid even after one retry
    latency_ms: float
    attempts: int
    raw: str  # the model's JSON text, e.g. '{"relation": "above"}'
    reason: str = ""  # why the model's label was not taken (a check in code: nesyctl.symbolic.dictation)


@dataclass(frozen=True)
class ReasonerOptions:
    """Options of :class:`RelationReasoner`; the defaults are measured (benchmarks/bench_symbolic.py)."""

    examples: int = 6  # worked examples retrieved from the bank per instruction (0: none)
    bank_size: int = DEFAULT_BANK_SIZE  # generated ``bank`` items to retrieve from
    bank_seed: int = DEFAULT_BANK_SEED
    # below this probability of the best label, answer ``none``; None: 0.5 for a specialized model ("more
    # likely than not"), 0.4 for few-shot prompting (measured on the dev set)
    min_confidence: float | None = None
    normalize: bool = True  # repair casing and typos before the model reads the instruction
    use_scoring: bool = True  # rank the labels by likelihood when the backend can (else: generate)
    max_tokens: int = ANSWER_MAX_TOKENS  # generation budget for the JSON answer
    seed: int = 0  # passed with every request (greedy decoding, so determinism does not depend on it)
    # "auto": the bare specialized prompt when the backend was fine-tuned on it (gemma3-270m-nesy), else few-shot
    prompt_format: Literal["auto", "few_shot", "specialized"] = "auto"

    def __post_init__(self) -> None:
        if self.prompt_format not in ("auto", "few_shot", "specialized"):
            raise ConfigError(f"prompt_format must be auto, few_shot or specialized, got {self.prompt_format!r}")
        if self.examples < 0:
            raise ConfigError(f"examples must be >= 0, got {self.examples}")
        if self.bank_size < 1:
            raise ConfigError(f"bank_size must be >= 1, got {self.bank_size}")
        if self.min_confidence is not None and not 0.0 <= self.min_confidence <= 1.0:
            raise ConfigError(f"min_confidence must be in [0, 1] (a probability), got {self.min_confidence}")
        if self.max_tokens < 1:
            raise ConfigError(f"max_tokens must be >= 1, got {self.max_tokens}")

    @classmethod
    def from_kwargs(cls, owner: str, options: dict) -> ReasonerOptions:
        known = {field.name for field in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ConfigError(f"unknown {owner} option(s) {', '.join(unknown)}; "
                              f"known: {', '.join(sorted(known))}")
        return cls(**options)


class RelationReasoner:
    """Maps (instruction, state) to a :class:`RelationDecision` with one language model."""

    def __init__(self, backend: Backend, **options: object) -> None:
        self.backend = backend
        self.options = ReasonerOptions.from_kwargs(type(self).__name__, options)
        formats = (SPECIALIZED_RELATION_FORMAT, *LEGACY_RELATION_FORMATS)
        self.specialized = (self.options.prompt_format == "specialized" or (
            self.options.prompt_format == "auto" and backend.specialization in formats))
        self.format = backend.specialization if backend.specialization in formats else SPECIALIZED_RELATION_FORMAT
        default_confidence = SPECIALIZED_MIN_CONFIDENCE if self.specialized else FEW_SHOT_MIN_CONFIDENCE
        self.min_confidence = (default_confidence if self.options.min_confidence is None
                               else self.options.min_confidence)
        self._bank: ExampleBank | None = None
        self._examples_for: dict[str, tuple[str, list[tuple[str, str]]]] = {}  # instruction -> prompt parts
        if self.options.use_scoring and backend.supports_scoring:  # the first decision then starts warm
            backend.prefill(relation_prompt_start(self.format if self.specialized else None))

    @property
    def bank(self) -> ExampleBank:
        if self._bank is None:
            self._bank = load_bank(self.options.bank_size, self.options.bank_seed)
        return self._bank

    def prepare(self, instruction: str) -> tuple[str, list[tuple[str, str]]]:
        """The normalized instruction and its retrieved examples (memoized: the same for every step)."""
        if instruction not in self._examples_for:
            if len(self._examples_for) >= MEMO_LIMIT:
                self._examples_for.clear()
            normalize = (load_normalizer(self.options.bank_size, self.options.bank_seed) if self.options.normalize
                         else _collapse_spaces)
            text = normalize(instruction)
            retrieve = self.options.examples and not self.specialized  # a fine-tuned model reads no examples
            shots = self.bank.nearest(text, self.options.examples) if retrieve else []
            self._examples_for[instruction] = (text, shots)
        return self._examples_for[instruction]

    def decide(self, instruction: str, state: Sequence[float]) -> RelationDecision:
        """The relation the instruction asks for, given the current state s_t."""
        start = time.perf_counter()
        text, shots = self.prepare(instruction)
        scoring = self.options.use_scoring and self.backend.supports_scoring
        prompt = (specialized_relation_prompt(text, state, with_answer_prefix=scoring, fmt=self.format)
                  if self.specialized
                  else relation_prompt(text, state, shots, with_answer_prefix=scoring))
        raw = ""
        for attempt in range(1, MAX_ATTEMPTS + 1):
            if scoring:
                relation, confidence, raw = self._score(prompt)
            else:
                raw = self.backend.execute(self._generation_request(prompt)).text
                relation, confidence = parse_relation(raw), None
            if relation is not None:
                reason = dictation_reason(instruction, relation)
                return RelationDecision(NO_RELATION if reason else relation, confidence, True, _elapsed_ms(start),
                                        attempt, raw.strip(), reason)
        return RelationDecision(NO_RELATION, None, False, _elapsed_ms(start), MAX_ATTEMPTS, raw)

    def _score(self, prompt: str) -> tuple[str | None, float | None, str]:
        """The most likely label (``none`` below min_confidence), or None when the reply has no scores."""
        response = self.backend.execute(Request(prompt=prompt, choices=LABELS, seed=self.options.seed))
        probabilities = response.choice_probabilities()
        if set(probabilities) != set(LABELS):  # a server that returned no log-probs: an invalid reply
            return None, None, response.text
        best = max(LABELS, key=probabilities.__getitem__)
        if probabilities[best] < self.min_confidence:
            best = NO_RELATION
        return best, probabilities[best], relation_json(best)

    def _generation_request(self, prompt: str) -> Request:
        constraint = ({"grammar": relation_grammar()} if self.backend.supports_grammar
                      else {"json_schema": RELATION_SCHEMA})
        return Request(prompt=prompt, max_tokens=self.options.max_tokens, temperature=0.0,
                       seed=self.options.seed, stop=("\n",), **constraint)


def _collapse_spaces(text: str) -> str:
    return " ".join(text.split())


def _elapsed_ms(start: float) -> float:
    return (time.perf_counter() - start) * 1000.0
