"""Forward kinematics of a six-leg distance-constraint (Gough–Stewart) platform by polynomial
homotopy continuation: every isolated real assembly mode (platform pose), with probability
one.

The equations (Study / soma coordinates, Wampler 1996). A platform pose is a unit quaternion
``e`` (rotation ``v ↦ e v ē``) and a translation ``t``; with ``g = t e`` (quaternion product)
the pair ``x = (e, g) ∈ C⁸`` is homogeneous (scaling it changes no pose) and satisfies Study's
quadric ``⟨e, g⟩ = 0``. Leg ``i`` (base point ``bᵢ``, platform point ``pᵢ``, length ``lᵢ``)
requires ``|t + R pᵢ − bᵢ|² = lᵢ²``, which times ``|e|²`` is the quadric

    |e pᵢ + g − bᵢ e|² − lᵢ² |e|² = 0,

homogeneous of degree 2 in ``x``. Six leg quadrics and Study's are seven quadrics in P⁷; a
random complex linear patch ``a·x = 1`` makes them eight equations in C⁸ with every path
bounded. Bézout's number is 2⁷ = 128: a general platform has 40 isolated solutions (Raghavan
1993, Ronga & Vust 1995, Wampler 1996); the other paths end on the exceptional set ``e = 0``
(``|g|² = 0``), where the translation ``g ē / |e|²`` is infinite -- the paths "to infinity".

The homotopy (total degree, the "gamma trick"): ``H(x, s) = (1 − s) γ G(x) + s F(x)`` with
``Gₖ = xₖ² − x₀²`` (k = 1…7; its 128 roots ``x = (1, ±1, …, ±1) / a·(…)`` are the starts)
and a random complex ``γ``. For all but finitely many γ on the unit circle the paths are
smooth for s ∈ [0, 1) and every isolated root of F is the end of at least one path
(Morgan 1987; Sommese & Wampler 2005, thm. 8.4.1): *probability-one* completeness. Paths
are tracked together in complex arithmetic (numpy), by an Euler-Heun predictor and Newton
corrector with adaptive steps; for s ≥ 0.9 in the log-time ``σ = −log(1 − s)`` (the
endgame: paths to a singular endpoint stay smooth in σ) down to ``1 − s = 1e-12``. Each
endpoint is then refined by Newton on F: converged and nonsingular with ``|e|`` not small
is a finite solution, ``|e| → 0`` a path to infinity. ``complete`` (of
:class:`FKResult`): every path reached the end and was one or the other.

The real solutions are those whose scaled coordinates are real; each gives one platform
pose (``(e, g)`` and ``(−e, −g)`` are one point of P⁷).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from .classify import GenericRanks
    from .holds import Hold
    from .mechanism import Mechanism
    from .modes import ModesResult

#: Newton refinement of an endpoint: converged when the step is below this (relative) times
#: the Jacobian's condition number (the attainable accuracy).
REFINE_TOL = 1e-15
#: A finite solution: |e| / |x| above this at the endpoint (paths to infinity end near 0).
E_SMALL = 1e-6
#: A real solution: imaginary part below this relative to the coordinates.
IMAG_TOL = 1e-8
#: Where the tracker switches to log time, and how close to s = 1 it goes.
ENDGAME_S = 0.9
END_GAP = 1e-12
#: Endgame test of a path to infinity: it stopped (the Jacobian grows singular there) with
#: 1 − s below STALL_GAP, |e| / |x| below TO_INFINITY and at most a third of its value at
#: 1 − s = CHECK_GAP (|e| → 0 as the path nears s = 1: about (1 − s)^(1/2) on the
#: Dietmaier platform, 1e-4 at 1e-8).
CHECK_GAP = 1e-4
STALL_GAP = 1e-6
TO_INFINITY = 1e-2


def _lmat(q: np.ndarray) -> np.ndarray:
    """Left multiplication by the quaternion ``q = (w, x, y, z)``: ``_lmat(q) @ r = q r``."""
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def _rmat(q: np.ndarray) -> np.ndarray:
    """Right multiplication: ``_rmat(q) @ r = r q``."""
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


def quadrics(B: np.ndarray, P: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The seven symmetric 8×8 matrices ``Aₖ`` with ``xᵀAₖx = 0``: six legs, then Study's.

    Args:
        B: Base points, shape ``(6, 3)`` [m].
        P: Platform points in the platform frame, shape ``(6, 3)`` [m].
        lengths: Leg lengths, shape ``(6,)`` [m].
    """
    A = np.zeros((7, 8, 8))
    for i in range(6):
        b = np.concatenate([[0.0], B[i]])
        p = np.concatenate([[0.0], P[i]])
        M = _rmat(p) - _lmat(b)  # e ↦ e p − b e
        # |M e + g|² − l²|e|²
        A[i, :4, :4] = M.T @ M - lengths[i] ** 2 * np.eye(4)
        A[i, 4:, :4] = M
        A[i, :4, 4:] = M.T
        A[i, 4:, 4:] = np.eye(4)
    A[6, :4, 4:] = A[6, 4:, :4] = 0.5 * np.eye(4)
    return A


