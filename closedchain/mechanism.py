"""The mechanism: a Pinocchio model of the URDF tree plus its resolved loop closures.

Units. Joint-space tangent vectors follow Pinocchio (``nv`` entries: [rad/s] for revolute
joints, [m/s] for prismatic ones). Rank decisions need one consistent scale, so closedchain
works internally in *nondimensional* coordinates: every length is divided by a
characteristic length ``L`` of the mechanism (paper §2: there is no natural length scale on
SE(3); the singular set does not depend on the choice, but the size of singular values does).
``L`` is built from link lengths only -- distances between consecutive joint origins, from a
joint to the loop and end-effector frames it carries, and between the joints attached to the
base -- so it is unchanged by a rigid transform of the base, by joint zero offsets and by
where a loop is cut, and it scales with the mechanism. ``length_scale`` in the spec
overrides it.
"""

from __future__ import annotations

import functools
import math
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from . import liegroups
from .angles import wrap_angle, wrap_difference
from .arrays import PAIR_BLOCK
from .exceptions import (
    ConfigurationError,
    FrameNotFound,
    JointNotFound,
    ParameterError,
    SpecError,
    StaleError,
    URDFError,
)
from .idle import NONE as NO_IDLE
from .idle import IdleFreedoms, quotient_idle
from .loops import LoopType, loop_type
from .spec import WORLD, LoopSpec, MechanismSpec, load_spec
from .urdf_check import check_tree, pinocchio_error

_KINDS = {
    "JointModelRX": "revolute", "JointModelRY": "revolute", "JointModelRZ": "revolute",
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelRUBX": "continuous", "JointModelRUBY": "continuous", "JointModelRUBZ": "continuous",
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    "JointModelPX": "prismatic", "JointModelPY": "prismatic", "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
    "JointModelFreeFlyer": "free", "JointModelSpherical": "spherical",
    "JointModelSphericalZYX": "spherical", "JointModelPlanar": "planar",
    "JointModelTranslation": "translation",
}
# For each joint kind, which tangent components are lengths (scaled by 1/L).
_LINEAR_DOFS = {
    "prismatic": (True,), "free": (True, True, True, False, False, False),
    "planar": (True, True, False), "translation": (True, True, True),
}
_OUTPUT_ROWS = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}

#: :meth:`Mechanism.within` filters pairs by one joint's gap first where the rows compared
#: against number at least this many (fewer: every pair at once costs less).
GAP_FILTER_MIN = 64
#: ... and only while that joint leaves at most this share of the pairs.
GAP_KEEP_MAX = 0.25


@dataclass(frozen=True)
class JointInfo:
    """One joint of the tree, in Pinocchio's configuration order.

    Attributes:
        name: URDF joint name.
        id: Pinocchio joint index.
        kind: ``revolute``, ``continuous``, ``prismatic``, ``free``, ``spherical``, ``planar``...
        idx_q: First index in the configuration vector ``q`` (length ``nq``).
        nq: Number of configuration entries.
        idx_v: First index in a tangent vector (length ``nv``).
        nv: Degrees of freedom.
        lower: Lower position limit [rad or m] (``-inf`` where unlimited; 1-DoF joints only).
        upper: Upper position limit [rad or m].
        actuated: Whether the spec lists it as actuated.
    """

    name: str
    id: int
    kind: str
    idx_q: int
    nq: int
    idx_v: int
    nv: int
    lower: float
    upper: float
    actuated: bool

    @property
    def is_angle(self) -> bool:
        """True for 1-DoF rotational joints (values in [rad], compared modulo 2π)."""
        return self.kind in ("revolute", "continuous")

    @property
    def limited(self) -> bool:
        """True when the joint has finite limits narrower than a full turn (or any, if linear)."""
        if not (math.isfinite(self.lower) and math.isfinite(self.upper)):
            return False
        return not (self.is_angle and self.upper - self.lower >= 2 * math.pi - 1e-9)


@dataclass(frozen=True)
class Loop:
    """A resolved loop closure.

    Attributes:
        name: Loop name.
        type: The loop type's name (``point``, ``weld``, ``revolute``, ...).
        frames: The two frame names.
        frame_ids: Their Pinocchio frame indices.
        rows: Slice of this loop's equations in the stacked residual.
        kind: The loop type (:mod:`closedchain.loops`): its size, residual and Jacobian.
    """

    name: str
    type: str
    frames: tuple[str, str]
    frame_ids: tuple[int, int]
    rows: slice
    kind: LoopType


def _check_urdf(path: Path) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(str(path), f"not valid XML: {exc}") from None
    except OSError as exc:
        raise URDFError(str(path), f"cannot read: {exc}") from None
    if root.tag != "robot":
        raise URDFError(str(path), f"root element is <{root.tag}>, expected <robot>")
    check_tree(root, str(path))
    return root


def _set_limits(model: pin.Model, limits: Mapping[str, tuple[float, float]],
                mimics: Mapping[str, str], f: str) -> None:
    """Put the spec's ``[limits]`` (joint -> (lower, upper) [rad or m]) in ``model`` in place
    of the URDF's.

    Raises:
        JointNotFound: No such joint (a locked one is no longer in the model).
        SpecError: A mimic joint (its leader's limits bound it), or a joint other than a
            revolute or prismatic one.
    """
    if not limits:
        return
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    for name, (lo, hi) in limits.items():
        if name in mimics:
            raise SpecError(f, f"limits.{name}", f"{name!r} mimics {mimics[name]!r}: limit "
                                                 f"{mimics[name]!r} instead")
        if not model.existJointName(name):
            raise JointNotFound(name, list(model.names)[1:], f"{f}: limits.{name}")
        jm = model.joints[model.getJointId(name)]
        kind = _KINDS.get(jm.shortname(), jm.shortname())
        if kind not in ("revolute", "prismatic"):
            raise SpecError(f, f"limits.{name}", f"{name!r} is a {kind} joint; only revolute "
                                                 "and prismatic joints take limits")
        lower[jm.idx_q], upper[jm.idx_q] = lo, hi
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper


def mimic_joints(root: ET.Element) -> dict[str, tuple[str, float, float]]:
    """``{mimic joint: (joint it follows, multiplier, offset)}`` from ``<mimic>`` tags."""
    out = {}
    for j in root.iter("joint"):
        m = j.find("mimic")
        if m is not None:
            out[j.get("name", "?")] = (m.get("joint", "?"), float(m.get("multiplier", 1.0)),
                                       float(m.get("offset", 0.0)))
    return out


