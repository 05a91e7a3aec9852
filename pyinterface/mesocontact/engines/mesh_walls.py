"""Triangle-mesh walls for the reference engine (docs/model.md sec. 11.1).

The same rules as ``fix wall/gran/luding ... mesh`` (lammps_src/luding_mesh.cpp),
written again from the specification, without near-triangle lists or bins (every
triangle is tested at every step, so a list that missed one would show):

* corners closer than 1e-10 of the mesh's size are one vertex (a k-d tree here);
  triangles thinner than ``|e1 x e2| <= 1e-12 |e1| |e2|`` are left out;
* for each triangle the grain's centre faces (its signed distance to the plane,
  along the right-hand normal, is > 0) and that is within reach
  (``a_i + fa/kca``), the closest point: the foot on the plane when its
  barycentric coordinates are all >= -1e-12, else the nearest point of the
  three edges (an edge, or a corner at the segment's end);
* a closest point on an edge or corner counts only if every other triangle at
  that edge or corner that the centre faces has its closest point there too
  (a local minimum of the distance); points within 1e-8 of the reach of one
  already found are the same contact (faces first, in triangle order);
* each contact is flat (``a12 = 2 a_i``, ``mr = m_i``), its normal the face's or
  ``(x - c)/|x - c|``; it keeps the history of the grain's slot whose stored
  normal (in the mesh's frame) is closest, within 30 degrees (pairs taken
  best first); slots no contact took are freed in real steps; at most 6 slots
  (the deepest contacts);
* a moving mesh is a rigid motion from step 0: ``move linear`` shifts it by
  ``V t``, ``move rotate`` turns it about the axis through P by ``2 pi t / T``;
  its velocity at a contact point c is ``V`` or ``Omega x (c - P)``, its spin
  ``Omega`` enters rolling and twisting.

:class:`MeshWall` describes a wall, :class:`MeshWallEngine` evaluates it for a
set of grains and keeps their history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .. import law
from ..params import Params
from ._arrays import cross_rows

__all__ = ["MeshWall", "MeshGeometry", "MeshWallEngine", "MeshEvaluation"]

WELD = 1e-10
DEGENERATE = 1e-12
FACE_SLACK = 1e-12
SAME_POINT = 1e-8
MATCH_COS = math.sqrt(3.0) / 2.0
SLOTS = 6


@dataclass
class MeshWall:
    """A triangle-mesh wall: triangles (n, 3, 3), the law, and its motion.

    ``motion`` is ``"still"``, ``"linear"`` (``velocity``) or ``"rotate"``
    (``pivot``, ``axis``, ``period``, as ``move rotate PX PY PZ AX AY AZ PERIOD``).
    """

    triangles: np.ndarray
    params: Params
    motion: str = "still"
    velocity: tuple = (0.0, 0.0, 0.0)
    pivot: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    period: float = 1.0

    def __post_init__(self):
        self.triangles = np.asarray(self.triangles, dtype=float)
        if self.motion not in ("still", "linear", "rotate"):
            raise ValueError(f"MeshWall: motion must be still, linear or rotate, got "
                             f"{self.motion!r}")
        a = np.asarray(self.axis, float)
        if self.motion == "rotate" and not (np.linalg.norm(a) > 0 and self.period > 0):
            raise ValueError("MeshWall: rotate needs a non-zero axis and a period > 0")

    @property
    def omega(self) -> np.ndarray:
        """Angular velocity vector (zero unless rotating)."""
        if self.motion != "rotate":
            return np.zeros(3)
        a = np.asarray(self.axis, float)
        return (2.0 * math.pi / self.period) * a / np.linalg.norm(a)

    def pose(self, step, dt):
        """Rotation matrix R and shift s at ``step``: x_lab = R (x - P) + P + s."""
        t = float(step) * dt
        if self.motion == "linear":
            return np.eye(3), t * np.asarray(self.velocity, float)
        if self.motion == "still":
            return np.eye(3), np.zeros(3)
        u = np.asarray(self.axis, float) / np.linalg.norm(self.axis)
        th = 2.0 * math.pi / self.period * t
        c, s = math.cos(th), math.sin(th)
        ux = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
        return c * np.eye(3) + s * ux + (1.0 - c) * np.outer(u, u), np.zeros(3)

    def lammps_motion(self) -> str:
        """The words after the file name for this motion."""
        if self.motion == "linear":
            return "move linear " + " ".join(repr(float(c)) for c in self.velocity)
        if self.motion == "rotate":
            return ("move rotate " + " ".join(repr(float(c)) for c in self.pivot) + " "
                    + " ".join(repr(float(c)) for c in self.axis) + f" {float(self.period)!r}")
        return ""


class MeshGeometry:
    """Welded triangles with what the contact rule needs: normals, and which
    triangles share each edge and each corner."""

    def __init__(self, triangles):
        t = np.asarray(triangles, float).reshape(-1, 3, 3)
        pts = t.reshape(-1, 3)
        diag = float(np.linalg.norm(pts.max(0) - pts.min(0))) or 1.0
        groups = cKDTree(pts).query_ball_point(pts, WELD * diag)
        rep = np.array([min(g) for g in groups])     # the first corner of each group
        # one vertex per group (a corner's group holds the corners near it)
        _, vid = np.unique(rep, return_inverse=True)
        corner_of = {}
        for k, r in enumerate(rep):
            corner_of.setdefault(vid[k], pts[r])
        self.vertices = np.array([corner_of[v] for v in range(vid.max() + 1)])
        tv = vid.reshape(-1, 3)
        tri = self.vertices[tv]
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        m = np.cross(e1, e2)
        area2 = np.linalg.norm(m, axis=1)
        ok = (area2 > DEGENERATE * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)) \
            & (tv[:, 0] != tv[:, 1]) & (tv[:, 1] != tv[:, 2]) & (tv[:, 2] != tv[:, 0])
        self.dropped = int(np.count_nonzero(~ok))
        self.tv, self.tri = tv[ok], tri[ok]
        self.normal = m[ok] / area2[ok, None]
        self.edges, self.corners = {}, {}
        for k, (a, b, c) in enumerate(self.tv):
            for p, q in ((a, b), (b, c), (c, a)):
                self.edges.setdefault((min(p, q), max(p, q)), []).append(k)
            for v in (a, b, c):
                self.corners.setdefault(v, []).append(k)

    def closest(self, p, which=None):
        """Closest points of triangles ``which`` (default all) to the point p.

        Returns point (M, 3), dist (M,), plane (M,) the signed plane distance,
        and feature = (kind, key): kind (M,) 0 face, 1 edge, 2 corner; key (M, 2)
        the triangle, the edge's vertices (v0 < v1) or the corner's vertex.
        """
        idx = np.arange(len(self.tri)) if which is None else np.asarray(which)
        tri, nrm, tv = self.tri[idx], self.normal[idx], self.tv[idx]
        a = tri[:, 0]
        ap = p - a
        s = np.einsum("ij,ij->i", ap, nrm)
        q = p - s[:, None] * nrm
        e1, e2 = tri[:, 1] - a, tri[:, 2] - a
        g11, g12, g22 = (np.einsum("ij,ij->i", x, y) for x, y in ((e1, e1), (e1, e2), (e2, e2)))
        r1, r2 = np.einsum("ij,ij->i", e1, q - a), np.einsum("ij,ij->i", e2, q - a)
        det = g11 * g22 - g12 * g12
        u = (g22 * r1 - g12 * r2) / det
        v = (g11 * r2 - g12 * r1) / det
        face = (u >= -FACE_SLACK) & (v >= -FACE_SLACK) & (1.0 - u - v >= -FACE_SLACK)
        point, dist = q.copy(), s.copy()
        kind = np.zeros(len(idx), int)                  # 0 face, 1 edge, 2 corner
        key = np.stack([idx, np.full(len(idx), -1)], 1)  # edge (v0, v1), corner (v, -1)
        out = np.flatnonzero(~face)
        if out.size:
            # the nearest point of the three edges, all triangles at once
            pts, ds, ts = [], [], []
            for e in range(3):
                A, B = tri[out, e], tri[out, (e + 1) % 3]
                AB = B - A
                t = np.einsum("ij,ij->i", p - A, AB) / np.einsum("ij,ij->i", AB, AB)
                t = np.where(t > 0.0, np.where(t < 1.0, t, 1.0), 0.0)
                c = np.where((t == 0.0)[:, None], A,
                             np.where((t == 1.0)[:, None], B, A + t[:, None] * AB))
                pts.append(c)
                ds.append(np.linalg.norm(p - c, axis=1))
                ts.append(t)
            ds = np.array(ds)
            # the first edge of the smallest distance (ties: the earlier edge)
            best = np.zeros(out.size, int)
            for e in (1, 2):
                best = np.where(ds[e] < ds[best, np.arange(out.size)], e, best)
            j = np.arange(out.size)
            t = np.array(ts)[best, j]
            v0, v1 = tv[out, best], tv[out, (best + 1) % 3]
            point[out] = np.array(pts)[best, j]
            dist[out] = ds[best, j]
            kind[out] = np.where((t == 0.0) | (t == 1.0), 2, 1)
            key[out, 0] = np.where(t == 0.0, v0, np.where(t == 1.0, v1, np.minimum(v0, v1)))
            key[out, 1] = np.where(kind[out] == 1, np.maximum(v0, v1), -1)
        feature = (kind, key)
        return point, dist, s, feature

    def contacts(self, p, reach):
        """The contacts of a grain at p: list of (point, normal, dist), faces first."""
        point, dist, plane, feature = self.closest(p)
        tol2 = (SAME_POINT * reach) ** 2
        found = []

        def seen(c):
            return any(np.sum((f[0] - c) ** 2) <= tol2 for f in found)

        cand = np.flatnonzero((plane > 0.0) & (dist < reach))
        pending = []
        kind, key = feature
        for k in cand:
            if kind[k] == 0:
                if not seen(point[k]):
                    found.append((point[k], self.normal[k], float(dist[k])))
            else:
                pending.append(k)
        for k in pending:
            c, d = point[k], float(dist[k])
            if seen(c) or not d > 0.0:
                continue
            at = (self.edges[(int(key[k, 0]), int(key[k, 1]))] if kind[k] == 1
                  else self.corners[int(key[k, 0])])
            others = [u for u in at if u != k]
            if others:
                pu, _, su, _ = self.closest(p, others)
                if np.any((su > 0.0) & (np.sum((pu - c) ** 2, axis=1) > tol2)):
                    continue
            found.append((c, (p - c) / d, d))
        if len(found) > SLOTS:
            found = sorted(found, key=lambda f: f[2])[:SLOTS]
        return found


@dataclass
class MeshEvaluation:
    """One evaluation: forces F (N, 3) and torques T (N, 3) on the grains from the
    mesh, the force and torque the grains exert on it (about its pivot, or the
    origin), the number of touching contacts and their recoverable energy."""

    F: np.ndarray
    T: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    ncontact: int
    energy: float
    ncontacts_in_reach: int = 0


@dataclass
class MeshWallEngine:
    """A mesh wall acting on N grains, with their contact history.

    History per grain: a list of slots ``[normal (mesh frame), dmax, touched, xi,
    xi_r, xi_o]``.
    """

    wall: MeshWall
    n: int
    geometry: MeshGeometry = field(init=False)
    slots: list = field(init=False)

    def __post_init__(self):
        self.geometry = MeshGeometry(self.wall.triangles)
        self.slots = [[] for _ in range(self.n)]
        p = self.wall.params
        self._c = law.coeffs(p)
        self._range = self._c.fa / self._c.kca if self._c.adhesion != "none" else 0.0
        self._tang = law.tangential_coeffs(p) if p.kt is not None else None
        self._roll = law.rolling_coeffs(p) if p.kr is not None else None
        self._twist = law.twisting_coeffs(p) if p.ko is not None else None

    @staticmethod
    def _new_slot():
        return [None, 0.0, 0, np.zeros(3), np.zeros(3), 0.0]

    def _match(self, i, contacts, update):
        """The slot of each contact (existing, new, or a scratch one)."""
        slots = self.slots[i]
        taken, of = set(), [None] * len(contacts)
        while True:
            best, bc, bs = MATCH_COS, None, None
            for ic, c in enumerate(contacts):
                if of[ic] is not None:
                    continue
                for s, slot in enumerate(slots):
                    if s in taken:
                        continue
                    d = float(np.dot(c[1], slot[0]))
                    if d > best:
                        best, bc, bs = d, ic, s
            if bc is None:
                break
            of[bc] = slots[bs]
            taken.add(bs)
        if update:
            kept = [s for k, s in enumerate(slots) if k in taken]
            for ic in range(len(contacts)):
                if of[ic] is None and len(kept) < SLOTS:
                    of[ic] = self._new_slot()
                    kept.append(of[ic])
            self.slots[i] = kept
        return [s if s is not None else self._new_slot() for s in of]

    def evaluate(self, x, v, omega, radius, dt, step, update=True):
        """Wall forces and torques on grains at x (lab frame) with velocities v and
        spins omega (the state a LAMMPS force evaluation of ``step`` sees)."""
        w = self.wall
        R, shift = w.pose(step, dt)
        P = np.asarray(w.pivot, float)
        Om = w.omega
        pivot = P if w.motion == "rotate" else np.zeros(3)
        F, T = np.zeros((self.n, 3)), np.zeros((self.n, 3))
        rows = []        # (grain, point_lab, n_lab, dist, slot)
        for i in range(self.n):
            p = R.T @ (x[i] - P - shift) + P if w.motion != "still" else x[i]
            contacts = self.geometry.contacts(p, radius[i] + self._range)
            if not contacts and not self.slots[i]:
                continue
            slots = self._match(i, contacts, update)
            for (c, nrm, d), slot in zip(contacts, slots):
                rows.append((i, R @ (c - P) + P + shift, R @ nrm, d, slot, nrm))
        force, torque = np.zeros(3), np.zeros(3)
        if not rows:
            return MeshEvaluation(F, T, force, torque, 0, 0.0)
        g = np.array([r[0] for r in rows])
        cp = np.array([r[1] for r in rows])
        nl = np.array([r[2] for r in rows])
        d = np.array([r[3] for r in rows])
        a = radius[g]
        delta = a - d
        if w.motion == "linear":
            vw = np.broadcast_to(np.asarray(w.velocity, float), cp.shape)
        elif w.motion == "rotate":
            vw = cross_rows(np.broadcast_to(Om, cp.shape), cp - P)
        else:
            vw = np.zeros_like(cp)
        vr = v[g] - vw
        vn = -np.einsum("ij,ij->i", vr, nl)
        dmax = np.array([r[4][1] for r in rows])
        touched = np.array([r[4][2] for r in rows])
        res = law.contact_force(self._c, delta, vn, dmax,
                                touched if self._c.adhesion == "jumpin" else None, 2.0 * a,
                                update, want_load=self._tang is not None, want_branch=False)
        fc = res.force[:, None] * nl
        tc = np.zeros_like(fc)
        energy = res.energy.copy()
        contact = delta > 0.0
        xi = np.array([r[4][3] for r in rows])
        xr = np.array([r[4][4] for r in rows])
        xo = np.array([r[4][5] for r in rows])
        if self._tang is not None and np.any(contact):
            c = np.flatnonzero(contact)
            wi = omega[g[c]]
            vt = vr[c] + vn[c, None] * nl[c] + cross_rows(nl[c], a[c, None] * wi)
            tr = law.tangential_force(self._tang, nl[c], vt, xi[c], res.load[c], dt, update)
            fc[c] += tr.force
            tc[c] -= a[c, None] * cross_rows(nl[c], tr.force)
            energy[c] += tr.energy
            new_xi = np.zeros_like(xi)
            new_xi[c] = tr.xi
            new_xr, new_xo = np.zeros_like(xr), np.zeros_like(xo)
            if self._roll is not None or self._twist is not None:
                rt = law.resistance_torques(self._roll, self._twist, nl[c], wi - Om, a[c],
                                            xr[c] if self._roll is not None else None,
                                            xo[c] if self._twist is not None else None,
                                            res.load[c], dt, update)
                tc[c] += rt.torque
                energy[c] += rt.energy
                if rt.rolling is not None:
                    new_xr[c] = rt.rolling.xi
                if rt.twisting is not None:
                    new_xo[c] = rt.twisting.xi
        else:
            new_xi, new_xr, new_xo = np.zeros_like(xi), np.zeros_like(xr), np.zeros_like(xo)
        for k, (i, _, _, _, slot, nm) in enumerate(rows):
            F[i] += fc[k]
            T[i] += tc[k]
            if update:
                slot[0] = nm
                slot[1] = float(res.dmax[k])
                slot[2] = int(res.touched[k]) if self._c.adhesion == "jumpin" else 0
                slot[3], slot[4], slot[5] = new_xi[k], new_xr[k], float(new_xo[k])
        force = -fc.sum(axis=0)
        torque = -(cross_rows(x[g] - pivot, fc) + tc).sum(axis=0)
        return MeshEvaluation(F, T, force, torque, int(np.count_nonzero(contact)),
                              float(np.sum(energy)), len(rows))
