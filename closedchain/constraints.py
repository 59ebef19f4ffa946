"""Loop-closure equations, the constraint Jacobian H and the end-effector Jacobian J_e.

Residuals and Jacobians are built from Pinocchio's frame placements and frame Jacobians
(``computeJointJacobians`` + ``getFrameJacobian``), so each Jacobian is the exact derivative
of its own residual along Pinocchio's ``integrate`` (tested against finite differences).
Each loop's rows come from its loop type (:mod:`closedchain.loops`: ``point``, ``weld``,
``revolute``); the end-effector rows are the spec's outputs of the LOCAL_WORLD_ALIGNED frame
Jacobian (world position rates [m/s], world angular velocity [rad/s]).

Rows that vanish identically (e.g. the z row of a planar mechanism) are kept: ranks are
always compared with the *generic* rank measured on the mechanism's own configuration space.

Batches: per configuration, Pinocchio places the joints and computes their world Jacobians
(``computeJointJacobians``) and the placements of the frames the loops and the end effector
use; everything else -- each frame's LOCAL_WORLD_ALIGNED Jacobian (the joint Jacobian's
columns on the frame's support, moved to the frame origin: v_p = v_O + ω × p), the loop
types' rows (:meth:`~closedchain.loops.base.LoopType.evaluate_batch`), scaling -- is numpy
over the whole batch. Mechanisms with mimic joints use Pinocchio's own frame Jacobians.
Rows of several mechanisms of one spec at other parameters (a sweep's designs merged in
lock-step) share one pass (:func:`kinematics_rows`): Pinocchio per row on its own
mechanism, the numpy work once, with each row's frame placements and scales.

Scaled ("nondimensional") versions divide lengths by the mechanism's characteristic length
(see :mod:`closedchain.mechanism`): ``H̃ = diag(r_scale) H diag(1/v_scale)``.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
import pinocchio as pin

from .brackets import (
    column_order,
    directional_derivative,
    exponential_joints,
    weighted_derivative,
)
from .loops.base import FrameBatch
from .mechanism import Mechanism

_LWA = pin.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Kinematics:
    """Loop residual and Jacobians at one configuration (or a batch: leading axis N).

    Attributes:
        residual: Loop residual, shape ``(nr,)`` [m, rad].
        H: Loop-constraint Jacobian, shape ``(nr, nv)``.
        J_e: End-effector Jacobian restricted to the spec's outputs, shape ``(n_out, nv)``
            (``(0, nv)`` without an end effector).
        end_effector: The end-effector frame's placements and full 6-row Jacobians (physical
            units, batched), ``None`` without an end effector.
    """

    residual: np.ndarray
    H: np.ndarray
    J_e: np.ndarray
    end_effector: FrameBatch | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class _Consts:
    """What a batch pass reads of a mechanism's parameters -- the moving frames' origins
    in their joints' frames (homogeneous) and the oriented ones' rotations, the fixed
    frames' placements, the scales -- as one mechanism's (no leading axis) or per row
    (leading axis K: rows of several mechanisms of one spec, :func:`kinematics_rows`)."""

    origin: np.ndarray
    rot: np.ndarray
    fixed_p: np.ndarray | None
    fixed_r: np.ndarray | None
    r_scale: np.ndarray
    v_scale: np.ndarray
    out_scale: np.ndarray

    @staticmethod
    def stack(consts: Sequence[_Consts]) -> _Consts:
        """Several mechanisms' constants, stacked (leading axis: the mechanism)."""
        out: list[Any] = [None if xs[0] is None else np.stack(xs) for xs in (
            [getattr(c, f.name) for c in consts] for f in fields(_Consts))]
        return _Consts(*out)

    def take(self, tags: np.ndarray) -> _Consts:
        """Of :meth:`stack`'s constants, row i gets mechanism ``tags[i]``'s."""
        out: list[Any] = [None if x is None else x.take(tags, axis=0)
                          for x in (getattr(self, f.name) for f in fields(_Consts))]
        return _Consts(*out)


