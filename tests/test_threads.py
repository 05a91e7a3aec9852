"""pair gran/luding/omp and fix wall/gran/luding/omp against the serial styles.

The threaded styles run the serial kernels on shares of the neighbour list
(of the grains, for the walls) and sum each thread's forces afterwards: the
same sums in another order.  So after one step every force, torque, energy,
virial component and history value must equal the serial one to round-off,
and a 1000-step run of a sticky frictional bed between walls must keep the
same trajectory to round-off grown by the flow; the same thread count must
give the same numbers, bit for bit, run after run.  The serial styles are the
independent source: they are what every other test checks against the
reference engine and the closed forms.

Scenes: two grain types (radii 1.0 and 1.2 mm +-5 %) on a jittered lattice,
neighbours overlapping by up to a few % of a radius, the outer grains
overlapping every wall by 1 % of their radius, random velocities (0.05 m/s)
and spins (20 rad/s) so that every spring (tangential, rolling, twisting)
and the damping act.  "box": a floor sheared along x (``zplane 0 NULL
shear``), x walls on both sides wiggling along x, a y wall whose lo side
follows a variable; "drum": a ``zcylinder`` turning about z (``shear x``),
the floor, and a region lid (a plane) moving down and turning about z;
"mesh": the drum's grains in triangle meshes (``mesh``): a floor of 72
triangles sliding along x (``move linear``), a 48-sided prism around them
turning about z (``move rotate``; grains near its corners touch two facets),
and a lid of 72 triangles turning about a vertical axis off the centre (the
torque on it about its pivot, ``f_ID[4..6]``).  Every wall style and motion of
fix wall/gran/luding is there.
"""

import re

import numpy as np
import pytest

from lammps_helpers import EPS, LAW, RHO, read_dump_frames, run_lammps, write_data
from mesocontact.meshes import cone, grid_square, write_stl

A1, A2 = 1.0e-3, 1.2e-3           # m, mean radius of types 1 and 2
HALF = 0.0075                      # m, half the box side / the drum radius
HEIGHT = 0.012                     # m, the lid of the drum

# the coefficient words: (type 1 1, type 2 2, type 1 2 or None to mix, walls)
FULL = (f"{LAW} damping 2e-3 adhesion reversible 5e-5 2 tangential 80 0.4 1e-3 "
        "rolling 30 0.1 1e-4 twisting 30 0.1 1e-4")
LAWS = {
    # sticky and frictional: every term of the law at once
    "full": (FULL, FULL, None, FULL),
    # sqrt unloading with jump-in adhesion (the touched slot) and friction
    "sqrt-jumpin": ((f"{LAW} unloading sqrt adhesion jumpin 5e-4 2 tangential 80 0.3 5e-4",) * 4),
    # type pairs of different modes: the per-pair kernel (unloading and adhesion
    # read per contact), a pair without friction next to pairs with it
    "per-pair": (f"{LAW} adhesion reversible 5e-5 2 tangential 80 0.4 0",
                 f"{LAW} unloading sqrt adhesion jumpin 5e-4 2 tangential 60 0.3 0",
                 f"{LAW} damping 1e-3",
                 f"{LAW} adhesion reversible 5e-5 2 tangential 80 0.4 0"),
    # the plain law: no damping, adhesion or friction
    "plain": ((LAW,) * 4),
}

WALLS = {
    "box": """\
variable ylo equal -{half}+0.2*time
fix floor all wall/gran/luding {wall} zplane 0.0 NULL shear x 0.01 contacts
fix sx all wall/gran/luding {wall} xplane -{half} {half} wiggle x 2e-5 0.002 contacts
fix sy all wall/gran/luding {wall} yplane v_ylo {half} contacts
""",
    "drum": """\
variable dz equal -0.2*time
variable turn equal 2*PI*time/0.02
region lid plane 0 0 {height} 0 0 -1 move NULL NULL v_dz rotate v_turn 0 0 0 0 0 1 units box
fix floor all wall/gran/luding {wall} zplane 0.0 NULL contacts
fix side all wall/gran/luding {wall} zcylinder {half} shear x 0.05 contacts
fix lid all wall/gran/luding {wall} region lid contacts
""",
    "mesh": """\
fix floor all wall/gran/luding {wall} mesh floor.stl move linear 0.01 0 0 contacts
fix side all wall/gran/luding {wall} mesh side.stl move rotate 0 0 0 0 0 1 1.0 contacts
fix lid all wall/gran/luding {wall} mesh lid.stl move rotate 0.001 0 0 0 0 1 0.5 contacts
""",
}
WALL_IDS = {"box": ("floor", "sx", "sy"), "drum": ("floor", "side", "lid"),
            "mesh": ("floor", "side", "lid")}
