"""The ``closedchain`` command line: a thin layer over the Python API.

Every :class:`~closedchain.exceptions.ClosedChainError` becomes one message on stderr and
exit code 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import tomllib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import __version__
from .angles import wrap_angle
from .assembly import CLOSURE_TOL, assemble_request
from .classify import DEFAULT_TOL, classify, generic_ranks
from .exceptions import ClosedChainError, ConfigurationError, JointNotFound, SpecError, URDFError
from .mechanism import Mechanism, load
from .report import classification_text, info_text
from .summary import describe

if TYPE_CHECKING:
    import numpy as np

    from .holds import Hold
    from .viz.loft import Mesh


def _closure_tol_option(p: argparse.ArgumentParser) -> None:
    """``--closure-tol``, as analyze and connect take it."""
    p.add_argument("--closure-tol", type=_positive_tol, default=CLOSURE_TOL,
                   help="loop residual accepted as closed, relative to the length scale "
                        f"(default {CLOSURE_TOL:g})")


def _positive_tol(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (0 < x < 1) or not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"must be between 0 and 1, got {text}")
    return x


def parse_values(text: str, option: str) -> dict[str, Any]:
    """Parse a ``--q``-style argument: a JSON object, or ``@file.json``.

    Raises:
        ConfigurationError: Not readable, not JSON, or not an object.
    """
    where = option
    if text.startswith("@"):
        path = Path(text[1:])
        where = f"{option} {path}"
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigurationError(where, f"cannot read file: {exc.strerror}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigurationError(where, f"not valid JSON ({exc.msg} at char {exc.pos}); expected "
                                        'an object like {"j1": 0.5, "j5": 1.2}') from None
    if not isinstance(data, dict):
        raise ConfigurationError(where, f"must be a JSON object {{joint: value}}, got "
                                        f"{type(data).__name__}")
    return data


def _dump(obj: Any) -> str:
    return json.dumps(obj, indent=2, allow_nan=False)


def cmd_info(args: argparse.Namespace) -> int:
    mech = load(args.spec)
    info = describe(mech, generic_ranks(mech, tol=args.tol))
    print(_dump(info.to_json()) if args.json else info_text(info))
    return 0


def cmd_init(args: argparse.Namespace) -> int:
    from .init import init_spec
    from .spec import spec_from_dict

    out = Path(args.output) if args.output else None
    if out is not None and out.exists() and not args.force:
        raise SpecError(str(out), None, "exists already; --force to overwrite it")
    res = init_spec(args.source, out, test_welds=not args.no_test)
    report = sys.stderr if out is None else sys.stdout
    for title, lines in (("read", res.inferred), ("changed", res.changed),
                         ("not resolved", res.unresolved)):
        for ln in lines:
            print(f"  {title}: {ln}", file=report)
    base = out.resolve().parent if out is not None else Path.cwd()
    try:
        spec = spec_from_dict(tomllib.loads(res.text), str(out or "<init>"), base)
        mech = Mechanism(spec)
        info = describe(mech, generic_ranks(mech, tol=args.tol))
        idle = f", {info.idle['count']} idle freedom(s) quotiented out" if info.idle else ""
        print(f"  spec: mobility {info.mobility}{idle}, {info.n_actuated} actuated DoF "
              f"({info.actuation})", file=report)
    except ClosedChainError as exc:  # the spec is still written: it is there to be edited
        print(f"  spec: not usable as written yet: {exc}", file=report)
    if out is None:
        sys.stdout.write(res.text)
    else:
        tmp = out.with_name(f".{out.name}.tmp")
        tmp.write_text(res.text, encoding="utf-8")
        os.replace(tmp, out)
        print(f"wrote {out}", file=report)
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    mech = load(args.spec)
    values = parse_values(args.q, "--q")
    extra: dict[str, Any] = {}
    if args.assemble:
        guess = parse_values(args.guess, "--guess") if args.guess else None
        res = assemble_request(mech, values, "--q", guess=guess, guess_where="--guess",
                               tol=args.closure_tol, limits=not args.ignore_limits)
        q = res.q
        extra["assembly"] = {"held": list(res.held), "iterations": res.iterations}
        if res.note:
            extra["assembly"]["note"] = res.note
    else:
        if args.guess:
            raise ConfigurationError("--guess", "only makes sense with --assemble")
        q = mech.q_from_values(values, "--q", require_all=True)
    generic = generic_ranks(mech, tol=args.tol)
    c = classify(mech, q, generic, tol=args.tol, closure_tol=args.closure_tol)
    outside = mech.outside_limits(q)
    for j, x in outside:
        print(f"closedchain: warning: {j.name}={x:.4g} is outside its URDF limits "
              f"[{j.lower:.4g}, {j.upper:.4g}]", file=sys.stderr)
    if args.json:
        out = c.to_json()
        out.update(extra)
        out["outside_limits"] = [{"joint": j.name, "value": x, "lower": j.lower,
                                  "upper": j.upper} for j, x in outside]
        out["tol"] = args.tol
        out["length_scale"] = mech.length_scale
        print(_dump(out))
    else:
        print(classification_text(c))
        if args.assemble:
            held = ", ".join(extra["assembly"]["held"]) or "none"
            print(f"  (assembled from the request; held: {held})")
            if res.note:
                print(f"  note: {res.note}")
    return 0


def cmd_modes(args: argparse.Namespace) -> int:
    from .holds import parse_holds
    from .modes import modes
    from .report import modes_text

    mech = load(args.spec)
    hold = parse_holds(args.hold, mech)
    if not hold:
        raise ConfigurationError("--hold", "give the coordinates to hold (the actuated joints "
                                           "for the assembly modes, the end-effector pose "
                                           "for the working modes)")
    ref = None
    if args.q:
        ref = mech.q_from_values(parse_values(args.q, "--q"), "--q", require_all=True)
    generic = generic_ranks(mech, tol=args.tol, seed=args.seed)
    _refuse_outside_limits(mech, hold, args.ignore_limits)
    result = modes(mech, hold, generic, resolution=args.resolution, seed=args.seed,
                   limits=not args.ignore_limits, tol=args.tol, reference=ref, aspects=True,
                   method=args.method)
    print(_dump(result.to_json()) if args.json else modes_text(result, mech))
    return 0


def _refuse_outside_limits(mech: Mechanism, hold: Sequence[Hold], ignore: bool) -> None:
    """A joint held outside its URDF limits has no mode by construction: say so."""
    if ignore:
        return
    for h in hold:
        if h.kind != "joint":
            continue
        j = mech.joint(h.name)
        x = wrap_angle(h.value, j.lower, j.upper) if j.is_angle else h.value
        if j.limited and not (j.lower <= x <= j.upper):
            raise ConfigurationError(
                f"--hold {h.name}={h.value:g}",
                f"outside the joint's limits [{j.lower:g}, {j.upper:g}] (--ignore-limits to "
                "lift them)")


def cmd_scan(args: argparse.Namespace) -> int:
    mech = load(args.spec)
    axes = None
    if args.axes:
        axes = [a.strip() for a in args.axes.split(",") if a.strip()]
        if len(axes) not in (2, 3):
            raise ConfigurationError("--axes", f"give two or three joint names, got {args.axes!r}")
        for a in axes:
            if a not in mech.joint_names:
                raise JointNotFound(a, mech.joint_names, "--axes")
    from .holds import parse_holds

    hold = parse_holds(args.hold, mech)
    paint = _pictures(mech, axes)
    if args.slices:
        return _scan_stack(args, mech, paint)
    return _scan(args, mech, hold, paint)


def _pictures(mech: Mechanism, axes: Sequence[str] | None
              ) -> Callable[[tuple[Any, Path]], list[Path]]:
    """The pictures of a scan or of a stack of slices: ``paint((result, folder))`` writes
    them (:func:`closedchain.viz.plots.plot_all`, :func:`~closedchain.viz.plots.plot_stack`)
    and returns the files."""

    def paint(job: tuple[Any, Path]) -> list[Path]:
        from .scan.stack import SliceStack
        from .viz.plots import default_axes, plot_all, plot_stack

        result, d = job
        if isinstance(result, SliceStack):
            return plot_stack(mech, result, d)
        return plot_all(mech, result, d, axes or default_axes(mech, result.mobility))

    return paint


def _scan(args: argparse.Namespace, mech: Mechanism, hold: Sequence[Hold],
          paint: Callable[[tuple[Any, Path]], list[Path]]) -> int:
    """``scan`` without ``--slices``: one scan, or for mobility 3 or more without holds the
    stack of slices it chooses (``paint((result, folder))`` draws the pictures)."""
    from .report import EXAMPLES, scan_text
    from .scan import prepare_output, scan, write_results

    generic = None
    if not hold and not args.sample:
        from .scan.stack import default_stack

        generic = generic_ranks(mech, tol=args.tol, seed=args.seed)
        if generic.mobility >= 3:
            plan = default_stack(mech, generic.mobility, seed=args.seed,
                                 limits=not args.ignore_limits)
            if plan.axis is not None:
                a = plan.axis
                print(f"scan: {plan.reason}: --slices {a.name}={a.lo:g}:{a.hi:g}:{a.n}"
                      + "".join(f" --hold {h}" for h in plan.hold)
                      + " (--sample to sample the whole C-space instead)", flush=True)
                args.slices = f"{a.name}={a.lo!r}:{a.hi!r}:{a.n}"
                args.hold = list(plan.hold)
                args.resolution = args.resolution or 24
                return _scan_stack(args, mech, paint)
            print(f"scan: sampling the C-space ({plan.reason})", file=sys.stderr)
    out = prepare_output(Path(args.out or f"scan-{mech.name}"))
    if generic is None:  # (measured above already when no holds were given)
        generic = generic_ranks(mech, tol=args.tol, seed=args.seed)
    result = scan(mech, generic, resolution=args.resolution, seed=args.seed,
                  limits=not args.ignore_limits, tol=args.tol, quiet=args.quiet, hold=hold)
    files = write_results(result, mech, out,
                          None if args.no_plots else lambda d: paint((result, d)))
    return _report(args, out, scan_text(result, examples=0 if args.quiet else EXAMPLES), files)


def _report(args: argparse.Namespace, out: Path, text: str, files: Sequence[Path]) -> int:
    """The end of ``scan``: scan.json on stdout with ``--json``, else the summary and the
    files written (``--quiet``: the summary only)."""
    if args.json:
        print((out / "scan.json").read_text(), end="")
    else:
        print(text)
        if not args.quiet:
            print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def _scan_stack(args: argparse.Namespace, mech: Mechanism,
                paint: Callable[[tuple[Any, Path]], list[Path]]) -> int:
    """``scan --slices``: a stack of held slices (``paint((stack, folder))`` draws it)."""
    from .holds import parse_holds
    from .report import stack_text
    from .scan.io import prepare_output, write_stack
    from .scan.stack import parse_slices, scan_stack

    axis = parse_slices(args.slices)
    parse_holds([*args.hold, f"{axis.name}={axis.lo!r}"], mech)  # bad names: exit 2 here
    out = prepare_output(Path(args.out or f"scan-{mech.name}"))
    stack = scan_stack(mech, args.spec, args.hold, axis, workers=args.workers,
                       resolution=args.resolution, seed=args.seed,
                       limits=not args.ignore_limits, tol=args.tol, progress=not args.quiet)
    failed = [(v, s) for v, s in zip(axis.values(), stack.slices, strict=True)
              if isinstance(s, str)]
    if len(failed) == len(stack.slices):  # nothing to write: not a result that looks done
        raise ClosedChainError(f"every slice of the stack failed; the first, {axis.name}="
                               f"{failed[0][0]:.4g}: {failed[0][1]}")
    files = write_stack(stack, mech, out,
                        None if args.no_plots else lambda d: paint((stack, d)))
    return _report(args, out, stack_text(stack), files)


def _flagged_from_scan(mech: Mechanism, path: Path, limit: int
                       ) -> tuple[list[np.ndarray], list[str], list[Mesh], int]:
    """Configurations and labels of the flagged poses in a scan.json of ``mech`` (at most
    ``limit``; all if ``limit`` ≤ 0), for a stack of slices its singular surfaces
    (:func:`closedchain.viz.loft.loft`), and how many flagged poses there are in all.

    Each singular point and each branch (its middle sample) is one pose. They are taken one
    per kind of singular set (point or branch, and its types; per slice for a stack) in
    turn, so that a scan with hundreds of points of one kind still shows every other kind
    within ``limit``."""
    from .scan.io import is_stack, read_scan, read_stack
    from .scan.results import ScanResult

    where = f"--from {path}"
    surfaces: list[Mesh] = []
    if is_stack(path, where):
        from .viz.loft import loft

        stack = read_stack(path, mech, where)
        results = [(s, f", {stack.axis.name}={v:g}") for v, s in
                   zip(stack.axis.values(), stack.slices, strict=True)
                   if isinstance(s, ScanResult)]
        surfaces = loft(stack, mech)
    else:
        results = [(read_scan(path, mech, where), "")]
    groups: dict[tuple[Any, ...], list[tuple[np.ndarray, str]]] = {}
    for result, tail in results:
        for p in result.singular_points:
            groups.setdefault(("point", tail, p.classification.types), []).append(
                (mech.q_from_values(p.classification.q, where), "point" + tail))
        for b in result.singular_branches:
            if len(b.q):
                groups.setdefault(("branch", tail, b.types, b.actuator_singularity),
                                  []).append((b.q[len(b.q) // 2], "branch" + tail))
    total = sum(len(g) for g in groups.values())
    if not total:
        raise ConfigurationError(where, "the scan found no singular configuration to show")
    entries: list[tuple[np.ndarray, str]] = []
    rank = 0
    while len(entries) < total and (limit <= 0 or len(entries) < limit):
        for g in groups.values():  # the rank-th pose of every kind in turn
            if rank < len(g) and (limit <= 0 or len(entries) < limit):
                entries.append(g[rank])
        rank += 1
    return [q for q, _ in entries], [what for _, what in entries], surfaces, total


def read_path(mech: Mechanism, path: Path) -> list[np.ndarray]:
    """The configurations of a ``connect --json`` file (a list of ``{"q": {joint: value}}``
    or of ``{joint: value}``).

    Raises:
        ConfigurationError: Unreadable, not JSON, no list (``connect`` found no path), or a
            configuration naming unknown joints.
    """
    where = f"--path {path}"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigurationError(where, f"cannot read: {exc.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ConfigurationError(where, "not valid JSON") from None
    if isinstance(data, dict) and data.get("connected") is False:
        raise ConfigurationError(where, "holds no path: connect found the configurations "
                                        "in different aspects")
    if not isinstance(data, list) or not data:
        raise ConfigurationError(where, "expected the list of configurations that "
                                        "closedchain connect --json prints")
    out = []
    for i, item in enumerate(data):
        values = item.get("q", item) if isinstance(item, dict) else None
        if not isinstance(values, dict):
            raise ConfigurationError(where, f"item {i} is not a configuration")
        out.append(mech.q_from_values(values, f"{where} item {i}", require_all=True))
    return out


def cmd_view(args: argparse.Namespace) -> int:
    import signal
    import time

    from .assembly import assemble_nominal
    from .classify import classify_batch
    from .viz import meshcat_view as mv
    from .viz import server as srv

    package_dirs = [Path(d) for d in args.package_path]
    for d in package_dirs:
        if not d.is_dir():
            raise ConfigurationError(f"--package-path {d}", "not a folder")
    host = args.host or srv.DEFAULT_HOST
    if not args.html:
        try:
            srv.check_host(host)
        except ValueError:
            raise ConfigurationError("--host", f"not an IP address: {host!r} (e.g. 127.0.0.1, "
                                               "::1, 0.0.0.0 or this machine's LAN address)"
                                     ) from None
        except OSError as exc:
            raise ConfigurationError("--host", f"{host} is not an address of this machine "
                                               f"({exc.strerror or exc})") from None
    mech = load(args.spec)
    if sum(bool(x) for x in (args.q, args.from_scan, args.path)) > 1:
        raise ConfigurationError("--q" if args.q else "--from",
                                 "give one of --q, --from and --path")
    generic = generic_ranks(mech, tol=args.tol)
    surfaces: list[Mesh] = []
    if args.q:
        values = parse_values(args.q, "--q")
        if args.assemble:
            qs = [assemble_request(mech, values, "--q", limits=not args.ignore_limits).q]
        else:
            qs = [mech.q_from_values(values, "--q", require_all=True)]
        kinds = ["request"]
    elif args.from_scan:
        qs, kinds, surfaces, total = _flagged_from_scan(mech, Path(args.from_scan),
                                                        args.max_poses)
        if total > len(qs):
            print(f"  showing {len(qs)} of {total} flagged poses (one per kind of singular "
                  f"set first); {total - len(qs)} not shown: --max-poses {total} shows them "
                  "all")
    elif args.path:
        path = read_path(mech, Path(args.path))
        qs, kinds = [path[0]], [f"path of {len(path)} configurations, animated"]
    else:
        res = assemble_nominal(mech)
        if not res.is_closed():
            example = json.dumps({n: 0.5 for n in (mech.actuated or mech.joint_names)[:2]})
            what = ("has no [nominal] table, and the neutral pose (every joint at 0)" if not
                    mech.spec.nominal else "has a [nominal] pose that")
            raise ConfigurationError(
                str(args.spec), f"the spec {what} does not close the loops (residual "
                f"{res.residual:.3g} [m, rad]); add a [nominal] table with an assembled pose "
                f"(joint values [rad, m]), or show a pose with --q '{example}' --assemble "
                "(the joints given are held, the others solved for), or --from a scan.json")
        qs, kinds = [res.q], ["nominal"]
    import numpy as np

    cls = classify_batch(mech, np.array(qs), generic, tol=args.tol)
    labels = [f"{mv.describe(c)} [{k}]" for c, k in zip(cls, kinds, strict=True)]
    try:
        geom = mv.visual_model(mech, package_dirs, strict=True)
    except URDFError as exc:
        dirs = ", ".join(str(d) for d in mv.mesh_search_dirs(mech, package_dirs))
        print(f"closedchain: warning: {exc.reason}; links are drawn as skeletons (meshes are "
              f"looked up in {dirs}; add folders with --package-path)", file=sys.stderr)
        geom = None
    poses = mv.pose_scenes(mech, qs, cls, labels, geom=geom)
    if args.path:  # the path plays as the first pose's animation
        from dataclasses import replace

        poses[0] = replace(poses[0], motion=tuple(path))
    for p in poses:
        print(f"  {p.label}")
    for sf in surfaces:
        print(f"  singular surface: {mv.SURFACE_LABELS.get(sf.kind, sf.kind)}, "
              f"{len(sf.faces)} triangles over {'–'.join(sf.axes)}")
    if args.html:
        out = Path(args.html)
        if not out.parent.is_dir():
            raise ConfigurationError("--html", f"folder does not exist: {out.parent}")
        mv.export_html(mech, poses, out, package_dirs=package_dirs, surfaces=surfaces)
        print(f"wrote {out} (self-contained: open it in any browser, no server needed)")
        meshes = mv.mesh_files(poses)
        print(f"embedded mesh files ({len(meshes)}){':' if meshes else ': none'}")
        for m in meshes:
            print(f"  {m}")
        return 0
    port = args.port
    try:
        if not srv.port_free(port, host):
            new = srv.free_port(port + 1, host=host)
            print(f"closedchain: port {port} is in use; using {new} instead", file=sys.stderr)
            port = new
    except OSError as exc:
        raise ConfigurationError("--port", f"cannot serve on {host} port {port}: "
                                           f"{exc.strerror or exc}") from None
    warning = srv.exposure_warning(host, port)
    if warning:
        print(warning, file=sys.stderr)
    try:
        server = srv.start(port, host)
    except OSError as exc:
        raise ConfigurationError("--port", f"cannot serve on {host} port {port}: {exc}"
                                 ) from None
    stop = {"now": False}

    def on_signal(signum, frame):
        stop["now"] = True

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        vis = mv.connect(server.zmq_url)
        mv.render(vis, mech, poses, surfaces)
        print(f"meshcat viewer: {server.web_url}  (Ctrl-C to stop)", flush=True)
        while not stop["now"] and server.process.poll() is None:
            time.sleep(0.1)
    finally:
        server.stop()
        for s, h in old.items():
            signal.signal(s, h)
    print("viewer stopped")
    return 0


# ------------------------------------------------------------------ connect (aspects)
def _configuration(mech: Mechanism, text: str, option: str, hold: Sequence[Hold],
                   assemble_it: bool, tol: float) -> np.ndarray:
    """A ``--from`` / ``--to`` configuration: every joint given (checked to close the loops
    and meet the holds), or with ``--assemble`` the joints given held and the rest solved."""
    import numpy as np

    from .assembly import closure_residual
    from .holds import HoldEquations

    values = parse_values(text, option)
    if assemble_it:
        q = assemble_request(mech, values, option, tol=tol).q
    else:
        q = mech.q_from_values(values, option, require_all=True)
        res, scaled = closure_residual(mech, q)
        if scaled > tol:
            raise ConfigurationError(option, f"does not close the loops (residual {res:.2g}, "
                                             f"tolerance {tol * mech.length_scale:.2g}); "
                                             "--assemble projects it onto them")
    if hold:
        off = np.abs(HoldEquations(mech, hold).residual(q))
        if off.max() > 1e-6:
            h = hold[int(np.argmax(off))]
            raise ConfigurationError(option, f"is not in the slice: {h.name} is not held at "
                                             f"{h.value:g} there")
    return q


def cmd_connect(args: argparse.Namespace) -> int:
    from .aspects import connect
    from .holds import parse_holds
    from .report import connection_text
    from .scan import scan

    mech = load(args.spec)
    hold = parse_holds(args.hold, mech)
    generic = generic_ranks(mech, tol=args.tol, seed=args.seed)
    if not hold and generic.mobility > 2:
        raise ConfigurationError("--hold", f"the mechanism has mobility {generic.mobility}; "
                                           "connect works in a C-space or a held slice of "
                                           "mobility 1 or 2 (hold coordinates, as scan --hold)")
    if mech.n_actuated != generic.mobility:
        raise ConfigurationError(args.spec, f"connect needs exact actuation "
                                            f"({mech.n_actuated} actuated degrees of freedom "
                                            f"for mobility {generic.mobility})")
    q1 = _configuration(mech, args.from_, "--from", hold, args.assemble, args.closure_tol)
    q2 = _configuration(mech, args.to, "--to", hold, args.assemble, args.closure_tol)
    result = scan(mech, generic, resolution=args.resolution, seed=args.seed,
                  limits=not args.ignore_limits, tol=args.tol, hold=hold)
    c = connect(mech, result, q1, q2, tol=args.tol)
    print(_dump(c.to_json(mech)) if args.json else connection_text(c, mech))
    return 0


def _fmt_params(p: dict[str, float]) -> str:
    return "  ".join(f"{k}={v:.4g}" for k, v in p.items())


def _fmt_metrics(m: dict[str, Any], keys: Sequence[str]) -> str:
    out = []
    for k in keys:
        v = m.get(k)
        out.append(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}")
    return "  ".join(out)


SHOWN_METRICS = ("free_fraction", "manipulability_mean", "singular_sets", "grashof")


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import parse_param, sweep
    from .viz.sweep_plots import plot_sweep

    if args.samples is not None and args.grid:
        raise ConfigurationError("--samples", "give either --grid or --samples, not both")
    ranges = [parse_param(t) for t in args.param]
    if not ranges:
        raise ConfigurationError("--param", "give at least one --param NAME=LO:HI:N")
    t0 = time.perf_counter()
    res = sweep(args.spec, ranges, samples=args.samples, seed=args.seed, metric=args.metric,
                workers=args.workers, scheduler=args.scheduler, out=args.out,
                resolution=args.resolution, progress=not args.quiet, hold=args.hold,
                slices=args.slices, limits=not args.ignore_limits)
    dt = time.perf_counter() - t0
    ok = sum(r["status"] == "ok" for r in res.records)
    print(f"{len(res.records)} designs in {args.out} ({res.new} run now in {dt:.1f} s, "
          f"{len(res.records) - res.new} already stored); {ok} ok, "
          f"{len(res.records) - ok} failed")
    best = res.ranked(10)
    if best:
        print(f"best by {args.metric}:")
        keys = [args.metric] + [k for k in SHOWN_METRICS if k != args.metric]
        for i, r in enumerate(best, 1):
            print(f"  {i:>2}. {_fmt_params(r['params'])}   {_fmt_metrics(r['metrics'], keys)}")
    files = plot_sweep(res.records, Path(args.out), args.metric, [r.name for r in ranges
                                                                    if r.n > 1 or args.samples])
    if files:
        print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def cmd_sweep_results(args: argparse.Namespace) -> int:
    from .sweep import read_results

    records = read_results(args.dir)
    if args.json:
        print(_dump(records))
        return 0
    for r in records:
        tail = _fmt_metrics(r["metrics"], SHOWN_METRICS) if r["status"] == "ok" else \
            f"error: {r['error']}"
        print(f"{_fmt_params(r['params'])}   {r['status']}   {tail}")
    return 0


def _workers(text: str) -> int:
    try:
        x = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if x < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {x}")
    return x


def _resolution(text: str) -> int:
    try:
        x = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 8 <= x <= 100000:
        raise argparse.ArgumentTypeError(f"must be between 8 and 100000, got {x}")
    return x


def _port(text: str) -> int:
    try:
        x = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 1 <= x <= 65535:
        raise argparse.ArgumentTypeError(f"must be between 1 and 65535, got {x}")
    return x


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="closedchain",
        description="Find and classify the singularities of closed kinematic chains "
                    "(Park & Kim) from a URDF and a loop-closure spec.")
    p.add_argument("--version", action="version", version=f"closedchain {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    tol_help = (f"relative singular-value tolerance for rank decisions (default {DEFAULT_TOL:g})")
    pi = sub.add_parser("info", help="joints, loops, generic ranks, mobility and actuation",
                        description="Describe a mechanism: joints, loops, generic constraint "
                                    "rank, mobility, actuation and end-effector outputs.")
    pi.add_argument("spec", help="mechanism spec (TOML)")
    pi.add_argument("--json", action="store_true", help="print one JSON object")
    pi.add_argument("--tol", type=_positive_tol, default=DEFAULT_TOL, help=tol_help)
    pi.set_defaults(func=cmd_info)

    pn = sub.add_parser("init", help="write an editable spec from a URDF + robot.yaml, MJCF "
                                     "or xacro file",
                        description="Write a spec from what a robot description says: loops "
                                    "(robot.yaml cuts, MJCF equalities), actuators, nominal "
                                    "pose. Weld loops that cannot close are written as point.")
    pn.add_argument("source", help="URDF (with robot.yaml beside it), MJCF or xacro file")
    pn.add_argument("-o", "--output", help="spec file to write (default: print it)")
    pn.add_argument("--force", action="store_true", help="overwrite --output")
    pn.add_argument("--no-test", action="store_true", help="do not test weld loops")
    pn.add_argument("--tol", type=float, default=DEFAULT_TOL, help=argparse.SUPPRESS)
    pn.set_defaults(func=cmd_init)

    pa = sub.add_parser("analyze", help="classify the singularity of one configuration",
                        description="Classify one configuration (Park–Kim taxonomy).")
    pa.add_argument("spec", help="mechanism spec (TOML)")
    pa.add_argument("--q", required=True, metavar="JSON",
                    help='joint values {"joint": value} [rad, m], or @file.json')
    pa.add_argument("--assemble", action="store_true",
                    help="project the request onto the loops, holding the joints given")
    pa.add_argument("--guess", metavar="JSON",
                    help="with --assemble: starting values for the joints not held "
                         "(picks the assembly mode)")
    pa.add_argument("--tol", type=_positive_tol, default=DEFAULT_TOL, help=tol_help)
    _closure_tol_option(pa)
    pa.add_argument("--ignore-limits", action="store_true",
                    help="with --assemble: accept an assembly outside the URDF joint limits")
    pa.add_argument("--json", action="store_true", help="print one JSON object")
    pa.set_defaults(func=cmd_analyze)

    ps = sub.add_parser("scan", help="map the C-space and find every singular set",
                        description="Trace the whole configuration space (every assembly "
                                    "branch), locate and refine every singular configuration, "
                                    "and draw the C-space pictures.")
    ps.add_argument("spec", help="mechanism spec (TOML)")
    ps.add_argument("--out", metavar="DIR", help="results folder (default: scan-<name>)")
    ps.add_argument("--resolution", type=_resolution, metavar="R",
                    help="continuation steps per full turn (default 256 for mobility 1, "
                         "48 slices and steps for mobility 2)")
    ps.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    ps.add_argument("--axes", metavar="J1,J2[,J3]",
                    help="joints for the C-space picture (default: actuated and passive)")
    ps.add_argument("--no-plots", action="store_true",
                    help="write scan.json and cover.csv only, no pictures (faster)")
    ps.add_argument("--ignore-limits", action="store_true",
                    help="ignore the URDF joint limits")
    ps.add_argument("--tol", type=_positive_tol, default=DEFAULT_TOL, help=tol_help)
    ps.add_argument("--quiet", action="store_true",
                    help="no progress bar, and the summary only (counts per type; no "
                         "examples, no list of files)")
    ps.add_argument("--json", action="store_true", help="print scan.json to stdout")
    ps.add_argument("--hold", action="append", default=[], metavar="NAME=VALUE",
                    help="scan the slice with a joint or an end-effector pose coordinate (x y "
                         "z [m], roll pitch yaw [rad]) held at VALUE; repeatable; the slice "
                         "must have mobility 1 or 2")
    ps.add_argument("--slices", metavar="NAME=LO:HI:N",
                    help="a stack of N slices with NAME (a joint or pose coordinate) from LO "
                         "to HI, besides the --hold values")
    ps.add_argument("--sample", action="store_true",
                    help="mobility ≥ 3: sample the whole C-space instead of the automatic "
                         "slices")
    ps.add_argument("--workers", type=_workers, metavar="N",
                    help="processes for --slices (default: the number of cores)")
    ps.set_defaults(func=cmd_scan)

    pv = sub.add_parser("view", help="show the mechanism and flagged poses in meshcat",
                        description="Render the mechanism at a configuration, at the nominal "
                                    "pose, or at the singular poses of a scan, in meshcat: "
                                    "live (server on 127.0.0.1 only, unless --host) or as a "
                                    "static HTML file.")
    pv.add_argument("spec", help="mechanism spec (TOML)")
    pv.add_argument("--q", metavar="JSON", help='a configuration {"joint": value}, or @file')
    pv.add_argument("--assemble", action="store_true",
                    help="with --q: solve for the joints not given")
    pv.add_argument("--from", dest="from_scan", metavar="SCAN_JSON",
                    help="show the singular points and branches of a scan.json")
    pv.add_argument("--path", metavar="PATH_JSON",
                    help="play a path printed by closedchain connect --json as an animation")
    pv.add_argument("--max-poses", type=int, default=24,
                    help="with --from: at most this many poses, one per kind of singular set "
                         "first (default 24; 0: all)")
    pv.add_argument("--html", metavar="OUT.html",
                    help="write a self-contained static HTML file instead of serving")
    pv.add_argument("--port", type=_port, default=7000,
                    help="web port of the live viewer (default 7000; the next free one if "
                         "taken)")
    pv.add_argument("--host", metavar="ADDRESS",
                    help="IP address the live viewer listens on (default 127.0.0.1: this "
                         "machine only); another address, e.g. 0.0.0.0, makes the scene "
                         "visible to anyone who can reach it (an SSH tunnel keeps it private)")
    pv.add_argument("--package-path", action="append", default=[], metavar="DIR",
                    help="a folder to look package:// and relative mesh paths up in, after "
                         "the spec's (repeatable; ROS_PACKAGE_PATH is searched too)")
    pv.add_argument("--ignore-limits", action="store_true",
                    help="with --assemble: accept an assembly outside the URDF joint limits")
    pv.add_argument("--tol", type=_positive_tol, default=DEFAULT_TOL, help=tol_help)
    pv.set_defaults(func=cmd_view)

    pw = sub.add_parser("sweep", help="vary link lengths and rank the designs",
                        description="Scan every design of a parameter sweep (local process "
                                    "pool or Dask), store each result at once in "
                                    "DIR/sweep.sqlite (resumable), rank and plot.")
    pw.add_argument("spec", help="mechanism spec (TOML) with a [parameters] table")
    pw.add_argument("--param", action="append", default=[], metavar="NAME=LO:HI:N",
                    help="a swept parameter (repeat for several)")
    pw.add_argument("--grid", action="store_true", help="every combination (the default)")
    pw.add_argument("--samples", type=int, metavar="N", help="N random designs instead")
    pw.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    pw.add_argument("--metric", default="free_fraction",
                    help="metric to rank by (default free_fraction)")
    pw.add_argument("--workers", type=int, help="processes (default: number of cores)")
    pw.add_argument("--scheduler", metavar="ADDRESS",
                    help="a Dask scheduler you trust (Dask unpickles what it is sent): "
                         "tcp://host:port, tls://host:port (certificates from Dask's "
                         "configuration), or local-cluster (on 127.0.0.1)")
    pw.add_argument("--resolution", type=_resolution, metavar="R",
                    help="scan resolution per design")
    pw.add_argument("--out", required=True, metavar="DIR", help="results folder")
    pw.add_argument("--quiet", action="store_true", help="no progress bar")
    pw.add_argument("--ignore-limits", action="store_true",
                    help="scan each design ignoring the URDF joint limits")
    pw.add_argument("--hold", action="append", default=[], metavar="NAME=VALUE",
                    help="scan each design's slice with these values held (as scan --hold); "
                         "--metric free_radius (or mode_free_radius: in the nominal's mode) "
                         "then ranks designs by their free disk")
    pw.add_argument("--slices", metavar="NAME=LO:HI:N",
                    help="scan each design on a stack of N slices (as scan --slices, besides "
                         "the --hold values); its record is its worst slice's: free_radius "
                         "and mode_free_radius are the smallest over the slices")
    pw.set_defaults(func=cmd_sweep)

    pm = sub.add_parser("modes", help="every assembly or working mode under holds",
                        description="Every configuration that closes the loops with the "
                                    "holds: hold the actuated joints for the assembly modes "
                                    "(forward kinematics), the end-effector pose for the "
                                    "working modes (inverse kinematics).")
    pm.add_argument("spec", help="mechanism spec (TOML)")
    pm.add_argument("--hold", action="append", default=[], metavar="NAME=VALUE",
                    help="keep a joint or an end-effector pose coordinate (x y z [m], roll "
                         "pitch yaw [rad]) at a value; repeat until the slice mobility is 0")
    pm.add_argument("--q", metavar="JSON",
                    help="a configuration {joint: value} (or @file): the nearest mode is "
                         "marked (default: the nominal pose)")
    pm.add_argument("--resolution", type=_resolution, metavar="R",
                    help="continuation steps per full turn along the traced slice "
                         "(default 256)")
    pm.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    pm.add_argument("--ignore-limits", action="store_true", help="ignore URDF joint limits")
    pm.add_argument("--tol", type=_positive_tol, default=DEFAULT_TOL, help=tol_help)
    pm.add_argument("--json", action="store_true", help="print one JSON object")
    pm.add_argument("--method", default="auto",
                    choices=("auto", "slice-continuation", "gough-stewart-homotopy"),
                    help="auto (default): gough-stewart-homotopy for a six-leg platform with "
                         "its six legs held, else slice-continuation")
    pm.set_defaults(func=cmd_modes)

    pc = sub.add_parser("connect", help="a path between two configurations crossing no "
                                        "actuator singularity",
                        description="Whether two configurations lie in one aspect (a "
                                    "connected component of the C-space, or of a held slice, "
                                    "minus the actuator singular set): the path between "
                                    "them, or the singular sets that separate them.")
    pc.add_argument("spec", help="mechanism spec (TOML)")
    pc.add_argument("--from", dest="from_", required=True, metavar="JSON",
                    help='the start {"joint": value} [rad, m], or @file.json')
    pc.add_argument("--to", required=True, metavar="JSON", help="the goal, as --from")
    pc.add_argument("--assemble", action="store_true",
                    help="solve for the joints --from and --to do not give, holding those "
                         "they give")
    pc.add_argument("--hold", action="append", default=[], metavar="NAME=VALUE",
                    help="work in the slice with these held (as scan --hold)")
    pc.add_argument("--resolution", type=_resolution, metavar="R",
                    help="the scan's resolution (as scan --resolution)")
    pc.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    pc.add_argument("--ignore-limits", action="store_true", help="ignore URDF joint limits")
    pc.add_argument("--tol", type=_positive_tol, default=DEFAULT_TOL, help=tol_help)
    _closure_tol_option(pc)
    pc.add_argument("--json", action="store_true",
                    help="with a path: a JSON list of its configurations; without: one object")
    pc.set_defaults(func=cmd_connect)

    pr = sub.add_parser("sweep-results", help="print the records of a sweep",
                        description="Print one record per design of a sweep folder.")
    pr.add_argument("dir", help="sweep results folder")
    pr.add_argument("--json", action="store_true", help="a JSON list")
    pr.set_defaults(func=cmd_sweep_results)
    return p


def _interrupted_note(args: argparse.Namespace) -> str:
    """What an interrupted command leaves: a sweep keeps each finished design's record (and
    resumes from them), a scan writes its folder only once complete (``scan.json`` last), and
    the other commands write nothing."""
    if args.func is cmd_sweep:
        return f"the finished designs' records are kept in {args.out}: the same command " \
               "resumes from them"
    if args.func is cmd_scan:
        return "no scan.json was written: a results folder is complete once it has one"
    return "nothing was written"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``closedchain`` console script."""
    from .processes import one_blas_thread, one_malloc_arena

    one_blas_thread()
    one_malloc_arena()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ClosedChainError as exc:
        print(f"closedchain: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"closedchain: interrupted ({_interrupted_note(args)})", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. piped into head: stop quietly
        sys.stdout = open(os.devnull, "w")  # silences the flush at exit
        return 0


if __name__ == "__main__":
    sys.exit(main())
