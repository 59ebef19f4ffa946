"""Holds: coordinates kept at chosen values to cut a slice of the configuration space.

A hold names a joint of the mechanism, or a coordinate of the end-effector frame's world
pose: ``x``, ``y``, ``z`` [m] or ``roll``, ``pitch``, ``yaw`` [rad] in the URDF convention
R = Rz(yaw)·Ry(pitch)·Rx(roll). Holds only choose *where to look*: the scan traces the
slice {loops closed, holds satisfied}, but every configuration is classified as a
configuration of the unheld mechanism (its H, its tangent space, its mobility). Adding the
holds as loop equations and classifying *that* mechanism would change H, T and the mobility.

The slice's mobility is the mechanism's mobility minus the generic rank of the held
coordinates' differentials on the C-space (measured on assembled samples, like every
generic rank): ``slice_mobility``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from . import linalg
from .angles import wrap_difference
from .classify import GenericRanks
from .constraints import kinematics_batch, residual_batch
from .exceptions import ConfigurationError
from .loops.base import FrameBatch
from .mechanism import Mechanism

_LWA = pin.LOCAL_WORLD_ALIGNED
#: The end-effector pose coordinates a hold can name [m, m, m, rad, rad, rad].
POSE_COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw")
#: The pose coordinate of each spec output name (``[end_effector] outputs``).
OUTPUT_POSE = {"x": "x", "y": "y", "z": "z", "rx": "roll", "ry": "pitch", "rz": "yaw"}


@dataclass(frozen=True)
class Hold:
    """One held coordinate.

    Attributes:
        name: A joint name or one of ``x y z roll pitch yaw``.
        value: Its value [m or rad].
        kind: ``"joint"`` or ``"pose"``.
    """

    name: str
    value: float
    kind: str


def parse_holds(texts: Sequence[str], mech: Mechanism, option: str = "--hold"
                ) -> tuple[Hold, ...]:
    """Parse ``NAME=VALUE`` holds against a mechanism.

    Raises:
        ConfigurationError: Malformed text, an unknown or ambiguous name, a name given
            twice, a value that is not a finite number, a joint with several degrees of
            freedom, or a pose coordinate without an ``[end_effector]``.
    """
    out: list[Hold] = []
    valid = [*mech.joint_names, *POSE_COORDINATES]
    for text in texts:
        name, sep, val = text.partition("=")
        name = name.strip()
        where = f"{option} {text}"
        if not sep or not name:
            raise ConfigurationError(where, "expected NAME=VALUE, e.g. yaw=0.5 or j1=1.2")
        try:
            value = float(val)
        except ValueError:
            raise ConfigurationError(where, f"VALUE must be a number, got {val!r}") from None
        if not math.isfinite(value):
            raise ConfigurationError(where, f"VALUE must be finite, got {val!r}")
        is_joint, is_pose = name in mech.joint_names, name in POSE_COORDINATES
        if is_joint and is_pose:
            raise ConfigurationError(where, f"{name!r} is both a joint and a pose coordinate; "
                                            "rename the joint in the URDF")
        if not (is_joint or is_pose):
            raise ConfigurationError(where, f"unknown name {name!r}; joints and pose "
                                            f"coordinates: {', '.join(valid)}")
        if any(h.name == name for h in out):
            raise ConfigurationError(where, f"{name!r} is held twice")
        if is_pose and mech.ee_frame_id is None:
            raise ConfigurationError(where, f"{name!r} is a coordinate of the end-effector "
                                            "pose, and the spec has no [end_effector]")
        if is_joint and mech.joint(name).nv != 1:
            raise ConfigurationError(where, f"joint {name!r} has {mech.joint(name).nv} "
                                            "degrees of freedom; hold 1-DoF joints or "
                                            "pose coordinates")
        out.append(Hold(name, value, "joint" if is_joint else "pose"))
    return tuple(out)


def as_holds(hold: Sequence[Hold] | Mapping[str, float], mech: Mechanism,
             option: str = "hold") -> tuple[Hold, ...]:
    """Holds given as parsed holds or as ``{name: value}`` [m, rad] (parsed and checked
    like ``--hold`` texts, errors naming ``option``)."""
    if isinstance(hold, Mapping):
        return parse_holds([f"{k}={float(v)!r}" for k, v in hold.items()], mech, option)
    return tuple(hold)


def rpy_batch(R: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of rotations ``(N, 3, 3)`` with R = Rz(yaw)·Ry(pitch)·Rx(roll),
    pitch in [−π/2, π/2]: Pinocchio's ``rpy.matrixToRpy`` except exactly at pitch = ±π/2,
    where only roll ∓ yaw is defined and Pinocchio splits it its own way."""
    return np.stack([_rpy_coordinate(R, k) for k in range(3)], axis=1)


