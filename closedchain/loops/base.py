"""The loop-type extension point: one class per kind of loop closure, and its registry.

A loop joins two frames A and B of the open tree. A loop type says how many scalar
equations the closure contributes (:attr:`LoopType.size`), which of them are lengths
(:attr:`LoopType.length_rows`, divided by the characteristic length ``L`` to make ranks
unit-free), and computes its residual r(q) and its Jacobian H = ∂r/∂v (columns: Pinocchio
tangent coordinates) from Pinocchio's frame placements and frame Jacobians. Like
Pinocchio's own constraint models (``size()``), a type is a small stateless object; the
registry finds it by the name used in the spec's ``type = "..."``.

Adding a loop type is one module in this package (a subclass decorated with
:func:`register`, imported in ``closedchain/loops/__init__.py``) and its test: the
finite-difference test in ``tests/test_constraints.py`` runs over every registered type.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin

from ..exceptions import ClosedChainError


@dataclass(frozen=True)
class FrameBatch:
    """One frame at K configurations: world placements and frame Jacobians.

    Attributes:
        p: Origins in the world, shape ``(K, 3)`` [m].
        R: Orientations (world from frame), shape ``(K, 3, 3)``; ``None`` for a frame only
            loop types without :attr:`LoopType.orientation` read.
        J: LOCAL_WORLD_ALIGNED frame Jacobians, shape ``(K, 6, nv)`` (rows: linear [m/s],
            angular [rad/s]), only the linear rows ``(K, 3, nv)`` where ``R`` is ``None``;
            ``None`` when only placements were computed.
    """

    p: np.ndarray
    R: np.ndarray | None
    J: np.ndarray | None = None


def frame_batch(model: pin.Model, data: pin.Data, f: int, jacobian: bool) -> FrameBatch:
    """Frame ``f`` at the one configuration ``data`` holds (joints placed; with ``jacobian``
    after ``computeJointJacobians``), as a batch of one."""
    M = pin.updateFramePlacement(model, data, f)
    J = pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[None] if jacobian \
        else None
    return FrameBatch(M.translation[None], M.rotation[None], J)


class UnknownLoopType(ClosedChainError):
    """No loop type of this name is registered.

    Attributes:
        name: The name asked for.
        valid: The registered names.
    """

    def __init__(self, name: str, valid: list[str]) -> None:
        self.name = name
        self.valid = valid
        super().__init__(f"unknown loop type {name!r}; valid: {', '.join(valid)}")


class LoopType:
    """One kind of loop closure between frames A and B.

    A type implements either the batched pair :meth:`residual_batch` / :meth:`evaluate_batch`
    (numpy on the frames' placements and LOCAL_WORLD_ALIGNED Jacobians at K configurations:
    the fast path of every tracer and classifier, ``batched = True``), or the one-configuration
    pair :meth:`residual` / :meth:`evaluate` on Pinocchio's data (called once per
    configuration). Each pair has a default in terms of the other where that is possible
    (one formula per type).

    A batched type may also give the derivatives of its H in q from its frames' Jacobians
    (:meth:`weighted_derivative_batch` / :meth:`directional_derivative_batch`, with
    :mod:`closedchain.brackets`; ``second_order = True``): the extended systems then take
    their second derivatives in one kinematics pass instead of 2·nv + 1.

    Class attributes:
        name: The spec's ``type`` value.
        size: Number of scalar equations.
        length_rows: Rows (0-based, within the loop) whose residual is a length [m].
        summary: One line for the docs and ``info``.
        orientation: Whether the type reads its frames' orientations (``R`` and the
            Jacobians' angular rows); a type that does not (``point``) gets neither, and
            the batch pass skips computing them.
    """

    name: ClassVar[str]
    size: ClassVar[int]
    length_rows: ClassVar[tuple[int, ...]]
    summary: ClassVar[str]
    orientation: ClassVar[bool] = True
    #: The type implements the batched pair (set by :func:`register`).
    batched: ClassVar[bool] = False
    #: The type implements the second-order pair :meth:`weighted_derivative_batch` /
    #: :meth:`directional_derivative_batch` (set by :func:`register`); the extended
    #: systems take central differences of H for a mechanism with a loop of a type that
    #: does not.
    second_order: ClassVar[bool] = False

    def residual_batch(self, A: FrameBatch, B: FrameBatch) -> np.ndarray:
        """The residuals at K configurations, shape ``(K, size)`` [m, rad].

        Args:
            A: Frame A's placements (``J`` may be ``None``).
            B: Frame B's placements.
        """
        raise NotImplementedError

    def evaluate_batch(self, A: FrameBatch, B: FrameBatch) -> tuple[np.ndarray, np.ndarray]:
        """Residuals ``(K, size)`` and Jacobians ``(K, size, nv)`` at K configurations.

        Args:
            A: Frame A's placements and Jacobians.
            B: Frame B's placements and Jacobians.
        """
        raise NotImplementedError

    def weighted_derivative_batch(self, A: FrameBatch, B: FrameBatch, u: np.ndarray,
                                  order: np.ndarray) -> np.ndarray:
        """∂(Hᵀu)/∂ε at K configurations with the row weights ``u`` ``(K, size)`` held fixed,
        shape ``(K, nv, nv)`` (entry ``[k, b, a]``: column b of Hᵀu along tangent
        coordinate a), by :mod:`closedchain.brackets`.

        Args:
            A: Frame A's placements and 6-row Jacobians.
            B: Frame B's placements and 6-row Jacobians.
            u: The weights.
            order: :func:`closedchain.brackets.column_order` of the model.
        """
        raise NotImplementedError

    def directional_derivative_batch(self, A: FrameBatch, B: FrameBatch, y: np.ndarray,
                                     order: np.ndarray) -> np.ndarray:
        """∂(H y)/∂ε at K configurations along ``y`` ``(K, nv)`` held fixed, shape
        ``(K, size, nv)`` (arguments as :meth:`weighted_derivative_batch`)."""
        raise NotImplementedError

    def residual(self, model: pin.Model, data: pin.Data, a: int, b: int) -> np.ndarray:
        """The residual, shape ``(size,)`` [m, rad], after ``forwardKinematics``.

        Args:
            model: The Pinocchio model.
            data: Its data, holding the joint placements of the configuration.
            a: Frame index of A.
            b: Frame index of B.
        """
        return self.residual_batch(frame_batch(model, data, a, False),
                                   frame_batch(model, data, b, False))[0]

    def evaluate(self, model: pin.Model, data: pin.Data, a: int, b: int
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Residual, shape ``(size,)``, and Jacobian, shape ``(size, nv)``, after
        ``computeJointJacobians`` (which also places the joints).

        Args:
            model: The Pinocchio model.
            data: Its data.
            a: Frame index of A.
            b: Frame index of B.
        """
        r, H = self.evaluate_batch(frame_batch(model, data, a, True),
                                   frame_batch(model, data, b, True))
        return r[0], H[0]


