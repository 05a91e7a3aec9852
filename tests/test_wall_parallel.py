"""fix wall/gran/luding under MPI: 1 and 2 ranks and newton on/off agree to round-off
while grains cross ranks on the walls (the per-grain wall history travels with
the grain), and bitwise without a pair style (grains carried around a turning
cylinder onto a moving floor and a post).
"""

import time

import numpy as np
import pytest

from lammps_helpers import (
    A, EPS, LAW, NEWTON_RANKS, RHO, read_dump_frames, read_state, run_lammps,
    run_newton_rank_variants, write_data)

#: part of the subset run on every supported LAMMPS (tools/check_wheels.py)
pytestmark = pytest.mark.compat


BOX_WALLS = (-0.016, 0.016, -0.007, 0.007, 0.0, 0.02)


WALL_LAWS = {   # jump-in on the floor and ceiling, reversible on the sides; all with friction
    "floor": f"{LAW} damping 2e-3 adhesion jumpin 5e-4 2 tangential 80 0.4 1e-3",
    "sides": f"{LAW} damping 2e-3 adhesion reversible 5e-5 2 tangential 80 0.3 5e-4",
}


BOX_INPUT = """\
variable newt index on
units si
atom_style sphere
atom_modify map array
boundary f f f
newton ${{newt}}
processors * 1 1
comm_modify vel yes
read_data ${{data}}
pair_style gran/luding
pair_coeff * * {law_floor}
neighbor 2e-4 bin
fix 1 all nve/sphere
fix g all gravity 9.81 vector 0 0 -1
fix floor all wall/gran/luding {law_floor} zplane 0 0.02 contacts
fix sx all wall/gran/luding {law_sides} xplane -0.016 0.016 contacts
fix sy all wall/gran/luding {law_sides} yplane -0.007 0.007 contacts
timestep 5e-6
variable every index 0
if "${{every}} > 0" then &
  "dump da all custom ${{every}} atoms.dump id x z f_floor[4] f_sx[4] f_sy[4]"
run ${{nsteps}}
write_dump all custom final.${{tag}} id x y z vx vy vz omegax omegay omegaz f_floor[2] &
  f_sx[2] modify format float %.17g sort id
"""


def box_scene(tmp_path, n_side=(8, 6, 5), seed=3, drift=1.0):
    """n grains (radii 0.9 a to a) on a jittered lattice, the lowest layer
    overlapping the floor and the outer rows the y walls by 1 % of a radius,
    random velocities of 0.15 m/s (0.015 m/s along z) plus a drift along x:
    grains cross the processor boundary x = 0 while sliding on the floor and
    the y walls, and bounce off the x walls."""
    rng = np.random.default_rng(seed)
    nx, ny, nz = n_side
    sp = 2.3e-3
    gx = (np.arange(nx) - (nx - 1) / 2) * 1.5 * sp
    gy = (np.arange(ny) - (ny - 1) / 2) * 1.02 * sp
    gz = 0.99 * A + np.arange(nz) * sp
    x = np.stack(np.meshgrid(gx, gy, gz, indexing="ij"), -1).reshape(-1, 3)
    x[:, :2] += rng.uniform(-5e-5, 5e-5, (len(x), 2))
    radius = A * rng.uniform(0.9, 1.0, len(x))
    bottom = x[:, 2] < sp / 2
    x[bottom, 2] = 0.99 * radius[bottom]
    side = np.abs(x[:, 1]) > 0.5 * (ny - 1.5) * sp     # and the outer rows on the y walls
    x[side, 1] = np.sign(x[side, 1]) * (BOX_WALLS[3] - 0.99 * radius[side])
    v = 0.15 * rng.standard_normal((len(x), 3))
    v[:, 2] *= 0.1
    v[:, 0] += drift
    types = np.ones(len(x), int)
    write_data(tmp_path / "data.box", x, v, radius, types, BOX_WALLS, density=RHO)
    ulp = v * (1.0 + 2.0**-52)
    write_data(tmp_path / "data.ulp", x, ulp, radius, types, BOX_WALLS, density=RHO)
    (tmp_path / "in.box").write_text(BOX_INPUT.format(law_floor=WALL_LAWS["floor"],
                                                      law_sides=WALL_LAWS["sides"]))
    return len(x)


