"""Derivatives of frame Jacobians from the Jacobians themselves: Lie brackets.

A joint whose configuration moves by the exponential of a constant motion subspace in its
own frame -- q ⊕ v = q · exp(S v): revolute, prismatic, continuous, free-flyer, spherical
(quaternion), planar and translation joints, as Pinocchio's ``integrate`` moves them --
turns the world twist S_b of every tangent column b below it. For columns a and b of
such joints (the derivative of the spatial Jacobian of a tree of 1-DoF joints, as in
Müller, *Screw and Lie group theory in multibody kinematics*, Multibody Syst. Dyn. 43,
2018; the same derivation holds within a multi-DoF joint, whose world twists are
Ad(M · exp(ε e_a)) e_b)::

    ∂S_b/∂ε_a = [S_a, S_b]   where a's joint is b's or one of its ancestors (a ≼ b),
              = 0            otherwise.

At a frame whose LOCAL_WORLD_ALIGNED Jacobian has columns (J_b, ω_b) -- the velocity of
its origin p and the angular velocity, zero off the frame's support -- the bracket's
linear part at p is ω_a × J_b − ω_b × J_a, and p itself moves with J_a, so

    ∂ω_b/∂ε_a = [a ≼ b] ω_a × ω_b,
    ∂J_b/∂ε_a = [a ≼ b] ω_a × J_b + [not a ≼ b] ω_b × J_a.          (1)

On a serial chain of 1-DoF joints (1) is the manipulator Hessian ∂²p/∂q_a∂q_b =
ω_min(a,b) × J_max(a,b), symmetric as it must be; within a free flyer or a spherical
joint it is not (a Lie group's tangent coordinates do not commute). So a second
derivative costs one kinematics pass and a few stacked products instead of 2·nv + 1
passes of central differences (:mod:`closedchain.singular`), and it is exact: no step,
no round-off amplified by 1/ε.

The functions here contract (1) the two ways the extended systems need it: with weights on
the rows, ∂(Jᵀu)/∂ε (the left and C-space forms, u·J a gradient), and along a column
vector, ∂(J y)/∂ε (the right forms). ``order[a, b]`` is a ≼ b (:func:`column_order`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .linalg import cross

#: Pinocchio joints that move by the exponential of a constant motion subspace (above).
#: Not here: mimic joints (a column shared by two joints in two places of the tree), the
#: ZYX spherical, universal and helical joints (motion subspaces that depend on q).
EXPONENTIAL_JOINTS = frozenset({
    "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
    "JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
    "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned",
    "JointModelFreeFlyer", "JointModelSpherical", "JointModelPlanar", "JointModelTranslation",
})


def exponential_joints(model: pin.Model) -> bool:
    """Whether every joint of ``model`` is one of :data:`EXPONENTIAL_JOINTS`."""
    return all(model.joints[j].shortname() in EXPONENTIAL_JOINTS
               for j in range(1, model.njoints))


def column_order(model: pin.Model) -> np.ndarray:
    """``(nv, nv)`` booleans: entry ``[a, b]`` says that tangent column a's joint is column
    b's or one of its ancestors (a ≼ b in (1))."""
    col = np.zeros(model.nv, dtype=int)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        col[jm.idx_v:jm.idx_v + jm.nv] = j
    order = np.zeros((model.nv, model.nv), dtype=bool)
    for b in range(model.nv):
        order[:, b] = np.isin(col, list(model.supports[int(col[b])]))
    return order


def weighted_derivative(J: np.ndarray, u: np.ndarray, order: np.ndarray,
                        u_angular: np.ndarray | None = None) -> np.ndarray:
    """∂(Jᵀw)/∂ε of frame Jacobians ``J`` ``(K, 6, nv)`` (LOCAL_WORLD_ALIGNED) with row
    weights w = (``u``, ``u_angular``), ``(K, 3)`` each, held fixed, by (1); without
    ``u_angular`` the angular rows weigh nothing (a position-only loop).

    Returns:
        ``(K, nv, nv)``: entry ``[k, b, a]`` is ∂(J_bᵀ w)/∂ε_a at row k.
    """
    Jl, Wt = J[:, :3], np.swapaxes(J[:, 3:], 1, 2)
    # T[a, b] = ω_a · (J_b × u) = u · (ω_a × J_b)
    T = Wt @ cross(Jl, u[:, :, None], axis=1)
    # (1) weighted: [a ≼ b] w·(ω_a × J_b, ω_a × ω_b) + [not a ≼ b] u·(ω_b × J_a)
    ordered = T if u_angular is None else T + Wt @ cross(J[:, 3:], u_angular[:, :, None],
                                                        axis=1)
    return np.swapaxes(np.where(order, ordered, np.swapaxes(T, 1, 2)), 1, 2)


def directional_derivative(J: np.ndarray, y: np.ndarray, order: np.ndarray) -> np.ndarray:
    """∂(J y)/∂ε of frame Jacobians ``J`` ``(K, 6, nv)`` (LOCAL_WORLD_ALIGNED) along column
    weights ``y`` ``(K, nv)`` held fixed, by (1).

    Returns:
        ``(K, 6, nv)``: column a is ∂(J y)/∂ε_a at each row.
    """
    Jl, W = J[:, :3], J[:, 3:]
    Jy, Wy = Jl * y[:, None, :], W * y[:, None, :]
    below = Wy @ order.T  # Σ_{b: a ≼ b} y_b ω_b, column a
    # Σ_b y_b ∂J_b/∂ε_a = ω_a × Σ_{a ≼ b} y_b J_b + (Σ_{not a ≼ b} y_b ω_b) × J_a
    lin = cross(W, Jy @ order.T, axis=1) + cross(Wy @ (~order).T, Jl, axis=1)
    return np.concatenate([lin, cross(W, below, axis=1)], axis=1)
