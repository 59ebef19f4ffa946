"""What a scan returns: frozen results with read-only arrays, to and from ``scan.json``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..arrays import readonly
from ..classify import TYPES, Classification, GenericRanks
from ..holds import Hold
from ..mechanism import Mechanism


def _empty(shape: tuple[int, ...] = (0, 0)) -> np.ndarray:
    return readonly(np.zeros(shape))


@dataclass(frozen=True)
class SingularPoint:
    """A singular configuration not on a traced branch, with the full ``analyze`` record:
    an isolated one, or one where the tracing's extended system is degenerate.

    Attributes:
        classification: What ``analyze`` reports there.
        branches: At a bifurcation of a mobility-1 C-space: how many traced branches meet
            there (``None`` elsewhere).
        untraced: Where a slice's extended system is degenerate, so not traced: its
            solution converged here with nullity > 1 (two singular sets, or two sheets of
            the slice, meet here -- often all along a curve, which such points then sample;
            :func:`closedchain.scan.detect.singular_sets`).
    """

    classification: Classification
    branches: int | None = None
    untraced: bool = False

    def to_json(self) -> dict[str, Any]:
        """The ``analyze --json`` record of the point (plus ``branches_meeting`` at a
        bifurcation, ``untraced`` on an untraced singular set)."""
        d = self.classification.to_json()
        if self.branches is not None:
            d["branches_meeting"] = self.branches
        if self.untraced:
            d["untraced"] = True
        return d


@dataclass(frozen=True)
class SingularBranch:
    """A connected, sampled singular curve.

    Attributes:
        types: Singularity types along the branch (the most common record).
        actuator_singularity: ``degenerate`` / ``nondegenerate`` / ``None``.
        gosselin_angeles: ``I`` / ``II`` / ``III`` / ``None``.
        configurations: Ordered samples (joint values by name [rad, m]).
        closed: Whether the branch is a closed curve.
        traced: The type whose rank loss defines the branch: traced by continuation of its
            extended system, or found along a cover curve on which its σ_min stays below
            the tolerance (``source``).
        q: The samples as configuration vectors, shape ``(n, nq)`` (read-only).
        ends: For a branch traced by continuation that is not closed: how its tracing
            ended at each end (:attr:`closedchain.continuation.Curve.end`: ``limit`` where
            the joint limits cut it, ``failed``, ...); empty otherwise.
    """

    types: tuple[str, ...]
    actuator_singularity: str | None
    gosselin_angeles: str | None
    configurations: tuple[dict[str, Any], ...]
    closed: bool
    traced: str
    q: np.ndarray = field(repr=False, compare=False, default_factory=_empty)
    source: str = "extended-system"
    ends: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", readonly(self.q))

    def to_json(self) -> dict[str, Any]:
        """The branch's record in ``scan.json``."""
        d = {"types": list(self.types), "actuator_singularity": self.actuator_singularity,
             "gosselin_angeles": self.gosselin_angeles, "traced": self.traced,
             "closed": self.closed, "samples": len(self.configurations),
             "configurations": list(self.configurations)}
        if self.source != "extended-system":
            d["source"] = self.source
        if self.ends:
            d["ends"] = list(self.ends)
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any], mech: Mechanism) -> SingularBranch:
        """The branch of a :meth:`to_json` record, its samples as configurations of
        ``mech``."""
        cfg = tuple(d["configurations"])
        Q = np.array([mech.q_from_values(c, "scan.json branch") for c in cfg]) if cfg else \
            np.zeros((0, mech.nq))
        return cls(tuple(d["types"]), d["actuator_singularity"], d["gosselin_angeles"], cfg,
                   bool(d["closed"]), d["traced"], Q, d.get("source", "extended-system"),
                   tuple(d.get("ends", ())))


