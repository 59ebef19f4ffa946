"""``sweep``: Grashof from the C-space against the inequality, equality with standalone
scans, local pool = Dask, nothing lost when killed, bad input."""

from __future__ import annotations

import importlib
import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import MODELS
from processes import default_sigint as _default_sigint
from processes import kill_all
from processes import left_behind as _left_behind
from processes import live_processes as _live_processes

import closedchain as cc
from closedchain.cli import main
from closedchain.metrics import design_metrics
from closedchain.scan import scan
from closedchain.sweep import Range, grid, parse_param, read_results, sweep

sweep_module = importlib.import_module("closedchain.sweep")  # closedchain.sweep: the function

FOUR_BAR = MODELS / "four_bar" / "crank_rocker.toml"
FIVE_BAR = MODELS / "five_bar" / "five_bar.toml"


def grashof_by_inequality(ground: float, crank: float, coupler: float, rocker: float) -> str:
    """The textbook classification from the link lengths (s + l vs p + q, shortest link)."""
    links = {"ground": ground, "crank": crank, "coupler": coupler, "rocker": rocker}
    vals = sorted(links.values())
    s, l_ = vals[0], vals[-1]
    p_q = vals[1] + vals[2]
    if abs(s + l_ - p_q) < 1e-9:
        return "change-point"
    if s + l_ > p_q:
        return "triple-rocker"
    shortest = min(links, key=links.get)
    return {"ground": "double-crank", "crank": "crank-rocker", "rocker": "rocker-crank",
            "coupler": "double-rocker"}[shortest]


def test_four_bar_grashof_matches_the_inequality(tmp_path):
    ranges = [Range("crank", 0.2, 1.2, 6), Range("ground", 0.4, 1.2, 5),
              Range("rocker", 0.5, 0.8, 2)]
    res = sweep(FOUR_BAR, ranges, out=tmp_path, workers=2, progress=False)
    assert len(res.records) == 60 and all(r["status"] == "ok" for r in res.records)
    classes = set()
    for r in res.records:
        p = r["params"]
        expect = grashof_by_inequality(p["ground"], p["crank"], 1.0, p["rocker"])
        assert r["metrics"]["grashof"] == expect, (p, r["metrics"]["grashof"], expect)
        classes.add(expect)
    assert {"crank-rocker", "double-crank", "change-point", "triple-rocker"} <= classes


def test_five_bar_sweep_equals_standalone_scans(tmp_path):
    ranges = [Range("L2", 0.9, 1.1, 2), Range("base", 1.1, 1.3, 2)]
    res = sweep(FIVE_BAR, ranges, out=tmp_path, workers=2, resolution=24, progress=False)
    assert [r["status"] for r in res.records] == ["ok"] * 4
    for r in res.records:
        mech = cc.load(FIVE_BAR)
        mech.set_parameters(r["params"])
        g = cc.generic_ranks(mech, seed=0)
        m = json.loads(json.dumps(design_metrics(mech, g, scan(mech, g, resolution=24))))
        assert r["metrics"] == m


def test_designs_advanced_in_lockstep_give_each_designs_own_record():
    """A worker's batch (its designs traced together, closedchain.lockstep) gives each
    design the record it gets alone: crank-rockers, double-cranks and triple-rockers in one
    batch, with the singular points and branches that differ between them."""
    designs = [{"crank": c, "ground": g} for c in (0.3, 0.8, 1.1) for g in (0.5, 1.0)]
    options = {"seed": 0, "resolution": 64}
    together = sweep_module.evaluate_designs(str(FOUR_BAR), designs, options)
    kinds = set()
    for d, rec in zip(designs, together, strict=True):
        alone = sweep_module.evaluate_design(str(FOUR_BAR), d, options)
        assert rec["status"] == alone["status"] == "ok"
        assert json.dumps(rec["metrics"], sort_keys=True) == \
            json.dumps(alone["metrics"], sort_keys=True), d
        kinds.add(rec["metrics"]["grashof"])
    assert len(kinds) >= 3, kinds


