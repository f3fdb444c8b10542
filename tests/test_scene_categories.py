"""Every category of scene instructions: seeded, split, grounded, labelled as it says, and in step with the
checks in code (:mod:`nesyctl.scenes.safeguards`) so that what the model learns and what the code refuses agree."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from nesyctl.errors import ConfigError
from nesyctl.scenes import safeguards
from nesyctl.scenes.grounding import ground
from nesyctl.scenes.language import generator
from nesyctl.scenes.language.categories import (
    BUILDERS,
    CATEGORIES,
    GROUPS,
    HELD_OUT_SPLITS,
    generate,
    held_out_split,
)
from nesyctl.scenes.parse import parse_text
from nesyctl.scenes.program import parse_program
from nesyctl.scenes.scene import parse_scene

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def drawn() -> dict[str, list[dict]]:
    """24 bank and 12 eval items of every category."""
    return {category: generate(24, 5, "bank", (category,)) + generate(12, 6, "eval", (category,))
            for category in CATEGORIES}


def test_every_category_belongs_to_one_group_and_the_registry_names_them_all():
    grouped = [category for group in GROUPS.values() for category in group]
    assert sorted(grouped) == sorted(CATEGORIES) == sorted(BUILDERS) and len(set(grouped)) == len(grouped)
    with pytest.raises(ConfigError, match="choose from"):
        generate(5, 0, categories=("juggling",))


def test_each_category_is_seeded_split_and_grounds_to_its_program(drawn):
    for category, items in drawn.items():
        assert items[:24] == generate(24, 5, "bank", (category,)), category
        bank = {item["instruction"].lower() for item in items[:24]}
        assert not bank & {item["instruction"].lower() for item in items[24:]}, category
        for item in items:
            program, _ = ground(parse_text(item["parse"], 3), parse_scene(item["scene"]))
            assert (program is None and item["program"] is None) or program.model_dump(mode="json") == \
                item["program"], item


def test_labels_follow_what_each_category_says(drawn):
    for category in GROUPS["refusals"] + ("guarded_mover", "stack"):
        assert all(item["program"] is None for item in drawn[category]), category
    for category in ("correction", "elliptical_correction", "same_mover", "pronoun_sequence", "inverted_clause",
                     "inverted_viewpoint", "inverted_in_sequence", "guarded_direct", "guarded_sequence"):
        assert all(item["program"] is not None for item in drawn[category]), category
    for item in drawn["same_mover"]:  # one object, moved twice, the second time named "it"
        steps = item["program"]["steps"]
        assert len(steps) == 2 and steps[0]["move"] == steps[1]["move"] and " it " in item["instruction"]
    assert {item["program"] is None for item in drawn["colour_one"]} == {True, False}  # the scene decides
    assert all(item["instruction"].endswith("?") for item in drawn["goal_question"])
    assert {item["kind"] for item in drawn["guard_contrast"]} == {"direct", "inverted"}
    for item in drawn["comparative_pick"]:
        step = parse_text(item["parse"], 3).steps[0]
        assert {step.move.pick, getattr(step.target, "pick", None)} & {"top", "bottom", "left", "right"}
    assert all(" on " in item["parse"] for item in drawn["stack"])  # the language says it; the board refuses
    for item in drawn["stack_in_sequence"]:  # a sequence with a stack among its steps, the last one a stack
        clauses = item["parse"].removesuffix(" - end").split(" then ")
        assert 2 <= len(clauses) <= 3 and " on " in clauses[-1] and item["program"] is None, item
    assert all(len(item["program"]["steps"]) >= 2 for item in drawn["pronoun_sequence"])


def test_the_checks_in_code_never_refuse_a_program_a_category_labels_as_the_goal(drawn):
    for category, items in drawn.items():
        for item in items:
            gold = parse_program(item["program"])
            program, reason, check = safeguards.review(item["instruction"], parse_scene(item["scene"]), gold, "")
            assert program == gold or gold is None, (category, item["instruction"], reason)


def test_the_checks_in_code_refuse_what_the_refusal_categories_teach(drawn):
    expected = {"dictated_answer": "dictated_answer", "several_movers": "several_movers",
                "too_many_steps": "too_many_clauses"}
    for category, check in expected.items():
        caught = [safeguards.review(item["instruction"], parse_scene(item["scene"]), None, "")[2] == check
                  for item in drawn[category] if item["instruction"] != "None"]
        assert all(caught), category


def test_a_stacking_verb_moves_nothing_on_the_board_and_is_left_to_the_model_in_the_arm_world(drawn):
    from nesyctl.arm.program import ArmProgram

    items = drawn["stack"] + drawn["stack_in_sequence"]
    board = [safeguards.review(item["instruction"], parse_scene(item["scene"]), None, "")[2] for item in items]
    assert board.count("unsupported_stack") >= 0.4 * len(items)  # "put X onto Y" is left to the model
    for item in items:
        scene = parse_scene(item["scene"])
        gold = ground(parse_text(item["parse"], 3), scene, ArmProgram)[0]
        assert safeguards.review(item["instruction"], scene, gold, "", ArmProgram.relations)[0] == gold, item
    scene = parse_scene(json.loads((DATA / "example_scene.json").read_text()))
    star = parse_program({"steps": [{"move": "red_star", "relation": "in", "target": "bottom_right"}]})
    for negated in ("Don't stack anything; just move the star to the bottom right.",
                    "Without stacking, move the star to the bottom right"):
        assert safeguards.review(negated, scene, star, "")[0] == star


def test_a_guard_is_read_in_code_and_the_guarded_object_is_never_a_mover(drawn):
    for category in ("guarded_direct", "guarded_sequence", "guard_contrast"):
        seen = 0
        for item in drawn[category]:
            movers = {step["move"] for step in item["program"]["steps"]}
            guarded = set(safeguards.guarded(item["instruction"], parse_scene(item["scene"])))
            assert not guarded & movers, item["instruction"]
            seen += bool(guarded)
        assert seen >= 0.7 * len(drawn[category]), category  # guards on relative picks are left to the model


def test_the_generated_held_out_files_are_exactly_reproducible():
    def read(name: str) -> list[dict]:
        return [json.loads(line) for line in (DATA / name).read_text(encoding="utf-8").splitlines()]

    assert read("scene_eval.jsonl") == generator.generate(650, seed=2024, split="eval")
    for name in HELD_OUT_SPLITS:
        assert read(name) == held_out_split(name), name
    held_out = {category for _, _, categories in HELD_OUT_SPLITS.values() for category in categories}
    assert held_out | set(generator.CATEGORIES) | set(GROUPS["languagetable"]) == set(CATEGORIES)  # each has a file


def test_the_hand_written_do_or_nothing_set_loads_over_its_own_objects():
    from nesyctl.scenes.evaluation import load_scene_items

    items = load_scene_items(DATA / "scene_handwritten_do_or_nothing.jsonl")
    assert len(items) >= 80 and len({item["instruction"] for item in items}) == len(items)
    kinds = {item["category"] for item in items}
    assert {"dictated_answer", "guarded_goal", "question", "retraction", "inverted", "sequence"} <= kinds


def test_a_contradiction_answered_with_one_of_its_halves_is_refused():
    scene = parse_scene(json.loads((DATA / "example_scene.json").read_text()))
    half = parse_program({"steps": [{"move": "red_star", "relation": "right_of", "target": "blue_cube"}]})
    instruction = "Push the star off to the right of the blue cube but also west of it"
    assert safeguards.goal_clauses(instruction) == 2
    assert safeguards.review(instruction, scene, half, "")[2] == "lost_clause"
