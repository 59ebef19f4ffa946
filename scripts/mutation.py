"""Mutation testing on demand: one deliberate bug at a time, the tests that guard it, a score.

Each mutant below replaces one exact snippet of library code by a wrong one (a flipped
comparison, a dropped check, a wrong scale, a skipped step) -- bugs of the kind a refactor
makes, chosen where a wrong answer would still look plausible. For each mutant the script
copies the project to a scratch folder, applies the mutant there (the working tree is never
touched), and runs the test files that cover the mutated module (``TESTS``), stopping at the
first failure. A mutant is *killed* when a test fails (or the run exceeds ``--timeout``),
*survived* otherwise. Mutants that cannot change any observable result are listed in
``EQUIVALENT`` with the reason and left out of the score.

Usage::

    python scripts/mutation.py                 # every mutant (about 20-40 min on 2 cores)
    python scripts/mutation.py --list          # the mutants
    python scripts/mutation.py --only sweep-resume-reruns cont-no-jump-guard
    python scripts/mutation.py --module sweep  # mutants of one module
    python scripts/mutation.py --json out.json # also write the results

Not part of CI (it runs the selected tests once per mutant).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutant:
    """One bug: in ``file`` replace ``old`` (which must occur exactly once) by ``new``."""

    id: str
    file: str
    old: str
    new: str
    why: str


M = Mutant
MUTANTS: list[Mutant] = [
    # --- loops / constraints
    M("revolute-xa-twice", "closedchain/loops/revolute.py",
      'np.einsum("kij,ki->kj", A.R[:, :, :2], zb)',
      'np.einsum("kij,ki->kj", A.R[:, :, [0, 0]], zb)',
      "the revolute residual uses x_A twice"),
    M("revolute-jacobian-sign", "closedchain/loops/revolute.py",
      "dw = A.J[:, 3:] - B.J[:, 3:]", "dw = B.J[:, 3:] - A.J[:, 3:]",
      "revolute angular rows of H negated"),
    M("point-jacobian-frame", "closedchain/loops/point.py",
      "A.J[:, :3] - B.J[:, :3]", "A.J[:, 3:] - B.J[:, 3:]",
      "point loop Jacobian from the angular rows"),
    M("weld-adjoint", "closedchain/loops/weld.py",
      "D[:, :3] += cross((B.p - A.p)[:, :, None], A.J[:, 3:], axis=1)",
      "D[:, :3] += 0.0",
      "weld Jacobian without A's twist moved to B's origin (the Ad term)"),
    M("constraints-scaled-residual", "closedchain/constraints.py",
      "    if scaled:\n        r *= c.r_scale\n    return r, None",
      "    return r, None",
      "cheap residual not scaled (continuation in physical units)"),
    M("constraints-rows-first-design", "closedchain/constraints.py",
      "    c = _stacked(plans).take(tags)",
      "    c = p0.consts",
      "a sweep batch's shared pass places every design's frames and scales as the first's"),
    M("constraints-cross-sign", "closedchain/constraints.py",
      "(1, 5, 0, 1.0), (2, 3, 1, 1.0)", "(1, 5, 0, -1.0), (2, 3, 1, 1.0)",
      "one entry of -[p]x in the batch frame Jacobians has the wrong sign"),
    M("mechanism-normalize-batch", "closedchain/mechanism.py",
      "Q[:, self._cont_q], Q[:, self._cont_q + 1] = c / n, s / n",
      "Q[:, self._cont_q], Q[:, self._cont_q + 1] = c, s",
      "normalize_batch leaves continuous joints' (cos, sin) off the unit circle"),
    M("constraints-ee-scale", "closedchain/constraints.py",
      "Je = Je * (c.out_scale[..., :, None] / c.v_scale[..., None, :])",
      "Je = Je / c.v_scale[..., None, :]", "J_e not nondimensionalised"),
    # --- mechanism
    M("mechanism-ff-translation-scale", "closedchain/mechanism.py",
      '"free": (True, True, True, False, False, False)',
      '"free": (False, False, False, False, False, False)',
      "free-flyer translation not divided by the length scale"),
    M("mechanism-planar-scale", "closedchain/mechanism.py",
      '"planar": (True, True, False)', '"planar": (False, False, False)',
      "planar joint translation not divided by the length scale"),
    M("mechanism-actuated-multidof", "closedchain/mechanism.py",
      "act_v = [j.idx_v + k for j in joints if j.actuated for k in range(j.nv)]",
      "act_v = [j.idx_v for j in joints if j.actuated for k in range(j.nv)]",
      "an actuated multi-DoF joint gives one index nv times"),
    M("mechanism-mimic-multiplier", "closedchain/mechanism.py",
      "locked[mj] = locked[leader] * mult + off", "locked[mj] = locked[leader] + off",
      "a locked mimic joint ignores its multiplier"),
    M("mechanism-loop-length-rows", "closedchain/mechanism.py",
      "rs[[lp.rows.start + k for k in lp.kind.length_rows]] = 1.0 / L",
      "rs[[lp.rows.start + k for k in lp.kind.length_rows]] = 1.0",
      "loop length rows not divided by L"),
    # --- linalg / classify
    M("linalg-rank-strict", "closedchain/linalg.py",
      "np.sum((s > tol * top[..., None])", "np.sum((s > 10 * tol * top[..., None])",
      "rank threshold ten times the tolerance"),
    M("linalg-top-sv-min", "closedchain/linalg.py",
      "return np.sqrt(np.maximum(np.linalg.eigvalsh(G)[:, -1], 0.0))",
      "return np.sqrt(np.maximum(np.linalg.eigvalsh(G)[:, 0], 0.0))",
      "σ_min instead of σ₁ as scale"),
    M("linalg-sv2-det-sign", "closedchain/linalg.py",
      "np.abs(a * d - b * c) / s1", "np.abs(a * d + b * c) / s1",
      "the 2 x 2 closed form's smaller singular value from a wrong determinant"),
    M("linalg-rs-no-fallback", "closedchain/linalg.py",
      "low = np.flatnonzero(s[:, rank - 1] <= tol * s[:, 0])",
      "low = np.flatnonzero(s[:, rank - 1] < 0)",
      "a configuration that loses rank keeps the QR's null space (too small)"),
    M("linalg-manip-det-a", "closedchain/linalg.py",
      "vol[ok] = np.abs(db[ok] / da[ok])",
      "vol[ok] = np.abs(db[ok])",
      "the square case's manipulability volume forgets the actuators' determinant"),
    M("linalg-manip-sqrt", "closedchain/linalg.py",
      "volume = np.sqrt(np.prod(lam, axis=1))", "volume = np.prod(lam, axis=1)",
      "manipulability volume without the square root"),
    M("classify-ee-rank-scale", "closedchain/classify.py",
      "rE = linalg.rank(sE, tol, ee_scale)", "rE = linalg.rank(sE, tol, 1.0)",
      "end-effector rank scaled by 1 instead of σ₁(J_e)"),
    M("classify-underactuated-full", "closedchain/classify.py",
      "k_full = dimT if na >= m else min(na, dimT)", "k_full = dimT",
      "under-actuated mechanisms use dim T as full actuator rank"),
    M("classify-ga-swap", "closedchain/classify.py",
      "ga = np.where(~cs_all & (act | ee), 2 * act + ee, 0)",
      "ga = np.where(~cs_all & (act | ee), act + 2 * ee, 0)",
      "Gosselin-Angeles types I and II swapped"),
    M("classify-manip-at-ee-sing", "closedchain/classify.py",
      "vol[rows] = np.where(sing, 0.0, v)", "vol[rows] = v",
      "manipulability volume not zero at an end-effector singularity"),
    M("classify-closure-check", "closedchain/classify.py",
      "if closure_tol is not None and N and res_scaled.max() > closure_tol:",
      "if False:", "configurations off the loops classified"),
    M("classify-generic-max", "closedchain/classify.py",
      "rg = int(rH.max())", "rg = int(rH.min())", "generic rank as the minimum"),
    # --- degeneracy / second order / singular
    M("degeneracy-threshold", "closedchain/degeneracy.py",
      "cands = [v] if np.linalg.norm(o) <= 1e-5 * max(",
      "cands = [v] if np.linalg.norm(o) <= 1e3 * max(",
      "second-order degeneracy threshold raised to 1e3"),
    M("degeneracy-always-degenerate", "closedchain/degeneracy.py",
      "if reached >= distance - 1e-9:", "if True:", "every actuator singularity degenerate"),
    # --- continuation
    M("cont-no-jump-guard", "closedchain/continuation.py",
      "ok &= d < 2.5 * step[A]", "ok &= d < np.inf", "no-branch-jump guard removed"),
    M("cont-closed-direction", "closedchain/continuation.py",
      'closed = (back < 0.75 * h) & (np.einsum("ij,ij->i", Tq, Tq0[A[fi]]) > 0)',
      "closed = back < 0.75 * h", "a curve is closed when it passes its start either way"),
    M("cont-link-straight-only", "closedchain/continuation.py",
      "    ok = turn_ok & (chord_ok | (dn < 0.25 * h))",
      "    ok = (np.abs(ct) > 0.9) & (chord_ok | (dn < 0.25 * h))",
      "tracers on a sharply turning curve never meet (tangents within 25° only)"),
    M("cont-link-offset-ignored", "closedchain/continuation.py",
      "    return ok & ((off < _OFFSET * h) | sharp)",
      "    return ok",
      "heads of two parallel curves a fraction of a step apart are linked as one"),
    M("cont-link-sharp-offset", "closedchain/continuation.py",
      "    return ok & ((off < _OFFSET * h) | sharp)",
      "    return ok & (off < _OFFSET * h)",
      "the offset refuses links where a tracer just turned sharply too (a judgement:"
      " it changes only the Delta's singular curves, no test tells which is right)"),
    M("cont-reach-offset-ignored", "closedchain/continuation.py",
      "            near[near] = (off < _OFFSET * h) | singular[si[near]]",
      "            near[near] = True",
      "a seed passed over counts as reached by a parallel curve's samples"),
    M("cont-closed-offset-ignored", "closedchain/continuation.py",
      "                closed[ci] = _chord_cosines(bs,",
      "                closed[ci] = 0 * _chord_cosines(bs,",
      "a curve that winds on is closed after its first lap"),
    M("cont-no-overlap-trim", "closedchain/continuation.py",
      "        a, b = trim[(k, j)]\n",
      "        a, b = 0, 0\n",
      "the overlap of two tracers that crossed is kept (the curve steps back)"),
    M("cover-aligned-runs-on", "closedchain/scan/cover.py",
      "U[i], done[i] = U[i] @ U[i - d], done[i - d]",
      "U[i], done[i] = U[i] @ U[i - d], done[i]",
      "a curve's aligned frames run on from the previous curve's in the stack"),
    M("pairs-pruned-past-the-radius", "closedchain/aspects.py",
      "                near = np.abs(Yo[i, d] - Yo[j, d]) <= side\n",
      "                near = np.abs(Yo[i, d] - Yo[j, d]) <= (side if d < 3 else side / 2)\n",
      "close pairs pruned on the extra principal coordinates at half the radius"),
    M("aspects-chord-no-norm", "closedchain/aspects.py",
      "k = np.argmin(nb[None, :] - 2.0 * (A @ EB.T), axis=1)",
      "k = np.argmin(-2.0 * (A @ EB.T), axis=1)",
      "the nearest chord forgets |b|²: the largest dot product, not the nearest row"),
    M("refine-failed-still-blocks", "closedchain/scan/detect.py",
      "if blocked[k] or (tried[k] and refined[k] is None):",
      "if blocked[k]:",
      "a detection whose refinement failed still hides the detections near it"),
    M("newton-merged-first-system", "closedchain/continuation.py",
      "_newton_batch(TaggedSystem([c[0] for c in calls]),",
      "_newton_batch(TaggedSystem([calls[0][0] for c in calls]),",
      "merged Newton calls solve every row on the first call's system"),
    M("newton-stall-no-floor", "closedchain/continuation.py",
      "failed[act[(lo > STALL_FLOOR) & (hi - lo <= STALL_RTOL * lo)]] = True",
      "failed[act[hi - lo <= STALL_RTOL * lo]] = True",
      "a refinement row whose residual levels off near zero (round-off) given up too"),
    M("newton-stall-no-plateau-test", "closedchain/continuation.py",
      "failed[act[(lo > STALL_FLOOR) & (hi - lo <= STALL_RTOL * lo)]] = True",
      "failed[act[lo > STALL_FLOOR]] = True",
      "a refinement row given up after four iterates above the floor, converging or not"),
    M("lockstep-newton-key-no-stall", "closedchain/continuation.py",
      '_merged_newton_batch, ("newton_batch", key, tol, max_iter, reach, stall),',
      '_merged_newton_batch, ("newton_batch", key, tol, max_iter, reach),',
      "a lock-step Newton call with stall merged into plain ones (the first call's options)"),
    M("cont-newton-tol", "closedchain/continuation.py",
      "tol: float = 1e-12, sample_tangents: bool = True) -> list[Linked]:",
      "tol: float = 1e-6, sample_tangents: bool = True) -> list[Linked]:",
      "the tracer's corrector stops at 1e-6"),
    # --- scan
    M("within-bound-too-tight", "closedchain/mechanism.py",
      'near = np.einsum("pc,pc->p", d, d) < cut * cut',
      'near = np.einsum("pc,pc->p", d, d) < 0.8 * cut * cut',
      "a free flyer's nearness test drops pairs its joints' bound should have kept"),
    M("within-gap-too-tight", "closedchain/mechanism.py",
      "        keep = np.abs(d) * scale[c] < cut\n",
      "        keep = np.abs(d) * scale[c] < 0.9 * cut\n",
      "the nearness test's one-joint gap filter drops pairs its bound should have kept"),
    M("within-gap-unwrapped", "closedchain/mechanism.py",
      "        if angle[c]:\n            d = wrap_difference(d)\n",
      "        if False:\n            d = wrap_difference(d)\n",
      "the nearness test's one-joint gap taken on unwrapped angles"),
    M("within-full-bound-too-tight", "closedchain/mechanism.py",
      "                ka, kb = np.nonzero(lower < cut)\n",
      "                ka, kb = np.nonzero(lower < 0.9 * radius)\n",
      "a free flyer's unfiltered nearness test drops pairs its joints' bound should keep"),
    M("joint-part-unwrapped", "closedchain/mechanism.py",
      "                d[..., self._lin_rev] = wrap_difference(d[..., self._lin_rev])\n",
      "                pass\n",
      "the joints' lower bound of a distance taken on unwrapped angles"),
    M("mechanism-gap-no-wrap", "closedchain/mechanism.py",
      "        if col in self._angle_cols:\n", "        if False:\n",
      "the linking hook's joint-gap bound taken on unwrapped angles (prunes pairs it must keep)"),
    M("scan-no-det-sign-change", "closedchain/scan/detect.py",
      "ch = (np.sign(d) != np.sign(nd)) & two", "ch = np.zeros(len(d), dtype=bool)",
      "det sign-change detector dropped"),
    M("scan-no-minima", "closedchain/scan/detect.py",
      "i = np.flatnonzero(mins & two)",
      "i = np.zeros(0, dtype=int)", "small local minima not refined"),
    M("polyline-bound-no-segments", "closedchain/scan/detect.py",
      "need[:, seg] |= _to_segments(DJ[:, seg], SJ, SSJ) < cut",
      "need[:, seg] |= _to_segments(DJ[:, seg], SJ, SSJ) < 0 * cut",
      "a free flyer's polyline distances drop the rows only a segment's bound keeps"),
    M("polyline-bound-vertices-tight", "closedchain/scan/detect.py",
      'need = np.einsum("nmc,nmc->nm", DJ, DJ) < cut * cut',
      'need = np.einsum("nmc,nmc->nm", DJ, DJ) < 0.8 * cut * cut',
      "a free flyer's polyline distances prune vertices their bound should have kept"),
    M("degenerate-two-laps", "closedchain/scan/detect.py",
      "            elif back[i].closed:", "            elif False:",
      "a degenerate cycle that closed the other way joined to the failed lap: two laps"),
    M("cover-configs-stale", "closedchain/scan/cover.py",
      "        self._configs = None\n        self.frames += list(T)",
      "        self.frames += list(T)",
      "the cover's sample array kept across an add: the nearness tests miss the new curve"),
    M("scan-no-branch-switching", "closedchain/scan/cover.py",
      "    for qs in points:\n        cone = ", "    for qs in points[:0]:\n        cone = ",
      "bifurcation branch switching skipped"),
    M("scan-no-held-seeds", "closedchain/scan/cover.py",
      "        guesses += list(Gh)",
      "        guesses += []", "held-joint seeds dropped"),
    M("scan-no-sphere-seeds", "closedchain/scan/cover.py",
      "    if k <= generic.mobility:\n        return []",
      "    if True:\n        return []", "sphere seeds at bifurcations dropped"),
    M("scan-min-run", "closedchain/scan/detect.py", "MIN_RUN = 3", "MIN_RUN = 10**6",
      "singular branches along a cover curve never recognised"),
    M("scan-refine-far", "closedchain/scan/detect.py",
      "ok &= mech.row_distances(Q, qz) <= REFINE_RADIUS",
      "ok &= mech.row_distances(Q, qz) < 0.0", "every refined detection rejected"),
    M("scan-refine-reach", "closedchain/scan/detect.py", "REFINE_REACH = 3.0",
      "REFINE_REACH = 0.0", "every refinement given up at its first step"),
    M("scan-nearest", "closedchain/scan/run.py",
      "nearest[kind] = min(ds) if ds else None", "nearest[kind] = max(ds) if ds else None",
      "nearest singularity is the farthest"),
    M("zones-limit-unrefined", "closedchain/scan/zones.py",
      "    at = mech.nearest_limit(q0)\n    if at is None:",
      "    at = mech.nearest_limit(q0)\n    if True:",
      "a disk ended by a joint limit keeps the ray's event, not the limit curve's foot"),
    M("zones-limit-spread", "closedchain/scan/zones.py",
      "spread = min(2 * math.pi / rays, math.pi / 2)", "spread = 2 * math.pi / rays",
      "a limit's foot searched within sin(2 pi / rays): nowhere for one ray"),
    M("zones-free-unrefined", "closedchain/scan/zones.py", "if d_min - gap < best:",
      "if d_min < best:", "the free radius is the nearest branch sample's, not refined"),
    M("zones-no-jump-guard", "closedchain/scan/zones.py", "JUMP = 4.0", "JUMP = 1e9",
      "a ray step may land anywhere (another branch taken for the ray's own)"),
    M("zones-no-resume", "closedchain/scan/zones.py", "RESUMES = 4", "RESUMES = 0",
      "a jump onto another sheet taken for a singularity"),
    M("zones-one-section", "closedchain/scan/zones.py", "SECTIONS = 8", "SECTIONS = 1",
      "events located to a fifth of a step"),
    M("zones-no-limits", "closedchain/scan/zones.py",
      'why = np.where((why == "") & ~self.limits.batch(R), "limit", why)',
      'why = why', "rays go through the joint limits"),
    M("zones-no-reach", "closedchain/scan/zones.py",
      'why = np.where(ok & (self.mech.row_distances(Q, R) <= reach), "", "end_effector")',
      'why = np.where(ok, "", "end_effector")', "a ray step's joint motion unchecked"),
    M("zones-range-swapped", "closedchain/scan/zones.py", "return v0 - down, v0 + up",
      "return v0 - up, v0 + down", "the mode's range mirrored about the nominal"),
    M("zones-touch-ignored", "closedchain/scan/zones.py", "hit = best < self.tol",
      "hit = best < 0.0", "an end-effector determinant that touches zero passed as regular"),
    M("zones-redundant-none", "closedchain/scan/zones.py",
      "if mech.n_actuated < generic.mobility or not nominal.is_closed():",
      "if mech.n_actuated != generic.mobility or not nominal.is_closed():",
      "no mode range for a redundantly actuated robot (its stack sampled instead)"),
    M("stack-order", "closedchain/scan/stack.py",
      "out = [got[i] for i in range(len(jobs))]",
      "out = [o for part in parts for o in part]",
      "the workers' slices put back share after share, not in the stack's order"),
    M("stack-progress-untold", "closedchain/scan/stack.py",
      "        tick()  # (the caller's progress: a slice done, scanned or not)\n",
      "        pass\n",
      "a stack's progress bar never told of a slice done"),
    M("stack-progress-pool-uncounted", "closedchain/scan/stack.py",
      "LocalPool(workers, counter=counter) as pool:", "LocalPool(workers) as pool:",
      "a stack's progress bar not told of the slices its pool's workers finish"),
    M("stack-shares-contiguous", "closedchain/scan/stack.py",
      "return [list(range(w, n, workers)) for w in range(workers)]",
      "return [list(range(n))[w * -(-n // workers):(w + 1) * -(-n // workers)]"
      " for w in range(workers)]",
      "each worker given a contiguous run of slices (one share may hold a dear end)"),
    # --- holds (slices)
    M("holds-yaw-transposed", "closedchain/holds.py",
      "return np.arctan2(R[:, 1, 0], R[:, 0, 0])", "return np.arctan2(R[:, 0, 1], R[:, 0, 0])",
      "yaw read from the transposed rotation (the opposite angle)"),
    M("holds-yaw-rate", "closedchain/holds.py",
      "level * (sp / cp)[:, None] + wz", "level * (sp / cp)[:, None] - wz",
      "the yaw rate's vertical part with the wrong sign"),
    M("holds-pitch-rate", "closedchain/holds.py",
      "out[:, n] = cy[:, None] * wy - sy[:, None] * wx",
      "out[:, n] = cy[:, None] * wy + sy[:, None] * wx", "the pitch rate's sign of ω_x"),
    M("holds-angle-unwrapped", "closedchain/holds.py",
      "d[:, self._angle_rows] = wrap_difference(d[:, self._angle_rows])",
      "d[:, self._angle_rows] = d[:, self._angle_rows]",
      "an angle hold beside a position hold not wrapped"),
    M("holds-continuous-atan", "closedchain/holds.py",
      "np.arctan2(Q[:, j.idx_q + 1], Q[:, j.idx_q])",
      "np.arctan2(Q[:, j.idx_q], Q[:, j.idx_q + 1])",
      "a continuous joint's angle read with cos and sin swapped"),
    M("holds-slice-mobility-min", "closedchain/holds.py",
      "return generic.mobility - int(linalg.rank(s, generic.tol, 1.0).max())",
      "return generic.mobility - int(linalg.rank(s, generic.tol, 1.0).min())",
      "the holds' generic rank the smallest over the samples, not the largest"),
    # --- extended systems
    M("singular-bracket-sign", "closedchain/singular.py",
      "J[:, 2 * nr:nr + nc, :nv] += self._bracket(", "J[:, 2 * nr:nr + nc, :nv] -= self._bracket(",
      "the angular rows' Lie bracket subtracted"),
    M("rejoin-bound-prunes-all", "closedchain/continuation.py",
      "np.flatnonzero(lower[0] < 0.5 * h * (1 + 1e-9))", "np.flatnonzero(lower[0] < 0.0)",
      "the rejoin check's lower bounds rule out every sample (no head ever rejoins)"),
    M("singular-fd-order", "closedchain/singular.py",
      "dc_dq = np.swapaxes(cond(K) - cond(K + n), 1, 2) / (2 * FD_EPS)",
      "dc_dq = np.swapaxes(cond(K + n) - cond(K), 1, 2) / (2 * FD_EPS)",
      "the finite-difference Jacobian's neighbours swapped (its sign)"),
    M("singular-directional-scale", "closedchain/singular.py",
      "J[:, nr:2 * nr, :nv] = (H[K:2 * K] - H[2 * K:]) / (2 * FD_EPS)",
      "J[:, nr:2 * nr, :nv] = (H[K:2 * K] - H[2 * K:]) / FD_EPS",
      "the directional derivative of H y twice too large"),
    M("singular-cone-complement", "closedchain/singular.py",
      "W = P @ (P.T @ U[:, rank:])", "W = U[:, rank:] - P @ (P.T @ U[:, rank:])",
      "the tangent cone conditioned on the identically vanishing rows, not the obstructions"),
    M("singular-left-sign", "closedchain/singular.py",
      '                - np.einsum("...ji,...j->...i", H, mu @ self.P.T)',
      '                + np.einsum("...ji,...j->...i", H, mu @ self.P.T)',
      "the left form's residual inconsistent with its Jacobian"),
    M("singular-no-metric", "closedchain/singular.py",
      "        self.metric = (mech.coordinates, mech.coordinate_distances) \\\n"
      "            if mech.scalar_joints else None",
      "        self.metric = None",
      "singular curves' rejoin check without the joint-value metric (the per-row fallback)"),
    M("singular-no-rejoin", "closedchain/singular.py",
      "    def distances(self, q: np.ndarray, Q: np.ndarray) -> np.ndarray:\n"
      "        \"\"\"Nondimensional joint-space distances from configuration",
      "    def _distances(self, q: np.ndarray, Q: np.ndarray) -> np.ndarray:\n"
      "        \"\"\"Nondimensional joint-space distances from configuration",
      "no per-row distances for singular curves: their rejoin check off without the metric"),
    M("singular-fd-blocks-all-holds", "closedchain/singular.py",
      "parts = [rows(Z[a:a + block], self._held_rows(holds, a, a + block, K))",
      "parts = [rows(Z[a:a + block], holds)",
      "the finite-difference and bracket blocks of a merged stack each given every row's "
      "held values"),
    M("singular-left-brackets-sign", "closedchain/singular.py",
      "u, V = Y[:, : self.nm], -(Y[:, self.nm:] @ self.P.T)",
      "u, V = Y[:, : self.nm], Y[:, self.nm:] @ self.P.T",
      "the left form's bracket derivative of Mᵀu + HᵀPμ, not of its residual Mᵀu − HᵀPμ"),
    M("constraints-derivative-half-scaled", "closedchain/constraints.py",
      "D /= c.v_scale[:, None] * c.v_scale[None, :]", "D /= c.v_scale[:, None]",
      "the weighted derivative scaled in its columns only, not along the coordinate too"),
    # --- Lie brackets
    M("brackets-order-ignored", "closedchain/brackets.py",
      "return np.swapaxes(np.where(order, ordered, np.swapaxes(T, 1, 2)), 1, 2)",
      "return np.swapaxes(ordered, 1, 2)",
      "every column taken to precede every other (the origin's own motion and the "
      "tree's order lost)"),
    M("brackets-angular-weights-dropped", "closedchain/brackets.py",
      "ordered = T if u_angular is None else T + Wt @ cross(J[:, 3:], u_angular[:, :, None],",
      "ordered = T if True else T + Wt @ cross(J[:, 3:], u_angular[:, :, None],",
      "the weighted derivative without the angular rows' bracket ω_a × ω_b"),
    M("brackets-origin-motion-dropped", "closedchain/brackets.py",
      "lin = cross(W, Jy @ order.T, axis=1) + cross(Wy @ (~order).T, Jl, axis=1)",
      "lin = cross(W, Jy @ order.T, axis=1)",
      "the directional derivative without the frame origin's motion ω_b × J_a"),
    # --- free-flyer groups
    M("se3-log-bracket-sign", "closedchain/liegroups.py",
      "alpha * p - 0.5 * cross(omega, p)", "alpha * p + 0.5 * cross(omega, p)",
      "log6's V⁻¹ with the wrong sign of its ½ [ω]× term"),
    M("se3-exp-other-hemisphere", "closedchain/liegroups.py",
      'q = np.where(np.einsum("...i,...i->...", q, q0)[..., None] < 0, -q, q)', "q = q",
      "⊕ past a half turn leaves the quaternion on the far side of the sphere"),
    M("free-flyer-pair-by-pair", "closedchain/mechanism.py",
      'j.nq == 1 or j.kind in ("continuous", "free") for j in joints)',
      'j.nq == 1 or j.kind in ("continuous",) for j in joints)',
      "a free-floating robot's group operations row by row through Pinocchio again"),
    # --- assembly, lock-step merging
    M("assembly-held-rows-free", "closedchain/assembly.py",
      "(~np.asarray(held_rows, dtype=bool)[:, sysm.free]).astype(float)",
      "np.ones((len(Q), sysm.n))", "the held-joint seeds' joints free in the merged assembly"),
    M("cover-frames-off-slice", "closedchain/scan/cover.py",
      "        c = c - a * (np.einsum", "        c = c + 0 * a * (np.einsum",
      "a mobility-2 cover's tangents not projected into the slice"),
    M("blas-threads-kept", "closedchain/processes.py",
      '        os.environ[v] = "1"\n    from threadpoolctl', '        pass\n    from threadpoolctl',
      "the command's BLAS variables not set for later libraries and processes"),
    M("malloc-arenas-kept", "closedchain/processes.py",
      "return bool(ctypes.CDLL(None).mallopt(M_ARENA_MAX, 1))", "return True",
      "the command's threads each allocate from an arena of their own"),
    M("worker-malloc-arenas-kept", "closedchain/processes.py",
      "    one_blas_thread()\n    one_malloc_arena()\n    if slots",
      "    one_blas_thread()\n    if slots",
      "a pool's workers started by a library caller keep an arena a thread"),
    M("cores-from-cpu-count", "closedchain/processes.py",
      "        return sorted(os.sched_getaffinity(0))",
      "        return list(range(os.cpu_count() or 1))",
      "the default --workers counts the machine's cores, not those taskset allows"),
    M("pool-workers-unbound", "closedchain/pool.py",
      "bind = bind and binds(workers, cores)", "bind = False and binds(workers, cores)",
      "a pool with a worker a core leaves its workers free to share a core"),
    M("pool-bound-when-smaller", "closedchain/processes.py",
      "return 1 < workers == len(cores) and", "return 1 < workers <= len(cores) and",
      "a pool smaller than the machine binds its workers to the first cores"),
    M("assembly-nominal-free", "closedchain/assembly.py",
      "return assemble(mech, mech.nominal(), hold=mech.actuated)",
      "return assemble(mech, mech.nominal())",
      "the nominal pose assembled with its actuators free (another mode may come out)"),
    # --- the stacks' lofted surfaces
    M("loft-strip-orientation", "closedchain/viz/loft.py",
      "np.column_stack([ga[i], gb[j], gb[i]])", "np.column_stack([ga[i], gb[i], gb[j]])",
      "a strip's second triangle turned the other way"),
    M("loft-no-reversal", "closedchain/viz/loft.py",
      "        ib = np.vstack([base, base[::-1]])", "        ib = np.vstack([base, base])",
      "an open curve traced the other way not reversed: a twisted strip"),
    M("loft-worst-first", "closedchain/viz/loft.py",
      "sorted(pairs, key=lambda p: p[0])", "sorted(pairs, key=lambda p: -p[0])",
      "curves matched farthest pair first"),
    M("loft-no-wrap", "closedchain/viz/loft.py",
      "closed = lower[i].closed and upper[j].closed", "closed = False",
      "two closed curves joined without the strip's last segment"),
    M("loft-closed-endpoint", "closedchain/viz/loft.py",
      "t = np.linspace(0.0, s[-1], m, endpoint=not closed)",
      "t = np.linspace(0.0, s[-1], m, endpoint=True)",
      "a closed curve resampled with its first point repeated at the end"),
    M("loft-no-angle-cut", "closedchain/viz/loft.py",
      "jump = (np.abs(np.diff(X[:, list(angular)], axis=0)) > np.pi).any(axis=1)",
      "jump = (np.abs(np.diff(X[:, list(angular)], axis=0)) > 4 * np.pi).any(axis=1)",
      "a curve not cut where its angle wraps round: lofted across the whole turn"),
    M("loft-orientation-forgotten", "closedchain/viz/loft.py",
      "            order[b] = ib\n", "            pass\n",
      "a curve does not keep the orientation it was matched with up the stack"),
    # --- lock-step runs
    M("lockstep-keys-ignored", "closedchain/lockstep.py",
      "calls.setdefault((j.request[0], j.request[1]), []).append(j)",
      "calls.setdefault((j.request[0], None), []).append(j)",
      "calls of one kernel merged whatever their systems and options"),
    M("lockstep-error-swallowed", "closedchain/lockstep.py",
      "            raise j.error\n", "            pass\n",
      "a job's exception lost: its result reads None"),
    # --- assembly and working modes
    M("modes-wrap-jump-crossing", "closedchain/modes.py",
      "        change &= np.abs(a - b) < math.pi", "        change &= np.abs(a - b) < 4 * math.pi",
      "a wrapped angle's jump through ±pi taken for a crossing: a mode too many"),
    M("modes-twins-kept", "closedchain/idle.py",
      "np.abs(S[kept] - S[i]).max(axis=1).min() >= tol",
      "np.abs(S[kept] - S[i]).max(axis=1).min() >= 0.0",
      "ball-joint twins of one physical mode counted apart"),
    M("modes-products-skipped", "closedchain/modes.py",
      "found += _products(mech, found, fixed, all_eqs if all_eqs.size else None, lim, rng)",
      "found += []", "the legs' assembly modes not multiplied: working modes missed"),
    M("spec-limits-ignored", "closedchain/mechanism.py",
      "        _set_limits(model, spec.limits, self.mimics, f)\n", "        pass\n",
      "the spec's [limits] parsed but the URDF's limits kept"),
    M("spec-limits-order-unchecked", "closedchain/spec.py", "        if not lo < hi:",
      "        if False:", "a [limits] pair with lower above upper accepted"),
    # --- idle freedoms and physical twins (closedchain/idle.py)
    M("idle-ball-groups-none", "closedchain/idle.py",
      "if same and abs(float(a @ b)) < 1e-6:", "if False:",
      "no ball joint modelled as revolutes recognised (its axes count as geometry)"),
    M("idle-axis-rates-dropped", "closedchain/idle.py",
      "rows.append(-skew @ J[3:])  # d(a)/dt = ω × a", "pass",
      "joint axis directions left out of the geometry: a turned axis seen as idle"),
    M("idle-actuators-idle", "closedchain/idle.py",
      "    if len(mech.actuated_v):\n        S = np.zeros((len(mech.actuated_v), mech.nv))",
      "    if False:\n        S = np.zeros((len(mech.actuated_v), mech.nv))",
      "an actuator's own motion counted idle"),
    M("idle-locks-far-end-first", "closedchain/idle.py",
      "key=lambda c: (depth(cand[c].id), -share[c])",
      "key=lambda c: (-depth(cand[c].id), -share[c])",
      "a leg's spin locked at its platform end first"),
    M("idle-keep-ignored", "closedchain/idle.py",
      'if mech.spec.idle == "keep":', "if False:",
      'idle = "keep" in the spec ignored: the spins locked anyway'),
    M("idle-signature-no-orientation", "closedchain/idle.py",
      "parts += [M.translation / L, M.rotation.ravel()]", "parts += [M.translation / L]",
      "two end-effector orientations at one position taken as one physical configuration"),
    # --- summaries (closedchain/report.py)
    M("report-untraced-uncounted", "closedchain/report.py",
      "        if p.untraced:\n", "        if False:\n",
      "the untraced points' note and counts never printed"),
    M("report-limit-ends-hidden", "closedchain/report.py",
      "    if limit_ends:\n", "    if False:\n",
      "curves cut by the joint limits not said"),
    M("report-more-miscounted", "closedchain/report.py",
      "        if shown[key] > examples:\n            more[key] = more.get(key, 0) + 1\n"
      "            continue\n        lines.append(f\"  branch:",
      "        if shown[key] > examples:\n            more[key] = more.get(key, 0)\n"
      "            continue\n        lines.append(f\"  branch:",
      "the '... and N more branches' count left at zero"),
    M("report-failed-slice-hidden", "closedchain/report.py",
      '            lines.append(f"  {name}={v:<8.4g} failed: {s}")',
      '            lines.append(f"  {name}={v:<8.4g} no singular set")',
      "a stack's failed slice reported as one with no singular set"),
    # --- the live viewer's address (closedchain/viz/server.py)
    M("viewer-any-address-loopback", "closedchain/viz/server.py",
      "return ipaddress.ip_address(host.split(\"%\", 1)[0]).is_loopback",
      "return True", "every address taken for loopback: no warning when the viewer is exposed"),
    M("viewer-default-host-open", "closedchain/viz/server.py",
      'DEFAULT_HOST = "127.0.0.1"', 'DEFAULT_HOST = "0.0.0.0"',
      "the viewer served on every interface by default"),
    # --- MJCF import (closedchain/sources/mjcf.py)
    M("mjcf-limits-from-zero", "closedchain/sources/mjcf.py",
      "lo, hi = float(m.jnt_range[j][0]) - q0, float(m.jnt_range[j][1]) - q0",
      "lo, hi = float(m.jnt_range[j][0]), float(m.jnt_range[j][1])",
      "an MJCF joint's range not shifted by its reference position (qpos0)"),
    M("mjcf-limited-hinge-continuous", "closedchain/sources/mjcf.py",
      "elif t == mj.mjtJoint.mjJNT_HINGE and m.jnt_limited[j]:",
      "elif t == mj.mjtJoint.mjJNT_HINGE and False:",
      "a limited MJCF hinge imported without its limits"),
    # --- independent loops and the products of their assembly modes
    M("subchains-seed-only", "closedchain/subchains.py",
      "combos = itertools.islice(itertools.product(*options), cap)",
      "combos = itertools.islice(itertools.product(*options), 1)",
      "no products: each seed alone"),
    M("subchains-shared-private", "closedchain/subchains.py",
      "mine = uses[k] & ~others & ~held_v", "mine = uses[k] & ~held_v",
      "a joint every loop uses (the body) counted a loop's own"),
    M("subchains-twins-multiplied", "closedchain/subchains.py",
      "options.append([f[qi] for f in without_twins(mech, found, SAME)])",
      "options.append([f[qi] for f in found])",
      "a universal joint's twin angles multiplied as modes of their own"),
    M("subchains-held-private", "closedchain/subchains.py",
      "mine = uses[k] & ~others & ~held_v", "mine = uses[k] & ~others",
      "a held joint re-solved with its leg"),
    M("cover-slice-products-skipped", "closedchain/scan/cover.py",
      "        cover_rounds(cov, mech, sysm, generic, more, h, limits, held_v, carry)",
      "        pass", "a mobility-2 cover without the legs' mode products"),
    M("cover-sheets-not-switched", "closedchain/scan/run.py",
      "            added = cover_sheets_at(", "            added = 0 and cover_sheets_at(",
      "a mobility-2 cover that never switches onto a sheet crossing its own"),
    M("cover-switch-forgets-refinements", "closedchain/scan/run.py",
      "        refined = before + refine_all(", "        refined = refine_all(",
      "after a sheet switch, the earlier rounds' refined detections dropped"),
    M("cover-sheet-carried-unguided", "closedchain/scan/cover.py",
      "lambda new: carried(mech, new, j, grid, fixed, limits, equations, along=True))",
      "lambda new: carried(mech, new, j, grid, fixed, limits, equations))",
      "a switched sheet's curves carried with the slice joint moved alone, not along the sheet"),
    M("cover-sheet-seeds-at-the-point", "closedchain/scan/cover.py",
      "SHEET_SEED_RADIUS = 3.0", "SHEET_SEED_RADIUS = 0.0",
      "a crossing's seeds started at the crossing itself (both sheets' point: covered)"),
    M("cover-sheets-skipped-where-covered-once", "closedchain/scan/cover.py",
      "        if _sheets_near(loops, C[mech.within(q, C, 2 * h)[0]], most) >= most:",
      "        if _sheets_near(loops, C[mech.within(q, C, 2 * h)[0]], most) >= 1:",
      "a crossing not seeded where the cover passes on one sheet (it always does)"),
    M("cover-held-points-unseeded", "closedchain/scan/cover.py",
      "np.nonzero(np.abs(off) < ON_HELD_VALUE)", "np.nonzero(np.abs(off) < -1.0)",
      "a refined point at a held value not taken as a seed of that slice"),
    M("cover-held-points-at-the-point-only", "closedchain/scan/cover.py",
      "        if Ns.shape[1]:\n", "        if False:\n",
      "a held slice seeded at the refined point only, not along its tangents"),
    M("cover-carried-one-way", "closedchain/scan/cover.py",
      "        for k2 in (k - 1, k + 1):", "        for k2 in (k + 1,):",
      "a held slice's new curves carried to the next held value only, not back"),
    M("boundary-no-ends", "closedchain/scan/boundary.py",
      "on = np.abs(x - bound) * scale < AT_BOUND * h", "on = np.abs(x - bound) * scale < 0",
      "no cover curve's end taken for one on a bound: the limit boundaries never traced"),
    M("boundary-bound-free", "closedchain/scan/boundary.py",
      'at = HoldEquations(mech, (*hold, Hold(name, float(bounds[b]), "joint")))',
      "at = equations", "a boundary's detections refined with its joint free (off the bound)"),
    M("boundary-no-margin", "closedchain/scan/boundary.py", "BOUND_MARGIN = 1e-9",
      "BOUND_MARGIN = 0.0", "a boundary ended where a second joint reached its bound too"),
    M("boundary-closed-ends", "closedchain/scan/boundary.py",
      "ends = ends[[not cov.closed.get(int(c), False) for c in curve[ends]]]", "ends = ends",
      "a closed cover curve's first and last samples taken for ends"),
    M("boundary-repeats-kept", "closedchain/scan/boundary.py",
      "return int((d > ON_CURVE * h).sum()) < 2", "return False",
      "a boundary's branch kept though it repeats one traced already"),
    M("boundary-cover-part-kept", "closedchain/scan/boundary.py",
      "return [b for b in kept[:first] if not repeats(b, added)] + added", "return kept",
      "a cover branch kept though a boundary branch traced its whole arc"),
    M("boundary-no-corners", "closedchain/scan/boundary.py", "CORNER_ROUNDS = 4",
      "CORNER_ROUNDS = 0", "boundaries traced only from the cover's ends, not from corners"),
    M("boundary-corner-unheld", "closedchain/scan/boundary.py",
      "{**fixed, **also, name: bounds[b]}", "{**fixed, name: bounds[b]}",
      "a corner's seed assembled with the other joint free, off its bound"),
    M("boundary-corners-retraced", "closedchain/scan/boundary.py",
      "            Q = Q[d > ON_CURVE * h]\n", "",
      "seeds on a boundary traced already traced again"),
    M("boundary-cover-not-completed", "closedchain/scan/boundary.py",
      "        cover_rounds(cov, mech, sysm, generic, seeds, h, limits, held_v)\n", "",
      "pieces of slices cut off by limits left out of the cover"),
    M("boundary-crossings-unwrapped", "closedchain/scan/boundary.py",
      "            step, off = wrap_difference(step), wrap_difference(off)\n",
      "            pass\n",
      "a slice joint without limits crossed as if its angles did not wrap"),
    M("points-merged-twice", "closedchain/scan/detect.py",
      "    seen = [mech.q_from_values(p.classification.q, \"scan\") for p in points]",
      "    seen: list[np.ndarray] = []",
      "the boundary pass's points added again where the cover pass found them"),
    # --- Gough-Stewart forward kinematics by homotopy
    M("fk-every-root-real", "closedchain/stewart_fk.py", "IMAG_TOL = 1e-8", "IMAG_TOL = 1.0",
      "complex assembly modes counted as real"),
    M("fk-every-root-at-infinity", "closedchain/stewart_fk.py", "E_SMALL = 1e-6",
      "E_SMALL = 10.0", "every path's end taken for a path to infinity"),
    # --- scan.json
    M("results-holds-read-as-poses", "closedchain/scan/results.py",
      '"joint" if n in mech.joint_names else "pose"', '"pose"',
      "a scan.json's joint hold read back as a pose coordinate"),
    M("results-free-radius-lost", "closedchain/scan/results.py",
      'free_radius=d.get("free_radius")', "free_radius=None",
      "a slice's free radius dropped when its record is read back (a stack's workers)"),
    M("results-untraced-lost", "closedchain/scan/results.py",
      'p.get("branches_meeting"), bool(p.get("untraced")))', 'p.get("branches_meeting"))',
      "a point's untraced flag dropped when its record is read back"),
    M("detect-on-curve-by-samples", "closedchain/scan/detect.py",
      "    return np.minimum(vertex, _to_segments(D[:, starts], S, np.einsum(\"kc,kc->k\", S, S))\n"
      "                      .min(axis=1))",
      "    return vertex",
      "a point's distance to a traced curve taken to its nearest sample, not its segments"),
    M("detect-on-curve-unwrapped", "closedchain/scan/detect.py",
      "        S = mech.coordinate_differences(CC[starts], mech.coordinates(ends))",
      "        S = (mech.coordinates(ends) - CC[starts]) * mech.v_scale",
      "a traced curve's segments taken on unwrapped angles"),
    M("detect-on-curve-open", "closedchain/scan/detect.py",
      "    parts = [(np.atleast_2d(C), closed) for C, closed in curves if len(C)]",
      "    parts = [(np.atleast_2d(C), False) for C, closed in curves if len(C)]",
      "a closed curve's closing segment left out"),
    M("detect-polylines-bridged", "closedchain/scan/detect.py",
      "    starts: slice | np.ndarray = slice(0, len(seg)) if len(parts) == 1 else seg",
      "    ends, starts = V[1:], slice(0, len(V) - 1)",
      "several polylines measured to as one: a segment bridges each to the next"),
    M("refine-passes-over-sheets", "closedchain/scan/detect.py",
      "            near &= (c[:, None] == c[None, :]) | (g[:, None] != g[None, :])",
      "            near &= True",
      "detections on two curves of one slice passed over as one crossing"),
    M("detect-degenerate-untraced", "closedchain/scan/detect.py", "DEGENERATE_ROUNDS = 32",
      "DEGENERATE_ROUNDS = 0", "curves of two coincident singular sets left as points"),
    M("singular-tangent-turns-y", "closedchain/singular.py",
      "t = c[:, 1:2] * kern[:, 0] - c[:, 0:1] * kern[:, 1]",
      "t = c[:, 0:1] * kern[:, 0] + c[:, 1:2] * kern[:, 1]",
      "a degenerate curve's tangent taken along the turn of y (no motion of the robot)"),
    M("detect-degenerate-join-unreversed", "closedchain/scan/detect.py",
      "points=[*back[i].points[::-1], *there[a].points[1:]]",
      "points=[*back[i].points, *there[a].points[1:]]",
      "an open degenerate curve's backward piece joined the wrong way round"),
    M("detect-degenerate-one-way", "closedchain/scan/detect.py",
      "trace(opened, -1.0)", "trace(opened, 1.0)",
      "an open degenerate curve's second piece traced the same way as its first"),
    M("detect-untraced-never", "closedchain/scan/detect.py",
      "untraced = ok & (nullity > 1)", "untraced = ok & (nullity < 0)",
      "detections on singular curves the tracer cannot follow passed off as isolated"),
    M("results-branch-open", "closedchain/scan/results.py",
      "bool(d[\"closed\"]), d[\"traced\"]", "False, d[\"traced\"]",
      "every branch read back from scan.json as an open curve"),
    M("io-temp-file-left", "closedchain/scan/io.py",
      "        Path(tmp).unlink(missing_ok=True)\n", "        pass\n",
      "an interrupted write leaves its temporary file beside the result"),
    M("newton-merge-columns", "closedchain/continuation.py",
      "return [(Z[i:j, :-1], nrm[i:j], ok[i:j]) for i, j in itertools.pairwise(b.tolist())]",
      "return [(Z[i:j, 1:], nrm[i:j], ok[i:j]) for i, j in itertools.pairwise(b.tolist())]",
      "a merged Newton's rows handed back without their first coordinate"),
    # --- metrics
    M("metrics-free-line-stops-ahead", "closedchain/metrics/free_region.py",
      "                        cut = False\n", "                        cut = True\n",
      "a one-actuator region ends where a cell fails ahead of the last one reached"),
    M("free-region-cells-floor", "closedchain/metrics/free_region.py",
      "i = np.round((V - lo) / width).astype(int)",
      "i = np.floor((V - lo) / width).astype(int)",
      "the free region's cells: values floored onto the grid instead of rounded"),
    M("grashof-no-double-rocker", "closedchain/metrics/grashof.py",
      'return "double-rocker" if full["coupler"] else "triple-rocker"',
      'return "triple-rocker"', '"double-rocker" never returned'),
    M("grashof-rocker-crank", "closedchain/metrics/grashof.py",
      '    if full["out"]:\n        return "rocker-crank"', '    if False:\n        return ""',
      '"rocker-crank" never returned'),
    M("free-fraction", "closedchain/metrics/free_region.py",
      'out["free_fraction"] = len(region) / len(reach)',
      'out["free_fraction"] = len(region) / (len(reach) + 1)', "free fraction off by one"),
    # --- sweep
    M("sweep-resume-reruns", "closedchain/sweep.py",
      "            if k not in done]", "            ]", "resume re-runs stored designs"),
    M("sweep-metric-exception-aborts", "closedchain/sweep.py",
      "    except Exception as exc:  # a crashed design is stored, the sweep goes on",
      "    except ArithmeticError as exc:  # a crashed design is stored, the sweep goes on",
      "a metric raising ValueError aborts the sweep"),
    M("sweep-no-pdeathsig-no-watchdog", "closedchain/processes.py",
      "    _parent_death_signal(signal.SIGKILL)\n    if _orphaned(parent, ppid)",
      "    return\n    if _orphaned(parent, ppid)",
      "workers neither ask for a parent-death signal nor watch their parent"),
    M("sweep-signature-resolution", "closedchain/sweep.py",
      '"resolution": resolution, "seed": seed,', '"seed": seed,',
      "a store of another resolution is mixed in"),
    M("sweep-suspect-retry", "closedchain/sweep.py",
      "if attempts[i] >= 2:", "if attempts[i] >= 1:",
      "a design running when a worker died is failed without a retry"),
    # --- spec
    M("spec-length-scale", "closedchain/spec.py",
      "or not math.isfinite(length_scale) or length_scale <= 0",
      "or not math.isfinite(length_scale)", "length_scale <= 0 accepted"),
    M("spec-outputs-empty", "closedchain/spec.py",
      '        if not outputs:\n            raise SpecError(f, "end_effector.outputs", '
      '"must list at least one output")\n', "", "outputs = [] accepted"),
    M("spec-world-second", "closedchain/spec.py",
      "        if frames[0] == WORLD:", "        if False:", '"world" first accepted'),
    M("spec-param-min-max", "closedchain/spec.py",
      "if lo is not None and hi is not None and lo > hi:", "if False:",
      "parameter min > max accepted"),
    M("spec-nominal-finite", "closedchain/spec.py",
      "and math.isfinite(x)\n                   for x in vals):",
      "\n                   for x in vals):", "non-finite nominal values accepted"),
    # --- cli
    M("cli-guess-without-assemble", "closedchain/cli.py",
      '        if args.guess:\n            raise ConfigurationError("--guess", "only makes sense '
      'with --assemble")\n', "", "--guess without --assemble accepted"),
    M("cli-exit-code", "closedchain/cli.py",
      '        print(f"closedchain: error: {exc}", file=sys.stderr)\n        return 2',
      '        print(f"closedchain: error: {exc}", file=sys.stderr)\n        return 1',
      "bad input exits 1"),
    M("cli-interrupt-code", "closedchain/cli.py", "        return 130", "        return 1",
      "interrupted sweep exits 1"),
]

#: Mutant id -> why it cannot change an observable result (left out of the score).
EQUIVALENT: dict[str, str] = {
    "constraints-ee-scale":
        "scaled_single's J_e is used only by the extended system's cheap residual (singular.py), "
        "whose end-effector condition [H; D·J_e] y = 0 (or its left form) has the same zero set "
        "for every positive diagonal row scaling D: the refined points are the same, only the "
        "chord iterates differ (classification and detection use kinematics_batch, unmutated)",
}

#: Module (path prefix) -> the test files that guard it.
TESTS: dict[str, list[str]] = {
    "closedchain/loops/": ["tests/test_constraints.py", "tests/test_loops.py",
                           "tests/test_contracts.py"],
    "closedchain/constraints.py": ["tests/test_constraints.py", "tests/test_contracts.py",
                                   "tests/test_classify.py", "tests/test_scan.py"],
    "closedchain/mechanism.py": ["tests/test_contracts.py", "tests/test_constraints.py",
                                 "tests/test_liegroups.py",
                                 "tests/test_invariance.py", "tests/test_models.py",
                                 "tests/test_classify.py", "tests/test_limits.py",
                                 "tests/test_detect.py"],
    "closedchain/linalg.py": ["tests/test_linalg.py", "tests/test_classify.py",
                              "tests/test_contracts.py",
                              "tests/test_models.py"],
    "closedchain/classify.py": ["tests/test_classify.py", "tests/test_contracts.py",
                                "tests/test_cli.py", "tests/test_models.py"],
    "closedchain/degeneracy.py": ["tests/test_degeneracy.py", "tests/test_classify.py",
                                  "tests/test_cli.py", "tests/test_models.py"],
    "closedchain/continuation.py": ["tests/test_continuation.py", "tests/test_contracts.py",
                                    "tests/test_scan.py", "tests/test_degenerate.py",
                                    "tests/test_slices.py", "tests/test_lockstep.py",
                                    "tests/test_singular.py"],
    "closedchain/scan/zones.py": ["tests/test_zones.py", "tests/test_slices.py"],
    "closedchain/scan/stack.py": ["tests/test_slices.py", "tests/test_scan_cli.py"],
    "closedchain/scan/results.py": ["tests/test_slices.py", "tests/test_scan_cli.py",
                                    "tests/test_loft.py", "tests/test_detect.py"],
    "closedchain/scan/detect.py": ["tests/test_detect.py", "tests/test_contracts.py",
                                   "tests/test_scan.py", "tests/test_degenerate.py",
                                   "tests/test_scan_cli.py"],
    "closedchain/scan/io.py": ["tests/test_scan_cli.py", "tests/test_slices.py"],
    "closedchain/viz/loft.py": ["tests/test_loft.py"],
    "closedchain/lockstep.py": ["tests/test_lockstep.py", "tests/test_slices.py"],
    "closedchain/modes.py": ["tests/test_modes.py", "tests/test_subchains.py"],
    "closedchain/subchains.py": ["tests/test_subchains.py", "tests/test_detect.py"],
    "closedchain/idle.py": ["tests/test_idle.py", "tests/test_modes.py",
                            "tests/test_subchains.py"],
    "closedchain/report.py": ["tests/test_report.py", "tests/test_limits.py",
                              "tests/test_scan_cli.py", "tests/test_cli.py",
                              "tests/test_slices.py", "tests/test_detect.py"],
    "closedchain/viz/server.py": ["tests/test_view.py"],
    "closedchain/sources/mjcf.py": ["tests/test_mjcf.py", "tests/test_sources.py"],
    "closedchain/stewart_fk.py": ["tests/test_dietmaier.py"],
    "closedchain/holds.py": ["tests/test_slices.py", "tests/test_stewart_slice.py",
                             "tests/test_zones.py", "tests/test_delta_slice.py"],
    "closedchain/liegroups.py": ["tests/test_liegroups.py", "tests/test_loops.py",
                                 "tests/test_constraints.py"],
    "closedchain/brackets.py": ["tests/test_brackets.py", "tests/test_singular.py"],
    "closedchain/singular.py": ["tests/test_singular.py", "tests/test_detect.py",
                                "tests/test_slices.py", "tests/test_delta_slice.py"],
    "closedchain/assembly.py": ["tests/test_assembly.py", "tests/test_contracts.py",
                                "tests/test_cli.py", "tests/test_zones.py",
                                "tests/test_degenerate.py"],
    "closedchain/scan/boundary.py": ["tests/test_boundary.py", "tests/test_slices.py",
                                     "tests/test_delta_slice.py"],
    "closedchain/scan/cover.py": ["tests/test_contracts.py", "tests/test_scan.py",
                                  "tests/test_degenerate.py", "tests/test_scan_cli.py",
                                  "tests/test_detect.py", "tests/test_delta_slice.py"],
    "closedchain/scan/": ["tests/test_contracts.py", "tests/test_scan.py",
                          "tests/test_degenerate.py", "tests/test_scan_cli.py"],
    "closedchain/metrics/": ["tests/test_free_region.py", "tests/test_contracts.py",
                             "tests/test_sweep.py", "tests/test_architecture.py"],
    "closedchain/sweep.py": ["tests/test_contracts.py", "tests/test_sweep.py"],
    "closedchain/aspects.py": ["tests/test_aspects.py"],
    "closedchain/processes.py": ["tests/test_processes.py", "tests/test_sweep.py",
                                 "tests/test_cli.py"],
    "closedchain/pool.py": ["tests/test_processes.py", "tests/test_sweep.py",
                            "tests/test_cli.py"],
    "closedchain/spec.py": ["tests/test_validation.py", "tests/test_cli.py",
                            "tests/test_properties.py"],
    "closedchain/cli.py": ["tests/test_validation.py", "tests/test_cli.py",
                           "tests/test_sweep.py"],
}


#: The suite's check that this script's mutants still apply: in a mutated copy it fails by
#: construction (the mutant's snippet is gone), so it must not count as killing the mutant.
SELF_TEST = "tests/test_contracts.py::test_mutation_script_mutants_still_apply"


def tests_for(file: str) -> list[str]:
    for prefix, tests in TESTS.items():
        if file.startswith(prefix):
            return tests
    raise KeyError(f"no tests mapped for {file}")


def check(mutants: list[Mutant]) -> None:
    """Every mutant's snippet occurs exactly once (the code moved on: update the mutant),
    and the mutated file still compiles: a mutant that leaves, say, an empty block would
    be "killed" by the import error, not by a test."""
    for m in mutants:
        text = (ROOT / m.file).read_text()
        n = text.count(m.old)
        if n != 1:
            raise SystemExit(f"mutant {m.id}: the snippet occurs {n} times in {m.file}")
        try:
            compile(text.replace(m.old, m.new), m.file, "exec")
        except SyntaxError as exc:
            raise SystemExit(f"mutant {m.id}: {m.file} no longer compiles ({exc.msg}, "
                             f"line {exc.lineno})") from None
        if not any(m.file.startswith(prefix) for prefix in TESTS):
            raise SystemExit(f"mutant {m.id}: no tests mapped for {m.file} in TESTS")


def run_one(m: Mutant, work: Path, timeout: float, workers: str) -> tuple[str, float, str]:
    """Apply ``m`` in the scratch copy, run its tests, restore. (status, seconds, detail)."""
    path = work / m.file
    original = path.read_text()
    path.write_text(original.replace(m.old, m.new))
    env = {**os.environ, "PYTHONPATH": str(work), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-n", workers,
           "--deselect", SELF_TEST, *tests_for(m.file)]
    t0 = time.time()
    try:
        p = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True,
                           timeout=timeout)
        status = "killed" if p.returncode != 0 else "survived"
        lines = [ln for ln in p.stdout.splitlines() if ln.startswith("FAILED")]
        detail = lines[0][7:120] if lines else p.stdout.strip().splitlines()[-1][:120]
    except subprocess.TimeoutExpired:
        status, detail = "killed", f"timeout after {timeout:.0f} s"
    finally:
        path.write_text(original)
    return status, time.time() - t0, detail


def _terminated(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--only", nargs="+", metavar="ID", help="run these mutants only")
    ap.add_argument("--module", help="run the mutants of files whose path contains this")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per mutant")
    ap.add_argument("--workers", default="auto", help="pytest-xdist workers (-n)")
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    check(MUTANTS)
    chosen = [m for m in MUTANTS if (not args.only or m.id in args.only)
              and (not args.module or args.module in m.file)]
    if args.list:
        for m in chosen:
            print(f"{m.id:34s} {m.file:34s} {m.why}")
        return 0
    results = []
    # a ``kill`` (SIGTERM) ends the run as an interrupt does: the running pytest killed
    # (subprocess.run) and the scratch copy removed, not left in the temporary folder
    signal.signal(signal.SIGTERM, _terminated)
    with tempfile.TemporaryDirectory(prefix="closedchain-mutation-") as tmp:
        work = Path(tmp)
        for name in ("closedchain", "tests", "models", "scripts", "docs"):
            shutil.copytree(ROOT / name, work / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        for name in ("pyproject.toml", "README.md"):
            shutil.copy(ROOT / name, work / name)
        for k, m in enumerate(chosen, 1):
            status, secs, detail = run_one(m, work, args.timeout, args.workers)
            if status == "survived" and m.id in EQUIVALENT:
                status = "equivalent"
            results.append({"id": m.id, "file": m.file, "why": m.why, "status": status,
                            "seconds": round(secs, 1), "detail": detail})
            print(f"[{k}/{len(chosen)}] {status:10s} {secs:6.0f} s  {m.id}: {detail}",
                  flush=True)
    scored = [r for r in results if r["status"] != "equivalent"]
    killed = sum(r["status"] == "killed" for r in scored)
    score = 100.0 * killed / len(scored) if scored else 100.0
    print(f"\nmutation score: {killed}/{len(scored)} = {score:.1f} % "
          f"({len(results) - len(scored)} equivalent left out)")
    for r in results:
        if r["status"] == "survived":
            print(f"  survived: {r['id']} ({r['file']}): {r['why']}")
    if args.json:
        args.json.write_text(json.dumps({"score": score, "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
