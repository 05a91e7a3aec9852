"""Triangle meshes of simple equipment, as (n, 3, 3) arrays for :func:`~.stl.write_stl`.

Every shape orders its corners so that the right-hand normal faces the grains
(docs/model.md sec. 11.1): a floor faces up, a box and a drum face inwards.
"""

from __future__ import annotations

import numpy as np

__all__ = ["grid_square", "box", "disk", "drum", "cone"]


def _angles(n):
    """n + 1 angles around a circle; the last point is the first one again exactly
    (cos and sin of 2 pi are not those of 0), so the closing edge is shared."""
    return np.linspace(0.0, 2.0 * np.pi, n + 1)


def _close(points):
    points[-1] = points[0]
    return points


def grid_square(x0, x1, y0, y1, n, z=0.0, up=True):
    """A flat rectangle at height z split into n x n squares of two triangles each
    (2 n^2 triangles), facing +z (``up``) or -z."""
    xs, ys = np.linspace(x0, x1, n + 1), np.linspace(y0, y1, n + 1)
    tris = []
    for i in range(n):
        for j in range(n):
            a = (xs[i], ys[j], z)
            b = (xs[i + 1], ys[j], z)
            c = (xs[i + 1], ys[j + 1], z)
            d = (xs[i], ys[j + 1], z)
            tris += [(a, b, c), (a, c, d)]
    t = np.array(tris, dtype=float)
    return t if up else t[:, ::-1]


def box(lo, hi):
    """The six faces of an axis-aligned box, two triangles each (12), facing inwards."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    tris = []
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3
        for side, inward in ((lo[axis], 1.0), (hi[axis], -1.0)):
            def p(a, b):
                q = np.empty(3)
                q[axis], q[u], q[v] = side, a, b
                return q
            quad = [p(lo[u], lo[v]), p(hi[u], lo[v]), p(hi[u], hi[v]), p(lo[u], hi[v])]
            pair = [(quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])]
            # (u, v, axis) is right-handed: this order faces +axis
            tris += pair if inward > 0 else [t[::-1] for t in pair]
    return np.array(tris, dtype=float)


def disk(radius, n, z=0.0, centre=(0.0, 0.0)):
    """A flat disk of n triangles around its centre at height z, facing +z."""
    phi = _angles(n)
    cx, cy = centre
    rim = _close(np.stack([cx + radius * np.cos(phi), cy + radius * np.sin(phi),
                           np.full(n + 1, z)], 1))
    c = np.array([cx, cy, z])
    return np.array([(c, rim[k], rim[k + 1]) for k in range(n)], dtype=float)


def drum(radius, length, n, lifters=0, lifter_height=0.0, lifter_width=0.0):
    """A closed cylinder about the y axis (y from 0 to length), facing inwards: n
    facets of two triangles on the curved wall, n triangles on each end, and
    ``lifters`` bars of the given height and width along the wall.

    A lifter is a box sitting on the wall (its outer face at the cylinder's inscribed
    radius), faced outwards, between angles chosen evenly around the drum."""
    phi = _angles(n)
    ring = lambda y: _close(np.stack([radius * np.cos(phi), np.full(n + 1, y),
                                      radius * np.sin(phi)], 1))
    r0, r1 = ring(0.0), ring(length)
    tris = []
    for k in range(n):
        # inward: seen from the axis the corners run so that the normal points in
        tris += [(r0[k], r1[k], r1[k + 1]), (r0[k], r1[k + 1], r0[k + 1])]
    c0, c1 = np.array([0.0, 0.0, 0.0]), np.array([0.0, length, 0.0])
    for k in range(n):
        tris.append((c0, r0[k + 1], r0[k]))     # end y = 0 faces +y
        tris.append((c1, r1[k], r1[k + 1]))     # end y = length faces -y
    t = np.array(tris, dtype=float)
    # orient every triangle towards the axis (or the inside of an end), whatever the
    # construction above: the normal must point to the drum's centre
    centre = np.array([0.0, length / 2.0, 0.0])
    n_hat = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    out = np.einsum("ij,ij->i", n_hat, centre - t.mean(axis=1)) < 0
    t[out] = t[out][:, ::-1]
    parts = [t]
    inner = radius * np.cos(np.pi / n)
    for k in range(lifters):
        theta = 2.0 * np.pi * (k + 0.5) / lifters
        parts.append(_lifter(theta, inner, lifter_height, lifter_width, length))
    return np.concatenate(parts)


def _lifter(theta, inner, height, width, length):
    """A bar on the inside of a drum wall at angle theta: a box faced outwards (its
    faces point away from the bar), without its face against the wall."""
    er = np.array([np.cos(theta), 0.0, np.sin(theta)])      # radial, outward
    et = np.array([-np.sin(theta), 0.0, np.cos(theta)])     # tangential
    ey = np.array([0.0, 1.0, 0.0])
    base = (inner - 1e-9) * er
    b = box((-width / 2, 0.0, 0.0), (width / 2, length, height))
    # local (t, y, h) frame: h measured inward from the wall
    world = base + b[..., 0:1] * et + b[..., 1:2] * ey - b[..., 2:3] * er
    keep = ~np.all(np.isclose(b[..., 2], 0.0), axis=1)     # no face on the wall
    return _face_away(world[keep], base + 0.5 * length * ey - 0.5 * height * er)


def _face_away(t, centre):
    """The triangles t with their corners ordered so that each normal points away
    from ``centre`` (the inside of a convex body)."""
    t = np.array(t, dtype=float)
    n_hat = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    inward = np.einsum("ij,ij->i", n_hat, t.mean(axis=1) - centre) < 0
    t[inward] = t[inward][:, ::-1]
    return t


def cone(r_top, r_bottom, z_bottom, z_top, n):
    """The inside of a conical hopper about z (radius r_bottom at z_bottom, r_top at
    z_top), n facets of two triangles, open at both ends, facing the axis."""
    phi = _angles(n)
    lo = _close(np.stack([r_bottom * np.cos(phi), r_bottom * np.sin(phi),
                          np.full(n + 1, z_bottom)], 1))
    hi = _close(np.stack([r_top * np.cos(phi), r_top * np.sin(phi), np.full(n + 1, z_top)], 1))
    tris = []
    for k in range(n):
        tris += [(lo[k], hi[k + 1], hi[k]), (lo[k], lo[k + 1], hi[k + 1])]
    t = np.array(tris, dtype=float)
    # faced to the axis
    mid = t.mean(axis=1)
    axis_pt = np.stack([np.zeros(len(t)), np.zeros(len(t)), mid[:, 2]], 1)
    n_hat = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    out = np.einsum("ij,ij->i", n_hat, axis_pt - mid) < 0
    t[out] = t[out][:, ::-1]
    return t