class _Plan:
    """What one batch pass computes for a mechanism: the frames whose placements are read,
    their support columns, and the loops evaluated one configuration at a time."""

    def __init__(self, mech: Mechanism, all_oriented: bool = False) -> None:
        model = mech.model
        self.model = model
        fids = [f for lp in mech.loops if lp.kind.batched for f in lp.frame_ids]
        if mech.ee_frame_id is not None:
            fids.append(mech.ee_frame_id)
        # frames whose orientation something reads first (the end effector's: holds and
        # angular outputs), then those of position-only loop types: rotations and angular
        # Jacobian rows are computed for the first n_oriented frames only
        oriented = {f for lp in mech.loops if lp.kind.batched
                    and (lp.kind.orientation or all_oriented) for f in lp.frame_ids}
        if mech.ee_frame_id is not None:
            oriented.add(mech.ee_frame_id)
        fids = list(dict.fromkeys(fids))
        self.frames = [f for f in fids if f in oriented] + \
            [f for f in fids if f not in oriented]
        self.n_oriented = len(oriented)
        self.index = {f: i for i, f in enumerate(self.frames)}
        self.revision = mech.revision
        # each frame's placement is its parent joint's times a constant one: one read of
        # Pinocchio per distinct moving parent joint
        parents = [model.frames[f].parentJoint for f in self.frames]
        self.joints = [j for j in dict.fromkeys(parents) if j > 0]
        self.of_joint = np.array([self.joints.index(j) if j > 0 else -1 for j in parents],
                                 dtype=int)
        self.placement = np.array([model.frames[f].placement.homogeneous
                                   for f in self.frames]).reshape(-1, 4, 4)
        fixed = self.of_joint < 0
        #: Frames on the world body (constant placements), and the moving ones' joints.
        self.fixed = fixed if fixed.any() else None
        self.moving = np.flatnonzero(~fixed)
        self.moving_joint = self.of_joint[~fixed]
        self.moving_placement = self.placement[~fixed]
        #: the moving frames' origins in their joints' frames, homogeneous: (t, 1)
        self.moving_origin = self.moving_placement[:, :4, 3]
        self.moving_jid = np.array(self.joints, dtype=int)[self.moving_joint] \
            if len(self.joints) else np.zeros(0, dtype=int)
        #: how many of the moving frames are oriented ones (they come first)
        self.moving_oriented = int(np.searchsorted(self.moving, self.n_oriented))
        self.fixed_oriented = None if self.fixed is None else \
            np.flatnonzero(self.fixed[:self.n_oriented])
        masks = np.zeros((len(self.frames), model.nv))
        for i, f in enumerate(self.frames):
            for jid in model.supports[model.frames[f].parentJoint]:
                jm = model.joints[jid]
                if jid > 0 and jm.nv > 0:
                    masks[i, jm.idx_v:jm.idx_v + jm.nv] = 1.0
        self.masks = masks
        # the rows of the batch frame Jacobians (see _pass): 6 per oriented frame (linear,
        # angular), then 3 per other frame; each frame's linear rows start at offset[f]
        no, nf = self.n_oriented, len(self.frames)
        self.offset = np.array([6 * f if f < no else 6 * no + 3 * (f - no)
                                for f in range(nf)], dtype=int)
        self.jac_template = np.zeros((6 * no + 3 * (nf - no), 6))
        self.row_masks = np.zeros((len(self.jac_template), model.nv))
        for f in range(nf):
            o, k = self.offset[f], 6 if f < no else 3
            self.jac_template[o:o + k, :k] = np.eye(k)
            self.row_masks[o:o + k] = masks[f]
        # where -[p]x goes in each frame's linear rows (flat indices into a row block of
        # jac_template), from which coordinate of the flattened origins, with which sign
        dst, src, sign = [], [], []
        for f in range(nf):
            for row, col, c, sg in ((0, 4, 2, 1.0), (0, 5, 1, -1.0), (1, 3, 2, -1.0),
                                    (1, 5, 0, 1.0), (2, 3, 1, 1.0), (2, 4, 0, -1.0)):
                dst.append((self.offset[f] + row) * 6 + col)
                src.append(3 * f + c)
                sign.append(sg)
        self.cross_dst, self.cross_src = np.array(dst, dtype=int), np.array(src, dtype=int)
        self.cross_sign = np.array(sign)
        #: What the pass reads of the parameters (see _Consts).
        self.consts = _Consts(
            self.moving_origin, self.moving_placement[:self.moving_oriented, :3, :3],
            None if self.fixed is None else self.placement[self.fixed, :3, 3],
            None if self.fixed_oriented is None else
            self.placement[self.fixed_oriented, :3, :3],
            mech.r_scale, mech.v_scale, mech.out_scale)
        #: Pinocchio's own frame Jacobians (mimic joints share their leader's columns).
        self.exact = bool(mech.mimics)
        self.batched = [(lp, self.index[lp.frame_ids[0]], self.index[lp.frame_ids[1]])
                        for lp in mech.loops if lp.kind.batched]
        self.single = [lp for lp in mech.loops if not lp.kind.batched]
        self.ee = None if mech.ee_frame_id is None else self.index[mech.ee_frame_id]
        self.ee_rows = mech.ee_rows
        #: Equal for plans whose passes are laid out alike (one spec's designs): rows of
        #: several such mechanisms can share one pass (kinematics_rows).
        self.structure = (tuple(self.frames), self.n_oriented, model.njoints,
                          self.moving_jid.tobytes(), masks.tobytes(),
                          None if self.fixed is None else self.fixed.tobytes(),
                          tuple((lp.rows, ia, ib) for lp, ia, ib in self.batched), self.ee,
                          self.ee_rows.tobytes(), self.exact, bool(self.single))
        self._view: tuple[pin.Data, np.ndarray | None] | None = None
        #: With every frame oriented (the second-order plan): whether the loops' and the
        #: end effector's derivatives can come from brackets (no mimic joints, every joint
        #: an exponential one, every loop type second-order), and the column order they use.
        self.second_order = bool(all_oriented and not mech.mimics and not self.single
                                 and all(lp.kind.second_order for lp in mech.loops)
                                 and exponential_joints(model))
        self.order = column_order(model) if self.second_order else None

    def view(self, data: pin.Data) -> np.ndarray | None:
        """:func:`placement_view` of ``data`` (made once; the plan keeps ``data`` alive)."""
        if self._view is None or self._view[0] is not data:
            self._view = (data, placement_view(self.model, data))
        return self._view[1]


