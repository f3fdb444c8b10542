"""Fault injection: a language model that fails mid-episode, at a chosen rate, reproducibly.

``FaultyBackend(backend, FaultConfig(rate=p))`` wraps any :class:`~nesyctl.llm.Backend`. On each call, with
probability ``p``, it injects one fault drawn uniformly from ``kinds``:

* ``invalid_json`` - the reply is cut off mid-object (``{"relation": "ab``) and carries no label scores, as a
  server that hit its token limit or returned junk; the reasoner counts it as invalid and retries once;
* ``timeout`` - the call raises :class:`~nesyctl.errors.BackendTimeoutError` without answering (at once: no
  real time is spent waiting, so wall times of faulty runs are not those of a real timeout);
* ``wrong_relation`` - the model is asked, and its answer is changed to a *different* relation: scored
  replies get the best label's score swapped with that of another relation (so the confidence is unchanged
  and the answer passes every check), generated relation JSON gets another label, and generated coordinates
  (the LLM-only baseline) are mirrored through the workspace centre, x -> C - x, y -> C - y.

The other calls go to the wrapped model unchanged. The random stream is seeded by ``FaultConfig.seed`` and
can be reseeded per episode (``reseed(episode_seed)``), so a resumed sweep injects exactly the faults an
uninterrupted one would. ``counts`` tallies the faults injected since the last reseed.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from nesyctl.errors import BackendTimeoutError, ConfigError
from nesyctl.llm.base import Backend, Request, Response
from nesyctl.relations import RELATIONS, WORKSPACE_SIZE

FAULT_KINDS: tuple[str, ...] = ("invalid_json", "timeout", "wrong_relation")
ON_INVALID = ("hold", "keep_last")  # what an LLM+DL step does when the model's answer stays invalid
TRUNCATED_REPLY = '{"relation": "ab'  # what an invalid_json fault answers


@dataclass(frozen=True)
class FaultConfig:
    """How often and how the wrapped model fails."""

    rate: float = 0.0  # probability that a call is faulty, in [0, 1]
    kinds: tuple[str, ...] = FAULT_KINDS  # a faulty call is one of these, uniformly
    seed: int = 0  # seed of the fault stream (reseed() mixes in an episode seed)

    def __post_init__(self) -> None:
        if not 0.0 <= self.rate <= 1.0:
            raise ConfigError(f"fault rate must be a probability in [0, 1], got {self.rate}")
        unknown = [kind for kind in self.kinds if kind not in FAULT_KINDS]
        if unknown or not self.kinds:
            raise ConfigError(f"unknown fault kind(s) {', '.join(unknown) or '(none given)'}; "
                              f"choose from {', '.join(FAULT_KINDS)}")


class FaultyBackend(Backend):
    """Any backend, failing at rate ``config.rate`` per call (see the module docstring)."""

    def __init__(self, inner: Backend, config: FaultConfig) -> None:
        super().__init__(inner.spec, inner.model_name, inner.options)
        self.inner, self.config = inner, config
        self.specialization = inner.specialization
        self.supports_grammar = inner.supports_grammar  # the wrapper can do what the wrapped model can
        self.supports_scoring = inner.supports_scoring
        self.counts: Counter[str] = Counter()
        self.calls = 0
        self._rng = np.random.default_rng(config.seed)

    def reseed(self, seed: int) -> None:
        """Restart the fault stream for an episode: the same (seed, config.seed) gives the same faults."""
        self._rng = np.random.default_rng([int(seed), self.config.seed])
        self.counts, self.calls = Counter(), 0

    def execute(self, request: Request) -> Response:
        self.calls += 1
        if self.config.rate == 0.0 or self._rng.random() >= self.config.rate:
            return self.inner.execute(request)
        kind = self.config.kinds[int(self._rng.integers(len(self.config.kinds)))]
        self.counts[kind] += 1
        if kind == "timeout":
            raise BackendTimeoutError(f"injected fault: {self.spec} gave no answer within its timeout "
                                      f"(fault rate {self.config.rate:g})")
        if kind == "invalid_json":
            return Response(text=TRUNCATED_REPLY, finish_reason="length")
        return self._wrong(self.inner.execute(request))

    def describe(self) -> dict[str, Any]:
        return {**self.inner.describe(), "faults": {**asdict(self.config), "kinds": list(self.config.kinds)}}

    def _wrong(self, response: Response) -> Response:
        if response.choice_logprobs:
            scores = dict(response.choice_logprobs)
            best = max(scores, key=scores.__getitem__)
            others = [c for c in scores if c != best and c in RELATIONS] or [c for c in scores if c != best]
            if not others:
                return response
            swap = others[int(self._rng.integers(len(others)))]
            scores[best], scores[swap] = scores[swap], scores[best]
            return Response(response.text, scores, response.latency_ms, response.finish_reason,
                            response.prompt_tokens, response.cached_tokens)
        return Response(self._wrong_text(response.text), None, response.latency_ms, response.finish_reason,
                        response.prompt_tokens, response.cached_tokens)

    def _wrong_text(self, text: str) -> str:
        try:
            answer = json.loads(text)
        except ValueError:
            return text  # not JSON already: the reply stays as invalid as it was
        if not isinstance(answer, dict):
            return text
        if answer.get("relation") in RELATIONS:
            others = [r for r in RELATIONS if r != answer["relation"]]
            answer["relation"] = others[int(self._rng.integers(len(others)))]
        elif all(isinstance(answer.get(key), int | float) for key in ("x", "y")):
            answer = {key: round(WORKSPACE_SIZE - answer[key]) if key in ("x", "y") else value
                      for key, value in answer.items()}
        else:
            return text
        return json.dumps(answer)
