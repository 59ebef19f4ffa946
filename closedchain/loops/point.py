"""``point``: the origins of A and B coincide (a spherical joint cut), 3 equations.

r = p_A − p_B (world) [m];  H = J_A,lin − J_B,lin (LOCAL_WORLD_ALIGNED frame Jacobians);
its derivatives are the two frames' linear rows' (:mod:`closedchain.brackets`).
"""

from __future__ import annotations

import numpy as np

from ..brackets import directional_derivative, weighted_derivative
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

    def weighted_derivative_batch(self, A: FrameBatch, B: FrameBatch, u: np.ndarray,
                                  order: np.ndarray) -> np.ndarray:
        assert A.J is not None and B.J is not None
        return weighted_derivative(A.J, u, order) - weighted_derivative(B.J, u, order)

    def directional_derivative_batch(self, A: FrameBatch, B: FrameBatch, y: np.ndarray,
                                     order: np.ndarray) -> np.ndarray:
        assert A.J is not None and B.J is not None
        return (directional_derivative(A.J, y, order)
                - directional_derivative(B.J, y, order))[:, :3]
