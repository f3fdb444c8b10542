"""State estimation for a noisy sensor: a Kalman filter (filterpy) whose known input is the policy's own move.

The state is x = (x_r, y_r, x_b, y_b), the paper's s (Eq. 1). Between two readings the red marker moves by
the displacement the policy commanded, clipped to the workspace as the environment clips it (Eq. 17-19), and
the blue marker stays where it is:

    predict   x <- clip(F x + B u),  F = I_4,  B = [I_2; 0],  u = commanded (dx, dy) in px
              P <- F P F' + Q,        Q = diag(q_r^2, q_r^2, q_b^2, q_b^2)
    update    x, P <- Kalman update with the reading z, H = I_4, R = r^2 I_4

so a static blue marker's estimate is the running mean of its readings (the error of N readings shrinks as
r / sqrt(N)), and red's estimate carries that averaging along its known motion. The process noise is small
but not zero (``process_std``): it absorbs the controller's sub-px deviations and a clipped move at a wall.

Two sensor faults are handled: a reading identical to the previous one is treated as a dropped frame and
skipped (with continuous noise an exact repeat is a stale frame; without noise, skipping it changes nothing),
and nan coordinates (a marker the camera could not see) are left out of the update, which then uses only the
visible marker's rows of H and R.

**The termination bit.** A filter alone makes the closed loop *worse* (measured: DL-only at sigma = 10 px goes
from SR 1.00 to 0.96): the controller aims 2 px past the goal line of the *estimate*, and once the estimate
has converged to within a few px of the line while the truth is a few px short, each step's correction is as
small as the estimate's error, and red creeps (raw readings, fresh noise at every step, dither out of it).
The way out uses the one bit the environment gives every agent: the episode has not terminated, so the goal
of the relation the policy just acted on does *not* hold. ``not_satisfied(relation)`` imposes that as the
inequality g(x) = sign * (x_red - x_blue) - m < 0 along the relation's axis, by the truncation method
(Simon and Simon, "Constrained Kalman filtering via density function truncation", 2010): the estimate's
Gaussian is truncated to g < 0, and its mean and covariance become those of the truncated density. A
constraint violated by more than ``gate_sigmas`` standard deviations is not applied: then the relation acted
on was not the task's (a wrong symbolic decision), and the bit says nothing about it.

    >>> estimator = KalmanEstimator(KalmanConfig(measurement_std=10.0))
    >>> estimate = estimator.update(noisy_observation)    # first call: initialise from the reading
    >>> estimator.predict(commanded_move_px)              # after the policy has acted
    >>> estimate = estimator.not_satisfied("right_of")    # next step: the episode still runs
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nesyctl import relations as rel
from nesyctl.errors import ConfigError
from nesyctl.relations import MARGIN_PX, WORKSPACE_SIZE

FILTERS = ("none", "kalman", "kalman-plain")  # kalman-plain: without the termination bit (for the ablation)
GATE_SIGMAS = 3.0  # a goal that seems to hold by more than this many std was not the task's goal
DEFAULT_PROCESS_STD_PX = 0.5  # per step: the controller's mean displacement error is 0.22 px (README)
BLUE_PROCESS_STD_PX = 1e-3  # blue is static; a tiny floor keeps P well conditioned


@dataclass(frozen=True)
class KalmanConfig:
    """The filter's noise model; ``measurement_std`` should match the sensor (``SensorConfig.measurement_std``)."""

    measurement_std: float = 1.0  # r: std of one reading of a coordinate, px
    process_std: float = DEFAULT_PROCESS_STD_PX  # q_r: std of red's deviation from the commanded move, px/step
    initial_std: float | None = None  # std of the first estimate; None: measurement_std
    skip_repeats: bool = True  # treat an exact repeat of the previous reading as a dropped frame
    use_termination: bool = True  # the episode still runs: impose "the goal does not hold" (not_satisfied)
    gate_sigmas: float = GATE_SIGMAS
    margin: float = MARGIN_PX  # m of the goal predicate
    workspace_size: float = WORKSPACE_SIZE

    def __post_init__(self) -> None:
        if not self.measurement_std > 0:
            raise ConfigError(f"measurement_std must be > 0 px, got {self.measurement_std}")
        if not self.process_std >= 0:
            raise ConfigError(f"process_std must be >= 0 px, got {self.process_std}")
        if self.initial_std is not None and not self.initial_std > 0:
            raise ConfigError(f"initial_std must be > 0 px, got {self.initial_std}")


