"""One call that builds a policy for an imperfect world: its sensor side (perception, estimator) and, for the
LLM methods, a language model that fails at a chosen rate. ``nesyctl run`` and the robustness suite use it.

    >>> sensor = SensorConfig(noise=10.0)
    >>> agent, faults = make_robust_policy("llm+dl", sensor=sensor, filter="kalman",
    ...                                    faults=FaultConfig(rate=0.3), on_invalid="keep_last")
    >>> env = sensor.apply(make_env(bounded=agent.bounded))
    >>> faults.reseed(seed); run_episode(env, agent, seed=seed)
"""

from __future__ import annotations

from typing import Any

from nesyctl.policies.sensing import SensingPolicy


def make_robust_policy(method: str, model: str | None = None, *, sensor: Any = None, filter: str = "none",
                       faults: Any = None, **policy_options: Any) -> tuple[SensingPolicy, Any]:
    """``make_policy(method, model, **policy_options)`` behind perception (for ``sensor.obs == "pixels"``)
    and the estimator ``filter`` (tuned to the sensor's reading error), with its backend wrapped in a
    ``FaultyBackend(faults)`` when ``faults`` is given; returns the policy and that backend (or None)."""
    from nesyctl.estimation import make_estimator
    from nesyctl.llm.faults import FaultyBackend
    from nesyctl.perception import MarkerPerception
    from nesyctl.policies import make_policy
    from nesyctl.wrappers import SensorConfig

    sensor = sensor or SensorConfig()
    injectors: list[FaultyBackend] = []

    def inject(backend):
        injectors.append(FaultyBackend(backend, faults))
        return injectors[-1]

    policy = make_policy(method, model=model, backend_wrapper=inject if faults is not None else None,
                         **policy_options)
    perception = MarkerPerception() if sensor.obs == "pixels" else None
    agent = SensingPolicy(policy, perception, make_estimator(filter, sensor.measurement_std()))
    return agent, (injectors[0] if injectors else None)