def _rpy_coordinate(R: np.ndarray, k: int) -> np.ndarray:
    """Column ``k`` (0 roll, 1 pitch, 2 yaw) of :func:`rpy_batch`, alone."""
    if k == 0:
        return np.arctan2(R[:, 2, 1], R[:, 2, 2])
    if k == 1:
        return np.arctan2(-R[:, 2, 0], np.hypot(R[:, 2, 1], R[:, 2, 2]))
    return np.arctan2(R[:, 1, 0], R[:, 0, 0])


def rpy_rates_batch(rpy: np.ndarray, omega: np.ndarray,
                    rows: Sequence[int] = (0, 1, 2)) -> np.ndarray:
    """d(roll, pitch, yaw) from world angular velocities: rows ``rpy`` ``(N, 3)``, ``omega``
    ``(N, 3, k)`` -> ``(N, len(rows), k)``; the inverse of ω = E(rpy)·d(rpy) with
    E = [[cp·cy, −sy, 0], [cp·sy, cy, 0], [−sp, 0, 1]] (Pinocchio's
    ``computeRpyJacobianInverse(rpy, WORLD)``; singular at pitch = ±π/2), only its
    ``rows`` (0 roll, 1 pitch, 2 yaw):

        d roll = (cy ω_x + sy ω_y)/cp,  d pitch = −sy ω_x + cy ω_y,
        d yaw = (cy ω_x + sy ω_y)·sp/cp + ω_z.
    """
    sp, cp = np.sin(rpy[:, 1]), np.cos(rpy[:, 1])
    sy, cy = np.sin(rpy[:, 2]), np.cos(rpy[:, 2])
    wx, wy, wz = omega[:, 0], omega[:, 1], omega[:, 2]
    out = np.empty((len(rpy), len(rows), omega.shape[2]))
    level = None
    for n, r in enumerate(rows):
        if r == 1:
            out[:, n] = cy[:, None] * wy - sy[:, None] * wx
            continue
        if level is None:  # ω's horizontal part along the yaw direction
            level = cy[:, None] * wx + sy[:, None] * wy
        out[:, n] = level / cp[:, None] if r == 0 else level * (sp / cp)[:, None] + wz
    return out


def pose_coordinates(M: pin.SE3) -> np.ndarray:
    """``(x, y, z, roll, pitch, yaw)`` of a world placement [m, rad]."""
    return np.concatenate([M.translation, rpy_batch(M.rotation[None])[0]])


def ee_poses(mech: Mechanism, Q: np.ndarray) -> np.ndarray:
    """:func:`pose_coordinates` of the end-effector frame at each row of ``Q``, shape
    ``(N, 6)``."""
    ee = residual_batch(mech, np.atleast_2d(Q))[1]
    assert ee is not None and ee.R is not None  # (the end effector is an oriented frame)
    return np.concatenate([ee.p, rpy_batch(ee.R)], axis=1)