#: Batches of at most this many rows take Pinocchio's frame Jacobians row by row.
SMALL_BATCH = 4


def placement_view(model: pin.Model, data: pin.Data) -> np.ndarray | None:
    """All of ``data.oMi`` as one live array ``(njoints, 12)``: per joint its rotation
    column by column, then its translation -- the memory Pinocchio writes them to.

    Reading the placements a configuration needs is then one copy of this array instead
    of a Boost.Python conversion per joint (≈ 1.1 µs each: of a 3-RPR residual pass, 3.4
    of 4.3 µs a configuration). The layout (``pinocchio::SE3`` stored contiguously, 3 × 3
    column-major rotation then translation) is checked against Pinocchio's own
    conversions at two configurations; ``None`` where it does not hold (then the
    placements are read joint by joint). The view is valid while ``data`` lives: keep a
    reference to it with the view.
    """
    import ctypes

    n = model.njoints
    try:
        addr = data.oMi[0].rotation.__array_interface__["data"][0]
        if data.oMi[n - 1].rotation.__array_interface__["data"][0] != addr + 96 * (n - 1):
            return None
        view = np.ctypeslib.as_array((ctypes.c_double * (12 * n)).from_address(addr))
    except (AttributeError, KeyError, TypeError, ValueError):
        return None
    view = view.reshape(n, 12)
    for q in (pin.neutral(model), pin.randomConfiguration(model, -np.ones(model.nq),
                                                           np.ones(model.nq))):
        pin.forwardKinematics(model, data, q)
        for j in range(n):
            M = data.oMi[j]
            if not (np.array_equal(view[j, :9], M.rotation.reshape(-1, order="F"))
                    and np.array_equal(view[j, 9:], M.translation)):
                return None
    return view


