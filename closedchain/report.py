"""Human-readable text for ``info``, ``analyze``, ``scan`` and ``modes`` (the JSON comes from the
dataclasses)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .classify import TYPES, Classification
from .summary import MechanismInfo

if TYPE_CHECKING:  # the scan package imports this module's labels; no cycle at run time
    from .aspects import Connection
    from .mechanism import Mechanism
    from .modes import ModesResult
    from .scan.results import ScanResult
    from .scan.stack import SliceStack


def _fmt(x: float | None, spec: str = ".3g") -> str:
    return "—" if x is None else format(x, spec)


def _values(d: dict[str, Any], spec: str = "+.4f") -> str:
    def clean(x: float) -> float:  # no "-0.000" for round-off
        return 0.0 if abs(float(format(x, spec))) == 0 else x

    parts = []
    for k, v in d.items():
        v = [clean(x) for x in v] if isinstance(v, list) else clean(v)
        if isinstance(v, list):
            parts.append(f"{k}=[{', '.join(format(x, '.4g') for x in v)}]")
        else:
            parts.append(f"{k}={format(v, spec)}")
    return "  ".join(parts)


def type_labels(c: Classification) -> list[str]:
    """``configuration-space``, ``actuator (degenerate)``, ``end-effector``... for c.types."""
    out = []
    for t in c.types:
        label = t.replace("_", "-")
        if t == "actuator" and c.actuator_singularity:
            label += f" ({c.actuator_singularity})"
        out.append(label)
    return out


def _idle_lines(idle: dict[str, Any] | None) -> list[str]:
    if not idle:
        return []
    line = (f"  idle freedoms: {idle['count']} ({', '.join(idle['joints'])} turn without moving "
            "any joint origin or axis, loop point, actuator or output)")
    if not idle["quotient"]:
        return [line + "; kept"]
    locks = ", ".join(f"{n} = {v:.4g}" for n, v in idle["locked"].items())
    return [line, f"    quotiented out by locking {locks}: the mobility and every rank are the "
                  'mechanism\'s without them (idle = "keep" in the spec keeps them)']


def info_text(info: MechanismInfo) -> str:
    """The ``closedchain info`` report."""
    lines = [f"{info.mechanism}" + (f" — {info.description}" if info.description else ""),
             f"  spec {info.spec}", f"  urdf {info.urdf}",
             f"  nq = {info.nq}, nv = {info.nv}, length scale L = {info.length_scale:.4g} m", "",
             "  joints (configuration order):"]
    for j in info.joints:
        lim = ""
        if j.lower is not None and j.upper is not None:
            lim = f"  limits [{j.lower:.4g}, {j.upper:.4g}]"
        act = "  actuated" if j.actuated else ""
        lines.append(f"    {j.name:<20} {j.kind:<11}{act}{lim}")
    lines += ["", "  loops:"]
    for lp in info.loops:
        lines.append(f"    {lp.name:<20} {lp.type:<9} {lp.frames[0]} = {lp.frames[1]}  "
                     f"({lp.equations} equations)")
    lines += ["",
              f"  loop equations {info.equations}, generic constraint rank {info.constraint_rank}"
              f" (measured on {info.samples['assembled']} assembled samples)",
              f"  mobility m = {info.mobility}",
              *_idle_lines(info.idle),
              f"  actuators: {', '.join(info.actuated) or '(none)'} — {info.n_actuated} DoF, "
              f"{info.actuation}"]
    if info.end_effector:
        ee = info.end_effector
        lines.append(f"  end effector: {ee['frame']}, outputs {', '.join(ee['outputs'])}, "
                     f"generic rank {ee['rank_generic']}")
    else:
        lines.append("  end effector: (none)")
    if info.parameters:
        lines.append("  design parameters [m]:")
        for p in info.parameters:
            b = ""
            if p["min"] is not None or p["max"] is not None:
                b = f"  bounds [{p['min']}, {p['max']}]"
            lines.append(f"    {p['name']:<12} {p['value']:<8.4g} sets {', '.join(p['sets'])}{b}")
    for w in info.warnings:
        lines.append(f"  warning: {w}")
    return "\n".join(lines)


def classification_text(c: Classification) -> str:
    """The ``closedchain analyze`` report."""
    lines = [f"{c.mechanism} at {_values(c.q)}", f"  loop residual {c.residual:.2g}, "
             f"mobility {c.mobility}"]
    if c.singular:
        head = "  SINGULAR: " + ", ".join(type_labels(c))
        if c.gosselin_angeles:
            head += f"; Gosselin–Angeles type {c.gosselin_angeles}"
        lines.append(head)
    else:
        lines.append("  regular (no singularity)")
    r, s = c.ranks, c.sigma_min
    # under-actuated (fewer actuators than the mobility): the actuators are to move
    # independently, so rank S_a·T is compared with their number, not with dim T
    under = r.actuator_full < c.mobility
    lines.append("  matrix                 rank expected  σmin/scale")
    rows: list[tuple[str, int, int | None, float | None]] = [
        ("constraint H", r.constraint, r.constraint_generic, s.constraint),
        ("actuator S_a·T", r.actuator, r.actuator_full, s.actuator)]
    if r.end_effector is not None:
        rows.append(("end effector J_e·T", r.end_effector, r.end_effector_generic,
                     s.end_effector))
    for name, rk, gen, sig in rows:
        flag = "   < lost rank" if (gen is not None and rk < gen) else ""
        lines.append(f"  {name:<20} {rk:>6} {gen if gen is not None else '—':>8}  "
                     f"{_fmt(sig, '.2e'):>9}{flag}")
    if under:
        na = r.actuator_full
        lines.append(f"  under-actuated: {na} actuator{'s' if na != 1 else ''} for mobility "
                     f"{c.mobility}; rank S_a·T is compared with the number of actuators")
    mp = c.manipulability
    if r.end_effector is not None:
        why = ""
        if under:
            why = "  (undefined: fewer actuators than the mobility)"
        elif "actuator" in c.types or "configuration_space" in c.types:
            why = "  (undefined: G = (S_a T)ᵀ(S_a T) is not invertible)"
        elif "end_effector" in c.types:
            why = "  (condition number infinite)"
        lines.append(f"  manipulability: condition number {_fmt(mp.condition_number)}, volume "
                     f"{_fmt(mp.volume)}{why}")
    if c.self_motion:
        lines.append(f"  self-motion with actuators locked: {_values(c.self_motion, '+.3f')}")
    elif c.degeneracy and c.actuator_singularity == "nondegenerate":
        lines.append("  locked actuators: no finite self-motion (the mechanism is a structure "
                     "here; actuator forces can break it apart)")
    for d in c.lost_output_directions:
        lines.append(f"  lost output direction: {_values(d, '+.3f')}")
    for n in c.notes:
        lines.append(f"  note: {n}")
    return "\n".join(lines)


#: Singular branches and points ``scan`` prints per singular set (type combination); all
#: of them are in scan.json.
EXAMPLES = 3


def scan_text(result: ScanResult, examples: int = EXAMPLES) -> str:
    """The summary ``closedchain scan`` prints at the end: counts per type, then at most
    ``examples`` branches and points of each set (same types; 0: counts only) and how many
    more there are."""
    c = result.cover
    lines = [f"{result.mechanism}: mobility {result.mobility}, {len(c.q)} configurations on "
             f"{c.branches} traced curves ({c.method}"
             + (f", slices of {c.slice_joint}" if c.slice_joint else "") + ")"]
    if c.method == "sampling":
        lines.append(f"  note: {c.to_json()['note']}")
    limit_ends = c.curve_ends().get("limit", 0)
    if limit_ends:
        lines.append(f"  {limit_ends} traced curve ends at joint limits (the C-space is cut "
                     "there; not singularities)")
    if result.hold:
        held = "  ".join(f"{h.name}={h.value:g}" for h in result.hold)
        lines.append(f"  slice: {held} held, slice mobility {result.slice_mobility}"
                     + radii_text(result))
    lines.append(aspects_line(result))
    counts = result.counts()
    for k in TYPES:
        d = result.nearest[k]
        near = f"nearest to the nominal pose {d:.3g}" if d is not None else "none found"
        lines.append(f"  {k.replace('_', '-'):<20} {counts[k]['points']:>3} points "
                     f"{counts[k]['branches']:>3} branches   {near}")
    lines += untraced_lines(result)
    if examples <= 0:
        return "\n".join(lines)
    shown: dict[tuple[str, str], int] = {}  # (branch / point, set) -> printed or not
    more: dict[tuple[str, str], int] = {}  # ... -> not printed
    for b in result.singular_branches:
        kind = b.types and ", ".join(b.types)
        sub = f" ({b.actuator_singularity})" if b.actuator_singularity else ""
        key = ("branch", f"{kind}{sub}")
        shown[key] = shown.get(key, 0) + 1
        if shown[key] > examples:
            more[key] = more.get(key, 0) + 1
            continue
        lines.append(f"  branch: {kind}{sub}, {len(b.configurations)} samples"
                     + (", closed" if b.closed else "")
                     + (", cut by the joint limits" if "limit" in b.ends else ""))
    for p in result.singular_points:
        cl = p.classification
        key = ("point", ", ".join(cl.types))
        shown[key] = shown.get(key, 0) + 1
        if shown[key] > examples:
            more[key] = more.get(key, 0) + 1
            continue
        lines.append(f"  point: {', '.join(cl.types)} at "
                     + " ".join(f"{k}={v:+.4f}" for k, v in cl.q.items()
                                if not isinstance(v, list))
                     + (f"  ({p.branches} branches meet)" if p.branches else ""))
    for (what, kind), n in more.items():
        plural = {"branch": "branches", "point": "points"}[what] if n > 1 else what
        lines.append(f"  ... and {n} more {plural}: {kind} (all in scan.json)")
    return "\n".join(lines)


def untraced_counts(result: ScanResult) -> dict[str, int]:
    """Per type, the points where the tracing's extended system is degenerate
    (:attr:`~closedchain.scan.results.SingularPoint.untraced`)."""
    out: dict[str, int] = {}
    for p in result.singular_points:
        if p.untraced:
            for k in p.classification.types:
                out[k] = out.get(k, 0) + 1
    return out


def untraced_lines(result: ScanResult) -> list[str]:
    """The scan summary's note on the points that were not traced (:func:`untraced_counts`)."""
    n = untraced_counts(result)
    if not n:
        return []
    which = ", ".join(f"{c} {k.replace('_', '-')}" for k, c in n.items())
    return [f"  note: {which} points were not traced: the extended system is degenerate "
            "through them (nullity > 1: two singular sets, or two sheets of the slice, meet "
            "there -- often all along a curve, which such points then sample)"]


