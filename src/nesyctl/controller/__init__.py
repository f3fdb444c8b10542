"""The neural delta controller (paper Sec. 3.4-3.5): model, synthetic data, trainer, checkpoints."""

from nesyctl.controller.checkpoint import DEFAULT_CHECKPOINT, load_controller, save_controller
from nesyctl.controller.model import ControllerConfig, DeltaController

__all__ = ["DEFAULT_CHECKPOINT", "ControllerConfig", "DeltaController", "load_controller", "save_controller"]
