"""Independent geometry of the shipped planar linkages (no closedchain code).

Configurations are built from joint *positions* chosen by construction (links collinear,
elbows coincident, ...) and converted to joint angles with atan2, for both five-bar cut
formulations. Used by the tests as analytic truth.
"""

from __future__ import annotations

import math

import numpy as np

# The shipped five-bar: A=(0,0) [j1], E=(1.25,0) [j5]; |AB|=0.75, |BP|=|PD|=1, |DE|=1.5.
L1, L2, L3, L4, BASE = 0.75, 1.0, 1.0, 1.5, 1.25
A = np.array([0.0, 0.0])
E = np.array([BASE, 0.0])


def ang(v: np.ndarray) -> float:
    return math.atan2(v[1], v[0])


def wrap(x: float) -> float:
    return (x + math.pi) % (2 * math.pi) - math.pi


def circle_intersections(c1, r1, c2, r2):
    """Both intersection points of two circles (raises if none)."""
    c1, c2 = np.asarray(c1, float), np.asarray(c2, float)
    d = np.linalg.norm(c2 - c1)
    a = (r1**2 - r2**2 + d**2) / (2 * d)
    h2 = r1**2 - a**2
    if h2 < -1e-12:
        raise ValueError("circles do not intersect")
    h = math.sqrt(max(h2, 0.0))
    u = (c2 - c1) / d
    p = c1 + a * u
    n = np.array([-u[1], u[0]])
    return p + h * n, p - h * n


def five_bar_point_q(B, P, D) -> dict[str, float]:
    """Joint angles of the point-cut five-bar (joints j1, j2, j5, j4) from positions."""
    B, P, D = map(np.asarray, (B, P, D))
    return {
        "j1": wrap(ang(B - A)),
        "j2": wrap(ang(P - B) - ang(B - A)),
        "j5": wrap(ang(D - E)),
        "j4": wrap(ang(P - D) - ang(D - E)),
    }


def five_bar_weld_q(B, P, D) -> dict[str, float]:
    """Joint angles of the weld-cut five-bar (serial chain j1..j5 back to the ground)."""
    B, P, D = map(np.asarray, (B, P, D))
    return {
        "j1": wrap(ang(B - A)),
        "j2": wrap(ang(P - B) - ang(B - A)),
        "j3": wrap(ang(D - P) - ang(P - B)),
        "j4": wrap(ang(E - D) - ang(D - P)),
        "j5": wrap(ang(A - E) - ang(E - D)),
    }


def check_five_bar(B, P, D, tol=1e-12) -> None:
    """Assert the positions satisfy the link lengths (guards the test data itself)."""
    B, P, D = map(np.asarray, (B, P, D))
    for x, y, length in ((A, B, L1), (B, P, L2), (P, D, L3), (D, E, L4)):
        assert abs(np.linalg.norm(y - x) - length) < tol


def _solve_folded_stretched() -> float:
    """Angle a of the left crank with the left leg folded and the inner links stretched:
    D = (L1 - L2 - L3)(cos a, sin a) must lie on the right leg's circle |D - E| = L4."""
    rho = L1 - L2 - L3
    # |rho u - E|^2 = L4^2  ->  rho^2 - 2 rho BASE cos a + BASE^2 = L4^2
    c = (rho**2 + BASE**2 - L4**2) / (2 * rho * BASE)
    return math.acos(c)


