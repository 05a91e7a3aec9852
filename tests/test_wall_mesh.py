"""fix wall/gran/luding ... mesh FILE: a triangle mesh is the surface LAMMPS's own
primitive walls describe, where they describe the same one (docs/model.md sec. 11.1).

* a flat square of 4 x 4 squares (32 triangles) is ``zplane 0 NULL``: impacts on a
  face, an edge and a vertex, and grains sliding with friction and rolling
  resistance across many edges (the history kept from triangle to triangle);
* a closed box of 12 triangles faced inwards is three plane-pair fixes: bouncing
  frictional grains in its corners (one contact per face of a concave corner);
* a box faced outwards is ``region block ... side out``: a grain on its convex
  edge or vertex feels one contact there, as LAMMPS's region finds it;
* a grain behind a face feels nothing.

The reference grain and law of docs/model.md sec. 9.7 (a = 1.1 mm).
"""

import numpy as np
import pytest

from lammps_helpers import A, LAW, M, grain, header, read_dump_frames, run_in_process
from mesocontact.meshes import box, grid_square, write_stl

FRICTION = f"{LAW} damping 5e-3 tangential 28 0.5 0.01"
ROLLING = f"{FRICTION} rolling 28 0.1 0.001 twisting 28 0.1 0.001"
BOX = (-0.01, 0.01, -0.01, 0.01, -0.01, 0.01)


def track(tmp_path, walls, grains, law, steps, tag, dt=1e-6, gravity=True, extra=""):
    """Run ``grains`` [(x, v, omega)] against the wall fix lines ``walls`` and dump
    every grain's position, velocity and spin each step; returns rows (step, then
    x y z vx vy vz wx wy wz of each grain in ID order)."""
    text = header(BOX)
    for k, (x, v, w) in enumerate(grains, 1):
        text += grain(k, x, v, w)
    text += "fix 1 all nve/sphere\n"
    if gravity:
        text += "fix g all gravity 9.81 vector 0 0 -1\n"
    text += "".join(line.format(law=law) + "\n" for line in walls) + extra
    path = tmp_path / f"{tag}.dump"
    text += (f"timestep {dt!r}\ndump d all custom 1 {path} id x y z vx vy vz omegax omegay "
             "omegaz\ndump_modify d format float %.17g sort id\n" + f"run {steps}\n")
    run_in_process(text)
    frames = read_dump_frames(path)
    return np.array([np.concatenate([[step], frames[step][:, 1:].ravel()])
                     for step in sorted(frames)])


def square(tmp_path, binary=False):
    """4 x 4 squares of side 2a from -4a to 4a at z = 0, facing +z."""
    path = tmp_path / ("square.bin.stl" if binary else "square.stl")
    write_stl(path, grid_square(-4 * A, 4 * A, -4 * A, 4 * A, 4), binary=binary)
    return path


def compare(a, b):
    """Largest difference of positions (in radii), velocities and spins."""
    n = (a.shape[1] - 1) // 9
    cols = np.arange(1, a.shape[1]).reshape(n, 9)
    pos = np.abs(a[:, cols[:, :3].ravel()] - b[:, cols[:, :3].ravel()]).max() / A
    vel = np.abs(a[:, cols[:, 3:6].ravel()] - b[:, cols[:, 3:6].ravel()]).max()
    spin = np.abs(a[:, cols[:, 6:].ravel()] - b[:, cols[:, 6:].ravel()]).max()
    return pos, vel, spin


@pytest.mark.parametrize("binary", [False, True])
def test_flat_square_of_32_triangles_is_zplane_for_impacts_on_faces_edges_vertices(
        tmp_path, binary):
    """docs/model.md sec. 11.1: a grain on a flat tessellated surface feels one plane.
    Head-on impacts at 0.1 m/s (chi = 0.24, damping, friction) at a face (inside a
    triangle), on an edge two triangles share (x = 0 and the diagonal x = y) and on
    vertices where 4 and 8 triangles meet, against the same run on ``zplane 0 NULL``:
    the trajectories (4000 steps, bounce and settling) must agree to 1e-10 a, the
    issue's bound.  Measured: identical to the last bit (the face's plane distance
    and normal are the plane's exactly for these axis-aligned triangles; binary STL
    stores the same coordinates, which float32 holds exactly)."""
    path = square(tmp_path, binary)
    spots = {"face": (0.3 * A, 1.2 * A), "edge x=0": (0.0, 0.7 * A),
             "diagonal": (0.9 * A, 0.9 * A), "vertex of 4": (2 * A, 0.0),
             "vertex of 8": (0.0, 0.0)}
    grains = [((x, y, 1.001 * A), (0.0, 0.0, -0.1), (0.0, 0.0, 0.0))
              for x, y in spots.values()]
    plane = track(tmp_path, ["fix w all wall/gran/luding {law} zplane 0 NULL"], grains,
                  FRICTION, 4000, "plane")
    mesh = track(tmp_path, [f"fix w all wall/gran/luding {{law}} mesh {path}"], grains,
                 FRICTION, 4000, "mesh")
    pos, vel, spin = compare(plane, mesh)
    print(f"\nmesh vs zplane: positions {pos:.3g} a, velocities {vel:.3g} m/s, "
          f"spins {spin:.3g} rad/s")
    assert pos <= 1e-10
    assert vel <= 1e-10 * 0.1 and spin <= 1e-10 * 0.1 / A
    # the grains bounced and are back near the surface: the comparison saw contacts
    z = plane[:, 3::9]
    assert z.min() < A and z[-1].max() < 1.1 * A


