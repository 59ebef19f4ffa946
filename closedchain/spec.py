"""Reading and validating mechanism specs (TOML).

A spec names a URDF and says which frames close which loops, which joints are actuated and
where the end effector is. The keys below are a public contract::

    name = "five_bar"
    urdf = "five_bar.urdf"             # relative to the spec, or "example-robot-data:<name>"
    [[loops]]
    name = "closure"
    frames = ["left_tip", "right_tip"] # two link (or Pinocchio frame) names; either may be
                                       # { frame = "rod", xyz = [0, 0, 0.12], rpy = [0, 0, 0] }
                                       # (a point offset from that frame [m, rad])
    type = "point"                     # "point" (3 eq.), "weld" (6 eq.), "revolute" (5 eq.)
    [actuation]
    joints = ["j1", "j5"]
    [end_effector]                     # optional
    frame = "left_tip"
    outputs = ["x", "y"]               # subset of x y z rx ry rz; default all six

Extensions (all optional): ``[parameters]`` (design parameters for sweeps),
``description``, ``base = "fixed" | "free"`` (a free-flyer root
joint), ``length_scale`` [m] (the characteristic length used to make ranks unit-free, see
:mod:`closedchain.mechanism`), and a ``[nominal]`` table of joint values giving the nominal
pose / assembly mode, ``[locked]`` joints, ``idle = "quotient" | "keep"`` (see
:mod:`closedchain.idle`).

``urdf`` may also name an MJCF or xacro file, or a URDF with a Gepetto ``robot.yaml``
beside it (:mod:`closedchain.sources`): the tables the spec leaves out (``loops``,
``actuation``, ``end_effector``, ``nominal``, ``locked``) then come from the description, and
:func:`load_spec` takes such a file in place of a spec.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .exceptions import SpecError
from .loops import loop_type
from .loops import names as loop_type_names
from .sources import DESCRIPTION_SUFFIXES, default_name

OUTPUTS: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
ERD_PREFIX = "example-robot-data:"

_TOP_KEYS = {
    "name", "urdf", "loops", "actuation", "end_effector", "description", "base",
    "length_scale", "nominal", "parameters", "locked", "idle", "limits",
}
#: ``idle`` values: quotient idle freedoms out (default) or keep them.
IDLE_CHOICES = ("quotient", "keep")
_PARAM_KEYS = {"default", "set", "min", "max", "description"}
_LOOP_KEYS = {"name", "frames", "type", "at"}
_FRAME_KEYS = {"frame", "xyz", "rpy"}
#: A loop frame named this is a fixed point of the world (an anchor), placed by ``at``.
WORLD = "world"
_EE_KEYS = {"frame", "outputs"}
_ACT_KEYS = {"joints"}


@dataclass(frozen=True)
class LoopSpec:
    """One loop closure: a cut of the closed chain between two frames.

    Attributes:
        name: Loop name (unique in the spec).
        frames: The two frames that the closure joins.
        type: ``"point"``, ``"weld"`` or ``"revolute"``.
    """

    name: str
    frames: tuple[str, str]
    type: str
    at: tuple[float, ...] | str | None = None
    #: Per frame, its offset ``(x, y, z, roll, pitch, yaw)`` [m, rad] in that frame, or
    #: ``None`` (the frame itself).
    offsets: tuple[tuple[float, ...] | None, tuple[float, ...] | None] = (None, None)

    @property
    def equations(self) -> int:
        """Number of scalar loop equations this closure contributes."""
        return loop_type(self.type).size


@dataclass(frozen=True)
class EndEffectorSpec:
    """The output frame and which of its motions count as outputs.

    Attributes:
        frame: Frame name.
        outputs: Subset of ``x y z`` (world position [m]) and ``rx ry rz`` (world angular
            velocity [rad/s]) in the order given.
    """

    frame: str
    outputs: tuple[str, ...]


@dataclass(frozen=True)
class ParameterTarget:
    """One placement a design parameter sets: a joint's or a frame's origin coordinate.

    Attributes:
        kind: ``"joint"`` (the joint's placement in its parent) or ``"frame"`` (the frame's
            placement in its parent joint).
        name: Joint or frame name.
        axis: 0, 1, 2 for the origin's x, y, z.
    """

    kind: str
    name: str
    axis: int


@dataclass(frozen=True)
class ParameterSpec:
    """A design parameter [m]: ``L2 = { default = 1.0, set = [{ frame = "tip", origin = "x" }] }``.

    Attributes:
        name: Parameter name.
        default: The nominal value (the URDF's should agree; a sweep gives the parameters it
            does not vary this value).
        targets: Placements it sets (all move together).
        min: Lower bound (or ``None``).
        max: Upper bound (or ``None``).
    """

    name: str
    default: float
    targets: tuple[ParameterTarget, ...]
    min: float | None = None
    max: float | None = None


@dataclass(frozen=True)
class MechanismSpec:
    """A validated mechanism spec. Use :func:`load_spec` to build one from a TOML file.

    Attributes:
        name: Mechanism name.
        source: Path of the TOML file (or ``"<dict>"``).
        urdf: The ``urdf`` value as written.
        urdf_path: The resolved URDF path.
        package_dirs: Folders used to resolve ``package://`` mesh URIs.
        loops: Loop closures.
        actuated: Actuated joint names.
        end_effector: Output frame spec, or ``None``.
        base: ``"fixed"`` or ``"free"`` (free-flyer root joint).
        length_scale: Characteristic length [m], or ``None`` to derive it from the model.
        nominal: Nominal joint values by name [rad or m]; a list for multi-DoF joints.
        description: Free text.
    """

    name: str
    source: str
    urdf: str
    urdf_path: Path
    package_dirs: tuple[Path, ...]
    loops: tuple[LoopSpec, ...]
    actuated: tuple[str, ...]
    end_effector: EndEffectorSpec | None = None
    base: Literal["fixed", "free"] = "fixed"
    length_scale: float | None = None
    nominal: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""
    parameters: tuple[ParameterSpec, ...] = ()
    locked: Mapping[str, float] = field(default_factory=dict)
    #: ``[limits]``: joint name -> (lower, upper) [rad or m], in place of the URDF's.
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    #: ``"quotient"``: idle freedoms are found and locked out; ``"keep"``: not.
    idle: str = "quotient"
    #: The robot description's kind (:attr:`closedchain.sources.Description.kind`).
    description_kind: str = "urdf"
    #: Entries that came from the description: spec key prefix -> (file, entry there).
    origins: Mapping[str, tuple[str, str]] = field(default_factory=dict)

    def locate(self, key: str) -> tuple[str, str]:
        """``(file, entry)`` of a spec key: the spec's own, or where the description that
        supplied it says it (``loops[0].frames`` -> ``robot.yaml``, ``closed_loop[0]``)."""
        for prefix, (file, entry) in self.origins.items():
            if key == prefix or key.startswith(prefix + ".") or key.startswith(prefix + "["):
                return file, entry + key[len(prefix):]
        return self.source, key


def example_robot_data_dir() -> Path:
    """Folder of the robots shipped by the installed ``example-robot-data`` distribution.

    The PyPI wheel (6.x) ships only data, under ``share/example-robot-data/robots``.

    Raises:
        FileNotFoundError: The distribution is not installed or holds no robots folder.
    """
    import importlib.metadata

    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise FileNotFoundError("the example-robot-data package is not installed") from exc
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "robots" in parts and parts[-1].endswith(".urdf"):
            i = parts.index("robots")
            return Path(str(dist.locate_file(Path(*parts[: i + 1])))).resolve()
    raise FileNotFoundError("example-robot-data holds no robots/ folder")


def resolve_example_robot(name: str) -> tuple[Path, Path]:
    """Resolve ``<name>`` of ``example-robot-data:<name>`` to ``(urdf_path, package_dir)``.

    ``name`` is either a path below the ``robots`` folder (``panda_description/urdf/panda.urdf``)
    or the stem of a URDF shipped there (``panda``, ``solo12``, ``talos_reduced``).

    Raises:
        FileNotFoundError: With the list of available names.
    """
    root = example_robot_data_dir()
    if "/" in name:
        p = root / name
        if p.is_file():
            return p, root
        raise FileNotFoundError(f"no file {name!r} under {root}")
    hits = sorted(root.glob(f"*/*/{name}.urdf"))
    if len(hits) >= 1:
        return hits[0], root
    names = sorted({p.stem for p in root.glob("*/*/*.urdf")})
    raise FileNotFoundError(
        f"example-robot-data has no robot {name!r}; available: {', '.join(names)}"
    )


def _check_keys(file: str, table: Mapping[str, Any], allowed: set[str], where: str) -> None:
    for k in table:
        if k not in allowed:
            key = f"{where}.{k}" if where else k
            raise SpecError(file, key, f"unknown key; valid keys: {', '.join(sorted(allowed))}")


def _str(file: str, table: Mapping[str, Any], key: str, where: str, required: bool = True) -> str:
    full = f"{where}.{key}" if where else key
    if key not in table:
        if required:
            raise SpecError(file, full, "missing (required)")
        return ""
    v = table[key]
    if not isinstance(v, str) or not v.strip():
        raise SpecError(file, full, f"must be a non-empty string, got {v!r}")
    return v


def _str_list(file: str, v: Any, key: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(s, str) and s for s in v):
        raise SpecError(file, key, f"must be a list of names, got {v!r}")
    if len(set(v)) != len(v):
        raise SpecError(file, key, f"lists a name twice: {v!r}")
    return tuple(v)


def spec_from_dict(data: Mapping[str, Any], source: str = "<dict>",
                   base_dir: Path | None = None) -> MechanismSpec:
    """Validate a parsed spec table.

    Args:
        data: The parsed TOML.
        source: Name used in error messages.
        base_dir: Folder that relative ``urdf`` paths are resolved against.

    Raises:
        SpecError: Naming the file and key at fault.
    """
    f = source
    base_dir = base_dir or Path.cwd()
    _check_keys(f, data, _TOP_KEYS, "")
    name = _str(f, data, "name", "")
    urdf = _str(f, data, "urdf", "")
    if urdf.startswith(ERD_PREFIX):
        try:
            urdf_path, pkg = resolve_example_robot(urdf[len(ERD_PREFIX):])
        except FileNotFoundError as exc:
            raise SpecError(f, "urdf", str(exc)) from None
        # meshes are "package://example-robot-data/robots/...": the package folder's parent
        package_dirs: tuple[Path, ...] = (pkg.parent.parent, pkg)
        kind = "urdf"
        origins: dict[str, tuple[str, str]] = {}
    else:
        src = (base_dir / urdf).resolve()
        if not src.is_file():
            raise SpecError(f, "urdf", f"URDF file not found: {src}")
        from .sources import read_description

        desc = read_description(src)
        urdf_path, package_dirs, kind = desc.urdf_path, desc.package_dirs, desc.kind
        # the tables the spec leaves out come from the description (robot.yaml, MJCF, ...)
        origins = {k: v for k, v in desc.origins.items() if k.split("[")[0].split(".")[0]
                   not in data}
        data = {**desc.tables, **data}

    raw_loops = data.get("loops", [])
    if not isinstance(raw_loops, list) or not all(isinstance(t, dict) for t in raw_loops):
        raise SpecError(f, "loops", "must be an array of tables ([[loops]])")
    loops: list[LoopSpec] = []
    for i, t in enumerate(raw_loops):
        w = f"loops[{i}]"
        _check_keys(f, t, _LOOP_KEYS, w)
        lname = _str(f, t, "name", w, required=False) or f"loop{i}"
        if "frames" not in t:
            raise SpecError(f, f"{w}.frames", "missing (required)")
        frames, offsets = _loop_frames(f, t["frames"], f"{w}.frames")
        ltype = t.get("type", "point")
        if not isinstance(ltype, str) or ltype not in loop_type_names():
            raise SpecError(f, f"{w}.type", f"unknown loop type {ltype!r}; valid: "
                                            f"{', '.join(loop_type_names())}")
        if any(lp.name == lname for lp in loops):
            raise SpecError(f, f"{w}.name", f"loop name {lname!r} used twice")
        at = t.get("at")
        if frames[0] == WORLD:
            raise SpecError(f, f"{w}.frames", f'put "{WORLD}" second: [frame, "{WORLD}"]')
        if frames[1] == WORLD:
            at = "nominal" if at is None else at
            if at != "nominal" and not (
                    isinstance(at, list) and len(at) in (3, 6)
                    and all(isinstance(x, int | float) and not isinstance(x, bool)
                            and math.isfinite(x) for x in at)):
                raise SpecError(f, f"{w}.at", 'must be "nominal" (where the frame is at the '
                                              "nominal pose) or [x, y, z] or "
                                              f"[x, y, z, roll, pitch, yaw], got {at!r}")
            at = at if at == "nominal" else tuple(float(x) for x in at)
        elif at is not None:
            raise SpecError(f, f"{w}.at", f'only for a loop to "{WORLD}"')
        if frames[1] == WORLD and offsets[1] is not None:
            raise SpecError(f, f"{w}.frames[1]", f'"{WORLD}" takes no offset: place it by "at"')
        loops.append(LoopSpec(lname, (frames[0], frames[1]), ltype, at, offsets))

    act = data.get("actuation", {})
    if not isinstance(act, dict):
        raise SpecError(f, "actuation", "must be a table with a 'joints' list")
    _check_keys(f, act, _ACT_KEYS, "actuation")
    raw = act.get("joints", [])
    actuated = ("*",) if raw == "all" else _str_list(f, raw, "actuation.joints")

    ee = None
    if "end_effector" in data:
        t = data["end_effector"]
        if not isinstance(t, dict):
            raise SpecError(f, "end_effector", "must be a table")
        _check_keys(f, t, _EE_KEYS, "end_effector")
        frame = _str(f, t, "frame", "end_effector")
        outputs = _str_list(f, t.get("outputs", list(OUTPUTS)), "end_effector.outputs")
        for o in outputs:
            if o not in OUTPUTS:
                raise SpecError(f, "end_effector.outputs",
                                f"unknown output {o!r}; valid: {', '.join(OUTPUTS)}")
        if not outputs:
            raise SpecError(f, "end_effector.outputs", "must list at least one output")
        ee = EndEffectorSpec(frame, outputs)

    base = data.get("base", "fixed")
    if base not in ("fixed", "free"):
        raise SpecError(f, "base", f"must be 'fixed' or 'free', got {base!r}")

    length_scale = data.get("length_scale")
    if length_scale is not None and (
        isinstance(length_scale, bool) or not isinstance(length_scale, int | float)
        or not math.isfinite(length_scale) or length_scale <= 0
    ):
        raise SpecError(f, "length_scale", f"must be a positive number [m], got {length_scale!r}")

    nominal = data.get("nominal", {})
    if not isinstance(nominal, dict):
        raise SpecError(f, "nominal", "must be a table of joint values")
    for k, v in nominal.items():
        vals = v if isinstance(v, list) else [v]
        if not all(isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
                   for x in vals):
            raise SpecError(f, f"nominal.{k}", f"must be a finite number (or list), got {v!r}")

    description = data.get("description", "")
    if not isinstance(description, str):
        raise SpecError(f, "description", "must be a string")
    parameters = _parameters(f, data.get("parameters", {}))
    locked = data.get("locked", {})
    if not isinstance(locked, dict):
        raise SpecError(f, "locked", "must be a table of joint values")
    for k, v in locked.items():
        _number(f, f"locked.{k}", v, _JOINT_UNIT)
    limits = _limits(f, data.get("limits", {}))
    idle = data.get("idle", "quotient")
    if idle not in IDLE_CHOICES:
        raise SpecError(f, "idle", f"must be one of {', '.join(IDLE_CHOICES)}, got {idle!r}")

    return MechanismSpec(
        name=name, source=f, urdf=urdf, urdf_path=urdf_path, package_dirs=package_dirs,
        loops=tuple(loops), actuated=actuated, end_effector=ee, base=base,
        length_scale=None if length_scale is None else float(length_scale),
        nominal=dict(nominal), description=description, parameters=parameters,
        locked={k: float(v) for k, v in locked.items()}, limits=limits, idle=idle,
        description_kind=kind,
        origins=origins,
    )


Offset = tuple[float, ...]


def _loop_frames(f: str, v: Any, key: str
                 ) -> tuple[tuple[str, str], tuple[Offset | None, Offset | None]]:
    """``frames``: two names, each either a string or ``{ frame, xyz, rpy }``."""
    if not isinstance(v, list) or len(v) != 2:
        raise SpecError(f, key, f"must name exactly two frames, got {v!r}")
    names: list[str] = []
    offsets: list[tuple[float, ...] | None] = []
    for i, e in enumerate(v):
        k = f"{key}[{i}]"
        if isinstance(e, str) and e:
            names.append(e)
            offsets.append(None)
            continue
        if not isinstance(e, dict):
            raise SpecError(f, k, f'must be a frame name or {{ frame = "...", xyz = [x, y, z] }}'
                                  f", got {e!r}")
        _check_keys(f, e, _FRAME_KEYS, k)
        names.append(_str(f, e, "frame", k))
        vals: list[float] = []
        for part in ("xyz", "rpy"):
            x = e.get(part, [0.0, 0.0, 0.0])
            if not (isinstance(x, list) and len(x) == 3 and all(
                    isinstance(c, int | float) and not isinstance(c, bool) and math.isfinite(c)
                    for c in x)):
                unit = "[m]" if part == "xyz" else "[rad]"
                raise SpecError(f, f"{k}.{part}", f"must be 3 numbers {unit}, got {x!r}")
            vals.extend(float(c) for c in x)
        offsets.append(tuple(vals))
    if names[0] == names[1]:
        raise SpecError(f, key, f"lists a name twice: {names!r}")
    return (names[0], names[1]), (offsets[0], offsets[1])


#: A joint value's unit, by the joint's type (the spec is read before the URDF).
_JOINT_UNIT = " [rad or m]"


def _limits(f: str, table: Any) -> dict[str, tuple[float, float]]:
    """``[limits]``: joint name -> ``[lower, upper]`` [rad or m], lower below upper."""
    if not isinstance(table, dict):
        raise SpecError(f, "limits", "must be a table of [lower, upper] pairs, e.g. "
                                     "j1 = [-1.5, 1.5]")
    out = {}
    for k, v in table.items():
        if not isinstance(v, list) or len(v) != 2:
            raise SpecError(f, f"limits.{k}", f"must be [lower, upper] [rad or m], got {v!r}")
        lo, hi = (_number(f, f"limits.{k}", x, _JOINT_UNIT) for x in v)
        if not lo < hi:
            raise SpecError(f, f"limits.{k}", f"lower {lo:g} must be below upper {hi:g}")
        out[k] = (lo, hi)
    return out


def _number(f: str, key: str, v: Any, unit: str = "") -> float:
    """``v`` as a float; a message naming ``key`` (and the unit, e.g. ``" [rad or m]"``)
    if it is not a finite number."""
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise SpecError(f, key, f"must be a finite number{unit}, got {v!r}")
    return float(v)


def _parameters(f: str, table: Any) -> tuple[ParameterSpec, ...]:
    if not isinstance(table, dict):
        raise SpecError(f, "parameters", "must be a table of parameters")
    out = []
    for name, t in table.items():
        w = f"parameters.{name}"
        if not isinstance(t, dict):
            raise SpecError(f, w, "must be a table { default = ..., set = [...] }")
        _check_keys(f, t, _PARAM_KEYS, w)
        if "default" not in t:
            raise SpecError(f, f"{w}.default", "missing (required)")
        default = _number(f, f"{w}.default", t["default"])
        lo = _number(f, f"{w}.min", t["min"]) if "min" in t else None
        hi = _number(f, f"{w}.max", t["max"]) if "max" in t else None
        if lo is not None and hi is not None and lo > hi:
            raise SpecError(f, w, f"min {lo} > max {hi}")
        if (lo is not None and default < lo) or (hi is not None and default > hi):
            raise SpecError(f, f"{w}.default", f"{default} is outside [min, max]")
        sets = t.get("set")
        if not isinstance(sets, list) or not sets:
            raise SpecError(f, f"{w}.set", "must be a non-empty list of "
                                           '{ joint = "...", origin = "x" } or { frame = ... }')
        targets = []
        for i, st in enumerate(sets):
            k = f"{w}.set[{i}]"
            if not isinstance(st, dict):
                raise SpecError(f, k, "must be a table")
            _check_keys(f, st, {"joint", "frame", "origin"}, k)
            kinds = [x for x in ("joint", "frame") if x in st]
            if len(kinds) != 1:
                raise SpecError(f, k, "give exactly one of joint = ... or frame = ...")
            axis = st.get("origin")
            if axis not in ("x", "y", "z"):
                raise SpecError(f, f"{k}.origin", f"must be one of x, y, z, got {axis!r}")
            targets.append(ParameterTarget(kinds[0], _str(f, st, kinds[0], k), "xyz".index(axis)))
        out.append(ParameterSpec(name, default, tuple(targets), lo, hi))
    return tuple(out)


def load_spec(path: str | Path) -> MechanismSpec:
    """Read and validate a mechanism spec file, or a robot description in its place.

    Args:
        path: The TOML file, or a URDF (with a ``robot.yaml`` beside it), MJCF or xacro
            file (:mod:`closedchain.sources`): the spec is then what it says, named after
            the file.

    Raises:
        SpecError: The file is missing, not TOML, or a key is wrong.
    """
    p = Path(path)
    if not p.is_file():
        raise SpecError(str(p), None, "spec file not found")
    if p.suffix.lower() in DESCRIPTION_SUFFIXES:
        return spec_from_dict({"name": default_name(p), "urdf": p.name}, source=str(p),
                              base_dir=p.resolve().parent)
    if p.suffix.lower() in (".yaml", ".yml"):  # a Gepetto robot.yaml is read beside its URDF
        urdfs = sorted(q.name for q in p.parent.glob("*.urdf"))
        beside = f" (here: {', '.join(urdfs)})" if urdfs else ""
        raise SpecError(str(p), None, "a robot.yaml is read beside its URDF: give the URDF "
                        f"file{beside}, or a TOML spec")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SpecError(str(p), None, f"not valid TOML: {exc}") from None
    return spec_from_dict(data, source=str(p), base_dir=p.resolve().parent)
