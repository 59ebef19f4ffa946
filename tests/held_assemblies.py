"""Completeness of a mobility-2 cover, checked from outside it: random guesses closed on
the loops at the cover's held values of its slice joint must each lie near a cover
sample at that value."""

from __future__ import annotations

import math

import numpy as np

import closedchain as cc
from closedchain.holds import HoldEquations, joint_holds
from closedchain.scan.cover import JointLimits, assemble_guesses, set_joint, slice_grid


def far_assemblies(mech: cc.Mechanism, result: cc.ScanResult, n: int = 4000,
                   seed: int = 1, radius: float = 1.5) -> tuple[int, list[float]]:
    """``n`` random guesses, each with the cover's slice joint set to one of its held values
    (:func:`closedchain.scan.cover.slice_grid`), closed on the loops with that joint and
    ``result``'s holds kept, inside the joint limits: how many closed, and the distances
    [in steps h] of those farther than ``radius`` · h (the cover's own "reached" radius)
    from every cover sample at their held value."""
    joint = mech.joint(result.cover.slice_joint)
    grid = slice_grid(joint, result.options["resolution"])
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(grid), n)
    G = set_joint(mech, mech.random_configurations(rng, n), joint.name, grid[k])
    hold = list(result.hold)
    X, ok = assemble_guesses(mech, G, joint_holds(hold), [joint.name], JointLimits(mech),
                             HoldEquations(mech, hold) if hold else None)
    Q = np.asarray(result.cover.q)
    col = mech.coordinates(Q)[:, mech.joint_names.index(joint.name)]
    h = result.cover.step
    far = []
    for x, c in zip(X[ok], grid[k[ok]], strict=True):
        gap = col - c if joint.limited else np.angle(np.exp(1j * (col - c)))
        at = np.abs(gap) < 1e-9
        d = mech.distances(x, Q[at]).min() / h if at.any() else math.inf
        if d > radius:
            far.append(round(float(d), 2))
    return int(ok.sum()), far
