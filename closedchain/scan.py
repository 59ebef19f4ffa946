"""Map the whole configuration space and find every singular set (``closedchain scan``).

Cover (every assembly branch, not only the nominal one):

* mobility 1 -- the C-space is a set of curves. Each is traced by continuation from
  assembled random seeds until it closes or ends; at every refined bifurcation point the
  tangent cone (second-order condition) gives the other branches, which are traced too.
* mobility 2 -- the C-space is a surface. It is cut into slices by holding one joint (the
  first actuated one) on a grid; each slice is a curve, traced on all its branches (seeds
  from random guesses and from the previous slice). Folds of the actuator projection are
  ordinary turning points of the slices, so every sheet is covered.
* mobility ≥ 3 -- sampling: many random guesses projected onto the loops; the output says so.

Detection along every traced curve: sign changes of det(S_a T) and det(J_e T) (the tangent
frame T is oriented continuously along the curve) and local minima of every σ_min. Each
detection is refined onto the singular set with an extended system
(:mod:`closedchain.singular`) and kept only if the core classifier confirms it. For mobility
2 the singular curves are then traced themselves (continuation of the extended system), so
every branch sample lies on the singular set to round-off; degenerate actuator
singularities are traced as the self-motion curves they are.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .assembly import assemble
from .classify import DEFAULT_TOL, Classification, GenericRanks, classify_batch, generic_ranks
from .constraints import kinematics_batch
from .continuation import Curve, LoopSystem, newton, tangent, trace
from .exceptions import OutputError, StructureError
from .mechanism import Mechanism
from .singular import ExtendedSystem, row_space, tangent_cone

KINDS = ("configuration_space", "actuator", "end_effector")
#: σ below this (relative) at a local minimum along a curve is worth refining.
MINIMUM_THRESHOLD = 0.08


@dataclass(frozen=True)
class SingularPoint:
    """An isolated singular configuration, with the full ``analyze`` record."""

    classification: Classification

    def to_json(self) -> dict[str, Any]:
        return self.classification.to_json()


@dataclass(frozen=True)
class SingularBranch:
    """A connected, sampled singular curve.

    Attributes:
        types: Singularity types along the branch (the most common record).
        actuator_singularity: ``degenerate`` / ``nondegenerate`` / ``None``.
        gosselin_angeles: ``I`` / ``II`` / ``III`` / ``None``.
        configurations: Ordered samples (joint values by name).
        closed: Whether the branch is a closed curve.
        traced: What was traced: the rank-loss condition of this kind.
    """

    types: tuple[str, ...]
    actuator_singularity: str | None
    gosselin_angeles: str | None
    configurations: tuple[dict[str, Any], ...]
    closed: bool
    traced: str
    q: np.ndarray = field(repr=False, compare=False, default_factory=lambda: np.zeros((0, 0)))

    def to_json(self) -> dict[str, Any]:
        return {"types": list(self.types), "actuator_singularity": self.actuator_singularity,
                "gosselin_angeles": self.gosselin_angeles, "traced": self.traced,
                "closed": self.closed, "samples": len(self.configurations),
                "configurations": list(self.configurations)}


@dataclass(frozen=True)
class Cover:
    """The C-space samples: configurations, per-sample σ_min of each matrix, curve ids."""

    method: str
    q: np.ndarray
    curve: np.ndarray
    sigma: dict[str, np.ndarray]
    branches: int
    step: float
    slice_joint: str | None = None
    closed: dict[int, bool] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"configurations": len(self.q), "branches": self.branches,
                             "method": self.method, "step": self.step}
        if self.slice_joint:
            d["slice_joint"] = self.slice_joint
        if self.method == "sampling":
            d["note"] = (f"coverage is sampled ({len(self.q)} assembled samples), "
                         "not traced: singular sets between samples can be missed")
        return d


@dataclass(frozen=True)
class ScanResult:
    """Everything ``scan`` found.

    Attributes:
        mechanism: Name.
        mobility: Generic mobility.
        generic: Generic ranks used.
        cover: The C-space samples.
        singular_points: Isolated singular configurations.
        singular_branches: Sampled singular curves.
        nominal: The assembled nominal configuration.
        nearest: Distance (nondimensional joint space) from the nominal pose to the nearest
            singular configuration of each type, ``None`` if none was found.
        options: The scan's options (resolution, seed, limits, tol).
    """

    mechanism: str
    mobility: int
    generic: GenericRanks
    cover: Cover
    singular_points: tuple[SingularPoint, ...]
    singular_branches: tuple[SingularBranch, ...]
    nominal: np.ndarray
    nearest: dict[str, float | None]
    options: dict[str, Any]
    row_space: np.ndarray = field(repr=False, compare=False,
                                  default_factory=lambda: np.zeros((0, 0)))

    def nearest_on_branch(self, mech: Mechanism, branch: SingularBranch, q: np.ndarray,
                          iterations: int = 30) -> np.ndarray:
        """The point of ``branch`` nearest to ``q``: the foot of the perpendicular from q on
        the singular curve, solved with the branch's extended system (not interpolated)."""
        system = ExtendedSystem(mech, branch.traced, self.generic, self.row_space)
        i = int(np.argmin(mech.distances(q, branch.q)))
        z, _, _ = newton(system, system.start(branch.q[i]), tol=1e-13, max_iter=40)
        for _ in range(iterations):
            t = tangent(system, z)
            zref = np.concatenate([q, system.split(z)[1]])
            z_new, _, ok = newton(system, z, extra=(t, zref), tol=1e-13, max_iter=20)
            moved = mech.distance(system.config(z), system.config(z_new))
            z = z_new
            if ok and moved < 1e-13:
                break
        return system.config(z)

    def counts(self) -> dict[str, dict[str, int]]:
        """Singular points and branches per type."""
        out = {k: {"points": 0, "branches": 0} for k in KINDS}
        for p in self.singular_points:
            for t in p.classification.types:
                out[t]["points"] += 1
        for b in self.singular_branches:
            for t in b.types:
                out[t]["branches"] += 1
        return out

    def to_json(self, mech: Mechanism) -> dict[str, Any]:
        return {
            "mechanism": self.mechanism, "mobility": self.mobility,
            "joints": mech.joint_names, "actuated": list(mech.actuated),
            "outputs": list(mech.outputs), "length_scale": mech.length_scale,
            "cover": self.cover.to_json(),
            "singular_points": [p.to_json() for p in self.singular_points],
            "singular_branches": [b.to_json() for b in self.singular_branches],
            "counts": self.counts(),
            "nominal": mech.q_to_values(self.nominal),
            "nearest_to_nominal": self.nearest,
            "options": self.options,
        }