def _placed(plan: _Plan, raw: np.ndarray, K: int, c: _Consts
            ) -> tuple[np.ndarray, np.ndarray]:
    """The frames' origins ``(K, nf, 3)`` and the oriented frames' rotations
    ``(K, n_oriented, 3, 3)`` from copies of :func:`placement_view` ``(K, njoints, 12)``:
    oMf = oMi · iMf for the moving frames (iMf from ``c``: one mechanism's or per row)."""
    nf, no, mo = len(plan.frames), plan.n_oriented, plan.moving_oriented
    sel = raw[:, plan.moving_jid].reshape(K, len(plan.moving), 4, 3)
    # column-major rotations: sel[k, f, c] is column c of the joint's R (c < 3) or its
    # translation p (c = 3), so the frame origin R t + p is p + Σ_c t_c R[:, c]: scaled
    # columns summed, not per-row small products (and the same rounding at every batch
    # size, so a row merged in lock-step gets the bits it gets alone)
    t = c.origin
    Pm = sel[:, :, 3] + sel[:, :, 0] * t[..., 0, None]
    Pm += sel[:, :, 1] * t[..., 1, None]
    Pm += sel[:, :, 2] * t[..., 2, None]
    Rj = np.swapaxes(sel[:, :mo, :3], -1, -2)  # each joint's R from its columns
    Rm = Rj @ c.rot
    if plan.fixed is None:  # every frame moves: no scatter
        return Pm, Rm
    P, R = np.empty((K, nf, 3)), np.empty((K, no, 3, 3))
    P[:, plan.fixed] = c.fixed_p
    R[:, plan.fixed_oriented] = c.fixed_r
    P[:, plan.moving] = Pm
    R[:, plan.moving[:mo]] = Rm
    return P, R


def _read_rows(model: pin.Model, data: pin.Data, view: np.ndarray, Q: np.ndarray,
               rows: Iterable[int], raw: np.ndarray, Jw: np.ndarray | None) -> None:
    """The hot path's Pinocchio work at ``rows`` of ``Q``: one call a configuration (the
    joints' world Jacobians into ``Jw``, or placements only where it is ``None``) and one
    copy of the live placements :func:`placement_view` ``view`` into ``raw``."""
    if Jw is not None:
        jac = pin.computeJointJacobians
        for i in rows:
            Jw[i] = jac(model, data, Q[i])
            raw[i] = view
    else:
        fk = pin.forwardKinematics
        for i in rows:
            fk(model, data, Q[i])
            raw[i] = view


def _frame_jacobians(plan: _Plan, P: np.ndarray, Jw: np.ndarray) -> np.ndarray:
    """The LOCAL_WORLD_ALIGNED frame Jacobians' rows (the layout of :func:`_pass`) from the
    joints' world Jacobians ``Jw`` ``(K, 6, nv)`` and the frame origins ``P``: each joint's
    columns on the frame's support moved to the frame origin (getFrameJacobian),
    v_p = v_O + ω × p = [I | -[p]×] (v_O; ω), and ω, all frames' rows in one stacked
    product (the oriented frames' 6 rows, the others' 3 linear ones: ``plan.offset``)."""
    K = len(Jw)
    A = np.empty((K, *plan.jac_template.shape))
    A[:] = plan.jac_template
    A.reshape(K, -1)[:, plan.cross_dst] = P.reshape(K, -1)[:, plan.cross_src] * plan.cross_sign
    J = A @ Jw
    J *= plan.row_masks
    return J


_PLANS: weakref.WeakKeyDictionary[Mechanism, _Plan] = weakref.WeakKeyDictionary()
#: The second-order passes' plans: every frame with its rotation and 6-row Jacobian.
_ORIENTED: weakref.WeakKeyDictionary[Mechanism, _Plan] = weakref.WeakKeyDictionary()


def _plan(mech: Mechanism, all_oriented: bool = False) -> _Plan:
    plans = _ORIENTED if all_oriented else _PLANS
    plan = plans.get(mech)
    if plan is None or plan.model is not mech.model or plan.revision != mech.revision:
        plan = plans[mech] = _Plan(mech, all_oriented)
    return plan


