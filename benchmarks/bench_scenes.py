"""The scene world's figures: DL-only against the bound, LLM+DL per family, and one-off program decisions.

    python benchmarks/bench_scenes.py [--dl-episodes 2000] [--llm-episodes 40] [--model M] [--decisions 40]

Prints figures, asserts nothing:

1. DL-only (oracle program) on ``--dl-episodes`` feasible scenes per family: success rate, mean steps against
   the mean optimal bound;
2. LLM+DL with ``--model`` (default: the embedded default) on ``--llm-episodes`` per family, each instruction
   the program in varied generated words (held-out vocabulary): success rate and partial credit;
3. one-off program decisions on 8-object scenes (a fresh instruction each time): median and p95 latency, slot
   by slot (scored) and in one constrained decode.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from nesyctl.scenes.env import make_scene_env
from nesyctl.scenes.families import FAMILIES, sample_task
from nesyctl.scenes.language.generator import verbalize
from nesyctl.scenes.policies import make_scene_policy
from nesyctl.scenes.rollout import run_scene_episode, summarize_scenes


def _dl(episodes: int) -> None:
    env, policy = make_scene_env(), make_scene_policy("dl")
    started, everything = time.perf_counter(), []
    for family in FAMILIES:
        rows = [run_scene_episode(env, policy, seed=i, options={"family": family}).as_dict()
                for i in range(episodes)]
        everything += rows
        steps = np.mean([r["steps"] for r in rows])
        bound = np.mean([r["optimal_steps"] for r in rows])
        s = summarize_scenes(rows)
        above = np.mean([r["steps"] > r["optimal_steps"] for r in rows])
        print(f"DL-only  {family:10s} success {s['success_rate']:.4f}  mean steps {steps:.3f} / bound {bound:.3f}"
              f" = {steps / bound:.3f}x  above the bound {above:.3f}")
    s = summarize_scenes(everything)
    steps = np.mean([r["steps"] for r in everything])
    bound = np.mean([r["optimal_steps"] for r in everything])
    print(f"DL-only  all        success {s['success_rate']:.4f} over {len(everything)} (95% CI "
          f"{s['success_ci95'][0]:.4f}-{s['success_ci95'][1]:.4f}); {steps / bound:.3f}x the bound; "
          f"{1000 * (time.perf_counter() - started) / len(everything):.1f} ms per episode")


def _llm(episodes: int, model: str | None) -> None:
    policy = make_scene_policy("llm+dl", model=model)
    env, probe = make_scene_env(), make_scene_env()
    for family in FAMILIES:
        rows = []
        for seed in range(episodes):
            probe.reset(seed=seed, options={"family": family})
            text, _ = verbalize(probe.unwrapped.scene, probe.unwrapped.program, seed=seed, style="varied")
            rows.append(run_scene_episode(env, policy, seed=seed,
                                          options={"family": family, "instruction": text}).as_dict())
        s = summarize_scenes(rows)
        print(f"LLM+DL   {family:10s} success {s['success_rate']:.3f}  partial credit {s['partial_credit']:.3f}  "
              f"decision {s['mean_decision_ms']:.0f} ms  ({policy.model_spec}, varied phrasing)")


def _latency(decisions: int, model: str | None) -> None:
    from nesyctl.llm import get_task_backend
    from nesyctl.scenes.reasoner import ProgramReasoner

    backend = get_task_backend(model, "program")
    for label, reasoner in (("slot by slot (scored)", ProgramReasoner(backend, use_scoring=True)),
                            ("one constrained decode", ProgramReasoner(backend, use_scoring=False))):
        rng = np.random.default_rng(123)
        latencies, steps = [], []
        for index in range(decisions + 1):
            task = sample_task(FAMILIES[index % len(FAMILIES)], rng, 100.0, n_objects=8)
            text, _ = verbalize(task.scene, task.program, seed=index, style="varied")
            decision = reasoner.decide(text, task.scene)
            if index:  # the first call loads and warms the model
                latencies.append(decision.latency_ms)
                steps.append(len(task.program.steps))
        latencies.sort()
        print(f"one-off program decisions on 8-object scenes, {label}: median {statistics.median(latencies):.0f} "
              f"ms, p95 {latencies[int(0.95 * (len(latencies) - 1))]:.0f} ms over {len(latencies)} "
              f"(programs of {np.mean(steps):.2f} steps on average)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dl-episodes", type=int, default=2000)
    parser.add_argument("--llm-episodes", type=int, default=40)
    parser.add_argument("--decisions", type=int, default=40)
    parser.add_argument("--model", default=None)
    args = parser.parse_args()
    if args.dl_episodes:
        _dl(args.dl_episodes)
    if args.decisions:
        _latency(args.decisions, args.model)
    if args.llm_episodes:
        _llm(args.llm_episodes, args.model)


if __name__ == "__main__":
    main()
