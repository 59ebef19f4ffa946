"""Why a mechanism cannot be assembled: which loops cannot close, and how well each does.

When no starting guess closes all the loops (:func:`closedchain.classify.generic_ranks`),
each loop is solved on its own (the others ignored) from the same guesses: a loop that
cannot close even then is named with its best residual; a weld (or revolute) loop that does
not close is tried as a point loop too, which tells a wrong frame orientation from frames
that cannot meet. When every loop closes on its own, they conflict: the residual of each at
the best assembly of all of them is reported.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .assembly import CLOSURE_TOL, assemble
from .constraints import kinematics
from .exceptions import LoopResidual, LoopsDoNotClose
from .loops import LoopType, loop_type
from .mechanism import Loop, Mechanism

#: Starting guesses each loop is solved from on its own.
GUESSES = 12


class LoopEquations:
    """One loop's equations (of its own type, or another: ``kind``) as extra equations for
    :func:`closedchain.assembly.assemble` (nondimensional: lengths divided by L)."""

    def __init__(self, mech: Mechanism, loop: Loop, kind: LoopType | None = None) -> None:
        self.mech = mech
        self.frames = loop.frame_ids
        self.kind = kind or loop.kind
        self.size = self.kind.size
        self.scale = np.ones(self.size)
        self.scale[list(self.kind.length_rows)] = 1.0 / mech.length_scale

    def residual(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        return self.evaluate(q)[0]

    def evaluate(self, q: np.ndarray, data: pin.Data | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        model, d = self.mech.model, self.mech.workspace()
        pin.computeJointJacobians(model, d, q)
        r, H = self.kind.evaluate(model, d, *self.frames)
        return r * self.scale, H * self.scale[:, None] / self.mech.v_scale[None, :]

    def physical(self, q: np.ndarray) -> float:
        """Norm of the loop's residual at ``q`` [m, rad]."""
        return float(np.linalg.norm(self.residual(q) / self.scale))


def best_alone(mech: Mechanism, eqs: LoopEquations, guesses: Sequence[np.ndarray]) -> float:
    """The smallest residual [m, rad] of one loop's equations solved on their own (the other
    loops ignored) from ``guesses``; it stops at the first that closes."""
    best = np.inf
    for g in guesses:
        res = assemble(mech, g, extra=eqs, loops=False, max_iter=100)
        best = min(best, eqs.physical(res.q))
        if res.scaled_residual <= CLOSURE_TOL:
            break
    return float(best)


def cannot_assemble(mech: Mechanism, guesses: Sequence[np.ndarray], best_q: np.ndarray,
                    best_residual: float) -> LoopsDoNotClose:
    """The error for a mechanism none of ``guesses`` assembled, naming the loops that cannot
    close (see the module docstring).

    Args:
        mech: The mechanism.
        guesses: The starting guesses that were tried.
        best_q: The configuration of the best assembly attempt (all loops).
        best_residual: Its residual [m, rad].
    """
    tol = CLOSURE_TOL * mech.length_scale
    at_best = kinematics(mech, best_q).residual
    out = []
    for lp in mech.loops:
        eqs = LoopEquations(mech, lp)
        alone = best_alone(mech, eqs, guesses[:GUESSES])
        as_point = None
        if alone > tol and lp.type != "point":
            point = LoopEquations(mech, lp, loop_type("point"))
            as_point = best_alone(mech, point, guesses[:GUESSES]) <= tol
        out.append(LoopResidual(lp.name, lp.type, alone,
                                float(np.linalg.norm(at_best[lp.rows])), tol, as_point))
    return LoopsDoNotClose(mech.name, len(guesses), best_residual, out)
