"""MJCF (MuJoCo): compiled with the ``mujoco`` package, written out as an equivalent URDF.

MuJoCo's own compiler resolves what an MJCF file leaves implicit — ``<default>`` classes,
``childclass``, ``<include>``, ``autolimits``, angle units, ``euler``/``axisangle``/
``zaxis`` orientations — so the URDF is written from the *compiled* ``MjModel``
(``body_pos``/``body_quat``, ``jnt_pos``/``jnt_axis``/``jnt_range``), never from the XML
(Pinocchio's own MJCF parser ignores a joint position set through a default class).

What becomes what:

* each body is a link of its name (``world`` is the root link); its joints, in order, a
  chain through intermediate links ``<body>__<joint>``: a hinge is a ``revolute`` joint
  (``continuous`` when unlimited), a slide a ``prismatic`` one, both through the joint's
  anchor ``jnt_pos``; a ball three revolutes about the body's x, y, z (``<joint>_x``,
  ``_y``, ``_z``) through its anchor; a free joint on a body of the world's is ``base =
  "free"``. Joint values are MuJoCo's ``qpos − qpos0`` (``qpos0`` is the joint's ``ref``,
  0 unless set), as MuJoCo's kinematics and joint equalities count them;
* sites are fixed links of their name (usable as loop or end-effector frames); box,
  sphere, cylinder and capsule geoms are visuals (meshes are not drawn);
* ``<equality>``: ``connect`` is a ``point`` loop between the two anchors (body1's
  ``anchor`` and the point of body2 that coincides with it at ``qpos0``, which the compiler
  stores in ``eq_data``; or two sites), ``weld`` a ``weld`` loop between body1's frame at
  ``relpose`` and body2's at its anchor (or two sites' frames), ``joint`` a URDF
  ``<mimic>`` when the polynomial is linear (a constant when ``joint2`` is omitted: a
  locked joint); tendon and flex equalities are reported, not converted; inactive ones
  (``active="false"``) are skipped;
* actuators on joints give ``[actuation]``; a fixed tendon whose joints all follow one
  joint (through joint equalities) drives that joint; other transmissions are reported;
* ``[nominal]`` is ``qpos0`` (every value 0), or the first keyframe when there is one.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import SpecError
from . import Description, Reader, register, write_generated


def quoteattr(value: str) -> str:
    """``value`` as an XML attribute value with its quotes, as ``xml.sax.saxutils.quoteattr``
    makes it (``&``, ``<``, ``>`` and whitespace escaped; single quotes where the value holds
    a double one and no single one), without importing ``xml.sax``, which pulls in
    ``urllib.request``: ≈ 35 ms of every command's start-up."""
    for raw, ent in (("&", "&amp;"), ("<", "&lt;"), (">", "&gt;"), ("\n", "&#10;"),
                     ("\r", "&#13;"), ("\t", "&#9;")):
        value = value.replace(raw, ent)
    if '"' not in value:
        return f'"{value}"'
    if "'" not in value:
        return f"'{value}'"
    return '"' + value.replace('"', "&quot;") + '"'


#: Where a prismatic joint is unlimited: closedchain reads |limit| > 1e10 as no limit.
_UNLIMITED = 1e12
_EPS = 1e-12


def _num(x: float) -> str:
    """Shortest exact text of a float (``repr``), ``0`` for a signed zero."""
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def _vec(v: Any) -> str:
    return " ".join(_num(x) for x in v)


def _quat_mat(q: Any) -> np.ndarray:
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _rpy(q: Any) -> np.ndarray:
    """URDF roll-pitch-yaw of a MuJoCo quaternion ``(w, x, y, z)``."""
    import pinocchio as pin

    return np.asarray(pin.rpy.matrixToRpy(_quat_mat(q)), float)


def _origin(xyz: Any, quat: Any = (1.0, 0.0, 0.0, 0.0)) -> str:
    return f'<origin xyz="{_vec(xyz)}" rpy="{_vec(_rpy(quat))}"/>'


