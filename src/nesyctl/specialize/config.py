"""Hyper-parameters of an adapter (kept apart from the training code, which imports torch)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

from nesyctl.errors import ConfigError

TARGET_MODULES = ("q_proj", "k_proj", "v_proj", "o_proj", "gate_proj", "up_proj", "down_proj")
TASKS = ("relation", "program")  # the relation prompt (paper task) or the scene program prompt


@dataclass(frozen=True)
class SpecializeConfig:
    """Hyper-parameters of the shipped relation adapter (README, "Specialized default model");
    :meth:`for_task` gives the program adapter's."""

    task: str = "relation"

    examples: int = 9000  # generated bank instructions of the original categories (canonical ... unknown)
    hardening_examples: int = 3000  # and of the hardening ones (negation, question, injection ...); program task:
    #                                 of its own round (nesyctl.scenes.language.hardening: retractions, corrections ...)
    extended_hardening_examples: int = 1800  # and of their second round (stated goals, "has" inversions ...)
    third_hardening_examples: int = 1200  # and of their third (fronted negatives, diagonals, overlap ...)
    fourth_hardening_examples: int = 900  # and of their fourth (blue-subject goals, pick and place, dictations)
    fifth_hardening_examples: int = 0  # and of their fifth (guards, retractions, "make that the left", "Could you")
    second_hardening_examples: int = 0  # program task: of its second round (guarded goals, "make that the left" ...)
    none_examples: int = 0  # program task: extra items of the generator's `none` category (contradictions ...)
    guard_contrast_examples: int = 0  # program task: a guarded reference, the step said of the mover or of it
    compound_examples: int = 0  # program task: extra sequences (2 shares), conjunctions, inverted, diagonal, referring
    steps: int = 960
    batch_size: int = 8
    learning_rate: float = 5e-4
    warmup_steps: int = 20
    rank: int = 16
    alpha: float = 32.0
    dropout: float = 0.05
    first_layer: int = 6  # adapt blocks first_layer.. only: backprop stops there, half the training time
    seed: int = 0
    threads: int = 2
    target_modules: tuple[str, ...] = field(default=TARGET_MODULES)

    @classmethod
    def for_task(cls, task: str) -> SpecializeConfig:
        """The shipped adapter's settings for ``task``."""
        if task not in TASKS:
            raise ConfigError(f"unknown task {task!r}; choose one of {', '.join(TASKS)}")
        if task == "program":  # longer answers, a richer language: more examples and steps
            return replace(cls(), task=task, examples=12000, hardening_examples=0, compound_examples=3600,
                           steps=960)
        return cls()

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ConfigError(f"unknown task {self.task!r}; choose one of {', '.join(TASKS)}")
        for name in ("examples", "steps", "batch_size", "rank", "threads"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in (f.name for f in fields(self) if f.name.endswith("_examples")):  # the extra rounds' counts
            if getattr(self, name) < 0:
                raise ConfigError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.learning_rate <= 0 or not 0 <= self.dropout < 1 or self.first_layer < 0:
            raise ConfigError("learning_rate must be > 0, dropout in [0, 1) and first_layer >= 0")
