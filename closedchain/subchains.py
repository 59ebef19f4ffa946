"""Loops that close on their own joints (the legs of a parallel robot), and the assembly
modes they multiply.

A parallel robot's legs meet only at its platform. With the platform where it is, each leg
closes by its own joints, independently of the others, and any choice of one solution a
leg (an elbow up or down, a hip abducted one way or the other) closes the whole mechanism:
at one platform pose the assembly modes are the product of the legs' own. Random seeds do
not reach such products evenly: Solo-12 standing on its four feet has 4⁴ = 256 of them at
each body pose (each leg's hip abduction two ways, its knee two ways), and the cover of its
level slice z = 0.172 m (``roll``, ``pitch``, ``yaw`` held at 0) from random seeds reached
116 of them at resolution 8 and 224 at resolutions 16 and 24 (2026-12-24): the singular
curves on the sheets it missed were missed too.

A joint is *private* to a loop when its Jacobian columns are non-zero in that loop's rows
only: in none of the other loops' rows and none of the holds' (:class:`closedchain.holds.
HoldEquations`), measured at random configurations (structural zeros: Pinocchio's frame
Jacobians are exactly zero in the columns of joints that do not support the frame).
Holding every other coordinate, a loop is re-closed from random values of its private
joints (:func:`mode_products`), and each distinct solution of each loop is combined with
every other loop's. Solutions that put every body in the same place (a universal joint's
twin angles, the leg turned half a turn about itself) are one: a Gough–Stewart's six
legs would otherwise multiply each sheet 2⁵ times over.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .continuation import Equations, LoopSystem
from .idle import without_twins
from .mechanism import Mechanism

#: Random starts of a loop's private joints, per seed and loop.
GUESSES = 16
#: Products kept per seed at most (the first in the loops' order).
MAX_PRODUCTS = 1024
#: Two solutions of a loop closer than this (nondimensional joint space) are one.
SAME = 1e-5


@dataclass(frozen=True)
class SubChains:
    """The loops that have private joints, and those joints.

    Attributes:
        loops: Loop names, in the spec's order.
        private_v: Per loop, its private tangent coordinates (indices into ``v``).
        private_q: Per loop, their configuration entries (indices into ``q``).
    """

    loops: tuple[str, ...]
    private_v: tuple[np.ndarray, ...]
    private_q: tuple[np.ndarray, ...]

    @property
    def independent(self) -> bool:
        """Whether at least two loops close on joints of their own (else no products)."""
        return len(self.loops) >= 2


def sub_chains(mech: Mechanism, equations: Equations | None = None,
               held: Sequence[str] = (), samples: int = 3, seed: int = 0) -> SubChains:
    """The loops of ``mech`` with private joints (see the module docstring), the joints in
    ``held`` (by name) excluded, the holds ``equations`` counted as one more loop.

    Args:
        mech: The mechanism.
        equations: A slice's holds, solved with the loops.
        held: Joints kept at their values (a slice's held joint, fixed joints).
        samples: Random configurations the Jacobian's zero pattern is read at.
        seed: Their random seed.
    """
    rng = np.random.default_rng(seed)
    Z = np.array(mech.random_configurations(rng, samples))
    _, J = LoopSystem(mech, None, equations).evaluate_batch(Z)
    nz = (J != 0).any(axis=0)  # (rows, nv): which coordinates each equation depends on
    n_loop_rows = sum(lp.rows.stop - lp.rows.start for lp in mech.loops)
    held_v = np.zeros(mech.nv, dtype=bool)
    for name in held:
        j = mech.joint(name)
        held_v[j.idx_v:j.idx_v + j.nv] = True
    groups = [nz[lp.rows] for lp in mech.loops] + [nz[n_loop_rows:]]
    uses = np.array([g.any(axis=0) for g in groups])  # (loops + holds, nv)
    names, pv, pq = [], [], []
    for k, lp in enumerate(mech.loops):
        others = np.delete(uses, k, axis=0).any(axis=0)
        mine = uses[k] & ~others & ~held_v
        joints = [j for j in mech.joints if j.nv and mine[j.idx_v:j.idx_v + j.nv].all()]
        if not joints:
            continue
        names.append(lp.name)
        pv.append(np.array([v for j in joints for v in range(j.idx_v, j.idx_v + j.nv)]))
        pq.append(np.array([i for j in joints for i in range(j.idx_q, j.idx_q + j.nq)]))
    return SubChains(tuple(names), tuple(pv), tuple(pq))


def mode_products(mech: Mechanism, seeds: np.ndarray, chains: SubChains,
                  hold: Mapping[str, float], held: Sequence[str],
                  limits: Callable[[np.ndarray], bool] | None,
                  equations: Equations | None, rng: np.random.Generator,
                  guesses: int = GUESSES, cap: int = MAX_PRODUCTS) -> list[list[np.ndarray]]:
    """The assembly modes at each seed's shared coordinates: per seed, every combination of
    its loops' solutions (each loop re-closed by its private joints from ``guesses``
    random values, every other coordinate held), the seed itself first, at most ``cap``.

    Args:
        mech: The mechanism.
        seeds: Assembled configurations ``(S, nq)``.
        chains: :func:`sub_chains` of ``mech`` with these holds.
        hold: Joints set and held (by name) [rad or m].
        held: Joints also held at the seeds' values.
        limits: Joint limits to keep inside (a :class:`closedchain.scan.cover.JointLimits`)
            or ``None``.
        equations: The slice's holds.
        rng: Random values of the private joints.
        guesses: Random starts per seed and loop.
        cap: Products per seed at most.

    Returns:
        Per seed, its configurations ``(nq,)``: the seed, then the other products.
    """
    from .scan.cover import assemble_guesses  # (the scan's assembly of guesses)

    seeds = np.atleast_2d(seeds)
    S, K = len(seeds), len(chains.loops)
    if not S or K < 2:
        return [[q] for q in seeds]
    R = np.array(mech.random_configurations(rng, S * K * guesses)).reshape(S, K, guesses, -1)
    G = np.repeat(np.repeat(seeds[:, None, None, :], K, axis=1), guesses, axis=2)
    keep = np.ones((S, K, guesses, mech.nv), dtype=bool)
    for k, (qi, vi) in enumerate(zip(chains.private_q, chains.private_v, strict=True)):
        G[:, k, :, qi] = R[:, k, :, qi]
        keep[:, k, :, vi] = False
    Q, ok = assemble_guesses(mech, G.reshape(-1, mech.nq), hold, held, limits, equations,
                                keep.reshape(-1, mech.nv))
    Q, ok = Q.reshape(S, K, guesses, -1), ok.reshape(S, K, guesses)
    out: list[list[np.ndarray]] = []
    for s in range(S):
        options = []
        for k, qi in enumerate(chains.private_q):
            found = [seeds[s]]
            for q in Q[s, k][ok[s, k]]:
                if mech.row_distances(q, np.array(found)).min() > SAME:
                    found.append(q)
            options.append([f[qi] for f in without_twins(mech, found, SAME)])
        combos = itertools.islice(itertools.product(*options), cap)
        rows = []
        for combo in combos:
            q = seeds[s].copy()
            for qi, part in zip(chains.private_q, combo, strict=True):
                q[qi] = part
            rows.append(q)
        out.append(rows)
    return out


def seed_products(mech: Mechanism, seeds: Sequence[np.ndarray] | np.ndarray,
                  rng: np.random.Generator, *, equations: Equations | None,
                  fixed: Mapping[str, float], held: Sequence[str],
                  limits: Callable[[np.ndarray], bool] | None) -> list[list[np.ndarray]]:
    """:func:`mode_products` at each seed, the loops' own joints found with these holds
    (:func:`sub_chains`: ``equations``, and the joints ``fixed`` and ``held`` kept); each
    seed alone where fewer than two loops close on joints of their own. The random values
    are drawn from a stream of their own, taken from ``rng`` only where there are products
    to form, so that a mechanism without them draws as before."""
    chains = sub_chains(mech, equations, held=[*held, *fixed])
    if not chains.independent or not len(seeds):
        return [[q] for q in seeds]
    prng = np.random.default_rng(rng.integers(2**63))
    return mode_products(mech, np.asarray(seeds), chains, fixed, held, limits, equations, prng)
