"""``view``: the scene (against Pinocchio's kinematics), the static page in a real browser,
the live server, and bad input."""

from __future__ import annotations

import ipaddress
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import geometry as G
import numpy as np
import pinocchio as pin
import pytest
from conftest import MODELS, shipped_specs

import closedchain as cc
from closedchain.cli import main
from closedchain.viz import meshcat_view as mv
from closedchain.viz import server as srv
from closedchain.viz.scene import COLORS, pose_scene, world_pose

FIVE_BAR = MODELS / "five_bar" / "five_bar.toml"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def fk(mech: cc.Mechanism, q: np.ndarray):
    data = mech.model.createData()
    pin.forwardKinematics(mech.model, data, q)
    pin.updateFramePlacements(mech.model, data)
    return data


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_scene_matches_forward_kinematics(spec):
    mech = cc.load(spec)
    rng = np.random.default_rng(0)
    res = cc.assemble(mech, mech.random_configuration(rng))
    q = res.q
    ps = pose_scene(mech, q, "t")
    data = fk(mech, q)
    from closedchain.viz.scene import placements
    oMi = placements(mech, q)
    by = {n.path: n for n in ps.nodes}
    # a sphere per joint, at the joint origin
    for j in mech.joints:
        T = world_pose(by[f"joints/{j.name}"], oMi)
        np.testing.assert_allclose(T[:3, 3], data.oMi[j.id].translation, atol=1e-12)
    # two markers per loop, at the loop frames; the end effector marker at its frame
    for lp in mech.loops:
        for side, fid in zip("ab", lp.frame_ids, strict=True):
            T = world_pose(by[f"loops/{lp.name}_{side}"], oMi)
            np.testing.assert_allclose(T[:3, 3], data.oMf[fid].translation, atol=1e-12)
    if mech.ee_frame_id is not None:
        T = world_pose(by["end_effector"], oMi)
        np.testing.assert_allclose(T[:3, 3], data.oMf[mech.ee_frame_id].translation, atol=1e-12)
    # every moving link is drawn (no visuals in these URDFs: skeleton segments), and each
    # segment joins two points of the mechanism
    for j in mech.joints:
        assert any(p.startswith(f"links/{j.name}/") for p in by), j.name
    points = [data.oMi[j.id].translation for j in mech.joints] + [
        data.oMf[f].translation for lp in mech.loops for f in lp.frame_ids] + [
        M.translation for M in data.oMi]
    if mech.ee_frame_id is not None:
        points.append(data.oMf[mech.ee_frame_id].translation)
    for n in ps.nodes:
        if n.shape != "cylinder" or not n.path.startswith("links/"):
            continue
        T = world_pose(n, oMi)
        for end in (T[:3, 3] + 0.5 * n.size[0] * T[:3, 1], T[:3, 3] - 0.5 * n.size[0] * T[:3, 1]):
            assert min(np.linalg.norm(end - p) for p in points) < 1e-9


def test_urdf_visuals_are_used(tmp_path):
    """Links with visual primitives are drawn from them, placed as Pinocchio places them."""
    urdf = (MODELS / "four_bar" / "crank_rocker.urdf").read_text().replace(
        '<link name="crank"/>',
        '<link name="crank"><visual><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/>'
        '</geometry></visual></link>')
    (tmp_path / "crank_rocker.urdf").write_text(urdf)
    (tmp_path / "s.toml").write_text((MODELS / "four_bar" / "crank_rocker.toml").read_text())
    mech = cc.load(tmp_path / "s.toml")
    gm = mv.visual_model(mech)
    assert gm is not None and gm.ngeoms == 1
    q = cc.assemble(mech, mech.nominal()).q
    ps = pose_scene(mech, q, "t", geom=gm)
    urdf_nodes = [n for n in ps.nodes if n.shape == "urdf"]
    assert len(urdf_nodes) == 1 and not any(n.path.startswith("links/j1/segment")
                                            for n in ps.nodes)
    gd = gm.createData()
    data = mech.model.createData()
    pin.updateGeometryPlacements(mech.model, data, gm, gd, q)
    from closedchain.viz.scene import placements
    np.testing.assert_allclose(world_pose(urdf_nodes[0], placements(mech, q)),
                               gd.oMg[0].homogeneous, atol=1e-12)
    assert mv._geometry(urdf_nodes[0]) is not None


def test_show_api_draws_into_a_visualizer():
    """closedchain.viz.show, the notebook API, against a live meshcat server."""
    from closedchain import viz
    from closedchain.viz import server as srv

    mech = cc.load(FIVE_BAR)
    q = cc.assemble_nominal(mech).q
    server = srv.start(srv.free_port(7600))
    try:
        vis = viz.show(mech, [q], vis=mv.connect(server.zmq_url))
        page = vis.static_html()
    finally:
        server.stop()
    import base64
    import re

    blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)\"", page)]
    drawn = [b for b in blobs if b"/closedchain/00 regular/" in b]
    nodes = pose_scene(mech, q, "t").nodes
    assert len(drawn) >= 2 * len(nodes)  # an object and a transform per node


