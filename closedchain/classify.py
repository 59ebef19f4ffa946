"""The Park–Kim taxonomy, made computable.

With H(q) the loop-constraint Jacobian, T(q) an orthonormal basis of its null space (the
tangent space of the configuration space), S_a the selection of actuated joint velocities and
J_e the end-effector Jacobian restricted to the spec's outputs (all nondimensional, see
:mod:`closedchain.mechanism`):

* **configuration-space singularity** (paper §3 case 1): rank H(q) below its generic rank
  r_H; mobility m = nv − r_H.
* **actuator singularity** (case 2): rank G < m with G = (S_a T)ᵀ(S_a T); computed as
  rank [H; S_a] < nv, i.e. rank(S_a T) < dim T, for n_a ≥ m (redundant actuation unchanged;
  at a C-space singularity dim null(H) > m, so it is always an actuator singularity too, as
  the lecture notes say). With fewer actuators than m it flags actuators that cannot be moved
  independently (rank(S_a T) < n_a). *Degenerate* when the locked mechanism keeps a finite
  self-motion, decided by :mod:`closedchain.degeneracy` (not by the paper's Hessian test).
* **end-effector singularity** (case 3): rank(J_e T) below its generic rank.
* **manipulability** (eqs. 3–4): proper values λ of J G⁻¹ Jᵀ with J = J_e T; condition number
  λ₁/λₙ and volume (λ₁⋯λₙ)^½, n the generic end-effector rank. Defined where G is
  invertible; at an end-effector singularity the volume is 0 and the condition number
  infinite (reported as ``null``); at an actuator singularity G⁻¹ does not exist (both
  ``null``: the output moves with the actuators locked, λ → ∞).
* **Gosselin–Angeles type** for non-redundant actuation with as many outputs as the mobility:
  I (end-effector only), II (actuator only), III (both).

Rank decisions count singular values above ``tol`` times the matrix's *scale* (one tolerance,
default :data:`DEFAULT_TOL`). The scale must not shrink with the matrix, or a rank-one matrix
could never lose rank: for H it is σ₁(H); for S_a T it is 1 (T is orthonormal and S_a a
selection, so σ ≤ 1); for J_e T it is σ₁(J_e), the end-effector Jacobian of the open tree.
Generic ranks are measured on the mechanism's own configuration space by
:func:`generic_ranks`, never assumed from equation counts (planar mechanisms written in 3-D
have identically zero loop equations).

At a configuration-space singularity the tangent space is replaced by null(H), whose
dimension exceeds m: the actuator and end-effector tests are then evaluated on null(H), the
degenerate test and the Gosselin–Angeles type are not reported, and a note says so.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from . import linalg
from .assembly import CLOSURE_TOL, assemble_batch
from .constraints import kinematics_batch
from .degeneracy import locked_motion_test
from .exceptions import NotAssembled
from .mechanism import Mechanism, values_to_tangent

#: Default relative singular-value tolerance for every rank decision.
DEFAULT_TOL = 1e-6
TYPES = ("configuration_space", "actuator", "end_effector")


@dataclass(frozen=True)
class GenericRanks:
    """Ranks at a generic (regular) configuration, measured by sampling the C-space.

    Attributes:
        constraint: Generic rank of H.
        mobility: nv − constraint.
        actuator: Generic rank of S_a T.
        end_effector: Generic rank of J_e T (``None`` without an end effector).
        samples: Starting guesses tried.
        assembled: How many of them closed (the ranks are maxima over those).
        tol: Tolerance used.
        stamp: The mechanism's :attr:`~closedchain.mechanism.Mechanism.stamp` when measured
            (results for another mechanism or older parameters are refused).
    """

    constraint: int
    mobility: int
    actuator: int
    end_effector: int | None
    samples: int
    assembled: int
    tol: float
    stamp: tuple[str, int] = field(default=("", -1), compare=False, repr=False)

    def actuation(self, n_actuated: int) -> str:
        """``"exact"``, ``"redundant"`` or ``"under-actuated"`` for ``n_actuated`` actuators."""
        if n_actuated == self.mobility:
            return "exact"
        return "redundant" if n_actuated > self.mobility else "under-actuated"


@dataclass(frozen=True)
class Ranks:
    """Ranks at one configuration (see the module docstring)."""

    constraint: int
    constraint_generic: int
    tangent_dimension: int
    actuator: int
    actuator_full: int
    end_effector: int | None
    end_effector_generic: int | None


@dataclass(frozen=True)
class SigmaMin:
    """Smallest relevant singular value of each matrix, relative to its largest.

    ``constraint``: σ_{r_H}(H)/σ₁(H); ``actuator``: σ_{dim T}(S_a T) (σ_{n_a} if
    under-actuated; 0 when S_a T has fewer rows than that); ``end_effector``:
    σ_{r_e}(J_e T)/σ₁(J_e). Below the tolerance means rank lost.
    """

    constraint: float | None
    actuator: float | None
    end_effector: float | None


@dataclass(frozen=True)
class Manipulability:
    """Paper eqs. (3)–(4) (nondimensional); ``None`` where undefined or infinite."""

    condition_number: float | None
    volume: float | None


@dataclass(frozen=True)
class Classification:
    """Singularity classification of one assembled configuration.

    Attributes:
        mechanism: Mechanism name.
        q: Joint values by name [rad, m].
        residual: Loop residual norm [m, rad].
        mobility: Generic mobility m.
        singular: Whether any singularity type holds.
        types: Subset of ``configuration_space``, ``actuator``, ``end_effector`` in that order.
        actuator_singularity: ``"degenerate"``, ``"nondegenerate"`` or ``None``.
        gosselin_angeles: ``"I"``, ``"II"``, ``"III"`` or ``None``.
        ranks: Ranks here and generic.
        sigma_min: Relative smallest singular values (closeness to each singularity).
        manipulability: Condition number and volume.
        self_motion: Unit joint-velocity direction by joint name of a degenerate singularity.
        lost_output_directions: Output-space unit directions the end effector cannot move in.
        degeneracy: Details of the locked-motion test (``None`` where not run).
        notes: Remarks (e.g. what the tests mean at a configuration-space singularity).
    """

    mechanism: str
    q: dict[str, Any]
    residual: float
    mobility: int
    singular: bool
    types: tuple[str, ...]
    actuator_singularity: str | None
    gosselin_angeles: str | None
    ranks: Ranks
    sigma_min: SigmaMin
    manipulability: Manipulability
    self_motion: dict[str, Any] | None = None
    lost_output_directions: tuple[dict[str, float], ...] = ()
    degeneracy: dict[str, Any] | None = None
    notes: tuple[str, ...] = field(default=())

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (lists for tuples, ``None`` for undefined values)."""
        d = asdict(self)
        d["types"] = list(self.types)
        d["lost_output_directions"] = list(self.lost_output_directions)
        d["notes"] = list(self.notes)
        d["ranks"].pop("actuator_full")
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any], n_actuated: int) -> Classification:
        """The classification of a :meth:`to_json` record (e.g. from a ``scan.json``).

        Args:
            d: The record.
            n_actuated: The mechanism's actuated degrees of freedom (``to_json`` leaves out
                the full actuator rank, which follows from it).
        """
        r = dict(d["ranks"])
        dim_t = int(r["tangent_dimension"])
        full = dim_t if n_actuated >= int(d["mobility"]) else min(n_actuated, dim_t)
        return cls(
            mechanism=d["mechanism"], q=dict(d["q"]), residual=float(d["residual"]),
            mobility=int(d["mobility"]), singular=bool(d["singular"]),
            types=tuple(d["types"]), actuator_singularity=d["actuator_singularity"],
            gosselin_angeles=d["gosselin_angeles"],
            ranks=Ranks(r["constraint"], r["constraint_generic"], dim_t, r["actuator"], full,
                        r["end_effector"], r["end_effector_generic"]),
            sigma_min=SigmaMin(**d["sigma_min"]),
            manipulability=Manipulability(**d["manipulability"]),
            self_motion=d.get("self_motion"),
            lost_output_directions=tuple(d.get("lost_output_directions", ())),
            degeneracy=d.get("degeneracy"), notes=tuple(d.get("notes", ())),
        )