def pose_of(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation matrix and translation of a real point ``(e, g)`` (any nonzero scale)."""
    e, g = x[:4], x[4:]
    n2 = float(e @ e)
    w, a, b, c = e / math.sqrt(n2)
    R = np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
                  [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
                  [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)]])
    ebar = e * np.array([1.0, -1.0, -1.0, -1.0])
    t = (_lmat(g) @ ebar)[1:] / n2
    return R, t


def study_of(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(e, g)`` of a pose (the inverse of :func:`pose_of`, up to sign)."""
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    if w > 0.1:
        e = np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                      (R[1, 0] - R[0, 1]) / (4 * w)])
    else:  # near a half turn: from the largest diagonal entry
        k = int(np.argmax(np.diag(R)))
        i, j = (k + 1) % 3, (k + 2) % 3
        v = np.zeros(3)
        v[k] = math.sqrt(max(0.0, 1 + R[k, k] - R[i, i] - R[j, j])) / 2
        v[i] = (R[i, k] + R[k, i]) / (4 * v[k])
        v[j] = (R[j, k] + R[k, j]) / (4 * v[k])
        e = np.concatenate([[(R[j, i] - R[i, j]) / (4 * v[k])], v])
    g = _lmat(np.concatenate([[0.0], t])) @ e
    return np.concatenate([e, g])


@dataclass(frozen=True)
class FKResult:
    """Outcome of :func:`solve`.

    Attributes:
        poses: Real solutions ``(R, t)``: rotation (3×3) and translation of the platform.
        finite: Finite (nonsingular) complex solutions found, real ones included.
        at_infinity: Paths that ended on the exceptional set ``e = 0``.
        failed: Paths that did neither (tracker stalled, or a singular finite endpoint).
        paths: Paths tracked (128).
        complete: ``failed == 0``: every path converged to a nonsingular solution or went
            to infinity cleanly, so (with probability one) every isolated solution is among
            ``finite``.
        cpu: CPU seconds by stage: ``track`` (paths), ``refine`` (endpoints).
    """

    poses: tuple[tuple[np.ndarray, np.ndarray], ...]
    finite: int
    at_infinity: int
    failed: int
    paths: int
    complete: bool
    cpu: dict[str, float]