def test_local_pool_and_dask_give_identical_stores(tmp_path):
    distributed = pytest.importorskip("distributed")
    ranges = [Range("crank", 0.3, 0.9, 3), Range("ground", 0.6, 1.0, 2)]
    local = sweep(FOUR_BAR, ranges, out=tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address="127.0.0.1:0") as cluster:
        dask = sweep(FOUR_BAR, ranges, out=tmp_path / "dask", scheduler=cluster.scheduler_address,
                     progress=False)
    assert local.records == dask.records
    assert read_results(tmp_path / "local") == read_results(tmp_path / "dask")


def _count(store: Path) -> int:
    try:
        with sqlite3.connect(store, timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM designs").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
@pytest.mark.parametrize("sig,ignore_sigint,workers", [
    (signal.SIGINT, False, 1), (signal.SIGINT, True, 1), (signal.SIGKILL, False, 1),
    (signal.SIGKILL, False, 2)], ids=["SIGINT", "SIGINT-ignored-by-the-parent", "SIGKILL",
                                      "SIGKILL-2-workers"])
def test_killed_sweep_leaves_nothing_behind_and_resumes_to_the_same_store(
        tmp_path, sig, ignore_sigint, workers):
    """Killed mid-way (SIGINT, or SIGKILL: no clean-up runs), the sweep keeps its finished
    designs, no process of it survives (its session, or any process naming its --out), and
    running it again completes the store to equal an uninterrupted sweep's. The sweep runs
    in its own session with SIGINT at its default even when the test process ignores it."""
    args = [str(FOUR_BAR), "--param", "crank=0.2:1.0:5", "--param", "ground=0.5:1.1:4",
            "--workers", str(workers), "--quiet"]
    exe = Path(sys.executable).with_name("closedchain")
    out = tmp_path / f"killed-{sig.name}-{workers}"
    log = tmp_path / "stderr.txt"  # a file, not a pipe: a stray worker could hold a pipe open
    before = signal.getsignal(signal.SIGINT)
    if ignore_sigint:  # as under nohup or `&` in a script: the child inherits SIG_IGN
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with log.open("w") as err_file:
            p = subprocess.Popen([str(exe), "sweep", *args, "--out", str(out)],
                                 stdout=subprocess.DEVNULL, stderr=err_file, text=True,
                                 start_new_session=True, preexec_fn=_default_sigint)
    finally:
        signal.signal(signal.SIGINT, before)
    try:
        deadline = time.time() + 120
        while _count(out / "sweep.sqlite") < 4 and time.time() < deadline and p.poll() is None:
            time.sleep(0.05)
        assert len(_live_processes(p.pid, str(out))) == 1 + workers  # the sweep and its pool
        p.send_signal(sig)
        code = p.wait(timeout=60)
        assert _left_behind(p.pid, str(out)) == []
    finally:
        kill_all(p, str(out))
    err = log.read_text()
    stored = _count(out / "sweep.sqlite")
    assert 4 <= stored < 20, stored  # interrupted mid-way, finished designs kept
    if sig == signal.SIGINT:
        assert code == 130 and "records are kept" in err, (code, err)
    else:
        assert code == -signal.SIGKILL
    assert main(["sweep", *args, "--out", str(out)]) == 0  # resume
    assert main(["sweep", *args, "--out", str(tmp_path / "whole")]) == 0
    a, b = read_results(out), read_results(tmp_path / "whole")
    assert a == b and len(a) == 20
    assert len({json.dumps(r["params"], sort_keys=True) for r in a}) == 20  # no duplicates


def user_metric(mech, result):
    """A user's own metric (module level, so worker processes can unpickle it)."""
    return {"cover_samples": len(result.cover.q), "L": mech.length_scale}


def test_python_api_custom_designs_and_metric(tmp_path):
    designs = lambda: [{"crank": 0.3}, {"crank": 0.5, "ground": 0.9}]  # noqa: E731
    res = sweep(FOUR_BAR, designs=designs, metric_fn=user_metric, metric="cover_samples",
                out=tmp_path, workers=1, progress=False)
    assert [r["params"] for r in res.records] == [{"crank": 0.3}, {"crank": 0.5, "ground": 0.9}]
    assert all(r["metrics"]["cover_samples"] > 100 for r in res.records)
    assert res.ranked(1)[0]["metrics"]["cover_samples"] == max(
        r["metrics"]["cover_samples"] for r in res.records)
    assert cc.read_results(tmp_path) == res.records


def test_failed_design_is_stored_and_the_sweep_goes_on(tmp_path):
    """A crank longer than everything else can still assemble; a four-bar whose links cannot
    close (ground 3 >> the rest) fails: stored with its error, the others run."""
    res = sweep(FOUR_BAR, designs=[{"ground": 3.0}, {"ground": 1.0}], out=tmp_path,
                workers=1, progress=False)
    assert [r["status"] for r in res.records] == ["failed", "ok"]
    assert "cannot be assembled" in res.records[0]["error"]
    assert res.records[0]["metrics"]["assembles"] is False


def test_sweep_results_cli(tmp_path, capsys):
    sweep(FOUR_BAR, [Range("crank", 0.3, 0.5, 2)], out=tmp_path, workers=1, progress=False)
    assert main(["sweep-results", str(tmp_path), "--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert [set(r) for r in recs] == [{"params", "status", "error", "metrics"}] * 2
    assert main(["sweep-results", str(tmp_path)]) == 0
    assert "crank=0.3" in capsys.readouterr().out


def test_grid_and_parse():
    assert parse_param("L2=0.5:1.5:3") == Range("L2", 0.5, 1.5, 3)
    assert grid([Range("a", 0, 1, 2), Range("b", 5, 5, 1)]) == [{"a": 0.0, "b": 5.0},
                                                                 {"a": 1.0, "b": 5.0}]


@pytest.mark.parametrize("argv,needle", [
    (["--param", "nope=0:1:3"], "parameter 'nope': not a parameter"),
    (["--param", "crank=1:0.5:3"], "has min > max"),
    (["--param", "crank=-1:0.5:3"], "outside the spec's bounds"),
    (["--param", "crank=0.1:0.5"], "expected LO:HI:N"),
    (["--param", "crank"], "expected NAME=LO:HI:N"),
])
def test_bad_params(tmp_path, capsys, argv, needle):
    assert main(["sweep", str(FOUR_BAR), *argv, "--out", str(tmp_path / "o")]) == 2
    assert needle in capsys.readouterr().err


def _clients_alive() -> list[object]:
    """The ``distributed.Client`` objects this process still holds, garbage not collected
    included: a half-made one left to the garbage collector closes its event loop from
    whichever thread the collector runs in, which can deadlock a later cluster's start
    (seen in CI: a LocalCluster's loop thread stuck in a stale Client's ``__del__``)."""
    import gc

    import distributed

    return [o for o in gc.get_objects() if isinstance(o, distributed.Client)]


def test_unreachable_scheduler_fails_fast(tmp_path, capsys):
    pytest.importorskip("distributed")
    import gc

    gc.collect()  # (other tests' garbage)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.time()
    code = main(["sweep", str(FOUR_BAR), "--param", "crank=0.3:0.5:2", "--out",
                 str(tmp_path / "o"), "--scheduler", f"tcp://127.0.0.1:{port}"])
    assert code == 2 and time.time() - t0 < 30
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err
    assert not _clients_alive()


def test_tls_scheduler_without_certificates_is_a_clear_error(tmp_path, capsys):
    pytest.importorskip("distributed")
    import gc

    gc.collect()  # (other tests' garbage)
    code = main(["sweep", str(FOUR_BAR), "--param", "crank=0.3:0.5:2", "--out",
                 str(tmp_path / "o"), "--scheduler", "tls://127.0.0.1:8786"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert "no TLS certificates are configured for Dask" in err
    assert "DASK_DISTRIBUTED__COMM__TLS__CA_FILE" in err
    assert not _clients_alive()


def _certificates(folder: Path) -> dict[str, Path]:
    """A throwaway CA and a certificate for 127.0.0.1 it signed (with openssl)."""
    f = {k: folder / f"{k}.pem" for k in ("ca", "ca_key", "cert", "key", "csr")}

    def run(*args: str | Path) -> None:
        subprocess.run(["openssl", *args], check=True, capture_output=True)

    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", f["ca_key"], "-out",
        f["ca"], "-days", "1", "-subj", "/CN=closedchain test CA")
    run("req", "-newkey", "rsa:2048", "-nodes", "-keyout", f["key"], "-out", f["csr"],
        "-subj", "/CN=127.0.0.1")
    ext = folder / "ext.cnf"
    ext.write_text("subjectAltName=IP:127.0.0.1\n")
    run("x509", "-req", "-in", f["csr"], "-CA", f["ca"], "-CAkey", f["ca_key"],
        "-CAcreateserial", "-out", f["cert"], "-days", "1", "-extfile", ext)
    return f


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl for certificates")
def test_tls_scheduler_with_certificates_from_dask_config(tmp_path):
    """``--scheduler tls://...`` reaches a TLS-only scheduler (on 127.0.0.1), with the
    certificates in Dask's configuration given as environment variables, as the README says."""
    distributed = pytest.importorskip("distributed")
    from distributed.security import Security

    c = _certificates(tmp_path)
    sec = Security(tls_ca_file=str(c["ca"]), tls_scheduler_cert=str(c["cert"]),
                   tls_scheduler_key=str(c["key"]), tls_worker_cert=str(c["cert"]),
                   tls_worker_key=str(c["key"]), tls_client_cert=str(c["cert"]),
                   tls_client_key=str(c["key"]), require_encryption=True)
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TLS__CA_FILE": str(c["ca"]),
           "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": str(c["cert"]),
           "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": str(c["key"])}
    exe = Path(sys.executable).with_name("closedchain")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  protocol="tls://", host="127.0.0.1", security=sec,
                                  dashboard_address="127.0.0.1:0") as cluster:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        p = subprocess.run([str(exe), "sweep", str(FOUR_BAR), "--param", "crank=0.3:0.5:2",
                            "--out", str(tmp_path / "o"), "--scheduler",
                            cluster.scheduler_address, "--quiet"],
                           capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert [r["status"] for r in read_results(tmp_path / "o")] == ["ok", "ok"]


def test_store_of_another_sweep_is_refused(tmp_path, capsys):
    sweep(FOUR_BAR, [Range("crank", 0.3, 0.5, 2)], out=tmp_path, workers=1, progress=False)
    assert main(["sweep", str(FOUR_BAR), "--param", "crank=0.3:0.6:2", "--out",
                 str(tmp_path)]) == 2
    assert "holds the store of a different sweep" in capsys.readouterr().err
    assert len(read_results(tmp_path)) == 2


def test_set_parameters_equals_a_regenerated_urdf(tmp_path):
    """Changing placements in place gives the kinematics of the URDF written with those
    lengths (by scripts/make_models.py, independently of closedchain)."""
    sys.path.insert(0, str(MODELS.parent / "scripts"))
    from make_models import five_bar_point

    (tmp_path / "five_bar.urdf").write_text(
        five_bar_point("five_bar", 0.7, 1.1, 0.9, 1.4, 1.3).text())
    (tmp_path / "five_bar.toml").write_text(FIVE_BAR.read_text())
    ref = cc.load(tmp_path / "five_bar.toml")
    mech = cc.load(FIVE_BAR)
    mech.set_parameters({"L1": 0.7, "L2": 1.1, "L3": 0.9, "L4": 1.4, "base": 1.3})
    assert mech.parameters == ref.parameters
    assert mech.length_scale == pytest.approx(ref.length_scale)
    rng = __import__("numpy").random.default_rng(0)
    for _ in range(5):
        q = mech.random_configuration(rng)
        a, b = cc.kinematics(mech, q), cc.kinematics(ref, q)
        assert abs(a.residual - b.residual).max() < 1e-12 and abs(a.H - b.H).max() < 1e-12
        assert abs(a.J_e - b.J_e).max() < 1e-12
    with pytest.raises(cc.ClosedChainError, match="outside"):
        mech.set_parameters({"L1": -1.0})
    with pytest.raises(cc.ClosedChainError, match="unknown parameter"):
        mech.set_parameters({"L9": 1.0})


@pytest.mark.parametrize("text,needle", [
    ('L1 = { default = 1.0 }', "parameters.L1.set: must be a non-empty list"),
    ('L1 = { default = 1.0, set = [{ joint = "j9", origin = "x" }] }', "no joint named 'j9'"),
    ('L1 = { default = 1.0, set = [{ joint = "j2", origin = "w" }] }', "origin: must be one of"),
    ('L1 = { default = 1.0, set = [{ frame = "nope", origin = "x" }] }', "no link or frame"),
    ('L1 = { default = 1.0, min = 2.0, set = [{ joint = "j2", origin = "x" }] }',
     "outside [min, max]"),
])
def test_bad_parameter_specs(tmp_path, capsys, text, needle):
    shutil_copy = __import__("shutil").copy
    shutil_copy(MODELS / "five_bar" / "five_bar.urdf", tmp_path / "five_bar.urdf")
    s = FIVE_BAR.read_text()
    s = s[: s.index("[parameters]")] + "[parameters]\n" + text + "\n\n" + s[s.index("[nominal]"):]
    (tmp_path / "s.toml").write_text(s)
    assert main(["info", str(tmp_path / "s.toml")]) == 2
    assert needle in capsys.readouterr().err


def dies_on_half(mech, result):
    """A user metric that kills its worker process on the design crank = 0.5."""
    if abs(mech.parameters["crank"] - 0.5) < 1e-12:
        import os
        os._exit(3)
    return {}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_worker_dying_fails_only_its_own_design(tmp_path, workers):
    """The pool is restarted; the design that kills its worker is stored as failed after two
    tries, and the designs queued behind it are not blamed: they run and succeed."""
    designs = [{"crank": c} for c in (0.3, 0.5, 0.7, 0.9)]
    res = sweep(FOUR_BAR, designs=designs, metric_fn=dies_on_half, out=tmp_path,
                workers=workers, progress=False)
    status = {r["params"]["crank"]: (r["status"], r["error"]) for r in res.records}
    assert status[0.5][0] == "failed" and "died" in status[0.5][1]
    assert all(status[c] == ("ok", None) for c in (0.3, 0.7, 0.9)), status


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
def test_killed_sweep_on_its_own_local_dask_cluster_leaves_nothing_behind(tmp_path):
    """``--scheduler local-cluster`` starts Dask worker processes of its own: SIGKILLed
    mid-way (no clean-up runs), none of them survives (they notice the lost scheduler)."""
    pytest.importorskip("dask.distributed")
    args = [str(FOUR_BAR), "--param", "crank=0.2:1.0:5", "--param", "ground=0.5:1.1:8",
            "--scheduler", "local-cluster", "--workers", "2", "--quiet"]
    exe = Path(sys.executable).with_name("closedchain")
    out = tmp_path / "killed-dask"
    log = tmp_path / "stderr.txt"
    with log.open("w") as err_file:
        p = subprocess.Popen([str(exe), "sweep", *args, "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=err_file, text=True,
                             start_new_session=True)
    try:
        deadline = time.time() + 180
        while _count(out / "sweep.sqlite") < 2 and time.time() < deadline and p.poll() is None:
            time.sleep(0.05)
        assert p.poll() is None, log.read_text()
        assert len(_live_processes(p.pid, str(out))) >= 3  # the sweep and two Dask workers
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=60)
        assert _left_behind(p.pid, str(out), within=30.0) == []
    finally:
        kill_all(p, str(out))
    assert 2 <= _count(out / "sweep.sqlite") < 40  # interrupted mid-way, finished designs kept


def test_local_cluster_sweep_does_not_want_dasks_default_port(tmp_path):
    """``--scheduler local-cluster`` serves its HTTP endpoint on a free loopback port: with
    Dask's default port 8787 taken (another cluster on the machine), no warning."""
    pytest.importorskip("dask.distributed")
    held = socket.socket()
    try:
        held.bind(("127.0.0.1", 8787))
        held.listen()
    except OSError:
        held.close()
        pytest.skip("port 8787 is not free to hold")
    try:
        exe = Path(sys.executable).with_name("closedchain")
        p = subprocess.run([str(exe), "sweep", str(FOUR_BAR), "--param", "crank=0.3:0.5:2",
                            "--out", str(tmp_path / "o"), "--scheduler", "local-cluster",
                            "--workers", "1", "--quiet"],
                           capture_output=True, text=True, timeout=300)
    finally:
        held.close()
    assert p.returncode == 0, p.stderr[-2000:]
    assert "8787" not in p.stderr and "Warning" not in p.stderr, p.stderr
    assert [r["status"] for r in read_results(tmp_path / "o")] == ["ok", "ok"]


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
def test_a_stopped_local_pool_kills_its_workers_and_no_other_child():
    """LocalPool.stop (Ctrl-C in a sweep or a stack) kills the pool's worker processes at
    once, running tasks and all, and leaves alone a child the caller had started itself
    (the Python API runs in the caller's process)."""
    import multiprocessing

    from closedchain.pool import LocalPool

    mine = multiprocessing.Process(target=time.sleep, args=(60,))
    mine.start()
    try:
        with LocalPool(2) as pool:
            running = [pool.submit(time.sleep, 60) for _ in range(2)]
            deadline = time.time() + 30
            while len(multiprocessing.active_children()) < 3 and time.time() < deadline:
                time.sleep(0.05)
            workers = [c.pid for c in multiprocessing.active_children() if c is not mine]
            assert len(workers) == 2 and len(running) == 2
            t0 = time.time()
            pool.stop()
        assert time.time() - t0 < 10  # the 60 s tasks were not waited for
        while any(_running(pid) for pid in workers) and time.time() < t0 + 10:
            time.sleep(0.05)
        assert not any(_running(pid) for pid in workers)
        assert mine.is_alive()
    finally:
        mine.kill()
        mine.join()


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie (read from /proc)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def test_sweep_pictures_heatmaps_and_parallel_coordinates(tmp_path):
    """plot_sweep over a full 2-parameter grid: a heatmap per headline metric (and the
    Grashof classes), the parallel-coordinates view: SVGs whose cells are coloured by the
    designs' classes, a line a design; no plotting library imported."""
    import xml.etree.ElementTree as ET

    from closedchain.viz.svg import TAB10, legend_labels
    from closedchain.viz.sweep_plots import plot_sweep

    res = sweep(FOUR_BAR, [Range("crank", 0.2, 0.9, 2), Range("ground", 0.6, 1.2, 2)],
                out=tmp_path / "store", workers=1, resolution=16, progress=False)
    files = plot_sweep(res.records, tmp_path, "free_fraction", ["crank", "ground"])
    names = {f.name for f in files}
    assert {"heatmap_free_fraction.svg", "heatmap_grashof.svg",
            "parallel_coordinates.svg"} <= names
    classes = sorted({str(r["metrics"]["grashof"]) for r in res.records})
    assert len(classes) > 1  # the grid crosses the Grashof condition
    svg = ET.parse(tmp_path / "heatmap_grashof.svg").getroot()
    assert (svg.get("width"), svg.get("height")) == ("650", "500")
    ns = "{http://www.w3.org/2000/svg}"
    (cells,) = [g for g in svg.iter(f"{ns}g") if g.get("class") == "cells"]
    fills = [r.get("fill") for r in cells]
    # the cells row by row from the bottom (ground), crank across: each its design's class
    want = []
    for g in (0.6, 1.2):
        for c in (0.2, 0.9):
            (rec,) = [r for r in res.records if r["params"] == {"crank": c, "ground": g}]
            want.append(TAB10[classes.index(str(rec["metrics"]["grashof"]))])
    assert fills == want
    assert legend_labels((tmp_path / "heatmap_grashof.svg").read_text()) == classes
    par = ET.parse(tmp_path / "parallel_coordinates.svg").getroot()
    assert sum(g.get("class") == "line" for g in par.iter(f"{ns}g")) == len(res.records)
    code = ("import sys, closedchain.viz.sweep_plots; "
            "sys.exit(any(m.split('.')[0] == 'matplotlib' for m in sys.modules))")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