def aspects_line(result: ScanResult) -> str:
    """The scan summary's line on the aspects (:mod:`closedchain.aspects`)."""
    if result.aspects is None:
        return f"  aspects: not defined ({result.aspects_note or 'no cover'})"
    return (f"  aspects: {result.aspects} (components of the "
            + ("slice" if result.hold else "C-space")
            + " minus the actuator singular set)")


def radii_text(result: ScanResult) -> str:
    """A held slice's free disks, as its summary line ends: ``; free radius R m; in the
    nominal's mode R m`` (each where it is defined)."""
    out = ""
    if result.free_radius is not None:
        out += f"; free radius {result.free_radius:.4g} m"
    if result.mode_free_radius is not None:
        out += f"; in the nominal's mode {result.mode_free_radius:.4g} m"
    return out


def stack_text(stack: SliceStack) -> str:
    """The summary of a stack of slices: one line per slice."""
    name = stack.axis.name
    lines = [f"{stack.axis.n} slices along {name} from {stack.axis.lo:g} to "
             f"{stack.axis.hi:g}"]
    for v, s in zip(stack.axis.values(), stack.slices, strict=True):
        if isinstance(s, str):
            lines.append(f"  {name}={v:<8.4g} failed: {s}")
            continue
        counts, untraced = s.counts(), untraced_counts(s)
        sets = ", ".join(f"{k.replace('_', '-')} {c['points']} points"
                         + (f" ({untraced[k]} untraced)" if k in untraced else "")
                         + f" {c['branches']} branches"
                         for k, c in counts.items() if c["points"] or c["branches"]) or \
            "no singular set"
        lines.append(f"  {name}={v:<8.4g} {sets}{radii_text(s)}")
    if stack.free_radius is not None:
        lines.append(f"  smallest free radius over the slices: {stack.free_radius:.4g} m")
    if stack.mode_free_radius is not None:
        lines.append("  smallest free radius in the nominal's mode over the slices: "
                     f"{stack.mode_free_radius:.4g} m")
    return "\n".join(lines)


