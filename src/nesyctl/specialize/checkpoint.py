"""A resumable training run: the state of ``train_adapter`` every few steps, beside the adapter it will write.

``OUT.resume.pt`` holds the LoRA weights, the optimizer and schedule, the examples and their order, and the
random states, so a killed run started again with the same options goes on from its last checkpoint and writes
the adapter a run that never stopped writes (on the same machine, with the same thread count). It is replaced
atomically, so a kill while writing leaves the previous one, and it is removed once the adapter is written.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

from nesyctl.errors import ConfigError
from nesyctl.specialize.data import TrainingExample

RESUME_SUFFIX = ".resume.pt"


def resume_path(out: Path) -> Path:
    return out.with_name(out.name + RESUME_SUFFIX)


@dataclass
class Progress:
    """Where a run stands after ``step`` steps."""

    step: int
    pool: list[int]  # example indices still to draw in this pass
    order_state: tuple  # random.Random(seed).getstate() of the example order
    losses: list[float]
    seconds: float  # training time spent so far
    resumed_at: list[int] = field(default_factory=list)  # the steps this run was resumed at, for its summary


def save(path: Path, torch, key: dict, model, optimizer, schedule, examples: list[TrainingExample],
         progress: Progress) -> None:
    payload = {"key": key, "progress": asdict(progress), "torch_rng": torch.get_rng_state(),
               "lora": {name: value for name, value in model.state_dict().items() if "lora_" in name},
               "optimizer": optimizer.state_dict(), "schedule": schedule.state_dict(),
               "examples": [asdict(example) for example in examples]}
    partial = path.with_name(path.name + ".tmp")
    torch.save(payload, partial)
    os.replace(partial, path)


def load(path: Path, torch, key: dict) -> dict | None:
    """The checkpoint at ``path`` if there is one (None if not); ConfigError if it is unreadable or another run's."""
    if not path.exists():
        return None
    try:
        payload = torch.load(path, weights_only=True)
        payload["examples"] = [TrainingExample(**row) for row in payload["examples"]]
        payload["progress"] = Progress(**payload["progress"])
    except Exception as error:  # torch raises many kinds for a truncated or foreign file
        raise ConfigError(f"{path} is not a readable training checkpoint ({type(error).__name__}); delete it to "
                          "start the run over") from None
    if payload.get("key") != key:
        raise ConfigError(f"{path} is the checkpoint of a run with other options or another base model; run with "
                          "the same options to resume it, or delete it to start over")
    return payload


def restore(payload: dict, torch, model, optimizer, schedule, order) -> Progress:
    missing, unexpected = model.load_state_dict(payload["lora"], strict=False)
    if unexpected or any("lora_" in name for name in missing):
        raise ConfigError("the checkpoint's adapter does not fit this model; delete it to start over")
    optimizer.load_state_dict(payload["optimizer"])
    schedule.load_state_dict(payload["schedule"])
    torch.set_rng_state(payload["torch_rng"])
    progress = payload["progress"]
    order.setstate(progress.order_state)  # torch's pickle keeps getstate's nested tuples
    progress.resumed_at.append(progress.step)
    return progress

