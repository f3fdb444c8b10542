"""``nesyctl run --env arm``: N episodes per task family of the arm world (MuJoCo), and their metrics.

Episode i of a family uses seed + i, so every method and model meets the same table and program. The
instruction is the program in plain words (``--phrasing canonical``, the default), drawn with the episode's
seed from the held-out vocabulary (``varied``), or ``--instruction`` for every episode. ``--obs pixels``
gives the policy object positions read from the top camera (success is judged on the true state);
``--gif`` draws the first episode from the same camera.
"""

from __future__ import annotations

import argparse
from typing import Any

from nesyctl.cli import checks
from nesyctl.cli.run import tasks_of
from nesyctl.cli.run_families import family_summary, play_families, print_summary

OPTIONS = frozenset({"phrasing", "obs", "retries"})
REASONS = {
    "preset": "the arm sampler always draws a feasible task whose goal does not hold yet",
    "horizon": "an arm episode ends after 100 steps per program step",
    "replan": "arm llm+dl asks its model once per episode, llm once for its moves",
    "filter": "the estimators track the relation world's two markers; the arm tracks what it holds itself",
    "noise": "the arm world's sensor is its camera (--obs pixels)",
    "bias": "the arm world's sensor is its camera (--obs pixels)",
    "quantization": "the arm world's sensor is its camera (--obs pixels)",
    "dropout": "the arm world's sensor is its camera (--obs pixels)",
    "pixel_noise": "the arm's camera renders clean frames; perturbing them is the relation world's",
    "blur": "the arm's camera renders clean frames; perturbing them is the relation world's",
    "fault_rate": "fault injection is wired for the relation and scene worlds",
    "fault_kinds": "fault injection is wired for the relation and scene worlds",
    "on_invalid": "arm llm+dl decides once per episode, so there is no earlier decision to keep",
}
GIF_FRAME_MS = 80
COLUMNS = (("success", "success_rate", 3), ("partial", "partial_credit", 3), ("env steps", "mean_env_steps", 1),
           ("wall s", "mean_wall_s", 2), ("knocked off", "knocked_off_rate", 3))


def run(args: argparse.Namespace) -> int:
    from nesyctl.errors import ConfigError

    if args.delta_max != args.defaults["delta_max"]:
        raise ConfigError("--delta-max is the board's step bound in px; the arm moves its hand at most 5 cm per "
                          "step (Fetch's bound); drop it")
    from nesyctl.arm.env import make_arm_env
    from nesyctl.arm.families import FAMILIES
    from nesyctl.arm.language import instruction
    from nesyctl.arm.policies import METHODS, make_arm_policy
    from nesyctl.arm.rollout import run_arm_episode, summarize_arm

    tasks = tasks_of(args, FAMILIES, "arm family")
    if args.method not in METHODS:
        raise ConfigError(f"--method {args.method} does not run on the arm; choose {', '.join(METHODS)}")
    llm = args.method != "dl"
    policy = make_arm_policy(args.method, model=args.model if llm else None, checkpoint=args.checkpoint,
                             model_options=checks.model_options(args.model_option), retries=args.retries)
    env = make_arm_env()
    if args.obs == "pixels":
        from nesyctl.arm.pixels import ArmPixelsObservation

        env = ArmPixelsObservation(env)
    frames: list = []

    def play(family: str, seed: int, text: str, first: bool) -> dict:
        draw = _frame_taker(frames) if args.gif is not None and first else None
        return run_arm_episode(env, policy, seed=seed, options={"family": family, "instruction": text},
                               on_step=draw).as_dict()

    def phrase(world: Any, seed: int) -> str:
        return instruction(world.scene, world.program, seed=seed, style=args.phrasing)

    try:
        records, families = play_families(args, tasks, make_arm_env(), phrase, play, summarize_arm)
    finally:
        env.close()
    if args.gif is not None:
        _write_gif(args.gif, frames, records[0])
    summary = family_summary(args, "arm", policy.model_spec, records, summarize_arm(records), obs=args.obs)
    summary.update(llm_calls=sum(r["llm_calls"] for r in records), retries=args.retries, families=families)
    print_summary(args, summary, [f"seed {args.seed}", f"phrasing {summary['phrasing']}", f"obs {args.obs}"],
                  COLUMNS)
    return 0


def _write_gif(path, frames: list, record: dict) -> None:
    """The first episode at twice its simulated duration (a control step is 40 ms; a frame shows 80)."""
    import sys

    from nesyctl.animation import gif_bytes

    path.write_bytes(gif_bytes(frames, frame_ms=GIF_FRAME_MS))
    outcome = "success" if record["success"] else f"failed ({record['failure']})"
    print(f"wrote {path} ({len(frames)} frames: {record['family']}, seed {record['seed']}, {outcome})",
          file=sys.stderr)


def _frame_taker(frames: list):
    """An ``on_step`` that keeps the top camera's frame of every step (a GIF of the episode)."""
    from PIL import Image

    def take(env) -> None:
        frames.append(Image.fromarray(env.unwrapped.sim.render(240, 240)))

    return take
