"""Control policies: DL-only, LLM-only, LLM+DL and the keyword baseline, built by name with `make_policy`."""

from __future__ import annotations

from functools import lru_cache

from nesyctl.errors import ConfigError
from nesyctl.policies.base import Policy, PolicyStats
from nesyctl.policies.dl import DLPolicy
from nesyctl.policies.llm_dl import REPLAN_MODES, LLMDLPolicy
from nesyctl.policies.llm_only import LLMOnlyPolicy
from nesyctl.policies.rule_dl import RuleDLPolicy

METHODS = ("dl", "llm", "llm+dl", "rule+dl")
LLM_METHODS = ("llm", "llm+dl")


@lru_cache(maxsize=4)
def _controller(checkpoint: str | None, delta_max: float | None):
    from nesyctl.controller import load_controller

    return load_controller(checkpoint, expect_delta_max=delta_max)


def make_policy(method: str, model: str | None = None, replan: str = "every_step", checkpoint: str | None = None,
                delta_max: float | None = None, model_options: dict | None = None, **reasoner_options) -> Policy:
    """Build a policy by method name; `model` is a backend spec (default: the embedded default model) and
    `model_options` its backend options (`get_backend(model, **model_options)`, e.g. n_ctx, timeout_s)."""
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if replan not in REPLAN_MODES:
        raise ConfigError(f"unknown replan mode {replan!r}; choose one of {', '.join(REPLAN_MODES)}")
    if method == "llm":
        from nesyctl.symbolic import CoordinateReasoner

        spec, backend = _backend(model, model_options)
        return LLMOnlyPolicy(CoordinateReasoner(backend), spec)
    controller = _controller(checkpoint, delta_max)
    if method == "dl":
        return DLPolicy(controller)
    if method == "rule+dl":
        from nesyctl.language import KeywordRelationParser

        return RuleDLPolicy(controller, KeywordRelationParser())
    from nesyctl.symbolic import RelationReasoner

    spec, backend = _backend(model, model_options)
    return LLMDLPolicy(controller, RelationReasoner(backend, **reasoner_options), spec, replan=replan)


def _backend(model: str | None, options: dict | None):
    from nesyctl.llm import DEFAULT_MODEL, get_backend

    spec = model or DEFAULT_MODEL
    return spec, get_backend(spec, **(options or {}))


__all__ = ["LLM_METHODS", "METHODS", "REPLAN_MODES", "DLPolicy", "LLMDLPolicy", "LLMOnlyPolicy", "Policy",
           "PolicyStats", "RuleDLPolicy", "make_policy"]
