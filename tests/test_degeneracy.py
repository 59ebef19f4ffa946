"""The locked-motion test (closedchain.degeneracy) where its second-order condition passes
but the locked mechanism does not move: the decisive third step."""

from __future__ import annotations

import math

import numpy as np
from conftest import MODELS
from geometry import RRR, three_rrr_points
from scipy.optimize import minimize

import closedchain as cc
from closedchain import linalg
from closedchain.constraints import kinematics_batch
from closedchain.degeneracy import locked_motion_test
from closedchain.holds import HoldEquations, parse_holds
from closedchain.scan.detect import refine_batch


def _locked_parts(mech: cc.Mechanism, P: np.ndarray, q: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, float]:
    """At ``q``: the locked Jacobian [Pᵀ H; S_a]'s kernel vector v and left null vector u
    (nondimensional), and the second-order obstruction uᵀ F''[v, v], F'' by central
    differences of the loops' residual (the actuated rows are linear: none)."""
    def residual(x: np.ndarray) -> np.ndarray:
        return P.T @ kinematics_batch(mech, x[None], scaled=True).residual[0]

    H = kinematics_batch(mech, q[None], scaled=True).H[0]
    K = np.vstack([P.T @ H, linalg.selection(mech.actuated_v, mech.nv)])
    U, _, Vt = np.linalg.svd(K)
    u, v = U[:, -1], Vt[-1]
    eps, step = 1e-4, Vt[-1] / mech.v_scale
    d2 = (residual(mech.integrate(q, eps * step)) + residual(mech.integrate(q, -eps * step))
          - 2 * residual(q)) / eps**2
    return v, u, float(u @ np.concatenate([d2, np.zeros(len(mech.actuated_v))]))


def test_a_second_order_locked_motion_that_stops_is_not_degenerate():
    """Along the 3-RRR's actuator-singular curve at yaw = 0 the second-order obstruction of
    the locked motion changes sign; where it vanishes, the first-order locked motion passes
    the second-order test, yet the locked mechanism -- the platform on three rods from fixed
    elbows -- has no finite motion there: third-order contact, the paper's x⁴ + y⁴ case in
    one variable. Checked apart from the code: the rods' residual, minimised over platform
    poses a distance δ away, is far from zero (the elbows fixed, the platform free)."""
    mech = cc.load(MODELS / "three_rrr" / "three_rrr.toml")
    generic = cc.generic_ranks(mech)
    r = cc.scan(mech, generic, hold={"yaw": 0.0}, resolution=24)
    P = r.row_space
    eqs = HoldEquations(mech, parse_holds(["yaw=0.0"], mech))
    branch = next(b for b in r.singular_branches if "actuator" in b.types)
    parts = [_locked_parts(mech, P, q) for q in branch.q]
    signs, ref = [], parts[0][1]
    for _, u, o in parts:  # the left null vector's sign carried along the curve
        signs.append(np.sign(o) * np.sign(u @ ref))
        ref = u * np.sign(u @ ref)
    i = int(np.flatnonzero(np.diff(signs))[0])
    qa, qb, ua = branch.q[i], branch.q[i + 1], parts[i][1]
    lo, hi = 0.0, 1.0
    for _ in range(40):  # bisection along the chord, refined back onto the singular set
        t = 0.5 * (lo + hi)
        qt = mech.integrate(qa, t * mech.difference(qa, qb))
        q = refine_batch(mech, generic, "actuator", qt[None], P, eqs)[0]
        assert q is not None
        v, u, o = _locked_parts(mech, P, q)
        if np.sign(o) * np.sign(u @ ua) == signs[i]:
            lo = t
        else:
            hi = t
    assert abs(o) < 1e-6
    test = locked_motion_test(mech, q, v[:, None])
    assert test.kernel_dimension == 1 and test.second_order
    assert not test.degenerate and test.traced < 0.05

    # the locked mechanism from the geometry: elbows B_i fixed, the platform's three joints
    # C_i each a rod length l2 from its elbow
    val = dict(zip(mech.joint_names, mech.coordinates(q[None])[0], strict=True))
    A, _ = three_rrr_points((0.0, 0.0), 0.0)
    l1, l2, rp = RRR["l1"], RRR["l2"], RRR["rp"]

    def u2(x: float) -> np.ndarray:
        return np.array([math.cos(x), math.sin(x)])

    B = [A[k] + l1 * u2(val[f"a{k + 1}"]) for k in range(3)]
    phi = val["a1"] + val["b1"] + val["c1"]
    centre = B[0] + l2 * u2(val["a1"] + val["b1"]) - rp * u2(math.radians(90) + phi)

    def rods(pose: np.ndarray) -> float:
        _, C = three_rrr_points(pose[:2], pose[2])
        return float(sum((np.linalg.norm(C[k] - B[k]) - l2) ** 2 for k in range(3)))

    here = np.array([*centre, phi])
    assert rods(here) < 1e-20
    delta = 0.05

    def on_sphere(w: np.ndarray) -> float:  # poses δ away, in (x, y, rp·φ)
        d = np.array([math.cos(w[0]) * math.cos(w[1]), math.sin(w[0]) * math.cos(w[1]),
                      math.sin(w[1]) / rp])
        return rods(here + delta * d)

    best = min(minimize(on_sphere, np.array([a, e]), method="Nelder-Mead",
                         options={"xatol": 1e-10, "fatol": 1e-22, "maxiter": 4000}).fun
                for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)
                for e in np.linspace(-1.4, 1.4, 7))
    assert best > 1e-12  # a finite motion would reach the sphere at zero residual