def test_singularity_cues():
    mech = cc.load(FIVE_BAR)
    g = cc.generic_ranks(mech)
    cases = G.five_bar_cases()
    def scene(name):
        q = mech.q_from_values(G.five_bar_point_q(*cases[name][0]), "t")
        return pose_scene(mech, q, name, cc.classify(mech, q, g))
    # inner links collinear: both distal links highlighted, a motion arrow at the cut
    s = scene("inner_collinear")
    assert s.kind == "actuator/nondegenerate"
    hl = {n.path.split("/")[1] for n in s.nodes if n.path.startswith("links/")
          and n.color == COLORS["actuator/nondegenerate"]}
    assert hl == {"j2", "j4"}  # bodies of the distal links l2 (joint j2) and r2 (joint j4)
    assert any(n.path.startswith("cues/motion/closure") for n in s.nodes)
    # left leg stretched: the left leg highlighted, the lost direction drawn at the EE
    s = scene("left_leg_stretched")
    hl = {n.path.split("/")[1] for n in s.nodes if n.path.startswith("links/")
          and n.color == COLORS["end_effector"]}
    assert hl == {"j1", "j2"}
    assert any(n.path.startswith("cues/lost_output_0") for n in s.nodes)
    # degenerate: an animated self-motion that keeps the loop closed and the actuators still
    s = scene("elbows_coincident")
    assert s.kind == "actuator/degenerate" and len(s.motion) > 30
    for qm in s.motion[::10]:
        assert np.linalg.norm(cc.residual(mech, qm)) < 1e-9
        v = mech.q_to_values(qm)
        assert abs(v["j1"] - mech.q_to_values(s.q)["j1"]) < 1e-9
    spread = max(mech.distance(s.q, qm) for qm in s.motion)
    assert spread > 1.0  # a finite motion, not a wiggle


def export_flagged(tmp_path: Path, name: str) -> Path:
    out = tmp_path / f"{name}.html"
    assert main(["view", str(FIVE_BAR), "--q", f"@{MODELS}/five_bar/poses/{name}.json",
                 "--html", str(out)]) == 0
    return out


def chromium(args: list[str], tmp_path: Path) -> subprocess.CompletedProcess:
    prof = tmp_path / f"profile-{time.monotonic_ns()}"
    return subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", f"--user-data-dir={prof}", "--window-size=800,600",
         "--virtual-time-budget=5000", *args], capture_output=True, text=True, timeout=120)


def test_static_html_is_self_contained(tmp_path):
    page = export_flagged(tmp_path, "inner_collinear").read_text()
    assert "MeshCat.Viewer" in page and "closedchain-legend" in page
    assert "http://" not in page.split("<script>")[0]  # nothing fetched before the viewer
    assert "<script src=" not in page  # the viewer's JavaScript is inlined


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="chromium is not installed (.ci/run installs it)")
def test_static_html_renders_in_chromium(tmp_path):
    from PIL import Image

    if CHROMIUM is None:
        pytest.fail("CI must have chromium: .ci/run installs Debian's chromium")
    page = export_flagged(tmp_path, "inner_collinear")
    png = tmp_path / "shot.png"
    p = chromium([f"--screenshot={png}", page.as_uri()], tmp_path)
    assert png.is_file(), p.stderr[-2000:]
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    orange = (r > 170) & (g > 60) & (g < 170) & (b < 90)          # the aligned inner links
    grey = (abs(r - g) < 12) & (abs(g - b) < 12) & (r > 90) & (r < 200)  # the other links
    assert orange.sum() > 800, orange.sum()
    assert grey.sum() > 800, grey.sum()
    # the scene's object names, read back from the page's three.js scene
    names = _read_scene(chromium, page, tmp_path,
                        "var n=[];viewer.scene.traverse(function(o){if(o.name)n.push(o.name)});")
    assert "closedchain" in names and "00 actuator (nondegenerate) [request]" in names
    assert {"closure_a", "closure_b", "j1", "j2", "j4", "j5", "end_effector"} <= set(names)


# ------------------------------------------ a stack's singular surfaces (issue 10, point 4)
THREE_RPR = MODELS / "three_rpr" / "three_rpr.toml"


def export_stack(tmp_path: Path, scan_json: Path, capsys) -> Path:
    out = tmp_path / "stack.html"
    assert main(["view", str(THREE_RPR), "--from", str(scan_json), "--html", str(out)]) == 0
    assert "singular surface: actuator (nondegenerate)" in capsys.readouterr().out
    return out