def generic_ranks(mech: Mechanism, *, samples: int = 32, seed: int = 0,
                  tol: float = DEFAULT_TOL) -> GenericRanks:
    """Measure the generic ranks of H, S_a T and J_e T on the configuration space.

    Random guesses (and the nominal pose) are assembled with all joints free; the ranks are
    the maxima over the assembled samples.

    Args:
        mech: The mechanism.
        samples: Random starting guesses.
        seed: Random seed (results are reproducible).
        tol: Relative singular-value tolerance.

    Raises:
        LoopsDoNotClose: No guess closed the loops (a :class:`CannotAssemble` naming the
            loops that cannot close).
    """
    rng = np.random.default_rng(seed)
    guesses = [mech.nominal()] + [mech.random_configuration(rng) for _ in range(samples)]
    A, res = assemble_batch(mech, np.array(guesses))
    closed = res <= CLOSURE_TOL
    if not closed.any():
        from .diagnose import cannot_assemble

        i = int(np.argmin(res))
        raise cannot_assemble(mech, guesses, A[i], float(res[i]) * mech.length_scale)
    Q = A[closed]
    k = kinematics_batch(mech, Q, scaled=True)
    _, s, vt = np.linalg.svd(k.H, full_matrices=True)
    rH = linalg.rank(s, tol)
    rg = int(rH.max())
    reg = rH == rg
    T = linalg.null_space(vt[reg], rg)
    ra = 0
    if len(mech.actuated_v):
        ra = int(linalg.rank(np.linalg.svd(T[:, mech.actuated_v, :], compute_uv=False), tol,
                             1.0).max())
    re = None
    if mech.ee_frame_id is not None:
        re = int(linalg.rank(np.linalg.svd(k.J_e[reg] @ T, compute_uv=False), tol,
                             linalg.top_singular_value(k.J_e[reg])).max())
    return GenericRanks(rg, mech.nv - rg, ra, re, len(guesses), int(closed.sum()), tol,
                        mech.stamp)


