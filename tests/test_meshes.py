"""mesocontact.meshes: STL files written from Python read back exactly (ASCII) or to
float32 (binary), and the shapes face the side the scenes need (docs/model.md sec.
11.1: the right-hand normal of the corners points to the grains)."""

import numpy as np
import pytest

from mesocontact.meshes import box, cone, disk, drum, facet_normals, grid_square, read_stl, \
    write_stl


def test_stl_round_trip_ascii_exact_binary_float32(tmp_path):
    rng = np.random.default_rng(2)
    t = rng.normal(size=(7, 3, 3)) * 1e-3
    write_stl(tmp_path / "a.stl", t)
    write_stl(tmp_path / "b.stl", t, binary=True)
    assert np.array_equal(read_stl(tmp_path / "a.stl"), t)
    assert np.array_equal(read_stl(tmp_path / "b.stl"), t.astype(np.float32).astype(float))
    assert (tmp_path / "b.stl").stat().st_size == 84 + 50 * 7


def test_stl_writer_refuses_bad_triangles(tmp_path):
    with pytest.raises(ValueError, match="shape"):
        write_stl(tmp_path / "x.stl", np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        write_stl(tmp_path / "x.stl", np.full((1, 3, 3), np.nan))


def _faces_away(t, point):
    """Every normal points away from ``point``."""
    return np.all(np.einsum("ij,ij->i", facet_normals(t), t.mean(axis=1) - point) > 0)


def test_shapes_face_the_grains():
    """A floor and a disk face up; a box and a drum face their inside (towards their
    centre); a drum's lifters face away from themselves; a cone faces its axis."""
    assert np.allclose(facet_normals(grid_square(0, 1, 0, 1, 3)), (0, 0, 1))
    assert np.allclose(facet_normals(disk(1.0, 12)), (0, 0, 1))
    b = box((0, 0, 0), (1, 2, 3))
    assert _faces_away(b[:, ::-1], np.array([0.5, 1.0, 1.5]))
    shell = drum(1.0, 0.5, 24)
    assert _faces_away(shell[:, ::-1], np.array([0.0, 0.25, 0.0]))
    with_lifters = drum(1.0, 0.5, 24, lifters=2, lifter_height=0.2, lifter_width=0.1)
    bars = with_lifters[len(shell):].reshape(2, -1, 3, 3)
    for k, bar in enumerate(bars):
        theta = 2 * np.pi * (k + 0.5) / 2
        inner = np.cos(np.pi / 24) - 0.1
        centre = np.array([inner * np.cos(theta), 0.25, inner * np.sin(theta)])
        assert _faces_away(bar, centre)
    c = cone(2.0, 0.5, 0.0, 1.0, 16)
    mid = c.mean(axis=1)
    to_axis = -np.stack([mid[:, 0], mid[:, 1], np.zeros(len(c))], 1)
    assert np.all(np.einsum("ij,ij->i", facet_normals(c), to_axis) > 0)
