"""Goals of several steps whose later steps name an earlier mover by a pronoun: every clause is a step.

=====================  =====================================================================  ===================
category               example                                                                program
=====================  =====================================================================  ===================
``same_mover``         "Move the star below the moon, then slide it a bit to the left"        two steps, one mover
``pronoun_sequence``   "Take the star to the top left, then put the cube under it, and        three steps; "that
                       finally nudge that one to the right"                                   one" is the cube
=====================  =====================================================================  ===================

"it", "that one", "the same piece" name the last mover, as the mover of a later step or as its reference. The
generator's own ``sequence`` category has steps with different movers ("then put the star under it").
"""

from __future__ import annotations

from nesyctl.language.sampling import Draw
from nesyctl.language.vocabulary import _pool
from nesyctl.scenes import constants as c
from nesyctl.scenes.language import generator as g
from nesyctl.scenes.language import vocabulary as vocab
from nesyctl.scenes.parse import ParsedProgram
from nesyctl.scenes.program import IN_REGION, OBJECT_RELATIONS, REGIONS, SHIFTS, Program, Step
from nesyctl.scenes.scene import Scene

SAME_MOVER_FAMILIES = ("pair", "pair", "region", "next_to", "away_from")
PRONOUNS = _pool("it|it|it|that one|the same piece|the same one|that piece|it again", "that same piece|the one you "
                                                                                    "just moved")
JOINS = _pool(", then |, and then | and then |. Then |. After that, |; then |, after that |. Next, |; next, |"
              ", after which |. Once that's done, |, and once that's done, |. Once it's there, |, and after that ",
              ". When that's done, |, and afterwards ")
LAST_JOINS = _pool(", and finally |. Finally, |, then |; last, |, and then |. After that, |; finally, ",
                   ", and lastly |. To finish, ")


def append_clause(draw: Draw, text: str, clause: str, index: int, count: int, joins=JOINS) -> str:
    """``text`` with clause ``index`` of ``count`` joined on: the first as it is, a last one of three by
    :data:`LAST_JOINS`, any other by ``joins`` (the clause's final ``.?`` dropped, its first letter lowered)."""
    clause = clause.rstrip(".?")
    if index:
        clause = draw.pick(LAST_JOINS if index == count - 1 and index > 1 else joins) + clause[0].lower() + clause[1:]
    return text + clause


def _second_step(draw: Draw, step: Step) -> Step:
    """A shift or a region for the same mover, different from where its first step put it."""
    if step.relation == IN_REGION or draw.chance(0.7):
        return Step(move=step.move, relation=draw.rng.choice(list(SHIFTS)))
    return Step(move=step.move, relation=IN_REGION,
                target=draw.rng.choice([r for r in REGIONS if r != step.target]))


def same_mover(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    """A step, then a shift (or a region) of the same object, named "it": "..., then slide it a bit left"."""
    task = g.draw_task(draw, draw.rng.choice(SAME_MOVER_FAMILIES))
    scene, step = task.scene, task.program.steps[0]
    second = _second_step(draw, step)
    first_text, first = g.step_clause(draw, scene, step, g.PLAIN_FORMS)
    second_text, second_parse = g.step_clause(draw, scene, second, g.PLAIN_FORMS, mover_words=("it", first.move))
    text = first_text.rstrip(".?") + draw.pick(vocab.SEQUENCE_JOINS) + second_text[0].lower() + second_text[1:]
    return g.BuiltItem(text, ParsedProgram((first, second_parse)), Program(steps=(step, second))), scene


def pronoun_sequence(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    """Two or three steps; each later one moves the last mover again or is placed relative to it, which the
    words name by a pronoun. The program keeps every clause, in order."""
    task = g.draw_task(draw, "sequence")
    scene, steps = task.scene, list(task.program.steps[:2])
    if steps[1].target != steps[0].move:  # the second step placed relative to the first mover ("under it")
        steps[1] = Step(move=steps[1].move, relation=draw.rng.choice(OBJECT_RELATIONS), target=steps[0].move)
    if draw.chance(0.5):  # "..., and finally nudge that one to the right"
        steps.append(_second_step(draw, steps[-1]))
    elif draw.chance(0.5):  # the first mover moves again before the second step is placed next to it
        steps.insert(1, _second_step(draw, steps[0]))
    steps = steps[: c.MAX_PROGRAM_STEPS]
    text, parsed = "", []
    for index, step in enumerate(steps):
        mover_words = target_words = None
        if index and step.move == steps[index - 1].move:
            mover_words = (draw.pick(PRONOUNS), parsed[-1].move)
        elif index and step.target == steps[index - 1].move:
            target_words = ("it", parsed[-1].move)
        clause, step_parse = g.step_clause(draw, scene, step, g.PLAIN_FORMS, mover_words=mover_words,
                                           target_words=target_words)
        text = append_clause(draw, text, clause, index, len(steps))
        parsed.append(step_parse)
    return g.BuiltItem(text, ParsedProgram(tuple(parsed)), Program(steps=tuple(steps))), scene


BUILDERS = {"same_mover": same_mover, "pronoun_sequence": pronoun_sequence}
