"""Sensor wrappers (Gymnasium ``ObservationWrapper``s): what the policy sees instead of the true state.

Each is its own small module, as Gymnasium's wrappers are: Gaussian noise, a constant bias, quantization,
dropped observations, and the camera image (control from pixels). ``SensorConfig`` composes them. Success,
distance and reward are always those of the true state (the environment computes them); the wrappers put
the true state into ``info["true_state"]`` and show the policy only the wrapped observation.
"""

from nesyctl.wrappers.base import TRUE_STATE_KEY, SensorWrapper
from nesyctl.wrappers.bias import BiasObservation
from nesyctl.wrappers.dropout import DropoutObservation
from nesyctl.wrappers.noise import GaussianNoiseObservation
from nesyctl.wrappers.pixels import PixelObservation, camera_image
from nesyctl.wrappers.quantize import QuantizeObservation
from nesyctl.wrappers.sensor import OBSERVATIONS, SensorConfig

__all__ = ["OBSERVATIONS", "TRUE_STATE_KEY", "BiasObservation", "DropoutObservation", "GaussianNoiseObservation",
           "PixelObservation", "QuantizeObservation", "SensorConfig", "SensorWrapper", "camera_image"]