# ---------------------------------------------------------------------------- cover
def _frames(mech: Mechanism, sysm: LoopSystem, curve: Curve, held_v: np.ndarray | None,
            H: np.ndarray, rank_h: int) -> np.ndarray:
    """Continuously oriented tangent frames T (nv × m) of the C-space along a curve."""
    n = len(curve.points)
    t = np.array([sysm.full_tangent(x) for x in curve.tangents])
    if held_v is None or len(held_v) == 0:
        return t[:, :, None]
    vt = np.linalg.svd(H, full_matrices=True)[2]
    N = np.swapaxes(vt[:, rank_h:, :], 1, 2)  # (n, nv, m) null space bases
    out = np.empty((n, mech.nv, 2))
    for i in range(n):
        # the other frame vector: the component of null(H) orthogonal to the slice tangent,
        # oriented so that the held coordinate increases along it
        Ni = N[i]
        c = Ni.T @ t[i]
        rest = Ni @ (np.eye(Ni.shape[1]) - np.outer(c, c))  # null(H) without the tangent
        u = rest[:, np.argmax(np.linalg.norm(rest, axis=0))]
        u = u - t[i] * (t[i] @ u)
        u /= np.linalg.norm(u)
        if u[held_v[0]] < 0:
            u = -u
        out[i, :, 0] = t[i]
        out[i, :, 1] = u
    return out


