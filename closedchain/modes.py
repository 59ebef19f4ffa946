"""Every assembly mode and working mode: all configurations that close the loops and meet
holds that leave slice mobility 0.

Hold the actuated joints and the solutions are the *assembly modes* (forward kinematics);
hold the end-effector pose and they are the *working modes* (inverse kinematics).

Method (``slice-continuation``): one hold is released, so that the others leave a slice of
mobility 1 -- a set of curves. That slice is covered on every branch its seeds reach, by
the scan's own cover (:func:`closedchain.scan.cover.cover_curves`: random and held-joint
seeds, each curve traced until it closes or ends at a joint limit). The solutions are the
points of those curves where the released coordinate takes its held value: every sign
change of the released coordinate's residual between consecutive samples (and every local
minimum of its magnitude, for a curve that only touches the value) is refined by Newton on
the loops and all the holds, and the refined configurations are kept once each (revolute
angles modulo 2π). Where loops close on joints of their own (a parallel robot's legs),
the first :data:`PRODUCT_MODES` solutions are multiplied into the products of their
legs' solutions (:func:`closedchain.subchains.mode_products`), each a solution too: the
holds do not involve a leg's own joints.

``complete`` says what this guarantees: every curve of the slice that the cover found was
followed to its end (closed, or at a joint limit) and each crossing on it refined. It is
not a proof that no branch of the slice was missed (that needs interval methods, as
CuikSuite's branch-and-prune): a branch that no seed reached would be missed. The tests
compare the counts with geometry.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .assembly import assemble, assemble_nominal
from .classify import DEFAULT_TOL, Classification, GenericRanks, classify_batch, generic_ranks
from .exceptions import ConfigurationError
from .holds import (
    OUTPUT_POSE,
    POSE_COORDINATES,
    Hold,
    HoldEquations,
    as_holds,
    ee_poses,
    holds_json,
    joint_holds,
    slice_mobility,
)
from .idle import without_twins
from .mechanism import Mechanism

#: Continuation steps per full turn along the released slice (as a mobility-1 scan).
DEFAULT_RESOLUTION = 256
#: Random seeds of the released slice's cover (more than a scan's 24: a slice of a
#: working-mode query has a component per elbow or leg-sign choice, and each must be seeded).
SEEDS = 96
#: Closure tolerance of a refined mode (nondimensional residual of loops and holds).
MODE_TOL = 1e-10
#: Two refined modes closer than this (nondimensional joint space) are one mode.
SAME_MODE = 1e-6
#: ``modes(method=...)``: ``auto`` picks the homotopy where it applies.
METHODS = ("auto", "slice-continuation", "gough-stewart-homotopy")


@dataclass(frozen=True)
class ModesResult:
    """The modes of a mechanism under holds.

    Attributes:
        mechanism: The mechanism's name.
        hold: The holds.
        released: The hold released to trace the slice curves.
        modes: One ``analyze`` record per mode, in the order of :attr:`configurations`.
        configurations: The modes, shape ``(count, nq)``, read-only.
        complete: Every traced curve of the released slice closed, ended at a joint
            limit or came back onto a cycle it had traced, and every crossing on it was
            refined (see the module docstring for what
            this does and does not guarantee).
        method: How the modes were found.
        nearest: Index of the mode nearest the reference configuration (``None`` without
            modes).
        curves: Curves traced on the released slice.
        distinct_outputs: How many different end-effector output values the modes have
            (``None`` without an end effector): fewer than the modes where several joint
            configurations carry the platform to one pose (the elbows of a working-mode
            query; the twin angle triples of a spherical joint built from three revolutes).
        stamp: The mechanism's stamp when this was computed.
        aspects: With ``modes(..., aspects=True)``: the aspect of each mode
            (:mod:`closedchain.aspects`, on a scan of the mechanism's C-space; ``None`` for a
            singular mode), else ``None``.
        aspect_count: The number of aspects of that C-space (``None``: not computed or not
            defined).
        aspects_note: Why the aspects are not defined (``None`` where they are, or were not
            asked for).
    """

    mechanism: str
    hold: tuple[Hold, ...]
    released: str
    modes: tuple[Classification, ...]
    configurations: np.ndarray
    complete: bool
    method: str
    nearest: int | None
    curves: int
    distinct_outputs: int | None = None
    stamp: tuple[str, int] = field(repr=False, default=("", 0))
    aspects: tuple[int | None, ...] | None = None
    aspect_count: int | None = None
    aspects_note: str | None = None
    #: Solutions found in joint space that are a reported mode's twins (the same bodies in
    #: the same places, different angles inside ball joints modelled as revolutes).
    twins: int = 0

    def __post_init__(self) -> None:
        self.configurations.setflags(write=False)

    @property
    def count(self) -> int:
        """Number of modes."""
        return len(self.modes)

    def to_json(self) -> dict[str, Any]:
        """``closedchain modes --json``: mechanism, hold, count, complete, method, modes."""
        return {"mechanism": self.mechanism, "hold": holds_json(self.hold),
                "count": self.count, "complete": self.complete, "method": self.method,
                "released": self.released, "curves": self.curves, "nearest": self.nearest,
                "distinct_outputs": self.distinct_outputs, "twins": self.twins,
                "aspect_count": self.aspect_count,
                **({"aspects_note": self.aspects_note} if self.aspects_note else {}),
                "modes": [c.to_json() | ({"aspect": self.aspects[i]} if self.aspects is not None
                                         else {}) for i, c in enumerate(self.modes)]}


def _released(mech: Mechanism, generic: GenericRanks, hold: tuple[Hold, ...], seed: int
              ) -> int:
    """Index of the hold to release: the last one whose release leaves slice mobility 1."""
    for k in reversed(range(len(hold))):
        rest = hold[:k] + hold[k + 1:]
        if slice_mobility(mech, generic, rest, seed=seed) == 1:
            return k
    raise ConfigurationError(
        "--hold " + " ".join(f"{h.name}={h.value:g}" for h in hold),
        "releasing any one of these holds leaves no curve (slice mobility 1) to trace; "
        "hold independent coordinates, as many as the mobility")


def crossings(g: np.ndarray, closed: bool, angle: bool, touch: float) -> list[int]:
    """Sample indices next to which a sampled residual ``g`` of a curve crosses zero.

    A sign change between consecutive samples is a crossing (for an angle, not the jump of
    the wrapped residual through ±π); a local minimum of |g| below ``touch`` without a sign
    change is a curve touching the value (a double root), refined too.

    Returns:
        For each crossing, the index of the sample with the smaller |g|.
    """
    n = len(g)
    if n == 0:
        return []
    if n == 1:
        return [0] if abs(g[0]) < touch else []
    nxt = np.roll(np.arange(n), -1)
    pairs = np.arange(n if closed else n - 1)
    a, b = g[pairs], g[nxt[pairs]]
    change = (np.sign(a) != np.sign(b)) | (a == 0)
    if angle:
        change &= np.abs(a - b) < math.pi
    out = [int(i if abs(g[i]) <= abs(g[nxt[i]]) else nxt[i]) for i in pairs[change]]
    m = np.abs(g)
    prev = np.roll(m, 1)
    after = np.roll(m, -1)
    low = (m < touch) & (m <= prev) & (m <= after)
    if not closed:
        low[[0, -1]] = False
    out += np.nonzero(low)[0].tolist()
    return sorted(set(out))


def modes(mech: Mechanism, hold: Sequence[Hold] | Mapping[str, float],
          generic: GenericRanks | None = None, *, resolution: int | None = None,
          seed: int = 0, limits: bool = True, tol: float = DEFAULT_TOL,
          reference: np.ndarray | None = None, aspects: bool = False,
          method: str = "auto") -> ModesResult:
    """Every configuration that closes the loops and satisfies ``hold`` (slice mobility 0).

    Args:
        mech: The mechanism.
        hold: Joints and end-effector pose coordinates at values, ``{name: value}``
            [m, rad] or parsed holds (:func:`closedchain.holds.parse_holds`).
        generic: Generic ranks (measured if not given).
        resolution: Continuation steps per full turn along the released slice.
        seed: Random seed; the same seed gives the same result.
        limits: Respect the URDF joint limits.
        tol: Relative singular-value tolerance of the classification.
        reference: The configuration the nearest mode is reported for (default: the
            nominal pose as assembled).
        aspects: Also give the aspect of each mode: the mechanism's C-space is scanned
            (mobility 1 or 2 with exact actuation; otherwise the count is ``None`` with the
            reason) and each mode located on its aspect graph.
        method: ``auto`` (``gough-stewart-homotopy`` for a six-leg platform with its six
            legs held, :mod:`closedchain.stewart_fk`; else ``slice-continuation``), or
            either by name (the homotopy refused where it does not apply).

    Raises:
        ConfigurationError: The holds leave a slice mobility other than 0, or no hold can
            be released to leave a curve.
        StaleError: ``generic`` was measured for another mechanism or older parameters.
    """
    holds = as_holds(hold, mech)
    generic = generic or generic_ranks(mech, tol=tol, seed=seed)
    mech.check_current(generic.stamp, "the generic ranks")
    where = "--hold " + " ".join(f"{h.name}={h.value:g}" for h in holds)
    if not holds:
        raise ConfigurationError("--hold", f"modes needs holds: the mechanism has mobility "
                                           f"{generic.mobility}")
    ms = slice_mobility(mech, generic, holds, seed=seed)
    if ms != 0:
        raise ConfigurationError(
            where, f"these holds leave slice mobility {ms}; modes needs slice mobility 0 "
                   f"(hold {ms} more independent coordinate{'s' if ms > 1 else ''})")
    if method not in METHODS:
        raise ConfigurationError("--method", f"{method!r} is not one of {', '.join(METHODS)}")
    if method in ("auto", "gough-stewart-homotopy"):
        from .stewart_fk import modes as platform_modes

        found_gs = platform_modes(mech, holds, generic, seed=seed, limits=limits, tol=tol,
                                  reference=reference)
        if found_gs is not None:
            return mode_aspects(mech, generic, found_gs, seed, limits, tol) if aspects \
                else found_gs
        if method != "auto":
            raise ConfigurationError(where, "gough-stewart-homotopy needs a six-leg platform "
                                            "(six actuated prismatic legs between a base "
                                            "point and a platform point) with its six legs "
                                            "held")
    from .scan.cover import JointLimits, cover_curves  # the scan package imports modes

    k = _released(mech, generic, holds, seed)
    released, rest = holds[k], holds[:k] + holds[k + 1:]
    lim = JointLimits(mech) if limits else None
    h = 2 * math.pi / (resolution or DEFAULT_RESOLUTION)
    rng = np.random.default_rng(seed)
    cov = cover_curves(mech, generic, rng, h, lim, n_seeds=SEEDS, fixed=joint_holds(rest),
                       equations=HoldEquations(mech, rest) if rest else None, products=False)
    g_of = HoldEquations(mech, [released])
    angle = bool(g_of.angles[0])
    Q = np.array(cov.q) if cov.q else np.zeros((0, mech.nq))
    g = np.array([g_of.residual(q)[0] for q in Q])
    ids = np.array(cov.curve, dtype=int)
    all_eqs = HoldEquations(mech, [hh for hh in holds if hh.kind == "pose"])
    fixed = joint_holds(holds)
    found: list[np.ndarray] = []
    complete = True
    for cid in range(cov.n_curves):
        idx = np.nonzero(ids == cid)[0]
        closed = bool(cov.closed.get(cid, False))
        if not closed and not set(cov.ends.get(cid, "").split("/")) <= _FOLLOWED:
            complete = False
        for i in crossings(g[idx], closed, angle, touch=2 * h):
            q0 = mech.q_from_values(fixed, "modes", require_all=False, base=Q[idx[i]])
            res = assemble(mech, q0, hold=list(fixed), max_iter=100,
                           extra=all_eqs if all_eqs.size else None)
            if not res.is_closed(MODE_TOL):
                if abs(g[idx[i]]) < 0.5 * h and np.sign(g[idx[i]]) != 0:
                    continue  # a near touch that does not reach the value
                complete = False
                continue
            if lim is not None and not lim(res.q):
                continue
            if found and mech.distances(res.q, np.array(found)).min() < SAME_MODE:
                continue
            found.append(res.q)
    found += _products(mech, found, fixed, all_eqs if all_eqs.size else None, lim, rng)
    solutions = len(found)
    found = _canonical_order(mech, found)
    found = without_twins(mech, found, SAME_MODE)
    twins = solutions - len(found)
    Qm = mech.wrap(np.array(found)) if found else np.zeros((0, mech.nq))
    records = tuple(classify_batch(mech, Qm, generic, tol=tol)) if found else ()
    nearest = None
    if found:
        ref = reference if reference is not None else assemble_nominal(mech).q
        nearest = int(np.argmin(mech.distances(ref, Qm)))
    result = ModesResult(mech.name, holds, released.name, records, Qm, complete,
                         f"slice-continuation: {released.name} released, {cov.n_curves} "
                         "curves traced, crossings refined", nearest, cov.n_curves,
                         distinct_outputs(mech, Qm), mech.stamp, twins=twins)
    return mode_aspects(mech, generic, result, seed, limits, tol) if aspects else result


#: Solutions whose legs' assembly modes are multiplied (:func:`_products`), the first found.
PRODUCT_MODES = 8


def _products(mech: Mechanism, found: list[np.ndarray], fixed: Mapping[str, float],
              equations: HoldEquations | None, limits: Callable[[np.ndarray], bool] | None,
              rng: np.random.Generator) -> list[np.ndarray]:
    """The solutions ``found`` does not have among the products of its first
    :data:`PRODUCT_MODES` solutions' legs' assembly modes
    (:func:`closedchain.subchains.mode_products`): with every hold met, a loop that closes
    on joints of its own does so whatever the other loops' modes, so every product is a
    solution too (Solo-12 on its feet at its nominal pose: 4 a leg, 4⁴ = 256; the slice's
    curves reached 188 of them)."""
    from .subchains import seed_products

    new: list[np.ndarray] = []
    for rows in seed_products(mech, found[:PRODUCT_MODES], rng, equations=equations,
                              fixed=fixed, held=(), limits=limits):
        for q in rows[1:]:
            if mech.distances(q, np.array(found + new)).min() >= SAME_MODE:
                new.append(q)
    return new


def _canonical_order(mech: Mechanism, found: list[np.ndarray]) -> list[np.ndarray]:
    """The solutions in lexicographic order of their joint values (wrapped, to 1e-6), so
    that the numbering does not depend on the order the curves were traced in."""
    if len(found) < 2:
        return found
    X = np.round(mech.coordinates(mech.wrap(np.array(found)), wrapped=True), 6) \
        if mech.scalar_joints else np.round(mech.wrap(np.array(found)), 6)
    return [found[i] for i in np.lexsort(X.T[::-1])]


def mode_aspects(mech: Mechanism, generic: GenericRanks, result: ModesResult, seed: int,
                 limits: bool, tol: float) -> ModesResult:
    """``result`` with the aspect of each mode (see :func:`modes`)."""
    from dataclasses import replace

    from .aspects import aspect_graph, aspect_of
    from .scan import scan

    if generic.mobility > 2 or mech.n_actuated != generic.mobility:
        why = (f"aspects are computed for mobility 1 or 2 with exact actuation; this "
               f"mechanism has mobility {generic.mobility} and {mech.n_actuated} actuated "
               "degrees of freedom")
        return replace(result, aspects_note=why)
    sr = scan(mech, generic, seed=seed, limits=limits, tol=tol)
    graph = aspect_graph(mech, sr, tol)
    if graph.count is None:
        return replace(result, aspects_note=graph.reason)
    labels = tuple(aspect_of(mech, sr, graph, q, tol) for q in result.configurations)
    return replace(result, aspects=labels, aspect_count=graph.count)


#: How a traced curve may end and still have been followed whole: back at its start, at a
#: joint limit, or back on a cycle it had traced (:func:`closedchain.continuation.trace`).
_FOLLOWED = {"closed", "limit", "joined"}

def distinct_outputs(mech: Mechanism, Q: np.ndarray) -> int | None:
    """How many different end-effector output values the rows of ``Q`` have (positions
    divided by L, angles modulo 2π, to :data:`SAME_MODE`); ``None`` without outputs."""
    if mech.ee_frame_id is None or not mech.outputs:
        return None
    if len(Q) == 0:
        return 0
    cols = [POSE_COORDINATES.index(OUTPUT_POSE[o]) for o in mech.outputs]
    Y = ee_poses(mech, Q)[:, cols]
    angle = np.array([c >= 3 for c in cols])
    Y[:, ~angle] /= mech.length_scale
    kept: list[np.ndarray] = []
    for y in Y:
        if not any(float(np.linalg.norm(np.where(angle, np.angle(np.exp(1j * (y - k))), y - k)))
                   < SAME_MODE for k in kept):
            kept.append(y)
    return len(kept)