SIDES = 48      # facets of the mesh scene's prism


def write_meshes(path):
    """The mesh scene's STL files: a floor at z = 0 facing up, a lid at HEIGHT facing
    down (both wider than the drum, so that they cover it while they move), and a
    prism of SIDES facets facing its axis with its corners on the circle of
    radius HALF (the drum's), open at both ends and reaching past the floor and
    the lid.  A grain the scene puts 1 % of its radius into the drum's wall is
    then 2.6 % into the middle of a facet, or about 1 % into both facets at a
    corner (two contacts)."""
    wide = 1.6 * HALF
    write_stl(path / "floor.stl", grid_square(-wide, wide, -wide, wide, 6, z=0.0))
    write_stl(path / "lid.stl", grid_square(-wide, wide, -wide, wide, 6, z=HEIGHT, up=False))
    write_stl(path / "side.stl", cone(HALF, HALF, -1e-3, HEIGHT + 1e-3, SIDES))

INPUT = """\
units si
atom_style sphere
atom_modify map array
boundary f f f
newton {newton}
comm_modify vel yes
read_data data.scene
pair_style gran/luding
pair_coeff 1 1 {c11}
pair_coeff 2 2 {c22}
{c12}neighbor 3e-4 bin
neigh_modify every 1 delay 0
timestep 5e-6
{gravity}fix nve all nve/sphere
{walls}{modify}compute pea all pe/atom pair
compute sa all stress/atom NULL virial
compute vir all pressure NULL virial
compute pl all pair/local p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12 p13 p14
compute pid all property/local patom1 patom2
# (thermo asks for the per-atom tallies at the last step, where the dump reads them)
compute peasum all reduce sum c_pea
compute sasum all reduce sum c_sa[1] c_sa[2] c_sa[3] c_sa[4] c_sa[5] c_sa[6]
thermo_style custom step pe c_vir[*] c_peasum c_sasum[*] {wall_outputs}
thermo_modify format float %.17g
thermo {nsteps}
run {nsteps}
write_dump all custom atoms.{tag} id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz &
  c_pea c_sa[*] {wall_columns} modify format float %.17g sort id
write_dump all local pairs.{tag} c_pid[1] c_pid[2] c_pl[*] modify format float %.17g
"""


def make_scene(path, walls, seed=11):
    """Grains of two types on a jittered lattice inside the walls, the outer
    ones 1 % into every wall they are near (data.scene; the mesh scene's grains
    are the drum's: write_meshes())."""
    rng = np.random.default_rng(seed)
    sp = 2.0e-3
    axis = np.arange(-HALF + 1.2e-3, HALF - 1.0e-3, sp)
    zs = np.arange(1.1e-3, HEIGHT - 0.5e-3, sp)
    x = np.stack(np.meshgrid(axis, axis, zs, indexing="ij"), -1).reshape(-1, 3)
    if walls == "mesh":
        write_meshes(path)
    if walls != "box":
        x = x[np.hypot(x[:, 0], x[:, 1]) < HALF - 1.1e-3]
    x += rng.uniform(-4e-5, 4e-5, x.shape)
    types = 1 + (rng.uniform(size=len(x)) < 0.4)
    radius = np.where(types == 1, A1, A2) * rng.uniform(0.95, 1.05, len(x))
    radius = np.minimum(radius, 0.51 * sp)             # overlaps of a few % at most
    # the outer grains into the walls by 1 % of a radius
    gap = 0.99 * radius
    near = lambda d: d < radius + 0.6 * sp             # noqa: E731
    if walls == "box":
        for k in (0, 1):
            lo, hi = x[:, k] + HALF, HALF - x[:, k]
            x[near(lo), k] = -HALF + gap[near(lo)]
            x[near(hi), k] = HALF - gap[near(hi)]
    else:
        rxy = np.hypot(x[:, 0], x[:, 1])
        out = near(HALF - rxy)
        x[out, :2] *= ((HALF - gap[out]) / rxy[out])[:, None]
        top = near(HEIGHT - x[:, 2])
        x[top, 2] = HEIGHT - gap[top]
    bottom = near(x[:, 2])
    x[bottom, 2] = gap[bottom]
    v = 0.05 * rng.standard_normal(x.shape)
    omega = 20.0 * rng.standard_normal(x.shape)
    box = (-HALF, HALF, -HALF, HALF, 0.0, HEIGHT + 0.002)
    write_data(path / "data.scene", x, v, radius, types, box, density=RHO)
    # write_data has no spins: add them to its Velocities section
    text = (path / "data.scene").read_text().split("Velocities\n\n")
    rows = text[1].splitlines()
    rows = [" ".join(r.split()[:4] + [repr(float(c)) for c in omega[k]])
            for k, r in enumerate(rows)]
    (path / "data.scene").write_text(text[0] + "Velocities\n\n" + "\n".join(rows) + "\n")
    return len(x)