def test_stack_export_holds_the_lofted_surfaces(tmp_path, capsys, three_rpr_stack):
    """view --from a stack's scan.json: the page carries loft()'s meshes themselves (their
    vertex and index arrays in meshcat's scene commands), their placement (x, y real, yaw
    vertical and scaled, beside the robot) in the legend and its JSON record, and the
    flagged poses of every slice."""
    import base64
    import re

    from closedchain.scan.io import read_stack
    from closedchain.viz.loft import loft

    page = export_stack(tmp_path, three_rpr_stack, capsys).read_text()
    mech = cc.load(THREE_RPR)
    meshes = loft(read_stack(three_rpr_stack, mech), mech)
    assert [m.kind for m in meshes] == ["actuator/nondegenerate"]
    blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)\"", page)]
    m = meshes[0]
    drawn = [b for b in blobs if b"/closedchain/surfaces/actuator-nondegenerate" in b]
    assert any(m.vertices.astype("<f4").tobytes() in b for b in drawn)
    assert any(m.faces.astype("<u4").tobytes() in b for b in drawn)
    rec = json.loads(page.split('id="closedchain-surfaces-data">', 1)[1].split("</script>")[0])
    assert rec["axes"] == ["x", "y", "yaw"] and rec["units"] == ["m", "m", "rad"]
    assert rec["meshes"] == [{"type": "actuator/nondegenerate", "vertices": len(m.vertices),
                              "triangles": len(m.faces)}]
    M = np.array(rec["transform"])
    assert M[0, 0] == M[1, 1] == 1.0 and M[2, 2] > 0  # x, y real; yaw up, scaled
    assert M[0, 3] > 0 and M[1, 3] == 0  # moved beside the robot along x
    # the surfaces start beyond the robot along x: past every joint of every pose drawn
    # (the middle sample of each slice's branches), by Pinocchio's forward kinematics
    robot_x = max(fk(mech, mech.q_from_values(b["configurations"][len(b["configurations"])
                                                                 // 2])).oMi[j].translation[0]
                  for rec in json.loads(three_rpr_stack.read_text())["slices"]
                  for b in rec["singular_branches"] for j in range(1, mech.model.njoints))
    assert M[0, 0] * m.vertices[:, 0].min() + M[0, 3] > robot_x
    assert "yaw [rad] along world z" in page and "drawn beside the robot" in page
    for v in ("yaw=0.2", "yaw=0.3", "yaw=0.4"):
        assert f"[branch, {v}]" in page
    # --max-poses spreads the poses over the slices
    assert main(["view", str(THREE_RPR), "--from", str(three_rpr_stack), "--max-poses", "3",
                 "--html", str(tmp_path / "few.html")]) == 0
    shown = [ln for ln in capsys.readouterr().out.splitlines() if "[branch" in ln]
    assert [ln.split("[branch, ")[1] for ln in shown] == ["yaw=0.2]", "yaw=0.3]", "yaw=0.4]"]


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="chromium is not installed (.ci/run installs it)")
def test_stack_surfaces_render_in_chromium(tmp_path, capsys, three_rpr_stack):
    """The page's three.js scene holds the surface meshes with every vertex and triangle,
    and they are drawn: hiding them changes many pixels, which turn redder (the orange of
    actuator singularities, semi-transparent over meshcat's blue background)."""
    from PIL import Image

    if CHROMIUM is None:
        pytest.fail("CI must have chromium: .ci/run installs Debian's chromium")
    from closedchain.scan.io import read_stack
    from closedchain.viz.loft import loft

    page = export_stack(tmp_path, three_rpr_stack, capsys)
    mech = cc.load(THREE_RPR)
    m = loft(read_stack(three_rpr_stack, mech), mech)[0]
    shots = {}
    for name, hide in (("shown", ""), ("hidden", (
            "<script>setTimeout(function(){viewer.set_property(['meshcat','closedchain','surfaces'],"
            "'visible',false)},300);</script>"))):
        variant = tmp_path / f"{name}.html"
        variant.write_text(page.read_text().replace("</body>", hide + "</body>", 1))
        png = tmp_path / f"{name}.png"
        p = chromium([f"--screenshot={png}", variant.as_uri()], tmp_path)
        assert png.is_file(), p.stderr[-2000:]
        shots[name] = np.asarray(Image.open(png).convert("RGB")).astype(int)
    changed = np.abs(shots["shown"] - shots["hidden"]).sum(axis=2) > 30
    redder = shots["shown"][..., 0] - shots["hidden"][..., 0]
    assert changed.sum() > 3000, changed.sum()
    assert np.median(redder[changed]) > 20
    drawn = _read_scene(chromium, page, tmp_path, (
        "var n={};viewer.scene.traverse(function(o){"
        "if(o.geometry&&o.parent&&o.parent.name){var g=o.geometry;n[o.parent.name]="
        "[g.attributes.position?g.attributes.position.count:0,g.index?g.index.count:0]}});"))
    assert drawn["actuator-nondegenerate"] == [len(m.vertices), 3 * len(m.faces)]
    assert drawn["axes"][0] == 6  # three axis segments


def test_surface_placement_positions_in_place_angles_scaled_beside():
    """Three positions (a Delta's x-y-z) are drawn where they are; x-y-yaw keeps x and y,
    draws yaw along z scaled to the surfaces' widest range from the robot's lowest point,
    and moves the surfaces past the robot along x."""
    from closedchain.viz.loft import Mesh

    robot = np.array([[0.0, 0.0, 0.0], [2.0, 1.0, 0.5]])
    tri = np.array([[0, 1, 2]])
    delta = Mesh(np.array([[-0.1, -0.1, -0.3], [0.1, 0.0, -0.2], [0.0, 0.1, -0.1]]), tri,
                 "actuator/nondegenerate")
    p = mv.surface_placement([delta], robot, 1.0)
    np.testing.assert_array_equal(p.transform, np.eye(4))
    assert p.scale is None and "in place (real positions)" in p.describe(delta.axes,
                                                                           delta.units)
    yaw = Mesh(np.array([[-1.0, 0.0, 0.2], [1.0, 3.0, 0.5], [0.0, 1.0, 0.3]]), tri,
               "actuator/nondegenerate", ("x", "y", "yaw"), ("m", "m", "rad"))
    p = mv.surface_placement([yaw], robot, 1.0)
    W = yaw.vertices @ p.transform[:3, :3].T + p.transform[:3, 3]
    assert p.scale == pytest.approx(3.0 / 0.3)  # the y range (3 m) over the yaw range
    np.testing.assert_allclose(W[:, 1], yaw.vertices[:, 1])  # y as it is
    np.testing.assert_allclose(np.diff(W[:, 0]), np.diff(yaw.vertices[:, 0]))  # x moved
    np.testing.assert_allclose(W[:, 2], 10.0 * (yaw.vertices[:, 2] - 0.2))
    assert W[:, 0].min() > robot[:, 0].max()
    assert "z = 10 m/rad × (yaw − 0.2 rad)" in p.describe(yaw.axes, yaw.units)


def test_show_api_draws_surfaces():
    """closedchain.viz.show(..., surfaces=...) draws them into the notebook's visualizer."""
    from closedchain import viz
    from closedchain.viz.loft import Mesh

    mech = cc.load(THREE_RPR)
    mesh = Mesh(np.array([[0.0, 0, 0.1], [1, 0, 0.1], [0, 1, 0.2]]), np.array([[0, 1, 2]]),
                "end_effector", ("x", "y", "yaw"), ("m", "m", "rad"))
    server = srv.start(srv.free_port(7650))
    try:
        vis = viz.show(mech, [cc.assemble_nominal(mech).q], vis=mv.connect(server.zmq_url),
                       surfaces=[mesh])
        page = vis.static_html()
    finally:
        server.stop()
    import base64
    import re

    blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)\"", page)]
    assert any(b"/closedchain/surfaces/end_effector" in b
               and mesh.vertices.astype("<f4").tobytes() in b for b in blobs)


