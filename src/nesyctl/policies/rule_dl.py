"""Rule+DL, a baseline with no language model: a keyword parser's label conditions the delta controller."""

from __future__ import annotations

import numpy as np

from nesyctl.policies.dl import ControllerPolicy


class RuleDLPolicy(ControllerPolicy):
    """The keyword baseline reads the instruction once per episode; `none` holds still."""

    name = "rule+dl"
    model_spec = "keyword"

    def __init__(self, controller, parser) -> None:
        super().__init__(controller)
        self.parser = parser
        self._relation: str | None = None

    def reset(self, info) -> None:
        super().reset(info)
        self._relation = self.parser.parse(self.instruction)

    def act(self, observation: np.ndarray) -> np.ndarray:
        return self.move(observation, self._relation)
