"""The paper's geometry, Eq. 3-4 and 29-30, checked on hand-worked states."""

import math

import pytest

from nesyctl import relations as rel

# red at (300, 500), blue at (420, 380)
STATE = rel.as_state((300.0, 500.0), (420.0, 380.0))


@pytest.mark.parametrize(
    ("relation", "distance", "satisfied"),
    [("right_of", 170.0, False), ("left_of", 0.0, True), ("above", 170.0, False), ("below", 0.0, True)],
)
def test_distance_and_predicate_agree_on_a_worked_state(relation, distance, satisfied):
    assert rel.distance_to_goal(STATE, relation) == pytest.approx(distance)
    assert rel.goal_satisfied(STATE, relation) is satisfied


def test_above_means_smaller_y_in_image_coordinates():
    blue = (400.0, 400.0)
    assert rel.goal_satisfied(rel.as_state((400.0, 350.0), blue), "above")
    assert not rel.goal_satisfied(rel.as_state((400.0, 351.0), blue), "above")
    assert rel.goal_satisfied(rel.as_state((400.0, 450.0), blue), "below")


def test_margin_boundary_is_inclusive():
    assert rel.goal_satisfied(rel.as_state((470.0, 0.0), (420.0, 0.0)), "right_of")
    assert not rel.goal_satisfied(rel.as_state((469.999, 0.0), (420.0, 0.0)), "right_of")


def test_normalized_distance_uses_epsilon():
    assert rel.normalized_distance(0.0, 0.0) == 0.0
    assert rel.normalized_distance(50.0, 100.0) == pytest.approx(0.5, rel=1e-6)


def test_feasibility_is_whether_the_goal_region_meets_the_workspace():
    assert rel.is_feasible(rel.as_state((0, 0), (750.0, 0)), "right_of")
    assert not rel.is_feasible(rel.as_state((0, 0), (750.5, 0)), "right_of")
    assert not rel.is_feasible(rel.as_state((0, 0), (0, 49.0)), "above")
    assert rel.is_feasible(rel.as_state((0, 0), (0, 49.0)), "below")


def test_optimal_steps_is_the_ceiling_of_distance_over_step_bound():
    assert rel.optimal_steps(STATE, "right_of", delta_max=100.0) == 2
    assert rel.optimal_steps(STATE, "left_of", delta_max=100.0) == 0
    exact = rel.as_state((270.0, 0.0), (420.0, 0.0))  # d = 200 exactly
    assert rel.optimal_steps(exact, "right_of", delta_max=100.0) == 2
    assert rel.optimal_steps(rel.as_state((0, 0), (790.0, 0)), "right_of", 100.0) is None
    assert rel.optimal_steps(rel.as_state((0, 0), (750.0, 0)), "right_of", 100.0) == math.ceil(800 / 100)


def test_unknown_relation_is_refused_with_the_valid_names():
    with pytest.raises(rel.UnknownRelationError, match="right_of, left_of, above, below"):
        rel.distance_to_goal(STATE, "near")
