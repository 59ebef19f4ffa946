"""closedchain: singularities of closed kinematic chains from a URDF and a loop-closure spec.

Quick start::

    import closedchain as cc
    mech = cc.load("models/five_bar/five_bar.toml")
    generic = cc.generic_ranks(mech)                  # mobility, generic ranks
    res = cc.assemble_nominal(mech)
    c = cc.classify(mech, res.q, generic)             # Park–Kim classification
    print(c.types, c.actuator_singularity, c.gosselin_angeles)

    H = cc.constraint_jacobian(mech, res.q)           # loop-constraint Jacobian
    T = cc.tangent_space(mech, res.q, generic)        # basis of the C-space tangent space
    J_e = cc.end_effector_jacobian(mech, res.q)       # outputs' Jacobian

    result = cc.scan(mech, generic)                   # every singular set

``closedchain.scan`` and ``closedchain.sweep`` are the functions; their modules are
``closedchain.scan.*`` (a package: ``from closedchain.scan.io import write_results``) and
``closedchain.sweep`` as imported with ``from closedchain.sweep import ...``.
"""

from __future__ import annotations

__version__ = "0.1.0"

import sys as _sys
import types as _types

from .assembly import (
    AssemblyResult,
    assemble,
    assemble_nominal,
    assemble_request,
    closure_residual,
)
from .classify import (
    DEFAULT_TOL,
    Classification,
    ClassificationArrays,
    GenericRanks,
    classify,
    classify_arrays,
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
    OutputError,
    OutsideLimits,
    ParameterError,
    SpecError,
    StaleError,
    StructureError,
    SweepError,
    URDFError,
)
from .loops import LoopType, UnknownLoopType
from .mechanism import Mechanism, load
from .spec import MechanismSpec, load_spec
from .summary import MechanismInfo, describe

#: Names imported on first use (``closedchain info`` does not pay for the scan, sweep and
#: modes machinery): name -> module.
_LAZY = {
    "modes": "modes", "ModesResult": "modes",
    "scan": "scan", "ScanResult": "scan", "read_scan": "scan",
    "sweep": "sweep", "Range": "sweep", "SweepResult": "sweep", "read_results": "sweep",
}


class _Package(_types.ModuleType):
    """``closedchain`` itself: ``closedchain.scan`` and ``closedchain.sweep`` stay the
    functions when their modules of the same name are imported (the import system would
    otherwise set the package attribute to the module), and lazy names load on first use."""

    def __setattr__(self, name: str, value: object) -> None:
        if name in ("scan", "sweep", "modes") and isinstance(value, _types.ModuleType):
            return  # the function of that name is the public attribute
        super().__setattr__(name, value)

    def __getattr__(self, name: str) -> object:
        mod = _LAZY.get(name)
        if mod is None:
            raise AttributeError(f"module 'closedchain' has no attribute {name!r}")
        import importlib

        value = getattr(importlib.import_module(f".{mod}", __name__), name)
        _types.ModuleType.__setattr__(self, name, value)
        return value


_sys.modules[__name__].__class__ = _Package

__all__ = [
    "DEFAULT_TOL", "AssemblyResult", "CannotAssemble", "Classification",
    "ClassificationArrays", "ClosedChainError",
    "ConfigurationError", "FrameNotFound", "GenericRanks", "JointNotFound", "Kinematics",
    "LoopType", "Mechanism", "MechanismInfo", "MechanismSpec", "ModesResult", "NotAssembled",
    "OutputError", "OutsideLimits", "ParameterError", "Range", "ScanResult", "SpecError",
    "StaleError",
    "StructureError", "SweepError", "SweepResult", "URDFError", "UnknownLoopType", "assemble",
    "assemble_nominal", "assemble_request", "classify", "classify_arrays", "classify_batch",
    "closure_residual",
    "constraint_jacobian", "describe", "end_effector_jacobian", "generic_ranks", "kinematics",
    "kinematics_batch", "load", "load_spec", "modes", "read_results", "read_scan", "residual",
    "scan", "sweep", "tangent_space",
]
