"""``nesyctl run --env scene``: N episodes per task family of the scene world, and their metrics.

Episode i of a family uses seed + i, so every method and model meets the same scenes and programs. The
instruction is the program in plain words (``--phrasing canonical``, the default), drawn with the episode's
seed from the generator's held-out vocabulary (``varied``), or ``--instruction`` for every episode.

Of the imperfect-world options the scene world reads the position sensor (``--noise``, ``--bias``,
``--quantization``, ``--dropout``: the policy sees perturbed object positions, the env judges the true ones)
and the failing model (``--fault-rate``, ``--fault-kinds``, ``--retries``); the others are refused in one
line, with the reason (:data:`REASONS`).
"""

from __future__ import annotations

import argparse
from typing import Any

from nesyctl.cli import checks, robustness_options, run_output
from nesyctl.cli.run import tasks_of
from nesyctl.cli.run_families import family_summary, play_families, print_summary

OPTIONS = frozenset({"phrasing", "noise", "bias", "quantization", "dropout", "fault_rate", "fault_kinds",
                     "retries"})
REASONS = {
    "preset": "the scene sampler always draws a feasible task whose goal does not hold yet",
    "horizon": "a scene episode ends after 20 steps per program step",
    "replan": "scene llm+dl asks its model once per episode, llm when its written moves run out",
    "filter": "the estimators track the relation world's two markers; the scene world has none yet",
    "obs": "the scene world has no camera model yet; --obs pixels is the relation world's",
    "pixel_noise": "it perturbs the camera image of --obs pixels, which the scene world lacks",
    "blur": "it blurs the camera image of --obs pixels, which the scene world lacks",
    "on_invalid": "scene llm+dl decides once per episode, so there is no earlier decision to keep",
}
COLUMNS = (("success", "success_rate", 3), ("partial", "partial_credit", 3), ("avg steps", "avg_steps", 2),
           ("steps/optimal", "steps_over_optimal", 3))


def run(args: argparse.Namespace) -> int:
    from nesyctl.errors import ConfigError
    from nesyctl.llm.faults import FaultyBackend
    from nesyctl.scenes.env import make_scene_env
    from nesyctl.scenes.families import FAMILIES
    from nesyctl.scenes.language.generator import verbalize
    from nesyctl.scenes.policies import METHODS, make_scene_policy
    from nesyctl.scenes.rollout import run_scene_episode, summarize_scenes

    tasks = tasks_of(args, FAMILIES, "scene family")
    if args.method not in METHODS:
        raise ConfigError(f"--method {args.method} does not run on scenes; choose {', '.join(METHODS)}")
    sensor, faults = robustness_options.sensor_and_faults(args)
    injectors: list[FaultyBackend] = []

    def inject(backend):
        injectors.append(FaultyBackend(backend, faults))
        return injectors[-1]

    llm = args.method != "dl"
    policy = make_scene_policy(args.method, model=args.model if llm else None, checkpoint=args.checkpoint,
                               delta_max=args.delta_max, model_options=checks.model_options(args.model_option),
                               retries=args.retries, backend_wrapper=inject if faults is not None else None)
    env = sensor.apply(make_scene_env(delta_max=args.delta_max, bounded=policy.bounded))
    injected = 0

    def play(family: str, seed: int, instruction: str, first: bool) -> dict:
        nonlocal injected
        for injector in injectors:
            injector.reseed(seed)
        record = run_scene_episode(env, policy, seed=seed, options={"family": family, "instruction": instruction})
        injected += sum(sum(injector.counts.values()) for injector in injectors)
        return record.as_dict()

    def phrase(world: Any, seed: int) -> str:
        return verbalize(world.scene, world.program, seed=seed, style=args.phrasing)[0]

    records, families = play_families(args, tasks, make_scene_env(delta_max=args.delta_max), phrase, play,
                                      summarize_scenes)
    env.close()
    if args.gif is not None:
        from nesyctl.animation import scene_episode_frames

        first = records[0]
        run_output.write_gif(args.gif, scene_episode_frames(first), f"{first['family']}, seed {first['seed']}")
    summary = family_summary(args, "scene", policy.model_spec, records, summarize_scenes(records),
                             delta_max=args.delta_max)
    summary.update({dest: value for dest, value in robustness_options.summary(args).items()
                    if dest in OPTIONS or dest in ("obs", "on_invalid")})  # the two read at their defaults
    summary.update(llm_calls=sum(r["llm_calls"] for r in records), faults_injected=injected,
                   mean_reading_error_px=round(sum(r["reading_error_px"] for r in records) / len(records), 4),
                   families=families)
    print_summary(args, summary, [f"seed {args.seed}", f"delta_max {args.delta_max:g}",
                                  f"phrasing {summary['phrasing']}"], COLUMNS)
    return 0