def classify(mech: Mechanism, q: np.ndarray, generic: GenericRanks, *,
             tol: float = DEFAULT_TOL, closure_tol: float = CLOSURE_TOL,
             degeneracy: bool = True) -> Classification:
    """Classify one configuration. See :func:`classify_batch`."""
    return classify_batch(mech, np.asarray(q)[None], generic, tol=tol, closure_tol=closure_tol,
                          degeneracy=degeneracy)[0]


def classify_batch(mech: Mechanism, Q: np.ndarray, generic: GenericRanks, *,
                   tol: float = DEFAULT_TOL, closure_tol: float | None = CLOSURE_TOL,
                   degeneracy: bool = True) -> list[Classification]:
    """Classify assembled configurations (rows of ``Q``, shape ``(N, nq)``).

    The linear algebra is batched (stacked SVDs); only the degenerate/nondegenerate test at
    actuator singularities runs per configuration.

    Args:
        mech: The mechanism.
        Q: Configurations.
        generic: Generic ranks from :func:`generic_ranks`.
        tol: Relative singular-value tolerance for rank decisions.
        closure_tol: Refuse configurations whose nondimensional loop residual exceeds this
            (``None``: do not check).
        degeneracy: Run the locked-motion test at actuator singularities.

    Raises:
        NotAssembled: A configuration is off the loops.
        StaleError: ``generic`` was measured for another mechanism or older parameters.
    """
    mech.check_current(generic.stamp, "the generic ranks")
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    N = Q.shape[0]
    k = kinematics_batch(mech, Q, scaled=True)
    res_scaled = np.linalg.norm(k.residual, axis=1)
    if closure_tol is not None and N and res_scaled.max() > closure_tol:
        i = int(np.argmax(res_scaled))
        phys = float(np.linalg.norm(k.residual[i] / mech.r_scale))
        raise NotAssembled(phys, closure_tol * mech.length_scale,
                           "use --assemble to project it onto the loops" if N == 1 else
                           f"configuration #{i} of the batch")
    _, sH, vtH = np.linalg.svd(k.H, full_matrices=True)
    rankH = linalg.rank(sH, tol)
    rg = generic.constraint
    sig_c = linalg.relative_sigma(sH, rg)
    out: list[Classification | None] = [None] * N
    for rank in np.unique(rankH).tolist():
        idx = np.nonzero(rankH == rank)[0]
        dimT = mech.nv - rank
        T = linalg.null_space(vtH[idx], rank)  # (n, nv, dimT)
        for j, c in zip(idx.tolist(), _classify_group(
                mech, Q[idx], k.J_e[idx], T, rank, dimT, sig_c[idx], res_scaled[idx], generic,
                tol, degeneracy), strict=True):
            out[j] = c
    return [c for c in out if c is not None]


