"""The scene world: 2-8 objects, goal programs of 1-3 steps, and the paper's three methods on them.

A sibling of the paper's world (``nesyctl.relations``, ``nesyctl.env``), sharing its workspace, delta_max and
the symbolic layer's backends. Registers ``nesyctl/PlanarScene-v0``.
"""

from gymnasium.envs.registration import register, registry

SCENE_ENV_ID = "nesyctl/PlanarScene-v0"

if SCENE_ENV_ID not in registry:
    # The env truncates itself (20 steps per program step); no PassiveEnvChecker (see nesyctl/__init__.py)
    register(id=SCENE_ENV_ID, entry_point="nesyctl.scenes.env:PlanarSceneEnv", disable_env_checker=True)

__all__ = ["SCENE_ENV_ID"]
