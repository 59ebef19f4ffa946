"""``scan``: the cover, then detection and refinement, then the result."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ..aspects import aspect_graph
from ..assembly import assemble_nominal
from ..classify import DEFAULT_TOL, TYPES, GenericRanks, generic_ranks
from ..constraints import kinematics_batch
from ..continuation import check_budget, rows_bytes
from ..exceptions import CannotAssemble, ConfigurationError, StructureError
from ..holds import Hold, HoldEquations, as_holds, joint_holds, slice_mobility
from ..linalg import row_space
from ..mechanism import Mechanism
from .boundary import BOUND_MARGIN, boundary_detections, complete_cover, new_arcs
from .cover import (
    JointLimits,
    add_bifurcation_branches,
    branches_through,
    cover_curves,
    cover_samples,
    cover_sheets_at,
    cover_slices,
)
from .detect import (
    MINIMUM_THRESHOLD,
    candidates,
    make_branch,
    merged_points,
    min_distance,
    refine_all,
    sigmas_and_jacobians,
    singular_runs,
    singular_sets,
)
from .results import Cover, ScanResult, SingularBranch, SingularPoint
from .zones import cover_spacing, free_radius, mode_free_radius, slice_centre

#: Rounds of branch switching at new C-space singular points (the bifurcations of mobility
#: 1, the sheets' crossings of mobility 2) before giving up.
MAX_ROUNDS = 8


def scan(mech: Mechanism, generic: GenericRanks | None = None, *, resolution: int | None = None,
         seed: int = 0, limits: bool = True, tol: float = DEFAULT_TOL, quiet: bool = True,
         hold: Sequence[Hold] | Mapping[str, float] = ()) -> ScanResult:
    """Map the configuration space of ``mech`` (or the slice cut by ``hold``) and find all
    its singular sets.

    Args:
        mech: The mechanism.
        generic: Generic ranks (measured if not given).
        resolution: Steps per full turn of the continuation (mobility 1, default 256); slices
            and steps per turn for mobility 2 (default 48); samples / 10 for mobility ≥ 3.
        seed: Random seed; the same seed gives the same result.
        limits: Respect the URDF joint limits.
        tol: Relative singular-value tolerance.
        quiet: No progress bar.
        hold: Joints and end-effector pose coordinates kept at values, as
            ``{name: value}`` [m, rad] (e.g. ``{"yaw": 0.5}``) or parsed holds
            (:func:`closedchain.holds.parse_holds`); the slice they leave must have mobility
            1 or 2. Every configuration is still classified as one of the unheld mechanism.

    Raises:
        StructureError: Mobility 0.
        CannotAssemble: The mechanism (or the slice) does not assemble anywhere.
        ConfigurationError: The holds leave a slice mobility other than 1 or 2.
        StaleError: ``generic`` was measured for another mechanism or older parameters.
    """
    hold = as_holds(hold, mech)
    rng = np.random.default_rng(seed)
    generic = generic or generic_ranks(mech, tol=tol, seed=seed)
    mech.check_current(generic.stamp, "the generic ranks")
    m = generic.mobility
    if m == 0:
        raise StructureError(mech.name)
    eqs, ms = None, None
    if hold:
        ms = slice_mobility(mech, generic, hold, seed=seed)
        if ms not in (1, 2):
            raise ConfigurationError(
                "--hold " + " ".join(f"{h.name}={h.value:g}" for h in hold),
                f"these holds leave slice mobility {ms} (mobility {m} minus the rank "
                f"{m - ms} of the held coordinates on the C-space); a slice to scan needs "
                "mobility 1 or 2")
        eqs = HoldEquations(mech, hold)
    dim = ms if ms is not None else m
    lim = JointLimits(mech) if limits else None
    R = resolution or (256 if dim == 1 else 48)
    h = 2 * math.pi / R
    slice_joint = None
    method = "continuation"
    fixed = joint_holds(hold)
    if dim == 1:
        # (48 random guesses: seeds closer together on every branch, their tracers meet in
        # fewer lock-steps -- fewer than the extra rows cost)
        cov = cover_curves(mech, generic, rng, h, lim, n_seeds=48, fixed=fixed, equations=eqs)
    elif dim == 2:
        cov, slice_joint = cover_slices(mech, generic, rng, h, lim, R, n_seeds=4, quiet=quiet,
                                        fixed=fixed, equations=eqs)
    else:
        cov = cover_samples(mech, rng, 10 * R, lim, m)
        method = "sampling"
    if not cov.q:
        raise CannotAssemble(mech.name, 0, math.nan,
                             ", ".join(f"{h.name}={h.value:g}" for h in hold))
    bounds = None
    if dim == 2 and lim is not None and slice_joint is not None:
        # the limit boundaries, and the pieces of slices they lead to (a bound's round-off
        # allowed: two joints may reach theirs together, a Delta parallelogram's rods)
        at_bound = JointLimits(mech, margin=BOUND_MARGIN)
        bounds = complete_cover(mech, generic, cov, slice_joint, R, h, at_bound, fixed, eqs)

    P = row_space(kinematics_batch(mech, np.array(cov.q[:1]), scaled=True).H[0],
                  generic.constraint)
    # detect and refine; then switch branches at every new bifurcation point (mobility 1)
    # or sheets where another crosses the cover's (mobility 2) and detect again on the new
    # curves, until none appears
    switched: list[np.ndarray] = []
    before: list[tuple[str, np.ndarray]] = []  # mobility 2: the rounds' refinements so far
    fresh = 0  # ... and the first sample of the curves the last switch added
    for _ in range(MAX_ROUNDS):
        # the detection's copies of the cover, its σ and Jacobians: a few nv² numbers a row
        check_budget(len(cov.q), rows_bytes(mech, len(cov.q)))
        Q, curve_ids = cov.configs(), np.array(cov.curve)
        frames = np.array(cov.frames) if method == "continuation" else None
        sig, H = sigmas_and_jacobians(mech, generic, Q, frames, cov.kinematics(),
                                      cov.sigma_h())
        runs = singular_runs(sig, curve_ids, cov.closed, tol) \
            if method == "continuation" else []
        along = {(kind, i) for kind, idx, _ in runs for i in idx.tolist()}
        cands = candidates(sig, curve_ids, cov.closed) if method == "continuation" \
            else [(kind, i) for kind in TYPES if kind in sig
                  for i in np.nonzero(sig[kind] < MINIMUM_THRESHOLD)[0].tolist()]
        # (mobility 2: after a switch, only the new curves' detections -- the others were
        # refined in the round before, and their refinements are kept)
        todo = [c for c in cands if c not in along and c[1] >= fresh]
        refined = before + refine_all(
            mech, generic, todo, Q, sig, P, 2 * h, eqs,
            (curve_ids, cov.groups()) if method == "continuation" else None)
        if not (m == 1 and not hold) and not (dim == 2 and slice_joint is not None):
            break
        # mobility 1: the refined C-space singular points; 2: every refined detection
        # (the holds' equations can cross two sheets of a slice where H keeps its rank)
        new = [q for kind, q in refined if (dim == 2 or kind == "configuration_space")
               and (not switched or min_distance(mech, q, np.array(switched)) > 0.5 * h)]
        switched += new
        if not new:
            break
        if dim == 1:
            added = add_bifurcation_branches(cov, mech, generic, new, h, lim, tol, P)
        else:  # a surface: the sheets crossing it
            assert slice_joint is not None
            before, fresh = refined, len(cov.q)
            added = cover_sheets_at(cov, mech, generic, new, slice_joint, R, h, lim, fixed,
                                    eqs, tol)
        if not added:
            break
    if len(cov.q) != len(Q):  # MAX_ROUNDS reached: the cover keeps its last curves
        Q = cov.configs()
        frames = np.array(cov.frames)
        sig, H = sigmas_and_jacobians(mech, generic, Q, frames, cov.kinematics(),
                                      cov.sigma_h())

    known = [make_branch(mech, generic, kind, Q[idx], closed, tol, source="cover")
             for kind, idx, closed in runs]
    points, branches = singular_sets(mech, generic, refined, P, h, lim, tol, known,
                                     dimension=dim, holds=eqs)
    if bounds:  # arcs between two held values, ended by limits
        extra = boundary_detections(mech, generic, bounds, h, P, hold)
        if extra:
            first = len(branches)
            more, branches = singular_sets(mech, generic, extra, P, h, at_bound, tol,
                                           branches, dimension=dim, holds=eqs)
            points = merged_points(mech, points, more)
            branches = new_arcs(mech, branches, first, h)
    if m == 1 and not hold:  # how many branches meet at each bifurcation
        points = [SingularPoint(p.classification, branches_through(
            cov, mech, mech.q_from_values(p.classification.q), 3 * h))
            if "configuration_space" in p.classification.types else p for p in points]
    nominal = assemble_nominal(mech).q
    cover = Cover(method, Q, np.array(cov.curve),
                  {k: v for k, v in sig.items() if k in (*TYPES, "manipulability")},
                  cov.n_curves, h, slice_joint, dict(cov.closed), dict(cov.ends))
    options: dict[str, Any] = {"resolution": R, "seed": seed, "limits": limits, "tol": tol}
    # the free disks: none without two free positions, or where the nominal does not close
    # the loops (no centre)
    at = slice_centre(mech, generic, hold, nominal, lim) if hold else None
    result = ScanResult(mech.name, m, generic, cover, tuple(points), tuple(branches), nominal,
                        nearest_distances(mech, nominal, points, branches), options, P,
                        hold=tuple(hold), slice_mobility=ms)
    if at is not None:
        step, extent = cover_spacing(mech, Q, np.array(cov.curve), at, cov.ee_origins())
        result = replace(
            result, free_radius=free_radius(mech, generic, at, points, branches, P, h, eqs),
            mode_free_radius=mode_free_radius(mech, generic, at, P, step, h, tol, lim,
                                              points, branches, extent=extent))
    graph = aspect_graph(mech, result, tol, H=H, T=frames)
    return replace(result, aspects=graph.count, aspects_note=graph.reason)


def nearest_distances(mech: Mechanism, q: np.ndarray, points: list[SingularPoint],
                      branches: list[SingularBranch]) -> dict[str, float | None]:
    """Per type, the nondimensional joint-space distance from ``q`` to the nearest singular
    point or branch sample of that type (``None`` if there is none)."""
    nearest: dict[str, float | None] = {}
    for kind in TYPES:
        ds = [mech.distance(q, mech.q_from_values(p.classification.q, "scan"))
              for p in points if kind in p.classification.types]
        ds += [min_distance(mech, q, b.q) for b in branches if kind in b.types]
        nearest[kind] = min(ds) if ds else None
    return nearest