@dataclass(frozen=True)
class Cover:
    """The C-space samples: configurations, per-sample σ_min of each matrix, curve ids.

    Attributes:
        method: ``continuation`` or ``sampling``.
        q: Samples, shape ``(n, nq)`` (read-only).
        curve: The traced curve each sample is on, shape ``(n,)``.
        sigma: σ_min per type (and ``manipulability``, signed determinants) per sample.
        branches: Number of traced curves.
        step: Continuation step (nondimensional joint space).
        slice_joint: The joint held on a grid (mobility 2), else ``None``.
        closed: Which curves are closed.
        ends: How each curve's tracing ended (``closed``, ``limit``, ``failed``...;
            ``bwd/fwd`` for a curve traced both ways).
    """

    method: str
    q: np.ndarray
    curve: np.ndarray
    sigma: dict[str, np.ndarray]
    branches: int
    step: float
    slice_joint: str | None = None
    closed: dict[int, bool] = field(default_factory=dict)
    ends: dict[int, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", readonly(self.q))
        object.__setattr__(self, "curve", readonly(self.curve))
        object.__setattr__(self, "sigma", {k: readonly(v) for k, v in self.sigma.items()})

    def curve_ends(self) -> dict[str, int]:
        """How many traced curve ends there are of each kind (a curve traced both ways has
        two; a closed curve one ``closed``): ``limit`` counts where the joint limits cut
        the C-space."""
        out: dict[str, int] = {}
        for e in self.ends.values():
            for part in e.split("/"):
                if part:
                    out[part] = out.get(part, 0) + 1
        return dict(sorted(out.items()))

    def to_json(self) -> dict[str, Any]:
        """The cover's summary in ``scan.json`` (the samples go to ``cover.csv``)."""
        d: dict[str, Any] = {"configurations": len(self.q), "branches": self.branches,
                             "method": self.method, "step": self.step}
        if self.slice_joint:
            d["slice_joint"] = self.slice_joint
        if self.ends:
            d["curve_ends"] = self.curve_ends()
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
        nominal: The assembled nominal configuration, shape ``(nq,)`` (read-only).
        nearest: Distance (nondimensional joint space) from the nominal pose to the nearest
            singular configuration of each type, ``None`` if none was found.
        options: The scan's options (resolution, seed, limits, tol).
        row_space: The generic row-space basis of H used by the extended systems.
        hold: The holds that cut the slice scanned (empty: the whole C-space).
        slice_mobility: The slice's mobility (``None`` without holds).
        free_radius: With holds leaving two free end-effector positions: the radius [m] of
            the largest disk in them, centred at the nominal pose's values, holding no
            actuator-singular configuration of the slice (``None`` if there is none, or
            where the nominal pose does not assemble: no centre).
        mode_free_radius: With two free positions: the radius [m] of the largest disk
            about the same centre that the robot's own mode (the slice's configuration
            there assembled from the nominal one) covers with no singularity: no actuator
            singularity, no rim of its workspace, no joint limit
            (:mod:`closedchain.scan.zones`); ``None`` where undefined.
        aspects: The number of aspects: connected components of the C-space (or slice)
            minus the actuator singular set, on the cover (:mod:`closedchain.aspects`);
            ``None`` where undefined (:attr:`aspects_note` says why).
        aspects_note: Why the aspects are not defined (``None`` where they are).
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
    row_space: np.ndarray = field(repr=False, compare=False, default_factory=_empty)
    hold: tuple[Hold, ...] = ()
    slice_mobility: int | None = None
    free_radius: float | None = None
    mode_free_radius: float | None = None
    aspects: int | None = None
    aspects_note: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "nominal", readonly(self.nominal))
        object.__setattr__(self, "row_space", readonly(self.row_space))

    def counts(self) -> dict[str, dict[str, int]]:
        """Singular points and branches per type."""
        out = {k: {"points": 0, "branches": 0} for k in TYPES}
        for p in self.singular_points:
            for t in p.classification.types:
                out[t]["points"] += 1
        for b in self.singular_branches:
            for t in b.types:
                out[t]["branches"] += 1
        return out

    def to_json(self, mech: Mechanism) -> dict[str, Any]:
        """The ``scan.json`` document."""
        g = self.generic
        held = {"hold": {h.name: h.value for h in self.hold},
                "slice_mobility": self.slice_mobility,
                "free_radius": self.free_radius,
                "mode_free_radius": self.mode_free_radius} if self.hold else {}
        return {
            "mechanism": self.mechanism, "mobility": self.mobility, **held,
            "joints": mech.joint_names, "actuated": list(mech.actuated),
            "outputs": list(mech.outputs), "length_scale": mech.length_scale,
            "generic_ranks": {"constraint": g.constraint, "mobility": g.mobility,
                              "actuator": g.actuator, "end_effector": g.end_effector,
                              "samples": g.samples, "assembled": g.assembled, "tol": g.tol},
            "cover": self.cover.to_json(),
            "singular_points": [p.to_json() for p in self.singular_points],
            "singular_branches": [b.to_json() for b in self.singular_branches],
            "counts": self.counts(),
            "aspects": self.aspects,
            **({"aspects_note": self.aspects_note} if self.aspects_note else {}),
            "nominal": mech.q_to_values(self.nominal),
            "nearest_to_nominal": self.nearest,
            "options": self.options,
        }

    @classmethod
    def from_json(cls, d: dict[str, Any], mech: Mechanism) -> ScanResult:
        """The result of a ``scan.json`` document of ``mech``.

        The cover holds its summary only (the samples are in ``cover.csv``); points,
        branches, the nominal pose, distances and options are as scanned. The generic ranks
        are stamped with ``mech`` as it is now.

        Raises:
            KeyError, TypeError, ValueError: Not a scan.json of this format
                (:func:`closedchain.scan.io.read_scan` turns these into a clear error).
        """
        g = d["generic_ranks"]
        generic = GenericRanks(g["constraint"], g["mobility"], g["actuator"], g["end_effector"],
                               g["samples"], g["assembled"], g["tol"], mech.stamp)
        c = d["cover"]
        cover = Cover(c["method"], np.zeros((0, mech.nq)), np.zeros(0, dtype=int), {},
                      int(c["branches"]), float(c["step"]), c.get("slice_joint"))
        n_act = mech.n_actuated
        points = tuple(SingularPoint(Classification.from_json(p, n_act),
                                     p.get("branches_meeting"), bool(p.get("untraced")))
                       for p in d["singular_points"])
        branches = tuple(SingularBranch.from_json(b, mech) for b in d["singular_branches"])
        nominal = mech.q_from_values(d["nominal"], "scan.json nominal")
        hold = tuple(Hold(n, float(v), "joint" if n in mech.joint_names else "pose")
                     for n, v in d.get("hold", {}).items())
        return cls(d["mechanism"], int(d["mobility"]), generic, cover, points, branches,
                   nominal, dict(d["nearest_to_nominal"]), dict(d["options"]), hold=hold,
                   slice_mobility=d.get("slice_mobility"), free_radius=d.get("free_radius"),
                   mode_free_radius=d.get("mode_free_radius"), aspects=d.get("aspects"),
                   aspects_note=d.get("aspects_note"))
