"""``point``: the origins of A and B coincide (a spherical joint cut), 3 equations.

r = p_A − p_B (world) [m];  H = J_A,lin − J_B,lin (LOCAL_WORLD_ALIGNED frame Jacobians).
"""

from __future__ import annotations

import numpy as np

from .base import FrameBatch, LoopType, register


@register
class Point(LoopType):
    name = "point"
    size = 3
    length_rows = (0, 1, 2)
    summary = "the two frame origins coincide (3 equations)"
    orientation = False

    def residual_batch(self, A: FrameBatch, B: FrameBatch) -> np.ndarray:
        return A.p - B.p

    def evaluate_batch(self, A: FrameBatch, B: FrameBatch) -> tuple[np.ndarray, np.ndarray]:
        assert A.J is not None and B.J is not None
        return A.p - B.p, A.J[:, :3] - B.J[:, :3]