def _pass(mech: Mechanism, Q: np.ndarray, jacobians: bool, plan: _Plan | None = None
          ) -> tuple[_Plan, np.ndarray, np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """The per-configuration Pinocchio work of a batch.

    Returns:
        (plan, origins ``(K, nf, 3)``, rotations ``(K, n_oriented, 3, 3)``, the
        LOCAL_WORLD_ALIGNED frame Jacobians' rows ``(K, 6 n_oriented + 3 (nf - n_oriented),
        nv)`` (the oriented frames' 6 rows, then the others' 3 linear ones, from
        ``plan.offset[f]``; ``None`` without ``jacobians``), the one-at-a-time loops'
        residuals ``(K, nr)`` and Jacobians ``(K, nr, nv)`` in their rows; ``plan``: the
        mechanism's, or its second-order plan)
    """
    plan = plan or _plan(mech)
    model, data = mech.model, mech.workspace()
    K, nv, nf = len(Q), mech.nv, len(plan.frames)
    # a few rows: Pinocchio's own frame Jacobians cost less than the batch transform's
    # fixed numpy overhead
    exact = plan.exact or K <= SMALL_BATCH
    Jw: np.ndarray | None = None
    JF = np.empty((K, nf, 6, nv)) if jacobians and exact else None
    r1 = np.zeros((K, mech.nr))
    H1 = np.zeros((K, mech.nr, nv)) if jacobians else r1
    frames, single = plan.frames, plan.single
    view = plan.view(data)
    if JF is None and not single and view is not None and len(plan.moving):
        # the hot path: one Pinocchio call and one copy of the live placements a
        # configuration
        raw = np.empty((K, *view.shape))
        Jw = np.empty((K, 6, nv)) if jacobians else None
        _read_rows(model, data, view, Q, range(K), raw, Jw)
        P, R = _placed(plan, raw, K, plan.consts)
    else:  # a few rows, mimic joints, one-at-a-time loops, or no live view
        # live references into data.oMi: each read is one conversion, not a lookup and a
        # conversion (≈ 1 µs a placement less through Boost.Python)
        refs = [data.oMi[j] for j in plan.joints]
        TJ = np.empty((K, len(refs), 4, 4))
        Jw = np.empty((K, 6, nv)) if jacobians and JF is None else None
        for i in range(K):
            if Jw is not None:
                Jw[i] = pin.computeJointJacobians(model, data, Q[i])
            elif jacobians:
                pin.computeJointJacobians(model, data, Q[i])
            else:
                pin.forwardKinematics(model, data, Q[i])
            for k, m in enumerate(refs):
                TJ[i, k] = m.homogeneous
            if JF is not None:
                for k, f in enumerate(frames):
                    JF[i, k] = pin.getFrameJacobian(model, data, f, _LWA)
            for lp in single:
                if jacobians:
                    r1[i, lp.rows], H1[i, lp.rows] = lp.kind.evaluate(model, data,
                                                                      *lp.frame_ids)
                else:
                    r1[i, lp.rows] = lp.kind.residual(model, data, *lp.frame_ids)
        T = np.empty((K, nf, 4, 4))  # oMf = oMi · iMf
        if plan.fixed is not None:
            T[:, plan.fixed] = plan.placement[plan.fixed]
        if len(plan.moving):
            T[:, plan.moving] = TJ.take(plan.moving_joint, axis=1) @ plan.moving_placement
        P, R = T[:, :, :3, 3], T[:, :plan.n_oriented, :3, :3]
    if JF is not None:  # Pinocchio's own: in the rows of the batch layout
        no = plan.n_oriented
        J = np.concatenate([JF[:, :no].reshape(K, 6 * no, nv),
                            JF[:, no:, :3].reshape(K, 3 * (nf - no), nv)], axis=1)
        return plan, P, R, J, r1, H1
    if Jw is None:
        return plan, P, R, None, r1, H1
    return plan, P, R, _frame_jacobians(plan, P, Jw), r1, H1


def _frame(plan: _Plan, P: np.ndarray, R: np.ndarray, J: np.ndarray | None, k: int
           ) -> FrameBatch:
    """Frame k of a pass: without orientation (``R`` ``None``, the Jacobian's linear rows)
    unless it is one of the plan's oriented frames (then its 6-row Jacobian)."""
    o = int(plan.offset[k])
    if k < plan.n_oriented:
        return FrameBatch(P[:, k], R[:, k], None if J is None else J[:, o:o + 6])
    return FrameBatch(P[:, k], None, None if J is None else J[:, o:o + 3])


def kinematics(mech: Mechanism, q: np.ndarray) -> Kinematics:
    """Loop residual, H and J_e at ``q`` in physical units.

    Args:
        mech: The mechanism.
        q: Configuration, shape ``(nq,)``.
    """
    k = kinematics_batch(mech, np.asarray(q, dtype=float)[None])
    return Kinematics(k.residual[0], k.H[0], k.J_e[0], k.end_effector)


def kinematics_batch(mech: Mechanism, Q: np.ndarray, *, scaled: bool = False) -> Kinematics:
    """Residuals and Jacobians at each row of ``Q`` (shape ``(N, nq)``).

    Args:
        mech: The mechanism.
        Q: Configurations.
        scaled: Return nondimensional quantities (lengths divided by ``L``; not
            :attr:`Kinematics.end_effector`).

    Returns:
        Arrays with a leading axis of size N.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    plan, P, R, J, r, H = _pass(mech, Q, True)
    assert J is not None
    return _kinematics(plan, plan.consts, P, R, J, r, H, mech.nv, scaled)


def _kinematics(plan: _Plan, c: _Consts, P: np.ndarray, R: np.ndarray, J: np.ndarray,
                r: np.ndarray, H: np.ndarray, nv: int, scaled: bool) -> Kinematics:
    """A pass's loop rows, end-effector rows and scaling (``c``: one mechanism's scales or
    per row)."""
    for lp, ia, ib in plan.batched:
        r[:, lp.rows], H[:, lp.rows] = lp.kind.evaluate_batch(_frame(plan, P, R, J, ia),
                                                              _frame(plan, P, R, J, ib))
    ee = None if plan.ee is None else _frame(plan, P, R, J, plan.ee)
    Je = np.zeros((len(r), 0, nv)) if ee is None or ee.J is None \
        else ee.J[:, plan.ee_rows]
    if scaled:
        r *= c.r_scale
        H *= c.r_scale[..., :, None] / c.v_scale[..., None, :]
        Je = Je * (c.out_scale[..., :, None] / c.v_scale[..., None, :])
    return Kinematics(r, H, Je, ee)


def second_order(mech: Mechanism) -> bool:
    """Whether :func:`weighted_derivatives` and :func:`directional_derivatives` apply to
    ``mech`` (see :mod:`closedchain.brackets`: no mimic joints, every joint an exponential
    one, every loop of a second-order type)."""
    return _plan(mech, True).second_order


def _oriented_pass(mech: Mechanism, Q: np.ndarray
                   ) -> tuple[_Plan, np.ndarray, Kinematics,
                              list[tuple[Any, FrameBatch, FrameBatch]]]:
    """The second-order plan's pass at the rows of ``Q``: the plan, its column order, the
    scaled kinematics and each loop's two frames with their 6-row Jacobians [m, rad]."""
    plan = _plan(mech, True)
    order = plan.order
    assert order is not None, "second-order derivatives of a mechanism without them"
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    plan, P, R, J, r, H = _pass(mech, Q, True, plan)
    assert J is not None
    k = _kinematics(plan, plan.consts, P, R, J, r, H, mech.nv, True)
    return plan, order, k, [(lp, _frame(plan, P, R, J, ia), _frame(plan, P, R, J, ib))
                            for lp, ia, ib in plan.batched]