def _sigmas(mech: Mechanism, generic: GenericRanks, Q: np.ndarray, T: np.ndarray | None
            ) -> dict[str, np.ndarray]:
    """σ_min (relative) of H, S_a T and J_e T, and signed determinants where square."""
    k = kinematics_batch(mech, Q, scaled=True)
    sH = np.linalg.svd(k.H, compute_uv=False)
    rg = generic.constraint
    out: dict[str, np.ndarray] = {
        "configuration_space": sH[:, rg - 1] / np.maximum(sH[:, 0], 1e-300) if rg else
        np.ones(len(Q))}
    if T is None:
        vt = np.linalg.svd(k.H, full_matrices=True)[2]
        T = np.swapaxes(vt[:, rg:, :], 1, 2)
    m = T.shape[2]
    if len(mech.actuated_v):
        A = T[:, mech.actuated_v, :]
        sA = np.linalg.svd(A, compute_uv=False)
        kf = m if len(mech.actuated_v) >= m else len(mech.actuated_v)
        out["actuator"] = sA[:, kf - 1] if kf <= sA.shape[1] else np.zeros(len(Q))
        if A.shape[1] == m:
            out["actuator_det"] = np.linalg.det(A)
    if mech.ee_frame_id is not None and generic.end_effector:
        B = k.J_e @ T
        sE = np.linalg.svd(B, compute_uv=False)
        scale = np.linalg.svd(k.J_e, compute_uv=False)[:, 0]
        re = generic.end_effector
        out["end_effector"] = sE[:, re - 1] / np.maximum(scale, 1e-300)
        if B.shape[1] == B.shape[2] == re:
            out["end_effector_det"] = np.linalg.det(B)
        if len(mech.actuated_v) >= m:
            out["manipulability"] = _volumes(T[:, mech.actuated_v, :], B, re)
    return out


def _volumes(A: np.ndarray, B: np.ndarray, re: int) -> np.ndarray:
    """Manipulability volume (λ₁⋯λ_re)^½ of J G⁻¹ Jᵀ (paper eq. 4) per sample; NaN where G is
    not invertible."""
    G = np.swapaxes(A, 1, 2) @ A
    ok = np.linalg.svd(A, compute_uv=False)[:, -1] > 1e-9
    vol = np.full(len(A), np.nan)
    if ok.any():
        Mq = B[ok] @ np.linalg.solve(G[ok], np.swapaxes(B[ok], 1, 2))
        lam = np.clip(np.sort(np.linalg.eigvalsh(Mq), axis=1)[:, ::-1][:, :re], 0, None)
        vol[ok] = np.sqrt(np.prod(lam, axis=1))
    return vol


def _candidates(sig: dict[str, np.ndarray], curve_ids: np.ndarray, closed: dict[int, bool]
                ) -> list[tuple[str, int]]:
    """(kind, sample index) of sign changes and small local minima along each curve."""
    out: list[tuple[str, int]] = []
    for cid in np.unique(curve_ids):
        idx = np.nonzero(curve_ids == cid)[0]
        if len(idx) < 2:
            continue
        wrap = closed.get(int(cid), False)
        for kind in KINDS:
            if kind not in sig:
                continue
            s = sig[kind][idx]
            prev = np.roll(s, 1)
            nxt = np.roll(s, -1)
            mins = (s <= prev) & (s <= nxt) & (s < MINIMUM_THRESHOLD)
            if not wrap:
                mins[0] = s[0] < min(MINIMUM_THRESHOLD, s[1])
                mins[-1] = s[-1] < min(MINIMUM_THRESHOLD, s[-2])
            out += [(kind, int(idx[i])) for i in np.nonzero(mins)[0]]
            det = sig.get(kind.replace("_space", "") + "_det") if kind != \
                "configuration_space" else None
            if det is not None:
                d = det[idx]
                nd = np.roll(d, -1)
                ch = np.sign(d) != np.sign(nd)
                if not wrap:
                    ch[-1] = False
                for i in np.nonzero(ch)[0]:
                    j = i if abs(d[i]) <= abs(nd[i]) else (i + 1) % len(idx)
                    out.append((kind, int(idx[j])))
    return out


class _Cover:
    """Accumulates traced curves (samples, frames, curve ids)."""

    def __init__(self, mech: Mechanism) -> None:
        self.mech = mech
        self.q: list[np.ndarray] = []
        self.frames: list[np.ndarray] = []
        self.curve: list[int] = []
        self.closed: dict[int, bool] = {}
        self.n_curves = 0

    def add(self, Q: np.ndarray, T: np.ndarray, closed: bool) -> None:
        cid = self.n_curves
        self.n_curves += 1
        self.q += list(Q)
        self.frames += list(T)
        self.curve += [cid] * len(Q)
        self.closed[cid] = closed

    def near(self, q: np.ndarray, radius: float, since: int = 0) -> bool:
        if len(self.q) <= since:
            return False
        return bool(self.mech.distances(q, np.array(self.q[since:])).min() < radius)


