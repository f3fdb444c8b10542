"""The paper's LLM-only baseline (Sec. 4.2): the language model predicts the red marker's absolute target.

The model sees a few worked examples (instruction, state, target pixel) and writes ``{"x": int, "y": int}``
under a grammar (integers of at most three digits) or the JSON schema; the reply is validated (strict JSON,
both values in [0, 800]) and retried once. The policy then moves by (target - current position).

The baseline is weak by design, as in the paper, but fair: the same normalized instruction and state
serialization as the relation reasoner, examples with correct targets for each relation, greedy decoding.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, replace

from nesyctl.errors import ConfigError
from nesyctl.llm import Backend, Request
from nesyctl.relations import MARGIN_PX, NO_RELATION, RELATIONS, axis_and_sign, goal_line
from nesyctl.symbolic.bank import load_normalizer
from nesyctl.symbolic.prompt import coordinate_prompt
from nesyctl.symbolic.reasoner import MAX_ATTEMPTS
from nesyctl.symbolic.schema import COORDINATE_SCHEMA, coordinate_grammar, parse_coordinates

COORDINATE_MAX_TOKENS = 24  # '{"x": 450, "y": 400}' is about 14 tokens
MEMORY_SIZE = 4096  # repeated prompts remembered (an exact repeat gets the same greedy answer)
TARGET_CLEARANCE_PX = 20  # the examples aim this far past the goal line, not onto it

# (instruction, state) of the worked examples: one per relation and one without a relation.
_EXAMPLE_SITUATIONS: tuple[tuple[str, str, tuple[float, float, float, float]], ...] = (
    ("right_of", "Move the red object to the right of the blue one", (300.0, 420.0, 400.0, 400.0)),
    ("above", "Move the red object above the blue one", (520.0, 610.0, 500.0, 500.0)),
    ("left_of", "Move the red object to the left of the blue one", (380.0, 250.0, 300.0, 260.0)),
    ("below", "Move the red object below the blue one", (610.0, 150.0, 600.0, 200.0)),
    (NO_RELATION, "Say hello to the blue one", (200.0, 640.0, 420.0, 380.0)),
)


def example_target(relation: str, state: Sequence[float]) -> tuple[int, int]:
    """A correct target for a worked example: just past the goal line, the other coordinate kept.

    For ``none`` the red marker stays where it is.
    """
    red = [round(float(state[0])), round(float(state[1]))]
    if relation in RELATIONS:
        axis, sign = axis_and_sign(relation)
        red[axis] = round(goal_line(state, relation, MARGIN_PX) + sign * TARGET_CLEARANCE_PX)
    return red[0], red[1]


@dataclass(frozen=True)
class CoordinateDecision:
    """One LLM-only decision: where the model wants the red marker."""

    target: tuple[float, float] | None  # absolute (x, y), None when the output stayed invalid
    valid: bool
    latency_ms: float
    attempts: int  # model calls made for this decision; 0 when it was a repeated query answered from memory
    raw: str


class CoordinateReasoner:
    """Asks the language model for the red marker's target coordinates (the LLM-only baseline)."""

    def __init__(self, backend: Backend, *, normalize: bool = True, max_tokens: int = COORDINATE_MAX_TOKENS,
                 seed: int = 0) -> None:
        if max_tokens < 1:
            raise ConfigError(f"max_tokens must be >= 1, got {max_tokens}")
        self.backend = backend
        self.normalize = normalize
        self.max_tokens = max_tokens
        self.seed = seed
        self._examples = [(text, state, example_target(relation, state))
                          for relation, text, state in _EXAMPLE_SITUATIONS]
        self._answers: OrderedDict[str, CoordinateDecision] = OrderedDict()

    def predict(self, instruction: str, state: Sequence[float]) -> CoordinateDecision:
        """The model's target for this instruction and state.

        Decoding is greedy, so an exact repeat of a prompt (a marker that did not move, or a cycle between
        states) gets the answer the model already gave: it is returned with ``attempts=0`` instead of being
        sent again. This keeps a stuck LLM-only episode from costing T full generations.
        """
        start = time.perf_counter()
        text = load_normalizer()(instruction) if self.normalize else instruction
        prompt = coordinate_prompt(text, state, self._examples)
        if prompt in self._answers:
            self._answers.move_to_end(prompt)
            return replace(self._answers[prompt], attempts=0, latency_ms=_elapsed_ms(start))
        decision = self._ask(prompt, start)
        if decision.valid:
            self._answers[prompt] = decision
            if len(self._answers) > MEMORY_SIZE:
                self._answers.popitem(last=False)
        return decision

    def _ask(self, prompt: str, start: float) -> CoordinateDecision:
        constraint = ({"grammar": coordinate_grammar()} if self.backend.supports_grammar
                      else {"json_schema": COORDINATE_SCHEMA})
        raw = ""
        for attempt in range(1, MAX_ATTEMPTS + 1):
            request = Request(prompt=prompt, max_tokens=self.max_tokens, temperature=0.0, seed=self.seed,
                              stop=("\n",), **constraint)
            raw = self.backend.execute(request).text
            target = parse_coordinates(raw)
            if target is not None:
                return CoordinateDecision(target, True, _elapsed_ms(start), attempt, raw.strip())
        return CoordinateDecision(None, False, _elapsed_ms(start), MAX_ATTEMPTS, raw)


def _elapsed_ms(start: float) -> float:
    return (time.perf_counter() - start) * 1000.0
