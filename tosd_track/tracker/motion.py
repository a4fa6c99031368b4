"""Kalman motion model of the target: constant velocity on the centre, random walk on log-scale."""

from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter

__all__ = ["MotionModel"]


class MotionModel:
    """filterpy Kalman filter over ``[cx, cy, vx, vy, log_s]`` (pixels, pixels/frame).

    Noise is scaled by the target's size so that one configuration fits small and large targets.
    ``velocity_decay`` damps the velocity each frame (tracking benchmarks move erratically; a
    pure constant-velocity model overshoots after every stop).
    """

    def __init__(
        self,
        cx: float,
        cy: float,
        size: float,
        velocity_decay: float,
        process_noise: float,
        measurement_noise: float,
        scale_noise: float,
    ) -> None:
        kf = KalmanFilter(dim_x=5, dim_z=3)
        d = velocity_decay
        kf.F = np.array(
            [[1, 0, 1, 0, 0], [0, 1, 0, 1, 0], [0, 0, d, 0, 0], [0, 0, 0, d, 0], [0, 0, 0, 0, 1]],
            dtype=float,
        )
        kf.H = np.array([[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 0, 0, 1]], dtype=float)
        q = (process_noise * size) ** 2
        kf.Q = np.diag([q, q, q, q, scale_noise**2])
        r = (measurement_noise * size) ** 2
        kf.R = np.diag([r, r, scale_noise**2])
        kf.P = np.diag([r, r, (0.2 * size) ** 2, (0.2 * size) ** 2, scale_noise**2])
        kf.x = np.array([cx, cy, 0.0, 0.0, 0.0])
        self.kf = kf

    def predict(self) -> tuple[float, float, float]:
        """Predicted ``(cx, cy, scale)``."""
        self.kf.predict()
        x = self.kf.x
        return float(x[0]), float(x[1]), float(np.exp(x[4]))

    def update(self, cx: float, cy: float, scale: float) -> None:
        self.kf.update(np.array([cx, cy, np.log(scale)]))

    def restart(self, cx: float, cy: float) -> None:
        """Jump to ``(cx, cy)`` at rest (a target re-acquired away from where it was lost):
        the velocity is forgotten and the centre's uncertainty is that of a first frame."""
        x, P = self.kf.x, self.kf.P
        x[0], x[1], x[2], x[3] = cx, cy, 0.0, 0.0
        P[:4, :] = 0.0
        P[:, :4] = 0.0
        P[0, 0], P[1, 1] = self.kf.R[0, 0], self.kf.R[1, 1]
        P[2, 2] = P[3, 3] = 4 * self.kf.R[0, 0]

    @property
    def position_std(self) -> float:
        """Standard deviation of the centre (pixels), the larger axis."""
        return float(np.sqrt(max(self.kf.P[0, 0], self.kf.P[1, 1])))

    @property
    def state(self) -> tuple[float, float, float]:
        x = self.kf.x
        return float(x[0]), float(x[1]), float(np.exp(x[4]))