def _classify_group(mech: Mechanism, Q: np.ndarray, Je: np.ndarray, T: np.ndarray, rank_h: int,
                    dimT: int, sig_c: np.ndarray, res_scaled: np.ndarray, g: GenericRanks,
                    tol: float, degeneracy: bool) -> list[Classification]:
    n = Q.shape[0]
    m = g.mobility
    cs = rank_h < g.constraint
    na = len(mech.actuated_v)
    # actuator matrix S_a T. With n_a >= m the test is rank [H; S_a] < nv, i.e. the locked
    # mechanism keeps a first-order motion: rank(S_a T) < dim null(H) (so every C-space
    # singularity is also an actuator singularity, lecture §3). Under-actuated: the actuators
    # cannot be moved independently, rank(S_a T) < n_a.
    k_full = dimT if na >= m else min(na, dimT)
    if na:
        A = T[:, mech.actuated_v, :]
        _, sA, vtA = np.linalg.svd(A, full_matrices=True)
        rankA = linalg.rank(sA, tol, 1.0)
        sig_a = linalg.relative_sigma(sA, k_full, 1.0)
    else:
        A = np.zeros((n, 0, dimT))
        rankA = np.zeros(n, dtype=int)
        sig_a = np.full(n, np.nan)
        vtA = np.zeros((n, dimT, dimT))
    act_sing = (rankA < k_full) if na else np.zeros(n, dtype=bool)
    # end-effector matrix J_e T
    has_ee = mech.ee_frame_id is not None and g.end_effector is not None
    re = g.end_effector or 0
    if has_ee:
        B = Je @ T
        uE, sE, _ = np.linalg.svd(B, full_matrices=True)
        ee_scale = linalg.top_singular_value(Je)
        rankE = linalg.rank(sE, tol, ee_scale)
        sig_e = linalg.relative_sigma(sE, re, ee_scale)
        ee_sing = rankE < re
    else:
        B = np.zeros((n, 0, dimT))
        rankE = np.zeros(n, dtype=int)
        sig_e = np.full(n, np.nan)
        ee_sing = np.zeros(n, dtype=bool)
        uE = np.zeros((n, 0, 0))
    # manipulability where G = AᵀA is invertible (not at actuator / C-space singularities)
    cond = np.full(n, np.nan)
    vol = np.full(n, np.nan)
    ok = (~act_sing) & (na >= dimT) & (not cs) & has_ee & (re > 0)
    if ok.any():
        c, v = linalg.manipulability(A[ok], B[ok], re)
        sing = ee_sing[ok]
        vol[ok] = np.where(sing, 0.0, v)
        cond[ok] = np.where(sing, np.nan, c)

    # Python scalars once per array (cheaper than converting element by element)
    sig_c_l, sig_a_l, sig_e_l = _nums(sig_c), _nums(sig_a), _nums(sig_e)
    cond_l, vol_l = _nums(cond), _nums(vol)
    rankA_l, rankE_l = rankA.tolist(), rankE.tolist()
    act_l, ee_l = act_sing.tolist(), ee_sing.tolist()
    res_l = (res_scaled * mech.length_scale).tolist()
    qvals = _values(mech, Q)
    results = []
    for i in range(n):
        types = []
        if cs:
            types.append("configuration_space")
        if act_l[i]:
            types.append("actuator")
        if ee_l[i]:
            types.append("end_effector")
        notes: list[str] = []
        kind = None
        self_motion = None
        deg_info = None
        if cs:
            notes.append(
                f"configuration-space singularity: null(H) has dimension {dimT} > mobility {m}; "
                "the actuator and end-effector tests are evaluated on null(H), which is not "
                "a tangent space here, and no degenerate/Gosselin–Angeles type is given")
        elif act_l[i] and na >= m:
            kernel = T[i] @ vtA[i, rankA[i]:, :].T  # locked first-order motions (nondim.)
            if degeneracy:
                t = locked_motion_test(mech, Q[i], kernel, tol=tol)
                kind = "degenerate" if t.degenerate else "nondegenerate"
                if t.direction is not None:
                    self_motion = values_to_tangent(mech, t.direction)
                deg_info = {"kernel_dimension": t.kernel_dimension,
                            "second_order": t.second_order, "traced": t.traced}
        elif act_l[i]:
            notes.append("under-actuated: the actuated joints cannot be moved independently "
                         "here; degeneracy is not defined with fewer actuators than m")
        ga = None
        if (not cs and na == m and len(mech.outputs) == m and re == m
                and (act_l[i] or ee_l[i])):
            ga = "III" if (act_l[i] and ee_l[i]) else ("II" if act_l[i] else "I")
        lost: list[dict[str, float]] = []
        if has_ee and rankE_l[i] < re:
            for col in range(rankE_l[i], re):
                u = uE[i][:, col] / mech.out_scale
                u /= np.linalg.norm(u)
                if u[np.argmax(np.abs(u))] < 0:
                    u = -u
                lost.append({o: float(x) for o, x in zip(mech.outputs, u, strict=True)})
        results.append(Classification(
            mechanism=mech.name,
            q=qvals[i],
            residual=res_l[i],
            mobility=m,
            singular=bool(types),
            types=tuple(types),
            actuator_singularity=kind,
            gosselin_angeles=ga,
            ranks=Ranks(rank_h, g.constraint, dimT, rankA_l[i], k_full,
                        rankE_l[i] if has_ee else None, g.end_effector),
            sigma_min=SigmaMin(sig_c_l[i], sig_a_l[i], sig_e_l[i]),
            manipulability=Manipulability(cond_l[i], vol_l[i]),
            self_motion=self_motion,
            lost_output_directions=tuple(lost),
            degeneracy=deg_info,
            notes=tuple(notes),
        ))
    return results