@pytest.mark.mpi
@pytest.mark.slow
def test_ranks_and_newton_agree_while_grains_cross_ranks_on_the_walls(tmp_path):
    """One or two MPI ranks (``processors 2 1 1``, boundary at x = 0) and newton
    on or off are the same sums in another order: the runs must agree to
    round-off.  The wall history (dmax, touched, xi per wall side) lives with
    the grain and must travel with it (pack_exchange) when it changes rank.

    Scene: 240 sticky, frictional, damped grains in a box of walls (floor and
    ceiling ``zplane`` with jump-in adhesion, sides ``xplane`` and ``yplane``
    with reversible adhesion, all with friction), gravity, pair gran/luding
    between grains, the lowest layer on the floor and the outer rows on the
    y walls, a drift of 1 m/s along x; 4000 steps.

    Tolerance: like the pair style's test, calibrated by a fifth run whose
    initial velocities differ by one ulp: 100 times its divergence (floored at
    100 eps of the scale).  A lost wall history (dmax reset, xi lost, touched
    lost) changes a force by ~k1 dmax or fa (5e-5 to 5e-4 N), i.e. a
    velocity by > 5e-5 N * 5e-6 s / 1e-5 kg = 2.5e-5 m/s in one step, orders
    of magnitude above this.  The scene does what it claims: grains change
    rank while in contact with the floor or a y wall (counted from a dump
    every 20 steps), and hit the x walls."""
    n = box_scene(tmp_path)
    t0 = time.perf_counter()
    run_newton_rank_variants(tmp_path, "in.box", "data.box", 4000, dumping=("on", 2))
    elapsed = time.perf_counter() - t0
    ref = read_state(tmp_path / "final.on.1")
    ulp = read_state(tmp_path / "final.ulp.1")
    assert len(ref) == n
    vmax = np.abs(ref[:, 4:7]).max()
    wmax = np.abs(ref[:, 7:10]).max()
    dx_ulp = np.abs(ulp[:, 1:4] - ref[:, 1:4]).max()
    dv_ulp = np.abs(ulp[:, 4:7] - ref[:, 4:7]).max()
    dw_ulp = np.abs(ulp[:, 7:10] - ref[:, 7:10]).max()
    tol_x = 100.0 * max(dx_ulp, 100 * EPS * 0.01)
    tol_v = 100.0 * max(dv_ulp, 100 * EPS * vmax)
    tol_w = 100.0 * max(dw_ulp, 100 * EPS * wmax)
    print(f"\n{n} grains, 5 runs in {elapsed:.1f} s; 1-ulp calibration: dx {dx_ulp / A:.3g} a, "
          f"dv {dv_ulp:.3g} m/s (v max {vmax:.3g} m/s)")
    # the floor and side contacts are really there at the end, with history
    print("contacts at the end: floor", np.count_nonzero(ref[:, 10] > 0), "sides",
          np.count_nonzero(ref[:, 11] > 0))
    assert np.count_nonzero(ref[:, 10] > 0) >= 10 and np.count_nonzero(ref[:, 11] > 0) >= 10
    for newt, nproc in NEWTON_RANKS[1:]:
        a = read_state(tmp_path / f"final.{newt}.{nproc}")
        assert np.array_equal(a[:, 0], ref[:, 0])
        dx = np.abs(a[:, 1:4] - ref[:, 1:4]).max()
        dv = np.abs(a[:, 4:7] - ref[:, 4:7]).max()
        dw = np.abs(a[:, 7:10] - ref[:, 7:10]).max()
        ddmax = np.abs(a[:, 10:12] - ref[:, 10:12]).max()
        print(f"newton {newt}, {nproc} rank(s) vs newton on, 1 rank: max |dx| {dx / A:.3g} a, "
              f"|dv| {dv:.3g} m/s, |dw| {dw:.3g} rad/s, |d dmax| {ddmax:.3g} m")
        assert dx <= tol_x and dv <= tol_v and dw <= tol_w, (dx, tol_x, dv, tol_v, dw, tol_w)
        assert ddmax <= tol_x
    # grains changed rank (sign of x) between frames while on the floor (branch > 0)
    frames = read_dump_frames(tmp_path / "atoms.dump")
    steps = sorted(frames)
    crossed = 0
    for s0, s1 in zip(steps[:-1], steps[1:]):
        f0, f1 = (frames[s][np.argsort(frames[s][:, 0])] for s in (s0, s1))
        walled = [(f[:, 3] > 0) | (f[:, 5] > 0) for f in (f0, f1)]   # floor or y side
        crossed += np.count_nonzero((np.sign(f0[:, 1]) != np.sign(f1[:, 1]))
                                    & walled[0] & walled[1])
    side_hits = sum(np.count_nonzero(frames[s][:, 4] > 0) for s in steps)
    print(f"floor and y-side contacts carried across ranks: {crossed}; side-wall contacts seen: "
          f"{side_hits}")
    assert crossed >= 15 and side_hits >= 500


CAROUSEL_WALLS = """\
variable zf equal 2e-6*sin(2*PI*time/3e-3)
region floor plane 0 0 0 0 0 1 side in move NULL NULL v_zf
region post sphere {post} 0.0008 side out
fix 1 all nve/sphere
fix g all gravity 9.81 vector 0 0 -1
fix cyl all wall/gran/luding {law} zcylinder 0.008 shear x -0.3 contacts
fix fl all wall/gran/luding {law} region floor contacts
fix po all wall/gran/luding {law} region post contacts
timestep 5e-6
"""


