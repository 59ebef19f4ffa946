"""Lock-step runs (closedchain.lockstep): jobs that merge their kernel calls get what each
would have got alone; failures reach the caller and leave no thread behind."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain import lockstep
from closedchain.assembly import assemble_nominal
from closedchain.continuation import LoopSystem, TaggedSystem, newton_batch
from closedchain.holds import HoldEquations, parse_holds
from closedchain.scan.stack import _scan_many, _scan_one

SPEC = MODELS / "three_rpr" / "three_rpr.toml"


class Doubler:
    """A merged kernel: doubles each call's number, and records how calls were merged."""

    def __init__(self) -> None:
        self.seen: list[list[int]] = []

    def __call__(self, calls: list[int]) -> list[int]:
        self.seen.append(list(calls))
        return [2 * c for c in calls]


def test_jobs_merge_their_calls_and_get_their_own_results_in_order():
    _doubled = Doubler()

    def job(k: int) -> tuple[int, int]:
        a = lockstep.submit(_doubled, "x", k)
        b = lockstep.submit(_doubled, "x", 10 + k)
        return a, b

    out = lockstep.run([lambda k=k: job(k) for k in range(3)])
    assert out == [(0, 20), (2, 22), (4, 24)]
    assert _doubled.seen == [[0, 1, 2], [10, 11, 12]]
    assert lockstep.current() is None


def test_calls_of_different_keys_wait_for_the_larger_group():
    """A job that took another path first waits; the others catch up and merge."""
    _doubled = Doubler()

    def job(k: int) -> int:
        if k == 0:
            lockstep.submit(_doubled, "detour", 100)
        return int(lockstep.submit(_doubled, "main", k))

    assert lockstep.run([lambda k=k: job(k) for k in range(3)]) == [0, 2, 4]
    assert _doubled.seen == [[100], [0, 1, 2]]


def test_a_failing_job_raises_in_the_caller_and_no_thread_is_left():
    before = threading.active_count()
    _doubled = Doubler()

    def bad() -> int:
        lockstep.submit(_doubled, "x", 1)
        raise ValueError("slice 2")

    def good() -> int:
        lockstep.submit(_doubled, "x", 1)
        return int(lockstep.submit(_doubled, "x", 2))

    with pytest.raises(ValueError, match="slice 2"):
        lockstep.run([good, bad, good])
    assert threading.active_count() == before


def test_a_failing_merged_call_raises_in_every_job_that_made_it():
    def broken(calls: list[int]) -> list[int]:
        raise RuntimeError("kernel")

    def job() -> str:
        try:
            lockstep.submit(broken, "x", 0)
        except RuntimeError as exc:
            return str(exc)
        return "no error"

    assert lockstep.run([job, job]) == ["kernel", "kernel"]


def test_tagged_rows_are_solved_with_their_own_slices_values():
    """Each tagged row's residual and Jacobian are its own system's (the held yaw of its
    slice), not the first system's."""
    mech = cc.load(SPEC)
    systems = [LoopSystem(mech, extra=HoldEquations(mech, parse_holds([f"yaw={y}"], mech)))
               for y in (0.1, 0.5, -0.3)]
    rng = np.random.default_rng(1)
    Zs = [np.array([mech.random_configuration(rng) for _ in range(3)]) for _ in systems]
    ts = TaggedSystem(systems)
    Z = TaggedSystem.tagged(Zs)
    F, J = ts.evaluate_batch(Z)
    r = ts.residual_batch(Z)
    for k, (s, Zk) in enumerate(zip(systems, Zs, strict=True)):
        Fk, Jk = s.evaluate_batch(Zk)
        rows = slice(3 * k, 3 * k + 3)
        np.testing.assert_allclose(F[rows], Fk, atol=1e-14)
        np.testing.assert_allclose(J[rows], Jk, atol=1e-14)
        np.testing.assert_allclose(r[rows], s.residual_batch(Zk), atol=1e-14)
    dz = rng.normal(size=(len(Z), ts.n)) * 1e-2
    Zn = ts.retract_batch(Z, dz)
    np.testing.assert_array_equal(Zn[:, -1], Z[:, -1])  # tags do not move
    np.testing.assert_allclose(ts.diff_batch(Z, Zn), dz, atol=1e-12)


