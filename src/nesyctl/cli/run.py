"""`nesyctl run`: evaluate one method on one or all relations and print its metrics."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nesyctl.cli import checks, output, robustness_options
from nesyctl.env import DEFAULT_DELTA_MAX, DEFAULT_HORIZON, PRESETS
from nesyctl.relations import RELATIONS, WORKSPACE_SIZE

TASKS = (*RELATIONS, "all")


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("run", help="evaluate one method (dl, llm, llm+dl, rule+dl) in the workspace",
                                   description="Run N episodes per relation and print success rate and steps.")
    parser.add_argument("--env", choices=("relation", "scene"), default="relation",
                        help="the paper's two-marker task (default) or the scene world (many objects, programs)")
    parser.add_argument("--method", choices=("dl", "llm", "llm+dl", "rule+dl"), default="llm+dl")
    parser.add_argument("--model", default=None, help="language model spec (see `nesyctl models`)")
    parser.add_argument("--task", default="all",
                        help=f"relation ({', '.join(RELATIONS)}) or, with --env scene, task family "
                             "(pair, next_to, away_from, region, shift, sequence); or all")
    parser.add_argument("--phrasing", choices=("canonical", "varied"), default="canonical",
                        help="scene instructions: the program in plain words, or varied held-out phrasing")
    parser.add_argument("--episodes", type=checks.positive_int, default=20, help="episodes per relation")
    parser.add_argument("--seed", type=checks.seed, default=0,
                        help="episode i uses seed + i (same starts for every method)")
    parser.add_argument("--preset", choices=PRESETS, default="benchmark", help="start-state sampler")
    parser.add_argument("--instruction", default=None,
                        help="instruction text for every episode (default: the paper's phrasing of each relation)")
    parser.add_argument("--replan", choices=("every_step", "once", "on_stall"), default="every_step")
    parser.add_argument("--delta-max", type=checks.finite_float, default=DEFAULT_DELTA_MAX,
                        help=f"step bound in px, in (0, {WORKSPACE_SIZE:g}]")
    parser.add_argument("--horizon", type=checks.positive_int, default=DEFAULT_HORIZON, help="horizon T in steps")
    parser.add_argument("--checkpoint", default=None, help="controller checkpoint (default: the shipped one)")
    parser.add_argument("--model-option", type=checks.model_option, action="append", metavar="KEY=VALUE",
                        help="a model option, e.g. n_ctx=8192 or timeout_s=120 (repeatable; see `nesyctl models`)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--gif", type=Path, default=None, metavar="OUT.gif",
                        help="write an animated GIF of the run's first episode (with several episodes or relations, "
                             "only the first relation's first episode is drawn)")
    robustness_options.add_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from nesyctl.env import make_env
    from nesyctl.errors import ConfigError
    from nesyctl.metrics import summarize
    from nesyctl.policies.robust import make_robust_policy
    from nesyctl.policies.sensing import estimation_errors
    from nesyctl.rollout import run_episode

    if args.instruction is not None:
        checks.instruction_text(args.instruction, "--instruction")
    if not 0 < args.delta_max <= WORKSPACE_SIZE:
        raise ConfigError(f"--delta-max must be in (0, {WORKSPACE_SIZE:g}] px, got {args.delta_max:g}")
    if args.gif is not None:
        if args.gif.suffix.lower() != ".gif":
            raise ConfigError(f"--gif {args.gif} must end in .gif, e.g. --gif episode.gif")
        checks.writable_file(args.gif, "--gif")
    if args.env == "scene":
        from nesyctl.cli import run_scenes

        return run_scenes.run(args)
    if args.task not in TASKS:
        raise ConfigError(f"--task {args.task!r} is not a relation; choose one of {', '.join(TASKS)}")
    sensor, faults = robustness_options.sensor_and_faults(args)
    policy, injector = make_robust_policy(args.method, model=args.model, sensor=sensor, filter=args.filter,
                                          faults=faults, replan=args.replan, checkpoint=args.checkpoint,
                                          delta_max=args.delta_max, on_invalid=args.on_invalid, retries=args.retries,
                                          model_options=checks.model_options(args.model_option))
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
    if args.gif is not None:
        _write_gif(args.gif, records[0])
    summary = {"method": args.method, "model": policy.model_spec, "task": args.task, "preset": args.preset,
               "episodes": len(records), "delta_max": args.delta_max, "horizon": args.horizon,
               "replan": args.replan, "seed": args.seed, **summarize(records)}
    summary.setdefault("llm_calls", sum(r["llm_calls"] for r in records))
    summary.update(robustness_options.summary(args), faults_injected=injected,
                   **{f"mean_{key}": _mean([e[key] for e in errors]) for key in errors[0]})
    if args.json:
        print(output.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key:24s} {value}")
    return 0


def _write_gif(path: Path, record: dict) -> None:
    from nesyctl.animation import episode_frames, gif_bytes

    frames = episode_frames(record)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(gif_bytes(frames))
    print(f"wrote {path} ({len(frames)} frames: {record['relation']}, seed {record['seed']})", file=sys.stderr)


def _mean(values: list[float]) -> float | None:
    import math

    finite = [v for v in values if not math.isnan(v)]
    return round(sum(finite) / len(finite), 4) if finite else None


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.2f}"