def weighted_derivatives(mech: Mechanism, Q: np.ndarray, V: np.ndarray,
                         U: np.ndarray | None = None) -> tuple[Kinematics, np.ndarray]:
    """Scaled kinematics at the rows of ``Q`` and the derivative of H̃ᵀV + J̃_eᵀU along the
    scaled tangent coordinates, with ``V`` ``(K, nr)`` and ``U`` ``(K, n_out)`` held fixed:
    one kinematics pass (:mod:`closedchain.brackets`; needs :func:`second_order`).

    Returns:
        (the kinematics as ``kinematics_batch(scaled=True)``'s, ``(K, nv, nv)``: entry
        ``[k, b, a]`` is ∂(H̃ᵀV + J̃_eᵀU)_b/∂z̃_a)
    """
    plan, order, k, frames = _oriented_pass(mech, Q)
    c = plan.consts
    Vp = V * c.r_scale  # weights on the physical rows
    D = np.zeros((len(Vp), mech.nv, mech.nv))
    for lp, A, B in frames:
        D += lp.kind.weighted_derivative_batch(A, B, Vp[:, lp.rows], order)
    if U is not None and U.shape[1]:
        assert k.end_effector is not None and k.end_effector.J is not None
        w = np.zeros((len(U), 6))
        w[:, plan.ee_rows] = U * c.out_scale
        D += weighted_derivative(k.end_effector.J, w[:, :3], order, w[:, 3:])
    D /= c.v_scale[:, None] * c.v_scale[None, :]
    return k, D