CAROUSEL = """\
units si
atom_style sphere
atom_modify map array
boundary f f f
processors * 1 1
comm_modify vel yes
read_data data.carousel
""" + CAROUSEL_WALLS + """\
dump d all custom 50 carousel.dump id x f_cyl[4] f_fl[4] f_po[4]
run 3000
write_dump all custom final.${{tag}} id x y z vx vy vz omegax omegay omegaz f_cyl[*] &
  modify format float %.17g sort id
"""


def carousel_grains(rng, n, radius, heights):
    """n grains thrown at 0.4 m/s at the side of a cylinder of ``radius`` (1e-5 m
    to 0.2 mm off it), half on each side of the rank boundary x = 0, at the
    heights ``heights(rng)`` (grains may overlap: there is no pair style);
    positions and velocities (n, 3)."""
    ang = np.pi / 2 + np.pi * (np.arange(n) % 2) - rng.uniform(0.0, 0.2, n)
    rad = radius - A - 1e-5 - rng.uniform(0, 2e-4, n)
    x = np.stack([rad * np.cos(ang), rad * np.sin(ang), heights(rng)], 1)
    v = 0.4 * np.stack([np.cos(ang), np.sin(ang), np.zeros(n)], 1)
    return x, v


def carousel_post(radius):
    """Where the post sits: on the grains' path past the boundary, 2.5 mm up."""
    tp = np.pi / 2 + 0.3
    return f"{float((radius - A) * np.cos(tp))!r} {float((radius - A) * np.sin(tp))!r} 0.0025"


def crossings_on_wall(frames, col, level, on_col):
    """How often a grain's column ``col`` passed ``level`` between two dump frames
    while it touched the wall of column ``on_col`` in both."""
    steps = sorted(frames)
    n = 0
    for s0, s1 in zip(steps[:-1], steps[1:]):
        f0, f1 = (frames[s][np.argsort(frames[s][:, 0])] for s in (s0, s1))
        n += np.count_nonzero((np.sign(f0[:, col] - level) != np.sign(f1[:, col] - level))
                              & (f0[:, on_col] > 0) & (f1[:, on_col] > 0))
    return n


def touched(frames, col):
    """The IDs of the grains that touched the wall of column ``col`` in some frame."""
    return {int(i) for f in frames.values() for i, b in zip(f[:, 0], f[:, col]) if b > 0}


@pytest.mark.mpi
def test_grains_carried_around_a_turning_cylinder_are_rank_independent(tmp_path):
    """Walls of every kind under MPI: 24 grains thrown at the side of a turning
    ``zcylinder`` (shear x: surface speed 0.3 m/s) just before the rank
    boundary x = 0 (``processors 2 1 1``), where they stick (jump-in
    adhesion) and are carried around through it (counterclockwise), some
    sliding down onto a moving ``region plane`` floor, some running into a
    ``region sphere`` post.  No pair style, so every grain's force is
    computed from its own state only: one and two ranks must agree bitwise
    (the history of each wall travels with its grain).  Grains are counted
    crossing x = 0 while in contact with the cylinder, and touching the
    floor and the post."""
    law = f"{LAW} damping 5e-3 adhesion jumpin 2e-4 4 tangential 80 0.4 1e-3"
    n, R = 24, 0.008
    x, v = carousel_grains(np.random.default_rng(7), n, R,
                           lambda rng: rng.uniform(1.3e-3, 4e-3, n))
    write_data(tmp_path / "data.carousel", x, v, np.full(n, A), np.ones(n, int),
               (-R, R, -R, R, -1e-3, 0.012), density=RHO)
    (tmp_path / "in.carousel").write_text(CAROUSEL.format(law=law, post=carousel_post(R)))
    for nproc in (1, 2):
        out = run_lammps(["-in", "in.carousel", "-var", "tag", str(nproc)], tmp_path, nproc)
        if nproc == 2:
            assert "2 by 1 by 1 MPI processor grid" in out
        else:
            (tmp_path / "carousel.dump").rename(tmp_path / "carousel.1.dump")
    one, two = read_state(tmp_path / "final.1"), read_state(tmp_path / "final.2")
    frames = read_dump_frames(tmp_path / "carousel.1.dump")
    crossed = crossings_on_wall(frames, 1, 0.0, 2)
    diff = np.abs(one - two).max()
    on_floor, on_post = touched(frames, 3), touched(frames, 4)
    print(f"\nturning cylinder, 1 vs 2 ranks: max difference {diff:.3g}; crossings of x = 0 "
          f"on the cylinder wall: {crossed}; on the wall at the end: "
          f"{np.count_nonzero(one[:, 13] > 0)}; grains that touched the floor "
          f"{len(on_floor)}, the post {len(on_post)}")
    assert crossed >= 10 and len(on_floor) >= 3 and len(on_post) >= 2
    assert np.array_equal(one, two)


