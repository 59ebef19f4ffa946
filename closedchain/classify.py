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

from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from . import linalg
from .angles import wrap_angle
from .arrays import readonly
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
    guesses = np.vstack([mech.nominal(), mech.random_configurations(rng, samples)])
    A, res = assemble_batch(mech, guesses)
    closed = res <= CLOSURE_TOL
    if not closed.any():
        from .diagnose import cannot_assemble

        i = int(np.argmin(res))
        raise cannot_assemble(mech, list(guesses), A[i], float(res[i]) * mech.length_scale)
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


@dataclass(frozen=True, eq=False)
class ClassificationArrays:
    """The classification of N configurations as columns: read-only arrays, leading axis N.

    What :func:`classify_arrays` returns, and what the records of :func:`classify_batch`
    are built from: record ``i`` holds row ``i`` of every array. Where a record says
    ``None`` an array holds NaN (undefined) or inf (an infinite condition number). The
    degenerate/nondegenerate test, the self-motion and the lost output directions are per
    configuration and in the records only.

    Attributes:
        mechanism: Mechanism name.
        generic: The generic ranks used (mobility, generic constraint and end-effector
            ranks).
        residual: Loop residual norm, shape ``(N,)`` [m, rad].
        configuration_space: Configuration-space singular, shape ``(N,)``, bool.
        actuator: Actuator singular, shape ``(N,)``, bool.
        end_effector: End-effector singular, shape ``(N,)``, bool.
        rank_constraint: rank H, shape ``(N,)``, int.
        tangent_dimension: dim null(H) = nv − rank H, shape ``(N,)``, int.
        rank_actuator: rank S_a T, shape ``(N,)``, int.
        rank_actuator_full: rank S_a T has without an actuator singularity, shape ``(N,)``,
            int.
        rank_end_effector: rank J_e T, shape ``(N,)``, int (−1 without an end effector).
        sigma_constraint: σ_{r_H}(H)/σ₁(H), shape ``(N,)`` (see :class:`SigmaMin`).
        sigma_actuator: σ_{dim T}(S_a T) (σ_{n_a} if under-actuated), shape ``(N,)``.
        sigma_end_effector: σ_{r_e}(J_e T)/σ₁(J_e), shape ``(N,)``.
        condition_number: λ₁/λₙ (paper eq. 4, nondimensional), shape ``(N,)``.
        volume: (λ₁⋯λₙ)^½ (paper eq. 3, nondimensional), shape ``(N,)``.
        gosselin_angeles: Gosselin–Angeles type, shape ``(N,)``, int: 0 none, 1 ``"I"``,
            2 ``"II"``, 3 ``"III"``.
    """

    mechanism: str
    generic: GenericRanks
    residual: np.ndarray
    configuration_space: np.ndarray
    actuator: np.ndarray
    end_effector: np.ndarray
    rank_constraint: np.ndarray
    tangent_dimension: np.ndarray
    rank_actuator: np.ndarray
    rank_actuator_full: np.ndarray
    rank_end_effector: np.ndarray
    sigma_constraint: np.ndarray
    sigma_actuator: np.ndarray
    sigma_end_effector: np.ndarray
    condition_number: np.ndarray
    volume: np.ndarray
    gosselin_angeles: np.ndarray

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                object.__setattr__(self, f.name, readonly(v))

    def __len__(self) -> int:
        return len(self.residual)

    @property
    def singular(self) -> np.ndarray:
        """Whether any singularity type holds, shape ``(N,)``, bool."""
        return self.configuration_space | self.actuator | self.end_effector


#: Gosselin–Angeles type by :attr:`ClassificationArrays.gosselin_angeles` code.
GOSSELIN_ANGELES = (None, "I", "II", "III")


class _Group:
    """The configurations of one rank of H, with what their records need beyond the arrays:
    the tangent frames T, V^T of S_a T and U of J_e T (row ``j`` is configuration
    ``idx[j]``)."""

    __slots__ = ("T", "cs", "dim", "full", "idx", "rank", "uE", "vtA")

    def __init__(self, idx: np.ndarray, rank: int, dim: int, full: int, cs: bool,
                 T: np.ndarray, vtA: np.ndarray | None, uE: np.ndarray | None) -> None:
        self.idx, self.rank, self.dim, self.full, self.cs = idx, rank, dim, full, cs
        self.T, self.vtA, self.uE = T, vtA, uE