def _trace_both(mech: Mechanism, sysm: LoopSystem, q: np.ndarray, h: float,
                limits: Callable[[np.ndarray], bool] | None) -> Curve:
    """Trace the curve through q in both directions and join them into one ordered curve."""
    t0 = tangent(sysm, q)
    fwd = trace(sysm, q, t0, h=h, in_limits=limits)
    if fwd.closed:
        return fwd
    bwd = trace(sysm, q, -t0, h=h, in_limits=limits)
    out = Curve()
    out.points = bwd.points[:0:-1] + fwd.points
    out.tangents = [-t for t in bwd.tangents[:0:-1]] + fwd.tangents
    out.end = f"{bwd.end}/{fwd.end}"
    return out


def _add_curve(cov: _Cover, mech: Mechanism, sysm: LoopSystem, curve: Curve,
               held_v: np.ndarray | None, generic: GenericRanks) -> None:
    Q = np.array(curve.points)
    k = kinematics_batch(mech, Q, scaled=True)
    T = _frames(mech, sysm, curve, held_v, k.H, generic.constraint)
    cov.add(Q, T, curve.closed)


def _seeds(mech: Mechanism, rng: np.random.Generator, n: int, hold: dict[str, float] | None,
           extra: list[np.ndarray] = (), limits: Callable | None = None) -> list[np.ndarray]:
    """Assembled configurations from random guesses (the joints in ``hold``, by name, set and
    held), inside the joint limits when ``limits`` is given."""
    out = []
    hold = hold or {}
    for g in [*extra, *[mech.random_configuration(rng) for _ in range(n)]]:
        if hold:
            g = mech.q_from_values(hold, "scan", require_all=False, base=g)
        res = assemble(mech, g, hold=list(hold), max_iter=60)
        if res.is_closed() and (limits is None or limits(res.q)):
            out.append(res.q)
    return out


def _set_joint(mech: Mechanism, q: np.ndarray, name: str, value: float) -> np.ndarray:
    return mech.q_from_values({name: value}, "scan", require_all=False, base=q)


def _progress(total: int, desc: str, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, desc=desc, unit="slice" if total > 1 else "step", file=sys.stderr,
                leave=False)


def _cover_curves(mech: Mechanism, generic: GenericRanks, rng: np.random.Generator, h: float,
                  limits: Callable | None, seeds: int) -> _Cover:
    """Mobility 1: trace every branch of the C-space curve."""
    cov = _Cover(mech)
    sysm = LoopSystem(mech)
    start = [assemble(mech, mech.nominal(), hold=mech.actuated).q]
    pending = _seeds(mech, rng, seeds, None, start, limits)
    while pending:
        q = pending.pop(0)
        if cov.near(q, 1.5 * h):
            continue
        _add_curve(cov, mech, sysm, _trace_both(mech, sysm, q, h, limits), None, generic)
    return cov