def five_bar_cases() -> dict[str, tuple]:
    """Named configurations (B, P, D) with their expected classification
    (types, actuator_singularity, gosselin_angeles)."""
    cases: dict[str, tuple] = {}
    # inner links collinear (B, P, D aligned, P between): nondegenerate actuator singularity
    B = L1 * np.array([math.cos(2.0), math.sin(2.0)])
    D = circle_intersections(E, L4, B, L2 + L3)[0]
    P = B + L2 * (D - B) / np.linalg.norm(D - B)
    cases["inner_collinear"] = ((B, P, D), ("actuator",), "nondegenerate", "II")
    # elbows coincident (B = D, equal inner links): degenerate actuator singularity
    B = circle_intersections(A, L1, E, L4)[0]
    P = B + L2 * np.array([math.cos(1.0), math.sin(1.0)])
    cases["elbows_coincident"] = ((B, P, B.copy()), ("actuator",), "degenerate", "II")
    # left leg stretched (A, B, P aligned): end-effector singularity
    a = 1.2
    P = (L1 + L2) * np.array([math.cos(a), math.sin(a)])
    B = L1 * np.array([math.cos(a), math.sin(a)])
    D = circle_intersections(E, L4, P, L3)[1]
    cases["left_leg_stretched"] = ((B, P, D), ("end_effector",), None, "I")
    # right leg folded (P between... D folded back over E-D): end-effector singularity
    b = 2.2
    D = E + L4 * np.array([math.cos(b), math.sin(b)])
    P = D - L3 * np.array([math.cos(b), math.sin(b)])
    B = circle_intersections(A, L1, P, L2)[0]
    cases["right_leg_folded"] = ((B, P, D), ("end_effector",), None, "I")
    # both at once: left leg folded (P between A and B's mirror) and inner links stretched
    a = _solve_folded_stretched()
    u = np.array([math.cos(a), math.sin(a)])
    B, P, D = L1 * u, (L1 - L2) * u, (L1 - L2 - L3) * u
    cases["folded_and_inner_stretched"] = ((B, P, D), ("actuator", "end_effector"),
                                           "nondegenerate", "III")
    # both at once, degenerate: elbows coincident and the left leg stretched
    B = circle_intersections(A, L1, E, L4)[0]
    P = B + L2 * B / np.linalg.norm(B)
    cases["coincident_and_stretched"] = ((B, P, B.copy()), ("actuator", "end_effector"),
                                         "degenerate", "III")
    # all joints collinear on the x axis: configuration-space singularity
    B, P, D = np.array([L1, 0.0]), np.array([L1 + L2, 0.0]), np.array([L1 + L2 + L3, 0.0])
    cases["all_collinear"] = ((B, P, D), ("configuration_space", "actuator", "end_effector"),
                              None, None)
    # a regular configuration
    B = L1 * np.array([math.cos(2.0), math.sin(2.0)])
    P = circle_intersections(B, L2, E, L3 + L4 - 0.4)[0]
    D = circle_intersections(E, L4, P, L3)[0]
    cases["regular"] = ((B, P, D), (), None, None)
    for (b, p, d), *_ in cases.values():
        check_five_bar(b, p, d)
    return cases


# ---------------------------------------------------------------- four-bar
def four_bar_phi(theta: float, g: float, a: float, b: float, c: float) -> tuple[float, float]:
    """Both rocker angles φ for crank angle θ (lecture, Exercise 2.25):
    α cos φ + β sin φ = γ with α = 2gc − 2ac cos θ, β = −2ac sin θ,
    γ = b² − a² − g² − c² + 2ag cos θ;  φ = atan2(β, α) ± acos(γ / √(α² + β²))."""
    alpha = 2 * g * c - 2 * a * c * math.cos(theta)
    beta = -2 * a * c * math.sin(theta)
    gamma = b**2 - a**2 - g**2 - c**2 + 2 * a * g * math.cos(theta)
    base = math.atan2(beta, alpha)
    d = math.acos(max(-1.0, min(1.0, gamma / math.hypot(alpha, beta))))
    return wrap(base + d), wrap(base - d)


def four_bar_q(theta: float, phi: float, g: float, a: float) -> dict[str, float]:
    """Joint values (j1 crank, j2 coupler relative to crank, j3 rocker) from θ, φ."""
    B = np.array([a * math.cos(theta), a * math.sin(theta)])
    return {"j1": wrap(theta), "j2": wrap(ang(_rocker_tip(phi, g, a) - B) - theta), "j3": wrap(phi)}


_FOUR_BAR_C = {}


def _rocker_tip(phi: float, g: float, a: float) -> np.ndarray:
    c = _FOUR_BAR_C[(g, a)]
    return np.array([g + c * math.cos(phi), c * math.sin(phi)])


CRANK_ROCKER = {"g": 1.0, "a": 0.4, "b": 1.0, "c": 0.8}
PARALLELOGRAM = {"g": 1.0, "a": 0.5, "b": 1.0, "c": 0.5}
for _d in (CRANK_ROCKER, PARALLELOGRAM):
    _FOUR_BAR_C[(_d["g"], _d["a"])] = _d["c"]


