"""The arm world's figures: DL-only per family with failure causes, the language-model methods, the camera,
and how fast MuJoCo runs here.

    nice -n 19 python benchmarks/bench_arm.py [--dl-episodes 200] [--llm-episodes 20] [--pixels-episodes 20]
        [--model M] [--lora FILE.gguf] [--checkpoint PATH] [--expert] [--only dl,llm+dl,llm,pixels,speed]
        [--families pair,...] [--phrasings canonical,varied] [--json OUT.json]

Prints figures, asserts nothing:

1. DL-only (oracle program, the learned controller; ``--expert``: the scripted expert it imitates) on
   ``--dl-episodes`` seeded episodes per family: success rate (Wilson 95 %), failure causes (missed grasp,
   drop, collision, timeout), the share that knocked an object off the table, mean env steps and wall time;
2. LLM+DL and LLM-only with ``--model`` (default: the embedded default; ``--lora``: another program adapter
   for it) on ``--llm-episodes`` per family, canonical and varied generated instructions;
3. DL-only from the top camera (``--obs pixels``) on ``--pixels-episodes`` per family: success against the
   true state's, and the camera's mean position error;
4. speed: env steps per second and the real-time factor with the scripted expert (no rendering), a one-step
   (pair) episode's wall time, and 240 x 240 frames per second (RGB, depth).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from nesyctl.arm import constants as c
from nesyctl.arm.env import make_arm_env
from nesyctl.arm.families import FAMILIES
from nesyctl.arm.language import instruction
from nesyctl.arm.policies import ArmDLPolicy, make_arm_policy
from nesyctl.arm.rollout import run_arm_episode, summarize_arm


def _episodes(env, policy, family: str, count: int, phrasing: str | None = None) -> list[dict]:
    rows = []
    for seed in range(count):
        options = {"family": family}
        if phrasing is not None:
            env.reset(seed=seed, options=options)
            options["instruction"] = instruction(env.unwrapped.scene, env.unwrapped.program, seed=seed, style=phrasing)
        rows.append(run_arm_episode(env, policy, seed=seed, options=options).as_dict())
    return rows


def _line(label: str, family: str, s: dict) -> str:
    low, high = s["success_ci95"]
    failures = " ".join(f"{cause} {count}" for cause, count in s["failures"].items())
    return (f"{label:16s} {family:9s} success {s['success_rate']:.3f} [{low:.3f}, {high:.3f}]  partial "
            f"{s['partial_credit']:.3f}  knocked off {s['knocked_off_rate']:.3f}  failures: {failures}  env steps "
            f"{s['mean_env_steps']:.1f}  wall {s['mean_wall_s']:.2f} s  camera error "
            f"{s['mean_reading_error_mm']:.2f} mm")


def _block(label: str, env, policy, count: int, phrasing: str | None, results: dict,
           families: tuple[str, ...] = FAMILIES) -> None:
    everything = []
    for family in families:
        rows = _episodes(env, policy, family, count, phrasing)
        everything += rows
        results.setdefault(label, {})[family] = summary = summarize_arm(rows)
        print(_line(label, family, summary), flush=True)
    results[label]["all"] = summary = summarize_arm(everything)
    print(_line(label, "all", summary), flush=True)


def _speed(results: dict) -> None:
    env = make_arm_env()
    policy = ArmDLPolicy(None)
    steps, sim_s, started = 0, 0.0, time.perf_counter()
    for seed in range(10):
        record = run_arm_episode(env, policy, seed=seed, options={"family": "sequence"})
        steps, sim_s = steps + record.steps, sim_s + record.sim_time_s
    wall = time.perf_counter() - started
    one_step = [run_arm_episode(env, make_arm_policy("dl"), seed=seed, options={"family": "pair"}).wall_ms / 1000
                for seed in range(10)]
    sim = env.unwrapped.sim
    sim.render(240, 240)  # the first frame builds the EGL context
    frames = {}
    for depth in (False, True):
        started_render = time.perf_counter()
        for _ in range(20):
            sim.render(240, 240, depth=depth)
        frames["depth" if depth else "rgb"] = 20 / (time.perf_counter() - started_render)
    env.close()
    results["speed"] = {"env_steps_per_s": steps / wall, "real_time_factor": sim_s / wall,
                        "one_step_episode_wall_s_median": statistics.median(one_step),
                        "one_step_episode_wall_s_max": max(one_step), "render_fps_240": frames}
    print(f"speed: {steps / wall:.1f} env steps/s ({c.N_SUBSTEPS} physics steps each), real-time factor "
          f"{sim_s / wall:.1f}x (scripted expert, episode resets included); a one-step (pair) episode with the "
          f"learned controller: median {statistics.median(one_step):.2f} s, max {max(one_step):.2f} s; 240 x 240 "
          f"frames: {frames['rgb']:.1f}/s RGB, {frames['depth']:.1f}/s depth")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dl-episodes", type=int, default=200)
    parser.add_argument("--llm-episodes", type=int, default=20)
    parser.add_argument("--pixels-episodes", type=int, default=20)
    parser.add_argument("--model", default=None)
    parser.add_argument("--lora", default=None, help="program adapter for --model (default: the shipped one)")
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--expert", action="store_true", help="DL-only with the scripted expert instead")
    parser.add_argument("--only", default="dl,llm+dl,llm,pixels,speed")
    parser.add_argument("--families", default=",".join(FAMILIES), help="comma-separated (default: all)")
    parser.add_argument("--phrasings", default="canonical,varied", help="of the language-model methods")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    parts, results = set(args.only.split(",")), {}
    families = tuple(args.families.split(","))
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        parser.error(f"unknown families {unknown}; choose from {', '.join(FAMILIES)}")
    needs_dl = bool(parts & {"dl", "pixels"})
    dl = ArmDLPolicy(None) if args.expert or not needs_dl else make_arm_policy("dl", checkpoint=args.checkpoint)
    label = "expert" if args.expert else "DL-only"
    if "dl" in parts:
        env = make_arm_env()
        _block(label, env, dl, args.dl_episodes, None, results, families)
        env.close()
    for method in ("llm+dl", "llm"):
        if method in parts:
            policy = make_arm_policy(method, model=args.model, checkpoint=args.checkpoint,
                                     model_options={"lora_path": args.lora} if args.lora else None)
            env = make_arm_env()
            for phrasing in args.phrasings.split(","):
                _block(f"{method} {phrasing}", env, policy, args.llm_episodes, phrasing, results, families)
            env.close()
    if "pixels" in parts:
        from nesyctl.arm.pixels import ArmPixelsObservation

        env = ArmPixelsObservation(make_arm_env())
        _block(f"{label} pixels", env, dl, args.pixels_episodes, None, results, families)
        env.close()
    if "speed" in parts:
        _speed(results)
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=2, default=float) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
