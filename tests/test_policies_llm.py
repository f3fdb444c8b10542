"""LLM+DL and LLM-only in the closed loop with the real embedded model; replanning modes; the keyword baseline."""

import numpy as np
import pytest

from nesyctl import relations as rel
from nesyctl.env import make_env
from nesyctl.errors import ConfigError
from nesyctl.policies import LLMDLPolicy, LLMOnlyPolicy, make_policy
from nesyctl.rollout import run_episode

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def controller():
    from nesyctl.controller import load_controller

    return load_controller()


@pytest.fixture(scope="module")
def reasoner(smollm2_backend):
    from nesyctl.symbolic import RelationReasoner

    return RelationReasoner(smollm2_backend)


@pytest.mark.parametrize("relation", rel.RELATIONS)
def test_llm_dl_solves_the_canonical_instructions(controller, reasoner, relation):
    policy = LLMDLPolicy(controller, reasoner, "smollm2")
    env = make_env()
    for seed in range(3):
        record = run_episode(env, policy, seed=seed, options={"relation": relation})
        assert record.success and record.steps <= record.optimal_steps + 1
        assert record.relations == [relation] * record.steps
        assert record.llm_calls == record.steps and record.invalid_llm_outputs == 0
        assert len(record.decision_ms) == record.steps


@pytest.mark.parametrize(("replan", "calls"), [("every_step", None), ("once", 1), ("on_stall", 1)])
def test_replanning_modes_count_their_calls(controller, reasoner, replan, calls):
    policy = LLMDLPolicy(controller, reasoner, "smollm2", replan=replan)
    record = run_episode(make_env(), policy, seed=5, options={"relation": "below"})
    assert record.success and record.steps >= 2
    assert record.llm_calls == (record.steps if calls is None else calls)


def test_a_none_answer_holds_still_until_the_horizon(controller, reasoner):
    policy = LLMDLPolicy(controller, reasoner, "smollm2", replan="once")
    record = run_episode(make_env(horizon=4), policy, seed=0,
                         options={"relation": "above", "instruction": "Paint the blue object green"})
    assert not record.success and record.steps == 4
    assert record.relations == ["none"] * 4
    assert np.allclose(record.actions, 0.0)


def test_llm_only_moves_by_predicted_coordinates_in_the_unbounded_env(smollm2_backend):
    from nesyctl.symbolic import CoordinateReasoner

    policy = LLMOnlyPolicy(CoordinateReasoner(smollm2_backend), "smollm2")
    assert not policy.bounded
    record = run_episode(make_env(bounded=False, horizon=3), policy, seed=1, options={"relation": "left_of"})
    assert 1 <= record.steps <= 3 and record.llm_calls + record.repeated_queries >= record.steps
    assert len(record.decision_ms) == record.steps - record.repeated_queries
    assert all(max(abs(a[0]), abs(a[1])) <= rel.WORKSPACE_SIZE for a in record.actions)
    assert all(0 <= x <= rel.WORKSPACE_SIZE and 0 <= y <= rel.WORKSPACE_SIZE for x, y in record.trajectory)


def test_make_policy_builds_every_method_and_refuses_unknown_ones():
    assert make_policy("dl").name == "dl"
    assert make_policy("rule+dl").name == "rule+dl"
    with pytest.raises(ConfigError, match="unknown method"):
        make_policy("oracle")
    with pytest.raises(ConfigError, match="replan"):
        make_policy("llm+dl", replan="sometimes")


def test_rule_baseline_follows_its_keyword_parse():
    record = run_episode(make_env(), make_policy("rule+dl"), seed=2,
                         options={"relation": "below", "instruction": "put red under blue"})
    assert record.success and record.model == "keyword" and record.llm_calls == 0


def test_an_exact_repeated_query_is_answered_from_memory(smollm2_backend):
    from nesyctl.symbolic import CoordinateReasoner

    reasoner = CoordinateReasoner(smollm2_backend)
    state = [120.0, 300.0, 500.0, 300.0]
    first = reasoner.predict("Move the red object to the left of the blue object", state)
    again = reasoner.predict("Move the red object to the left of the blue object", state)
    moved = reasoner.predict("Move the red object to the left of the blue object", [121.0, 300.0, 500.0, 300.0])
    assert first.attempts >= 1 and again.attempts == 0 and moved.attempts >= 1
    assert again.target == first.target and again.raw == first.raw