def test_grains_sliding_and_rolling_across_many_edges_keep_their_history(tmp_path):
    """A grain sliding at 0.3 m/s and spinning, resting on the square with friction,
    rolling and twisting resistance, crosses the grid lines x = -2a, 0, 2a and
    several diagonals in 20000 steps (it slides, then rolls, decelerating): one
    contact whose springs (tangential, rolling, twisting) and dmax pass from
    triangle to triangle (docs/model.md sec. 11.1).  Against ``zplane 0 NULL``
    the trajectory must agree to 1e-10 a; a history reset at an edge would show
    as a jump of the tangential force (kt xi ~ mu m g) and change the path by far
    more.  Measured: identical to the last bit."""
    path = square(tmp_path)
    delta = M * 9.81 / 100.0
    grains = [((-3.5 * A, -3.0 * A, A - delta), (0.3, 0.25, 0.0), (0.0, 0.0, 50.0)),
              ((3.0 * A, -3.5 * A, A - delta), (-0.1, 0.35, 0.0), (20.0, 0.0, -30.0))]
    plane = track(tmp_path, ["fix w all wall/gran/luding {law} zplane 0 NULL"], grains,
                  ROLLING, 20000, "plane")
    mesh = track(tmp_path, [f"fix w all wall/gran/luding {{law}} mesh {path}"], grains,
                 ROLLING, 20000, "mesh")
    pos, vel, spin = compare(plane, mesh)
    # grid lines x = 2a k or y = 2a k crossed by each grain (diagonals not counted)
    crossed = [int(np.count_nonzero(np.diff(np.floor(plane[:, c] / (2 * A)))))
               for c in (1, 2, 10, 11)]
    crossed = [crossed[0] + crossed[1], crossed[2] + crossed[3]]
    print(f"\nsliding across edges, mesh vs zplane: positions {pos:.3g} a, velocities "
          f"{vel:.3g} m/s, spins {spin:.3g} rad/s; grid lines x crossed {crossed}")
    assert min(crossed) >= 2
    assert pos <= 1e-10 and vel <= 1e-11 and spin <= 1e-8


def test_closed_box_of_12_triangles_is_three_plane_fixes(tmp_path):
    """A closed box (12 triangles, normals inwards) holding 6 bouncing frictional
    grains thrown into its corners and edges, against the box of ``xplane 0 L``,
    ``yplane 0 L`` and ``zplane 0 L`` (each a lo and a hi wall): in a concave corner
    the grain feels one contact per face (docs/model.md sec. 11.1), each with its own
    history, as it does with three fixes.  Agreement to round-off over 30000 steps:
    the forces are summed in another order (a grain in a corner gets its contacts
    from one fix instead of three).  Measured: 0 in positions (bitwise here);
    tolerance 1e-12 a."""
    L = 8 * A
    path = tmp_path / "box.stl"
    write_stl(path, box((0, 0, 0), (L, L, L)))
    # each grain thrown at a corner (three faces) or an edge (two) of the box, spinning
    targets = [(0, 0, 0), (1, 1, 0), (0, 1, 1), (1, 0, 1), (0.5, 0, 0), (1, 0.5, 1)]
    rng = np.random.default_rng(4)
    grains = []
    for tgt in targets:
        aim = np.where(np.array(tgt) == 0.5, 0.5 * L, np.array(tgt) * (L - 1.2 * A) + 0.6 * A)
        x = 0.5 * L + 0.4 * (aim - 0.5 * L) + rng.uniform(-0.2, 0.2, 3) * A
        v = 0.25 * (aim - x) / np.linalg.norm(aim - x)
        grains.append((tuple(x), tuple(v), tuple(rng.normal(0.0, 30.0, 3))))
    planes = [f"fix {d} all wall/gran/luding {{law}} {d}plane 0 {L!r}" for d in "xyz"]
    three = track(tmp_path, planes, grains, ROLLING, 30000, "planes")
    mesh = track(tmp_path, [f"fix w all wall/gran/luding {{law}} mesh {path}"], grains,
                 ROLLING, 30000, "mesh")
    pos, vel, spin = compare(three, mesh)
    x = three[:, np.arange(1, three.shape[1]).reshape(6, 9)[:, :3].ravel()]
    near_walls = np.minimum(x, L - x) < A
    corners = int(np.count_nonzero(near_walls.reshape(len(x), 6, 3).sum(2) >= 2))
    print(f"\nbox of 12 triangles vs three plane fixes: positions {pos:.3g} a, velocities "
          f"{vel:.3g} m/s, spins {spin:.3g} rad/s; grain-steps touching two or three walls: "
          f"{corners}")
    assert corners > 1000
    assert pos <= 1e-12 and vel <= 1e-12 and spin <= 1e-9