def four_bar_crank_coupler_aligned(g, a, b, c, stretched: bool) -> tuple[float, float]:
    """(θ, φ) with crank and coupler collinear: |C| = a + b (stretched) or |b − a| (folded).
    There the rocker angle is extremal: an end-effector singularity for the rocker output."""
    r = a + b if stretched else abs(b - a)
    C = circle_intersections((0.0, 0.0), r, (g, 0.0), c)[0]
    # stretched: B on the ray to C; folded: B on the opposite ray when b > a
    theta = ang(C) if (stretched or b < a) else ang(-C)
    return wrap(theta), wrap(ang(C - np.array([g, 0.0])))


# ---------------------------------------------------------------- slider-crank
SLIDER = {"r": 0.5, "l": 1.2, "e": 0.2}


def slider_dead_centres() -> list[dict[str, float]]:
    """Crank and rod collinear (slider at its extreme positions): x = √((l ± r)² − e²)."""
    r, rod, e = SLIDER["r"], SLIDER["l"], SLIDER["e"]
    out = []
    for ext in (rod + r, rod - r):
        x = math.sqrt(ext**2 - e**2)
        C = np.array([x, e])
        u = C / np.linalg.norm(C)
        theta = ang(u) if ext == rod + r else ang(-u)
        Bp = r * np.array([math.cos(theta), math.sin(theta)])
        out.append({"j1": theta, "j2": wrap(ang(C - Bp) - theta), "slider": x})
    return out


def write_pose_files() -> None:
    """Write models/five_bar/poses/<case>.json (joint values of the point-cut five-bar at
    each analytic case) for the README's tour. ``python tests/geometry.py`` refreshes them;
    a test checks they are current."""
    import json
    from pathlib import Path

    out = Path(__file__).resolve().parent.parent / "models" / "five_bar" / "poses"
    out.mkdir(exist_ok=True)
    for name, text in pose_files().items():
        (out / f"{name}.json").write_text(text)
    print(f"wrote {len(pose_files())} poses to {out}")
    del json


def pose_files() -> dict[str, str]:
    import json

    return {name: json.dumps(five_bar_point_q(*pos), indent=1) + "\n"
            for name, (pos, *_rest) in five_bar_cases().items()}


if __name__ == "__main__":
    write_pose_files()


# ---------------------------------------------------------------- five-bar loci (for scan)
def five_bar_positions(q: dict[str, float]):
    """Joint positions (B, P, D) of the point-cut five-bar from its joint values."""
    u = lambda a: np.array([math.cos(a), math.sin(a)])  # noqa: E731
    B = L1 * u(q["j1"])
    P = B + L2 * u(q["j1"] + q["j2"])
    D = E + L4 * u(q["j5"])
    return B, P, D


def five_bar_conditions(q: dict[str, float]) -> dict[str, float]:
    """How far q is from each analytic singular condition (0 on the locus)."""
    B, P, D = five_bar_positions(q)
    def cross(a, b):
        return float(a[0] * b[1] - a[1] * b[0])
    return {
        "inner_collinear": abs(cross(P - B, D - P)),           # actuator
        "left_leg": abs(math.sin(q["j2"])),                    # end effector
        "right_leg": abs(math.sin(q["j4"])),                   # end effector
        "all_collinear": max(abs(B[1]), abs(P[1]), abs(D[1])),  # configuration space
        "elbows": float(np.linalg.norm(B - D)),                # degenerate actuator
    }


