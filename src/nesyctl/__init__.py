"""nesyctl: neuro-symbolic control with local LLMs for language-guided spatial tasks."""

from gymnasium.envs.registration import register, registry

from nesyctl.env import DEFAULT_DELTA_MAX, DEFAULT_HORIZON

__version__ = "0.1.0"
ENV_ID = "nesyctl/PlanarRelation-v0"

if ENV_ID not in registry:
    # No PassiveEnvChecker: after a reset that raised, Gymnasium 1.x's checker fails the next step with a
    # TypeError of its own. The env is checked by `check_env` in the tests instead.
    # `gymnasium.make_vec` builds the numpy-vectorized twin from `vector_entry_point` (also its default mode).
    register(id=ENV_ID, entry_point="nesyctl.env:PlanarRelationEnv", max_episode_steps=DEFAULT_HORIZON,
             disable_env_checker=True, vector_entry_point="nesyctl.vector_env:PlanarRelationVectorEnv")

__all__ = ["DEFAULT_DELTA_MAX", "DEFAULT_HORIZON", "ENV_ID", "__version__"]
