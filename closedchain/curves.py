"""The cover's samples ordered along its curves, for work done on every curve at once.

A cover stores its samples with the id of the curve each lies on; a curve's samples are in
its order along the curve, but curves may interleave. :func:`curve_order` sorts them by
curve once (stably: each curve's samples keep their order) and says where each curve
starts and how long it is, so that neighbours along a curve, the edges between them and
per-curve counts are found with a few array operations instead of a loop over curves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CurveOrder:
    """Samples by curve.

    Attributes:
        order: Sample indices ``(n,)``, by curve id, each curve's in sample order.
        ids: The curve ids ``(k,)``, ascending.
        start: Where each curve's samples start in ``order`` ``(k,)``.
        length: Each curve's number of samples ``(k,)``.
    """

    order: np.ndarray
    ids: np.ndarray
    start: np.ndarray
    length: np.ndarray

    @property
    def last(self) -> np.ndarray:
        """Where each curve's samples end in ``order`` (its last sample) ``(k,)``."""
        return self.start + self.length - 1

    def members(self, k: int) -> np.ndarray:
        """The sample indices of the ``k``-th curve, in order."""
        return self.order[self.start[k]:self.start[k] + self.length[k]]


def curve_order(curve: np.ndarray) -> CurveOrder:
    """:class:`CurveOrder` of samples with curve ids ``curve`` ``(n,)``."""
    curve = np.asarray(curve)
    if not len(curve):
        empty = np.zeros(0, dtype=int)
        return CurveOrder(empty, np.zeros(0, dtype=curve.dtype), empty, empty)
    order = np.argsort(curve, kind="stable")
    c = curve[order]
    start = np.flatnonzero(np.concatenate([[True], c[1:] != c[:-1]]))
    return CurveOrder(order, c[start], start, np.diff(np.append(start, len(c))))
