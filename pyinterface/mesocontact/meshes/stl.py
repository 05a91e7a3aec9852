"""Writing and reading STL files: the triangle meshes of ``fix wall/gran/luding ... mesh``.

A mesh here is an array of shape ``(n, 3, 3)``: ``n`` triangles, three corners
each, three coordinates per corner.  The order of the corners gives the side
grains touch (the right-hand rule: the normal ``(c1 - c0) x (c2 - c0)`` points
towards the grains, docs/model.md sec. 11.1).

Our own writer, not numpy-stl or trimesh: the format is a header, a count and
50-byte records (binary) or a few keywords per facet (ASCII), which NumPy
writes and reads in a few lines, exactly (ASCII with 17 significant digits
keeps every double; binary stores float32, as every STL does).  A dependency
with its own array type and file handling would add more than it saves.
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["write_stl", "read_stl", "facet_normals"]

_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])


def _as_mesh(triangles):
    t = np.asarray(triangles, dtype=float)
    if t.ndim != 3 or t.shape[1:] != (3, 3):
        raise ValueError(f"write_stl: triangles must have shape (n, 3, 3), got {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("write_stl: triangles have a coordinate that is not finite")
    return t


def facet_normals(triangles):
    """Unit normals ``(c1 - c0) x (c2 - c0) / |...|`` of each triangle (0 where degenerate)."""
    t = np.asarray(triangles, dtype=float)
    m = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    length = np.linalg.norm(m, axis=1, keepdims=True)
    return np.divide(m, length, out=np.zeros_like(m), where=length > 0)


def write_stl(path, triangles, binary=False, name="mesocontact"):
    """Write ``triangles`` (n, 3, 3) to ``path`` as an STL file.

    Parameters
    ----------
    path : str or os.PathLike
    triangles : array_like, shape (n, 3, 3)
        Corners in the order that makes their right-hand normal face the grains.
    binary : bool
        Binary STL (float32 coordinates) instead of ASCII (every double exact).
    name : str
        The solid's name (ASCII) or header text (binary).

    Returns
    -------
    pathlib-like path as given.
    """
    t = _as_mesh(triangles)
    normals = facet_normals(t)
    if binary:
        records = np.zeros(len(t), dtype=_RECORD)
        records["normal"] = normals
        records["corners"] = t
        header = name.encode()[:80].ljust(80, b" ")
        with open(path, "wb") as fh:
            fh.write(header)
            fh.write(np.uint32(len(t)).tobytes())
            fh.write(records.tobytes())
        return path
    lines = [f"solid {name}"]
    for n, tri in zip(normals, t):
        lines.append(f"  facet normal {float(n[0])!r} {float(n[1])!r} {float(n[2])!r}")
        lines.append("    outer loop")
        lines += [f"      vertex {float(c[0])!r} {float(c[1])!r} {float(c[2])!r}" for c in tri]
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append(f"endsolid {name}")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return path


def read_stl(path):
    """The triangles of an STL file (ASCII or binary) as an (n, 3, 3) float array.

    Binary when the file has exactly 84 + 50 n bytes for the n facets its header
    counts (the rule the LAMMPS fix uses), ASCII otherwise.
    """
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        data = fh.read()
    if size >= 84:
        n = int(np.frombuffer(data[80:84], "<u4")[0])
        if size == 84 + 50 * n:
            records = np.frombuffer(data[84:], dtype=_RECORD, count=n)
            return records["corners"].astype(float)
    words = data.decode("ascii", errors="replace").split()
    corners = [float(words[k + 1 + j]) for k, w in enumerate(words) if w == "vertex"
               for j in range(3)]
    return np.array(corners, dtype=float).reshape(-1, 3, 3)
