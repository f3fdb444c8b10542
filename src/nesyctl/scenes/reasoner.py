"""The symbolic layer for scenes: instruction -> description program (by the language model) -> goal program.

The prompt holds the instruction only, quoted as data (as the relation prompt does)::

    Instruction: "slide the yellow moon a bit to the left, then put the star under it"
    Program: move yellow moon - shift left then move any star - below yellow moon - end

The model writes the program after ``Program:``; :mod:`nesyctl.scenes.grounding` then runs it over the scene.
Which scene it is changes nothing the model writes, so the prompt stays short and cached whatever the number of
objects. On a backend that scores choices, the program is filled slot by slot (:func:`nesyctl.scenes.parse.slots`
says what may come next; each slot is a scored choice among those words), so it is valid by construction and
its confidence is the product of the slots' probabilities. Otherwise the model writes it under a GBNF grammar
of the same language, or (servers that take only a JSON schema) as ``{"program": "..."}`` with the words
constrained by a pattern; the text is validated and an invalid one retried once.

A model fine-tuned on this prompt (``backend.specialization == PROGRAM_FORMAT``, the default
``gemma3-270m-nesy``'s program adapter) reads it bare; any other model gets worked examples from the
generator's bank split first.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Literal

from nesyctl.caching import computed_once
from nesyctl.errors import ConfigError
from nesyctl.llm import Backend, Request
from nesyctl.scenes import constants as c
from nesyctl.scenes import safeguards
from nesyctl.scenes.grounding import ground
from nesyctl.scenes.language.bank import load_scene_examples, load_scene_normalizer
from nesyctl.scenes.parse import NONE_WORD, ParseSyntaxError, parse_text, slots
from nesyctl.scenes.program import Program
from nesyctl.scenes.scene import Scene
from nesyctl.symbolic.prompt import INSTRUCTION_TAG, quote_instruction

PROGRAM_FORMAT = "nesyctl-program-v1"  # the prompt format a program adapter was trained on (its metadata)
PROGRAM_TAG = "Program:"
MAX_ATTEMPTS = 2  # one try and one retry, as the relation reasoner
GENERATION_TOKENS = 96  # a 3-step program with relative picks is about 60 tokens
FEW_SHOT_EXAMPLES = 8
PROGRAM_TASK = (
    "Each instruction asks to move objects on a board. Write the program: for each step 'move COLOUR SHAPE "
    "PICK RELATION TARGET', steps joined by 'then', closed by 'end'; COLOUR red/blue/green/yellow/any/other, "
    "SHAPE moon/cube/star/pentagon/block/any/other, PICK - or top/bottom/left/right/center or nearest/farthest "
    "COLOUR SHAPE. Write 'none' when the instruction states no goal.\n\n")


@dataclass(frozen=True)
class ProgramDecision:
    """One decision of the scene symbolic layer."""

    program: Program | None  # None: nothing may move (see reason)
    reason: str  # why the program is None ('' otherwise)
    parse: str  # the description program the model wrote, e.g. "move any star bottom above any cube - end"
    valid: bool  # False when the model's output was invalid even after one retry
    confidence: float | None  # product of the slots' probabilities, when the backend scores
    latency_ms: float
    attempts: int
    check: str = ""  # the check in code that refused the model's program (nesyctl.scenes.safeguards.CHECKS)


def program_prompt(instruction: str, examples: tuple[tuple[str, str], ...] = (), task: str = "") -> str:
    shots = "".join(f"{INSTRUCTION_TAG}{quote_instruction(text)}\n{PROGRAM_TAG} {parse}\n\n"
                    for text, parse in examples)
    return f"{task}{shots}{INSTRUCTION_TAG}{quote_instruction(instruction)}\n{PROGRAM_TAG}"


@computed_once(maxsize=1)
def program_grammar() -> str:
    """GBNF of the description-program language (what :func:`nesyctl.scenes.parse.slots` allows)."""
    from nesyctl.scenes import parse
    from nesyctl.scenes.program import LANGUAGE_RELATIONS, REGIONS, SHIFTS, target_kind

    def alternatives(labels, spelled=lambda label: label) -> str:
        return "(" + " | ".join(f'"{spelled(label)}"' for label in labels) + ")"

    def relation(label: str) -> str:
        return " ".join(parse.RELATION_WORDS[label])

    return "\n".join([
        f'root ::= " " ("{NONE_WORD}" | step (" then " step){{0,{c.MAX_PROGRAM_STEPS - 1}}} " end")',
        'step ::= "move " desc " " (objrel " " desc | "in " region | shift)',
        f'desc ::= color " " shape " " ({alternatives((parse.NO_PICK, *parse.EXTREMES))} | '
        f'{alternatives(parse.RELATIVE_PICKS)} " " color " " shape)',
        f"color ::= {alternatives(parse.PARSE_COLORS)}",
        f"shape ::= {alternatives(parse.PARSE_SHAPES)}",
        f"objrel ::= {alternatives([r for r in LANGUAGE_RELATIONS if target_kind(r) == 'object'], relation)}",
        f"region ::= {alternatives(REGIONS, lambda label: ' '.join(parse.REGION_WORDS[label]))}",
        f"shift ::= {alternatives(SHIFTS, relation)}",
    ]) + "\n"


class ProgramReasoner:
    """Maps (instruction, scene) to a :class:`ProgramDecision` with one language model."""

    def __init__(self, backend: Backend, prompt_format: Literal["auto", "few_shot", "specialized"] = "auto",
                 normalize: bool = True, seed: int = 0, use_scoring: bool = True,
                 program_type: type[Program] = Program) -> None:
        self.backend = backend
        self.program_type = program_type  # the world's program: which relations it executes (grounding)
        self.specialized = prompt_format == "specialized" or (
            prompt_format == "auto" and backend.specialization == PROGRAM_FORMAT)
        self.normalize, self.seed = normalize, seed
        self.scoring = use_scoring and backend.supports_scoring  # slot by slot; False: one constrained decode

    def prompt(self, instruction: str) -> str:
        text = load_scene_normalizer()(instruction) if self.normalize else " ".join(instruction.split())
        if self.specialized:
            return program_prompt(text)
        examples = tuple(load_scene_examples().nearest(text, FEW_SHOT_EXAMPLES))
        return program_prompt(text, examples, PROGRAM_TASK)

    def decide(self, instruction: str, scene: Scene) -> ProgramDecision:
        """The program for ``instruction`` over ``scene``: the model writes it, grounding names the objects, and
        :mod:`nesyctl.scenes.safeguards` refuses one that moves a guarded object, loses a clause or obeys
        dictated text. An empty instruction is a ConfigError: there is nothing to read."""
        if not isinstance(instruction, str) or not instruction.strip():
            raise ConfigError("the instruction is empty; say where an object should go, e.g. "
                              "'put the red star left of the blue cube'")
        start = time.perf_counter()
        prompt = self.prompt(instruction)
        text, confidence, attempts = "", None, 0
        for attempts in range(1, MAX_ATTEMPTS + 1):
            if self.scoring:
                text, confidence = self._fill_slots(prompt)
            else:
                text = _program_text(self.backend.execute(self._generation_request(prompt)).text)
            try:
                parsed = parse_text(text, c.MAX_PROGRAM_STEPS)
            except ParseSyntaxError:
                continue
            program, reason = ground(parsed, scene, self.program_type)
            program, reason, check = safeguards.review(instruction, scene, program, reason,
                                                       self.program_type.relations)
            return ProgramDecision(program, reason, parsed.text(), True, confidence, _ms(start), attempts, check)
        return ProgramDecision(None, f"the model's output was not a program: {text[:80]!r}", text, False, None,
                               _ms(start), attempts)

    def _fill_slots(self, prompt: str) -> tuple[str, float | None]:
        """The program word by word, each slot a scored choice (a forced word is appended without a call). A
        backend with scoring sessions evaluates only the words appended since the last slot; any other scores
        ``prompt`` plus the words so far in full at every slot (the same choices)."""
        words: list[str] = []
        confidence = 1.0
        session = self.backend.scoring_session(prompt)
        while True:
            options = slots(words, c.MAX_PROGRAM_STEPS)
            if not options:
                return " ".join(words), confidence
            if len(options) == 1:
                word = options[0]
            else:
                choices = tuple(f" {o}" for o in options)
                response = session.score(choices) if session is not None else None
                if response is None:  # no session, or one that cannot score these choices
                    prefix = prompt + "".join(f" {word}" for word in words)
                    response = self.backend.execute(Request(prompt=prefix, choices=choices, seed=self.seed))
                probabilities = response.choice_probabilities()
                if not probabilities:  # a server that returned no log-probabilities
                    return response.text, None
                best = max(probabilities, key=probabilities.__getitem__)
                confidence *= probabilities[best]
                word = best.strip()
            words.append(word)
            if session is not None:
                session.append(f" {word}")

    def _generation_request(self, prompt: str) -> Request:
        if self.backend.supports_grammar:
            constraint = {"grammar": program_grammar()}
        else:
            constraint = {"json_schema": {"type": "object", "properties": {"program": {"type": "string"}},
                                          "required": ["program"]}}
        return Request(prompt=prompt, max_tokens=GENERATION_TOKENS, temperature=0.0, seed=self.seed,
                       stop=("\n",), **constraint)


def _program_text(reply: str) -> str:
    """The program words of a generated reply: plain text, or the "program" field of a JSON object."""
    reply = reply.strip()
    if reply.startswith("{"):
        try:
            value = json.loads(reply).get("program", "")
        except (ValueError, AttributeError):
            return reply
        return value.strip() if isinstance(value, str) else reply
    return reply


def _ms(start: float) -> float:
    return (time.perf_counter() - start) * 1000.0