def write_input(path, walls, law, newton, nsteps, gravity=False):
    c11, c22, c12, wall = LAWS[law]
    ids = WALL_IDS[walls]
    (path / "in.scene").write_text(INPUT.format(
        newton=newton, c11=c11, c22=c22,
        c12=f"pair_coeff 1 2 {c12}\n" if c12 else "",
        gravity="fix g all gravity 9.81 vector 0 0 -1\n" if gravity else "",
        walls=WALLS[walls].format(half=HALF, height=HEIGHT, wall=wall),
        modify="".join(f"fix_modify {w} energy yes virial yes\n" for w in ids),
        wall_outputs=" ".join(f"f_{w} f_{w}[*]" for w in ids),
        wall_columns=" ".join(f"f_{w}[*]" for w in ids),
        nsteps=nsteps, tag="${tag}"))


def run(path, tag, threads=None, nproc=1):
    """The scene's input, serial (threads None) or with -sf omp -pk omp T;
    returns (atoms dump, pair rows by id, thermo row, stdout)."""
    args = ["-in", "in.scene", "-var", "tag", tag]
    if threads:
        args += ["-sf", "omp", "-pk", "omp", str(threads)]
    out = run_lammps(args, path, nproc)
    if threads:
        # the threaded styles ran (the pair and the three walls), on that many
        # threads: the test must not pass on serial styles picked up instead
        assert f"pair gran/luding/omp: {threads} thread(s) per MPI task" in out, out[-2000:]
        lines = set(re.findall(rf"^(.*): {threads} thread\(s\) per MPI task$", out, re.M))
        assert lines == {"pair gran/luding/omp"} | {f"fix wall/gran/luding/omp {w}" for w in
                                                    ("floor", "sx", "sy", "side", "lid")
                                                    if f"fix {w} " in
                                                    (path / "in.scene").read_text()}, lines
    atoms = next(iter(read_dump_frames(path / f"atoms.{tag}").values()))
    pairs = next(iter(read_dump_frames(path / f"pairs.{tag}").values()))
    order = np.lexsort((np.maximum(pairs[:, 0], pairs[:, 1]), np.minimum(pairs[:, 0], pairs[:, 1])))
    pairs = pairs[order]
    lines = out.split("Loop time")[0].splitlines()
    thermo = np.array(lines[-1].split(), dtype=float)
    return atoms, pairs, thermo, out


def wall_tallies(result):
    """The walls' scalars and global vectors (the f_ columns) of a run's last thermo row."""
    out, thermo = result[3], result[2]
    header = [line for line in out.split("Loop time")[0].splitlines()
              if line.split()[:1] == ["Step"]][-1].split()
    return thermo[None, [k for k, name in enumerate(header) if name.startswith("f_")]]


def relative_difference(a, b):
    """max |a - b| over the largest |b|, per column (0 where b is all zero)."""
    scale = np.abs(b).max(axis=0)
    diff = np.abs(a - b).max(axis=0)
    return np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), diff)


def assert_same_to_roundoff(threaded, serial, tol):
    (ta, tp, tt, _), (sa, sp, st, _) = threaded, serial
    assert np.array_equal(ta[:, 0], sa[:, 0])
    assert np.array_equal(tp[:, :2], sp[:, :2])     # the same pairs in reach
    worst = {
        "atoms": relative_difference(ta[:, 1:], sa[:, 1:]).max(),
        "pairs": relative_difference(tp[:, 2:], sp[:, 2:]).max(),
        "thermo": relative_difference(tt[None, :], st[None, :]).max(),
    }
    assert max(worst.values()) <= tol, worst
    return worst