def five_bar_loci(n: int = 24) -> dict[str, list[dict[str, float]]]:
    """Analytic singular loci of the shipped five-bar, each sampled at up to n points
    per connected piece (joint values of the point-cut form)."""
    u = lambda a: np.array([math.cos(a), math.sin(a)])  # noqa: E731
    loci: dict[str, list] = {"inner_stretched": [], "elbows_coincident": [],
                             "left_stretched": [], "left_folded": [],
                             "right_stretched": [], "right_folded": []}
    for a in np.linspace(-math.pi, math.pi, 4 * n, endpoint=False):
        B = L1 * u(a)
        try:  # inner links stretched: |B - D| = L2 + L3
            for D in circle_intersections(E, L4, B, L2 + L3):
                P = B + L2 * (D - B) / np.linalg.norm(D - B)
                loci["inner_stretched"].append(five_bar_point_q(B, P, D))
        except ValueError:
            pass
        for name, r in (("left_stretched", L1 + L2), ("left_folded", L1 - L2)):
            P = r * u(a)
            Bl = L1 * u(a)
            try:
                for D in circle_intersections(E, L4, P, L3):
                    loci[name].append(five_bar_point_q(Bl, P, D))
            except ValueError:
                pass
        for name, r in (("right_stretched", L4 + L3), ("right_folded", L4 - L3)):
            D = E + L4 * u(a)
            P = E + r * u(a)
            try:
                for Bx in circle_intersections(G_A, L1, P, L2):
                    loci[name].append(five_bar_point_q(Bx, P, D))
            except ValueError:
                pass
    for Bc in circle_intersections(A, L1, E, L4):
        for phi in np.linspace(-math.pi, math.pi, n, endpoint=False):
            loci["elbows_coincident"].append(five_bar_point_q(Bc, Bc + L2 * u(phi), Bc.copy()))
    return loci


G_A = A


# ---------------------------------------------------------------- planar 3-RRR
RRR = {"rb": 1.0, "rp": 0.3, "l1": 0.6, "l2": 0.6}


def three_rrr_points(center, phi):
    """Base joints A_i and platform joints C_i for a platform pose (center, angle phi)."""
    c = np.asarray(center, float)
    A = [RRR["rb"] * np.array([math.cos(math.radians(90 + 120 * i)),
                               math.sin(math.radians(90 + 120 * i))]) for i in range(3)]
    C = [c + RRR["rp"] * np.array([math.cos(math.radians(90 + 120 * i) + phi),
                                   math.sin(math.radians(90 + 120 * i) + phi)]) for i in range(3)]
    return A, C


def three_rrr_q(center, phi, B) -> dict[str, float]:
    """Joint values from the platform pose and the three elbows B_i."""
    A, C = three_rrr_points(center, phi)
    q = {}
    for i in range(3):
        k = i + 1
        a = ang(B[i] - A[i])
        q[f"a{k}"] = wrap(a)
        q[f"b{k}"] = wrap(ang(C[i] - B[i]) - a)
    q["c1"] = wrap(phi - ang(C[0] - B[0]))
    return q


def three_rrr_elbows(center, phi, sides=(0, 0, 0)):
    """Elbows by circle intersection (|A B| = l1, |B C| = l2); ``sides`` picks the branch."""
    A, C = three_rrr_points(center, phi)
    return [circle_intersections(A[i], RRR["l1"], C[i], RRR["l2"])[sides[i]] for i in range(3)]


# ---------------------------------------------------------------- Gough-Stewart (6-UPS)
def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def stewart_q(B, P, conn, R, t) -> dict[str, float]:
    """Joint values of the 6-UPS for a platform pose (R, t): leg directions give the universal
    joint angles (Rx(α) Ry(β) e_z = d/|d|), lengths the prismatic joints, and leg 1's
    spherical joint the platform orientation relative to that leg (Rx Ry Rz)."""
    q = {}
    for i in range(6):
        d = t + R @ np.asarray(P[conn[i]]) - np.asarray(B[i])
        n = d / np.linalg.norm(d)
        beta = math.asin(n[0])
        alpha = math.atan2(-n[1], n[2])
        q[f"u{i + 1}x"], q[f"u{i + 1}y"], q[f"p{i + 1}"] = alpha, beta, float(np.linalg.norm(d))
        if i == 0:
            M = (_rx(alpha) @ _ry(beta)).T @ R
            b = math.asin(max(-1.0, min(1.0, M[0, 2])))
            q["s1x"] = math.atan2(-M[1, 2], M[2, 2])
            q["s1y"] = b
            q["s1z"] = math.atan2(-M[0, 1], M[0, 0])
    return q


def stewart_line_det(B, P, conn, R, t) -> float:
    """det of the 6 legs' Plücker lines (s, (p − t) × s): zero at a parallel singularity."""
    J = []
    for i in range(6):
        p = t + R @ np.asarray(P[conn[i]])
        s = p - np.asarray(B[i])
        s = s / np.linalg.norm(s)
        J.append(np.concatenate([s, np.cross(p - t, s)]))
    return float(np.linalg.det(np.array(J)))