def classify_arrays(mech: Mechanism, Q: np.ndarray, generic: GenericRanks, *,
                    tol: float = DEFAULT_TOL, closure_tol: float | None = CLOSURE_TOL
                    ) -> ClassificationArrays:
    """Classify assembled configurations into columns (no per-configuration records).

    The same numbers as :func:`classify_batch` (whose records are built from these arrays),
    without the degenerate/nondegenerate test, the self-motions and the lost output
    directions: the batched part of the classification only, for many configurations.

    Args:
        mech: The mechanism.
        Q: Configurations, shape ``(N, nq)``.
        generic: Generic ranks from :func:`generic_ranks`.
        tol: Relative singular-value tolerance for rank decisions.
        closure_tol: Refuse configurations whose nondimensional loop residual exceeds this
            (``None``: do not check).

    Returns:
        The classification, arrays of shape ``(N,)``.

    Raises:
        NotAssembled: A configuration is off the loops.
        StaleError: ``generic`` was measured for another mechanism or older parameters.
    """
    return _analyze(mech, Q, generic, tol, closure_tol)[0]


def classify_batch(mech: Mechanism, Q: np.ndarray, generic: GenericRanks, *,
                   tol: float = DEFAULT_TOL, closure_tol: float | None = CLOSURE_TOL,
                   degeneracy: bool = True) -> list[Classification]:
    """Classify assembled configurations (rows of ``Q``, shape ``(N, nq)``).

    The linear algebra is batched (stacked SVDs, :func:`classify_arrays`); only the
    degenerate/nondegenerate test at actuator singularities runs per configuration.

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
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    arrays, groups = _analyze(mech, Q, generic, tol, closure_tol)
    return _records(mech, Q, arrays, groups, tol, degeneracy)


def _analyze(mech: Mechanism, Q: np.ndarray, g: GenericRanks, tol: float,
             closure_tol: float | None) -> tuple[ClassificationArrays, list[_Group]]:
    """The batched classification, and per rank of H what the records need."""
    mech.check_current(g.stamp, "the generic ranks")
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
    sH, vtH = linalg.right_singular(k.H, g.constraint, tol)
    rankH = linalg.rank(sH, tol)
    rg, m = g.constraint, g.mobility
    na = len(mech.actuated_v)
    has_ee = mech.ee_frame_id is not None and g.end_effector is not None
    re = g.end_effector or 0
    act = np.zeros(N, dtype=bool)
    ee = np.zeros(N, dtype=bool)
    rank_a = np.zeros(N, dtype=int)
    full_a = np.zeros(N, dtype=int)
    rank_e = np.full(N, -1 if not has_ee else 0, dtype=int)
    sig_a, sig_e = np.full(N, np.nan), np.full(N, np.nan)
    cond, vol = np.full(N, np.nan), np.full(N, np.nan)
    groups = []
    for rank in np.unique(rankH).tolist():
        # one rank of H, one dimension of T: the common case is the whole batch (no copies)
        sel = rankH == rank
        whole = bool(sel.all())
        idx = np.arange(N) if whole else np.nonzero(sel)[0]
        n, dimT, cs = len(idx), mech.nv - rank, rank < rg
        T = linalg.null_space(vtH if whole else vtH[idx], rank)  # (n, nv, dimT)
        # actuator matrix S_a T. With n_a >= m the test is rank [H; S_a] < nv, i.e. the
        # locked mechanism keeps a first-order motion: rank(S_a T) < dim null(H) (so every
        # C-space singularity is also an actuator singularity, lecture §3). Under-actuated:
        # the actuators cannot be moved independently, rank(S_a T) < n_a.
        k_full = dimT if na >= m else min(na, dimT)
        full_a[idx] = k_full
        vtA = None
        A, a_sing = np.zeros((n, 0, dimT)), np.zeros(n, dtype=bool)
        if na:
            A = T[:, mech.actuated_v, :]
            sA = linalg.singular_values(A)
            rA = linalg.rank(sA, tol, 1.0)
            rank_a[idx] = rA
            sig_a[idx] = linalg.relative_sigma(sA, k_full, 1.0)
            a_sing = rA < k_full
            act[idx] = a_sing
            vtA = _singular_vectors(A, a_sing)[1]  # the locked motions: singular rows only
        # end-effector matrix J_e T
        uE = None
        if has_ee:
            Je = k.J_e if whole else k.J_e[idx]
            B = Je @ T
            sE = linalg.singular_values(B)
            ee_scale = linalg.top_singular_value(Je)
            rE = linalg.rank(sE, tol, ee_scale)
            rank_e[idx] = rE
            sig_e[idx] = linalg.relative_sigma(sE, re, ee_scale)
            e_sing = rE < re
            ee[idx] = e_sing
            uE = _singular_vectors(B, e_sing)[0]  # the lost output directions: likewise
            # manipulability where G = AᵀA is invertible (not at actuator / C-space
            # singularities)
            if na >= dimT and not cs and re > 0:
                ok = ~a_sing
                if ok.any():
                    every = bool(ok.all())
                    c, v = linalg.manipulability(A if every else A[ok], B if every else B[ok],
                                                 re)
                    rows, sing = idx[ok], e_sing[ok]
                    vol[rows] = np.where(sing, 0.0, v)
                    cond[rows] = np.where(sing, np.nan, c)
        groups.append(_Group(idx, rank, dimT, k_full, cs, T, vtA, uE))
    cs_all = rankH < rg
    ga = np.zeros(N, dtype=int)
    if na == m and len(mech.outputs) == m and re == m:
        ga = np.where(~cs_all & (act | ee), 2 * act + ee, 0)
    arrays = ClassificationArrays(
        mech.name, g, res_scaled * mech.length_scale, cs_all, act, ee, rankH, mech.nv - rankH,
        rank_a, full_a, rank_e, linalg.relative_sigma(sH, rg), sig_a, sig_e, cond, vol, ga)
    return arrays, groups


def _records(mech: Mechanism, Q: np.ndarray, a: ClassificationArrays, groups: list[_Group],
             tol: float, degeneracy: bool) -> list[Classification]:
    """The records of :func:`classify_batch` from its arrays.

    A regular configuration's record is filled in here: the instances' ``__dict__`` written
    in the fields' order -- what the frozen dataclasses' ``__init__`` leaves there, without
    its ``object.__setattr__`` a field (equal instances, the same attribute order; ≈ 0.8×
    the time of setting the fields one by one, itself a third less than ``__init__``). The
    records at singularities, rare, are built by the constructors. Records of one rank of H
    share their (immutable) :class:`Ranks`.
    """
    g = a.generic
    name, m = mech.name, g.mobility
    has_ee = mech.ee_frame_id is not None and g.end_effector is not None
    # Python scalars once per array (cheaper than converting element by element)
    sig_c, sig_a, sig_e = _nums(a.sigma_constraint), _nums(a.sigma_actuator), \
        _nums(a.sigma_end_effector)
    cond, vol = _nums(a.condition_number), _nums(a.volume)
    rank_a, rank_e = a.rank_actuator.tolist(), a.rank_end_effector.tolist()
    act, ee = a.actuator.tolist(), a.end_effector.tolist()
    ga = a.gosselin_angeles.tolist()
    res = a.residual.tolist()
    qvals = _values(mech, Q)
    out: list[Classification] = [None] * len(res)  # type: ignore[list-item]
    new = object.__new__
    # a regular record's fields in order, the per-configuration ones filled in below
    regular = dict.fromkeys(_FIELDS)
    regular.update(mechanism=name, mobility=m, singular=False, types=(),
                   actuator_singularity=None, gosselin_angeles=None, self_motion=None,
                   lost_output_directions=(), degeneracy=None, notes=())
    for grp in groups:
        shared: dict[tuple[int, int], Ranks] = {}
        cs = grp.cs
        for j, i in enumerate(grp.idx.tolist()):
            key = (rank_a[i], rank_e[i])
            ranks = shared.get(key)
            if ranks is None:
                ranks = shared[key] = Ranks(grp.rank, g.constraint, grp.dim, rank_a[i],
                                            grp.full, rank_e[i] if has_ee else None,
                                            g.end_effector)
            sigma = new(SigmaMin)
            d = sigma.__dict__
            d["constraint"], d["actuator"], d["end_effector"] = sig_c[i], sig_a[i], sig_e[i]
            manip = new(Manipulability)
            d = manip.__dict__
            d["condition_number"], d["volume"] = cond[i], vol[i]
            if cs or act[i] or ee[i]:
                out[i] = _singular(mech, Q[i], grp, j, act[i], ee[i], GOSSELIN_ANGELES[ga[i]],
                                   tol, degeneracy, {
                                       "mechanism": name, "q": qvals[i], "residual": res[i],
                                       "mobility": m, "ranks": ranks, "sigma_min": sigma,
                                       "manipulability": manip})
                continue
            c = new(Classification)
            d = c.__dict__
            d.update(regular)
            d["q"], d["residual"], d["ranks"] = qvals[i], res[i], ranks
            d["sigma_min"], d["manipulability"] = sigma, manip
            out[i] = c
    return out


#: A classification record's fields, in order (the regular records' ``__dict__``).
_FIELDS = tuple(f.name for f in fields(Classification))


def _singular_vectors(M: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """U and Vᵀ of the full SVD of ``M`` ``(n, p, q)`` at ``rows`` (bool), zeros elsewhere
    (only the records at singularities read them)."""
    U = np.zeros((len(M), M.shape[1], M.shape[1]))
    Vt = np.zeros((len(M), M.shape[2], M.shape[2]))
    if rows.any():
        U[rows], _, Vt[rows] = np.linalg.svd(M[rows], full_matrices=True)
    return U, Vt


def _singular(mech: Mechanism, q: np.ndarray, grp: _Group, j: int, act: bool, ee: bool,
              ga: str | None, tol: float, degeneracy: bool, common: dict[str, Any]
              ) -> Classification:
    """The record at a singularity: its types and notes, the degeneracy test, the lost
    output directions (``j``: the configuration's row in its group)."""
    m, ranks = common["mobility"], common["ranks"]
    na = len(mech.actuated_v)
    types = tuple(t for t, on in zip(TYPES, (grp.cs, act, ee), strict=True) if on)
    notes: list[str] = []
    kind = None
    self_motion = None
    deg_info = None
    if grp.cs:
        notes.append(
            f"configuration-space singularity: null(H) has dimension {grp.dim} > mobility "
            f"{m}; the actuator and end-effector tests are evaluated on null(H), which is not "
            "a tangent space here, and no degenerate/Gosselin–Angeles type is given")
    elif act and na >= m:
        assert grp.vtA is not None
        kernel = grp.T[j] @ grp.vtA[j, ranks.actuator:, :].T  # locked first-order motions
        if degeneracy:
            t = locked_motion_test(mech, q, kernel, tol=tol)
            kind = "degenerate" if t.degenerate else "nondegenerate"
            if t.direction is not None:
                self_motion = values_to_tangent(mech, t.direction)
            deg_info = {"kernel_dimension": t.kernel_dimension,
                        "second_order": t.second_order, "traced": t.traced}
    elif act:
        notes.append("under-actuated: the actuated joints cannot be moved independently "
                     "here; degeneracy is not defined with fewer actuators than m")
    lost: list[dict[str, float]] = []
    if ee:  # rank J_e T below its generic rank
        assert grp.uE is not None
        for col in range(ranks.end_effector, ranks.end_effector_generic):
            u = grp.uE[j][:, col] / mech.out_scale
            u /= np.linalg.norm(u)
            if u[np.argmax(np.abs(u))] < 0:
                u = -u
            lost.append({o: float(x) for o, x in zip(mech.outputs, u, strict=True)})
    return Classification(
        **common, singular=True, types=types, actuator_singularity=kind, gosselin_angeles=ga,
        self_motion=self_motion, lost_output_directions=tuple(lost), degeneracy=deg_info,
        notes=tuple(notes))


def _nums(a: np.ndarray) -> list[float | None]:
    """Python floats, ``None`` for NaN / inf."""
    a = np.asarray(a, dtype=float)
    out: list[float | None] = a.tolist()
    bad = ~np.isfinite(a)
    if bad.any():
        for i in np.flatnonzero(bad).tolist():
            out[i] = None
    return out


def _values(mech: Mechanism, Q: np.ndarray) -> list[dict[str, Any]]:
    """Joint values by name for each row of Q: :meth:`~closedchain.mechanism.Mechanism.\
q_to_values` of each row, computed a joint (a column) at a time."""
    names = mech.joint_names
    if mech.scalar_joints:
        return [dict(zip(names, row, strict=False))  # (one value a name by construction)
                for row in mech.coordinates(Q, wrapped=True).tolist()]
    # one column per joint; a joint with several coordinates (free flyer, ball) gets its
    # list after, in its place in the dict
    cols = np.zeros((len(Q), len(names)))
    several = []
    for c, j in enumerate(mech.joints):  # q_to_values's cases, in its order
        if j.kind == "continuous":
            # numpy's arctan2 as q_to_values; the array wrap_angle gives its scalar
            # version's numbers
            cols[:, c] = wrap_angle(np.arctan2(Q[:, j.idx_q + 1], Q[:, j.idx_q]))
        elif j.kind == "revolute":
            cols[:, c] = wrap_angle(Q[:, j.idx_q], j.lower, j.upper)
        elif j.nq == 1:
            cols[:, c] = Q[:, j.idx_q]
        else:
            several.append(j)
    out = [dict(zip(names, row, strict=False)) for row in cols.tolist()]
    for j in several:
        for d, v in zip(out, Q[:, j.idx_q:j.idx_q + j.nq].tolist(), strict=True):
            d[j.name] = v
    return out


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
