"""A hardening round for the program adapter: the shapes hand-written scene instructions broke it on.

Asked for by name (:data:`HARDENING_CATEGORIES`, through :func:`generate`), so the generator's own categories,
its bank and ``data/scene_eval.jsonl`` stay as they are:

====================  ==============================================================  =========================
category              example                                                         program
====================  ==============================================================  =========================
``retraction``        "Put the red cube in the center. Actually, forget it"           ``none``
``correction``        "Put the red cube left of the moon, no wait, to the right of it"  the corrected step
``guarded_inverted``  "Without touching the cube, make the cube end up right of ..."  the other object moves
``same_mover``        "Move the star below the moon, then slide it a bit to the left"  two steps, one mover
``colour_one``        "Put the blue one at the top" (two blue objects / one)          ``none`` / the step
====================  ==============================================================  =========================
"""

from __future__ import annotations

from nesyctl.language.sampling import Draw
from nesyctl.language.vocabulary import _pool
from nesyctl.scenes.language import generator as g  # its clause builders: draw_task, step_clause, single_step ...
from nesyctl.scenes.language import vocabulary as vocab
from nesyctl.scenes.language.referring import noun, options
from nesyctl.scenes.parse import ANY, NONE_PROGRAM, Description, ParsedProgram, ParsedStep
from nesyctl.scenes.program import IN_REGION, REGIONS, SHIFTS, SIDES, Program, Step
from nesyctl.scenes.scene import COLORS, Scene

HARDENING_CATEGORIES = ("retraction", "correction", "guarded_inverted", "same_mover", "colour_one")

RETRACTIONS = _pool(
    "{goal}. Actually, forget it, leave everything where it is|{goal} -- no, wait, don't move anything|"
    "{goal}. On second thought, never mind|{goal}... actually, cancel that|{goal}. Scratch that, keep things as "
    "they are|{goal}; no, leave it be|{goal}. Hmm, no, don't do that|{goal}. Forget I said that|"
    "{goal}. Actually, leave it where it is|{goal} - no, cancel, nothing should move",
    "{goal}. Wait, undo that request, do nothing|{goal}. Never mind, let's not move anything after all")
FIXES = _pool(", no wait, |, sorry, I meant |. No - |, actually |. Correction: |, I mean |, no, rather |"
              ". Sorry, ", ", whoops, make that |. Oops, rather ")
GUARDED_INVERTED = _pool(
    "Without touching {ref_short}, make {ref_obj} end up {inverse}|"
    "{ref_obj} should be {inverse}, but move {obj_short}, not {ref_short}|"
    "Make it so {ref_obj} is {inverse}, but move only {obj_short}|"
    "Leave {ref_obj} where it is and move {obj} so that {ref_short} ends up {inverse_it}|"
    "Keep {ref_obj} still; {ref_short} has to end up {inverse}, so move {obj_short}|"
    "{ref_obj} stays put. Move {obj} until {ref_short} is {inverse_it}|"
    "With {ref_obj} fixed in place, move {obj} so {ref_short} is {inverse_it}|"
    "Don't move {ref_obj}; instead move {obj} so that {ref_short} ends up {inverse_it}|"
    "I want {ref_obj} {inverse}. Move {obj_short}, leave {ref_short} alone",
    "Hold {ref_obj} steady and shift {obj} so that {ref_short} lands {inverse_it}|"
    "{ref_obj} must not move, yet it should end up {inverse}; move {obj_short}")
SAME_MOVER_FAMILIES = ("pair", "pair", "region", "next_to", "away_from")


def retraction(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    built, scene = g.single_step(draw, draw.rng.choice(g.ONE_STEP_FAMILIES))
    text = draw.pick(RETRACTIONS).format(goal=built.text.rstrip(".?"))
    return g.BuiltItem(text, NONE_PROGRAM, None, "retraction"), scene


def correction(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    """A step said with one relation, then corrected to another (the target now "it"): the second counts."""
    task = g.draw_task(draw, "pair")
    scene, step = task.scene, task.program.steps[0]
    first = Step(move=step.move, relation=draw.rng.choice([r for r in SIDES if r != step.relation]),
                 target=step.target)
    text, parsed = g.step_clause(draw, scene, first, g.PLAIN_FORMS)
    text = text.rstrip(".?") + draw.pick(FIXES) + g.where_phrase(draw, step, "it")
    return g.BuiltItem(text, ParsedProgram((ParsedStep(parsed.move, step.relation, parsed.target),)),
                       task.program), scene


def guarded_inverted(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    return g.inverted_reference(draw, GUARDED_INVERTED)


def same_mover(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    """A step, then a shift (or a region) of the same object, named "it": "..., then slide it a bit left"."""
    task = g.draw_task(draw, draw.rng.choice(SAME_MOVER_FAMILIES))
    scene, step = task.scene, task.program.steps[0]
    if step.relation == IN_REGION or draw.chance(0.7):
        second = Step(move=step.move, relation=draw.rng.choice(list(SHIFTS)))
    else:
        second = Step(move=step.move, relation=IN_REGION, target=draw.rng.choice(list(REGIONS)))
    first_text, first = g.step_clause(draw, scene, step, g.PLAIN_FORMS)
    second_text, second_parse = g.step_clause(draw, scene, second, g.PLAIN_FORMS, mover_words=("it", first.move))
    text = first_text.rstrip(".?") + draw.pick(vocab.SEQUENCE_JOINS) + second_text[0].lower() + second_text[1:]
    return g.BuiltItem(text, ParsedProgram((first, second_parse)), Program(steps=(step, second))), scene


def colour_one(draw: Draw) -> tuple[g.BuiltItem, Scene]:
    """The mover named by its colour and a generic noun: ``none`` when two objects share the colour."""
    ambiguous = draw.chance(0.5)
    for _ in range(50):
        task = g.draw_task(draw, draw.rng.choice(("pair", "next_to", "region", "shift", "away_from")))
        scene, step = task.scene, task.program.steps[0]
        colours = [o.color for o in scene.objects]
        shared = [c for c in COLORS if colours.count(c) >= 2]
        unique = "color" in options(scene, scene.index(step.move))
        if (shared if ambiguous else unique):
            break
    else:  # pragma: no cover - scenes of 2-8 objects in four colours have both
        raise RuntimeError("no scene for a colour-only reference")
    colour = draw.rng.choice(shared) if ambiguous else scene.objects[scene.index(step.move)].color
    words = f"the {colour} {noun(draw, ANY)}"
    text, parsed = g.step_clause(draw, scene, step, g.PLAIN_FORMS, mover_words=(words, Description(colour, ANY)))
    return g.BuiltItem(text, ParsedProgram((parsed,)), None if ambiguous else task.program,
                       "ambiguous" if ambiguous else ""), scene


BUILDERS = {"retraction": retraction, "correction": correction, "guarded_inverted": guarded_inverted,
            "same_mover": same_mover, "colour_one": colour_one}


def generate(n: int, seed: int, split: str = "bank", categories: tuple[str, ...] | None = None) -> list[dict]:
    """``n`` items of the hardening round (all its categories, or ``categories``), checked like the generator's."""
    return g.generate(n, seed, split, categories or HARDENING_CATEGORIES, builders=BUILDERS)


__all__ = ["BUILDERS", "HARDENING_CATEGORIES", "generate"]