def _cover_slices(mech: Mechanism, generic: GenericRanks, rng: np.random.Generator, h: float,
                  limits: Callable | None, n_slices: int, seeds: int, quiet: bool
                  ) -> tuple[_Cover, str]:
    """Mobility 2: slices at a grid of one joint, each traced on all its branches."""
    slice_joint = next((mech.joint(a) for a in mech.actuated if mech.joint(a).nv == 1),
                       next(j for j in mech.joints if j.nv == 1))
    if slice_joint.limited:
        grid = np.linspace(slice_joint.lower, slice_joint.upper, n_slices)
    else:
        grid = np.linspace(-math.pi, math.pi, n_slices, endpoint=False)
    held_v = np.array([slice_joint.idx_v])
    sysm = LoopSystem(mech, held_v)
    cov = _Cover(mech)
    bar = _progress(n_slices, "scan: slices", quiet)
    carry: list[np.ndarray] = [assemble(mech, mech.nominal(), hold=mech.actuated).q]
    for c in grid:
        since = len(cov.q)
        extra = [_set_joint(mech, q, slice_joint.name, float(c)) for q in carry]
        found = _seeds(mech, rng, seeds, {slice_joint.name: float(c)}, extra, limits)
        new_carry = []
        for q in found:
            if cov.near(q, 1.5 * h, since):
                continue
            curve = _trace_both(mech, sysm, q, h, limits)
            _add_curve(cov, mech, sysm, curve, held_v, generic)
            new_carry += curve.points[:: max(1, len(curve.points) // 6)]
        carry = new_carry
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return cov, slice_joint.name


# ---------------------------------------------------------------------------- refinement
def _refine(mech: Mechanism, generic: GenericRanks, kind: str, q: np.ndarray, P: np.ndarray
            ) -> np.ndarray | None:
    """Refine a detection onto the singular set of ``kind``; None if it does not converge."""
    system = ExtendedSystem(mech, kind, generic, P)
    z, _res, ok = newton(system, system.start(q), tol=1e-13, max_iter=40)
    if not ok:
        return None
    qz = system.config(z)
    if mech.distance(q, qz) > 0.5:  # converged somewhere else entirely
        return None
    return qz


def _refine_all(mech: Mechanism, generic: GenericRanks, cands: list[tuple[str, int]],
                Q: np.ndarray, sig: dict[str, np.ndarray], P: np.ndarray, radius: float
                ) -> list[tuple[str, np.ndarray]]:
    """Refine detections, smallest σ first; a detection within ``radius`` of a refined point
    of its kind is the same crossing seen from a neighbouring sample and is skipped."""
    order = sorted(set(cands), key=lambda c: sig[c[0]][c[1]])
    done: dict[str, list[np.ndarray]] = {k: [] for k in KINDS}
    seeds: dict[str, list[np.ndarray]] = {k: [] for k in KINDS}
    for kind, i in order:
        if seeds[kind] and mech.distances(Q[i], np.array(seeds[kind])).min() < radius:
            continue
        qr = _refine(mech, generic, kind, Q[i], P)
        if qr is None:
            continue
        seeds[kind].append(Q[i])
        if not done[kind] or mech.distances(qr, np.array(done[kind])).min() >= 1e-6:
            done[kind].append(qr)
    return [(k, q) for k in KINDS for q in done[k]]


def _trace_singular(mech: Mechanism, generic: GenericRanks, kind: str, q: np.ndarray,
                    P: np.ndarray, h: float, limits: Callable | None) -> tuple[np.ndarray, bool]:
    """Trace the singular curve of ``kind`` through q (mobility 2)."""
    system = ExtendedSystem(mech, kind, generic, P)
    z0, _, ok = newton(system, system.start(q), tol=1e-13, max_iter=40)
    _, J = system.evaluate(z0)
    s = np.linalg.svd(J, compute_uv=False)
    nullity = system.n - int(np.sum(s > 1e-7 * s[0]))
    if not ok or nullity != 1:
        return np.array([system.config(z0)]), False
    t0 = tangent(system, z0)
    fwd = trace(system, z0, t0, h=h, in_limits=limits, tol=1e-12, max_points=5000)
    if fwd.closed:
        return np.array([system.config(z) for z in fwd.points]), True
    bwd = trace(system, z0, -t0, h=h, in_limits=limits, tol=1e-12, max_points=5000)
    pts = bwd.points[:0:-1] + fwd.points
    return np.array([system.config(z) for z in pts]), False


# ---------------------------------------------------------------------------- main
def scan(mech: Mechanism, generic: GenericRanks | None = None, *, resolution: int | None = None,
         seed: int = 0, limits: bool = True, tol: float = DEFAULT_TOL, quiet: bool = True
         ) -> ScanResult:
    """Map the configuration space of ``mech`` and find all its singular sets.

    Args:
        mech: The mechanism.
        generic: Generic ranks (measured if not given).
        resolution: Steps per full turn of the continuation (mobility 1, default 256); slices
            and steps per turn for mobility 2 (default 48); samples / 10 for mobility ≥ 3.
        seed: Random seed; the same seed gives the same result.
        limits: Respect the URDF joint limits.
        tol: Relative singular-value tolerance.
        quiet: No progress bar.

    Raises:
        StructureError: Mobility 0.
        CannotAssemble: The mechanism does not assemble anywhere.
    """
    rng = np.random.default_rng(seed)
    generic = generic or generic_ranks(mech, tol=tol, seed=seed)
    m = generic.mobility
    if m == 0:
        raise StructureError(mech.name)
    lim = (lambda q: mech.in_limits(q)) if limits else None
    R = resolution or (256 if m == 1 else 48)
    h = 2 * math.pi / R
    if m == 1:
        cov = _cover_curves(mech, generic, rng, h, lim, seeds=24)
        method, slice_joint = "continuation", None
    elif m == 2:
        cov, slice_joint = _cover_slices(mech, generic, rng, h, lim, R, seeds=4, quiet=quiet)
        method = "continuation"
    else:
        cov = _Cover(mech)
        Q = _seeds(mech, rng, 10 * R, None, [mech.nominal()], lim)
        for q in Q:
            cov.add(np.array([q]), np.zeros((1, mech.nv, m)), False)
        method, slice_joint = "sampling", None

    Q = np.array(cov.q)
    T = np.array(cov.frames) if method == "continuation" else None
    sig = _sigmas(mech, generic, Q, T)
    k0 = kinematics_batch(mech, Q[:1], scaled=True)
    P = row_space(k0.H[0], generic.constraint)

    # detections -> refined singular configurations
    cands = _candidates(sig, np.array(cov.curve), cov.closed) if method == "continuation" \
        else [(kind, i) for kind in KINDS if kind in sig
              for i in np.nonzero(sig[kind] < MINIMUM_THRESHOLD)[0]]
    refined = _refine_all(mech, generic, cands, Q, sig, P, 2 * h)

    # mobility 1: branch switching at bifurcation points, then re-detect on new curves
    if m == 1:
        sysm = LoopSystem(mech)
        for kind, qs in list(refined):
            if kind != "configuration_space":
                continue
            for v in tangent_cone(mech, qs, generic, tol=tol):
                qn = mech.integrate(qs, 2 * h * v / mech.v_scale)
                qn, _, ok = newton(sysm, qn)
                if ok and not cov.near(qn, 1.0 * h):
                    _add_curve(cov, mech, sysm, _trace_both(mech, sysm, qn, h, lim), None,
                               generic)
        Q = np.array(cov.q)
        sig = _sigmas(mech, generic, Q, np.array(cov.frames))
        refined = _refine_all(mech, generic, _candidates(sig, np.array(cov.curve), cov.closed),
                              Q, sig, P, 2 * h)

    # confirm with the classifier
    confirmed: list[tuple[str, np.ndarray, Classification]] = []
    if refined:
        cls = classify_batch(mech, np.array([q for _, q in refined]), generic, tol=tol,
                             closure_tol=1e-9)
        confirmed = [(kind, q, c) for (kind, q), c in zip(refined, cls, strict=True)
                     if kind in c.types]

    points: list[SingularPoint] = []
    branches: list[SingularBranch] = []
    seen: list[np.ndarray] = []
    for kind, q, c in confirmed:
        if m == 2 and "configuration_space" not in c.types:
            if any(b.traced == kind and _min_distance(mech, q, b.q) < 2 * h for b in branches):
                continue  # on a singular curve already traced
            Bq, closed = _trace_singular(mech, generic, kind, q, P, h, lim)
            if len(Bq) >= 3:
                branches.append(_branch(mech, generic, kind, Bq, closed, tol))
                continue
        if seen and mech.distances(q, np.array(seen)).min() < 1e-6:
            continue
        seen.append(q)
        points.append(SingularPoint(c))

    nominal = assemble(mech, mech.nominal(), hold=mech.actuated).q
    nearest: dict[str, float | None] = {}
    for kind in KINDS:
        ds = [mech.distance(nominal, mech.q_from_values(p.classification.q, "scan"))
              for p in points if kind in p.classification.types]
        ds += [_min_distance(mech, nominal, b.q) for b in branches if kind in b.types]
        nearest[kind] = min(ds) if ds else None
    cover = Cover(method, Q, np.array(cov.curve),
                  {k: v for k, v in sig.items() if k in (*KINDS, "manipulability")},
                  cov.n_curves, h, slice_joint, dict(cov.closed))
    return ScanResult(mech.name, m, generic, cover, tuple(points), tuple(branches), nominal,
                      nearest, {"resolution": R, "seed": seed, "limits": limits, "tol": tol}, P)


def _min_distance(mech: Mechanism, q: np.ndarray, Q: np.ndarray) -> float:
    return float(mech.distances(q, Q).min())


def _branch(mech: Mechanism, generic: GenericRanks, kind: str, Bq: np.ndarray, closed: bool,
            tol: float) -> SingularBranch:
    cls = classify_batch(mech, Bq, generic, tol=tol, closure_tol=1e-9, degeneracy=False)
    types = Counter(c.types for c in cls).most_common(1)[0][0]
    if kind not in types:
        types = tuple(t for t in KINDS if t in (*types, kind))
    ga = Counter(c.gosselin_angeles for c in cls).most_common(1)[0][0]
    sub = None
    if kind == "actuator":
        votes = Counter()
        for i in sorted({len(Bq) // 4, len(Bq) // 2, (3 * len(Bq)) // 4}):
            votes[classify_batch(mech, Bq[i:i + 1], generic, tol=tol,
                                 closure_tol=1e-9)[0].actuator_singularity] += 1
        sub = votes.most_common(1)[0][0]
    return SingularBranch(types, sub, ga, tuple(mech.q_to_values(q) for q in Bq), closed,
                          kind, Bq)


# ---------------------------------------------------------------------------- output
def prepare_output(out: Path) -> Path:
    """Create ``out`` and check it is writable, before any work is done.

    Raises:
        OutputError: It cannot be created or written.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out, prefix=".write-test.", delete=True)
        probe.close()
    except OSError as exc:
        raise OutputError(str(out), f"cannot write the results here: {exc.strerror or exc}"
                          ) from None
    return out


def write_results(result: ScanResult, mech: Mechanism, out: Path,
                  plots: Callable[[Path], list[Path]] | None = None) -> list[Path]:
    """Write ``cover.csv``, the pictures (``plots(out)``) and ``scan.json`` into ``out``.

    ``scan.json`` is written last and atomically, so a folder holding one is complete; a
    stale ``scan.json`` from an earlier run is removed first.
    """
    prepare_output(out)
    (out / "scan.json").unlink(missing_ok=True)
    written = []
    buf = io.StringIO()
    w = csv.writer(buf)
    names = mech.joint_names
    kinds = [k for k in KINDS if k in result.cover.sigma]
    extra = ["manipulability"] if "manipulability" in result.cover.sigma else []
    w.writerow(["curve", *names, *[f"sigma_{k}" for k in kinds], *extra])
    for i, q in enumerate(result.cover.q):
        vals = mech.q_to_values(q)
        w.writerow([int(result.cover.curve[i]), *[_csv(vals[n]) for n in names],
                    *[f"{result.cover.sigma[k][i]:.6g}" for k in (*kinds, *extra)]])
    written.append(_atomic_write(out / "cover.csv", buf.getvalue()))
    if plots is not None:
        written += plots(out)
    text = json.dumps(result.to_json(mech), indent=1, allow_nan=False)
    written.append(_atomic_write(out / "scan.json", text + "\n"))
    return written


def _csv(v: Any) -> str:
    return " ".join(f"{x:.10g}" for x in v) if isinstance(v, list) else f"{v:.10g}"


def _atomic_write(path: Path, text: str) -> Path:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def summary_text(result: ScanResult, mech: Mechanism) -> str:
    """The summary printed at the end of a scan."""
    c = result.cover
    lines = [f"{result.mechanism}: mobility {result.mobility}, {len(c.q)} configurations on "
             f"{c.branches} traced curves ({c.method}"
             + (f", slices of {c.slice_joint}" if c.slice_joint else "") + ")"]
    if c.method == "sampling":
        lines.append(f"  note: {c.to_json()['note']}")
    counts = result.counts()
    for k in KINDS:
        d = result.nearest[k]
        near = f"nearest to the nominal pose {d:.3g}" if d is not None else "none found"
        lines.append(f"  {k.replace('_', '-'):<20} {counts[k]['points']:>3} points "
                     f"{counts[k]['branches']:>3} branches   {near}")
    for b in result.singular_branches:
        kind = b.types and ", ".join(b.types)
        sub = f" ({b.actuator_singularity})" if b.actuator_singularity else ""
        lines.append(f"  branch: {kind}{sub}, {len(b.configurations)} samples"
                     + (", closed" if b.closed else ""))
    for p in result.singular_points:
        cl = p.classification
        lines.append(f"  point: {', '.join(cl.types)} at "
                     + " ".join(f"{k}={v:+.4f}" for k, v in cl.q.items()
                                if not isinstance(v, list)))
    return "\n".join(lines)


__all__ = ["Cover", "ScanResult", "SingularBranch", "SingularPoint", "StructureError",
           "prepare_output", "scan", "summary_text", "write_results"]
