"""Singular surfaces of a stack of slices, lofted between the slices' singular curves.

A stack (``scan --slices NAME=LO:HI:N``) holds, per slice, the traced singular branches
(curves) and isolated singular points of each type. Per type, :func:`loft` joins the
curves of neighbouring slices into triangle strips:

* every curve is resampled to the same number of points by arclength (a closed curve
  without repeating its first point, an isolated point as that point repeated);
* the curves of slice k and k+1 are matched greedily by the mean distance between
  corresponding points, minimised over the orientation (a curve traced the other way is
  reversed) and, for closed curves, over the cyclic start; a pair further apart than
  ``max_gap`` is not joined, and a curve left without a partner ends the surface there;
* a matched pair becomes a strip of two triangles per segment, wrapping round when both
  curves are closed; a curve keeps the orientation it was matched with all the way up the
  stack, so the triangles of a surface are consistently oriented (no twisted strips).
  Triangles of zero area (a curve lofted to a point: a cap) are dropped.

The coordinates are the slice's two free end-effector outputs (the outputs that are not
held, e.g. x, y [m]) and the slicing coordinate (yaw [rad] for a 3-RPR, z [m] for a
Delta), see :func:`surface_axes`. :func:`loft_curves` is the geometric core, on plain
arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..arrays import readonly
from ..holds import OUTPUT_POSE, POSE_COORDINATES, ee_poses
from ..mechanism import Mechanism
from ..scan.results import ScanResult
from ..scan.stack import SliceStack
from .style import COLORS, type_key

#: Points per resampled curve (default of :func:`loft`).
SAMPLES = 48


@dataclass(frozen=True)
class Curve:
    """A singular curve of one slice in its two free coordinates.

    Attributes:
        points: Ordered samples, shape ``(n, 2)`` [m or rad]; one row: an isolated point.
        closed: Whether the curve closes on itself (the last sample joins the first).
    """

    points: np.ndarray
    closed: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", readonly(np.atleast_2d(
            np.asarray(self.points, dtype=float))))


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh of one singularity type.

    Attributes:
        vertices: Vertex coordinates, shape ``(V, 3)``: the two free coordinates and the
            slicing coordinate [m or rad] (see ``axes`` and ``units``).
        faces: Vertex indices of each triangle, shape ``(F, 3)`` (int).
        kind: The type's colour key in :data:`closedchain.viz.style.COLORS`
            (``actuator/nondegenerate``, ``end_effector``...).
        axes: The coordinate names of the three columns, e.g. ``("x", "y", "yaw")``.
        units: Their units, e.g. ``("m", "m", "rad")``.
        strips: How many pairs of curves were joined (each a strip of triangles).
    """

    vertices: np.ndarray
    faces: np.ndarray
    kind: str
    axes: tuple[str, str, str] = ("x", "y", "z")
    units: tuple[str, str, str] = ("m", "m", "m")
    strips: int = field(default=0, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", readonly(np.asarray(self.vertices, dtype=float)))
        object.__setattr__(self, "faces", readonly(np.asarray(self.faces, dtype=np.int64)))


def resample(points: np.ndarray, closed: bool, m: int) -> np.ndarray:
    """``m`` points evenly spaced by arclength along a polyline.

    Args:
        points: The polyline, shape ``(n, d)``.
        closed: Closed: the segment from the last point back to the first counts, and
            the first point is not repeated at the end.
        m: How many points.

    Returns:
        Shape ``(m, d)``; an isolated point (or a curve of zero length) repeated.
    """
    P = np.atleast_2d(np.asarray(points, dtype=float))
    ext = np.vstack([P, P[:1]]) if closed and len(P) > 1 else P
    seg = np.linalg.norm(np.diff(ext, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 0])  # np.interp needs increasing abscissae
    ext = ext[keep]
    s = np.concatenate([[0.0], np.cumsum(seg[seg > 0])])
    if len(ext) < 2 or s[-1] <= 0:
        return np.repeat(P[:1], m, axis=0)
    t = np.linspace(0.0, s[-1], m, endpoint=not closed)
    return np.column_stack([np.interp(t, s, ext[:, c]) for c in range(P.shape[1])])


def _candidates(m: int, a_closed: bool, b_closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays (K, m) pairing the samples of A with those of B: B forward and
    reversed, with every cyclic start of B (B closed) or of A (A closed, B open; A keeps its
    direction)."""
    base = np.arange(m)
    shifts = (base[None, :] + base[:, None]) % m  # row s: start at s
    if b_closed:
        ib = np.vstack([shifts, shifts[:, ::-1]])
        ia = np.broadcast_to(base, ib.shape)
    elif a_closed:
        ia = np.vstack([shifts, shifts])
        ib = np.vstack([np.broadcast_to(base, (m, m)), np.broadcast_to(base[::-1], (m, m))])
    else:
        ia = np.broadcast_to(base, (2, m))
        ib = np.vstack([base, base[::-1]])
    return ia, ib


def align(A: np.ndarray, B: np.ndarray, a_closed: bool, b_closed: bool
          ) -> tuple[float, np.ndarray, np.ndarray]:
    """The best correspondence between two resampled curves.

    Args:
        A: The lower curve, shape ``(m, d)``, in the order it keeps.
        B: The upper curve, shape ``(m, d)``.
        a_closed: Whether A is closed.
        b_closed: Whether B is closed.

    Returns:
        (mean distance between corresponding points, indices into A, indices into B), the
        index arrays of shape ``(m,)``: A's keep its direction, B's may be reversed.
    """
    ia, ib = _candidates(len(A), a_closed, b_closed)
    cost = np.linalg.norm(A[ia] - B[ib], axis=2).mean(axis=1)
    k = int(np.argmin(cost))
    return float(cost[k]), np.array(ia[k]), np.array(ib[k])


def _strip(ga: np.ndarray, gb: np.ndarray, closed: bool) -> np.ndarray:
    """Two triangles per segment between two index rows of equal length (wrapping round
    when closed), consistently oriented along ``ga``."""
    m = len(ga)
    i = np.arange(m if closed else m - 1)
    j = (i + 1) % m
    return np.vstack([np.column_stack([ga[i], ga[j], gb[j]]),
                      np.column_stack([ga[i], gb[j], gb[i]])])


def loft_curves(layers: Sequence[Sequence[Curve]], heights: Sequence[float], kind: str, *,
                samples: int = SAMPLES, max_gap: float | None = None,
                axes: tuple[str, str, str] = ("x", "y", "z"),
                units: tuple[str, str, str] = ("m", "m", "m")) -> Mesh:
    """Loft the curves of consecutive layers into one mesh.

    Args:
        layers: Per layer (slice), its curves (of one type), in stacking order.
        heights: The slicing coordinate of each layer [m or rad].
        kind: The mesh's type (colour key).
        samples: Points per resampled curve (at least 3).
        max_gap: Curves of neighbouring layers whose corresponding points are further
            apart than this on average [m or rad] are not joined. Default: a quarter of
            the largest extent of all the curves in the two free coordinates.
        axes: Names of the mesh's three coordinates.
        units: Their units.

    Returns:
        The mesh (no faces when nothing could be joined).

    Raises:
        ValueError: ``layers`` and ``heights`` differ in length, or ``samples`` < 3.
    """
    if len(layers) != len(heights):
        raise ValueError("one height per layer")
    if samples < 3:
        raise ValueError("samples must be at least 3")
    m = samples
    R = [[resample(c.points, c.closed, m) for c in layer] for layer in layers]
    every = [r for layer in R for r in layer]
    if not every:
        return Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), kind, axes, units)
    P = np.vstack(every)
    if max_gap is None:
        max_gap = 0.25 * float(np.ptp(P, axis=0).max())
    # every resampled curve is a block of m vertices; block b starts at vertex b * m
    start = np.cumsum([0] + [len(layer) for layer in R])
    z = np.concatenate([np.full(m * len(layer), float(h)) for layer, h in zip(R, heights,
                                                                             strict=True)])
    V = np.column_stack([P, z])
    order = {b: np.arange(m) for b in range(len(every))}  # each curve's kept direction
    faces: list[np.ndarray] = []
    strips = 0
    for k in range(len(R) - 1):
        lower, upper = layers[k], layers[k + 1]
        pairs = []
        for i, (ci, Ai) in enumerate(zip(lower, R[k], strict=True)):
            ga = order[start[k] + i]
            for j, (cj, Bj) in enumerate(zip(upper, R[k + 1], strict=True)):
                cost, ia, ib = align(Ai[ga], Bj, ci.closed, cj.closed)
                if cost <= max_gap:
                    pairs.append((cost, i, j, ga[ia], ib))
        used_i: set[int] = set()
        used_j: set[int] = set()
        for _, i, j, ia, ib in sorted(pairs, key=lambda p: p[0]):
            if i in used_i or j in used_j:
                continue
            used_i.add(i)
            used_j.add(j)
            a, b = start[k] + i, start[k + 1] + j
            order[b] = ib
            closed = lower[i].closed and upper[j].closed
            faces.append(_strip(a * m + ia, b * m + ib, closed))
            strips += 1
    F = np.vstack(faces) if faces else np.zeros((0, 3), dtype=np.int64)
    if len(F):
        T = V[F]
        area = np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)
        scale = float(np.ptp(V, axis=0).max()) or 1.0
        F = F[area > 1e-12 * scale * scale]
    used, F = np.unique(F, return_inverse=True)  # keep only the vertices the faces use
    return Mesh(V[used], F.reshape(-1, 3), kind, axes, units, strips)


def surface_axes(stack: SliceStack, mech: Mechanism
                 ) -> tuple[list[int], tuple[str, str, str], tuple[str, str, str]] | None:
    """The coordinates of a stack's surfaces: the first two end-effector outputs that are
    neither held nor sliced, then the slicing coordinate.

    Returns:
        (columns of :func:`closedchain.holds.ee_poses` of the two free outputs, the three
        names, their units), or ``None`` when the slices do not leave two free outputs
        (no end effector, or a mobility-1 slice): there is no surface to loft.
    """
    if mech.ee_frame_id is None:
        return None
    held = {stack.axis.name} | {h.name for s in stack.slices if isinstance(s, ScanResult)
                                for h in s.hold}
    free = [OUTPUT_POSE[o] for o in mech.outputs if OUTPUT_POSE[o] not in held][:2]
    if len(free) < 2:
        return None
    name = stack.axis.name

    def unit(c: str) -> str:
        if c in POSE_COORDINATES:
            return "m" if c in ("x", "y", "z") else "rad"
        return "rad" if mech.joint(c).is_angle else "m"

    return ([POSE_COORDINATES.index(c) for c in free], (free[0], free[1], name),
            (unit(free[0]), unit(free[1]), unit(name)))


def _pieces(X: np.ndarray, angular: Sequence[bool]) -> list[np.ndarray]:
    """Cut a curve where an angular coordinate wraps round (a jump above π)."""
    if len(X) < 2 or not any(angular):
        return [X]
    jump = (np.abs(np.diff(X[:, list(angular)], axis=0)) > np.pi).any(axis=1)
    return np.split(X, np.nonzero(jump)[0] + 1)


def slice_curves(mech: Mechanism, result: ScanResult, cols: Sequence[int],
                 angular: Sequence[bool] = (False, False)) -> dict[str, list[Curve]]:
    """A slice's singular branches and points as curves in the free coordinates, by type.

    Args:
        mech: The mechanism.
        result: The slice's scan.
        cols: The two columns of :func:`closedchain.holds.ee_poses` to keep.
        angular: Which of the two are angles (a curve is cut where one wraps round).
    """
    out: dict[str, list[Curve]] = {}
    for b in result.singular_branches:
        if not len(b.q):
            continue
        X = ee_poses(mech, b.q)[:, list(cols)]
        pieces = _pieces(X, angular)
        key = type_key(b.types, b.actuator_singularity, b.traced)
        out.setdefault(key, []).extend(Curve(p, b.closed and len(pieces) == 1) for p in pieces)
    for p in result.singular_points:
        c = p.classification
        X = ee_poses(mech, mech.q_from_values(c.q, "scan.json point")[None])[:, list(cols)]
        out.setdefault(type_key(c.types, c.actuator_singularity), []).append(Curve(X, True))
    return out


def loft(stack: SliceStack, mech: Mechanism, *, samples: int = SAMPLES,
         max_gap: float | None = None) -> list[Mesh]:
    """The singular surfaces of a stack: per type, its slices' curves lofted (see the
    module's description).

    Args:
        stack: The stack (a slice that failed is a gap: surfaces end at it).
        mech: The mechanism it was scanned from.
        samples: Points per resampled curve.
        max_gap: See :func:`loft_curves` (in the free coordinates' units).

    Returns:
        One mesh per type that has at least one joined pair of curves, in the order of
        :data:`closedchain.viz.style.COLORS`; none when the slices leave no two free outputs.
    """
    ax = surface_axes(stack, mech)
    if ax is None:
        return []
    cols, names, units = ax
    angular = [u == "rad" for u in units[:2]]
    per_slice = [slice_curves(mech, s, cols, angular) if isinstance(s, ScanResult) else {}
                 for s in stack.slices]
    heights = stack.axis.values()
    kinds = sorted({k for d in per_slice for k in d}, key=lambda k: (
        list(COLORS).index(k) if k in COLORS else len(COLORS), k))
    meshes = [loft_curves([d.get(kind, []) for d in per_slice], heights, kind,
                          samples=samples, max_gap=max_gap, axes=names, units=units)
              for kind in kinds]
    return [m for m in meshes if len(m.faces)]