def test_convex_edge_and_vertex_are_one_contact_as_region_block_side_out(tmp_path):
    """A box faced outwards (12 triangles) against LAMMPS's ``region block ... side
    out`` (whose surface is the block's: its closest point lies on an edge or a
    corner beyond the faces): grains dropped onto the block's top edge, its top
    corner and a face near an edge, with friction, must follow the same paths
    (docs/model.md sec. 11.1: on a convex edge or vertex, one contact there; a
    grain over a face near an edge feels only the face).  The block region
    reports no curvature, so a12 = 2a in both.  Over 6000 steps the paths agree to
    2.4e-15 a, velocities to 3.5e-15 m/s (round-off: the two find the edge point
    with other arithmetic); tolerance 1e-12 a, 1e-12 m/s."""
    L = 4 * A
    path = tmp_path / "block.stl"
    write_stl(path, box((0, 0, 0), (L, L, L))[:, ::-1])
    grains = [((-0.3 * A, 2.0 * A, L + 0.96 * A), (0.0, 0.0, -0.1), (0.0, 0.0, 0.0)),
              ((-0.4 * A, -0.4 * A, L + 0.77 * A), (0.05, 0.02, -0.1), (0.0, 0.0, 0.0)),
              ((0.2 * A, 1.0 * A, L + 1.001 * A), (-0.05, 0.0, -0.1), (0.0, 0.0, 0.0))]
    region = ["region blk block 0 {L!r} 0 {L!r} 0 {L!r} side out units box".format(L=L),
              "fix w all wall/gran/luding {law} region blk"]
    reg = track(tmp_path, region, grains, FRICTION, 6000, "region")
    mesh = track(tmp_path, [f"fix w all wall/gran/luding {{law}} mesh {path}"], grains,
                 FRICTION, 6000, "mesh")
    pos, vel, spin = compare(reg, mesh)
    print(f"\nconvex block, mesh vs region side out: positions {pos:.3g} a, velocities "
          f"{vel:.3g} m/s, spins {spin:.3g} rad/s")
    # the edge grain was pushed off sideways by the edge, the corner grain off both ways
    assert reg[-1, 1] < reg[0, 1] - 0.1 * A and reg[-1, 4] < 0.0
    assert reg[-1, 13] < 0.0 and reg[-1, 14] < 0.0
    assert pos <= 1e-12 and vel <= 1e-12


def test_grain_behind_a_face_feels_nothing(tmp_path):
    """A single triangle facing +z: a grain overlapping it from below (centre behind
    the face) moves as in free flight; the same grain above it bounces.  Free flight
    is exact: z(t) = z0 + v t - g t^2 / 2 to round-off (1e-15 relative)."""
    path = tmp_path / "tri.stl"
    write_stl(path, np.array([[(-5 * A, -5 * A, 0.0), (5 * A, -5 * A, 0.0),
                               (0.0, 5 * A, 0.0)]]))
    grains = [((0.0, 0.0, -0.5 * A), (0.0, 0.0, 0.05), (0.0, 0.0, 0.0))]
    rows = track(tmp_path, [f"fix w all wall/gran/luding {{law}} mesh {path}"], grains,
                 FRICTION, 2000, "behind")
    t = (rows[:, 0]) * 1e-6
    z = -0.5 * A + 0.05 * t - 0.5 * 9.81 * t**2
    assert np.abs(rows[:, 3] - z).max() <= 1e-15 + 1e-12 * A
    front = track(tmp_path, [f"fix w all wall/gran/luding {{law}} mesh {path}"],
                  [((0.0, 0.0, 0.5 * A), (0.0, 0.0, 0.05), (0.0, 0.0, 0.0))],
                  FRICTION, 200, "front")
    assert front[-1, 6] > 0.05      # pushed up by the face