def test_newton_calls_of_several_slices_run_as_one_and_each_row_is_its_own():
    """Newton on three yaw slices' systems, each called in its own job: one merged call,
    and every row lands where its slice's call alone puts it."""
    mech = cc.load(SPEC)
    systems = [LoopSystem(mech, extra=HoldEquations(mech, parse_holds([f"yaw={y}"], mech)))
               for y in (0.1, 0.2, 0.3)]
    q0 = assemble_nominal(mech).q
    rng = np.random.default_rng(2)
    Zs = [q0 + 0.02 * rng.normal(size=(k + 2, mech.nq)) for k in range(len(systems))]
    calls: list[tuple[str, int, float]] = []
    together = lockstep.run([lambda s=s, Z=Z: newton_batch(s, Z, tol=1e-12, max_iter=30)
                             for s, Z in zip(systems, Zs, strict=True)],
                            on_call=lambda *c: calls.append(c))
    assert [(k, n) for k, n, _ in calls] == [("_merged_newton_batch", 3)]
    for s, Z, (Zm, _, okm) in zip(systems, Zs, together, strict=True):
        Za, _, oka = newton_batch(s, Z, tol=1e-12, max_iter=30)
        assert okm.all() and oka.all()
        assert Zm.shape == Z.shape
        np.testing.assert_allclose(Zm, Za, atol=1e-10)
        assert np.abs(s.residual_batch(Zm)).max() < 1e-11


def test_newton_calls_merge_only_with_the_same_options():
    """The merge key holds the options (tol, max_iter, reach, stall): calls that differ in
    one run apart -- a ``stall`` or ``reach`` call merged into a plain one would stop the
    plain call's rows early -- while equal calls merge; each job gets its lone call's
    rows."""
    mech = cc.load(SPEC)
    systems = [LoopSystem(mech, extra=HoldEquations(mech, parse_holds([f"yaw={y}"], mech)))
               for y in (0.1, 0.2, 0.3, 0.4)]
    q0 = assemble_nominal(mech).q
    rng = np.random.default_rng(3)
    Zs = [q0 + 0.02 * rng.normal(size=(3, mech.nq)) for _ in systems]
    options = [{}, {"stall": True}, {"reach": 0.5}, {}]
    calls: list[tuple[str, int, float]] = []
    together = lockstep.run([lambda s=s, Z=Z, o=o: newton_batch(s, Z, tol=1e-12, max_iter=30,
                                                                **o)
                             for s, Z, o in zip(systems, Zs, options, strict=True)],
                            on_call=lambda *c: calls.append(c))
    assert sorted(n for k, n, _ in calls if k == "_merged_newton_batch") == [1, 1, 2]
    for s, Z, o, (Zm, nm, okm) in zip(systems, Zs, options, together, strict=True):
        Za, na, oka = newton_batch(s, Z, tol=1e-12, max_iter=30, **o)
        assert okm.tolist() == oka.tolist()
        np.testing.assert_allclose(Zm, Za, atol=1e-10)
        np.testing.assert_allclose(nm, na, rtol=0, atol=1e-12)


def test_slices_advanced_in_lockstep_are_the_slices_scanned_alone():
    """Three yaw slices: the same counts, singular branches (configurations to round-off:
    a few-row batch alone takes Pinocchio's frame Jacobians where the merged one
    transforms the joints'), aspects and free radius as each scanned on its own."""
    spec = str(SPEC.resolve())
    options = {"resolution": 24, "seed": 0, "limits": True, "tol": 1e-6}
    jobs = [[f"yaw={y}"] for y in (0.1, 0.3, 0.5)]
    together = _scan_many(spec, jobs, options)
    for job, rec in zip(jobs, together, strict=True):
        alone = _scan_one(spec, job, options)
        assert isinstance(rec, dict) and isinstance(alone, dict)
        assert rec["counts"] == alone["counts"]
        assert rec["aspects"] == alone["aspects"]
        assert rec["free_radius"] == pytest.approx(alone["free_radius"], abs=1e-12)
        assert len(rec["singular_branches"]) == len(alone["singular_branches"])
        for a, b in zip(rec["singular_branches"], alone["singular_branches"], strict=True):
            qa = np.array([list(c.values()) for c in a["configurations"]])
            qb = np.array([list(c.values()) for c in b["configurations"]])
            # a curve's direction is the sign of a null vector: round-off may flip it
            same = qa.shape == qb.shape and (np.abs(qa - qb).max() < 1e-9
                                             or np.abs(qa[::-1] - qb).max() < 1e-9)
            assert same, (job, len(qa), len(qb))
