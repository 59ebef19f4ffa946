"""Rigid motions of many rows at once, as Pinocchio's free-flyer joint has them.

Quaternions are rows ``(x, y, z, w)`` (Pinocchio's and Eigen's storage order); tangent
vectors of SE(3) are ``(linear, angular)`` in the moving frame. :func:`se3_difference` is
Pinocchio's ``difference`` of a free-flyer joint (log6 of M0⁻¹ M1) and :func:`se3_integrate`
its ``integrate`` (M0 exp6(v)), each equal to it up to round-off (``tests/test_liegroups.py``
against Pinocchio row by row). The leading axes are any batch shape; the formulas are those
of Murray, Li and Sastry (1994), ch. 2, with Taylor series below :data:`SMALL`, and log6's as
Pinocchio writes it (:func:`log6_coefficients`, which the ``weld`` loop's residual and
Jacobian use too).
"""

from __future__ import annotations

import numpy as np

from .linalg import cross

#: Rotation angles [rad] below which the closed forms give way to their Taylor series.
SMALL = 1e-4
#: Below this angle [rad] log6's α, β, γ are their Taylor series (to θ⁸: round-off there).
LOG6_SERIES = 0.1


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a b`` of quaternion rows ``(..., 4)``."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugates (inverses, for unit quaternions) of quaternion rows ``(..., 4)``."""
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors ``v`` ``(..., 3)`` rotated by unit quaternions ``q`` ``(..., 4)``:
    v + 2 w (u × v) + 2 u × (u × v), u the vector part."""
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * cross(u, v)
    return v + w * t + cross(u, t)


def so3_exp(omega: np.ndarray, theta: np.ndarray | None = None) -> np.ndarray:
    """Unit quaternions exp3(ω) of rotation vectors ``omega`` ``(..., 3)`` [rad]:
    (sin(θ/2) ω/θ, cos(θ/2)), θ = |ω| (``theta`` ``(..., 1)``, if the caller has it)."""
    if theta is None:
        theta = np.linalg.norm(omega, axis=-1, keepdims=True)
    small = theta < SMALL
    t2 = theta * theta
    half_sinc = np.where(small, 0.5 - t2 / 48.0,
                         np.sin(0.5 * theta) / np.where(small, 1.0, theta))
    return np.concatenate([half_sinc * omega, np.cos(0.5 * theta)], axis=-1)


def so3_log(q: np.ndarray) -> np.ndarray:
    """Rotation vectors log3(q) ``(..., 3)`` of unit quaternions ``q`` ``(..., 4)``: the
    shortest rotation (angle in [0, π]; q and -q give the same)."""
    sign = np.where(q[..., 3:] < 0, -1.0, 1.0)
    u, w = sign * q[..., :3], sign * q[..., 3:]
    n = np.linalg.norm(u, axis=-1, keepdims=True)
    theta = 2.0 * np.arctan2(n, w)
    # θ/|u| = 2 atan(|u|/w)/|u| ≈ (2/w)(1 - (|u|/w)²/3) for small |u|
    small = theta < SMALL
    r = n / np.where(small, w, 1.0)
    factor = np.where(small, 2.0 / np.where(small, w, 1.0) * (1.0 - r * r / 3.0),
                      theta / np.where(small, 1.0, n))
    return factor * u


def _v_coefficients(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(1 - cos θ)/θ² and (θ - sin θ)/θ³: the coefficients of [ω]× and [ω]×² in SE(3)'s
    left Jacobian V(ω)."""
    small = theta < SMALL
    t = np.where(small, 1.0, theta)
    t2 = theta * theta
    a = np.where(small, 0.5 - t2 / 24.0, 2.0 * np.sin(0.5 * t) ** 2 / (t * t))
    b = np.where(small, 1.0 / 6.0 - t2 / 120.0, (t - np.sin(t)) / (t * t * t))
    return a, b