def test_view_of_a_scan_that_is_no_stack_draws_no_surface(tmp_path, capsys):
    """A single held slice's scan.json is shown as before: its poses, no surfaces."""
    assert main(["scan", str(THREE_RPR), "--hold", "yaw=0.3", "--resolution", "16",
                 "--out", str(tmp_path / "s"), "--quiet"]) == 0
    capsys.readouterr()
    out = tmp_path / "one.html"
    assert main(["view", str(THREE_RPR), "--from", str(tmp_path / "s" / "scan.json"),
                 "--html", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "[branch]" in printed and "singular surface" not in printed
    page = out.read_text()
    assert "closedchain-surfaces" not in page and "/closedchain/surfaces" not in page


def _corrupt(d: dict, how: str) -> dict:
    d = json.loads(json.dumps(d))
    if how == "count":
        d["slices"].pop()
    elif how == "axis":
        d["slices_along"] = {"name": "yaw", "lo": "low", "hi": 0.4, "n": 3}
    elif how == "slice":
        d["slices"][1]["singular_branches"] = [{"configurations": 7}]
    elif how == "value":
        d["slices"][2]["hold"]["yaw"] = 1.5
    elif how == "record":
        d["slices"][0] = [1, 2]
    return d


@pytest.mark.parametrize("how,message", [
    ("count", "malformed stack: 2 slice records for 3 slices along yaw"),
    ("axis", "malformed stack (slices_along: ValueError"),
    ("slice", "slice 1 (yaw=0.3): malformed scan.json"),
    ("value", "slice 2 (yaw=0.4): malformed stack: the slice holds yaw=1.5"),
    ("record", "slice 0 (yaw=0.2): not a closedchain scan.json"),
])
def test_corrupt_stack_exits_2_naming_the_file(tmp_path, capsys, three_rpr_stack, how,
                                               message):
    bad = tmp_path / "scan.json"
    bad.write_text(json.dumps(_corrupt(json.loads(three_rpr_stack.read_text()), how)))
    rc = main(["view", str(THREE_RPR), "--from", str(bad), "--html", str(tmp_path / "o.html")])
    err = capsys.readouterr().err
    assert rc == 2 and f"--from {bad}" in err and message in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.html").exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_view(port: int, *extra: str) -> tuple[subprocess.Popen, str]:
    exe = Path(sys.executable).with_name("closedchain")
    p = subprocess.Popen([str(exe), "view", str(FIVE_BAR), "--port", str(port), *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline:
        line = p.stdout.readline()
        if "meshcat viewer:" in line:
            return p, line.split("meshcat viewer:")[1].split()[0]
        if p.poll() is not None:
            break
    p.kill()
    raise AssertionError(f"view did not start: {p.stderr.read()}")


def test_live_server_serves_and_stops_cleanly():
    port = _free_port()
    p, url = _start_view(port)
    try:
        assert url == f"http://127.0.0.1:{port}/static/"
        body = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "main.min.js" in body
        js = urllib.request.urlopen(url + "main.min.js", timeout=10)
        assert js.status == 200 and b"MeshCat" in js.read()
    finally:
        p.send_signal(signal.SIGTERM)
        code = p.wait(timeout=20)
    assert code == 0 and "viewer stopped" in p.stdout.read()
    time.sleep(0.5)
    with pytest.raises(OSError):  # the meshcat server is gone too
        urllib.request.urlopen(url, timeout=2)


def test_port_in_use_takes_the_next_free_one():
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen()
        busy = blocker.getsockname()[1]
        p, url = _start_view(busy)
        try:
            assert f":{busy}/" not in url
            assert urllib.request.urlopen(url, timeout=10).status == 200
        finally:
            p.send_signal(signal.SIGINT)
            assert p.wait(timeout=20) == 0
        assert f"port {busy} is in use" in p.stderr.read()


def test_view_bad_input(tmp_path, capsys):
    # a scan.json of another mechanism
    other = tmp_path / "scan.json"
    other.write_text(json.dumps({"mechanism": "four_bar", "singular_points": [],
                                 "singular_branches": []}))
    assert main(["view", str(FIVE_BAR), "--from", str(other), "--html",
                 str(tmp_path / "o.html")]) == 2
    assert "is a scan of 'four_bar', not of 'five_bar'" in capsys.readouterr().err
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    assert main(["view", str(FIVE_BAR), "--from", str(broken)]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    # a configuration that is not assembled
    assert main(["view", str(FIVE_BAR), "--q", '{"j1": 1, "j2": 0, "j5": 1, "j4": 0}',
                 "--html", str(tmp_path / "o.html")]) == 2
    assert "not on the loops" in capsys.readouterr().err
    assert not (tmp_path / "o.html").exists()


def test_real_robot_meshes_from_example_robot_data(tmp_path):
    """Panda's package:// meshes resolve from the installed example-robot-data and load."""
    (tmp_path / "p.toml").write_text(
        'name = "panda_loop"\nurdf = "example-robot-data:panda"\n[[loops]]\nname = "w"\n'
        'frames = ["panda_link7", "panda_link0"]\ntype = "weld"\n')
    mech = cc.load(tmp_path / "p.toml")
    gm = mv.visual_model(mech)
    assert gm is not None and gm.ngeoms >= 8
    ps = pose_scene(mech, mech.neutral(), "t", geom=gm)
    meshes = [n for n in ps.nodes if n.shape == "urdf"]
    assert len(meshes) == gm.ngeoms
    loaded = [mv._geometry(n) for n in meshes]
    assert sum(g is not None for g in loaded) == len(meshes)
    import meshcat.geometry as mg

    assert all(isinstance(g[0], mg.MeshGeometry) for g in loaded)  # the .dae files themselves


# ------------------------------------------------- who can reach the live viewer (issue 16)
def _listening_sockets() -> dict[int, tuple[str, int]]:
    """{socket inode: (address, port)} of every listening TCP socket, from the kernel's
    socket table (/proc/net/tcp and tcp6, state 0A)."""
    out = {}
    for name in ("tcp", "tcp6"):
        table = Path("/proc/net") / name
        if not table.exists():
            continue
        for line in table.read_text().splitlines()[1:]:
            f = line.split()
            if f[3] != "0A":
                continue
            addr_hex, port_hex = f[1].split(":")
            raw = bytes.fromhex(addr_hex)  # 32-bit words in host (little-endian) order
            raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
            out[int(f[9])] = (str(ipaddress.ip_address(raw)), int(port_hex, 16))
    return out


def _process_tree(pid: int) -> set[int]:
    """``pid`` and all its descendants (by the parent pid in /proc/*/stat)."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    tree, todo = set(), [pid]
    while todo:
        p = todo.pop()
        tree.add(p)
        todo += children.get(p, [])
    return tree


def _socket_inodes(pids: set[int]) -> set[int]:
    out = set()
    for pid in pids:
        try:
            fds = list(Path(f"/proc/{pid}/fd").iterdir())
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                out.add(int(target[8:-1]))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _zmq_port(pids: set[int]) -> int:
    for pid in pids:
        args = Path(f"/proc/{pid}/cmdline").read_bytes().decode().split("\0")
        if "closedchain.viz.server" in args:
            return int(args[args.index("--zmq-port") + 1])
    raise AssertionError("no meshcat server process in the tree")


def _viewer_sockets(p: subprocess.Popen) -> tuple[set[int], list[tuple[str, int]]]:
    """The process tree of a running ``closedchain view`` and its listening sockets."""
    tree = _process_tree(p.pid)
    listening = _listening_sockets()
    return tree, sorted(listening[i] for i in _socket_inodes(tree) if i in listening)


def _stop_and_check_nothing_left(p: subprocess.Popen, tree: set[int]) -> None:
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=20) == 0
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(pid) for pid in tree):
        time.sleep(0.1)
    assert not [pid for pid in tree if _alive(pid)], "a process of the viewer is left"


linux_only = pytest.mark.skipif(not Path("/proc/net/tcp").exists(),
                                reason="reads Linux's socket table")


@linux_only
def test_live_viewer_listens_on_loopback_only_and_leaves_nothing_behind():
    port = _free_port()
    p, url = _start_view(port)
    try:
        assert urllib.request.urlopen(url, timeout=10).status == 200
        tree, sockets = _viewer_sockets(p)
        assert len(tree) >= 2  # the command and its meshcat server
        ports = {pt for _, pt in sockets}
        assert port in ports and _zmq_port(tree) in ports, sockets  # web and ZeroMQ
        assert all(addr in ("127.0.0.1", "::1") for addr, _ in sockets), sockets
    except BaseException:
        p.kill()
        raise
    _stop_and_check_nothing_left(p, tree)


@linux_only
def test_show_starts_its_own_server_on_loopback_only():
    """``closedchain.viz.show`` without a visualizer (meshcat's own server would listen on
    every interface)."""
    from closedchain import viz

    mech = cc.load(FIVE_BAR)
    vis = viz.show(mech, [cc.assemble(mech, mech.nominal(), hold=mech.actuated).q])
    proc = vis.window.server_proc
    try:
        port = int(vis.url().rsplit(":", 1)[1].split("/")[0])
        listening = _listening_sockets()
        sockets = [listening[i] for i in _socket_inodes({proc.pid}) if i in listening]
        assert port in {pt for _, pt in sockets}
        assert all(addr in ("127.0.0.1", "::1") for addr, _ in sockets), sockets
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@linux_only
def test_killed_viewer_leaves_no_server_behind():
    """Even SIGKILL (no chance to clean up): the server notices its parent is gone."""
    p, _ = _start_view(_free_port())
    tree = _process_tree(p.pid)
    assert len(tree) >= 2
    p.kill()
    p.wait(timeout=10)
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(pid) for pid in tree):
        time.sleep(0.1)
    assert not [pid for pid in tree if _alive(pid)], "the meshcat server outlived its parent"


@linux_only
def test_host_serves_the_address_given_and_zmq_stays_on_loopback():
    """``--host`` with another loopback address (tests bind nothing but loopback)."""
    try:
        srv.check_host("127.0.0.2")
    except OSError:
        pytest.skip("127.0.0.2 cannot be bound here")
    port = _free_port()
    p, url = _start_view(port, "--host", "127.0.0.2")
    try:
        assert url == f"http://127.0.0.2:{port}/static/"
        assert urllib.request.urlopen(url, timeout=10).status == 200
        tree, sockets = _viewer_sockets(p)
        assert ("127.0.0.2", port) in sockets and ("127.0.0.1", _zmq_port(tree)) in sockets
        assert {addr for addr, _ in sockets} == {"127.0.0.1", "127.0.0.2"}, sockets
    except BaseException:
        p.kill()
        raise
    _stop_and_check_nothing_left(p, tree)
    assert "warning" not in p.stderr.read()  # 127.0.0.2 is loopback: nothing to warn about


def test_host_not_loopback_warns(monkeypatch, capsys):
    """The warning of ``--host 0.0.0.0``, without binding anything (the server start is
    replaced by a failure)."""
    monkeypatch.setattr(srv, "check_host", lambda host: None)
    monkeypatch.setattr(srv, "port_free", lambda port, host: True)

    def no_server(port, host):
        raise OSError("not started in this test")

    monkeypatch.setattr(srv, "start", no_server)
    assert main(["view", str(FIVE_BAR), "--host", "0.0.0.0", "--port", "7001"]) == 2
    err = capsys.readouterr().err.splitlines()
    warnings = [line for line in err if "warning" in line]
    assert warnings == ["closedchain: warning: the viewer listens on every IPv4 interface "
                        "(0.0.0.0), port 7001, not on loopback: the scene is visible to anyone "
                        "who can reach that address"]
    assert "--port: cannot serve on 0.0.0.0 port 7001" in err[-1]


def test_exposure_warning_and_urls():
    for host in ("127.0.0.1", "127.0.0.2", "::1"):
        assert srv.exposure_warning(host, 7000) is None
    for host in ("0.0.0.0", "::", "192.168.1.5", "fe80::1"):
        w = srv.exposure_warning(host, 7000)
        assert w.startswith("closedchain: warning:") and "\n" not in w and "anyone" in w
    assert srv.web_url("127.0.0.1", 7000) == "http://127.0.0.1:7000/static/"
    assert srv.web_url("::1", 7000) == "http://[::1]:7000/static/"
    assert srv.web_url("0.0.0.0", 7000) == "http://127.0.0.1:7000/static/"


def test_port_held_on_another_interface_is_not_free():
    """A listener on another loopback address, or on IPv6, holds the port too."""
    holders = [(socket.AF_INET, "127.0.0.2")]
    if socket.has_ipv6:
        holders.append((socket.AF_INET6, "::1"))
    for family, addr in holders:
        with socket.socket(family, socket.SOCK_STREAM) as s:
            try:
                s.bind((addr, 0))
            except OSError:
                continue  # that address is not available here
            s.listen()
            port = s.getsockname()[1]
            assert not srv.port_free(port), addr
            assert srv.free_port(port) != port
    port = _free_port()
    for host in ("127.0.0.1", "::1"):
        try:
            srv.check_host(host)
        except OSError:
            continue  # no IPv6 here
        assert srv.port_free(port, host), host


def test_view_bad_host_and_package_path(tmp_path, capsys):
    for host, needle in [("192.0.2.1", "--host: 192.0.2.1 is not an address of this machine"),
                         ("localhost", "--host: not an IP address: 'localhost'"),
                         ("127.0.0.1:7000", "--host: not an IP address")]:
        assert main(["view", str(FIVE_BAR), "--host", host]) == 2
        err = capsys.readouterr().err
        assert needle in err and "Traceback" not in err
    missing = tmp_path / "nowhere"
    assert main(["view", str(FIVE_BAR), "--package-path", str(missing), "--html",
                 str(tmp_path / "o.html")]) == 2
    assert f"--package-path {missing}: not a folder" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["view", str(FIVE_BAR), "--port", "70000"])
    assert e.value.code == 2
    assert "--port: must be between 1 and 65535" in capsys.readouterr().err


STL_HEADER = b"closedchain test mesh".ljust(80, b" ")


def _spec_with_package_mesh(tmp_path: Path) -> tuple[Path, Path]:
    """A four-bar whose crank is a ``package://testpkg/...`` mesh kept in a folder of its
    own (not beside the URDF); returns (spec, folder holding testpkg)."""
    import struct

    pkgs = tmp_path / "pkgs"
    (pkgs / "testpkg" / "meshes").mkdir(parents=True)
    tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.4, 0, 0, 0, 0.05, 0, 0)
    (pkgs / "testpkg" / "meshes" / "crank.stl").write_bytes(
        STL_HEADER + struct.pack("<I", 1) + tri)
    robot = tmp_path / "robot"
    robot.mkdir()
    urdf = (MODELS / "four_bar" / "crank_rocker.urdf").read_text().replace(
        '<link name="crank"/>',
        '<link name="crank"><visual><geometry><mesh filename="package://testpkg/meshes/'
        'crank.stl"/></geometry></visual></link>')
    (robot / "crank_rocker.urdf").write_text(urdf)
    spec = robot / "s.toml"
    spec.write_text((MODELS / "four_bar" / "crank_rocker.toml").read_text())
    return spec, pkgs


def _embedded(page: str) -> list[str]:
    data = page.split('<script type="application/json" id="closedchain-embedded-files">', 1)[1]
    return json.loads(data.split("</script>", 1)[0])["mesh_files"]


def test_package_path_and_the_files_an_export_embeds(tmp_path, capsys, monkeypatch):
    import base64
    import re

    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    spec, pkgs = _spec_with_package_mesh(tmp_path)
    mesh = pkgs / "testpkg" / "meshes" / "crank.stl"
    # not found: said so, drawn as a skeleton, nothing embedded
    out = tmp_path / "skeleton.html"
    assert main(["view", str(spec), "--html", str(out)]) == 0
    cap = capsys.readouterr()
    assert "warning:" in cap.err and "package://testpkg/meshes/crank.stl" in cap.err
    assert "--package-path" in cap.err and "embedded mesh files (0): none" in cap.out
    assert _embedded(out.read_text()) == []
    # found with --package-path, or through ROS_PACKAGE_PATH: embedded and listed
    for how in ("option", "env"):
        out = tmp_path / f"{how}.html"
        argv = ["view", str(spec), "--html", str(out)]
        if how == "option":
            argv += ["--package-path", str(pkgs)]
        else:
            monkeypatch.setenv("ROS_PACKAGE_PATH", str(pkgs))
        assert main(argv) == 0
        cap = capsys.readouterr()
        assert "warning" not in cap.err
        assert f"embedded mesh files (1):\n  {mesh}\n" in cap.out
        page = out.read_text()
        assert _embedded(page) == ["testpkg/meshes/crank.stl"]  # package-relative
        assert "embedded mesh files (1)" in page and str(tmp_path) not in page
        blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)\"", page)]
        assert any(STL_HEADER in b for b in blobs)  # the file itself is in the page
    # the API records the same list
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    mech = cc.load(spec)
    q = cc.assemble(mech, mech.nominal()).q
    poses = mv.pose_scenes(mech, [q], geom=mv.visual_model(mech, [pkgs]))
    assert mv.mesh_files(poses) == [mesh]
    assert mv.mesh_files(mv.pose_scenes(mech, [q])) == []  # not found without the folder


def _read_scene(chromium, page, tmp_path, collect: str):
    """Run ``collect`` (JavaScript filling a variable ``n``) on the page's three.js scene in
    Chromium, 0.8 s after load, and return ``n`` read back from the dumped DOM."""
    probe = tmp_path / "probe.html"
    probe.write_text(page.read_text().replace("</body>", (
        "<script>setTimeout(function(){" + collect + "var p=document.createElement('pre');"
        "p.id='names';p.textContent=JSON.stringify(n);document.body.appendChild(p);},800);"
        "</script></body>"), 1))
    dom = chromium(["--dump-dom", probe.as_uri()], tmp_path).stdout
    return json.loads(dom.split('<pre id="names">', 1)[1].split("</pre>", 1)[0])


# ------------------------------------------------ a connect path, played (issue 11, point 4)
def _connect_path(tmp_path: Path, capsys) -> tuple[Path, list]:
    assert main(["connect", str(FIVE_BAR), "--from", '{"j1": 1.74, "j5": 1.32}', "--to",
                 '{"j1": 2.2, "j5": 1.6}', "--assemble", "--resolution", "32", "--json"]) == 0
    path = json.loads(capsys.readouterr().out)
    assert isinstance(path, list) and len(path) > 3
    f = tmp_path / "path.json"
    f.write_text(json.dumps(path))
    return f, path


def test_view_path_exports_the_path_as_an_animation(tmp_path, capsys):
    """view --path FILE: the page holds one meshcat animation (the path); a file without a
    path, or not JSON, exits 2 with one message."""
    import base64
    import re

    f, path = _connect_path(tmp_path, capsys)
    out = tmp_path / "path.html"
    assert main(["view", str(FIVE_BAR), "--path", str(f), "--html", str(out)]) == 0
    assert f"path of {len(path)} configurations, animated" in capsys.readouterr().out
    page = out.read_text()
    blobs = [base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)\"", page)]
    anim = [b for b in blobs if b"set_animation" in b]
    assert len(anim) == 1
    # bad input: a file without a path, and unreadable JSON, exit 2 with one message
    (tmp_path / "none.json").write_text(json.dumps({"connected": False}))
    assert main(["view", str(FIVE_BAR), "--path", str(tmp_path / "none.json"), "--html",
                 str(out)]) == 2
    assert "holds no path" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text("[")
    assert main(["view", str(FIVE_BAR), "--path", str(tmp_path / "bad.json"), "--html",
                 str(out)]) == 2
    assert "not valid JSON" in capsys.readouterr().err


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="chromium is not installed (.ci/run installs it)")
def test_view_path_animation_plays_in_chromium(tmp_path, capsys):
    """In the browser the page's animator holds the path's clip: one frame per
    configuration at 30 frames a second, and it plays."""
    if CHROMIUM is None:
        pytest.fail("CI must have chromium: .ci/run installs Debian's chromium")
    f, path = _connect_path(tmp_path, capsys)
    out = tmp_path / "path.html"
    assert main(["view", str(FIVE_BAR), "--path", str(f), "--html", str(out)]) == 0
    got = _read_scene(chromium, out, tmp_path, (
        "var a=viewer.animator;var n={actions:a.actions.length,duration:a.duration,"
        "playing:a.playing};"))
    assert got["actions"] > 0 and got["playing"] is True
    assert got["duration"] == pytest.approx((len(path) - 1) / 30, abs=1e-6)


def test_a_port_taken_between_check_and_bind_starts_the_server_on_the_next(monkeypatch):
    """Two processes can find the same port free at once (two viewers, parallel tests): the
    one that loses the bind starts again on the next free ZeroMQ port -- and, for a web
    port it chose itself (``any_port``), the next free web port -- instead of failing."""
    from closedchain.viz import server as srv

    taken = [socket.socket() for _ in range(2)]
    try:
        for s in taken:
            s.bind(("127.0.0.1", 0))
            s.listen()
        zmq_taken, web_taken = (s.getsockname()[1] for s in taken)
        real = srv.free_port
        calls: list[int] = []

        def racy(start: int, attempts: int = 200, host: str = srv.DEFAULT_HOST) -> int:
            calls.append(start)  # the first answer is a port someone else took meanwhile
            return zmq_taken if len(calls) == 1 else real(start, attempts, host)

        monkeypatch.setattr(srv, "free_port", racy)
        server = srv.start(web_taken, any_port=True)
        try:
            zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
            web_port = int(server.web_url.split(":")[2].split("/")[0])
            assert zmq_port != zmq_taken and web_port != web_taken
            with urllib.request.urlopen(server.web_url, timeout=10) as r:
                assert r.status == 200
        finally:
            server.stop()
    finally:
        for s in taken:
            s.close()