def directional_derivatives(mech: Mechanism, Q: np.ndarray, Y: np.ndarray
                            ) -> tuple[Kinematics, np.ndarray, np.ndarray]:
    """Scaled kinematics at the rows of ``Q`` and the derivatives of H̃ Y and J̃_e Y along
    the scaled tangent coordinates, with ``Y`` ``(K, nv)`` held fixed: one kinematics pass
    (:mod:`closedchain.brackets`; needs :func:`second_order`).

    Returns:
        (the kinematics, ``(K, nr, nv)``, ``(K, n_out, nv)``)
    """
    plan, order, k, frames = _oriented_pass(mech, Q)
    c = plan.consts
    y = Y / c.v_scale
    dH = np.empty((len(y), mech.nr, mech.nv))
    for lp, A, B in frames:
        dH[:, lp.rows] = lp.kind.directional_derivative_batch(A, B, y, order)
    dH *= c.r_scale[:, None] / c.v_scale
    if k.end_effector is None or k.end_effector.J is None:
        return k, dH, np.zeros((len(y), 0, mech.nv))
    dM = directional_derivative(k.end_effector.J, y, order)[:, plan.ee_rows]
    return k, dH, dM * (c.out_scale[:, None] / c.v_scale)


def residual_batch(mech: Mechanism, Q: np.ndarray, *, scaled: bool = True
                   ) -> tuple[np.ndarray, FrameBatch | None]:
    """Loop residuals at each row of ``Q`` without any Jacobian (cheap), and the end-effector
    frame's placements (``None`` without an end effector).

    Args:
        mech: The mechanism.
        Q: Configurations, shape ``(N, nq)``.
        scaled: Nondimensional residuals (lengths divided by ``L``).
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    plan, P, R, _, r, _ = _pass(mech, Q, False)
    return _residual(plan, plan.consts, P, R, r, scaled)


def _residual(plan: _Plan, c: _Consts, P: np.ndarray, R: np.ndarray, r: np.ndarray,
              scaled: bool) -> tuple[np.ndarray, FrameBatch | None]:
    """A residual pass's loop rows and scaling (``c`` as in :func:`_kinematics`)."""
    for lp, ia, ib in plan.batched:
        r[:, lp.rows] = lp.kind.residual_batch(_frame(plan, P, R, None, ia),
                                               _frame(plan, P, R, None, ib))
    if scaled:
        r *= c.r_scale
    return r, None if plan.ee is None else _frame(plan, P, R, None, plan.ee)


#: The last :meth:`_Consts.stack`, with the plans it stacks (a merged call's systems are
#: the same from one lock-step to the next; a plan is rebuilt when its mechanism's
#: parameters change, so plans compared by identity never give stale constants).
_STACKED: list[tuple[tuple[_Plan, ...], _Consts]] = []


def _stacked(plans: Sequence[_Plan]) -> _Consts:
    """:meth:`_Consts.stack` of the plans' constants, reused while the plans are the same."""
    key = tuple(plans)
    last = _STACKED[0] if _STACKED else None
    if last is not None and len(last[0]) == len(key) and \
            all(a is b for a, b in zip(last[0], key, strict=True)):
        return last[1]
    out = _Consts.stack([p.consts for p in plans])
    _STACKED[:] = [(key, out)]
    return out


