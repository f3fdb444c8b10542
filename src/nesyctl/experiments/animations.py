"""One animated episode per method for the report: the first episode of the trajectory figure's relation.

Each GIF replays a stored row in the environment (``nesyctl.animation``), so the report shows the env's own
frames without re-running any model. Same seed, same start for every method: the animations compare like
with like, as the trajectory figure's columns do.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from nesyctl.animation import episode_frames, gif_bytes, outcome_line
from nesyctl.experiments import aggregate
from nesyctl.experiments.figures import label
from nesyctl.experiments.figures_paths import TRAJECTORY_RELATION


@dataclass(frozen=True)
class Animation:
    """A written GIF and the sentence that introduces it in report.md."""

    path: Path
    caption: str


def episode_animations(results: aggregate.Results, folder: Path) -> list[Animation]:
    """Write ``episode_<method>.gif`` for every method (its first model), return them with captions."""
    if not results.relations:
        return []
    relation = TRAJECTORY_RELATION if TRAJECTORY_RELATION in results.relations else results.relations[0]
    animations = []
    for method in results.methods:
        models = results.models_of(method)
        episodes = results.cell(method, models[0], relation) if models else []
        if not episodes:
            continue
        record = episodes[0]
        path = folder / f"episode_{method.replace('+', '_')}.gif"
        path.write_bytes(gif_bytes(episode_frames(record)))
        outcome = outcome_line(bool(record["success"]), int(record["steps"]), record.get("optimal_steps"),
                               bool(record.get("feasible", True)))
        model = "" if models[0] == aggregate.NO_MODEL else f" ({models[0]})"
        caption = (f"{label(method)}{model}, {relation}, episode #{record.get('episode', 0)} "
                   f"(seed {record.get('seed')}): {outcome}")
        animations.append(Animation(path, caption))
    return animations
