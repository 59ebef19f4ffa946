"""The cover: every branch of the configuration space, traced by continuation.

* mobility 1 -- the C-space is a set of curves. Each is traced from assembled random seeds
  until it closes or ends (:func:`cover_curves`); at every refined bifurcation point the
  tangent cone gives the other branches, traced too (:func:`add_bifurcation_branches`).
* mobility 2 -- the C-space is a surface, cut into slices by holding one joint (the first
  actuated one) on a grid; each slice is a curve traced on all its branches, seeded from
  random guesses and from the previous slice (:func:`cover_slices`). Folds of the actuator
  projection are ordinary turning points of the slices, so every sheet is covered.
* mobility ≥ 3 -- sampling: random guesses projected onto the loops (:func:`cover_samples`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from .. import linalg
from ..assembly import assemble, assemble_nominal
from ..classify import GenericRanks
from ..constraints import kinematics_batch
from ..continuation import Curve, Equations, LoopSystem, newton, tangent, trace
from ..mechanism import Mechanism
from ..progress import progress_bar
from ..singular import tangent_cone

Limits = Callable[[np.ndarray], bool]


def tangent_frames(mech: Mechanism, sysm: LoopSystem, curve: Curve, held_v: np.ndarray | None,
            H: np.ndarray, rank_h: int) -> np.ndarray:
    """Continuously oriented tangent frames T (nv × m) of the C-space along a curve."""
    n = len(curve.points)
    t = np.array([sysm.full_tangent(x) for x in curve.tangents])
    if held_v is None or len(held_v) == 0:
        return t[:, :, None]
    vt = np.linalg.svd(H, full_matrices=True)[2]
    N = linalg.null_space(vt, rank_h)  # (n, nv, m) null space bases
    out = np.empty((n, mech.nv, 2))
    for i in range(n):
        # the other frame vector: the component of null(H) orthogonal to the slice tangent,
        # oriented so that the held coordinate increases along it
        Ni = N[i]
        c = Ni.T @ t[i]
        rest = Ni @ (np.eye(Ni.shape[1]) - np.outer(c, c))  # null(H) without the tangent
        u = rest[:, np.argmax(np.linalg.norm(rest, axis=0))]
        u = u - t[i] * (t[i] @ u)
        u /= np.linalg.norm(u)
        if u[held_v[0]] < 0:
            u = -u
        out[i, :, 0] = t[i]
        out[i, :, 1] = u
    return out


class CoverBuilder:
    """Accumulates traced curves: samples, their tangent frames, curve ids."""

    def __init__(self, mech: Mechanism) -> None:
        self.mech = mech
        self.q: list[np.ndarray] = []
        self.frames: list[np.ndarray] = []
        self.curve: list[int] = []
        self.closed: dict[int, bool] = {}
        self.ends: dict[int, str] = {}
        self.n_curves = 0

    def add(self, Q: np.ndarray, T: np.ndarray, closed: bool, end: str = "") -> None:
        """Add one curve: samples ``(n, nq)``, tangent frames ``(n, nv, m)``, and why its
        tracing ended (:attr:`closedchain.continuation.Curve.end`, ``"bwd/fwd"`` for a
        curve traced both ways)."""
        cid = self.n_curves
        self.n_curves += 1
        self.q += list(Q)
        self.frames += list(T)
        self.curve += [cid] * len(Q)
        self.closed[cid] = closed
        self.ends[cid] = end

    def near(self, q: np.ndarray, radius: float, since: int = 0) -> bool:
        """Whether a sample from index ``since`` on lies within ``radius`` of ``q``."""
        if len(self.q) <= since:
            return False
        return bool(self.mech.distances(q, np.array(self.q[since:])).min() < radius)


def trace_both(mech: Mechanism, sysm: LoopSystem, q: np.ndarray, h: float,
                limits: Limits | None) -> Curve:
    """Trace the curve through q in both directions and join them into one ordered curve."""
    t0 = tangent(sysm, q)
    fwd = trace(sysm, q, t0, h=h, in_limits=limits)
    if fwd.closed:
        return fwd
    bwd = trace(sysm, q, -t0, h=h, in_limits=limits)
    out = Curve()
    out.points = bwd.points[:0:-1] + fwd.points
    out.tangents = [-t for t in bwd.tangents[:0:-1]] + fwd.tangents
    out.end = f"{bwd.end}/{fwd.end}"
    return out


def add_curve(cov: CoverBuilder, mech: Mechanism, sysm: LoopSystem, curve: Curve,
               held_v: np.ndarray | None, generic: GenericRanks) -> None:
    """Add a traced curve to the cover with its continuously oriented tangent frames (of
    the C-space: on a held slice, bases of null(H) aligned from sample to sample)."""
    Q = np.array(curve.points)
    k = kinematics_batch(mech, Q, scaled=True)
    if sysm.extra is not None:
        T = aligned_null_spaces(k.H, generic.constraint)
    else:
        T = tangent_frames(mech, sysm, curve, held_v, k.H, generic.constraint)
    cov.add(Q, T, curve.closed, curve.end)


def aligned_null_spaces(H: np.ndarray, rank: int) -> np.ndarray:
    """Bases of null(H) along a curve (shape ``(n, nv, nv - rank)``), each rotated onto the
    previous one (orthogonal Procrustes), so determinants built on them change sign only
    where the matrix really loses rank."""
    vt = np.linalg.svd(H, full_matrices=True)[2]
    T = linalg.null_space(vt, rank).copy()
    for i in range(1, len(T)):
        U, _, Vt = np.linalg.svd(T[i].T @ T[i - 1])
        T[i] = T[i] @ (U @ Vt)
    return T


def seeds(mech: Mechanism, rng: np.random.Generator, n: int,
          hold: Mapping[str, float] | None, extra: Sequence[np.ndarray] = (),
          limits: Limits | None = None, equations: Equations | None = None
          ) -> list[np.ndarray]:
    """Assembled configurations from random guesses (the joints in ``hold``, by name, set and
    held; ``equations`` -- a slice's holds -- solved with the loops), inside the joint
    limits when ``limits`` is given."""
    out = []
    hold = hold or {}
    for g in [*extra, *[mech.random_configuration(rng) for _ in range(n)]]:
        if hold:
            g = mech.q_from_values(hold, "scan", require_all=False, base=g)
        res = assemble(mech, g, hold=list(hold), max_iter=60 if equations is None else 100,
                       extra=equations)
        if res.is_closed() and (limits is None or limits(res.q)):
            out.append(res.q)
    return out


def set_joint(mech: Mechanism, q: np.ndarray, name: str, value: float) -> np.ndarray:
    """``q`` with joint ``name`` set to ``value`` [rad or m]."""
    return mech.q_from_values({name: value}, "scan", require_all=False, base=q)


#: Values per joint of the held-joint seeds (multiples of π/6: collinear links included).
HELD_GRID = 12


def seed_joints(mech: Mechanism) -> list[str]:
    """The 1-DoF joints worth holding for seeds: the actuated ones and those on the end
    effector's chain to the base (a branch on which one of them is constant -- an actuator
    locked while the mechanism moves, an output locked while the crank turns -- has no
    sign change or minimum along other branches, and random guesses rarely land on it)."""
    names = [j.name for j in mech.joints if j.actuated and j.nv == 1]
    if mech.ee_frame_id is not None:
        chain = set(mech.model.supports[mech.model.frames[mech.ee_frame_id].parentJoint])
        names += [j.name for j in mech.joints if j.id in chain and j.nv == 1
                  and j.name not in names]
    return names


def held_joint_seeds(mech: Mechanism, rng: np.random.Generator, limits: Limits | None,
                     n: int = HELD_GRID) -> list[np.ndarray]:
    """Assembled seeds with each of :func:`seed_joints` held at ``n`` grid values."""
    out: list[np.ndarray] = []
    for name in seed_joints(mech):
        j = mech.joint(name)
        if j.limited:
            grid = np.linspace(j.lower, j.upper, n)
        elif j.is_angle:
            grid = np.linspace(-math.pi, math.pi, n, endpoint=False)
        else:
            grid = np.linspace(-2 * mech.length_scale, 2 * mech.length_scale, n)
        for c in grid:
            out += seeds(mech, rng, 1, {name: float(c)}, (), limits)
    return out


def cover_curves(mech: Mechanism, generic: GenericRanks, rng: np.random.Generator, h: float,
                 limits: Limits | None, n_seeds: int, *, fixed: Mapping[str, float] | None = None,
                 equations: Equations | None = None) -> CoverBuilder:
    """Mobility 1 (or a slice of mobility 1: ``fixed`` joint values and ``equations``
    held): trace every branch of the curve, from random seeds and then, without holds, from
    :func:`held_joint_seeds` (drawn from their own stream, so that a branch they add is the
    only change they make)."""
    cov = CoverBuilder(mech)
    sysm = LoopSystem(mech, extra=equations)
    start = [assemble_nominal(mech).q]
    pending = seeds(mech, rng, n_seeds, fixed, start, limits, equations)
    hold_rng = np.random.default_rng(rng.integers(2**63))
    if equations is None:
        pending += held_joint_seeds(mech, hold_rng, limits)
    for q in pending:
        if not cov.near(q, 1.5 * h):
            add_curve(cov, mech, sysm, trace_both(mech, sysm, q, h, limits), None, generic)
    return cov


def cover_slices(mech: Mechanism, generic: GenericRanks, rng: np.random.Generator, h: float,
                 limits: Limits | None, n_slices: int, n_seeds: int, quiet: bool, *,
                 fixed: Mapping[str, float] | None = None, equations: Equations | None = None
                 ) -> tuple[CoverBuilder, str]:
    """Mobility 2 (or a slice of mobility 2: ``fixed`` joint values and ``equations``
    held): slices at a grid of one more joint, each traced on all its branches."""
    fixed = dict(fixed or {})
    free = [j for j in mech.joints if j.nv == 1 and j.name not in fixed]
    slice_joint = next((j for j in free if j.actuated), free[0])
    if slice_joint.limited:
        grid = np.linspace(slice_joint.lower, slice_joint.upper, n_slices)
    else:
        grid = np.linspace(-math.pi, math.pi, n_slices, endpoint=False)
    held_v = np.array([slice_joint.idx_v])
    sysm = LoopSystem(mech, held_v, equations)
    cov = CoverBuilder(mech)
    bar = progress_bar(n_slices, "scan: slices", "slice", quiet=quiet)
    nominal = assemble_nominal(mech).q
    carry: list[np.ndarray] = [nominal]
    for c in grid:
        since = len(cov.q)
        # on a held slice, a slice with nothing carried over is seeded from the nominal pose
        # again: with several pose coordinates held random guesses rarely close, and one
        # empty slice would leave every later one to them
        start = [nominal] if equations is not None and not carry else carry
        extra = [set_joint(mech, q, slice_joint.name, float(c)) for q in start]
        found = seeds(mech, rng, n_seeds, {**fixed, slice_joint.name: float(c)}, extra, limits,
                      equations)
        new_carry = []
        for q in found:
            if cov.near(q, 1.5 * h, since):
                continue
            curve = trace_both(mech, sysm, q, h, limits)
            add_curve(cov, mech, sysm, curve, held_v, generic)
            new_carry += curve.points[:: max(1, len(curve.points) // 6)]
        carry = new_carry
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return cov, slice_joint.name


def cover_samples(mech: Mechanism, rng: np.random.Generator, n: int, limits: Limits | None,
                  mobility: int) -> CoverBuilder:
    """Mobility ≥ 3: ``n`` random guesses (and the nominal pose) projected onto the loops."""
    cov = CoverBuilder(mech)
    for q in seeds(mech, rng, n, None, [mech.nominal()], limits):
        cov.add(np.array([q]), np.zeros((1, mech.nv, mobility)), False)
    return cov


def add_bifurcation_branches(cov: CoverBuilder, mech: Mechanism, generic: GenericRanks,
                             points: Sequence[np.ndarray], h: float, limits: Limits | None,
                             tol: float) -> int:
    """Mobility 1: trace the other branches through refined C-space singular points.

    Each branch leaves along a ray of the tangent cone (the second-order condition,
    :func:`closedchain.singular.tangent_cone`). Where that cone is degenerate (a
    higher-order point) or misses a branch, seeds on a small sphere around the point in
    null(H), projected onto the loops, find it. A seed whose point is already covered is on
    a branch known already.

    Returns:
        How many curves were added.
    """
    sysm = LoopSystem(mech)
    before = cov.n_curves
    for qs in points:
        starts = [mech.integrate(qs, 2 * h * v / mech.v_scale)
                  for v in tangent_cone(mech, qs, generic, tol=tol)]
        starts += [mech.integrate(qs, 3 * h * v / mech.v_scale)
                   for v in sphere_directions(mech, qs, generic, tol)]
        for q0 in starts:
            qn, _, ok = newton(sysm, q0)
            if not ok or mech.distance(qs, qn) < 0.5 * h or (limits is not None
                                                              and not limits(qn)):
                continue  # back at the singular point itself, or outside the limits
            if not cov.near(qn, 1.0 * h):
                add_curve(cov, mech, sysm, trace_both(mech, sysm, qn, h, limits), None, generic)
    return cov.n_curves - before


def sphere_directions(mech: Mechanism, q: np.ndarray, generic: GenericRanks, tol: float,
                      per_dimension: int = 8) -> list[np.ndarray]:
    """Unit directions (nondimensional) spread over the unit sphere of null(H(q)) at a
    singular point: ``per_dimension`` per dimension of null(H), deterministic."""
    H = kinematics_batch(mech, q[None], scaled=True).H[0]
    _, s, vt = np.linalg.svd(H, full_matrices=True)
    rank = int(linalg.rank(s[None], tol)[0])
    N = vt[rank:].T
    k = N.shape[1]
    if k <= generic.mobility:
        return []
    n = per_dimension * k
    if k == 2:
        a = np.linspace(0, 2 * math.pi, n, endpoint=False)
        A = np.column_stack([np.cos(a), np.sin(a)])
    else:  # a Fibonacci-like spread from a fixed seed
        A = np.random.default_rng(0).normal(size=(n, k))
        A /= np.linalg.norm(A, axis=1, keepdims=True)
    return [N @ x for x in A]


def branches_through(cov: CoverBuilder, mech: Mechanism, q: np.ndarray, radius: float
                     ) -> int:
    """How many traced branches pass within ``radius`` of ``q``: the distinct tangent lines
    (directions up to sign) of the cover samples there (mobility 1)."""
    if not cov.q:
        return 0
    near = np.nonzero(mech.distances(q, np.array(cov.q)) < radius)[0]
    lines: list[np.ndarray] = []
    for i in near.tolist():
        t = cov.frames[i][:, 0]
        if not any(abs(float(t @ u)) > 0.9 for u in lines):
            lines.append(t)
    return len(lines)