def _rows_pass(mechs: Sequence[Mechanism], tags: np.ndarray, Q: np.ndarray, jacobians: bool
               ) -> tuple[_Plan, _Consts, np.ndarray, np.ndarray, np.ndarray | None] | None:
    """:func:`_pass` of rows of several mechanisms laid out alike (row i on
    ``mechs[tags[i]]``): Pinocchio per row on its own mechanism, the numpy work once for
    all with per-row constants; ``None`` where the hot path does not apply (mimic joints,
    one-at-a-time loops, no live view, plans laid out differently)."""
    plans = [_plan(m) for m in mechs]
    p0 = plans[0]
    if p0.exact or p0.single or not len(p0.moving) or any(p.structure != p0.structure
                                                           for p in plans[1:]):
        return None
    views = [p.view(m.workspace()) for p, m in zip(plans, mechs, strict=True)]
    if any(v is None for v in views):
        return None
    K = len(Q)
    raw = np.empty((K, p0.model.njoints, 12))
    Jw = np.empty((K, 6, mechs[0].nv)) if jacobians else None
    order = np.argsort(tags, kind="stable")
    bounds = np.searchsorted(tags[order], np.arange(len(mechs) + 1))
    for k, (m, view) in enumerate(zip(mechs, views, strict=True)):
        assert view is not None
        _read_rows(m.model, m.workspace(), view, Q, order[bounds[k]:bounds[k + 1]].tolist(),
                   raw, Jw)
    c = _stacked(plans).take(tags)
    P, R = _placed(p0, raw, K, c)
    return p0, c, P, R, None if Jw is None else _frame_jacobians(p0, P, Jw)


def kinematics_rows(mechs: Sequence[Mechanism], tags: np.ndarray, Q: np.ndarray
                    ) -> Kinematics | None:
    """Nondimensional :func:`kinematics_batch` of row i of ``Q`` on ``mechs[tags[i]]``,
    mechanisms of one spec at other parameters (a sweep's designs), in one pass: each row
    as its mechanism alone gives it, up to round-off; ``None`` where the mechanisms' passes
    cannot be shared (then evaluate each on its own rows)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    out = _rows_pass(mechs, np.asarray(tags, dtype=np.intp), Q, True)
    if out is None:
        return None
    plan, c, P, R, J = out
    assert J is not None
    nr, nv = mechs[0].nr, mechs[0].nv
    return _kinematics(plan, c, P, R, J, np.zeros((len(Q), nr)),
                       np.zeros((len(Q), nr, nv)), nv, True)


def residual_rows(mechs: Sequence[Mechanism], tags: np.ndarray, Q: np.ndarray
                  ) -> tuple[np.ndarray, FrameBatch | None] | None:
    """Nondimensional :func:`residual_batch` of row i of ``Q`` on ``mechs[tags[i]]`` (as
    :func:`kinematics_rows`)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    out = _rows_pass(mechs, np.asarray(tags, dtype=np.intp), Q, False)
    if out is None:
        return None
    plan, c, P, R, _ = out
    return _residual(plan, c, P, R, np.zeros((len(Q), mechs[0].nr)), True)


def scaled_residual(mech: Mechanism, q: np.ndarray) -> np.ndarray:
    """Nondimensional loop residual at one configuration, without any Jacobian (cheap)."""
    return residual_batch(mech, q)[0][0]


def scaled_single(mech: Mechanism, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nondimensional (residual, H, J_e) at one configuration (leaves q's joint placements
    and Jacobians in :meth:`~closedchain.mechanism.Mechanism.workspace`)."""
    k = kinematics_batch(mech, q[None], scaled=True)
    return k.residual[0], k.H[0], k.J_e[0]


def scaled(mech: Mechanism, k: Kinematics) -> Kinematics:
    """The nondimensional version of physical-unit kinematics ``k`` (single or batched)."""
    return Kinematics(
        k.residual * mech.r_scale,
        k.H * mech.r_scale[:, None] / mech.v_scale[None, :],
        k.J_e * mech.out_scale[:, None] / mech.v_scale[None, :],
    )


def residual(mech: Mechanism, q: np.ndarray) -> np.ndarray:
    """Loop residual at ``q`` [m, rad]."""
    return kinematics(mech, q).residual


def constraint_jacobian(mech: Mechanism, q: np.ndarray) -> np.ndarray:
    """Loop-constraint Jacobian H(q), shape ``(nr, nv)``: ``H v`` is the residual's rate."""
    return kinematics(mech, q).H


def end_effector_jacobian(mech: Mechanism, q: np.ndarray) -> np.ndarray:
    """End-effector Jacobian J_e(q) restricted to the spec's outputs, shape ``(n_out, nv)``."""
    return kinematics(mech, q).J_e
