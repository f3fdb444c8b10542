"""``nesyctl run --env scene``: N episodes per task family of the scene world, and their metrics.

Episode i of a family uses seed + i, so every method and model meets the same scenes and programs. The
instruction is the program in plain words (``--phrasing canonical``, the default), drawn with the episode's
seed from the generator's held-out vocabulary (``varied``), or ``--instruction`` for every episode.
"""

from __future__ import annotations

import argparse
import sys

from nesyctl.cli import checks, output

PHRASINGS = ("canonical", "varied")


def run(args: argparse.Namespace) -> int:
    from nesyctl.errors import ConfigError
    from nesyctl.scenes.env import make_scene_env
    from nesyctl.scenes.families import FAMILIES
    from nesyctl.scenes.language.generator import verbalize
    from nesyctl.scenes.policies import make_scene_policy
    from nesyctl.scenes.rollout import run_scene_episode, summarize_scenes

    tasks = FAMILIES if args.task == "all" else (args.task,)
    if any(task not in FAMILIES for task in tasks):
        raise ConfigError(f"--task {args.task!r} is not a scene family; choose one of {', '.join(FAMILIES)} or all")
    if args.method not in ("dl", "llm", "llm+dl"):
        raise ConfigError(f"--method {args.method} does not run on scenes; choose dl, llm or llm+dl")
    policy = make_scene_policy(args.method, model=args.model, checkpoint=args.checkpoint, delta_max=args.delta_max,
                               model_options=checks.model_options(args.model_option))
    env = make_scene_env(delta_max=args.delta_max, bounded=policy.bounded)
    probe = make_scene_env(delta_max=args.delta_max)
    records, families = [], {}
    for family in tasks:
        rows = []
        for episode in range(args.episodes):
            seed = args.seed + episode
            _, info = probe.reset(seed=seed, options={"family": family})  # the task, to phrase it
            instruction = args.instruction
            if instruction is None:
                scene = probe.unwrapped.scene
                instruction, _ = verbalize(scene, probe.unwrapped.program, seed=seed, style=args.phrasing)
            options = {"family": family, "instruction": instruction}
            rows.append(run_scene_episode(env, policy, seed=seed, options=options).as_dict())
        families[family] = summarize_scenes(rows)
        records += rows
        if not args.json:
            done = families[family]
            print(f"{family:10s} success {done['success_rate']:.3f}  partial {done['partial_credit']:.3f}  "
                  f"steps/optimal {_fmt(done['steps_over_optimal'])}", file=sys.stderr, flush=True)
    summary = {"env": "scene", "method": args.method, "model": policy.model_spec, "task": args.task,
               "phrasing": args.phrasing if args.instruction is None else "given", "episodes": len(records),
               "delta_max": args.delta_max, "seed": args.seed, **summarize_scenes(records), "families": families}
    if args.json:
        print(output.dumps(summary))
    else:
        for key, value in summary.items():
            if key != "families":
                print(f"{key:24s} {value}")
    return 0


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.3f}"