class HoldEquations:
    """The holds as equations h(q) = 0 (nondimensional: lengths divided by L).

    Joint holds: q_j − value (angles wrapped); pose holds: the end-effector frame's
    coordinate − value, with the rates of roll, pitch, yaw from the angular velocity through
    the inverse RPY Jacobian (singular at pitch = ±π/2, where yaw and roll are not defined).

    Args:
        mech: The mechanism.
        holds: The holds.
    """

    def __init__(self, mech: Mechanism, holds: Sequence[Hold]) -> None:
        self.mech = mech
        self.holds = tuple(holds)
        self.size = len(self.holds)
        self._joints = [(i, mech.joint(h.name)) for i, h in enumerate(self.holds)
                        if h.kind == "joint"]
        self._pose = [(i, POSE_COORDINATES.index(h.name)) for i, h in enumerate(self.holds)
                      if h.kind == "pose"]
        self._angular = [(i, k) for i, k in self._pose if k >= 3]  # roll, pitch, yaw held
        #: The held values [m, rad]: ``(size,)``, or ``(N, size)`` for batches of N rows
        #: (:meth:`with_values`).
        self.targets = np.array([h.value for h in self.holds])
        self._angle = np.array([(h.kind == "pose" and POSE_COORDINATES.index(h.name) >= 3)
                                or (h.kind == "joint" and mech.joint(h.name).is_angle)
                                for h in self.holds], dtype=bool)
        self._angle_rows = np.flatnonzero(self._angle).tolist()
        L = mech.length_scale
        self._scale = np.where(self._angle, 1.0, 1.0 / L)

    @property
    def signature(self) -> tuple[tuple[str, str], ...]:
        """What is held, without the values: ``(kind, name)`` per hold."""
        return tuple((h.kind, h.name) for h in self.holds)

    def with_values(self, values: np.ndarray) -> HoldEquations:
        """The same holds at other values: ``(size,)``, or ``(N, size)`` -- a row for each
        configuration of the batches it is then evaluated on (the slices of a stack
        advanced together, :class:`closedchain.continuation.TaggedSystem`) [m, rad]."""
        out = copy.copy(self)
        out.targets = np.asarray(values, dtype=float)
        return out

    @property
    def angles(self) -> np.ndarray:
        """Which holds are angles (wrapped residuals), shape ``(size,)`` bool."""
        return self._angle

    def _read(self, Q: np.ndarray, ee: FrameBatch | None, *, rpy_all: bool = False
              ) -> tuple[np.ndarray, np.ndarray | None]:
        """The held values at the rows of ``Q`` ``(N, size)``, and with ``rpy_all`` the end
        effector's roll, pitch, yaw ``(N, 3)`` (else ``None``: only the held ones are
        computed)."""
        out = np.zeros((len(Q), self.size))
        for i, j in self._joints:
            out[:, i] = np.arctan2(Q[:, j.idx_q + 1], Q[:, j.idx_q]) if j.kind == "continuous" \
                else Q[:, j.idx_q]
        rpy = None
        if self._pose:
            if ee is None:
                ee = residual_batch(self.mech, Q)[1]
            assert ee is not None and ee.R is not None
            if rpy_all:
                rpy = rpy_batch(ee.R)
            for i, k in self._pose:  # only the coordinates held
                out[:, i] = ee.p[:, k] if k < 3 else rpy[:, k - 3] if rpy is not None \
                    else _rpy_coordinate(ee.R, k - 3)
        return out, rpy

    def _residual(self, values: np.ndarray) -> np.ndarray:
        d = values - self.targets
        if len(self._angle_rows) == self.size:  # every hold an angle: wrapped into [-π, π)
            return wrap_difference(d)
        if self._angle_rows:
            d[:, self._angle_rows] = wrap_difference(d[:, self._angle_rows])
        return d * self._scale

    def values_batch(self, Q: np.ndarray, ee: FrameBatch | None = None) -> np.ndarray:
        """The held coordinates' values at the rows of ``Q`` [m, rad], shape ``(N, size)``
        (angles as the joints or the RPY convention give them).

        Args:
            Q: Configurations, shape ``(N, nq)``.
            ee: The end-effector frame's placements at ``Q`` if already computed.
        """
        return self._read(np.atleast_2d(Q), ee)[0]

    def values(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """:meth:`values_batch` at one configuration ``(nq,)`` (``data`` is not used: kept
        for callers that pass Pinocchio's workspace)."""
        return self.values_batch(q[None])[0]

    def residual_batch(self, Q: np.ndarray, ee: FrameBatch | None = None) -> np.ndarray:
        """h at the rows of ``Q``, nondimensional, shape ``(N, size)``."""
        return self._residual(self._read(np.atleast_2d(Q), ee)[0])

    def residual(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """h(q), nondimensional."""
        return self.residual_batch(q[None])[0]

    def evaluate_batch(self, Q: np.ndarray, ee: FrameBatch | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """h and its Jacobian at the rows of ``Q``: ``(N, size)`` and ``(N, size, nv)``
        (columns: nondimensional tangent coordinates).

        Args:
            Q: Configurations, shape ``(N, nq)``.
            ee: The end-effector frame's placements and Jacobians at ``Q`` if already
                computed (:attr:`closedchain.constraints.Kinematics.end_effector`).
        """
        Q = np.atleast_2d(Q)
        if self._pose and (ee is None or ee.J is None):
            ee = kinematics_batch(self.mech, Q).end_effector
        values, rpy = self._read(Q, ee, rpy_all=bool(self._angular))
        J = np.zeros((len(Q), self.size, self.mech.nv))
        for i, j in self._joints:
            J[:, i, j.idx_v] = 1.0
        if self._pose:
            assert ee is not None and ee.J is not None
            for i, k in self._pose:
                if k < 3:
                    J[:, i] = ee.J[:, k]
            if self._angular:
                assert rpy is not None
                rates = rpy_rates_batch(rpy, ee.J[:, 3:], [k - 3 for _, k in self._angular])
                for n, (i, _) in enumerate(self._angular):
                    J[:, i] = rates[:, n]
        J *= self._scale[:, None] / self.mech.v_scale[None, :]
        return self._residual(values), J

    def evaluate(self, q: np.ndarray, data: pin.Data | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """h(q) and its Jacobian at one configuration (:meth:`evaluate_batch`)."""
        r, J = self.evaluate_batch(q[None])
        return r[0], J[0]


def slice_mobility(mech: Mechanism, generic: GenericRanks, holds: Sequence[Hold], *,
                   samples: int = 16, seed: int = 0) -> int:
    """The mechanism's mobility minus the generic rank of the holds' differentials on the
    C-space, maximised over assembled random samples (the whole mobility where no sample
    closes the loops: the scan then reports that it cannot assemble)."""
    from .assembly import CLOSURE_TOL, assemble_batch

    eqs = HoldEquations(mech, holds)
    rng = np.random.default_rng(seed)
    guesses = np.vstack([mech.nominal(), mech.random_configurations(rng, samples)])
    Q, res = assemble_batch(mech, guesses)
    Q = Q[res <= CLOSURE_TOL]
    if not len(Q):
        return generic.mobility
    k = kinematics_batch(mech, Q, scaled=True)
    T = linalg.null_bases(k.H, generic.constraint)  # (n, nv, m) C-space tangent bases
    A = eqs.evaluate_batch(Q, k.end_effector)[1] @ T
    if not A.shape[1]:
        return generic.mobility
    s = np.linalg.svd(A, compute_uv=False)
    return generic.mobility - int(linalg.rank(s, generic.tol, 1.0).max())


def holds_json(holds: Sequence[Hold]) -> dict[str, float]:
    """``{name: value}``."""
    return {h.name: h.value for h in holds}


def joint_holds(holds: Sequence[Hold]) -> Mapping[str, float]:
    """The joint holds as ``{joint: value}`` (for seeding assembly)."""
    return {h.name: h.value for h in holds if h.kind == "joint"}