def placements(model: pin.Model, data: pin.Data, a: int, b: int) -> tuple[pin.SE3, pin.SE3]:
    """World placements of frames A and B (joints already placed in ``data``)."""
    return pin.updateFramePlacement(model, data, a), pin.updateFramePlacement(model, data, b)


def jacobians(model: pin.Model, data: pin.Data, a: int, b: int, frame: pin.ReferenceFrame
              ) -> tuple[np.ndarray, np.ndarray]:
    """Frame Jacobians (6 × nv) of A and B in ``frame`` (after ``computeJointJacobians``)."""
    return (pin.getFrameJacobian(model, data, a, frame),
            pin.getFrameJacobian(model, data, b, frame))


_REGISTRY: dict[str, LoopType] = {}


def register(cls: type[LoopType]) -> type[LoopType]:
    """Class decorator: make a loop type available under ``cls.name``."""
    cls.batched = cls.evaluate_batch is not LoopType.evaluate_batch
    cls.second_order = cls.weighted_derivative_batch is not LoopType.weighted_derivative_batch
    if cls.second_order != (cls.directional_derivative_batch
                            is not LoopType.directional_derivative_batch) or (
            cls.second_order and not cls.batched):
        raise ValueError(f"loop type {cls.name!r}: implement weighted_derivative_batch and "
                         "directional_derivative_batch together, on a batched type")
    if cls.batched != (cls.residual_batch is not LoopType.residual_batch) or (
            not cls.batched and (cls.residual is LoopType.residual
                                 or cls.evaluate is LoopType.evaluate)):
        raise ValueError(f"loop type {cls.name!r}: implement residual_batch and "
                         "evaluate_batch, or residual and evaluate")
    if cls.name in _REGISTRY:
        raise ValueError(f"loop type {cls.name!r} registered twice")
    if not all(0 <= r < cls.size for r in cls.length_rows):
        raise ValueError(f"loop type {cls.name!r}: length_rows outside 0..{cls.size - 1}")
    _REGISTRY[cls.name] = cls()
    return cls


def loop_type(name: str) -> LoopType:
    """The registered loop type called ``name``.

    Raises:
        UnknownLoopType: With the valid names.
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownLoopType(name, names()) from None


def names() -> list[str]:
    """Registered loop type names, in registration order."""
    return list(_REGISTRY)
