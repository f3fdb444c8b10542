"""The sweep definition: paired seeds, DL once, validation, and the instructions each episode gets."""

from __future__ import annotations

import pytest

from nesyctl.errors import ConfigError
from nesyctl.experiments.grid import NO_MODEL, SweepConfig, episodes, instruction_source
from nesyctl.relations import CANONICAL_INSTRUCTIONS, RELATIONS

CONFIG = SweepConfig(models=("smollm2",), methods=("dl", "llm+dl"), relations=("above", "below"), episodes=3)


def test_grid_shares_seeds_across_methods_and_runs_dl_once():
    specs = episodes(CONFIG)
    assert len(specs) == 2 * 2 * 3  # (dl, -) and (llm+dl, smollm2) x 2 relations x 3 episodes
    assert {s.model for s in specs if s.method == "dl"} == {NO_MODEL}
    seeds = {(s.method, s.relation, s.index): s.seed for s in specs}
    assert all(seeds[("dl", r, i)] == seeds[("llm+dl", r, i)] for r in ("above", "below") for i in range(3))
    assert len({s.key for s in specs}) == len(specs)


def test_grid_rejects_unknown_names_with_the_choices():
    with pytest.raises(ConfigError, match="unknown method llm-only; choose from dl, llm"):
        SweepConfig(methods=("llm-only",))
    with pytest.raises(ConfigError, match="unknown relation"):
        SweepConfig(relations=("near",))


def test_a_sweep_without_llm_methods_keeps_no_models():
    assert SweepConfig(methods=("dl", "rule+dl"), models=("smollm2",)).models == ()
    with pytest.raises(ConfigError, match="need at least one model"):
        SweepConfig(methods=("llm",), models=())


def test_canonical_phrasing_is_the_papers_sentence():
    source = instruction_source(CONFIG)
    assert source("above", 2) == CANONICAL_INSTRUCTIONS["above"]


def test_varied_phrasing_is_deterministic_and_differs_per_episode():
    config = SweepConfig(phrasing="varied", episodes=6)
    first, second = instruction_source(config), instruction_source(config)
    for relation in RELATIONS:
        texts = [first(relation, index) for index in range(config.episodes)]
        assert texts == [second(relation, index) for index in range(config.episodes)]
        assert len(set(texts)) > 1
    paired = SweepConfig(phrasing="varied", methods=("dl", "llm+dl"), models=("smollm2",), episodes=2)
    specs = episodes(paired)
    by_key = {(s.method, s.relation, s.index): s.instruction for s in specs}
    assert all(by_key[("dl", r, i)] == by_key[("llm+dl", r, i)] for r in RELATIONS for i in range(2))