def _quat_xyz_angles(q: Any) -> list[float]:
    """Angles (a, b, c) with R(q) = Rx(a)·Ry(b)·Rz(c): a ball joint's three revolutes."""
    R = _quat_mat(q)
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    return [a, b, c]


def _one_line(msg: str) -> str:
    lines = [ln.strip() for ln in msg.strip().splitlines() if ln.strip()]
    if lines and lines[0].startswith("Error: "):
        lines[0] = lines[0][len("Error: "):]
    return "; ".join(lines)


class _Writer:
    """The URDF of one compiled ``MjModel``, and what the reader says about it."""

    def __init__(self, m: Any, path: Path) -> None:
        import mujoco

        self.mj = mujoco
        self.m = m
        self.path = path
        self.f = str(path)
        self.inferred: list[str] = []
        self.unresolved: list[str] = []
        self.used: set[str] = {"world"}
        self.links: list[str] = ['  <link name="world"/>']
        self.joints: list[str] = []
        #: MuJoCo joint id -> URDF joint names (one, or three for a ball; none for free).
        self.jnames: dict[int, list[str]] = {}
        self.body_link: dict[int, str] = {0: "world"}
        self.ground: set[int] = {0}  # bodies that are the ground (world, or dropped static)
        self.base = "fixed"
        self.mimic: dict[str, tuple[str, float, float]] = {}
        self.locked: dict[str, float] = {}

    # ------------------------------------------------------------------ names
    def _name(self, kind: Any, i: int) -> str:
        return str(self.mj.mj_id2name(self.m, kind, i) or "")

    def _unique(self, name: str) -> str:
        out, k = name, 1
        while out in self.used:
            out, k = f"{name}_{k}", k + 1
        self.used.add(out)
        return out

    def body_name(self, b: int) -> str:
        return self._name(self.mj.mjtObj.mjOBJ_BODY, b) or f"body{b}"

    # ------------------------------------------------------------------ tree
    def tree(self) -> None:
        m, mj = self.m, self.mj
        free_bodies = [b for b in range(1, m.nbody) for j in self._body_joints(b)
                       if int(m.jnt_type[j]) == mj.mjtJoint.mjJNT_FREE]
        for b in free_bodies:
            if m.body_parentid[b] != 0:
                raise SpecError(self.f, f"body {self.body_name(b)!r}",
                                "a free joint on a body that is not a child of the world: "
                                "closedchain's base = \"free\" floats the root only")
        root: int | None = None
        if free_bodies:
            if len(free_bodies) > 1:
                raise SpecError(self.f, f"body {self.body_name(free_bodies[1])!r}",
                                "a second free body: closedchain builds one tree with one "
                                f"floating root ({self.body_name(free_bodies[0])!r})")
            root = free_bodies[0]
            for b in range(1, m.nbody):
                if m.body_parentid[b] == 0 and b != root:
                    if self._subtree_has_joints(b):
                        raise SpecError(self.f, f"body {self.body_name(b)!r}",
                                        "jointed body on the world beside the free body "
                                        f"{self.body_name(root)!r}: not one floating tree")
            self.base = "free"
            self.links = []
            self.used = set()
            self.inferred.append(f"free joint on {self.body_name(root)!r}: base = \"free\" "
                                 "(its pose is the free-flyer's)")
        for b in range(1, m.nbody):
            parent = int(m.body_parentid[b])
            name = self._unique(self.body_name(b))
            if not self._name(mj.mjtObj.mjOBJ_BODY, b):
                self.unresolved.append(f"body {b} has no name: link {name!r}")
            if root is not None and parent == 0 and b != root:
                self.ground.add(b)  # static scenery beside a floating robot: dropped
                self.unresolved.append(f"body {name!r} (static, on the world) is not part of "
                                       "the floating tree: dropped")
                continue
            if parent in self.ground and parent != 0:
                self.ground.add(b)
                continue
            self.body_link[b] = name
            self._inertial_and_visuals(b, name)
            if b == root:
                self.jnames[int(self._body_joints(b)[0])] = []
                continue
            self._body_joints_chain(b, name, self.body_link[parent])
        for s in range(m.nsite):
            sname = self._name(mj.mjtObj.mjOBJ_SITE, s)
            b = int(m.site_bodyid[s])
            if not sname or b not in self.body_link or sname in self.used:
                continue
            self.used.add(sname)
            self.links.append(f'  <link name="{sname}"/>')
            self._joint(f"{sname}_site", "fixed", self.body_link[b], sname,
                        _origin(m.site_pos[s], m.site_quat[s]))

    def _body_joints(self, b: int) -> list[int]:
        a, n = int(self.m.body_jntadr[b]), int(self.m.body_jntnum[b])
        return list(range(a, a + n)) if a >= 0 else []

    def _subtree_has_joints(self, b: int) -> bool:
        m = self.m
        return any(m.body_jntnum[c] > 0 for c in range(1, m.nbody)
                   if m.body_rootid[c] == m.body_rootid[b])

    def _joint(self, name: str, kind: str, parent: str, child: str, origin: str,
               extra: str = "") -> None:
        self.joints.append(f'  <joint name={quoteattr(name)} type="{kind}">\n'
                           f'    <parent link={quoteattr(parent)}/>\n'
                           f'    <child link={quoteattr(child)}/>\n    {origin}{extra}\n'
                           '  </joint>')

    def _body_joints_chain(self, b: int, name: str, parent_link: str) -> None:
        """The body's joints as a chain parent → ... → body: each joint acts about its
        anchor ``jnt_pos`` in the body frame, after the joints before it (MuJoCo's order)."""
        m, mj = self.m, self.mj
        joints = self._body_joints(b)
        pos, quat = m.body_pos[b], m.body_quat[b]
        if not joints:
            self._joint(self._unique(f"{name}_fixed"), "fixed", parent_link, name,
                        _origin(pos, quat))
            return
        prev_link, prev_anchor = parent_link, None
        steps: list[tuple[str, Any, list[float]]] = []  # (joint name, anchor, axis)
        for k, j in enumerate(joints):
            jn = self._name(mj.mjtObj.mjOBJ_JOINT, j)
            t = int(m.jnt_type[j])
            if not jn:
                jn = f"{name}_joint{k}"
                self.unresolved.append(f"joint {k} of body {name!r} has no name: {jn!r}")
            if t == mj.mjtJoint.mjJNT_BALL:
                names = [self._unique(f"{jn}_{a}") for a in "xyz"]
                self.jnames[j] = names
                self.inferred.append(f"ball joint {jn!r}: three revolutes {', '.join(names)} "
                                     "about the body's x, y, z through its anchor"
                                     + (" (its cone limit is not converted)"
                                        if m.jnt_limited[j] else ""))
                for n_, ax in zip(names, np.eye(3), strict=True):
                    steps.append((n_, m.jnt_pos[j], list(ax)))
            elif t == mj.mjtJoint.mjJNT_FREE:
                raise SpecError(self.f, f"joint {jn!r}", "a free joint on a body that has other "
                                                        "joints")
            else:
                jn = self._unique(jn)
                self.jnames[j] = [jn]
                steps.append((jn, m.jnt_pos[j], list(m.jnt_axis[j])))
        for i, (jn, anchor, axis) in enumerate(steps):
            child = name if i == len(steps) - 1 and np.allclose(anchor, 0.0, 0.0, 0.0) \
                else self._unique(f"{name}__{jn}")
            if child != name:
                self.links.append(f"  <link name={quoteattr(child)}/>")
            if prev_anchor is None:  # body pose in the parent, then to the anchor
                R = _quat_mat(quat)
                origin = _origin(np.asarray(pos) + R @ np.asarray(anchor), quat)
            else:
                origin = _origin(np.asarray(anchor) - np.asarray(prev_anchor))
            j = next(jj for jj, ns in self.jnames.items() if jn in ns)
            self._joint(jn, *self._kind_and_limit(j, jn, axis, parent_link=prev_link,
                                                  child=child, origin=origin))
            prev_link, prev_anchor = child, anchor
        if prev_link != name:
            self._joint(self._unique(f"{name}_fixed"), "fixed", prev_link, name,
                        _origin(-np.asarray(prev_anchor)))

    def _kind_and_limit(self, j: int, jn: str, axis: list[float], *, parent_link: str,
                        child: str, origin: str) -> tuple[str, str, str, str, str]:
        m, mj = self.m, self.mj
        t = int(m.jnt_type[j])
        ax = f'\n    <axis xyz="{_vec(axis)}"/>'
        if t == mj.mjtJoint.mjJNT_SLIDE:
            kind = "prismatic"
        elif t == mj.mjtJoint.mjJNT_HINGE and m.jnt_limited[j]:
            kind = "revolute"
        else:
            kind = "continuous"
        lim = ""
        if kind != "continuous":
            if m.jnt_limited[j]:
                q0 = float(m.qpos0[m.jnt_qposadr[j]])
                lo, hi = float(m.jnt_range[j][0]) - q0, float(m.jnt_range[j][1]) - q0
            else:
                lo, hi = -_UNLIMITED, _UNLIMITED
            lim = (f'\n    <limit lower="{_num(lo)}" upper="{_num(hi)}" effort="0" '
                   'velocity="0"/>')
        mim = ""
        if jn in self.mimic:
            lead, mult, off = self.mimic[jn]
            mim = (f'\n    <mimic joint={quoteattr(lead)} multiplier="{_num(mult)}" '
                   f'offset="{_num(off)}"/>')
        return kind, parent_link, child, origin, ax + lim + mim

    def _inertial_and_visuals(self, b: int, name: str) -> None:
        m, mj = self.m, self.mj
        parts = []
        mass = float(m.body_mass[b])
        if mass > 0:
            Ixx, Iyy, Izz = (float(x) for x in m.body_inertia[b])
            parts.append(f"    <inertial>\n      {_origin(m.body_ipos[b], m.body_iquat[b])}\n"
                         f'      <mass value="{_num(mass)}"/>\n'
                         f'      <inertia ixx="{_num(Ixx)}" ixy="0" ixz="0" iyy="{_num(Iyy)}" '
                         f'iyz="0" izz="{_num(Izz)}"/>\n    </inertial>')
        G = mj.mjtGeom
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != b:
                continue
            t, s = int(m.geom_type[g]), m.geom_size[g]
            if t == G.mjGEOM_BOX:
                shape = f'<box size="{_vec(2 * np.asarray(s))}"/>'
            elif t == G.mjGEOM_SPHERE:
                shape = f'<sphere radius="{_num(s[0])}"/>'
            elif t in (G.mjGEOM_CYLINDER, G.mjGEOM_CAPSULE):
                shape = f'<cylinder radius="{_num(s[0])}" length="{_num(2 * s[1])}"/>'
            else:
                continue
            parts.append(f"    <visual>\n      {_origin(m.geom_pos[g], m.geom_quat[g])}\n"
                         f"      <geometry>{shape}</geometry>\n    </visual>")
        body = "\n".join(parts)
        self.links.append(f"  <link name={quoteattr(name)}>\n{body}\n  </link>" if parts
                          else f"  <link name={quoteattr(name)}/>")

    # ------------------------------------------------------------------ equalities
    def joint_name(self, j: int) -> str:
        return self._name(self.mj.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"

    def mimics(self) -> None:
        """Joint equalities, before the tree is written (they become ``<mimic>`` tags)."""
        m, mj = self.m, self.mj
        for e in range(m.neq):
            if int(m.eq_type[e]) != mj.mjtEq.mjEQ_JOINT or not m.eq_active0[e]:
                continue
            j1, j2 = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            where = self._eq_where(e)
            poly = [float(x) for x in m.eq_data[e][:5]]
            hinge_or_slide = (mj.mjtJoint.mjJNT_HINGE, mj.mjtJoint.mjJNT_SLIDE)
            if int(m.jnt_type[j1]) not in hinge_or_slide or (
                    j2 >= 0 and int(m.jnt_type[j2]) not in hinge_or_slide):
                self.unresolved.append(f"{where}: only hinge and slide joints can be coupled; "
                                       "not converted")
                continue
            n1 = self.joint_name(j1)
            if j2 < 0:
                self.locked[n1] = poly[0]
                self.inferred.append(f"{where}: {n1} held at {poly[0]:g} -> locked")
                continue
            n2 = self.joint_name(j2)
            if any(abs(c) > 0 for c in poly[2:]):
                self.unresolved.append(f"{where}: {n1} = polynomial of {n2} of degree > 1; "
                                       "a URDF mimic is linear: not converted")
                continue
            if n1 in self.mimic:
                self.unresolved.append(f"{where}: {n1} already follows "
                                       f"{self.mimic[n1][0]}: not converted")
                continue
            self.mimic[n1] = (n2, poly[1], poly[0])
            self.inferred.append(f"{where}: {n1} = {poly[0]:g} + {poly[1]:g}·{n2} -> URDF mimic")
        for n1, (n2, _, _) in list(self.mimic.items()):
            if n2 in self.mimic:
                raise SpecError(self.f, f"equality joint1={n2!r}",
                                f"{n2!r} follows {self.mimic[n2][0]!r} and is followed by "
                                f"{n1!r}: a chain of joint equalities is not supported")

    def _eq_where(self, e: int) -> str:
        kind = {0: "connect", 1: "weld", 2: "joint", 3: "tendon"}.get(int(self.m.eq_type[e]),
                                                                   "flex")
        name = self._name(self.mj.mjtObj.mjOBJ_EQUALITY, e)
        return f"equality {kind} {name!r}" if name else f"equality {kind} #{e}"

    def loops(self, d: Any) -> list[dict[str, Any]]:
        m, mj = self.m, self.mj
        out: list[dict[str, Any]] = []
        for e in range(m.neq):
            t = int(m.eq_type[e])
            where = self._eq_where(e)
            if not m.eq_active0[e]:
                self.unresolved.append(f"{where}: inactive (active=\"false\"): skipped")
                continue
            if t == mj.mjtEq.mjEQ_JOINT:
                continue
            if t not in (mj.mjtEq.mjEQ_CONNECT, mj.mjtEq.mjEQ_WELD):
                self.unresolved.append(f"{where}: not converted (closedchain's loops join "
                                       "frames; a tendon or flex equality is no such loop)")
                continue
            data = m.eq_data[e]
            o1, o2 = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            weld = t == mj.mjtEq.mjEQ_WELD
            if int(m.eq_objtype[e]) == mj.mjtObj.mjOBJ_SITE:
                sides = [(int(m.site_bodyid[s]), m.site_pos[s], m.site_quat[s] if weld else None)
                         for s in (o1, o2)]
            elif weld:  # body1 at relpose (data[3:6], data[6:10]); body2 at its anchor
                sides = [(o1, data[3:6], data[6:10]), (o2, data[0:3], (1.0, 0.0, 0.0, 0.0))]
            else:       # body1's anchor and the point of body2 on it at qpos0 (compiled)
                sides = [(o1, data[0:3], None), (o2, data[3:6], None)]
            if sides[0][0] in self.ground:
                sides.reverse()
            if sides[0][0] in self.ground:
                self.unresolved.append(f"{where}: both sides are the ground: skipped")
                continue
            frames: list[Any] = []
            loop: dict[str, Any] = {"name": self._unique_loop(out, e), "type":
                                    "weld" if weld else "point"}
            for b, xyz, quat in sides:
                if b in self.ground:
                    pos = d.xpos[b] + d.xmat[b].reshape(3, 3) @ np.asarray(xyz)
                    at = [float(x) for x in pos]
                    if weld:
                        q = np.empty(4)
                        self.mj.mju_mulQuat(q, d.xquat[b], np.asarray(quat, float))
                        at += [float(x) for x in _rpy(q)]
                    frames.append("world")
                    loop["at"] = at
                    continue
                fr: dict[str, Any] = {"frame": self.body_link[b],
                                      "xyz": [float(x) for x in xyz]}
                if quat is not None and not np.allclose(quat, (1, 0, 0, 0), 0, _EPS):
                    fr["rpy"] = [float(x) for x in _rpy(quat)]
                frames.append(fr if (any(fr["xyz"]) or "rpy" in fr) else fr["frame"])
            loop["frames"] = frames
            out.append(loop)
            self.inferred.append(f"{where}: {loop['type']} loop {loop['name']}")
        return out

    def _unique_loop(self, out: list[dict[str, Any]], e: int) -> str:
        name = self._name(self.mj.mjtObj.mjOBJ_EQUALITY, e) or f"eq{e}"
        return name if all(lp["name"] != name for lp in out) else f"{name}_{e}"

    # ------------------------------------------------------------------ actuators
    def actuation(self) -> list[str] | None:
        m, mj = self.m, self.mj
        T = mj.mjtTrn
        acts: list[str] = []
        for a in range(m.nu):
            an = self._name(mj.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
            trn, obj = int(m.actuator_trntype[a]), int(m.actuator_trnid[a][0])
            joint: str | None = None
            if trn in (T.mjTRN_JOINT, T.mjTRN_JOINTINPARENT):
                if len(self.jnames.get(obj, [])) != 1:
                    self.unresolved.append(f"actuator {an}: drives the ball or free joint "
                                           f"{self.joint_name(obj)!r}: not converted")
                    continue
                joint = self.jnames[obj][0]
            elif trn == T.mjTRN_TENDON:
                joint = self._tendon_joint(an, obj)
                if joint is None:
                    continue
            else:
                kind = {T.mjTRN_SLIDERCRANK: "a slider-crank", T.mjTRN_SITE: "a site",
                        T.mjTRN_BODY: "a body"}.get(trn, "another transmission")
                self.unresolved.append(f"actuator {an}: acts through {kind}, not a joint: set "
                                       "[actuation] by hand")
                continue
            if joint in self.mimic:
                lead = self.mimic[joint][0]
                self.inferred.append(f"actuator {an}: {joint} follows {lead}: {lead} actuated")
                joint = lead
            if joint in self.locked:
                self.unresolved.append(f"actuator {an}: its joint {joint} is locked: ignored")
            elif joint not in acts:
                acts.append(joint)
        return acts if acts else None

    def _tendon_joint(self, an: str, ten: int) -> str | None:
        """The one joint a fixed tendon's length follows (all its joints coupled to one by
        joint equalities), else ``None`` (reported)."""
        m, mj = self.m, self.mj
        tn = self._name(mj.mjtObj.mjOBJ_TENDON, ten) or f"#{ten}"
        adr, num = int(m.tendon_adr[ten]), int(m.tendon_num[ten])
        if any(int(m.wrap_type[w]) != mj.mjtWrap.mjWRAP_JOINT for w in range(adr, adr + num)):
            self.unresolved.append(f"actuator {an}: drives the spatial tendon {tn}: set "
                                   "[actuation] by hand")
            return None
        names = [self.jnames.get(int(m.wrap_objid[w]), [""]) for w in range(adr, adr + num)]
        leaders = {self.mimic.get(n[0], (n[0],))[0] for n in names if len(n) == 1}
        joints = [self.joint_name(int(m.wrap_objid[w])) for w in range(adr, adr + num)]
        if len(leaders) != 1 or any(len(n) != 1 for n in names):
            self.unresolved.append(f"actuator {an}: drives the fixed tendon {tn} of "
                                   f"{', '.join(joints)}, not one joint: set [actuation] by "
                                   "hand")
            return None
        lead = leaders.pop()
        self.inferred.append(f"actuator {an}: drives the fixed tendon {tn} of "
                             f"{', '.join(joints)}, which joint equalities tie to {lead}: "
                             f"{lead} actuated")
        return lead

    # ------------------------------------------------------------------ nominal
    def nominal(self) -> dict[str, Any]:
        m, mj = self.m, self.mj
        if m.nkey > 0:
            qpos = m.key_qpos[0]
            kn = self._name(mj.mjtObj.mjOBJ_KEY, 0) or "#0"
            self.inferred.append(f"nominal: keyframe {kn} (of {m.nkey})")
        else:
            qpos = m.qpos0
            self.inferred.append("nominal: the reference pose qpos0 (every joint 0)")
        nom: dict[str, Any] = {}
        for j, names in self.jnames.items():
            a = int(m.jnt_qposadr[j])
            if len(names) == 3:
                for n, v in zip(names, _quat_xyz_angles(qpos[a:a + 4]), strict=True):
                    nom[n] = v
            elif len(names) == 1 and names[0] not in self.mimic \
                    and names[0] not in self.locked:
                nom[names[0]] = float(qpos[a] - m.qpos0[a])
        return nom

    def urdf(self, name: str) -> str:
        return (f'<?xml version="1.0"?>\n<!-- Generated by closedchain from {self.path.name} '
                f'(MJCF, compiled by MuJoCo {self.mj.__version__}); joint values are '
                f'qpos - qpos0 -->\n<robot name={quoteattr(name)}>\n'
                + "\n".join(self.links + self.joints) + "\n</robot>\n")


class MjcfReader(Reader):
    """An MJCF file (root element ``<mujoco>``), compiled by MuJoCo."""

    name = "mjcf"

    def accepts(self, path: Path, root_tag: str | None) -> bool:
        return root_tag == "mujoco"

    def read(self, path: Path) -> Description:
        try:
            import mujoco
        except ModuleNotFoundError:  # pragma: no cover - a dependency
            raise SpecError(str(path), None, "reading MJCF needs the mujoco package "
                                             "(pip install mujoco)") from None
        try:
            m = mujoco.MjModel.from_xml_path(str(path))
        except ValueError as exc:
            raise SpecError(str(path), None,
                            f"MuJoCo cannot compile it: {_one_line(str(exc))}") from None
        w = _Writer(m, path)
        w.mimics()
        w.tree()
        d = mujoco.MjData(m)
        d.qpos[:] = m.qpos0
        mujoco.mj_kinematics(m, d)
        tables: dict[str, Any] = {}
        loops = w.loops(d)
        if loops:
            tables["loops"] = loops
        else:
            w.unresolved.append("no connect or weld equality: no loops are known; add "
                                "[[loops]] to the spec")
        acts = w.actuation()
        if acts:
            tables["actuation"] = {"joints": acts}
        else:
            w.unresolved.append("no actuator on a joint: actuation not set")
        if w.locked:
            tables["locked"] = dict(w.locked)
        tables["nominal"] = w.nominal()
        if w.base == "free":
            tables["base"] = "free"
        w.unresolved.append("MJCF names no end effector: add [end_effector] to the spec")
        skipped = sum(1 for g in range(m.ngeom) if m.geom_bodyid[g] in w.body_link and int(
            m.geom_type[g]) in (mujoco.mjtGeom.mjGEOM_MESH, mujoco.mjtGeom.mjGEOM_ELLIPSOID))
        if skipped:
            w.inferred.append(f"{skipped} mesh/ellipsoid geoms not drawn (kinematics need none)")
        if any(abs(x) > 0 for x in m.qpos0[[int(m.jnt_qposadr[j]) for j, n in w.jnames.items()
                                             if len(n) == 1]]):
            w.inferred.append("joints with a ref: their values are MuJoCo's qpos - ref")
        out = write_generated(path, w.urdf(path.stem))
        return Description(path, "mjcf", out, (path.parent,), tables,
                           (f"compiled by MuJoCo {mujoco.__version__}; URDF {out}",
                            *w.inferred), tuple(w.unresolved))


register(MjcfReader())