def check_scene_is_busy(serial, walls):
    """The scene does what the docstring says: pairs in contact with every
    spring loaded, grains on every wall."""
    atoms, pairs, _, _ = serial
    touching = pairs[:, 2] > 0
    print(walls, len(atoms), "grains,", np.count_nonzero(touching), "contacts")
    assert np.count_nonzero(touching) >= 100
    ncol = 5    # delta dmax k2 branch fn of each wall's deepest contact
    first = atoms.shape[1] - 3 * ncol
    for k in range(3):
        on_wall = atoms[:, first + k * ncol + 3] > 0
        assert np.count_nonzero(on_wall) >= 10, (walls, k)


# the number of ranks and threads in each threaded run is cheap to vary; the
# relative tolerance of the issue: measured differences are 1e-16 to 4e-15
# (a few ulp of sums of up to ~10 contacts), kept well above by 1e-13; the
# mesh scene's largest is 1.2e-14, the x torque on the floor about the
# origin (f_floor[4], a sum over the grains on it that mostly cancels)
ONE_STEP_TOL = 1e-13


@pytest.mark.parametrize("walls", ["box", "drum", "mesh"])
@pytest.mark.parametrize("law", list(LAWS))
def test_one_step_matches_serial_for_every_law_and_wall(tmp_path, walls, law):
    """After one step (history written once) with 1, 2 and 4 threads: forces,
    torques, per-atom energy and stress, the pair history seen through
    pair/local (delta dmax k2 branch, the tangential force and spring, the
    rolling and twisting torques), the wall contacts, the wall forces and
    energies, pe and the virial equal the serial run's to 1e-13 of each
    quantity's largest value."""
    make_scene(tmp_path, walls)
    write_input(tmp_path, walls, law, "on", 1)
    serial = run(tmp_path, "serial")
    check_scene_is_busy(serial, walls)
    for threads in (1, 2, 4):
        worst = assert_same_to_roundoff(run(tmp_path, f"t{threads}", threads), serial,
                                        ONE_STEP_TOL)
        print(walls, law, threads, "threads: largest relative difference", worst)


@pytest.mark.mpi
@pytest.mark.parametrize("newton", ["on", "off"])
@pytest.mark.parametrize("nproc", [1, 2])
def test_one_step_matches_serial_with_newton_and_ranks(tmp_path, newton, nproc):
    """The same with newton on and off (forces on ghost grains summed by the
    threads, or each pair across ranks computed on both) and on 1 and 2 MPI
    ranks, for the full law in the three scenes."""
    for walls in ("box", "drum", "mesh"):
        make_scene(tmp_path, walls)
        write_input(tmp_path, walls, "full", newton, 1)
        serial = run(tmp_path, "serial", nproc=nproc)
        for threads in (2, 4):
            worst = assert_same_to_roundoff(run(tmp_path, f"t{threads}", threads, nproc),
                                            serial, ONE_STEP_TOL)
            print(walls, newton, nproc, threads, "threads:", worst)


