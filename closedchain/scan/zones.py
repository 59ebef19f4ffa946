"""Singularity-free zones of a held slice: the largest disks, in the slice's two free
end-effector positions, about the nominal pose's values c.

Two radii [m]:

* ``free_radius`` (issue #10): the disk holds no actuator-singular configuration of the
  slice at all, in any assembly or working mode -- the distance from c to the nearest
  point of the actuator locus (:func:`free_radius`). Where the locus depends on the pose
  only (a 3-RPR's or a Gough-Stewart platform's leg lines), that is the classical
  singularity-free zone (Li, Gosselin & Richard 2006), the same for every mode. Where it
  depends on the mode too (a Delta: its elbows, and the tilted platforms of its ideal
  joints' other assembly modes), some mode's locus passes near every centre, and the
  radius says little about the robot in use.
* ``mode_free_radius``: the disk lies in the workspace of the robot's own mode and holds
  none of its singularities. The robot starts at the *home* (:func:`home`: the slice's
  configuration at c assembled from the nominal configuration, so in the nominal's
  working and assembly mode) and follows its end effector to every point of the disk
  without meeting an actuator singularity, the rim of that mode's workspace (an
  end-effector singularity, where its sheet folds back) or a joint limit
  (:func:`mode_free_radius`). This is the number to rank Delta designs by. It can be
  larger than ``free_radius`` (other modes' loci come nearer) or smaller (the rim or a
  joint limit does): for a 3-RPR or a Gough-Stewart platform at constant orientation,
  whose locus depends on the pose only, it is the smaller of ``free_radius`` and the
  distance to the legs' stroke limits.

The same march along one pose coordinate, the other outputs held at the nominal's, gives
the interval of it that the nominal's mode reaches (:func:`mode_range`): the range a scan
without holds slices (:func:`closedchain.scan.stack.default_stack`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import lockstep
from ..aspects import actuator_values_of, bordered_det, bordered_values
from ..assembly import CLOSURE_TOL, assemble, closure_residual
from ..classify import DEFAULT_TOL, GenericRanks, classify_batch
from ..constraints import kinematics_batch
from ..continuation import Equations, LoopSystem, System, newton, tangent
from ..holds import OUTPUT_POSE, POSE_COORDINATES, Hold, HoldEquations, ee_poses
from ..linalg import lsq_operator
from ..mechanism import Mechanism
from ..singular import ExtendedSystem
from .cover import JointLimits, Limits
from .results import SingularBranch, SingularPoint


def free_positions(mech: Mechanism, hold: Sequence[Hold]) -> list[int] | None:
    """The two position axes (0, 1, 2 for x, y, z) left free by pose holds, when the outputs
    not held are exactly two positions; else ``None``."""
    if mech.ee_frame_id is None:
        return None
    held = {h.name for h in hold if h.kind == "pose"}
    free = [o for o in mech.outputs if OUTPUT_POSE[o] not in held]
    if len(free) != 2 or any(o not in ("x", "y", "z") for o in free):
        return None
    return ["xyz".index(o) for o in free]


def free_radius(mech: Mechanism, generic: GenericRanks, at: SliceCentre,
                points: Sequence[SingularPoint], branches: Sequence[SingularBranch],
                P: np.ndarray, h: float, holds: Equations | None) -> float | None:
    """The radius [m] of the largest disk in the slice's two free end-effector positions,
    centred at the nominal pose's, that holds no actuator-singular configuration of the
    slice: the distance to the nearest point of the actuator locus.

    The nearest branch sample is refined onto the locus: from it, Newton along the branch's
    extended system finds the foot of the perpendicular from the centre
    (:func:`_refined_distance`).

    Args:
        at: The slice's centre and home (:func:`slice_centre`).

    Returns:
        The radius, or ``None`` when the slice has no actuator singularity.
    """
    axes, c = at.axes, at.c
    # the centre of the slice itself may be singular (a slice that is singular throughout,
    # as the Gough-Stewart turned 90° about the vertical): then there is no free disk
    if at.singular:
        return 0.0
    best = math.inf
    for p in points:
        if "actuator" in p.classification.types:
            q = mech.q_from_values(p.classification.q)
            best = min(best, float(np.linalg.norm(ee_poses(mech, q)[0, axes] - c)))
    near = []
    for b in branches:
        if "actuator" not in b.types or not len(b.q):
            continue
        X = ee_poses(mech, b.q)[:, axes]
        d = np.linalg.norm(X - c, axis=1)
        gap = float(np.linalg.norm(np.diff(X, axis=0), axis=1).max()) if len(X) > 1 else 0.0
        near.append((float(d.min()), gap, b, int(np.argmin(d))))
    # nearest first; a branch none of whose points between samples (at most a sample gap
    # from one) can come closer than the best refined distance is not refined
    for d_min, gap, b, i in sorted(near, key=lambda x: x[0]):
        best = min(best, d_min)
        if d_min - gap < best:
            best = min(best, _refined_distance(mech, generic, b, i, c, axes, P, h, holds))
    return None if not math.isfinite(best) else best


def _refined_distance(mech: Mechanism, generic: GenericRanks, b: SingularBranch, i: int,
                      c: np.ndarray, axes: list[int], P: np.ndarray, h: float,
                      holds: Equations | None) -> float:
    """:func:`_foot_distance` from sample ``i`` of branch ``b``, on its traced curve."""
    return _foot_distance(mech, generic, b.traced, b.q[i], c, axes, P, h, holds)


def _foot_distance(mech: Mechanism, generic: GenericRanks, kind: str, q0: np.ndarray,
                   c: np.ndarray, axes: list[int], P: np.ndarray, h: float,
                   holds: Equations | None) -> float:
    """The distance [m] from ``c`` to the singular curve of type ``kind`` through (or near)
    ``q0``, at the foot of the perpendicular (:func:`_foot_on` on its extended system);
    ``inf`` if the extended system does not converge from ``q0``."""
    system = ExtendedSystem(mech, kind, generic, P, holds)
    return _foot_on(mech, system, system.start(q0), c, axes, reach=3 * h)


def _limit_foot_distance(mech: Mechanism, hold: Sequence[Hold], q0: np.ndarray,
                         c: np.ndarray, axes: list[int], within: float) -> float:
    """The distance [m] from ``c`` to the slice's curve where the joint nearest its limit at
    ``q0`` (a ray's last configuration before a limit) is at that limit, at the foot of the
    perpendicular (:func:`_foot_on` on the loops, the holds and that joint held at its
    bound, a point at most ``within`` [m] from where it starts); ``inf`` without one."""
    at = mech.nearest_limit(q0)
    if at is None:
        return math.inf
    joint, bound = at
    system = LoopSystem(mech, extra=HoldEquations(mech, [*hold, Hold(joint, bound, "joint")]))
    return _foot_on(mech, system, q0, c, axes, within=within)


def _foot_on(mech: Mechanism, system: System, z0: np.ndarray, c: np.ndarray,
             axes: list[int], *, reach: float = math.inf, within: float = math.inf,
             max_iter: int = 30) -> float:
    """The smallest distance [m] from ``c`` met going from ``z0`` (corrected onto the
    curve) to the foot of the perpendicular on the solution curve of ``system`` (one
    dimensional in the slice): the point where f(s) = |x(s) − c|² (x the free end-effector
    positions, s the curve's arclength) is stationary; ``inf`` if Newton does not converge
    from ``z0``.

    Newton on f'(s) = 2 (x − c)·x'(s) along the curve, its derivative by secant (the first
    step from 2 |x'|², the curvature term left out); each step is a predictor along the
    tangent and a corrector perpendicular to it. A step that would take it farther than
    ``reach`` along the curve (nondimensional) or ``within`` [m] in x from its start stops
    it, and the nearest point met is returned.
    """
    z, _, ok = newton(system, z0, tol=1e-13, max_iter=40)
    if not ok:
        return math.inf
    best, t_prev = math.inf, None
    s = 0.0
    s_old = g_old = None
    x0 = None
    for _ in range(max_iter):
        ee = kinematics_batch(mech, system.config(z)[None]).end_effector
        assert ee is not None and ee.J is not None
        if x0 is None:
            x0 = ee.p[0, axes]
        elif np.linalg.norm(ee.p[0, axes] - x0) > within:
            break
        t = tangent(system, z, t_prev)
        e = ee.p[0, axes] - c
        xt = ee.J[0, axes] @ (system.q_part(t) / mech.v_scale)  # dx/ds [m]
        f, g = float(e @ e), float(2 * e @ xt)
        best = min(best, f)
        slope = 2 * float(xt @ xt) if s_old is None or s == s_old \
            else (g - g_old) / (s - s_old)  # type: ignore[operator]
        if slope <= 0:
            break  # not near a minimum along the curve
        ds = -g / slope
        if abs(ds) < 1e-12 or abs(s + ds) > reach:
            break
        zp = system.retract(z, ds * t)
        zn, _, ok = newton(system, zp, extra=(t, zp), tol=1e-13, max_iter=20)
        if not ok:
            break
        s_old, g_old, s, z, t_prev = s, g, s + ds, zn, t
    return math.sqrt(best)


def centre(mech: Mechanism, nominal: np.ndarray, axes: list[int]) -> np.ndarray:
    """The disks' centre: the nominal pose's free positions [m], shape ``(2,)``."""
    return ee_poses(mech, nominal)[0, axes]


def home(mech: Mechanism, hold: Sequence[Hold], nominal: np.ndarray, axes: list[int],
         limits: Limits | None = None) -> np.ndarray | None:
    """The slice's configuration at the centre, assembled (Levenberg-Marquardt) from the
    nominal configuration with the holds and the centre's two positions held: the nominal's
    mode, where the slice is near the nominal. ``None`` where it does not assemble (or lies
    outside ``limits``)."""
    res = assemble(mech, nominal, extra=HoldEquations(
        mech, centre_holds(hold, axes, centre(mech, nominal, axes))))
    if not res.is_closed() or (limits is not None and not limits(res.q)):
        return None
    return res.q


def centre_holds(hold: Sequence[Hold], axes: list[int], c: np.ndarray) -> list[Hold]:
    """The slice's holds and the centre ``c``'s two free positions held too."""
    return [*hold, *(Hold("xyz"[a], float(v), "pose") for a, v in zip(axes, c, strict=True))]


@dataclass(frozen=True)
class SliceCentre:
    """Where a held slice's free disks are centred (:func:`slice_centre`).

    Attributes:
        hold: The slice's holds.
        axes: The two free position axes (0, 1, 2 for x, y, z).
        c: The centre: the nominal pose's free positions [m], shape ``(2,)``.
        home: The slice's configuration at the centre (:func:`home`), ``None`` where it
            does not assemble.
        singular: Whether the home is actuator-singular, as ``analyze`` classifies it
            (then both disks have radius 0).
    """

    hold: tuple[Hold, ...]
    axes: list[int]
    c: np.ndarray
    home: np.ndarray | None
    singular: bool


def slice_centre(mech: Mechanism, generic: GenericRanks, hold: Sequence[Hold],
                 nominal: np.ndarray, limits: Limits | None = None) -> SliceCentre | None:
    """The centre and home of a held slice's free disks, computed once for both; ``None``
    where there are no disks: the free outputs are not two positions, or the nominal
    configuration does not close the loops (no centre)."""
    axes = free_positions(mech, hold)
    if axes is None or not closure_residual(mech, nominal)[1] <= CLOSURE_TOL:
        return None
    q = home(mech, hold, nominal, axes, limits)
    singular = q is not None and "actuator" in classify_batch(
        mech, q[None], generic, degeneracy=False)[0].types
    return SliceCentre(tuple(hold), axes, centre(mech, nominal, axes), q, singular)


#: Rays from the home, evenly spaced in angle, for :func:`mode_free_radius`.
RAYS = 36
#: Rounds locating a ray's first event, and the points tried inside its interval a round
#: (the interval shrinks 5-fold a round: 5^-8 of a step, ≈ 3e-6 of it, in all).
SECTIONS = 8
SECTION_POINTS = 4
#: A ray step that moves the joints farther than this many times the ray's previous step
#: did has jumped to another branch.
JUMP = 4.0
#: Events of the fan refined onto their loci at most (the nearest first).
REFINE_EVENTS = 4
#: Gauss-Newton iterations of a ray step, and the residual (nondimensional) it must reach.
NEWTON_ITER = 12
NEWTON_TOL = 1e-12
#: Times a ray goes on past a failure that its own sheet passes (a jump, not an event).
RESUMES = 4
#: Golden-section rounds locating a touch (:meth:`_Rays._touches`): 0.618^40 ≈ 4e-9 of
#: two steps.
TOUCH_SECTIONS = 40
#: Steps a ray may take without an ``extent`` (a slice with unlimited prismatic joints and
#: no singularity in some direction has none to end it).
MAX_STEPS = 4000


def mode_free_radius(mech: Mechanism, generic: GenericRanks, at: SliceCentre,
                     P: np.ndarray, step: float, h: float, tol: float,
                     limits: JointLimits | None = None,
                     points: Sequence[SingularPoint] = (),
                     branches: Sequence[SingularBranch] = (), rays: int = RAYS,
                     extent: float | None = None) -> float | None:
    """The radius [m] of the largest disk about the centre over which the home's mode
    reaches every position with no singularity: the module's ``mode_free_radius``.

    1. From the home (:func:`home`), each of ``rays`` rays x(s) = c + s (cos θ, sin θ) in
       the free positions is followed by continuation (Gauss-Newton on the loops, the holds
       and x(s), steps of ``step``) to its first event: the actuator determinant
       det[PᵀH; S_a] changes sign (an actuator or C-space singularity crossed) or its
       σ_min falls below ``tol`` without a sign change (one touched), the continuation
       fails or jumps (the rim: an end-effector singularity, where the mode's sheet folds
       back), or a joint leaves its limits. A crossing, a rim or a limit is located by
       sectioning its step (to 5^-SECTIONS of a step); a touch is placed at its step.
    2. The nearest events (at most :data:`REFINE_EVENTS`; any whose locus may come nearer
       between two rays than the best so far) are refined: a singularity onto its locus
       (Newton along its extended system to the foot of the perpendicular from c, as
       :func:`free_radius` refines), a limit onto the curve where its joint stays at its
       bound (the same Newton on the loops, the holds and that joint held).
    3. The scan's own actuator and end-effector singular points and branches (C-space
       singular ones too) nearer than that are checked: a ray to each one's point nearest
       to c that arrives at it (the same configuration) finds it on the robot's sheet,
       and the nearest found is refined as in 2.

    What this guarantees: the disk up to the value returned is free along every ray; a
    singular set poking in between two rays, narrower than their spacing there, is missed
    unless the scan traced it (as a cover misses what falls between its slices).

    Args:
        mech: The mechanism.
        generic: Its generic ranks.
        at: The slice's centre and home (:func:`slice_centre`).
        P: Generic row-space basis of H (the scan's :attr:`ScanResult.row_space`).
        step: Ray step [m] (a scan uses its cover's spacing in the free positions).
        h: The refinement's reach along a singular curve (nondimensional: the cover's step).
        tol: Relative singular-value tolerance.
        limits: Joint limits to respect, if any.
        points: The slice's singular points (a scan's).
        branches: The slice's singular branches (a scan's).
        rays: Number of rays.
        extent: How far the rays go at most [m] (a scan: a step beyond its cover's
            farthest sample from c; else :data:`MAX_STEPS` steps).

    Returns:
        The radius; ``0.0`` when the home is actuator-singular; ``None`` when the
        actuation is not exact (no actuator determinant), the home does not assemble, or
        nothing ends the disk within ``extent``.
    """
    q0, hold, axes, c = at.home, at.hold, at.axes, at.c
    if mech.n_actuated != generic.mobility or q0 is None:
        return None
    if at.singular:
        return 0.0
    eqs = HoldEquations(mech, centre_holds(hold, axes, c))
    det0, _ = actuator_values_of(mech, generic, P, kinematics_batch(mech, q0[None],
                                                                     scaled=True).H)
    ray = _Rays(mech, generic, P, eqs, c, tol, limits, float(np.sign(det0[0])))
    far = math.inf if extent is None else float(extent)
    theta = 2 * math.pi * np.arange(rays) / rays
    s, kind, Q = ray.march(q0, theta, step, stop=np.full(rays, far))
    holds = HoldEquations(mech, hold) if hold else None

    def refined(v: float, what: str, q: np.ndarray) -> float:
        """An event's distance refined onto its locus: a singularity's, or the curve where
        the joint at its limit stays there (its foot at most two ray spacings' chord from
        the ray's event: with four rays or fewer, anywhere in the disk)."""
        if what == "point":
            return v
        if what == "limit":
            spread = min(2 * math.pi / rays, math.pi / 2)
            return min(v, _limit_foot_distance(mech, hold, q, c, axes,
                                               2 * v * math.sin(spread)))
        return min(v, _foot_distance(mech, generic, what, q, c, axes, P, h, holds))

    # the nearest events refined, and any other whose locus may come nearer between two
    # rays (a straight piece of locus between two rays at distances s and more comes no
    # nearer than s cos Δθ)
    best = math.inf
    order = [k for k in np.argsort(s).tolist() if math.isfinite(s[k])]
    for n, k in enumerate(order):
        if n >= REFINE_EVENTS or s[k] * math.cos(2 * math.pi / rays) >= best:
            break
        best = min(best, refined(float(s[k]), str(kind[k]), Q[k]))
    # the scan's own singular sets nearer than that (an isolated point, a small loop
    # between two rays): on the home's sheet where a ray to it arrives at it
    near = _nearest_samples(mech, c, axes, points, branches, min(best, far))
    if near:
        X = np.array([x for _, _, x, _ in near])
        d = np.linalg.norm(X - c, axis=1)
        th2 = np.arctan2(X[:, 1] - c[1], X[:, 0] - c[0])
        s2, kind2, Q2 = ray.march(q0, th2, step, stop=d)
        arrived = np.linalg.norm(ee_poses(mech, Q2)[:, axes] - X, axis=1) <= 1e-9 * \
            mech.length_scale
        more = []
        for (qb, wb, _, _), v, w, qe, db, came in zip(near, s2, kind2, Q2, d, arrived,
                                                     strict=True):
            if math.isfinite(v):
                more.append((float(v), str(w), qe))
            elif came and mech.distance(qe, qb) <= 2 * h:
                more.append((float(db), wb, qb))
        if more:
            best = min(best, refined(*min(more, key=lambda f: f[0])))
    return best if math.isfinite(best) else None


def _nearest_samples(mech: Mechanism, c: np.ndarray, axes: list[int],
                     points: Sequence[SingularPoint], branches: Sequence[SingularBranch],
                     within: float) -> list[tuple[np.ndarray, str, np.ndarray, float]]:
    """The scan's actuator and end-effector singular points, and each such branch's sample
    nearest to ``c`` (C-space singular branches too: they are actuator-singular), nearer
    than ``within`` [m]: (configuration, the type an extended system refines it with --
    ``"point"`` for a point --, its free positions, distance)."""
    out = []
    for p in points:
        t = p.classification.types
        if "actuator" in t or "end_effector" in t:
            q = mech.q_from_values(p.classification.q)
            out.append((q, "point", ee_poses(mech, q)[0, axes]))
    for b in branches:
        if len(b.q) and b.traced in ("actuator", "end_effector", "configuration_space"):
            X = ee_poses(mech, b.q)[:, axes]
            i = int(np.argmin(np.linalg.norm(X - c, axis=1)))
            out.append((b.q[i], b.traced, X[i]))
    return [(q, w, x, float(np.linalg.norm(x - c))) for q, w, x in out
            if np.linalg.norm(x - c) < within]


class _Rays:
    """The rays of :func:`mode_free_radius` (and the two of :func:`mode_range`), advanced
    together: one Gauss-Newton batch whose rows hold their own values (the slice's holds,
    then the row's point of its ray: the last ``len(c)`` of ``eqs``' coordinates)."""

    def __init__(self, mech: Mechanism, generic: GenericRanks, P: np.ndarray,
                 eqs: HoldEquations, c: np.ndarray, tol: float, limits: JointLimits | None,
                 sign: float, *, outputs: bool = False) -> None:
        self.mech, self.generic, self.P, self.c = mech, generic, P, np.asarray(c, float)
        self.eqs, self.tol, self.limits, self.sign = eqs, tol, limits, sign
        #: the determinant whose ``sign`` must hold: det [PᵀH; S_a], or with ``outputs``
        #: det [PᵀH; the rows of ``eqs``] (they hold every output: :func:`mode_range` of a
        #: redundantly actuated robot, where an end-effector singularity ends its range)
        self.outputs = outputs
        #: the singularity that a sign change of the determinant, or a touch, is
        self.kind = "end_effector" if outputs else "actuator"
        self.system = LoopSystem(mech, extra=eqs)
        self.fixed = np.asarray(eqs.targets, dtype=float)[:-len(self.c)]

    def solve(self, Q: np.ndarray, X: np.ndarray, reach: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """From the rows of ``Q``, the configurations at free coordinates ``X`` ``(K, len(c))``
        [m, rad] (Gauss-Newton on the loops, the holds and the free ones, every row at once):
        each converged, within ``reach`` (nondimensional joint distance) of its start,
        inside the limits and regular with the home's determinant sign.

        Returns:
            (configurations ``(K, nq)``; per row ``""`` where it holds, else what ended it:
            :attr:`kind` (the determinant's sign changed), ``"end_effector"`` or
            ``"limit"``; per row whether it holds but its σ_min (the determinant's matrix
            on null(H)) is below the tolerance: a singularity touched without a sign
            change; and that σ_min)
        """
        K = len(Q)
        targets = np.column_stack([np.broadcast_to(self.fixed, (K, len(self.fixed))), X])
        if lockstep.current() is not None:
            # the slices of a stack: every slice's rays as one batch (their rows hold their
            # own values; the merge key makes the systems one but for them)
            key = ("zones.gauss_newton", id(self.mech), self.mech.revision,
                   self.eqs.signature)
            R, J, ok = lockstep.submit(_merged_gauss_newton, key, (self, Q, targets))
        else:
            R, J, ok = self.gauss_newton(Q, targets)
        why = np.where(ok & (self.mech.row_distances(Q, R) <= reach), "", "end_effector")
        if self.limits is not None:
            why = np.where((why == "") & ~self.limits.batch(R), "limit", why)
        nr = self.mech.nr
        if self.outputs:
            det, sig = bordered_values(self.generic, self.P, J[:, :nr], J[:, nr:])
        else:
            det, sig = actuator_values_of(self.mech, self.generic, self.P, J[:, :nr])
        why = np.where((why == "") & (np.sign(det) != self.sign), self.kind, why)
        return R, why, (why == "") & (sig < self.tol), sig

    def gauss_newton(self, Q: np.ndarray, targets: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss-Newton from the rows of ``Q`` on the loops and the holds at their rows'
        ``targets`` ``(K, size)``.

        Returns:
            (configurations ``(K, nq)``, the nondimensional Jacobian there, H's rows then the
            holds' ``(K, nr + size, nv)``, converged ``(K,)``)
        """
        K = len(Q)
        R = np.array(Q, dtype=float)
        Jq = np.zeros((K, self.mech.nr + self.eqs.size, self.mech.nv))
        ok = np.zeros(K, dtype=bool)
        act = np.arange(K)
        for _ in range(NEWTON_ITER + 1):
            sysm = self.system.with_held(self.eqs.with_values(targets[act]))
            F, J = sysm.evaluate_batch(R[act])
            Jq[act] = J
            done = np.linalg.norm(F, axis=1) <= NEWTON_TOL
            ok[act[done]] = True
            act, F, J = act[~done], F[~done], J[~done]
            if not len(act):
                break
            dz = -np.einsum("kij,kj->ki", lsq_operator(J), F)
            R[act] = sysm.retract_batch(R[act], dz)
        return R, Jq, ok

    @staticmethod
    def _reach(moved: np.ndarray) -> np.ndarray:
        """How far a step may move the joints: :data:`JUMP` times the last step's motion."""
        return np.where(np.isfinite(moved), JUMP * moved, math.inf)

    def march(self, q0: np.ndarray, theta: np.ndarray, step: float,
              stop: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each ray (at angle ``theta`` in the two free positions) to its first event (or to
        its distance ``stop`` [m], with no event): :meth:`march_along`."""
        return self.march_along(q0, np.column_stack([np.cos(theta), np.sin(theta)]), step,
                                stop)

    def march_along(self, q0: np.ndarray, U: np.ndarray, step: float,
                    stop: np.ndarray | None = None, *, nearest: bool = True
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each ray x(s) = c + s u (``U`` ``(rays, len(c))``, unit rows) to its first event
        (or to its distance ``stop``, with no event); with ``nearest``, only as far as the
        nearest event found on any ray (a disk's edge: the rays beyond it stop, their
        distance ``inf``).

        Returns:
            (the event's distance from the centre [m, rad] per ray, ``inf`` if none within
            :data:`MAX_STEPS`; what it is, as :meth:`solve`; the last configuration before
            it ``(rays, nq)``)
        """
        K = len(U)
        Q = np.repeat(q0[None], K, axis=0)
        s = np.zeros(K)
        moved = np.full(K, math.inf)  # the joint distance of each ray's last step
        event = np.full(K, math.inf)
        kind = np.full(K, "", dtype=object)
        hi = np.full(K, math.inf)  # where each ended ray first failed
        end = np.full(K, math.inf) if stop is None else np.asarray(stop, dtype=float)
        located = np.zeros(K, dtype=bool)
        for resumes in range(RESUMES + 1):
            alive = ~np.isfinite(hi) & (s < end)
            self._advance(Q, U, s, moved, kind, alive, hi, end, step, nearest)
            bad = np.flatnonzero(np.isfinite(hi) & ~located)
            if not len(bad):
                break
            lo, top = self._section(Q, U, moved, kind, bad, s[bad].copy(), hi[bad])
            event[bad], located[bad] = 0.5 * (lo + top), True
            # the failure approached from just before it (5^-SECTIONS of a step): a step
            # that jumped onto another sheet of the joint space -- a copy of the same
            # poses whose determinant has the other sign, as the other Euler angles of
            # three revolutes -- is followed there on the ray's own sheet, and the ray
            # goes on
            R, why, low, _ = self.solve(Q[bad], self.c + top[:, None] * U[bad],
                                        self._reach(moved[bad]))
            false = (why == "") & ~low
            if not false.any() or resumes == RESUMES:  # (the last: its events stand)
                break
            f = bad[false]
            Q[f], s[f] = R[false], top[false]
            hi[f], event[f], located[f] = math.inf, math.inf, False
            kind[f] = ""
        return event, kind, Q

    def _advance(self, Q: np.ndarray, U: np.ndarray, s: np.ndarray, moved: np.ndarray,
                 kind: np.ndarray, alive: np.ndarray, hi: np.ndarray, end: np.ndarray,
                 step: float, nearest: bool) -> None:
        """:meth:`march_along`'s steps: the ``alive`` rays advanced by ``step`` until each
        fails (``hi``: where; ``kind``: why) or reaches ``end`` (in place)."""
        # (for :meth:`_touches`: σ at each ray's last point, the point before it and its σ)
        back: tuple[np.ndarray, ...] = (np.full(len(U), math.inf), s.copy(),
                                        np.full(len(U), math.inf))
        for _ in range(MAX_STEPS):
            # a ray already past the nearest failure found cannot bring the disk's edge nearer
            alive &= (s < (hi.min() if nearest else math.inf)) & (s < end)
            idx = np.flatnonzero(alive)
            if not len(idx):
                break
            s1 = np.minimum(s[idx] + step, end[idx])
            R, why, low, sig = self.solve(Q[idx], self.c + s1[:, None] * U[idx],
                                          self._reach(moved[idx]))
            why = np.where(low, self.kind, why)
            good = why == ""
            if self.outputs:  # the end-effector singularities crossed in pairs
                at, back = self._touches(Q, s, back, idx, good, s1, sig, U, moved)
                t = ~np.isnan(at)  # (their last point stays theirs: Q and s not advanced)
                s1, why, good = np.where(t, at, s1), np.where(t, "end_effector", why), good & ~t
            moved[idx[good]] = self.mech.row_distances(Q[idx[good]], R[good])
            Q[idx[good]], s[idx[good]] = R[good], s1[good]
            hi[idx[~good]], kind[idx[~good]] = s1[~good], why[~good]
            alive[idx[~good]] = False

    def _touches(self, Q: np.ndarray, s: np.ndarray, back: tuple[np.ndarray, ...],
                 idx: np.ndarray, good: np.ndarray, s1: np.ndarray, sig: np.ndarray,
                 U: np.ndarray, moved: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """The end-effector singularities that :meth:`_advance`'s step of the rays ``idx``
        (from ``Q`` at ``s`` to ``s1``, σ_min ``sig`` there; ``good``: it held) passed with
        no sign change: several crossed at once (the four legs of a symmetric stance
        folding flat together), the determinant only touches zero. Where a ray's σ_min had
        a minimum at its last point, a golden-section search of [the point before it, the
        step] locates it; one below the tolerance is a touch. (A touch before the last
        point leaves that the ray's last point all the same: :meth:`_section` locates an
        event from either side.)

        Args:
            back: Per ray (all rays): σ_min at its last point, and the distance and σ_min
                of the point before it (``inf``: none).

        Returns:
            (per ray of ``idx``: where it touched, NaN where not; ``back`` after the step)
        """
        g1, d2, g2 = back
        at = np.full(len(idx), math.nan)
        k = np.flatnonzero(good)
        k = k[(g1[idx[k]] < g2[idx[k]]) & (g1[idx[k]] < sig[k])]
        if len(k):
            r = idx[k]
            a, b = d2[r].copy(), s1[k].copy()
            start, UU = np.concatenate([Q[r], Q[r]]), np.concatenate([U[r], U[r]])
            reach = np.tile(self._reach(moved[r]), 2)
            best, where = g1[r].copy(), s[r].copy()
            phi = (math.sqrt(5.0) - 1.0) / 2.0
            for _ in range(TOUCH_SECTIONS):
                x = np.concatenate([b - phi * (b - a), a + phi * (b - a)])
                _, w, _, v = self.solve(start, self.c + x[:, None] * UU, reach)
                v = np.where(w == "", v, math.inf)
                v1, v2 = v[: len(k)], v[len(k):]
                left = v1 < v2  # the minimum lies in [a, x2]
                a, b = np.where(left, a, x[: len(k)]), np.where(left, x[len(k):], b)
                xv = np.where(left, x[: len(k)], x[len(k):])
                where, best = np.where(np.minimum(v1, v2) < best, xv, where), \
                    np.minimum(np.minimum(v1, v2), best)
            hit = best < self.tol
            at[k[hit]] = where[hit]
        on = good & np.isnan(at)  # the rays that step on
        g1n, d2n, g2n = np.full(len(g1), math.inf), d2.copy(), np.full(len(g1), math.inf)
        g1n[idx[on]], d2n[idx[on]], g2n[idx[on]] = sig[on], s[idx[on]], g1[idx[on]]
        return at, (g1n, d2n, g2n)

    def _section(self, Q: np.ndarray, U: np.ndarray, moved: np.ndarray, kind: np.ndarray,
                 bad: np.ndarray, lo: np.ndarray, top: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """The events of the rays ``bad`` located between their last good distance ``lo``
        and their failure ``top``: SECTIONS rounds, each trying SECTION_POINTS points inside
        each ray's interval from its last good configuration (one batch: the interval
        shrinks (SECTION_POINTS + 1)-fold a round); ``Q`` and ``kind`` updated in place.

        Returns:
            (lo, top) of each ray, the last interval.
        """
        m = SECTION_POINTS
        frac = np.arange(1, m + 1) / (m + 1)
        for _ in range(SECTIONS):
            S = lo[:, None] + (top - lo)[:, None] * frac  # (rays, m)
            rows = np.repeat(bad, m)
            # (located by the sign: a σ below the tolerance alone, a touch, stays where
            # the step found it)
            Rm, wm, _, _ = self.solve(Q[rows], self.c + S.reshape(-1)[:, None] * U[rows],
                                      self._reach(moved[rows]))
            good = (wm == "").reshape(-1, m)
            # the points before the first failure hold: the last of them is the new lo
            first_bad = np.where(good.all(axis=1), m, np.argmin(good, axis=1))
            r = np.arange(len(bad))
            ok = first_bad > 0
            last = np.maximum(first_bad - 1, 0)
            Rm = Rm.reshape(len(bad), m, -1)
            Q[bad[ok]] = Rm[r[ok], last[ok]]
            fail = first_bad < m
            kind[bad[fail]] = wm.reshape(-1, m)[r[fail], first_bad[fail]]
            lo = np.where(ok, S[r, last], lo)
            top = np.where(fail, S[r, np.minimum(first_bad, m - 1)], top)
        return lo, top


#: The march of :func:`mode_range`: its step, a hundredth of the mechanism's length scale
#: [m] or of a turn [rad], and how far it goes each way at most (steps; an angle: half a turn).
RANGE_STEP = 0.01
RANGE_STEPS = 400


def mode_range(mech: Mechanism, generic: GenericRanks, hold: Sequence[Hold], axis: str,
               limits: JointLimits | None = None, tol: float = DEFAULT_TOL
               ) -> tuple[float, float] | None:
    """The interval of the pose coordinate ``axis`` (``x`` ... ``yaw``) [m or rad] that the
    nominal's mode reaches from the nominal pose, the coordinates in ``hold`` and every other
    output at the nominal's values: the assembled nominal configuration followed by
    continuation up and down ``axis`` to the first event of :func:`mode_free_radius`'s rays
    (an actuator singularity, the rim of the mode's workspace, a joint limit), at most
    :data:`RANGE_STEPS` steps (an angle: half a turn) each way.

    With redundant actuation (more actuated degrees of freedom than the mobility: a legged
    robot on its feet) no actuator determinant separates the C-space; the end-effector
    singularities do (a leg stretched straight or folded flat): the march ends where
    det [PᵀH; J_e] changes sign instead (J_e: the rows of the held pose coordinates, as many
    as the mobility), at the rim of the workspace, a joint limit or an actuator rank loss.

    Args:
        hold: Pose coordinates held at other values than the nominal's (a stack's holds).

    Returns:
        ``(lo, hi)``; ``None`` where the nominal configuration does not close the loops or
        lies outside ``limits``, is actuator-singular (redundant: end-effector-singular), or
        the robot is under-actuated.
    """
    from ..assembly import assemble_nominal
    from ..linalg import row_space

    nominal = assemble_nominal(mech)
    if mech.n_actuated < generic.mobility or not nominal.is_closed():
        return None
    coords = POSE_COORDINATES
    pose = ee_poses(mech, nominal.q)[0]
    given = {h.name: h for h in hold}
    others = [given.get(c, Hold(c, float(pose[coords.index(c)]), "pose"))
              for c in (OUTPUT_POSE[o] for o in mech.outputs) if c != axis]
    v0 = float(pose[coords.index(axis)])
    eqs = HoldEquations(mech, [*others, Hold(axis, v0, "pose")])
    res = assemble(mech, nominal.q, extra=eqs)  # the holds' values, in the nominal's mode
    q0 = res.q
    if not res.is_closed() or (limits is not None and not limits(q0)):
        return None
    _, J = LoopSystem(mech, extra=eqs).evaluate_batch(q0[None])
    H = J[:, :mech.nr]
    P = row_space(H[0], generic.constraint)
    det, sig = actuator_values_of(mech, generic, P, H)
    redundant = mech.n_actuated > generic.mobility
    if redundant:
        det = bordered_det(P, H, J[:, mech.nr:])
    if sig[0] < tol or not abs(det[0]) > 0:  # (NaN: outputs other than the mobility)
        return None
    angle = axis in ("roll", "pitch", "yaw")
    step = RANGE_STEP * (2 * math.pi if angle else mech.length_scale)
    far = math.pi if angle else RANGE_STEPS * step
    ray = _Rays(mech, generic, P, eqs, np.array([v0]), tol, limits, float(np.sign(det[0])),
                outputs=redundant)
    s, _, _ = ray.march_along(q0, np.array([[1.0], [-1.0]]), step, stop=np.full(2, far),
                              nearest=False)
    up, down = (min(float(x), far) for x in s)
    return v0 - down, v0 + up


def _merged_gauss_newton(calls: list[tuple[_Rays, np.ndarray, np.ndarray]]
                         ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """:meth:`_Rays.gauss_newton` of several slices' calls (one merge key) as one batch;
    each call's rows back."""
    Q = np.concatenate([c[1] for c in calls])
    T = np.concatenate([c[2] for c in calls])
    R, J, ok = calls[0][0].gauss_newton(Q, T)
    b = np.cumsum([0, *(len(c[1]) for c in calls)])
    return [(R[i:j], J[i:j], ok[i:j]) for i, j in itertools.pairwise(b.tolist())]


def cover_spacing(mech: Mechanism, Q: np.ndarray, curve: np.ndarray, at: SliceCentre,
                  origins: np.ndarray | None = None) -> tuple[float, float]:
    """:func:`mode_free_radius`'s ray step and extent [m] from a cover: the median distance
    in the free positions between consecutive samples of its curves (the slice's extent /
    100 where the curves have no steps), and a step beyond its farthest sample from the
    centre. ``origins``: the end-effector frame's origins at the samples ``(n, 3)`` [m], if
    computed already."""
    if origins is None or len(origins) != len(Q):
        origins = ee_poses(mech, Q)[:, :3] if len(Q) else np.zeros((0, 3))
    X = origins[:, at.axes]
    same = curve[1:] == curve[:-1]
    d = np.linalg.norm(np.diff(X, axis=0), axis=1)[same]
    d = d[d > 0]
    if len(d):
        step = float(np.median(d))
    else:
        step = float(np.ptp(X, axis=0).max()) / 100 if len(X) > 1 else 0.0
    step = step or 1e-2 * mech.length_scale
    far = float(np.linalg.norm(X - at.c, axis=1).max()) if len(X) else 0.0
    return step, far + step
