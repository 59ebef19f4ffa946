"""``closedchain init``: an editable spec from what a robot description already says.

The description (:mod:`closedchain.sources`: a URDF with a Gepetto ``robot.yaml``, MJCF,
xacro) gives the loops, the actuated joints and the nominal pose it knows. Each weld loop is
tested before it is written: a weld that cannot close on its own (Gepetto's generator writes
``6d`` by default, and a cut whose sides meet at a spherical joint cannot be welded) but
closes as a point loop is written as ``point``, with the reason in a comment and in the
report. The spec is then loaded as closedchain would load it, and its mobility, actuation
and idle freedoms are reported.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .sources import default_name, read_description

#: Random starting guesses for testing whether one loop closes on its own.
CLOSE_TRIES = 12


@dataclass(frozen=True)
class InitResult:
    """A spec written from a description.

    Attributes:
        text: The spec (TOML).
        inferred: What was read from the description (one line each).
        unresolved: What the description does not say or what could not be used.
        changed: Loops whose type was changed from the description's, with the reason.
    """

    text: str
    inferred: tuple[str, ...]
    unresolved: tuple[str, ...]
    changed: tuple[str, ...]


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, Sequence):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def _weld_residuals(spec: Any, seed: int = 0) -> dict[int, tuple[float, float | None]]:
    """For each weld loop of ``spec`` (by index) that cannot close on its own: its best
    residual as a weld and as a point loop [m, rad] (``None``: not tried)."""
    from .assembly import CLOSURE_TOL
    from .diagnose import LoopEquations, best_alone
    from .idle import NONE
    from .loops import loop_type
    from .mechanism import Mechanism

    mech = Mechanism(spec, idle=NONE)  # no idle search: the loops may not close as written
    rng = np.random.default_rng(seed)
    guesses = [mech.nominal(), *mech.random_configurations(rng, CLOSE_TRIES)]
    tol = CLOSURE_TOL * mech.length_scale
    out: dict[int, tuple[float, float | None]] = {}
    for i, lp in enumerate(mech.loops):
        if lp.type != "weld":
            continue
        r_weld = best_alone(mech, LoopEquations(mech, lp), guesses)
        if r_weld > tol:
            r_point = best_alone(mech, LoopEquations(mech, lp, loop_type("point")), guesses)
            out[i] = (r_weld, r_point if r_point > tol else 0.0)
    return out


def init_spec(source: str | Path, out: str | Path | None = None, *,
              test_welds: bool = True) -> InitResult:
    """Write a spec from a robot description.

    Args:
        source: The description (URDF with ``robot.yaml``, MJCF, xacro).
        out: Where the spec will be written (``urdf`` is made relative to its folder);
            ``None``: the current folder.
        test_welds: Test each weld loop and write ``point`` for those that only close so.

    Raises:
        SpecError: The description is wrong (naming the file and entry).
    """
    from .spec import spec_from_dict

    src = Path(source).resolve()
    desc = read_description(src)
    out_dir = (Path(out).resolve().parent if out is not None else Path.cwd().resolve())
    rel = os.path.relpath(src, out_dir)
    name = default_name(src)
    tables = dict(desc.tables)
    loops = [dict(lp) for lp in tables.get("loops", [])]
    changed: list[str] = []
    notes: dict[int, str] = {}
    if test_welds and loops:
        base = spec_from_dict({"name": name, "urdf": str(src), **tables}, str(src), src.parent)
        for i, (r_weld, r_point) in _weld_residuals(base).items():
            lp = loops[i]
            if r_point == 0.0:
                why = (f"the weld cannot close (best residual {r_weld:.3g} [m, rad]); as a "
                       "point loop it closes")
                lp["type"] = "point"
                notes[i] = why
                changed.append(f"loop {lp['name']}: weld -> point: {why}")
            else:
                notes[i] = f"closes neither as weld ({r_weld:.3g}) nor as point ({r_point:.3g})"
                changed.append(f"loop {lp['name']}: {notes[i]}; check its frames")
    lines = [f"# Written by closedchain init from {src.name} ({desc.kind}); edit freely.",
             f"name = {_toml_value(name)}", f"urdf = {_toml_value(rel)}",
             f"description = {_toml_value(f'from {src.name}')}"]
    for i, lp in enumerate(loops):
        lines += ["", "[[loops]]"]
        if i in notes:
            lines.append(f"# {notes[i]}")
        lines += [f"{k} = {_toml_value(v)}" for k, v in lp.items()]
    for key in ("actuation", "end_effector", "nominal", "locked"):
        if tables.get(key):
            lines += ["", f"[{key}]"] + [f"{k} = {_toml_value(v)}" for k, v in tables[key].items()]
    if "actuation" not in tables:
        lines += ["", "[actuation]", "# the description names no actuators: list them",
                  "joints = []"]
    return InitResult("\n".join(lines) + "\n", desc.inferred, desc.unresolved, tuple(changed))