@pytest.mark.mpi
@pytest.mark.slow
@pytest.mark.parametrize("walls", ["box", "drum", "mesh"])
def test_thousand_steps_of_a_sticky_bed_keep_the_serial_trajectory(tmp_path, walls):
    """1000 steps of the full law under gravity (the bed settles, grains stick,
    slide, roll and twist on each other and on every wall): positions equal
    the serial run's to 1e-10 a (a = 1 mm), each grain's deepest contact with
    each wall (delta dmax k2 branch fn) and each wall's scalar and global
    vector (forces, a mesh's torque, the contact counts) to 1e-10 of each
    column's largest value, newton on and off, with 2 and 4 threads on 1 rank
    and 2 threads on each of 2 ranks; and a threaded run repeated gives the
    same numbers bit for bit.

    Measured (2026-12-22): the largest position difference after 1000 steps
    is 1.1e-13 a in the box and 4.7e-13 a in the drum (round-off grown by the
    flow), velocities and spins 2e-12 of their largest; the tolerance of
    1e-10 a is 200 times that.  Measured 2026-12-22 with the mesh scene: positions
    4.4e-14 a in the mesh scene; wall contacts 2.1e-12 and wall tallies
    7.9e-12 at most over the three scenes (a sum over grains in another
    order, some of them cancelling: the mesh torque, a friction force), the
    tolerance of 1e-10 some 13 times that."""
    make_scene(tmp_path, walls)
    worst = 0.0
    for newton in ("on", "off"):
        write_input(tmp_path, walls, "full", newton, 1000, gravity=True)
        for nproc, thread_counts in ((1, (2, 4)), (2, (2,))):
            serial_run = run(tmp_path, f"serial.{newton}.{nproc}", nproc=nproc)
            serial = serial_run[0]
            for threads in thread_counts:
                threaded_run = run(tmp_path, f"t{threads}.{newton}.{nproc}", threads, nproc)
                threaded = threaded_run[0]
                assert np.array_equal(threaded[:, 0], serial[:, 0])
                dx = np.abs(threaded[:, 1:4] - serial[:, 1:4]).max() / A1
                dv = relative_difference(threaded[:, 4:10], serial[:, 4:10]).max()
                # each grain's deepest contact with each wall, and each wall's
                # global vector (forces, a mesh's torque, the contact count)
                dc = relative_difference(threaded[:, -15:], serial[:, -15:]).max()
                dt = relative_difference(*(wall_tallies(r) for r in (threaded_run, serial_run)))
                print(walls, newton, nproc, threads, f"|dx| {dx:.3g} a, |dv|, |dw| {dv:.3g}, "
                      f"wall contacts {dc:.3g}, wall tallies {dt.max():.3g}")
                worst = max(worst, dx)
                assert dx <= 1e-10
                assert dc <= 1e-10 and dt.max() <= 1e-10
    # the same thread count, the same numbers
    again = run(tmp_path, "again", 2, 2)[0]
    first = next(iter(read_dump_frames(tmp_path / "atoms.t2.off.2").values()))
    assert np.array_equal(again, first)
    print("largest |dx|", worst)


RESTART_READER = """\
units si
atom_style sphere
newton on
comm_modify vel yes
read_restart state.restart
neighbor 3e-4 bin
neigh_modify every 1 delay 0
timestep 5e-6
fix nve all nve/sphere
{walls}run 0
write_dump all custom contacts.{tag} id {wall_columns} modify format float %.17g sort id
"""


@pytest.mark.parametrize("scene", ["box", "mesh"])
def test_restart_files_carry_the_wall_history_between_serial_and_threaded_runs(tmp_path, scene):
    """A restart file written by a threaded run is read by a serial one and
    the other way round with the walls' history (dmax of each grain's
    contacts with the floor, the x walls and the y wall; with the three
    meshes, whose slots also hold each contact's normal): after ``run 0`` it
    is the writer's, bit for bit.  LAMMPS matches a fix's per-grain restart
    data by style name, so fix wall/gran/luding/omp keeps the plain name
    (without that the reader starts every wall contact afresh: dmax drops to
    the current overlap on every contact that is unloading)."""
    make_scene(tmp_path, scene)
    write_input(tmp_path, scene, "full", "on", 300, gravity=True)
    text = (tmp_path / "in.scene").read_text().replace(
        "write_dump all custom atoms", "write_restart state.restart\nwrite_dump all custom atoms")
    (tmp_path / "in.scene").write_text(text)
    walls = WALLS[scene].format(half=HALF, height=HEIGHT, wall=LAWS["full"][3])
    columns = " ".join(f"f_{w}[2]" for w in WALL_IDS[scene])
    (tmp_path / "in.reader").write_text(RESTART_READER.format(
        walls=walls, wall_columns=columns, tag="${tag}"))
    for writer, reader in ((2, None), (None, 2)):
        written = run(tmp_path, f"w{writer}", writer)[0]
        args = ["-in", "in.reader", "-var", "tag", f"r{reader}"]
        run_lammps(args + (["-sf", "omp", "-pk", "omp", str(reader)] if reader else []), tmp_path)
        read = next(iter(read_dump_frames(tmp_path / f"contacts.r{reader}").values()))
        ncol = 5
        first = written.shape[1] - 3 * ncol
        dmax = written[:, [first + 1, first + ncol + 1, first + 2 * ncol + 1]]
        assert np.count_nonzero(dmax) >= 20
        assert np.array_equal(read[:, 0], written[:, 0])
        assert np.array_equal(read[:, 1:], dmax), (writer, reader)
