"""Idle freedoms: motions of the configuration space that move nothing that matters.

A Gepetto cut carries a revolute on one axis on both sides (the two sides can spin together
about it), and a rod with a spherical joint modelled as three revolutes at each end spins
about its own axis. Those motions close the loops, so they are directions of the C-space
tangent T = null(H), and they inflate the mobility: Gepetto's 5-bar comes out as mobility 3,
the Gough-Stewart with S-S legs as 12.

Definition. At an assembled configuration q, a tangent direction v ∈ null(H(q)) is *idle*
when it moves

* no actuated joint (S_a v = 0),
* no end-effector output (J_e v = 0),
* no joint origin, loop point or end-effector point (the linear velocity of each),
* no joint axis (the rate ω × a of each joint's world axis direction), except the axes
  inside a ball joint modelled as two or three revolutes (consecutive, one origin,
  orthogonal axes: :func:`ball_groups`), which are internal to that joint.

The idle space is null([S_a; J_e; J_g] T) mapped by T, J_g stacking the geometry rates; its
dimension is generic (the minimum over assembled samples). The axis condition is what keeps
mechanisms whose joints all sit at one point from being flagged: a spherical 6R's links turn
about its centre without moving any joint origin, so a definition by points alone (the
issue's) flags every unactuated freedom of a spherical linkage; its joint axes move. A
Gepetto cut's spin turns a body about the axis of the two joints it sits between (neither
axis moves), and an S-S rod's spin moves only axes inside its ball joints.

Quotient. By default (spec ``idle = "quotient"``) each idle direction is removed by locking
one joint that it turns (at its nominal value): chosen by column pivoting on the idle basis
(the joint with the largest share), and accepted only when the locked joints' rows of the
idle basis stay well conditioned on every sample (so the lock is a section through every
idle orbit, not a new singularity). The locked mechanism's T is the quotient's: its mobility
is m − idle, and since an idle direction moves no actuated joint and no output, the ranks of
S_a T and J_e T, every singularity type and the manipulability are unchanged. ``idle =
"keep"`` turns this off.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .linalg import rank as _rank_of

if TYPE_CHECKING:
    from .mechanism import Mechanism

_LWA = pin.LOCAL_WORLD_ALIGNED
#: A locked joint's rows of the idle basis must keep this smallest singular value (relative).
WELL_CONDITIONED = 0.1
#: A joint "is moved" by an idle direction when its component exceeds this (unit basis).
MOVES = 1e-6


@dataclass(frozen=True)
class IdleFreedoms:
    """The idle freedoms of a mechanism (see the module docstring).

    Attributes:
        count: Generic dimension of the idle space.
        joints: Joints the idle directions turn, in configuration order.
        locked: Joints locked to quotient them out, and the values they are locked at
            [rad or m] (empty when ``idle = "keep"`` or when none were found).
        samples: Assembled configurations the dimension was measured on.
    """

    count: int
    joints: tuple[str, ...] = ()
    locked: dict[str, float] = field(default_factory=dict)
    samples: int = 0

    def to_json(self) -> dict[str, object]:
        return {"count": self.count, "joints": list(self.joints), "locked": dict(self.locked),
                "samples": self.samples}


NONE = IdleFreedoms(0)


def _axis(col: np.ndarray) -> np.ndarray:
    """A 1-DoF joint's unit axis from its Jacobian column (ω, v stacked as Pinocchio's
    (v, ω)): ω for a revolute, v normalised for a prismatic (zero if the column is)."""
    if np.linalg.norm(col[3:]) > 0.5:
        return col[3:]
    n = float(np.linalg.norm(col[:3]))
    return col[:3] / n if n > 0 else col[:3]


def revolute_axis(model: pin.Model, data: pin.Data, jid: int) -> np.ndarray | None:
    """The world direction of joint ``jid``'s axis (``data`` after
    ``computeJointJacobians``), or ``None`` if it is not a revolute."""
    jm = model.joints[jid]
    if jm.nv != 1:
        return None
    col = pin.getJointJacobian(model, data, jid, _LWA)[:, jm.idx_v]
    return col[3:] if np.linalg.norm(col[3:]) > 0.5 else None  # revolutes only


def ball_groups(mech: Mechanism) -> set[int]:
    """Joint ids that belong to a spherical or universal joint modelled as revolutes: two or
    three consecutive revolutes (parent and child) with one origin and orthogonal axes (at
    the neutral configuration). Their own axes are internal to the ball joint."""
    model = mech.model
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    L = mech.length_scale
    out: set[int] = set()
    for jid in range(2, model.njoints):
        p = int(model.parents[jid])
        a = revolute_axis(model, data, jid)
        b = revolute_axis(model, data, p) if p > 0 else None
        if a is None or b is None:
            continue
        same = np.linalg.norm(data.oMi[jid].translation - data.oMi[p].translation) < 1e-9 * L
        if same and abs(float(a @ b)) < 1e-6:
            out.update((jid, p))
    return out


def _geometry_rows(mech: Mechanism, data: pin.Data, exempt: set[int]) -> np.ndarray:
    """Rates of the mechanism's geometry, stacked, nondimensional: the linear velocity of
    every joint origin, loop frame and end-effector frame (divided by the length scale) and
    the rate of every joint axis direction outside a ball group (ω × a) [rad/s]."""
    model = mech.model
    L = mech.length_scale
    rows = []
    for jid in range(1, model.njoints):
        J = pin.getJointJacobian(model, data, jid, _LWA)
        rows.append(J[:3] / L)
        jm = model.joints[jid]
        if jid not in exempt and jm.nv == 1:
            a = _axis(J[:, jm.idx_v])
            skew = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            rows.append(-skew @ J[3:])  # d(a)/dt = ω × a
    fids = [fid for lp in mech.loops for fid in lp.frame_ids]
    if mech.ee_frame_id is not None:
        fids.append(mech.ee_frame_id)
    for fid in fids:
        rows.append(pin.getFrameJacobian(model, data, fid, _LWA)[:3] / L)
    return np.vstack(rows) / mech.v_scale[None, :]


def idle_basis(mech: Mechanism, q: np.ndarray, T: np.ndarray, tol: float,
               exempt: set[int]) -> np.ndarray:
    """Orthonormal basis (nondimensional velocities, shape ``(nv, k)``) of the idle space at
    an assembled ``q`` whose tangent basis is ``T`` (shape ``(nv, m)``, nondimensional);
    ``exempt``: the joints of ball groups (:func:`ball_groups`)."""
    model, data = mech.model, mech.workspace()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    blocks = [_geometry_rows(mech, data, exempt)]
    if len(mech.actuated_v):
        S = np.zeros((len(mech.actuated_v), mech.nv))
        S[np.arange(len(mech.actuated_v)), mech.actuated_v] = 1.0
        blocks.append(S)
    if mech.ee_frame_id is not None:
        J = pin.getFrameJacobian(model, data, mech.ee_frame_id, _LWA)[mech.ee_rows]
        blocks.append(J * mech.out_scale[:, None] / mech.v_scale[None, :])
    A = np.vstack(blocks) @ T
    _, s, vt = np.linalg.svd(A, full_matrices=True)
    r = int(_rank_of(s, tol, max(1.0, float(s[0]) if len(s) else 1.0)))
    return T @ vt[r:].T


def find_idle(mech: Mechanism, Q: np.ndarray, T: np.ndarray, tol: float
              ) -> tuple[int, list[np.ndarray]]:
    """Generic idle dimension over assembled configurations ``Q`` (rows) whose tangent bases
    are ``T`` (shape ``(n, nv, m)``, nondimensional), and the idle bases at each."""
    exempt = ball_groups(mech)
    bases = [idle_basis(mech, Q[i], T[i], tol, exempt) for i in range(len(Q))]
    return min(b.shape[1] for b in bases), bases


def choose_locks(mech: Mechanism, bases: list[np.ndarray], count: int) -> list[int] | None:
    """Velocity indices of 1-DoF unactuated joints to lock, one per idle direction.

    Candidates are taken nearest the base first (a leg's spin is best locked where it starts:
    an S-P-S leg's base revolute along the leg turns the leg alone, at every configuration,
    while a platform-side revolute's share of the spin varies and can vanish), then by their
    share of the idle basis; a candidate is kept when the locked joints' rows of the idle
    basis keep a smallest singular value above :data:`WELL_CONDITIONED` at every sample.
    ``None`` if no choice was found.
    """
    model = mech.model

    def depth(jid: int) -> int:
        d = 0
        while jid > 0:
            jid = int(model.parents[jid])
            d += 1
        return d

    cand = [j for j in mech.joints if j.nv == 1 and not j.actuated
            and j.kind in ("revolute", "continuous", "prismatic")]
    if not cand:
        return None
    idx = np.array([j.idx_v for j in cand])
    share = np.min([np.linalg.norm(b[idx, :], axis=1) for b in bases], axis=0)
    order = sorted(range(len(cand)), key=lambda c: (depth(cand[c].id), -share[c]))
    chosen: list[int] = []
    for c in order:
        if share[c] <= WELL_CONDITIONED:
            continue
        trial = [*chosen, int(idx[c])]
        if all(np.linalg.svd(b[trial, :], compute_uv=False)[-1] > WELL_CONDITIONED
               for b in bases):
            chosen = trial
            if len(chosen) == count:
                return chosen
    return None


def moved_joints(mech: Mechanism, bases: list[np.ndarray]) -> tuple[str, ...]:
    """Joints with a component in the idle space at some sample."""
    out = []
    for j in mech.joints:
        sl = slice(j.idx_v, j.idx_v + j.nv)
        if any(float(np.abs(b[sl]).max(initial=0.0)) > MOVES for b in bases if b.shape[1]):
            out.append(j.name)
    return tuple(out)


def lock_value(mech: Mechanism, name: str) -> float:
    """The value a joint is locked at: its nominal value (a continuous joint's as its angle
    in (−π, π])."""
    j, q = mech.joint(name), mech.nominal()
    return float(q[j.idx_q]) if j.nq == 1 else float(np.arctan2(q[j.idx_q + 1], q[j.idx_q]))


def _open_tree_candidates(mech: Mechanism, rng: np.random.Generator) -> bool:
    """Cheap necessary test: an idle direction is in null([J_g; S_a; J_e]) (the loops
    only remove more). Where that null space is trivial at two random configurations of the
    open tree, the mechanism has no idle freedom and no assembly is spent on the question."""
    eye = np.eye(mech.nv)
    exempt = ball_groups(mech)
    for _ in range(2):
        q = mech.random_configuration(rng)
        if idle_basis(mech, q, eye, 1e-9, exempt).shape[1] == 0:
            return False
    return True


def quotient_idle(mech: Mechanism, *, samples: int = 4, seed: int = 0,
                  tol: float = 1e-9) -> IdleFreedoms:
    """Find a mechanism's idle freedoms and, unless its spec says ``idle = "keep"``, the
    joints to lock to quotient them out.

    Args:
        mech: The mechanism (as built from its spec, nothing locked for idleness yet).
        samples: Assembled configurations to measure on.
        seed: Random seed.
        tol: Relative singular-value tolerance.
    """
    from .assembly import assemble

    rng = np.random.default_rng(seed)
    if not mech.loops or not _open_tree_candidates(mech, rng):
        return NONE
    closed: list[np.ndarray] = []
    for g in [mech.nominal(), *mech.random_configurations(rng, 6 * samples)]:
        res = assemble(mech, g)
        if res.is_closed():
            closed.append(res.q)
            if len(closed) == samples:
                break
    if not closed:
        return NONE  # cannot say; assembly problems are reported by the commands
    from .constraints import kinematics_batch
    from .linalg import null_space

    Q = np.array(closed)
    _, sH, vtH = np.linalg.svd(kinematics_batch(mech, Q, scaled=True).H, full_matrices=True)
    rank_h = int(_rank_of(sH, tol).max())
    count, bases = find_idle(mech, Q, null_space(vtH, rank_h), tol)
    if count == 0:
        return NONE
    # a special sample with more idle directions than generic keeps `count` of them (the
    # choice of locks is checked on every sample's subspace)
    bases = [b[:, :count] for b in bases]
    joints = moved_joints(mech, bases)
    if mech.spec.idle == "keep":
        return IdleFreedoms(count, joints, {}, len(closed))
    chosen = choose_locks(mech, bases, count)
    if chosen is None:
        return IdleFreedoms(count, joints, {}, len(closed))
    by_v = {j.idx_v: j.name for j in mech.joints}
    locked = {by_v[v]: lock_value(mech, by_v[v]) for v in sorted(chosen)}  # joint order
    return IdleFreedoms(count, joints, locked, len(closed))


def physical_signature(mech: Mechanism, Q: np.ndarray) -> np.ndarray:
    """What makes configurations physically different, one row per row of ``Q``
    (nondimensional): every joint origin and loop and end-effector frame position (divided
    by L), the end-effector frame's orientation, and every joint axis direction outside a
    ball joint modelled as revolutes (:func:`ball_groups`).

    Two joint configurations with equal signatures differ only inside ball joints: the twin
    angle solutions of a spherical joint as three revolutes (or a universal joint as two,
    with the leg it carries turned half a turn about itself) that carry every body to the
    same place. ``closedchain modes`` reports such twins once.
    """
    model = mech.model
    data = model.createData()
    axes = _local_axes(model, ball_groups(mech))
    L = mech.length_scale
    fids = [fid for lp in mech.loops for fid in lp.frame_ids]
    rows = []
    for q in np.atleast_2d(Q):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        parts = [data.oMi[jid].translation / L for jid in range(1, model.njoints)]
        parts += [data.oMi[jid].rotation @ a for jid, a in axes.items()]
        parts += [data.oMf[fid].translation / L for fid in fids]
        if mech.ee_frame_id is not None:
            M = data.oMf[mech.ee_frame_id]
            parts += [M.translation / L, M.rotation.ravel()]
        rows.append(np.concatenate(parts))
    return np.array(rows)


def without_twins(mech: Mechanism, found: Sequence[np.ndarray], tol: float
                  ) -> list[np.ndarray]:
    """The first of each set of ``found`` with one :func:`physical_signature` (to ``tol``,
    the largest difference): the same bodies in the same places, differing only inside
    ball joints modelled as revolutes (a universal joint's twin angles turn the leg it
    carries half a turn about itself). The kept configurations are ``found``'s own."""
    if len(found) < 2:
        return list(found)
    S = physical_signature(mech, np.array(found))
    kept: list[int] = []
    for i in range(len(S)):
        if not kept or np.abs(S[kept] - S[i]).max(axis=1).min() >= tol:
            kept.append(i)
    return [found[i] for i in kept]


def _local_axes(model: pin.Model, exempt: set[int]) -> dict[int, np.ndarray]:
    """Each 1-DoF joint's axis in its own frame (revolute: ω, prismatic: v), but those of
    ``exempt`` joints."""
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    out = {}
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        if jid in exempt or jm.nv != 1:
            continue
        a = _axis(pin.getJointJacobian(model, data, jid, pin.LOCAL)[:, jm.idx_v])
        if np.linalg.norm(a) > 0:
            out[jid] = a
    return out
