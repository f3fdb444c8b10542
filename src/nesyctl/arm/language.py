"""Instructions for arm programs: the scene world's words, and its stacking phrases for ``on``.

A program without ``on`` is phrased by the scene world's own generator
(:func:`nesyctl.scenes.language.generator.verbalize`), so the arm's instructions are the scene world's. A
program that stacks is phrased step by step: each other step by ``verbalize`` alone, each ``on`` step from
the scene world's stacking phrases (:data:`nesyctl.scenes.language.stacking.STACKINGS`: canonical takes the
first, "Stack the red cube on the blue star"; varied draws one, and the objects' names, with the seed), and
the clauses are joined as ``verbalize`` joins them (", then ", or a drawn join).
"""

from __future__ import annotations

import random

from nesyctl.arm.program import STACK, ArmProgram
from nesyctl.errors import ConfigError
from nesyctl.language.sampling import Draw, capitalize
from nesyctl.scenes.language import vocabulary as vocab
from nesyctl.scenes.language.generator import verbalize
from nesyctl.scenes.language.stacking import STACKINGS, stack_clause
from nesyctl.scenes.program import Program
from nesyctl.scenes.scene import Scene

CANONICAL_JOIN = ", then "  # verbalize's canonical join (the first of SEQUENCE_JOINS)


def instruction(scene: Scene, program: ArmProgram, seed: int = 0, style: str = "canonical") -> str:
    """An instruction for ``program`` over ``scene`` (board px), canonical or varied (module docstring)."""
    if style not in ("canonical", "varied"):
        raise ConfigError(f"unknown phrasing {style!r}; choose canonical or varied")
    if all(step.relation != STACK for step in program.steps):
        return verbalize(scene, Program.model_validate(program.model_dump()), seed=seed, style=style)[0]
    draw = Draw(random.Random(seed), "eval")
    clauses = []
    for index, step in enumerate(program.steps):
        if step.relation != STACK:
            clause = verbalize(scene, Program(steps=(Program.step_type.model_validate(step.model_dump()),)),
                               seed=seed + index, style=style)[0]
        elif style == "canonical":
            clause = STACKINGS.shared[0].format(obj=_full(scene, step.move), ref=_full(scene, step.target))
        else:
            clause = stack_clause(draw, scene, step.move, step.target)[0]
        clauses.append(clause.rstrip(".?"))
    text = clauses[0]
    for clause in clauses[1:]:
        join = CANONICAL_JOIN if style == "canonical" else draw.pick(vocab.SEQUENCE_JOINS)
        text += join + clause[0].lower() + clause[1:]
    return capitalize(text)


def _full(scene: Scene, object_id: str) -> str:
    item = scene.objects[scene.index(object_id)]
    return f"the {item.color} {item.shape}"
