"""Every category of scene instructions by name, grouped by what it teaches, and one ``generate`` for them all.

========================  ===============================================================================
group                     categories (module)
========================  ===============================================================================
``goals``                 the one-step families, ``sequence``, ``conjunction``, ``inverted``, ``noisy``
                          (:mod:`~nesyctl.scenes.language.generator`); ``correction``,
                          ``elliptical_correction`` (``corrections``); ``same_mover``, ``pronoun_sequence``
                          (``sequences``); ``inverted_clause``, ``inverted_viewpoint``, ``inverted_in_sequence``
                          (``inversions``); ``stack`` (``stacking``)
``references``            ``referring`` (generator), ``colour_one``, ``comparative_pick`` (``references``)
``guards``                ``guarded_direct``, ``guard_contrast``, ``guarded_inverted``, ``guarded_sequence``,
                          ``guarded_mover`` (``guards``)
``refusals``              ``none`` (generator: missing and ambiguous objects, negations, questions ...),
                          ``retraction``, ``goal_question``, ``hypothetical``, ``negated_request``,
                          ``dictated_answer``, ``several_movers``, ``too_many_steps`` (``refusals``)
``languagetable``         Language-Table's five reward modules' instructions, said in our own words in the
                          bank split and in theirs only in eval (``languagetable``)
========================  ===============================================================================

``generate(n, seed, split, categories)`` draws like :func:`nesyctl.scenes.language.generator.generate` (the
same splits, the same check that every item's description program grounds to its program), for any of them.
"""

from __future__ import annotations

from collections.abc import Iterable

from nesyctl.scenes.language import (
    corrections,
    guards,
    inversions,
    languagetable,
    references,
    refusals,
    sequences,
    stacking,
)
from nesyctl.scenes.language import generator as g

BUILDERS: dict[str, g.Builder] = {**g.BUILDERS, **corrections.BUILDERS, **sequences.BUILDERS,
                                  **inversions.BUILDERS, **stacking.BUILDERS, **references.BUILDERS,
                                  **guards.BUILDERS, **refusals.BUILDERS, **languagetable.BUILDERS}
GROUPS: dict[str, tuple[str, ...]] = {
    "goals": ("pair_cardinal", "pair_diagonal", "next_to", "away_from", "region", "shift", "sequence",
              "conjunction", "inverted", "noisy", *corrections.BUILDERS, *sequences.BUILDERS, *inversions.BUILDERS,
              *stacking.BUILDERS),
    "references": ("referring", *references.BUILDERS),
    "guards": tuple(guards.BUILDERS),
    "refusals": ("none", *refusals.BUILDERS),
    "languagetable": tuple(languagetable.BUILDERS),
}
CATEGORIES = tuple(BUILDERS)
# The held-out files in data/ (eval split, never trained on): file -> (items, seed, categories). A category added
# later gets a file of its own, so that the figures measured on these stay comparable.
HELD_OUT_SPLITS: dict[str, tuple[int, int, tuple[str, ...]]] = {
    "scene_goals_eval.jsonl": (300, 11, ("correction", "elliptical_correction", "same_mover", "pronoun_sequence",
                                         "inverted_clause", "inverted_viewpoint", "inverted_in_sequence", "stack")),
    "scene_references_eval.jsonl": (100, 12, ("colour_one", "comparative_pick")),
    "scene_guards_eval.jsonl": (250, 13, ("guarded_direct", "guard_contrast", "guarded_inverted", "guarded_sequence",
                                          "guarded_mover")),
    "scene_refusals_eval.jsonl": (280, 14, ("retraction", "goal_question", "hypothetical", "negated_request",
                                            "dictated_answer", "several_movers", "too_many_steps")),
    "scene_stacking_eval.jsonl": (120, 15, ("stack_in_sequence",)),
}


def generate(n: int, seed: int, split: str = "bank", categories: Iterable[str] | None = None) -> list[dict]:
    """``n`` scene instructions of ``categories`` (default: the generator's own), the same list for the same
    arguments; any category of :data:`BUILDERS` by name."""
    return g.generate(n, seed, split, categories, builders=BUILDERS)


def held_out_split(name: str) -> list[dict]:
    """The items of the held-out file ``name`` (:data:`HELD_OUT_SPLITS`), as data/ holds them."""
    n, seed, categories = HELD_OUT_SPLITS[name]
    return generate(n, seed, "eval", categories)


__all__ = ["BUILDERS", "CATEGORIES", "GROUPS", "HELD_OUT_SPLITS", "generate", "held_out_split"]
