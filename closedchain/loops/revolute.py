"""``revolute``: origins coincide and the z axes are aligned (a hinge cut), 5 equations.

r = (p_A − p_B, x_A·z_B, y_A·z_B); the angular rows' rates are (ω_A − ω_B)·(x_A × z_B) and
(ω_A − ω_B)·(y_A × z_B) with world angular velocities (LOCAL_WORLD_ALIGNED Jacobians).
"""

from __future__ import annotations

import numpy as np

from .base import FrameBatch, LoopType, register


@register
class Revolute(LoopType):
    name = "revolute"
    size = 5
    length_rows = (0, 1, 2)
    summary = "origins coincide, z axes aligned (5 equations)"

    def residual_batch(self, A: FrameBatch, B: FrameBatch) -> np.ndarray:
        assert A.R is not None and B.R is not None
        zb = B.R[:, :, 2]
        return np.concatenate([A.p - B.p, np.einsum("kij,ki->kj", A.R[:, :, :2], zb)], axis=1)

    def evaluate_batch(self, A: FrameBatch, B: FrameBatch) -> tuple[np.ndarray, np.ndarray]:
        assert A.J is not None and B.J is not None and A.R is not None and B.R is not None
        zb = B.R[:, :, 2]
        dw = A.J[:, 3:] - B.J[:, 3:]
        ax = np.cross(np.moveaxis(A.R[:, :, :2], 2, 1), zb[:, None, :])  # (K, 2, 3)
        H = np.concatenate([A.J[:, :3] - B.J[:, :3], ax @ dw], axis=1)
        return self.residual_batch(A, B), H
