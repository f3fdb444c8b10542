"""The keyword baseline: direct phrasings, the inversion rule, none cues, typos and contrasts."""

from __future__ import annotations

import pytest

from nesyctl.language import KeywordRelationParser
from nesyctl.relations import CANONICAL_INSTRUCTIONS

CASES = [
    ("Push the red cube to the top side of the blue cube", "above"),
    ("Slide the red disc underneath the blue disc", "below"),
    ("Red token: go west of the blue token", "left_of"),
    ("Park the red dot on the blue dot's right-hand side", "right_of"),
    ("Lift the red star higher than the blue star", "above"),
    # inversion: blue is the subject
    ("Reposition the red bead such that the blue bead is beneath it", "above"),
    ("After you move red, blue should be to the right of red", "left_of"),
    ("Move the red chip so that it has the blue chip on its left", "right_of"),
    ("Shift red until blue sits on red's left", "right_of"),
    # several clauses: the goal, not the negated or the current relation
    ("Leave the blue ring where it is; the red ring should go below it", "below"),
    ("Red is currently above blue; move it to the left of blue instead", "left_of"),
    ("Put the red ball under the blue ball, not over it", "below"),
    # noise
    ("plz move teh red obect to the lfet of the blue one", "left_of"),
    ("RED -> RIGHT OF BLUE", "right_of"),
    # none
    ("Paint the red block green", "none"),
    ("Move the red object next to the blue object", "none"),
    ("Put the red dot up and to the left of the blue dot", "none"),
    ("Is red to the left of blue?", "none"),
    ("Push the green cube to the left of the yellow cube", "none"),
    ("Good morning", "none"),
]


@pytest.mark.parametrize(("instruction", "expected"), CASES)
def test_keyword_parser_cases(instruction, expected):
    assert KeywordRelationParser().parse(instruction) == expected


def test_paper_sentences():
    parser = KeywordRelationParser()
    assert {relation: parser(text) for relation, text in CANONICAL_INSTRUCTIONS.items()} == {
        relation: relation for relation in CANONICAL_INSTRUCTIONS}