class Mechanism:
    """A closed chain: the URDF tree as a Pinocchio model plus loop closures.

    The Pinocchio ``model`` is owned here; functions in :mod:`closedchain.constraints`,
    :mod:`closedchain.assembly` and :mod:`closedchain.classify` take the mechanism and a
    configuration. A private ``pin.Data`` workspace is kept for speed (:meth:`workspace`),
    so one instance must not be used from several threads at once (processes are fine).

    Design parameters (:meth:`set_parameters`) change the model in place; every change
    increments :attr:`revision`, and results derived from an earlier revision (generic
    ranks, scans) are refused with :class:`~closedchain.exceptions.StaleError`.

    Args:
        spec: A validated spec.

    Raises:
        URDFError: The URDF cannot be parsed.
        SpecError: A name in the spec does not fit the URDF.
    """

    def __init__(self, spec: MechanismSpec, *, idle: IdleFreedoms | None = None) -> None:
        self._build(spec, idle)
        if idle is None:
            found = quotient_idle(self)
            if found.locked:
                # rebuild with the idle joints locked: the quotient (closedchain.idle)
                self._build(replace(spec, locked={**spec.locked, **found.locked}), found)
                self.spec = spec
            else:
                self.idle = found

    #: Idle freedoms found (and locked out unless the spec says ``idle = "keep"``).
    idle: IdleFreedoms

    def _build(self, spec: MechanismSpec, idle: IdleFreedoms | None) -> None:
        self.spec = spec
        self.idle = idle or NO_IDLE
        self.name = spec.name
        f = spec.source
        urdf_root = _check_urdf(spec.urdf_path)
        mimic_info = mimic_joints(urdf_root)
        locked = dict(spec.locked)
        for mj, (leader, mult, off) in mimic_info.items():
            if leader in locked and mj not in locked:
                locked[mj] = locked[leader] * mult + off  # a mimic joint is locked with it
            elif mj in locked and leader not in locked:
                raise SpecError(f, f"locked.{mj}", f"{mj!r} mimics {leader!r}: lock "
                                                   f"{leader!r} instead")
        #: Mimic joints (Pinocchio's mimic support: no coordinates of their own, their motion
        #: follows the joint they mimic in every Jacobian) -> the joint they follow.
        self.mimics = {mj: v[0] for mj, v in mimic_info.items() if mj not in locked}
        mimic = bool(self.mimics)
        if mimic and locked:
            raise SpecError(f, "locked", "Pinocchio 4.1 cannot lock joints of a model that "
                                         f"keeps mimic joints ({', '.join(self.mimics)}); lock "
                                         "the joints they follow too")
        try:
            if spec.base == "free":
                model = pin.buildModelFromUrdf(str(spec.urdf_path), pin.JointModelFreeFlyer(),
                                               mimic)
            else:
                model = pin.buildModelFromUrdf(str(spec.urdf_path), mimic)
        except (RuntimeError, ValueError) as exc:
            raise pinocchio_error(exc, urdf_root, str(spec.urdf_path)) from None
        if locked:
            q_ref = pin.neutral(model)
            ids = []
            for name, val in locked.items():
                if not model.existJointName(name):
                    raise JointNotFound(name, list(model.names)[1:], f"{f}: locked.{name}")
                jid = model.getJointId(name)
                jm = model.joints[jid]
                if jm.nq == 2:  # continuous
                    q_ref[jm.idx_q:jm.idx_q + 2] = (math.cos(val), math.sin(val))
                elif jm.nq == 1:
                    q_ref[jm.idx_q] = val
                else:
                    raise SpecError(f, f"locked.{name}", "only 1-DoF joints can be locked")
                ids.append(jid)
            model = pin.buildReducedModel(model, ids, q_ref)
        _set_limits(model, spec.limits, self.mimics, f)
        #: Joints locked by the spec (removed from the model) and their values.
        self.locked = locked
        self.model: pin.Model = model
        #: Incremented by every :meth:`set_parameters`; derived results carry the stamp.
        self.revision = 0
        self._token = uuid.uuid4().hex

        names = [n for n in list(model.names)[1:] if n not in self.mimics]
        if spec.actuated == ("*",):  # joints = "all": every joint but a free-flyer root
            roots = {model.names[j] for j in range(1, model.njoints) if model.parents[j] == 0
                     and model.joints[j].shortname() == "JointModelFreeFlyer"}
            self._actuated = tuple(n for n in names if n not in roots)
        else:
            self._actuated = spec.actuated
        for i, a in enumerate(self._actuated):
            if a in self.mimics:
                raise SpecError(f, f"actuation.joints[{i}]",
                                f"{a!r} is a mimic joint (it follows {self.mimics[a]!r}); "
                                "actuate the joint it follows")
            if a not in names:
                raise JointNotFound(a, names, ": ".join(spec.locate(f"actuation.joints[{i}]")))
        joints = []
        for jid in range(1, model.njoints):
            jm = model.joints[jid]
            if jm.nv == 0:  # a mimic joint: no coordinates of its own
                continue
            kind = _KINDS.get(jm.shortname(), jm.shortname())
            lo, hi = -math.inf, math.inf
            if kind in ("revolute", "prismatic"):
                lo = float(model.lowerPositionLimit[jm.idx_q])
                hi = float(model.upperPositionLimit[jm.idx_q])
                if lo >= hi or abs(lo) > 1e10 or abs(hi) > 1e10:
                    lo, hi = -math.inf, math.inf
            joints.append(JointInfo(
                name=model.names[jid], id=jid, kind=kind, idx_q=jm.idx_q, nq=jm.nq,
                idx_v=jm.idx_v, nv=jm.nv, lower=lo, upper=hi,
                actuated=model.names[jid] in self._actuated,
            ))
        self.joints: tuple[JointInfo, ...] = tuple(joints)
        self._joint_by_name = {j.name: j for j in joints}
        # index sets used on hot paths (distances, tracer differences), computed once
        #: Every joint has one degree of freedom (joint values are one number each).
        self.scalar_joints = all(j.nv == 1 and (j.nq == 1 or j.kind == "continuous")
                                 for j in joints)
        self._revolute_v = np.array([j.idx_v for j in joints if j.kind == "revolute"], dtype=int)
        self._angle_cols = np.array([i for i, j in enumerate(joints) if j.is_angle], dtype=int)
        self._angle_mask = np.isin(np.arange(len(joints)), self._angle_cols)  # (by column)
        #: Every joint one coordinate or a unit complex number, no mimic joints: abelian
        #: groups, on which ⊖ undoes ⊕ exactly, so a sum of steps is the difference (the
        #: tracer's ``additive`` systems).
        self.flat_groups = bool(self.scalar_joints and not self.mimics)
        self._lin_q = np.array([j.idx_q for j in joints if j.nq == 1], dtype=int)
        self._lin_v = np.array([j.idx_v for j in joints if j.nq == 1], dtype=int)
        self._cont_q = np.array([j.idx_q for j in joints if j.kind == "continuous"], dtype=int)
        self._cont_v = np.array([j.idx_v for j in joints if j.kind == "continuous"], dtype=int)
        self._lin_rev = np.isin(self._lin_v, self._revolute_v)  # (which _lin_v are angles)
        #: The tangent indices of :meth:`joint_part_differences`' components, in its order:
        #: the one-degree-of-freedom joints' (one coordinate, then unit complex numbers).
        self.joint_part_v = np.concatenate([self._lin_v, self._cont_v])
        # free-flyer joints (SE(3): position, then a unit quaternion): the columns of their
        # positions (J, 3), quaternions (J, 4) and tangents (J, 6: linear, angular)
        free_q = np.array([j.idx_q for j in joints if j.kind == "free"], dtype=int)
        free_v = np.array([j.idx_v for j in joints if j.kind == "free"], dtype=int)
        self._free_pos = free_q[:, None] + np.arange(3)
        self._free_quat = free_q[:, None] + 3 + np.arange(4)
        self._free_tan = free_v[:, None] + np.arange(6)
        #: The Lie-group operations (``integrate``, ``difference``, distances) are vectorised
        #: over rows: every joint one coordinate, a unit complex number or a free flyer
        #: (:mod:`closedchain.liegroups`), and no mimic joints; otherwise Pinocchio row by
        #: row. A free-floating robot's scan computed its distances pair by pair: 6.4 of the
        #: 9.9 s of a Solo-12 slice at resolution 8.
        self.vector_groups = not self.mimics and all(
            j.nq == 1 or j.kind in ("continuous", "free") for j in joints)
        # for coordinates(): the columns of one-coordinate joints, of continuous ones, and
        # of revolute ones with their limits
        self._plain_cols = np.array([c for c, j in enumerate(joints) if j.nq == 1], dtype=int)
        self._plain_q = np.array([j.idx_q for j in joints if j.nq == 1], dtype=int)
        self._cont_cols = np.array([c for c, j in enumerate(joints) if j.kind == "continuous"],
                                   dtype=int)
        rev = [(c, j) for c, j in enumerate(joints) if j.kind == "revolute"]
        self._rev_cols = np.array([c for c, _ in rev], dtype=int)
        self._rev_limits = (np.array([j.lower for _, j in rev]),
                            np.array([j.upper for _, j in rev]))

        body_frames = [fr.name for fr in model.frames if fr.type == pin.BODY]
        other_frames = [fr.name for fr in model.frames if fr.type != pin.BODY]
        known = body_frames + [n for n in other_frames if n not in body_frames]

        def frame_id(name: str, key: str) -> int:
            if model.existFrame(name, pin.BODY):
                return int(model.getFrameId(name, pin.BODY))
            if model.existFrame(name):
                return int(model.getFrameId(name))
            raise FrameNotFound(*spec.locate(key), name, known)

        loops = []
        row = 0
        #: Ground anchors: (anchor frame, the loop frame it holds, spec ``at``).
        self._anchors: list[tuple[int, int, tuple[float, ...] | str | None]] = []
        for i, ls in enumerate(spec.loops):
            first = self._offset_frame(ls, 0, frame_id(ls.frames[0], f"loops[{i}].frames"))
            if ls.frames[1] == WORLD:
                second = self._add_anchor(ls, first, f"loops[{i}].at")
            else:
                second = self._offset_frame(ls, 1, frame_id(ls.frames[1],
                                                            f"loops[{i}].frames"))
            pair = (first, second)
            pa, pb = (model.frames[k].parentJoint for k in pair)
            if pa == pb:
                body = model.names[pa] if pa else "the base (universe)"
                raise SpecError(
                    f, f"loops[{i}].frames",
                    f"{ls.frames[0]!r} and {ls.frames[1]!r} are on the same rigid body "
                    f"(both move with {body}); a loop must join two different bodies",
                )
            kind = loop_type(ls.type)
            loops.append(Loop(ls.name, ls.type, ls.frames, pair, slice(row, row + kind.size),
                              kind))
            row += kind.size
        self.loops: tuple[Loop, ...] = tuple(loops)
        self.nr = row

        self.ee_frame_id: int | None = None
        self.ee_rows: np.ndarray = np.zeros(0, dtype=int)
        self.outputs: tuple[str, ...] = ()
        if spec.end_effector is not None:
            self.ee_frame_id = frame_id(spec.end_effector.frame, "end_effector.frame")
            self.outputs = spec.end_effector.outputs
            self.ee_rows = np.array([_OUTPUT_ROWS[o] for o in self.outputs], dtype=int)

        self._targets = self._resolve_parameters(frame_id)
        #: Current values of the design parameters, read from the model (the URDF is the
        #: truth on load; :meth:`set_parameters` changes them).
        self.parameters: dict[str, float] = {p.name: self._get_placement(p.name)
                                             for p in spec.parameters}

        act_v = [j.idx_v + k for j in joints if j.actuated for k in range(j.nv)]
        self.actuated_v = np.array(sorted(act_v), dtype=int)

        self._data = model.createData()  # after every frame is added
        self._nominal = self.q_from_values(spec.nominal, f"{f}: nominal", require_all=False,
                                           base=pin.neutral(model))
        self._place_anchors()
        self._update_scales()

    def _offset_frame(self, ls: LoopSpec, side: int, fid: int) -> int:
        """The loop's frame on ``side``: ``fid`` itself, or a frame added at the spec's offset
        from it (``{ frame, xyz, rpy }``), named ``<loop>_<frame>``."""
        off = ls.offsets[side]
        if off is None:
            return fid
        model = self.model
        base = model.frames[fid]
        name = f"{ls.name}_{ls.frames[side]}"
        if model.existFrame(name):
            raise SpecError(self.spec.source, f"loops.{ls.name}.frames",
                            f"frame {name!r} exists already")
        M = base.placement * pin.SE3(pin.rpy.rpyToMatrix(*off[3:]), np.array(off[:3]))
        return int(model.addFrame(pin.Frame(name, base.parentJoint, fid, M,
                                            pin.FrameType.OP_FRAME)))

    def _add_anchor(self, ls: LoopSpec, first: int, key: str) -> int:
        """A frame fixed to the world where the loop's first frame must be (an anchor);
        placed by :meth:`_place_anchors`."""
        name = f"{ls.name}_anchor"
        if self.model.existFrame(name):
            raise SpecError(self.spec.source, key, f"frame {name!r} exists already")
        fid = int(self.model.addFrame(pin.Frame(name, 0, 0, pin.SE3.Identity(),
                                                pin.FrameType.OP_FRAME)))
        self._anchors.append((fid, first, ls.at))
        return fid

    def _place_anchors(self) -> None:
        """Place each ground anchor: at ``at``, or where its loop frame is at the nominal
        pose (again after every parameter change, which moves that frame)."""
        model = self.model
        data = None
        for fid, first, at in self._anchors:
            if at == "nominal" or at is None:
                if data is None:
                    data = model.createData()
                    pin.forwardKinematics(model, data, self._nominal)
                M = pin.updateFramePlacement(model, data, first)
            else:
                vals = list(at)
                rpy = vals[3:] if len(vals) == 6 else [0.0, 0.0, 0.0]
                M = pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(vals[:3]))
            fr = model.frames[fid]
            fr.placement = M
            model.frames[fid] = fr

    def workspace(self) -> pin.Data:
        """The mechanism's ``pin.Data`` scratch space (not thread-safe; see the class)."""
        return self._data

    @property
    def stamp(self) -> tuple[str, int]:
        """Identifies this mechanism and its current parameters: derived results carry it."""
        return (self._token, self.revision)

    def check_current(self, stamp: tuple[str, int], what: str) -> None:
        """Refuse a result derived from another mechanism or an earlier revision.

        Raises:
            StaleError: ``stamp`` is not :attr:`stamp`.
        """
        if stamp == self.stamp:
            return
        if stamp[0] != self._token:
            raise StaleError(what, f"it was computed for another Mechanism object than "
                                   f"{self.name!r}")
        raise StaleError(what, f"it was computed at parameter revision {stamp[1]}, and "
                               f"set_parameters has changed {self.name!r} since (revision "
                               f"{self.revision})")

    # ------------------------------------------------------------------ design parameters
    def _resolve_parameters(self, frame_id) -> dict[str, list[tuple[str, int, int]]]:
        model, f = self.model, self.spec.source
        out: dict[str, list[tuple[str, int, int]]] = {}
        for p in self.spec.parameters:
            lst = []
            for i, t in enumerate(p.targets):
                key = f"parameters.{p.name}.set[{i}]"
                if t.kind == "joint":
                    if t.name not in self.joint_names:
                        raise JointNotFound(t.name, self.joint_names, f"{f}: {key}")
                    lst.append(("joint", int(model.getJointId(t.name)), t.axis))
                else:
                    fid = frame_id(t.name, key)
                    lst.append(("frame", fid, t.axis))
                    # a link from a fixed joint has a FIXED_JOINT frame placed like it
                    fr = model.frames[fid]
                    if fr.type == pin.BODY and fr.parentFrame < len(model.frames):
                        pf = model.frames[fr.parentFrame]
                        if pf.type == pin.FIXED_JOINT and pf.parentJoint == fr.parentJoint:
                            lst.append(("frame", int(fr.parentFrame), t.axis))
            out[p.name] = lst
        return out

    def _get_placement(self, name: str) -> float:
        kind, idx, axis = self._targets[name][0]
        M = self.model.jointPlacements[idx] if kind == "joint" else self.model.frames[idx].placement
        return float(M.translation[axis])

    def _set_placements(self, values: Mapping[str, float]) -> None:
        model = self.model
        for name, value in values.items():
            for kind, idx, axis in self._targets[name]:
                if kind == "joint":
                    M = model.jointPlacements[idx]
                    t = M.translation.copy()
                    t[axis] = value
                    M.translation = t
                    model.jointPlacements[idx] = M
                else:
                    fr = model.frames[idx]
                    M = fr.placement
                    t = M.translation.copy()
                    t[axis] = value
                    M.translation = t
                    fr.placement = M
                    model.frames[idx] = fr
            self.parameters[name] = float(value)

    def set_parameters(self, values: Mapping[str, float]) -> None:
        """Change design parameters in place (the Pinocchio model's placements; no URDF is
        re-read) and update the length scale. Values are checked against min/max.

        Ground anchors placed at the nominal pose are placed again, and :attr:`revision`
        is incremented, so results derived before the change are refused.

        Raises:
            ParameterError: Unknown name or value out of bounds.
        """
        specs = {p.name: p for p in self.spec.parameters}
        for name, v in values.items():
            if name not in specs:
                raise ParameterError(name, f"unknown parameter; parameters: "
                                           f"{', '.join(specs) or '(none in the spec)'}")
            p = specs[name]
            if not math.isfinite(v) or (p.min is not None and v < p.min) or (
                    p.max is not None and v > p.max):
                raise ParameterError(name, f"value {v} outside [{p.min}, {p.max}]")
        self._set_placements(values)
        self._place_anchors()
        self._update_scales()
        self.revision += 1

    def _update_scales(self) -> None:
        self.length_scale = self.spec.length_scale or self._characteristic_length()
        L = self.length_scale
        model, joints, loops = self.model, self.joints, self.loops
        vs = np.ones(model.nv)
        for j in joints:
            for k, lin in enumerate(_LINEAR_DOFS.get(j.kind, ())):
                if lin:
                    vs[j.idx_v + k] = 1.0 / L
        #: Tangent scaling: scaled velocity = v_scale * physical velocity.
        self.v_scale = vs
        rs = np.ones(self.nr)
        for lp in loops:
            rs[[lp.rows.start + k for k in lp.kind.length_rows]] = 1.0 / L
        #: Residual scaling: scaled residual = r_scale * physical residual.
        self.r_scale = rs
        #: Output scaling (positions / L, angular rates unchanged).
        self.out_scale = np.where(self.ee_rows < 3, 1.0 / L, 1.0)

    # ------------------------------------------------------------------ sizes and names
    @property
    def nq(self) -> int:
        """Size of a configuration vector."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Number of joint degrees of freedom (size of a tangent vector)."""
        return int(self.model.nv)

    @property
    def joint_names(self) -> list[str]:
        """Joint names in configuration order."""
        return [j.name for j in self.joints]

    @property
    def actuated(self) -> tuple[str, ...]:
        """Actuated joint names, as in the spec (all of them for ``joints = "all"``)."""
        return self._actuated

    @property
    def n_actuated(self) -> int:
        """Number of actuated degrees of freedom."""
        return len(self.actuated_v)

    def joint(self, name: str) -> JointInfo:
        """Look up a joint by name.

        Raises:
            JointNotFound: With the list of joint names.
        """
        try:
            return self._joint_by_name[name]
        except KeyError:
            raise JointNotFound(name, self.joint_names, "joint") from None

    # ------------------------------------------------------------------ configurations
    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration (all joints at zero)."""
        return pin.neutral(self.model)

    def nominal(self) -> np.ndarray:
        """The spec's nominal configuration (``[nominal]``; neutral for joints not listed).

        It is not assembled: pass it to :func:`closedchain.assembly.assemble`.
        """
        return self._nominal.copy()

    def q_from_values(self, values: Mapping[str, Any], where: str = "configuration", *,
                      require_all: bool = True, base: np.ndarray | None = None) -> np.ndarray:
        """Build a configuration vector from joint values by name.

        Args:
            values: ``{joint: value}``; a number [rad or m] for 1-DoF joints, a list of the
                joint's ``nq`` Pinocchio coordinates for others (free flyer:
                ``[x, y, z, qx, qy, qz, qw]``).
            where: Origin of the values, for error messages.
            require_all: Refuse values that miss a joint.
            base: Configuration supplying the joints not given (default: neutral).

        Raises:
            ConfigurationError: Unknown or missing joints, wrong sizes, NaN or inf.
        """
        q = (base if base is not None else self.neutral()).copy()
        if not isinstance(values, Mapping):
            raise ConfigurationError(where, f"must be a JSON object {{joint: value}}, got "
                                            f"{type(values).__name__}")
        for name, val in values.items():
            if name in self.idle.locked:  # only turns an idle spin: its value does not matter
                continue
            if name in self.mimics:
                raise ConfigurationError(
                    where, f"joint {name!r} mimics {self.mimics[name]!r}: its value follows "
                           "that joint and cannot be set")
            if name not in self._joint_by_name:
                raise ConfigurationError(
                    where, f"unknown joint {name!r}; joints: {', '.join(self.joint_names)}")
            j = self._joint_by_name[name]
            x: float | None = None
            if isinstance(val, (float, int)) and (j.nq == 1 or j.kind == "continuous"):
                # a plain number for a one-coordinate joint (the common case): no array
                # conversions (≈ 10 µs a joint)
                x = float(val)
                finite = math.isfinite(x)
            else:
                arr = np.atleast_1d(np.asarray(val, dtype=object))
                try:
                    arr = arr.astype(float)
                except (TypeError, ValueError):
                    raise ConfigurationError(where,
                                             f"joint {name!r}: not a number: {val!r}") from None
                finite = bool(np.all(np.isfinite(arr)))
            if not finite:
                raise ConfigurationError(where,
                                         f"joint {name!r}: value must be finite, got {val!r}")
            if x is not None or j.nq == 1 or (j.kind == "continuous" and arr.size == 1):
                if x is None:
                    if arr.size != 1:
                        raise ConfigurationError(
                            where, f"joint {name!r} takes one number, got {val!r}")
                    x = float(arr[0])
                if j.kind == "continuous":
                    q[j.idx_q:j.idx_q + 2] = (math.cos(x), math.sin(x))
                else:
                    q[j.idx_q] = x
            else:
                if arr.size != j.nq:
                    raise ConfigurationError(
                        where, f"joint {name!r} ({j.kind}) takes {j.nq} numbers, got {arr.size}")
                q[j.idx_q:j.idx_q + j.nq] = arr
        if require_all:
            missing = [n for n in self.joint_names if n not in values]
            if missing:
                raise ConfigurationError(
                    where, f"missing joints {', '.join(missing)} (give every joint, or use "
                           "--assemble to solve for the missing ones)")
        return self.normalize(q)

    def set_values_batch(self, Q: np.ndarray, names: Sequence[str], values: np.ndarray,
                         where: str = "values") -> np.ndarray:
        """Rows of ``Q`` with the one-DoF joints ``names`` set to the columns of ``values``
        (shape ``(N, len(names))`` [rad or m]), normalised: :meth:`q_from_values` with each
        row as ``base``, vectorised (``where``: as there, for error messages).

        Raises:
            ConfigurationError: As :meth:`q_from_values`.
        """
        Q = np.array(np.atleast_2d(Q), dtype=float)
        values = np.asarray(values, dtype=float).reshape(len(Q), len(names))
        if not self.flat_groups or not np.all(np.isfinite(values)) or any(
                n not in self._joint_by_name or n in self.idle.locked
                or self._joint_by_name[n].nv != 1 for n in names):
            return np.array([self.q_from_values(dict(zip(names, v, strict=True)), where,
                                                require_all=False, base=q)
                             for q, v in zip(Q, values.tolist(), strict=True)]
                            ).reshape(Q.shape)
        for c, name in enumerate(names):
            j = self._joint_by_name[name]
            if j.kind == "continuous":
                Q[:, j.idx_q], Q[:, j.idx_q + 1] = np.cos(values[:, c]), np.sin(values[:, c])
            else:
                Q[:, j.idx_q] = values[:, c]
        return self.normalize_batch(Q)

    def q_to_values(self, q: np.ndarray) -> dict[str, Any]:
        """Joint values by name (inverse of :meth:`q_from_values`), angles wrapped
        (:func:`closedchain.angles.wrap_angle`): revolute ones into their limit range where
        a whole turn brings them there, continuous ones into (-π, π]."""
        out: dict[str, Any] = {}
        for j in self.joints:
            seg = q[j.idx_q:j.idx_q + j.nq]
            if j.kind == "continuous":
                # numpy's arctan2, as the batch conversions (coordinates): with AVX-512,
                # numpy's SIMD arctan2 and libm's math.atan2 differ in the last bit
                out[j.name] = wrap_angle(float(np.arctan2(seg[1], seg[0])))
            elif j.kind == "revolute":
                out[j.name] = wrap_angle(float(seg[0]), j.lower, j.upper)
            elif j.nq == 1:
                out[j.name] = float(seg[0])
            else:
                out[j.name] = [float(x) for x in seg]
        return out

    def normalize(self, q: np.ndarray) -> np.ndarray:
        """Project ``q`` onto the joints' configuration manifolds (unit quaternions, unit
        complex numbers)."""
        return pin.normalize(self.model, np.asarray(q, dtype=float))

    def normalize_batch(self, Q: np.ndarray) -> np.ndarray:
        """:meth:`normalize` of each row of ``Q`` ``(N, nq)`` (vectorised with
        :attr:`vector_groups`: the continuous joints' (cos, sin) and the free flyers'
        quaternions scaled to unit length, as Pinocchio's ``normalize``)."""
        Q = np.array(np.atleast_2d(Q), dtype=float)
        if not self.vector_groups or len(Q) == 1:
            return np.array([self.normalize(q) for q in Q]).reshape(Q.shape)
        if len(self._cont_q):
            c, s = Q.take(self._cont_q, axis=1), Q.take(self._cont_q + 1, axis=1)
            n = np.sqrt(c * c + s * s)
            Q[:, self._cont_q], Q[:, self._cont_q + 1] = c / n, s / n
        if len(self._free_quat):  # the quaternions, as Pinocchio's
            u = Q[:, self._free_quat]
            Q[:, self._free_quat] = u / np.linalg.norm(u, axis=-1, keepdims=True)
        return Q

    def integrate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``q ⊕ v`` on the joints' Lie groups (Pinocchio's ``integrate``; ``v`` physical)."""
        return pin.integrate(self.model, q, v)

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Tangent vector ``v`` with ``q0 ⊕ v = q1`` (physical units)."""
        return pin.difference(self.model, q0, q1)

    def integrate_batch(self, Q: np.ndarray, V: np.ndarray) -> np.ndarray:
        """:meth:`integrate` row by row: ``Q`` ``(N, nq)``, ``V`` ``(N, nv)`` physical."""
        Q, V = np.atleast_2d(Q), np.atleast_2d(V)
        if not self.vector_groups or len(Q) == 1:  # (one row: Pinocchio is faster than numpy)
            return np.array([pin.integrate(self.model, q, v) for q, v in zip(Q, V, strict=True)]
                            ).reshape(len(Q), self.nq)
        out = Q.copy()
        if len(self._free_pos):
            pos, quat = self._free_pos, self._free_quat
            out[:, pos], out[:, quat] = liegroups.se3_integrate(Q[:, pos], Q[:, quat],
                                                                V[:, self._free_tan])
        if len(self._lin_q):
            out[:, self._lin_q] += V.take(self._lin_v, axis=1)
        if len(self._cont_q):  # unit complex numbers, as Pinocchio's SO(2) integrate
            c, s = Q.take(self._cont_q, axis=1), Q.take(self._cont_q + 1, axis=1)
            a = V.take(self._cont_v, axis=1)
            ca, sa = np.cos(a), np.sin(a)
            c1, s1 = c * ca - s * sa, s * ca + c * sa
            k = 0.5 * (3.0 - (c1 * c1 + s1 * s1))  # first-order renormalisation
            out[:, self._cont_q], out[:, self._cont_q + 1] = c1 * k, s1 * k
        return out

    def difference_batch(self, Q0: np.ndarray, Q1: np.ndarray) -> np.ndarray:
        """:meth:`difference` row by row (``Q0`` may be one row), shape ``(N, nv)``."""
        Q0, Q1 = np.atleast_2d(Q0), np.atleast_2d(Q1)
        if not self.vector_groups or len(Q1) == 1:
            Q0 = np.broadcast_to(Q0, Q1.shape)
            return np.array([pin.difference(self.model, a, b)
                             for a, b in zip(Q0, Q1, strict=True)]).reshape(len(Q1), self.nv)
        out = np.empty((max(len(Q0), len(Q1)), len(self.v_scale)))
        if len(self._free_pos):
            pos, quat = self._free_pos, self._free_quat
            out[:, self._free_tan] = liegroups.se3_difference(Q0[:, pos], Q0[:, quat],
                                                              Q1[:, pos], Q1[:, quat])
        if len(self._lin_q):
            out[:, self._lin_v] = Q1.take(self._lin_q, axis=1) - Q0.take(self._lin_q, axis=1)
        if len(self._cont_q):
            c0, s0 = Q0.take(self._cont_q, axis=1), Q0.take(self._cont_q + 1, axis=1)
            c1, s1 = Q1.take(self._cont_q, axis=1), Q1.take(self._cont_q + 1, axis=1)
            out[:, self._cont_v] = np.arctan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
        return out

    def wrapped_difference_batch(self, Q0: np.ndarray, Q1: np.ndarray) -> np.ndarray:
        """:meth:`wrapped_difference` row by row (``Q0`` may be one row)."""
        d = self.difference_batch(Q0, Q1)
        if len(self._revolute_v):
            d[:, self._revolute_v] = wrap_difference(d[:, self._revolute_v])
        return d

    def wrapped_difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """:meth:`difference` with revolute angles taken modulo 2π (into [-π, π)), so that
        configurations one turn apart are the same physical configuration."""
        return self.wrapped_difference_batch(q0, q1)[0]

    def distance(self, q0: np.ndarray, q1: np.ndarray) -> float:
        """Nondimensional joint-space distance (angles modulo 2π, lengths divided by L)."""
        return float(np.linalg.norm(self.wrapped_difference(q0, q1) * self.v_scale))

    def distances(self, q: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """:meth:`distance` from ``q`` to each row of ``Q``, vectorised where every joint has
        one degree of freedom."""
        return self.row_distances(np.atleast_2d(q), Q)

    def joint_part_differences(self, A: np.ndarray, B: np.ndarray) -> np.ndarray | None:
        """The one-degree-of-freedom joints' components (tangent indices
        :attr:`joint_part_v`) of the scaled, wrapped difference from every row of ``A`` to
        every row of ``B``, shape ``(len(A), len(B), len(joint_part_v))``: the same numbers
        as those components of :meth:`wrapped_difference_batch` times :attr:`v_scale`,
        without the free flyers' SE(3) logarithms. ``None`` unless :attr:`vector_groups`."""
        if not self.vector_groups:
            return None
        A, B = np.atleast_2d(A), np.atleast_2d(B)
        return self._joint_part(A[:, None], B[None, :])

    def _joint_part(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """:meth:`joint_part_differences` of configurations ``A`` and ``B`` broadcast against
        each other (``(..., nq)``): rows paired, or every row with every row."""
        parts = []
        if len(self._lin_q):
            d = B[..., self._lin_q] - A[..., self._lin_q]
            if self._lin_rev.any():
                d[..., self._lin_rev] = wrap_difference(d[..., self._lin_rev])
            d *= self.v_scale[self._lin_v]
            parts.append(d)
        if len(self._cont_q):
            c0, s0 = A[..., self._cont_q], A[..., self._cont_q + 1]
            c1, s1 = B[..., self._cont_q], B[..., self._cont_q + 1]
            parts.append(np.arctan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
                         * self.v_scale[self._cont_v])
        if len(parts) == 1:
            return parts[0]
        shape = np.broadcast_shapes(A.shape[:-1], B.shape[:-1])
        return np.concatenate(parts, axis=-1) if parts else np.zeros((*shape, 0))

    def joint_part_distances(self, A: np.ndarray, B: np.ndarray) -> np.ndarray | None:
        """A lower bound of :meth:`distance` between every row of ``A`` and every row of
        ``B``, shape ``(len(A), len(B))``: the norm of :meth:`joint_part_differences`, the
        free flyers' components left out (cheap: no SE(3) logarithm). ``None`` unless
        :attr:`vector_groups`. Within round-off of the rounding of a sum: compare it with a
        hair of slack."""
        d = self.joint_part_differences(A, B)
        return None if d is None else np.sqrt(np.einsum("...c,...c->...", d, d))

    def within(self, A: np.ndarray, B: np.ndarray, radius: float) -> np.ndarray:
        """Which rows of ``B`` lie within ``radius`` (:meth:`distance`, strictly below) of
        each row of ``A``, shape ``(len(A), len(B))`` bool -- the same answer as
        :meth:`distances` row by row. For a free-flying robot its SE(3) logarithms only
        where :meth:`joint_part_distances` leaves a pair in doubt (Solo-12's lowest
        slice: of its cover's nearness tests and the refinement's, 8.6 of 58 s went to
        those logarithms row by row). Pairs are formed in blocks of
        :data:`~closedchain.arrays.PAIR_BLOCK` elements: a coarse ``--resolution`` gives a
        slice thousands of detections, and all their pairs at once took gigabytes (the
        Delta's default stack at ``--resolution 8`` was killed for memory). Within a block
        the pairs are first filtered by one joint's gap (:meth:`_gap_pairs`), on every
        mechanism whose joints include one-coordinate ones."""
        A, B = np.atleast_2d(A), np.atleast_2d(B)
        out = np.zeros((len(A), len(B)), dtype=bool)
        if not len(A) or not len(B):
            return out
        cut = radius * (1 + 1e-9)  # (the bounds' slack: round-off of their sums)
        if self.scalar_joints:
            CA, CB = self.coordinates(A), self.coordinates(B)
            step = max(1, PAIR_BLOCK // (len(B) * CA.shape[1]))
            for a in range(0, len(A), step):
                pairs = self._gap_pairs(CA[a:a + step], CB, self.v_scale, self._angle_mask,
                                        cut)
                if pairs is None:
                    out[a:a + step] = self.coordinate_distances(CA[a:a + step, None, :],
                                                                CB[None, :, :]) < radius
                else:
                    ka, kb = pairs
                    out[a + ka, kb] = self.coordinate_distances(CA[a + ka], CB[kb]) < radius
            return out
        step = max(1, PAIR_BLOCK // (len(B) * A.shape[1]))
        XB, scale = B[:, self._lin_q], self.v_scale[self._lin_v]
        for a in range(0, len(A), step):
            if not self.vector_groups:  # (no bound: every pair, row by row as row_distances)
                for k in range(len(A[a:a + step])):
                    out[a + k] = self.distances(A[a + k], B) < radius
                continue
            pairs = self._gap_pairs(A[a:a + step, self._lin_q], XB, scale, self._lin_rev, cut)
            if pairs is None:
                lower = self.joint_part_distances(A[a:a + step], B)
                assert lower is not None  # (vector groups)
                ka, kb = np.nonzero(lower < cut)
            else:
                ka, kb = pairs
                d = self._joint_part(A[a + ka], B[kb])
                near = np.einsum("pc,pc->p", d, d) < cut * cut
                ka, kb = ka[near], kb[near]
            # the pairs the bounds leave in doubt, all of the block's in one call
            if len(ka):
                out[a + ka, kb] = self.row_distances(A[a + ka], B[kb]) < radius
        return out

    @staticmethod
    def _gap_pairs(XA: np.ndarray, XB: np.ndarray, scale: np.ndarray, angle: np.ndarray,
                   cut: float) -> tuple[np.ndarray, np.ndarray] | None:
        """The pairs (row of ``XA``, row of ``XB``) whose scaled (and, for an angle,
        wrapped) difference in one column of these joint values is below ``cut`` -- a
        component of the difference the distance is the norm of, so a lower bound of it by
        itself -- in the column over which ``XB`` spreads most (``scale`` times its range),
        so that few pairs are left for the whole difference. ``None`` (take every pair)
        where there is no column, ``XB`` has fewer than :data:`GAP_FILTER_MIN` rows, or
        more than :data:`GAP_KEEP_MAX` of the pairs are left (gathering them would cost
        more than the pairs it saves). On Solo-12's cover one joint leaves 4-17 % of the
        pairs within h/2 to 2h, and :meth:`within` takes 0.13-0.32x the time it took
        without this filter."""
        if not XB.shape[1] or len(XB) < GAP_FILTER_MIN:
            return None
        spread = np.ptp(XB, axis=0) * scale
        spread[angle] = np.minimum(spread[angle], 2 * np.pi * scale[angle])
        c = int(np.argmax(spread))
        d = XB[None, :, c] - XA[:, None, c]
        if angle[c]:
            d = wrap_difference(d)
        keep = np.abs(d) * scale[c] < cut
        if np.count_nonzero(keep) > GAP_KEEP_MAX * keep.size:
            return None
        ka, kb = np.nonzero(keep)
        return ka, kb

    def row_distances(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """:meth:`distance` between the rows of ``A`` and ``B`` pairwise (``A`` may be one
        row, for all of ``B``), vectorised where every joint has one degree of freedom."""
        A, B = np.atleast_2d(A), np.atleast_2d(B)
        if len(B) == 0:
            return np.zeros(0)
        if self.scalar_joints:
            return self.coordinate_distances(self.coordinates(A), self.coordinates(B))
        if self.vector_groups:
            d = self.wrapped_difference_batch(A, B) * self.v_scale
            return np.sqrt(np.einsum("ij,ij->i", d, d))
        A = np.broadcast_to(A, B.shape)
        return np.array([self.distance(a, b) for a, b in zip(A, B, strict=True)])

    def coordinate_distances(self, Ca: np.ndarray, Cb: np.ndarray) -> np.ndarray:
        """:meth:`distance` between joint values ``Ca`` and ``Cb`` (rows of
        :meth:`coordinates`, broadcast against each other: e.g. ``(n, 1, c)`` and
        ``(1, m, c)`` give all pairs ``(n, m)``); mechanisms whose joints all have one degree
        of freedom."""
        d = self.coordinate_differences(Ca, Cb)
        return np.sqrt(np.einsum("...c,...c->...", d, d))

    def coordinate_differences(self, Ca: np.ndarray, Cb: np.ndarray) -> np.ndarray:
        """``Cb - Ca`` of joint values (rows of :meth:`coordinates`, broadcast), angles
        wrapped into [-π, π), nondimensional (times :attr:`v_scale`): the vectors whose
        norms :meth:`coordinate_distances` gives."""
        d = Cb - Ca
        w = self._angle_cols
        d[..., w] = wrap_difference(d[..., w])
        d *= self.v_scale
        return d

    def coordinate_gap(self, xa: np.ndarray, xb: np.ndarray, col: int) -> np.ndarray:
        """The part of :meth:`coordinate_distances` due to joint column ``col`` alone, for
        that column's values ``xa`` and ``xb``: its scaled (and, for an angle, wrapped)
        difference, a lower bound of the whole distance (cheap: one column, not all)."""
        d = xb - xa
        if col in self._angle_cols:
            d = wrap_difference(d)
        return np.abs(d) * self.v_scale[col]

    def coordinates(self, Q: np.ndarray, *, wrapped: bool = False) -> np.ndarray:
        """Joint values (angles [rad], lengths [m]) for rows of ``Q``, one column per joint;
        only for mechanisms whose joints all have one degree of freedom. ``wrapped``: revolute
        angles as :meth:`q_to_values` writes them (else as stored)."""
        Q = np.atleast_2d(Q)
        out = np.empty((len(Q), len(self.joints)))
        if not self.scalar_joints:  # (a joint of several coordinates: its first)
            for c, j in enumerate(self.joints):
                if j.kind == "continuous":
                    out[:, c] = np.arctan2(Q[:, j.idx_q + 1], Q[:, j.idx_q])
                elif wrapped and j.kind == "revolute":
                    out[:, c] = wrap_angle(Q[:, j.idx_q], j.lower, j.upper)
                else:
                    out[:, c] = Q[:, j.idx_q]
            return out
        out[:, self._plain_cols] = Q.take(self._plain_q, axis=1)
        if len(self._cont_cols):
            out[:, self._cont_cols] = np.arctan2(Q.take(self._cont_q + 1, axis=1),
                                                 Q.take(self._cont_q, axis=1))
        if wrapped and len(self._rev_cols):
            out[:, self._rev_cols] = wrap_angle(out[:, self._rev_cols], *self._rev_limits)
        return out

    def wrap(self, q: np.ndarray) -> np.ndarray:
        """``q`` with its revolute angles wrapped as :meth:`q_to_values` writes them (the
        same physical configuration, in the turn the joint limits allow)."""
        q = np.array(q, dtype=float)
        idx, lo, hi, _ = self._limit_table
        if len(idx):
            rev = np.array([j.kind == "revolute" for j in self.joints if j.nq == 1], bool)
            cols = idx[rev]
            q[..., cols] = wrap_angle(q[..., cols], lo[rev], hi[rev])
        return q

    def limits_key(self) -> tuple[bytes, ...]:
        """Equal for mechanisms whose joint limits are equal (the limit tests of lock-step
        calls on them merge, :mod:`closedchain.lockstep`)."""
        return tuple(a.tobytes() for a in self._limit_table)

    @functools.cached_property
    def _limit_table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every 1-DoF joint with one coordinate: its index in q, limits (±inf where not
        :attr:`JointInfo.limited`) and whether it is an angle."""
        js = [j for j in self.joints if j.nq == 1]
        return (np.array([j.idx_q for j in js], dtype=int),
                np.array([j.lower if j.limited else -math.inf for j in js]),
                np.array([j.upper if j.limited else math.inf for j in js]),
                np.array([j.is_angle for j in js], dtype=bool))

    def outside_limits(self, q: np.ndarray, margin: float = 0.0
                       ) -> list[tuple[JointInfo, float]]:
        """The limited joints outside their URDF limits (± margin) at ``q``, with their
        values (angles wrapped: a revolute angle one turn from its range is inside); mimic
        joints too (their value follows the joint they mimic)."""
        out = []
        for j in self.joints:
            if j.limited and j.nq == 1:
                x = float(q[j.idx_q])
                if j.is_angle:
                    x = wrap_angle(x, j.lower, j.upper)
                if x < j.lower - margin or x > j.upper + margin:
                    out.append((j, x))
        for mj, x in self._mimic_values(q):
            if x < mj.lower - margin or x > mj.upper + margin:
                out.append((mj, x))
        return out

    @functools.cached_property
    def _mimic_limits(self) -> list[tuple[JointInfo, JointInfo, float, float]]:
        """``(mimic joint, joint it follows, multiplier, offset)`` for each mimic joint with
        URDF limits (:attr:`JointInfo.limited`; the mimic joint's ``JointInfo`` has no
        coordinates, ``nq = nv = 0``)."""
        if not self.mimics:
            return []
        root = _check_urdf(self.spec.urdf_path)
        info = mimic_joints(root)
        out = []
        for el in root.iter("joint"):
            name, kind, lim = el.get("name", ""), el.get("type"), el.find("limit")
            leader = self._joint_by_name.get(info.get(name, ("",))[0])
            if name not in self.mimics or lim is None or leader is None or leader.nv != 1 \
                    or kind not in ("revolute", "prismatic"):
                continue
            lo, hi = float(lim.get("lower", 0.0)), float(lim.get("upper", 0.0))
            mj = JointInfo(name, -1, kind, -1, 0, -1, 0, lo, hi, False)
            if lo < hi and mj.limited:
                out.append((mj, leader, info[name][1], info[name][2]))
        return out

    def _mimic_values(self, q: np.ndarray) -> list[tuple[JointInfo, float]]:
        """The limited mimic joints' values at ``q`` (angles wrapped into their limits)."""
        out = []
        for mj, leader, mult, off in self._mimic_limits:
            seg = q[leader.idx_q:leader.idx_q + leader.nq]
            if leader.kind == "continuous":
                x = float(np.arctan2(seg[1], seg[0]))  # as q_to_values
            elif leader.kind == "revolute":
                x = wrap_angle(float(seg[0]), leader.lower, leader.upper)
            else:
                x = float(seg[0])
            x = mult * x + off
            out.append((mj, wrap_angle(x, mj.lower, mj.upper) if mj.is_angle else x))
        return out

    def nearest_limit(self, q: np.ndarray) -> tuple[str, float] | None:
        """The limited 1-DoF joint nearest one of its limits at ``q`` (the gap to it
        nondimensional: lengths over :attr:`length_scale`; angles modulo 2π) and that
        limit [rad or m]; ``None`` without limited joints (mimic joints are not looked at).
        """
        idx, lo, hi, angle = self._limit_table
        limited = np.isfinite(lo)
        if not limited.any():
            return None
        x = np.asarray(q, dtype=float)[idx]
        x = np.where(angle, wrap_angle(x, lo, hi), x)
        scale = np.where(angle, 1.0, self.length_scale)
        below, above = np.abs(x - lo) / scale, np.abs(hi - x) / scale
        gap = np.where(limited, np.minimum(below, above), math.inf)
        k = int(np.argmin(gap))
        js = [j for j in self.joints if j.nq == 1]
        return js[k].name, float(lo[k] if below[k] <= above[k] else hi[k])

    def in_limits(self, q: np.ndarray, margin: float = 0.0) -> bool:
        """Whether every limited 1-DoF joint is within its limits (± margin), revolute
        angles modulo 2π (one turn of the angle within them is enough), mimic joints
        included."""
        for mj, v in self._mimic_values(q):
            if v < mj.lower - margin or v > mj.upper + margin:
                return False
        idx, lo, hi, angle = self._limit_table
        if not len(idx):
            return True
        x = np.asarray(q, dtype=float)[idx]
        x = np.where(angle, wrap_angle(x, lo, hi), x)
        return bool(np.all((x >= lo - margin) & (x <= hi + margin)))

    def in_limits_batch(self, Q: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """:meth:`in_limits` of each row of ``Q``, shape ``(N,)`` bool."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if self._mimic_limits:
            return np.array([self.in_limits(q, margin) for q in Q], dtype=bool)
        idx, lo, hi, angle = self._limit_table
        if not len(idx):
            return np.ones(len(Q), dtype=bool)
        x = Q[:, idx]
        if angle.any():  # (an angle is inside if some turn of it is)
            x = np.where(angle, wrap_angle(x, lo, hi), x)
        return np.all((x >= lo - margin) & (x <= hi + margin), axis=1)

    def limit_fraction(self, Q0: np.ndarray, Q1: np.ndarray, margin: float = 0.0
                       ) -> np.ndarray | None:
        """For each row, the fraction t ∈ [0, 1] of the way from ``Q0`` (inside the limits)
        to ``Q1`` at which the joint values, moving in a straight line (angles the short
        way), first reach a limit (± ``margin``); 1 where ``Q1`` is inside. ``None`` with
        mimic joints."""
        if self._mimic_limits:
            return None
        Q0, Q1 = np.atleast_2d(Q0), np.atleast_2d(Q1)
        idx, lo, hi, angle = self._limit_table
        if not len(idx):
            return np.ones(len(Q1))
        lo, hi = lo - margin, hi + margin
        x0 = Q0[:, idx]
        d = Q1[:, idx] - Q0[:, idx]
        if angle.any():
            x0 = np.where(angle, wrap_angle(x0, lo, hi), x0)
            d = np.where(angle, wrap_difference(d), d)
        x1 = x0 + d
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(x1 > hi, (hi - x0) / d, np.where(x1 < lo, (lo - x0) / d, 1.0))
        return np.clip(np.min(t, axis=1), 0.0, 1.0)

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A random configuration within the joint limits, not assembled.

        Unlimited angles are uniform in (-π, π], unlimited lengths uniform in ±2L, multi-DoF
        joints are moved from neutral by a normal random tangent vector.
        """
        L = self.length_scale
        q = self.neutral()
        v = np.zeros(self.nv)
        for j in self.joints:
            if j.nv != 1:
                v[j.idx_v:j.idx_v + j.nv] = rng.normal(size=j.nv) * np.where(
                    np.array(_LINEAR_DOFS.get(j.kind, (False,) * j.nv)), L, 1.0)
                continue
            v[j.idx_v] = rng.uniform(*self._draw_range(j))
        return pin.integrate(self.model, q, v)

    def _draw_range(self, j: JointInfo) -> tuple[float, float]:
        """Where :meth:`random_configuration` draws a 1-DoF joint's value uniformly: its
        limits, else (-π, π] for an angle, ±2L for a length [rad or m]."""
        if j.limited:
            return j.lower, j.upper
        if j.is_angle:
            return -math.pi, math.pi
        return -2 * self.length_scale, 2 * self.length_scale

    def random_configurations(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` rows of :meth:`random_configuration` ``(n, nq)``: the same draws from
        ``rng`` in the same order, hence the same rows (vectorised where every joint has
        one degree of freedom: one uniform draw a joint, row after row)."""
        if not self.flat_groups or n < 1:
            return np.array([self.random_configuration(rng) for _ in range(n)]
                            ).reshape(max(n, 0), self.nq)
        lo, hi = np.array([self._draw_range(j) for j in self.joints]).T
        X = rng.uniform(lo, hi, size=(n, len(self.joints)))
        V = np.zeros((n, self.nv))
        V[:, [j.idx_v for j in self.joints]] = X
        return self.integrate_batch(np.tile(self.neutral(), (n, 1)), V)

    # ------------------------------------------------------------------ geometry
    def _characteristic_length(self) -> float:
        m = self.model
        lengths: list[float] = []
        root_pts = []
        for jid in range(1, m.njoints):
            t = np.asarray(m.jointPlacements[jid].translation)
            if m.parents[jid] == 0:
                root_pts.append(t)
            else:
                lengths.append(float(np.linalg.norm(t)))
        for k in range(len(root_pts)):
            for i in range(k):
                lengths.append(float(np.linalg.norm(root_pts[k] - root_pts[i])))
        fids = [fid for lp in self.loops for fid in lp.frame_ids]
        if self.ee_frame_id is not None:
            fids.append(self.ee_frame_id)
        for fid in fids:
            fr = m.frames[fid]
            if fr.parentJoint != 0:
                lengths.append(float(np.linalg.norm(fr.placement.translation)))
        lengths = [x for x in lengths if x > 1e-9]
        return float(np.mean(lengths)) if lengths else 1.0


def load(path: str | Path) -> Mechanism:
    """Load a mechanism from its spec file.

    Args:
        path: The spec (TOML).

    Raises:
        SpecError: Bad spec.
        URDFError: Bad URDF.
    """
    return Mechanism(load_spec(path))


def values_to_tangent(mech: Mechanism, v: np.ndarray) -> dict[str, Any]:
    """A tangent vector (physical units) as ``{joint: component(s)}``."""
    out: dict[str, Any] = {}
    for j in mech.joints:
        seg = v[j.idx_v:j.idx_v + j.nv]
        out[j.name] = float(seg[0]) if j.nv == 1 else [float(x) for x in seg]
    return out
