"""`nesyctl run`: evaluate one method on one or all relations and print its metrics."""

from __future__ import annotations

import argparse
import json
import sys

from nesyctl.cli import robustness_options
from nesyctl.env import DEFAULT_DELTA_MAX, DEFAULT_HORIZON, PRESETS
from nesyctl.relations import RELATIONS

TASKS = (*RELATIONS, "all")


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("run", help="evaluate one method (dl, llm, llm+dl, rule+dl) in the workspace",
                                   description="Run N episodes per relation and print success rate and steps.")
    parser.add_argument("--method", choices=("dl", "llm", "llm+dl", "rule+dl"), default="llm+dl")
    parser.add_argument("--model", default=None, help="language model spec (see `nesyctl models`)")
    parser.add_argument("--task", choices=TASKS, default="all", help="relation to evaluate, or all four")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per relation")
    parser.add_argument("--seed", type=int, default=0, help="episode i uses seed + i (same starts for every method)")
    parser.add_argument("--preset", choices=PRESETS, default="benchmark", help="start-state sampler")
    parser.add_argument("--instruction", default=None,
                        help="instruction text for every episode (default: the paper's phrasing of each relation)")
    parser.add_argument("--replan", choices=("every_step", "once", "on_stall"), default="every_step")
    parser.add_argument("--delta-max", type=float, default=DEFAULT_DELTA_MAX, help="step bound in px")
    parser.add_argument("--horizon", type=int, default=DEFAULT_HORIZON, help="horizon T in steps")
    parser.add_argument("--checkpoint", default=None, help="controller checkpoint (default: the shipped one)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    robustness_options.add_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from nesyctl.env import make_env
    from nesyctl.errors import ConfigError
    from nesyctl.metrics import summarize
    from nesyctl.policies.robust import make_robust_policy
    from nesyctl.policies.sensing import estimation_errors
    from nesyctl.rollout import run_episode

    if args.episodes < 1:
        raise ConfigError(f"--episodes must be at least 1, got {args.episodes}")
    if args.instruction is not None and not args.instruction.strip():
        raise ConfigError("--instruction is empty; give the instruction text, e.g. \"Move red above blue\"")
    sensor, faults = robustness_options.sensor_and_faults(args)
    policy, injector = make_robust_policy(args.method, model=args.model, sensor=sensor, filter=args.filter,
                                          faults=faults, replan=args.replan, checkpoint=args.checkpoint,
                                          delta_max=args.delta_max, on_invalid=args.on_invalid, retries=args.retries)
    env = sensor.apply(make_env(args.preset, args.delta_max, args.horizon, bounded=policy.bounded))
    tasks = RELATIONS if args.task == "all" else (args.task,)
    records, errors, injected = [], [], 0
    for relation in tasks:
        options = {"relation": relation}
        if args.instruction:
            options["instruction"] = args.instruction
        for episode in range(args.episodes):
            if injector is not None:
                injector.reseed(args.seed + episode)
            records.append(run_episode(env, policy, seed=args.seed + episode, options=options).as_dict())
            errors.append(estimation_errors(policy, records[-1]["start_state"], records[-1]["trajectory"]))
            injected += sum(injector.counts.values()) if injector is not None else 0
        if not args.json:
            done = summarize([r for r in records if r["relation"] == relation])
            print(f"{relation:9s} success {done['success_rate']:.3f}  avg steps {_fmt(done['avg_steps'])}  "
                  f"optimal {done['mean_optimal_steps']:.2f}", file=sys.stderr, flush=True)
    summary = {"method": args.method, "model": policy.model_spec, "task": args.task, "preset": args.preset,
               "episodes": len(records), "delta_max": args.delta_max, "horizon": args.horizon,
               "replan": args.replan, "seed": args.seed, **summarize(records)}
    summary.setdefault("llm_calls", sum(r["llm_calls"] for r in records))
    summary.update(robustness_options.summary(args), faults_injected=injected,
                   **{f"mean_{key}": _mean([e[key] for e in errors]) for key in errors[0]})
    if args.json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key:24s} {value}")
    return 0


def _mean(values: list[float]) -> float | None:
    import math

    finite = [v for v in values if not math.isnan(v)]
    return round(sum(finite) / len(finite), 4) if finite else None


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.2f}"