RESIST_CAROUSEL = """\
variable procs index "1 1 1"
units si
atom_style sphere
atom_modify map array
boundary f f f
processors ${{procs}}
comm_modify vel yes
read_data data.resist
atom_modify sort 20 2e-3
""" + CAROUSEL_WALLS + """\
dump d all custom 50 resist.${{tag}}.dump id x z f_cyl[4] f_fl[4] f_po[4]
run 1500
run 1500
write_dump all custom final.${{tag}} id x y z vx vy vz omegax omegay omegaz f_cyl[*] &
  f_fl[*] modify format float %.17g sort id
"""


ZMID = 3.75e-3     # m: the rank boundary of processors 1 1 2 (the box is -1 mm to 8.5 mm)


@pytest.mark.mpi
def test_rolling_and_twisting_at_walls_are_rank_grid_and_sort_independent(tmp_path):
    """Rolling and twisting resistance at walls (docs/model.md sec. 12) under MPI:
    24 spinning grains thrown at a turning ``zcylinder`` near x = 0 and
    across z = 3.75 mm (vz = 0.3 m/s towards it), stuck to it by jump-in adhesion
    and carried around, some sliding onto a moving ``region plane`` floor or
    into a ``region sphere`` post, all three walls with friction, rolling and
    twisting resistance, so every wall slot holds dmax,
    touched, xi, xi_r and xi_o.  No pair style: each grain's force comes from
    its own state, so one rank and two ranks split along x (``processors 2 1
    1``) or z (``1 1 2``), with atom sorting every 20 steps and the run split
    in two (the history crosses a run's setup), must agree bitwise.  The scene
    does what it claims: grains cross x = 0 and z = 3.75 mm while on the
    cylinder, touch the floor and the post, and the resistance matters (without
    rolling and twisting the final spins differ by more than 1 rad/s)."""
    law = (f"{LAW} damping 5e-3 adhesion jumpin 2e-4 4 tangential 80 0.4 1e-3 "
           "rolling 40 0.2 1e-4 twisting 40 0.2 1e-4")
    rng = np.random.default_rng(11)
    n, R = 24, 0.008
    # every third grain just above the floor, falling; the others 1 mm about
    # z = ZMID, moving towards it
    low = np.arange(n) % 3 == 0
    x, v = carousel_grains(rng, n, R, lambda rng: np.where(
        low, rng.uniform(1.15e-3, 1.6e-3, n), rng.uniform(ZMID - 1e-3, ZMID + 1e-3, n)))
    v[:, 2] = 0.3 * np.where(low | (x[:, 2] > ZMID), -1.0, 1.0)
    write_data(tmp_path / "data.resist", x, v, np.full(n, A), np.ones(n, int),
               (-R, R, -R, R, -1e-3, 2 * ZMID + 1e-3), density=RHO,
               omega=200.0 * rng.standard_normal((n, 3)))
    post = carousel_post(R)
    finals = {}
    for tag, procs, nproc, words in (("one", "1 1 1", 1, law), ("x2", "2 1 1", 2, law),
                                     ("z2", "1 1 2", 2, law),
                                     ("plain", "1 1 1", 1, law.split(" rolling")[0])):
        (tmp_path / "in.resist").write_text(RESIST_CAROUSEL.format(law=words, post=post))
        out = run_lammps(["-in", "in.resist", "-var", "tag", tag, "-var", "procs", procs],
                         tmp_path, nproc)
        assert f"{procs.replace(' ', ' by ')} MPI processor grid" in out
        finals[tag] = read_state(tmp_path / f"final.{tag}")
    frames = read_dump_frames(tmp_path / "resist.one.dump")
    across = {"x": crossings_on_wall(frames, 1, 0.0, 3), "z": crossings_on_wall(frames, 2, ZMID, 3)}
    on_floor, on_post = touched(frames, 4), touched(frames, 5)
    dw_plain = np.abs(finals["plain"][:, 7:10] - finals["one"][:, 7:10]).max()
    print(f"\nrolling/twisting carousel: crossings on the cylinder x = 0: {across['x']}, "
          f"z = {ZMID:.3g} m: {across['z']}; touched the floor {len(on_floor)}, the post "
          f"{len(on_post)}; final spins without the resistance differ by {dw_plain:.3g} rad/s")
    assert across["x"] >= 10 and across["z"] >= 10 and len(on_floor) >= 3 and len(on_post) >= 2
    assert dw_plain > 1.0
    for tag in ("x2", "z2"):
        assert np.array_equal(finals[tag], finals["one"]), tag