class KalmanEstimator:
    """Filters (x_r, y_r, x_b, y_b) readings; call ``reset()`` at each episode start."""

    name = "kalman"

    def __init__(self, config: KalmanConfig | None = None) -> None:
        self.config = config or KalmanConfig()
        r2 = self.config.measurement_std ** 2
        self.R = np.eye(4) * r2
        self.H = np.eye(4)
        self.F = np.eye(4)
        self.B = np.vstack([np.eye(2), np.zeros((2, 2))])
        self.Q = np.diag([self.config.process_std ** 2] * 2 + [BLUE_PROCESS_STD_PX ** 2] * 2)
        self.x: np.ndarray | None = None
        self.P: np.ndarray | None = None
        self._last_reading: np.ndarray | None = None
        self.skipped = 0  # readings ignored as stale in this episode
        self.constrained = 0  # steps at which the termination bit moved the estimate

    def reset(self) -> None:
        self.x, self.P, self._last_reading, self.skipped, self.constrained = None, None, None, 0, 0

    def update(self, reading: np.ndarray) -> np.ndarray:
        """Fold one reading in and return the estimate the policy should act on (a copy)."""
        from filterpy.kalman import update

        z = np.asarray(reading, dtype=np.float64).reshape(4)
        seen = ~np.isnan(z)
        if self.x is None:
            if not seen.all():
                raise ConfigError("the first reading of an episode must show both markers")
            initial = self.config.initial_std or self.config.measurement_std
            self.x, self.P = z.copy(), np.eye(4) * initial ** 2
        elif self.config.skip_repeats and self._last_reading is not None and np.array_equal(
                z, self._last_reading, equal_nan=True):
            self.skipped += 1
        elif seen.any():
            rows = np.flatnonzero(seen)
            self.x, self.P = update(self.x, self.P, z[rows], self.R[np.ix_(rows, rows)], self.H[rows])
        self._last_reading = z
        return self.x.copy()

    def predict(self, move_px: np.ndarray) -> None:
        """Advance the estimate by the commanded red displacement (px), clipped to the workspace."""
        from filterpy.kalman import predict

        if self.x is None:
            return
        u = np.asarray(move_px, dtype=np.float64).reshape(2)
        self.x, self.P = predict(self.x, self.P, self.F, self.Q, u, self.B)
        self.x[:2] = np.clip(self.x[:2], 0.0, self.config.workspace_size)


    def not_satisfied(self, relation: str) -> np.ndarray:
        """Impose "the goal of ``relation`` does not hold" (the episode has not terminated); return the estimate."""
        if self.x is None or not self.config.use_termination or relation not in rel.RELATIONS:
            return self.x.copy() if self.x is not None else None
        axis, sign = rel.axis_and_sign(relation)
        a = np.zeros(4)
        a[axis], a[2 + axis] = sign, -sign
        gap = float(a @ self.x) - self.config.margin  # g(x) >= 0 means the estimate says the goal holds
        variance = float(a @ self.P @ a)
        alpha = gap / math.sqrt(variance)
        if alpha < -self.config.gate_sigmas or alpha > self.config.gate_sigmas:
            return self.x.copy()  # clearly unsatisfied already, or a relation that was not the task's
        inverse_mills = _normal_pdf(alpha) / _normal_cdf(-alpha)  # of the Gaussian truncated to g < 0
        mean = gap - math.sqrt(variance) * inverse_mills
        truncated_variance = variance * (1.0 - inverse_mills * (inverse_mills - alpha))
        gain = self.P @ a / variance
        self.x = self.x + gain * (mean - gap)
        self.P = self.P - np.outer(gain, gain) * (variance - truncated_variance)
        self.constrained += 1
        return self.x.copy()


def _normal_pdf(value: float) -> float:
    return math.exp(-0.5 * value * value) / math.sqrt(2.0 * math.pi)


def _normal_cdf(value: float) -> float:
    return 0.5 * math.erfc(-value / math.sqrt(2.0))


def make_estimator(name: str, measurement_std: float = 1.0) -> KalmanEstimator | None:
    """The estimator behind ``--filter NAME`` ("none": no estimator), tuned to the sensor's reading error."""
    if name not in FILTERS:
        raise ConfigError(f"unknown filter {name!r}; choose one of {', '.join(FILTERS)}")
    if name == "none":
        return None
    return KalmanEstimator(KalmanConfig(measurement_std=measurement_std, use_termination=name == "kalman"))