# ---------------------------------------------------------------- Delta robot
DELTA = {"rb": 0.2, "rp": 0.05, "upper": 0.2, "fore": 0.45, "width": 0.05}


def delta_forearms(P, elbows: tuple[int, int, int], per_arm: bool = False
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The level platform's arms at positions ``P`` (..., 3) in a working mode: each arm's
    angle θ_i from |p + rp r̂_i − E(θ_i)| = fore, E(θ) = B + upper (cos θ r̂ − sin θ ẑ)
    (``elbows``: each arm's root, 0 or 1), the forearm vectors p + rp r̂_i − E(θ_i)
    (..., 3, 3) and each point's largest |K/R| over the arms (> 1: an arm cannot reach p;
    there the angle is the nearest; = 1: the arm is stretched or folded, its two roots
    one). ``per_arm``: each arm's |K/R|, (..., 3), instead of the largest."""
    d = DELTA
    P = np.asarray(P, float)
    th, s, reach = [], [], []
    for i in range(3):
        phi = math.radians(120 * i)
        r = np.array([math.cos(phi), math.sin(phi), 0.0])
        D = P + (d["rp"] - d["rb"]) * r
        dr, dz = D @ r, D[..., 2]
        K = (np.einsum("...k,...k->...", D, D) + d["upper"] ** 2 - d["fore"] ** 2) \
            / (2 * d["upper"])
        # dr cos θ − dz sin θ = K  ->  R cos(θ + δ) = K
        R = np.hypot(dr, dz)
        reach.append(np.abs(K / R))
        t = -np.arctan2(dz, dr) + (1 if elbows[i] == 0 else -1) * np.arccos(
            np.clip(K / R, -1.0, 1.0))
        ex = np.cos(t)[..., None] * r - np.sin(t)[..., None] * np.array([0.0, 0.0, 1.0])
        th.append(t)
        s.append(D - d["upper"] * ex)
    reach_all = np.stack(reach, axis=-1)
    return (np.stack(th, axis=-1), np.stack(s, axis=-2),
            reach_all if per_arm else reach_all.max(axis=-1))


def delta_q(p, elbow: int | tuple[int, int, int] = 0,
            theta1: float | None = None) -> dict[str, float]:
    """Joint values of the Delta for a platform position p (platform level): each arm's angle
    from |p + rp r̂ − E(θ)| = fore, E(θ) = B + upper (cos θ r̂ − sin θ ẑ); the rods' universal
    joints from the rod direction in the upper arm's frame; the spherical joint so that the
    platform stays level. ``elbow``: each arm's root of that equation (0 or 1; one for all,
    or per arm: the eight working modes). ``theta1`` forces arm 1's angle (for a chosen p).
    Where an arm cannot reach p, its angle is the nearest (the loop does not close)."""
    d = DELTA
    p = np.asarray(p, float)
    elbows = (elbow,) * 3 if isinstance(elbow, int) else tuple(elbow)
    angles, forearms, _ = delta_forearms(p, elbows)
    q = {}
    Rrod1 = None
    for i in range(3):
        phi = math.radians(120 * i)
        r = np.array([math.cos(phi), math.sin(phi), 0.0])
        t = np.array([-math.sin(phi), math.cos(phi), 0.0])
        z = np.array([0.0, 0.0, 1.0])
        th, v = float(angles[i]), forearms[i]
        if i == 0 and theta1 is not None:
            th = theta1
            v = p + (d["rp"] - d["rb"]) * r - d["upper"] * (math.cos(th) * r - math.sin(th) * z)
        q[f"a{i + 1}"] = wrap(th)
        ex = math.cos(th) * r - math.sin(th) * z
        ez = math.sin(th) * r + math.cos(th) * z
        vl = np.array([v @ ex, v @ t, v @ ez]) / np.linalg.norm(v)
        g2 = math.asin(max(-1.0, min(1.0, vl[1])))
        g1 = math.atan2(-vl[2], vl[0])
        for tag in ("p", "m"):
            q[f"r{i + 1}{tag}1"], q[f"r{i + 1}{tag}2"] = g1, g2
        if i == 0:
            Rarm = _rz(phi) @ _ry(th)
            Rrod1 = Rarm @ _ry(g1) @ _rz(g2)
    M = Rrod1.T  # platform level: R_rod · Ry(a) Rx(b) Rz(c) = I
    q["s1y"] = math.atan2(M[0, 2], M[2, 2])
    q["s1x"] = math.asin(max(-1.0, min(1.0, -M[1, 2])))
    q["s1z"] = math.atan2(M[1, 0], M[1, 1])
    return q


def delta_elbow_ends(A: np.ndarray) -> np.ndarray:
    """The six rods' elbow ends (n, 6, 3) for arm angles ``A`` (n, 3) [rad], rods as
    :func:`delta_rods`: B_i + Rz(φ_i)·Ry(a_i)·(upper, ±width/2, 0)."""
    d = DELTA
    A = np.asarray(A, float)
    E = np.zeros((len(A), 6, 3))
    for i in range(3):
        phi = math.radians(120 * i)
        b = d["rb"] * np.array([math.cos(phi), math.sin(phi), 0.0])
        for j, sgn in enumerate((1, -1)):
            e = np.array([d["upper"], sgn * d["width"] / 2, 0.0])
            E[:, 2 * i + j] = b + np.array([_rz(phi) @ _ry(a) @ e for a in A[:, i]]).reshape(-1, 3)
    return E


def delta_rods(C: np.ndarray, names) -> tuple[np.ndarray, np.ndarray]:
    """The Delta's six rods from joint values: their elbow ends and their tips, shapes
    (n, 6, 3), rods in the order (1+, 1−, 2+, 2−, 3+, 3−). Arm i's frame is Rz(φ_i)·Ry(a_i)
    at B_i = rb·r̂_i; its rods start at (upper, ±width/2, 0) in it and point along
    Ry(g1)·Rz(g2)·x̂, ``fore`` long (the URDF of scripts/make_models.py, here in numpy
    rotations, not Pinocchio's). ``C``: rows of joint values [rad] in the order ``names``."""
    d = DELTA
    col = {n: np.asarray(C)[:, i] for i, n in enumerate(names)}
    E = delta_elbow_ends(np.column_stack([col[f"a{i}"] for i in (1, 2, 3)]))
    T = np.zeros_like(E)
    for i in range(3):
        phi = math.radians(120 * i)
        for j, tag in enumerate(("p", "m")):
            for k in range(len(E)):
                u = _rz(phi) @ _ry(col[f"a{i + 1}"][k]) @ _ry(col[f"r{i + 1}{tag}1"][k]) \
                    @ _rz(col[f"r{i + 1}{tag}2"][k]) @ np.array([1.0, 0.0, 0.0])
                T[k, 2 * i + j] = E[k, 2 * i + j] + d["fore"] * u
    return E, T


def delta_platform_offsets() -> np.ndarray:
    """The rods' attachment points in the platform frame, (6, 3), rods as
    :func:`delta_rods`: rp·r̂_i ± (width/2)·t̂_i."""
    d = DELTA
    out = []
    for i in range(3):
        phi = math.radians(120 * i)
        r = np.array([math.cos(phi), math.sin(phi), 0.0])
        t = np.array([-math.sin(phi), math.cos(phi), 0.0])
        out += [d["rp"] * r + d["width"] / 2 * t, d["rp"] * r - d["width"] / 2 * t]
    return np.array(out)


def delta_platform(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Platform centres (n, 3) and rotations (n, 3, 3) from the rod tips (n, 6, 3): the
    rigid motion taking the attachment points onto the tips (Kabsch)."""
    P = delta_platform_offsets()
    pc = P.mean(axis=0)
    c = T.mean(axis=1)
    M = np.einsum("kja,jb->kab", T - c[:, None], P - pc)
    U, _, Vt = np.linalg.svd(M)
    D = np.ones((len(T), 3))
    D[:, 2] = np.sign(np.linalg.det(U @ Vt))
    R = U @ (D[:, :, None] * Vt)
    return c - np.einsum("kab,b->ka", R, pc), R


def delta_line_det(E: np.ndarray, T: np.ndarray) -> np.ndarray:
    """det[u_j, T_j × u_j] over the six rods (u_j unit rod directions): zero where the rods'
    lines are linearly dependent, i.e. where the platform, the arms locked, can move (each
    rod a distance constraint between its ends: Type II, the actuator singularities)."""
    u = T - E
    u = u / np.linalg.norm(u, axis=2, keepdims=True)
    return np.linalg.det(np.concatenate([u, np.cross(T, u)], axis=2))


def segments_distance(p: np.ndarray, P: np.ndarray) -> float:
    """Distance from point p to the polyline through the rows of P."""
    a, b = P[:-1], P[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab),
                                                                1e-300), 0, 1)
    return float(np.linalg.norm(a + t[:, None] * ab - p, axis=1).min())


def first_crossing(barriers, centre, theta: float, smax: float, ds: float = 2e-3) -> float:
    """The first distance s in (0, smax] at which an entry of ``barriers(x, y)`` (a vector
    function, each entry of one sign on the centre's side) changes sign along the ray
    centre + s (cos θ, sin θ): each root by Brent's method; ``inf`` if none."""
    from scipy.optimize import brentq

    u = np.array([math.cos(theta), math.sin(theta)])
    centre = np.asarray(centre, float)
    prev = np.asarray(barriers(*centre), float)
    s0, s = 0.0, ds
    while s <= smax + 1e-12:
        cur = np.asarray(barriers(*(centre + s * u)), float)
        changed = np.flatnonzero(np.sign(cur) != np.sign(prev))
        if len(changed):
            return min(brentq(lambda t, k=k: float(barriers(*(centre + t * u))[k]), s0, s,
                              xtol=1e-13) for k in changed.tolist())
        prev, s0, s = cur, s, s + ds
    return math.inf


def free_disk(barriers, centre, smax: float, n: int = 72, ds: float = 2e-3) -> float:
    """The radius of the largest disk about ``centre`` that no barrier crosses (as seen along
    rays): the least :func:`first_crossing` over n rays, refined by a bounded scalar
    minimisation in θ around the least."""
    from scipy.optimize import minimize_scalar

    th = 2 * math.pi * np.arange(n) / n
    s = [first_crossing(barriers, centre, t, smax, ds) for t in th]
    k = int(np.argmin(s))
    res = minimize_scalar(lambda t: first_crossing(barriers, centre, t, smax, ds),
                          bounds=(th[k] - 2 * math.pi / n, th[k] + 2 * math.pi / n),
                          method="bounded", options={"xatol": 1e-9})
    return min(float(s[k]), float(res.fun))


def delta_mode_barriers(z: float, elbows: tuple[int, int, int] = (0, 0, 0),
                        limit: float = math.pi / 3):
    """The level Delta's barriers in a working mode at height z, as functions of (x, y): the
    two factors of its rod-line determinant, det[s_i] and det[t_i × s_i] (unit forearms
    s_i; actuator singularities), 1 − reach (the rim: an arm stretched or folded) and the
    margin of the universal and ball joints' bends to their limits (±π/3 in
    scripts/make_models.py)."""
    phi = np.radians([0, 120, 240])
    t_hat = np.column_stack([-np.sin(phi), np.cos(phi), np.zeros(3)])

    def barriers(x: float, y: float) -> np.ndarray:
        _, S, reach = delta_forearms(np.array([x, y, z]), elbows)
        S = S / np.linalg.norm(S, axis=-1, keepdims=True)
        v = delta_q([x, y, z], elbows)
        bend = max(max(abs(v[j]) for j in v if j[0] == "r" and j.endswith("2")), abs(v["s1x"]))
        return np.array([np.linalg.det(S), np.linalg.det(np.cross(t_hat, S)),
                         1.0 - float(reach), limit - bend])
    return barriers


def solo_leg_sides(mech, Q: np.ndarray, leg: str) -> tuple[np.ndarray, np.ndarray]:
    """Per row of ``Q``: a Solo-12 leg's hip abduction side (cos HAA > 0: the leg below the
    hip, else turned over it) and knee sign (sin KFE > 0) -- which of its four
    inverse-kinematics solutions the leg is in."""
    return (np.cos(Q[:, mech.joint(f"{leg}_HAA").idx_q]) > 0,
            np.sin(Q[:, mech.joint(f"{leg}_KFE").idx_q]) > 0)
