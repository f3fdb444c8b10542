"""The native vector env against SyncVectorEnv, and batched against sequential DL-only evaluation.

    python benchmarks/bench_vector_env.py [--sizes 16 64 256] [--steps 200] [--episodes 2000] [--threads 1]

Env steps per second (N envs x vector steps / s) under the same seeded random actions, best of --repeats with
the two implementations interleaved (the machine may be busy); then DL-only episodes per second: the sequential
`run_episode` loop against `run_dl_episodes` (batched forward, and exact=True). Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np
import torch

from nesyctl import ENV_ID
from nesyctl.env import make_env
from nesyctl.policies import make_policy
from nesyctl.relations import RELATIONS
from nesyctl.rollout import run_episode
from nesyctl.vector_rollout import run_dl_episodes


def steps_per_second(mode: str, num_envs: int, steps: int) -> float:
    envs = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode=mode)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(steps, num_envs, 2))
    envs.reset(seed=0)
    started = time.perf_counter()
    for step_actions in actions:
        envs.step(step_actions)
    seconds = time.perf_counter() - started
    envs.close()
    return num_envs * steps / seconds


def dl_episodes_per_second(episodes: int, sequential_episodes: int, num_envs: int) -> None:
    policy = make_policy("dl")
    seeds = list(range(episodes))
    options = [{"relation": RELATIONS[seed % 4]} for seed in seeds]
    env = make_env()
    run_episode(env, policy, seed=0)  # warm up torch
    started = time.perf_counter()
    for seed, option in zip(seeds[:sequential_episodes], options, strict=False):
        run_episode(env, policy, seed=seed, options=option)
    sequential = sequential_episodes / (time.perf_counter() - started)
    print(f"DL-only, sequential run_episode      : {sequential:9.0f} episodes/s ({sequential_episodes} episodes)")
    for exact in (False, True):
        started = time.perf_counter()
        run_dl_episodes(policy.controller, seeds, options, num_envs=num_envs, exact=exact)
        batched = episodes / (time.perf_counter() - started)
        label = "exact (row-wise forward)" if exact else "batched forward"
        print(f"DL-only, run_dl_episodes N={num_envs:<4d}     : {batched:9.0f} episodes/s ({episodes} episodes, "
              f"{label}): {batched / sequential:.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 64, 256])
    parser.add_argument("--steps", type=int, default=200, help="vector steps per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=2000, help="batched DL-only episodes")
    parser.add_argument("--sequential-episodes", type=int, default=500)
    parser.add_argument("--dl-envs", type=int, default=256)
    parser.add_argument("--threads", type=int, default=1, help="torch threads for the controller")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}; gymnasium {gym.__version__}, "
          f"torch threads {args.threads}")
    for num_envs in args.sizes:
        native, sync = 0.0, 0.0
        for _ in range(args.repeats):  # interleaved, so a busy spell hits both
            native = max(native, steps_per_second("vector_entry_point", num_envs, args.steps))
            sync = max(sync, steps_per_second("sync", num_envs, args.steps))
        print(f"N={num_envs:<5d} native {native:12,.0f} steps/s   SyncVectorEnv {sync:10,.0f} steps/s   "
              f"ratio {native / sync:6.1f}x")
    dl_episodes_per_second(args.episodes, args.sequential_episodes, args.dl_envs)


if __name__ == "__main__":
    main()
