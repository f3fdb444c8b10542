"""Fault injection on real embedded models: the injected rate, each fault kind, and what the LLM policies do
on invalid output (hold still, retry, keep the last valid decision)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nesyctl import relations as rel
from nesyctl.env import make_env
from nesyctl.errors import BackendTimeoutError, BackendUnavailableError, ConfigError
from nesyctl.llm import Request
from nesyctl.llm.faults import FAULT_KINDS, TRUNCATED_REPLY, FaultConfig, FaultyBackend
from nesyctl.policies import LLMDLPolicy, LLMOnlyPolicy

pytestmark = pytest.mark.slow

STATE = np.array([200.0, 400.0, 400.0, 400.0])
INSTRUCTION = rel.CANONICAL_INSTRUCTIONS["right_of"]


@pytest.fixture(scope="module")
def nesy_backend():
    from nesyctl.llm import get_backend

    return get_backend("gemma3-270m-nesy")


@pytest.fixture(scope="module")
def controller():
    from nesyctl.controller import load_controller

    return load_controller()


def _scoring_request() -> Request:
    return Request(prompt='Instruction: "move red right of blue"\nState: 200 400 400 400\n{"relation": "',
                   choices=rel.LABELS)


def test_faults_are_injected_at_the_asked_rate_reproducibly(nesy_backend):
    faulty = FaultyBackend(nesy_backend, FaultConfig(rate=0.3, kinds=("invalid_json",), seed=1))
    calls = 400
    texts = [faulty.execute(_scoring_request()).text for _ in range(calls)]
    injected = sum(text == TRUNCATED_REPLY for text in texts)
    assert injected == faulty.counts["invalid_json"]
    assert abs(injected / calls - 0.3) < 0.1  # 4.4 standard errors
    faulty.reseed(7)
    first = [faulty.execute(_scoring_request()).text == TRUNCATED_REPLY for _ in range(30)]
    faulty.reseed(7)
    assert [faulty.execute(_scoring_request()).text == TRUNCATED_REPLY for _ in range(30)] == first
    assert FaultyBackend(nesy_backend, FaultConfig(rate=0.0)).execute(_scoring_request()).best_choice == \
        nesy_backend.execute(_scoring_request()).best_choice


def test_each_fault_kind(nesy_backend, smollm2_backend):
    truth = nesy_backend.execute(_scoring_request()).best_choice
    always = {kind: FaultyBackend(nesy_backend, FaultConfig(rate=1.0, kinds=(kind,))) for kind in FAULT_KINDS}
    invalid = always["invalid_json"].execute(_scoring_request())
    assert invalid.choice_logprobs is None and invalid.text == TRUNCATED_REPLY
    with pytest.raises(BackendTimeoutError, match="no answer within its timeout") as raised:
        always["timeout"].execute(_scoring_request())
    assert isinstance(raised.value, BackendUnavailableError)
    wrong = always["wrong_relation"].execute(_scoring_request())
    assert wrong.best_choice in rel.RELATIONS and wrong.best_choice != truth
    # generated answers: relation JSON gets another label; LLM-only coordinates are mirrored
    from nesyctl.symbolic import CoordinateReasoner, RelationReasoner

    plain = RelationReasoner(smollm2_backend, use_scoring=False).decide(INSTRUCTION, STATE)
    lied = RelationReasoner(FaultyBackend(smollm2_backend, FaultConfig(rate=1.0, kinds=("wrong_relation",))),
                            use_scoring=False).decide(INSTRUCTION, STATE)
    assert plain.valid and lied.valid and lied.relation != plain.relation
    assert json.loads(lied.raw)["relation"] == lied.relation
    target = CoordinateReasoner(smollm2_backend).predict(INSTRUCTION, STATE).target
    mirrored = CoordinateReasoner(FaultyBackend(smollm2_backend, FaultConfig(
        rate=1.0, kinds=("wrong_relation",)))).predict(INSTRUCTION, STATE).target
    assert mirrored == (rel.WORKSPACE_SIZE - target[0], rel.WORKSPACE_SIZE - target[1])


def test_bad_fault_settings_are_config_errors(nesy_backend):
    with pytest.raises(ConfigError, match="probability"):
        FaultConfig(rate=1.5)
    with pytest.raises(ConfigError, match="unknown fault kind"):
        FaultConfig(rate=0.1, kinds=("gremlins",))


def _llm_dl(backend, controller, **options) -> tuple[LLMDLPolicy, dict]:
    from nesyctl.symbolic import RelationReasoner

    policy = LLMDLPolicy(controller, RelationReasoner(backend), "gemma3-270m-nesy", **options)
    env = make_env()
    observation, info = env.reset(seed=0, options={"relation": "right_of"})
    policy.reset(info)
    return policy, {"observation": observation}


@pytest.mark.parametrize("kind", ["invalid_json", "timeout"])
def test_hold_keep_last_and_retry_on_invalid_output(nesy_backend, controller, kind):
    outcomes = {}
    for behaviour, options in {"hold": {}, "keep_last": {"on_invalid": "keep_last"},
                               "retry": {"retries": 2}}.items():
        faulty = FaultyBackend(nesy_backend, FaultConfig(rate=0.0))
        policy, episode = _llm_dl(faulty, controller, **options)
        first = policy.act(episode["observation"])  # a valid decision: right_of
        faulty.config = FaultConfig(rate=1.0, kinds=(kind,))  # from now on every call fails
        second = policy.act(episode["observation"])
        outcomes[behaviour] = (first, second, policy.stats)
    first, second, stats = outcomes["hold"]
    assert first[0] > 0 and np.all(second == 0.0) and stats.relations == ["right_of", "none"]
    first, second, stats = outcomes["keep_last"]
    np.testing.assert_allclose(second, first)  # the last valid decision keeps the marker moving
    assert stats.relations == ["right_of", "right_of"] and stats.invalid_llm_outputs >= 1
    _, second, stats = outcomes["retry"]
    calls_per_ask = 2 if kind == "invalid_json" else 1  # the reasoner retries junk once; a timeout escapes
    assert np.all(second == 0.0) and stats.llm_calls == 1 + 3 * calls_per_ask


def test_retry_recovers_from_transient_faults_in_the_closed_loop(nesy_backend, controller):
    from nesyctl.rollout import run_episode
    from nesyctl.symbolic import RelationReasoner

    results = {}
    for behaviour, options in {"hold": {}, "retry": {"retries": 2}, "keep_last": {"on_invalid": "keep_last"}}.items():
        faulty = FaultyBackend(nesy_backend, FaultConfig(rate=0.5, kinds=("timeout",)))
        policy = LLMDLPolicy(controller, RelationReasoner(faulty), "gemma3-270m-nesy", **options)
        steps = []
        for seed in range(8):
            faulty.reseed(seed)
            record = run_episode(make_env(), policy, seed=seed, options={"relation": rel.RELATIONS[seed % 4]})
            assert record.success
            steps.append(record.steps)
        results[behaviour] = np.mean(steps)
    assert results["retry"] < results["hold"] and results["keep_last"] < results["hold"]


def test_llm_only_keeps_moving_towards_its_last_valid_target(smollm2_backend):
    from nesyctl.symbolic import CoordinateReasoner

    for behaviour, expect_move in (("hold", False), ("keep_last", True)):
        faulty = FaultyBackend(smollm2_backend, FaultConfig(rate=0.0))
        policy = LLMOnlyPolicy(CoordinateReasoner(faulty), "smollm2", on_invalid=behaviour)
        env = make_env(bounded=False)
        observation, info = env.reset(seed=0, options={"relation": "right_of"})
        policy.reset(info)
        first = policy.act(observation)
        faulty.config = FaultConfig(rate=1.0, kinds=("timeout",))
        moved = np.array([5.0, 0.0, 0.0, 0.0])  # a new state, so the reasoner's memory cannot answer it
        second = policy.act(observation + moved)
        assert np.any(first != 0.0)
        assert np.any(second != 0.0) == expect_move
