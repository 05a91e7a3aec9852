"""The reference engine's triangle-mesh walls (mesocontact.engines.mesh_walls) against
the rules of docs/model.md sec. 11.1 on shapes whose contacts are known, and against
``fix wall/gran/luding ... mesh`` step by step (``mesocontact crosscheck --scene mesh``).
"""

import json
import subprocess

import numpy as np
import pytest

from conftest import venv_command
from mesocontact.engines.mesh_walls import MeshGeometry
from mesocontact.meshes import box, grid_square

A = 1e-3


def test_reference_geometry_finds_one_plane_on_a_flat_grid_at_faces_edges_vertices():
    """On the 4 x 4 grid (32 triangles) a centre at height h above a face, an edge
    or a vertex where 8 triangles meet has one contact at distance h along +z."""
    g = MeshGeometry(grid_square(-4 * A, 4 * A, -4 * A, 4 * A, 4))
    for xy in ((0.3 * A, 1.2 * A), (0.0, 0.7 * A), (0.9 * A, 0.9 * A), (0.0, 0.0)):
        c = g.contacts(np.array([*xy, 0.9 * A]), A)
        assert len(c) == 1
        assert np.allclose(c[0][1], (0, 0, 1)) and abs(c[0][2] - 0.9 * A) < 1e-18


def test_reference_geometry_corner_of_a_box_is_three_contacts_and_a_convex_edge_one():
    """Inside a box, near its corner: one contact per face (concave corner).  Outside
    the same box faced outwards, beyond its edge: one contact at the edge point, its
    normal from the edge to the centre; behind a face: none."""
    inside = MeshGeometry(box((0, 0, 0), (8 * A, 8 * A, 8 * A)))
    c = inside.contacts(np.array([0.5 * A, 0.6 * A, 0.7 * A]), A)
    assert sorted(round(d / A, 12) for _, _, d in c) == [0.5, 0.6, 0.7]
    outside = MeshGeometry(box((0, 0, 0), (4 * A, 4 * A, 4 * A))[:, ::-1])
    p = np.array([-0.3 * A, 2 * A, 4.5 * A])
    c = outside.contacts(p, A)
    assert len(c) == 1
    assert np.allclose(c[0][0], (0, 2 * A, 4 * A), atol=1e-18)
    assert np.isclose(c[0][2], np.hypot(0.3, 0.5) * A, rtol=1e-14)
    assert inside.contacts(np.array([4 * A, 4 * A, -0.5 * A]), A) == []


@pytest.mark.slow
def test_crosscheck_scene_mesh_agrees_to_1e12():
    """``mesocontact crosscheck --scene mesh``: 12 grains in a turning drum of 148
    triangles (faces, concave corners, the lifters' convex edges), damping,
    adhesion, friction, rolling and twisting; at every step the mesh's force and
    torque on each grain and the fix's global vector must agree with the reference
    to 1e-12 (the issue's bound).  Measured: 7.1e-14 (force), 2.4e-14 (torque): the
    reference evaluates velocities half a step back recovered from LAMMPS's dumps
    (v - dt f / 2m), which carry round-off, and the drum's rotation matrices are
    multiplied in another order."""
    out = subprocess.run([venv_command("mesocontact"), "crosscheck", "--scene", "mesh",
                          "--steps", "1500", "--json"], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    rep = json.loads(out.stdout.strip().splitlines()[-1])
    assert rep["passed"] and rep["contact_steps"] > 200 and rep["most_contacts"] >= 2
    assert rep["max_force_rel"] <= 1e-12 and rep["max_torque_rel"] <= 1e-12
    assert rep["max_vector_rel"] <= 1e-12 and rep["contact_count_mismatch"] == 0
