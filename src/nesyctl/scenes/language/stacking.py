"""Stacking: one object placed on another. The program language says it with the relation ``on``.

===========  =================================================  ==========================================
category     example                                            program
===========  =================================================  ==========================================
``stack``    "Stack the red cube on the blue cube", "Put the     ``move red cube - on blue cube - end``; the
             star onto the moon"                                board cannot stack, so nothing moves there
``stack_in_  "Move the star to the top left, then stack the     two or three steps, a stack among them (the
sequence``   cube on it", "..., and finally put the moon on     arm world's sequences); "it" names the last
             the bar"                                           mover; nothing moves on the board
===========  =================================================  ==========================================

"on top of" without a stacking verb keeps meaning "above" (the far side of the board), as everywhere else.
"""

from __future__ import annotations

from nesyctl.language.sampling import Draw
from nesyctl.language.vocabulary import _pool
from nesyctl.scenes import constants as c
from nesyctl.scenes.language import generator as g
from nesyctl.scenes.language import vocabulary as vocab
from nesyctl.scenes.language.referring import refer
from nesyctl.scenes.language.sequences import append_clause
from nesyctl.scenes.parse import ParsedProgram, ParsedStep
from nesyctl.scenes.program import STACK
from nesyctl.scenes.scene import Scene

STACKINGS = _pool(
    "Stack {obj} on {ref}|Stack {obj} on top of {ref}|Put {obj} on {ref}|Place {obj} onto {ref}|"
    "Set {obj} down on {ref}|Pile {obj} on top of {ref}|Balance {obj} on {ref}|Put {obj} onto {ref}|"
    "Stack {obj} onto {ref}|Pick up {obj} and stack it on {ref}|Can you stack {obj} on {ref}?|"
    "Lift {obj} onto {ref}|Rest {obj} on {ref}",
    "Perch {obj} on {ref}|Drop {obj} on top of {ref} so it stacks|Sit {obj} on {ref}")


def stack(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    task = g.draw_task(draw, "next_to")
    scene, step = task.scene, task.program.steps[0]
    text, parsed = stack_clause(draw, scene, step.move, step.target)
    return g.BuiltItem(text, ParsedProgram((parsed,)), None, "unsupported"), scene


def stack_clause(draw: Draw, scene: Scene, mover_id: str, target_id: str,
                 previous: tuple[str, ParsedStep] | None = None) -> tuple[str, ParsedStep]:
    """A stacking clause ("Stack the red cube on the blue star") and its parsed step; its target is "it" when it
    is the step before's mover (``previous``: that mover's id and parsed step)."""
    obj, mover = refer(draw, scene, scene.index(mover_id), tuple(g.PLAIN_FORMS), g.PLAIN_FORMS)
    if previous is not None and target_id == previous[0]:
        ref, target = "it", previous[1].move
    else:
        ref, target = refer(draw, scene, scene.index(target_id), ("full", "color", "shape"))
    return draw.pick(STACKINGS).format(obj=obj, ref=ref), ParsedStep(mover, STACK, target)


def stack_in_sequence(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    """Two or three steps of a sequence with one or two of them stacks, often the last: every clause is a step."""
    task = g.draw_task(draw, "sequence")
    scene, steps = task.scene, list(task.program.steps[: c.MAX_PROGRAM_STEPS])
    ids = list(scene.ids)
    movers = [step.move for step in steps]
    if len(steps) < c.MAX_PROGRAM_STEPS and draw.chance(0.5):  # a third step, a stack of another piece
        movers.append(draw.rng.choice([i for i in ids if i != movers[-1]]))
    last = len(movers) - 1
    stacked = {last} | ({draw.rng.randrange(last)} if draw.chance(0.3) else set())
    stacks: dict[int, str] = {}  # step index -> the object its mover is stacked on
    for index in sorted(stacked):
        if index and movers[index - 1] != movers[index] and draw.chance(0.4):  # "then stack the cube on it"
            stacks[index] = movers[index - 1]
        else:
            stacks[index] = draw.rng.choice([i for i in ids if i != movers[index]])
    for index in [i for i in stacks if i != last]:  # a stacked pair stays put: no later step moves either piece
        if {stacks[index], movers[index]} & set(movers[index + 1:]):
            del stacks[index]
    text, parsed = "", []
    for index, mover in enumerate(movers):
        previous = (movers[index - 1], parsed[-1]) if index else None
        if index in stacks:
            clause, step_parse = stack_clause(draw, scene, mover, stacks[index], previous)
        else:
            clause, step_parse = g.step_clause(draw, scene, steps[index], g.PLAIN_FORMS)
        text = append_clause(draw, text, clause, index, len(movers), vocab.SEQUENCE_JOINS)
        parsed.append(step_parse)
    return g.BuiltItem(text[0].upper() + text[1:], ParsedProgram(tuple(parsed)), None, "unsupported"), scene


BUILDERS = {"stack": stack, "stack_in_sequence": stack_in_sequence}
