"""closedchain: singularities of closed kinematic chains from a URDF and a loop-closure spec.

Quick start::

    import closedchain as cc
    mech = cc.load("models/five_bar/five_bar.toml")
    generic = cc.generic_ranks(mech)                  # mobility, generic ranks
    res = cc.assemble(mech, mech.nominal(), hold=mech.actuated)
    c = cc.classify(mech, res.q, generic)             # Park–Kim classification
    print(c.types, c.actuator_singularity, c.gosselin_angeles)

    H = cc.constraint_jacobian(mech, res.q)           # loop-constraint Jacobian
    T = cc.tangent_space(mech, res.q, generic)        # basis of the C-space tangent space
    J_e = cc.end_effector_jacobian(mech, res.q)       # outputs' Jacobian
"""

from __future__ import annotations

__version__ = "0.1.0"

from .assembly import AssemblyResult, assemble, assemble_request, closure_residual
from .classify import (
    DEFAULT_TOL,
    Classification,
    GenericRanks,
    classify,
    classify_batch,
    generic_ranks,
    tangent_space,
)
from .constraints import (
    Kinematics,
    constraint_jacobian,
    end_effector_jacobian,
    kinematics,
    kinematics_batch,
    residual,
)
from .exceptions import (
    CannotAssemble,
    ClosedChainError,
    ConfigurationError,
    FrameNotFound,
    JointNotFound,
    NotAssembled,
    SpecError,
    URDFError,
)
from .mechanism import Mechanism, load
from .spec import MechanismSpec, load_spec
from .summary import MechanismInfo, describe

__all__ = [
    "DEFAULT_TOL", "AssemblyResult", "CannotAssemble", "Classification", "ClosedChainError",
    "ConfigurationError", "FrameNotFound", "GenericRanks", "JointNotFound", "Kinematics",
    "Mechanism", "MechanismInfo", "MechanismSpec", "NotAssembled", "SpecError", "URDFError",
    "assemble", "assemble_request", "classify", "classify_batch", "closure_residual",
    "constraint_jacobian", "describe", "end_effector_jacobian", "generic_ranks", "kinematics",
    "kinematics_batch", "load", "load_spec", "residual", "tangent_space",
]
