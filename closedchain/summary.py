"""What ``closedchain info`` reports: the mechanism's structure and generic ranks."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from .balls import LOCK_WARNING, lock_margins
from .classify import GenericRanks
from .mechanism import Mechanism


@dataclass(frozen=True)
class JointSummary:
    """One joint: name, kind, sizes, limits [rad or m] (``None`` if unlimited), actuation."""

    name: str
    kind: str
    nq: int
    nv: int
    actuated: bool
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class LoopSummary:
    """One loop closure and its number of scalar equations."""

    name: str
    type: str
    frames: tuple[str, str]
    equations: int


@dataclass(frozen=True)
class MechanismInfo:
    """Structure and generic ranks of a mechanism.

    Attributes:
        mechanism: Name.
        description: Free text from the spec.
        spec: Spec file.
        urdf: Resolved URDF path.
        nq: Configuration size.
        nv: Degrees of freedom of the open tree.
        joints: Joints in configuration order.
        loops: Loop closures.
        equations: Total scalar loop equations (an upper bound on the constraint rank).
        constraint_rank: Generic rank of H, measured on the configuration space.
        mobility: nv − constraint_rank.
        actuated: Actuated joints.
        n_actuated: Actuated degrees of freedom.
        actuation: ``exact``, ``redundant`` or ``under-actuated``.
        actuator_rank: Generic rank of S_a T.
        end_effector: Frame, outputs and generic rank, or ``None``.
        length_scale: Characteristic length L [m] used to make ranks unit-free.
        samples: Guesses tried / assembled when measuring the generic ranks.
        warnings: Things the user should know (e.g. actuators that cannot drive the mechanism).
    """

    mechanism: str
    description: str
    spec: str
    urdf: str
    nq: int
    nv: int
    joints: tuple[JointSummary, ...]
    loops: tuple[LoopSummary, ...]
    equations: int
    constraint_rank: int
    mobility: int
    actuated: tuple[str, ...]
    n_actuated: int
    actuation: str
    actuator_rank: int
    end_effector: dict[str, Any] | None
    length_scale: float
    samples: dict[str, int]
    warnings: tuple[str, ...]
    parameters: tuple[dict[str, Any], ...] = ()
    #: Idle freedoms (:mod:`closedchain.idle`): ``count``, ``joints`` they turn, ``locked``
    #: (the joints locked to quotient them out, with their values), ``quotient``.
    idle: dict[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def describe(mech: Mechanism, generic: GenericRanks) -> MechanismInfo:
    """Summarise ``mech`` with its measured generic ranks."""
    joints = tuple(
        JointSummary(j.name, j.kind, j.nq, j.nv, j.actuated,
                     j.lower if math.isfinite(j.lower) else None,
                     j.upper if math.isfinite(j.upper) else None)
        for j in mech.joints
    )
    loops = tuple(LoopSummary(lp.name, lp.type, lp.frames, lp.rows.stop - lp.rows.start)
                  for lp in mech.loops)
    warnings = []
    na, m = mech.n_actuated, generic.mobility
    actuation = generic.actuation(na)
    if m == 0:
        warnings.append("mobility 0: the mechanism is a structure (it cannot move)")
    if actuation == "under-actuated":
        warnings.append(f"under-actuated: {na} actuated DoF for mobility {m}; actuator "
                        "singularities mean the actuators cannot be moved independently")
    if generic.actuator < min(na, m):
        warnings.append(f"the actuated joints never control the mechanism: generic rank of "
                        f"S_a T is {generic.actuator} < {min(na, m)} (every configuration is an "
                        "actuator singularity); choose other actuated joints")
    for p in mech.spec.parameters:
        if abs(mech.parameters[p.name] - p.default) > 1e-9 * max(1.0, abs(p.default)):
            warnings.append(f"parameter {p.name}: the URDF has {mech.parameters[p.name]:.6g}, "
                            f"the spec's default is {p.default:.6g} (sweeps use the default "
                            "for parameters they do not vary)")
    idle = None
    if mech.idle.count:
        idle = {**mech.idle.to_json(), "quotient": bool(mech.idle.locked)}
        if not mech.idle.locked:
            why = ('the spec says idle = "keep"' if mech.spec.idle == "keep" else
                   "no joint locks them at every sampled configuration")
            warnings.append(f"{mech.idle.count} idle freedom(s) kept ({why}): the mobility "
                            f"{m} counts them, and so does every rank")
    for b in lock_margins(mech, mech.nominal()):
        if b.margin < LOCK_WARNING:
            warnings.append(
                f"joints {', '.join(b.joints)} (a ball joint as three revolutes) are "
                f"{math.degrees(b.margin):.1f}° from their lock at the nominal pose (the axes "
                f"of {b.joints[0]} and {b.joints[2]} aligned): the configurations of that lock "
                "are singular in these joint coordinates, not in the robot, and scan reports "
                "them as singularities; order the axes so that the lock lies outside the "
                "workspace")
    ee = None
    if mech.ee_frame_id is not None and mech.spec.end_effector is not None:
        ee = {"frame": mech.spec.end_effector.frame, "outputs": list(mech.outputs),
              "rank_generic": generic.end_effector}
        if generic.end_effector is not None and generic.end_effector < len(mech.outputs):
            warnings.append(f"the end effector never moves in all its outputs: generic rank "
                            f"{generic.end_effector} < {len(mech.outputs)} outputs")
    return MechanismInfo(
        mechanism=mech.name, description=mech.spec.description, spec=mech.spec.source,
        urdf=str(mech.spec.urdf_path), nq=mech.nq, nv=mech.nv, joints=joints, loops=loops,
        equations=mech.nr, constraint_rank=generic.constraint, mobility=m,
        actuated=mech.actuated, n_actuated=na, actuation=actuation,
        actuator_rank=generic.actuator, end_effector=ee, length_scale=mech.length_scale,
        samples={"tried": generic.samples, "assembled": generic.assembled},
        warnings=tuple(warnings), idle=idle,
        parameters=tuple(
            {"name": p.name, "value": mech.parameters[p.name], "default": p.default,
             "min": p.min, "max": p.max,
             "sets": [f"{t.kind} {t.name} origin {'xyz'[t.axis]}" for t in p.targets]}
            for p in mech.spec.parameters),
    )