def modes_text(result: ModesResult, mech: Mechanism) -> str:
    """The text of ``closedchain modes``: a table, one row a mode."""
    held = "  ".join(f"{h.name}={h.value:g}" for h in result.hold)
    lines = [f"{result.mechanism}: {result.count} mode{'s' if result.count != 1 else ''} "
             f"with {held} held"
             + ("" if result.distinct_outputs in (None, result.count) else
                f" ({result.distinct_outputs} distinct end-effector output values)")
             + ("" if result.complete else " (not complete: " + (
                 "a homotopy path neither converged nor went to infinity"
                 if result.method.startswith("gough-stewart-homotopy") else
                 "a traced curve ended where it could not be followed") + ", see --json)"),
             f"  method: {result.method}"]
    if result.twins:
        lines.append(f"  {result.twins} more joint-space solution(s) are twins of these (the "
                     "same bodies in the same places; other angles inside ball joints "
                     "modelled as revolutes), not reported")
    if result.aspect_count is not None:
        lines.append(f"  aspects: {result.aspect_count} in the C-space (components without "
                     "actuator singularities); the column gives each mode's")
    elif result.aspects_note:
        lines.append(f"  aspects: not defined ({result.aspects_note})")
    if not result.modes:
        return "\n".join(lines)
    free = [n for n in mech.joint_names if n not in {h.name for h in result.hold}]
    asp = result.aspects
    head = f"  {'#':>3}  {'singularity':<28} {'σ_act':>8} {'σ_ee':>8}  " \
        + ("aspect  " if asp is not None else "") + "joints"
    lines.append(head)
    for i, c in enumerate(result.modes):
        kinds = ", ".join(type_labels(c)) or "regular"
        mark = "  ← nearest" if i == result.nearest else ""
        joints = _values({k: c.q[k] for k in free if k in c.q}, "+.3f")
        a = "" if asp is None else f"{'—' if asp[i] is None else asp[i]!s:>6}  "
        lines.append(f"  {i:>3}  {kinds:<28} {_fmt(c.sigma_min.actuator, '8.2g')} "
                     f"{_fmt(c.sigma_min.end_effector, '8.2g')}  {a}{joints}{mark}")
    return "\n".join(lines)


def connection_text(c: Connection, mech: Mechanism) -> str:
    """The text of ``closedchain connect``: the answer, then the path (one line a
    configuration) or the singular sets that separate the two configurations."""
    held = ("  (" + "  ".join(f"{h.name}={h.value:g}" for h in c.hold) + " held)") \
        if c.hold else ""
    lines = [f"{c.mechanism}: {c.reason}{held}"]
    if c.connected:
        lines.append(f"  smallest actuator σ along the path {float(c.sigma.min()):.3g}")
        for i, (q, s) in enumerate(zip(c.path, c.sigma, strict=True)):
            lines.append(f"  {i:>4}  σ_act {s:8.3g}  {_values(mech.q_to_values(q), '+.4f')}")
        return "\n".join(lines)
    for s in c.separated_by:
        sub = f" ({s['actuator_singularity']})" if s["actuator_singularity"] else ""
        ga = f", Gosselin–Angeles {s['gosselin_angeles']}" if s["gosselin_angeles"] else ""
        lines.append(f"  separated by {s['kind']} {s['index']}: "
                     f"{', '.join(t.replace('_', '-') for t in s['types'])}{sub}{ga}, "
                     f"e.g. at {_values(s['q'], '+.4f')}")
    return "\n".join(lines)