class _System:
    """H(x, s) = (1 − s) γ G(x) + s F(x) and the patch a·x = 1, evaluated for many x."""

    def __init__(self, A: np.ndarray, a: np.ndarray, gamma: complex) -> None:
        self.A = A.astype(complex)
        self.a = a
        self.gamma = gamma

    def F(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Target quadrics and their Jacobians, shapes ``(n, 7)``, ``(n, 7, 8)``."""
        AX = np.einsum("kij,nj->nki", self.A, X)
        return np.einsum("nki,ni->nk", AX, X), 2 * AX

    def G(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Start quadrics x_k² − x_0², k = 1..7."""
        n = len(X)
        g = X[:, 1:] ** 2 - X[:, :1] ** 2
        J = np.zeros((n, 7, 8), complex)
        idx = np.arange(7)
        J[:, idx, idx + 1] = 2 * X[:, 1:]
        J[:, :, 0] = -2 * X[:, :1]
        return g, J

    def H(self, X: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """H, ∂H/∂x and ∂H/∂s, shapes ``(n, 8)``, ``(n, 8, 8)``, ``(n, 8)``."""
        f, Jf = self.F(X)
        g, Jg = self.G(X)
        w = (1 - s)[:, None] * self.gamma
        h = np.empty((len(X), 8), complex)
        h[:, :7] = w * g + s[:, None] * f
        h[:, 7] = X @ self.a - 1
        J = np.empty((len(X), 8, 8), complex)
        J[:, :7] = w[:, :, None] * Jg + s[:, None, None] * Jf
        J[:, 7] = self.a
        ds = np.zeros((len(X), 8), complex)
        ds[:, :7] = f - self.gamma * g
        return h, J, ds

    def velocity(self, X: np.ndarray, s: np.ndarray) -> np.ndarray:
        """dx/ds along the path: −H_x⁻¹ H_s."""
        _, J, ds = self.H(X, s)
        return -_solve(J, ds)


def _solve(J: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched solve that leaves a singular row as a huge step (rejected by the tracker)."""
    try:
        return np.linalg.solve(J, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full(b.shape, 1e300, complex)
        for i in range(len(J)):
            try:
                out[i] = np.linalg.solve(J[i], b[i])
            except np.linalg.LinAlgError:
                pass
        return out


def _track(system: _System, X: np.ndarray, *, max_steps: int = 4000
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Track every start point from s = 0 to s = 1 − END_GAP.

    Time τ: s = τ for τ < ENDGAME_S, then s = 1 − (1 − ENDGAME_S) e^{−(τ − ENDGAME_S)}
    (log time), so that the end τ_end is finite. Returns the end points and which paths
    reached the end, the gap 1 − s where each path stopped, and each path's |e| / |x|
    when its gap first fell below :data:`CHECK_GAP` (NaN before), for the endgame's test of
    a path going to infinity.
    """
    tau_end = ENDGAME_S - math.log(END_GAP / (1 - ENDGAME_S))
    n = len(X)
    tau = np.zeros(n)
    h = np.full(n, 0.02)
    X = X.copy()
    done = np.zeros(n, bool)
    dead = np.zeros(n, bool)
    ok_run = np.zeros(n, int)
    ratio_check = np.full(n, np.nan)

    def s_of(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """s and ds/dτ."""
        late = t > ENDGAME_S
        gap = (1 - ENDGAME_S) * np.exp(-(t - ENDGAME_S))
        return np.where(late, 1 - gap, t), np.where(late, gap, 1.0)

    for _ in range(max_steps):
        act = np.nonzero(~done & ~dead)[0]
        if len(act) == 0:
            break
        x, t = X[act], tau[act]
        dt = np.minimum(h[act], tau_end - t)
        s0, d0 = s_of(t)
        k1 = system.velocity(x, s0) * d0[:, None]
        s1, d1 = s_of(t + dt)
        xp = x + dt[:, None] * k1
        k2 = system.velocity(xp, s1) * d1[:, None]
        xp = x + 0.5 * dt[:, None] * (k1 + k2)
        # Newton corrector at s1: three iterations, must contract
        good = np.isfinite(xp).all(axis=1)
        xc = np.where(good[:, None], xp, x)
        prev = np.full(len(act), np.inf)
        for _ in range(3):
            hv, J, _ = system.H(xc, s1)
            dx = _solve(J, hv)
            nd = np.linalg.norm(dx, axis=1) / np.maximum(1.0, np.linalg.norm(xc, axis=1))
            good &= np.isfinite(nd) & (nd < np.maximum(0.5 * prev, 1e-11))
            prev = np.where(np.isfinite(nd), nd, np.inf)
            xc = xc - np.where(good[:, None], dx, 0)
        good &= prev < 1e-8
        acc, rej = act[good], act[~good]
        X[acc] = xc[good]
        tau[acc] += dt[good]
        ok_run[acc] += 1
        grow = acc[ok_run[acc] >= 3]
        h[grow] = np.minimum(h[grow] * 2, 0.5)
        ok_run[grow] = 0
        h[rej] /= 2
        ok_run[rej] = 0
        done |= tau >= tau_end - 1e-15
        dead |= h < 1e-13
        first = acc[np.isnan(ratio_check[acc]) & (_gap(tau[acc]) <= CHECK_GAP)]
        ratio_check[first] = _e_ratio(X[first])
    return X, done, _gap(tau), ratio_check


def _gap(tau: np.ndarray) -> np.ndarray:
    """1 − s at tracker time τ."""
    return np.where(tau > ENDGAME_S, (1 - ENDGAME_S) * np.exp(-(tau - ENDGAME_S)), 1 - tau)


def _e_ratio(X: np.ndarray) -> np.ndarray:
    """|e| / |x| of each row: 0 on the exceptional set (pose at infinity)."""
    return np.linalg.norm(X[:, :4], axis=-1) / np.linalg.norm(X, axis=-1)


def _refine(A: np.ndarray, a: np.ndarray, x: np.ndarray, iters: int = 8
            ) -> tuple[np.ndarray, bool, float]:
    """Newton on F (quadrics and patch) from ``x``: the point, whether it converged
    quadratically, and the Jacobian's condition number there."""
    Ac = A.astype(complex)
    conv = False
    J = np.eye(8, dtype=complex)
    for _ in range(iters):
        AX = Ac @ x
        f = np.concatenate([AX @ x, [a @ x - 1]])
        J = np.vstack([2 * AX, a[None]])
        try:
            dx = np.linalg.solve(J, f)
        except np.linalg.LinAlgError:
            return x, False, math.inf
        x = x - dx
        cond = float(np.linalg.cond(J))
        if np.linalg.norm(dx) <= REFINE_TOL * max(cond, 100.0) * float(np.linalg.norm(x)):
            conv = True
            break
    return x, conv, float(np.linalg.cond(J))


def solve(B: np.ndarray, P: np.ndarray, lengths: np.ndarray, *, seed: int = 0) -> FKResult:
    """Every real platform pose with the six legs at ``lengths`` (see the module docstring).

    Args:
        B: Base points, shape ``(6, 3)`` [m], in the base frame.
        P: Platform points, shape ``(6, 3)`` [m], in the platform frame.
        lengths: Leg lengths, shape ``(6,)`` [m].
        seed: Seed of the random patch and γ (the same seed, the same paths).
    """
    import time

    B, P, lengths = (np.asarray(v, float) for v in (B, P, lengths))
    # nondimensional: lengths divided by a characteristic length (conditioning)
    scale = float(max(np.abs(B).max(), np.abs(P).max(), lengths.max()))
    Bs, Ps, ls = B / scale, P / scale, lengths / scale
    A = quadrics(Bs, Ps, ls)
    rng = np.random.default_rng(seed)
    a = rng.normal(size=8) + 1j * rng.normal(size=8)
    a /= np.linalg.norm(a)
    gamma = complex(np.exp(2j * math.pi * rng.uniform()))
    signs = np.array(np.meshgrid(*[[1.0, -1.0]] * 7, indexing="ij")).reshape(7, -1).T
    S = np.hstack([np.ones((len(signs), 1)), signs]).astype(complex)
    X0 = S / (S @ a)[:, None]
    c0 = time.process_time()
    Xe, done, gap, r_check = _track(_System(A, a, gamma), X0)
    c1 = time.process_time()
    finite: list[np.ndarray] = []
    at_inf = failed = 0
    ratio = _e_ratio(Xe)
    for x, ok, gp, r, rc in zip(Xe, done, gap, ratio, r_check, strict=True):
        if gp < STALL_GAP and r < TO_INFINITY and r < rc / 3:
            at_inf += 1  # on its way to e = 0: refining would only slide along that set
            continue
        xr, conv, cond = _refine(A, a, x)
        if ok and conv and cond < 1e10 and _e_ratio(xr[None])[0] > E_SMALL:
            finite.append(xr)
        else:
            failed += 1
    poses = []
    kept: list[np.ndarray] = []
    for x in finite:
        k = int(np.argmax(np.abs(x[:4])))
        y = x / x[k]
        if np.abs(y.imag).max() > IMAG_TOL * np.abs(y).max():
            continue
        y = y.real / np.linalg.norm(y.real[:4])
        if any(min(np.linalg.norm(y - z), np.linalg.norm(y + z)) < 1e-8 for z in kept):
            continue  # one solution reached by two paths (not expected: nonsingular)
        kept.append(y)
        R, t = pose_of(y)
        poses.append((R, t * scale))
    c2 = time.process_time()
    return FKResult(tuple(poses), len(finite), at_inf, failed, len(X0), failed == 0,
                    {"track": c1 - c0, "refine": c2 - c1})


# ---------------------------------------------------------------- the mechanism side

#: A leg recognised: its axis lines meet in one point to this (relative to L).
LINE_TOL = 1e-7
#: Pose-path steps converting a pose to a joint configuration: at most this far [rad, L].
PATH_STEP = 0.15


@dataclass(frozen=True)
class Platform:
    """A mechanism recognised as a six-leg distance-constraint platform.

    Attributes:
        legs: The actuated prismatic joints, one per leg.
        base: Each leg's base point (world frame) [m], shape ``(6, 3)``.
        platform: Each leg's platform point in the end-effector frame [m], shape ``(6, 3)``.
        sign: ±1 per leg; offset: per leg [m]: leg length = sign · q + offset.
        q0: The closed configuration the conversion of poses starts from.
    """

    legs: tuple[str, ...]
    base: np.ndarray
    platform: np.ndarray
    sign: np.ndarray
    offset: np.ndarray
    q0: np.ndarray

    def lengths(self, values: dict[str, float]) -> np.ndarray:
        """Leg lengths [m] for the prismatic joints at ``values``."""
        return np.array([s * values[n] + o for n, s, o in
                         zip(self.legs, self.sign, self.offset, strict=True)])


def _meet(o: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, float]:
    """The point nearest to the lines ``oᵢ + s aᵢ`` (unit ``aᵢ``) and its largest distance."""
    M = np.zeros((3, 3))
    v = np.zeros(3)
    for oi, ai in zip(o, a, strict=True):
        Pi = np.eye(3) - np.outer(ai, ai)
        M += Pi
        v += Pi @ oi
    if np.linalg.cond(M) > 1e8:
        return np.zeros(3), math.inf  # the lines are parallel: no point
    X = np.linalg.solve(M, v)
    d = [float(np.linalg.norm((np.eye(3) - np.outer(ai, ai)) @ (X - oi)))
         for oi, ai in zip(o, a, strict=True)]
    return X, max(d)


def recognise(mech: Mechanism, *, seed: int = 0, samples: int = 6) -> Platform | None:
    """The mechanism as a six-leg platform, or ``None`` when it is not one.

    It is one when it has an end effector, exactly six actuated joints, all prismatic, and
    for each of them, over closed configurations near the nominal pose: the joint's axis
    lines all pass through one point fixed in the world (the base point) and, seen from the
    end-effector frame, through one point fixed there (the platform point), and the
    distance between the two is an affine function ``±q + c`` of the joint's value (the leg
    length). No assumption about the joints in between: universal, spherical or chains of
    revolutes all pass the test when they keep those points fixed.
    """
    from .assembly import assemble, assemble_nominal

    if mech.ee_frame_id is None or len(mech.actuated) != 6:
        return None
    joints = [mech.joint(n) for n in mech.actuated]
    if any(j.kind != "prismatic" for j in joints):
        return None
    nom = assemble_nominal(mech)
    if not nom.is_closed():
        return None
    rng = np.random.default_rng(seed)
    Q = [nom.q]
    for _ in range(4 * samples):
        if len(Q) >= samples:
            break
        res = assemble(mech, mech.integrate(nom.q, 0.3 * rng.normal(size=mech.nv)
                                            / mech.v_scale))
        if res.is_closed():
            Q.append(res.q)
    if len(Q) < 4:
        return None
    model, data = mech.model, mech.model.createData()
    L = mech.length_scale
    o = np.zeros((6, len(Q), 3))
    ax = np.zeros((6, len(Q), 3))
    ee = []
    for s, q in enumerate(Q):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        ee.append(data.oMf[mech.ee_frame_id].copy())
        for k, j in enumerate(joints):
            o[k, s] = data.oMi[j.id].translation
            a = data.J[:3, j.idx_v]
            ax[k, s] = a / np.linalg.norm(a)
    base = np.zeros((6, 3))
    plat = np.zeros((6, 3))
    sign = np.zeros(6)
    offset = np.zeros(6)
    for k, j in enumerate(joints):
        A, dA = _meet(o[k], ax[k])
        oe = np.array([M.rotation.T @ (x - M.translation) for M, x in zip(ee, o[k], strict=True)])
        ae = np.array([M.rotation.T @ a for M, a in zip(ee, ax[k], strict=True)])
        Bp, dB = _meet(oe, ae)
        if max(dA, dB) > LINE_TOL * L:
            return None
        length = np.array([np.linalg.norm(M.translation + M.rotation @ Bp - A) for M in ee])
        qj = np.array([q[j.idx_q] for q in Q])
        fit = np.polyfit(qj, length, 1) if np.ptp(qj) > 1e-3 * L else None
        if fit is None or abs(abs(fit[0]) - 1) > 1e-6:
            return None
        sg = float(np.sign(fit[0]))
        off = float(np.mean(length - sg * qj))
        if np.abs(length - sg * qj - off).max() > LINE_TOL * L:
            return None
        base[k], plat[k], sign[k], offset[k] = A, Bp, sg, off
    return Platform(tuple(mech.actuated), base, plat, sign, offset, nom.q)


class _PoseEquations:
    """The end-effector frame at a target placement: log₆(M_target⁻¹ M(q)) = 0
    (translation rows divided by L), an :class:`closedchain.continuation.Equations`."""

    size = 6

    def __init__(self, mech: Mechanism, target: pin.SE3) -> None:
        self.mech, self.target = mech, target
        self.data = mech.model.createData()
        self.scale = np.array([1 / mech.length_scale] * 3 + [1.0] * 3)

    def residual(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        m = self.mech
        pin.forwardKinematics(m.model, self.data, q)
        M = pin.updateFramePlacement(m.model, self.data, m.ee_frame_id)
        return pin.log6(self.target.actInv(M)).vector * self.scale

    def evaluate(self, q: np.ndarray, data: pin.Data | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        m = self.mech
        pin.computeJointJacobians(m.model, self.data, q)
        M = pin.updateFramePlacement(m.model, self.data, m.ee_frame_id)
        err = self.target.actInv(M)
        J = pin.Jlog6(err) @ pin.getFrameJacobian(m.model, self.data, m.ee_frame_id,
                                                   pin.LOCAL)
        r = pin.log6(err).vector * self.scale
        return r, J * self.scale[:, None] / m.v_scale[None, :]


def configuration(mech: Mechanism, plat: Platform, R: np.ndarray, t: np.ndarray,
                  values: dict[str, float]) -> np.ndarray | None:
    """A closed joint configuration with the end effector at ``(R, t)`` and the legs at
    ``values``, or ``None``: the pose is reached from :attr:`Platform.q0` along the
    shortest path in SE(3) with the legs free (inverse kinematics, Newton at each step),
    then polished with the legs held."""
    from .assembly import assemble

    data = mech.model.createData()
    pin.forwardKinematics(mech.model, data, plat.q0)
    M0 = pin.updateFramePlacement(mech.model, data, mech.ee_frame_id).copy()
    target = pin.SE3(R, t)
    xi = pin.log6(M0.actInv(target)).vector
    size = max(float(np.linalg.norm(xi[:3])) / mech.length_scale,
               float(np.linalg.norm(xi[3:])))
    n = max(1, math.ceil(size / PATH_STEP))
    q = plat.q0
    lam, step = 0.0, 1.0 / n
    while lam < 1.0:
        nxt = min(1.0, lam + step)
        res = assemble(mech, q, max_iter=50,
                       extra=_PoseEquations(mech, M0 * pin.exp6(nxt * xi)))
        if res.is_closed(1e-10):
            q, lam = res.q, nxt
            step = min(step * 1.5, 1.0 / n)
        else:
            step /= 2
            if step < 1e-4:
                return None
    qv = mech.q_to_values(q)
    if any(abs(qv[k] - values[k]) > 1e-6 * mech.length_scale for k in plat.legs):
        return None  # reached the pose with a leg at another value (a sign flip)
    q = mech.q_from_values({k: values[k] for k in plat.legs}, "modes", require_all=False,
                           base=q)
    res = assemble(mech, q, hold=plat.legs, extra=_PoseEquations(mech, target))
    return res.q if res.is_closed(1e-10) else None


def modes(mech: Mechanism, holds: Sequence[Hold], generic: GenericRanks, *, seed: int = 0,
          limits: bool = True, tol: float, reference: np.ndarray | None = None
          ) -> ModesResult | None:
    """:func:`closedchain.modes.modes` by this homotopy, or ``None`` when the mechanism is
    not a six-leg platform (:func:`recognise`) or the holds are not its six legs."""
    from .assembly import assemble_nominal
    from .classify import classify_batch
    from .modes import ModesResult, distinct_outputs

    if {h.name for h in holds} != set(mech.actuated) or any(h.kind != "joint"
                                                             for h in holds):
        return None
    plat = recognise(mech, seed=seed)
    if plat is None:
        return None
    values = {h.name: h.value for h in holds}
    lengths = plat.lengths(values)
    if (lengths <= 0).any():
        return None
    fk = solve(plat.base, plat.platform, lengths, seed=seed)
    found: list[np.ndarray] = []
    converted = True
    for R, t in fk.poses:
        q = configuration(mech, plat, R, t, values)
        if q is None:
            converted = False
            continue
        if limits and not mech.in_limits(q):
            continue
        found.append(q)
    Qm = np.array(found) if found else np.zeros((0, mech.nq))
    records = tuple(classify_batch(mech, Qm, generic, tol=tol)) if found else ()
    nearest = None
    if found:
        ref = reference if reference is not None else assemble_nominal(mech).q
        nearest = int(np.argmin(mech.distances(ref, Qm)))
    method = (f"gough-stewart-homotopy: {fk.paths} paths, {fk.finite} finite solutions, "
              f"{fk.at_infinity} to infinity, {fk.failed} failed; {len(fk.poses)} real "
              "platform poses, one joint configuration each")
    return ModesResult(mech.name, tuple(holds), "none", records, Qm,
                       fk.complete and converted, method, nearest, 0,
                       distinct_outputs(mech, Qm), mech.stamp)
