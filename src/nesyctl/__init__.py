"""nesyctl: neuro-symbolic control with local LLMs for language-guided spatial tasks."""

from gymnasium.envs.registration import register, registry

from nesyctl.env import DEFAULT_DELTA_MAX, DEFAULT_HORIZON

__version__ = "0.1.0"
ENV_ID = "nesyctl/PlanarRelation-v0"

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="nesyctl.env:PlanarRelationEnv", max_episode_steps=DEFAULT_HORIZON)

__all__ = ["DEFAULT_DELTA_MAX", "DEFAULT_HORIZON", "ENV_ID", "__version__"]