def _log6_series(t2: np.ndarray, gamma: bool) -> tuple[np.ndarray, ...]:
    """α, β (and γ) by their Taylor series in θ² (α = (θ/2) cot(θ/2), β = (1 − α)/θ²,
    γ = β′/θ)."""
    alpha = 1.0 - t2 * (1 / 12 + t2 * (1 / 720 + t2 * (1 / 30240 + t2 / 1209600)))
    beta = 1 / 12 + t2 * (1 / 720 + t2 * (1 / 30240 + t2 * (1 / 1209600 + t2 / 47900160)))
    if not gamma:
        return alpha, beta
    return alpha, beta, 1 / 360 + t2 * (1 / 7560 + t2 * (1 / 201600 + t2 / 5987520))


def _log6_closed(t: np.ndarray, gamma: bool) -> tuple[np.ndarray, ...]:
    """α, β (and γ) by their closed forms (angles away from 0)."""
    s, c = np.sin(t), np.cos(t)
    h = 1.0 / (2.0 * (1.0 - c))
    t2 = t * t
    if not gamma:
        return t * s * h, 1.0 / t2 - s * h / t
    return t * s * h, 1.0 / t2 - s * h / t, -2.0 / (t2 * t2) + (1.0 + s / t) * h / t2


def log6_coefficients(theta: np.ndarray, gamma: bool = True) -> tuple[np.ndarray, ...]:
    """The coefficients of Pinocchio's log6 and Jlog6 (``pinocchio/spatial/log.hxx``) at
    rotation angles θ (any shape) [rad]: α = θ sin θ / (2 (1 − cos θ)),
    β = 1/θ² − sin θ / (2 θ (1 − cos θ)) and γ = −2/θ⁴ + (1 + sin θ / θ) / (2 θ² (1 − cos θ)),
    so that log6(R, p) = (α p − ½ ω × p + β (ω·p) ω, ω). Below :data:`LOG6_SERIES` by their
    Taylor series, which the closed forms lose to cancellation there (γ's −2/θ⁴ and
    1 − cos θ: Pinocchio's Jlog6 is off by 2·10⁻⁷ at θ = 10⁻³). (α, β, γ), or (α, β)
    without ``gamma`` (log6 alone)."""
    series = theta < LOG6_SERIES
    if series.all():  # a closed loop: A⁻¹B near the identity
        return _log6_series(theta * theta, gamma)
    if not series.any():
        return _log6_closed(theta, gamma)
    near = _log6_series(theta * theta, gamma)
    far = _log6_closed(np.where(series, 1.0, theta), gamma)
    return tuple(np.where(series, a, b) for a, b in zip(near, far, strict=True))


def se3_difference(p0: np.ndarray, q0: np.ndarray, p1: np.ndarray, q1: np.ndarray
                   ) -> np.ndarray:
    """Pinocchio's ``difference`` of a free-flyer joint: log6(M0⁻¹ M1) as rows
    ``(..., 6)`` (linear [m], angular [rad]), M = (p [m], q) placements."""
    qc = quat_conjugate(q0)
    omega = so3_log(quat_multiply(qc, q1))
    p = quat_rotate(qc, p1 - p0)  # M0⁻¹ M1's translation
    alpha, beta = log6_coefficients(np.linalg.norm(omega, axis=-1, keepdims=True),
                                    gamma=False)
    v = alpha * p - 0.5 * cross(omega, p) \
        + beta * np.einsum("...i,...i->...", omega, p)[..., None] * omega
    return np.concatenate([v, omega], axis=-1)


def se3_integrate(p0: np.ndarray, q0: np.ndarray, v: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's ``integrate`` of a free-flyer joint: M0 exp6(v), ``v`` rows ``(..., 6)``
    (linear, angular); the quaternion on q0's side of the sphere and normalised to first
    order, as Pinocchio's."""
    lin, omega = v[..., :3], v[..., 3:]
    theta = np.linalg.norm(omega, axis=-1, keepdims=True)
    a, b = _v_coefficients(theta)
    wxl = cross(omega, lin)
    t = lin + a * wxl + b * cross(omega, wxl)  # exp6(v)'s translation: V(ω) v_lin
    q = quat_multiply(q0, so3_exp(omega, theta))
    q = np.where(np.einsum("...i,...i->...", q, q0)[..., None] < 0, -q, q)
    q = q * (0.5 * (3.0 - np.einsum("...i,...i->...", q, q)))[..., None]
    return p0 + quat_rotate(q0, t), q