def _nums(a: np.ndarray) -> list[float | None]:
    """Python floats, ``None`` for NaN / inf."""
    return [x if math.isfinite(x) else None for x in np.asarray(a, dtype=float).tolist()]


def _values(mech: Mechanism, Q: np.ndarray) -> list[dict[str, Any]]:
    """Joint values by name for each row of Q (batched where every joint has one DoF)."""
    if not mech.scalar_joints:
        return [mech.q_to_values(q) for q in Q]
    names = mech.joint_names
    return [dict(zip(names, row, strict=True))
            for row in mech.coordinates(Q, wrapped=True).tolist()]


def tangent_space(mech: Mechanism, q: np.ndarray, generic: GenericRanks, *,
                  tol: float = DEFAULT_TOL) -> np.ndarray:
    """Basis of the configuration space's tangent space at ``q`` (columns, physical units).

    The columns span null(H(q)); they are orthonormal in the nondimensional metric
    (lengths divided by ``L``). At a configuration-space singularity null(H) is larger than
    the mobility; its full basis is returned.

    Raises:
        StaleError: ``generic`` was measured for another mechanism or older parameters.
    """
    mech.check_current(generic.stamp, "the generic ranks")
    k = kinematics_batch(mech, np.asarray(q)[None], scaled=True)
    s = np.linalg.svd(k.H[0], compute_uv=False)
    rank = int(linalg.rank(s[None], tol)[0])
    return linalg.tangent_basis(k.H[0], rank) / mech.v_scale[:, None]
