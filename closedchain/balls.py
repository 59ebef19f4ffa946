"""Ball joints modelled as three revolutes, and how near their lock a configuration is.

URDF has no spherical joint, so descriptions model one as three revolutes with one origin
and orthogonal axes (:func:`closedchain.idle.ball_groups`). Like any three Euler angles
they lock where the first axis (fixed in the parent) and the last (fixed in the child)
meet: there the middle angle is ±90° and only the sum or difference of the other two
matters. Every configuration of that lock is singular *in these coordinates* -- a fibre of
the two outer angles runs through it, so H loses rank -- and a scan reports a whole sheet
of such configurations as singularities of the mechanism, though the robot itself is
regular there. The remedy is the description's: order the axes so that the lock lies
outside the workspace (the Delta's first version locked 3° from its nominal pose:
``models/delta/README.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .idle import ball_groups, revolute_axis
from .mechanism import Mechanism

#: ``closedchain info`` warns when a ball joint at the nominal pose is nearer its lock
#: than this [rad] (10°).
LOCK_WARNING = math.radians(10.0)


@dataclass(frozen=True)
class BallLock:
    """A ball joint's three revolutes and their distance from the lock.

    Attributes:
        joints: The three joint names, parent first.
        margin: 90° − |middle angle| [rad]: the angle between the first and last axes'
            directions (0 at the lock).
    """

    joints: tuple[str, str, str]
    margin: float


def ball_triples(mech: Mechanism) -> list[tuple[int, int, int]]:
    """Pinocchio joint ids (grandparent, parent, child) of every three consecutive
    revolutes that :func:`closedchain.idle.ball_groups` puts in one ball joint."""
    group = ball_groups(mech)
    model = mech.model
    out = []
    for j in sorted(group):
        p = int(model.parents[j])
        g = int(model.parents[p]) if p > 0 else 0
        if p in group and g in group and g > 0:
            same = np.linalg.norm(model.jointPlacements[j].translation) \
                + np.linalg.norm(model.jointPlacements[p].translation)
            if same < 1e-12 * mech.length_scale:
                out.append((g, p, j))
    return out


def lock_margins(mech: Mechanism, q: np.ndarray) -> list[BallLock]:
    """Each ball joint's distance from its lock at the configuration ``q`` (``(nq,)``),
    nearest first."""
    triples = ball_triples(mech)
    if not triples:
        return []
    model, data = mech.model, mech.model.createData()
    pin.computeJointJacobians(model, data, q)
    out = []
    for g, p, j in triples:
        a, c = revolute_axis(model, data, g), revolute_axis(model, data, j)
        assert a is not None and c is not None  # ball_groups holds revolutes only
        cos = abs(float(a @ c)) / float(np.linalg.norm(a) * np.linalg.norm(c))
        out.append(BallLock((model.names[g], model.names[p], model.names[j]),
                            math.acos(min(1.0, cos))))
    return sorted(out, key=lambda b: b.margin)
