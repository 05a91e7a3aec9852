"""fix wall/gran/luding in LAMMPS (issue 12, items 3, 4 and 7).

A wall is a grain of infinite mass and signed curvature radius R_w
(docs/model.md sec. 11): ``a12 = 2 a R_w / (a + R_w)`` (2a for a plane,
``2 a R / (R - a)`` inside a cylinder or sphere of radius R), ``mr = m_i``,
the wall's velocity at the contact point in ``vn`` and ``v_t``; history,
adhesion, damping, friction and energy as between grains (docs/model.md
secs. 4-10).

Every test runs LAMMPS (in process through the ``lammps`` module, or ``lmp``
and ``mpirun -np 2`` as subprocesses) and checks a number against a source
that does not share code with the fix: closed forms written out here
(the paper's eqs. 27-29 via ``conftest.closed_form_en``), conservation laws,
or a second LAMMPS configuration that must agree.  Tolerances are justified
where they are set.  What is proved:

1. a plane is the R -> infinity limit of a frozen grain (pair gran/luding),
   the difference O(a/R); a convex ``region sphere`` is a frozen grain of
   its radius to round-off;
2. ``zplane``, ``region plane`` and a ``region block`` face are one wall;
   a block corner is two plane fixes, a square channel four;
3. sliding on a sheared wall sits on the adhesion-shifted Coulomb limit
   mu (f_hys + kc delta) (sec. 10), with the impulse and stick time of a
   solid sphere;
4. 1 vs 2 MPI ranks and newton on/off agree to round-off while grains cross
   ranks on the walls (bitwise without a pair style, on a turning cylinder);
5. restarts continue exactly (variable, wiggling, shearing and moving-region
   walls; jump-in adhesion and friction); another history layout is reset;
6. energy: O(dt^2) conservation for elastic walls (with a sticking
   tangential spring too), no gain beyond it with plasticity and adhesion;
7. outputs: the global vector is minus the wall forces on the grains, the
   ``contacts`` array follows the branches of the law, ``fix_modify virial``
   adds the contact virial to ``press``;
8. warnings: unsafe time step (mr = m_i), too deep an overlap;
9. every bad argument is an ERROR naming command, parameter, value, rule;
10. restitution against eqs. 27-29 on a plane, inside ``zcylinder``, inside
    ``region sphere`` and ``region cylinder`` (concave a12 from the region's
    reported curvature: -R for a sphere, -2R for a cylinder), linear and sqrt;
11. moving walls: a region plane moving onto a grain, a variable zplane, a
    region conveyor against ``shear``, a rotating region cylinder against a
    sheared zcylinder, ``wiggle`` against the variable it describes; group.

Scenes use the reference grain (a = 1.1 mm, rho = 2000 kg/m^3, SI) and the
reference law k1 = 100, kp = 500, kc = 100 N/m, phi_f = 0.05 (eta = 4,
beta = 1, docs/model.md sec. 9).  Against a wall mr = m = 1.115e-5 kg, so
v_p = sqrt(k1/m) kp/(kp-k1) phi_f a12 = 0.4118 m/s for a plane.
"""

import math
import re
import subprocess
import time

import numpy as np
import pytest

from conftest import (REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_RADIUS, closed_form_en,
                      venv_command)
from mesocontact.engines.lammps import open_lammps

A = REFERENCE_RADIUS                  # 1.1e-3 m
RHO = REFERENCE_DENSITY               # 2000 kg/m^3
M = REFERENCE_MASS                    # 1.115e-5 kg; mr = m against a wall (docs/model.md sec. 11)
K1, KP, KC, PHI_F = 100.0, 500.0, 100.0, 0.05
ETA, BETA = (KP - K1) / K1, KC / K1  # 4, 1 (eq. 25)
LAW = "100 500 100 0.05"              # the reference coefficient words
G = 9.81
EPS = np.finfo(float).eps
TC_KP = math.pi * math.sqrt(M / KP)   # half period on the kp branch against a wall: 4.69e-4 s
FIX = "fix wall/gran/luding"


def v_p(a12, m=M):
    """Plastic limit velocity, eqs. 11-13: sqrt(k1/mr) * kp/(kp-k1) * phi_f * a12."""
    return math.sqrt(K1 / m) * KP / (KP - K1) * PHI_F * a12


# ------------------------------------------------------------------ helpers
def run_in_process(text):
    """Run a LAMMPS input in this process (plugin loaded by the entry point)."""
    lmp = open_lammps()
    try:
        lmp.commands_string(text)
    finally:
        lmp.close()


def run_lmp(args, cwd, nproc=1, timeout=240):
    """``lmp`` (or ``mpirun -np nproc lmp``) as a subprocess; returns stdout."""
    cmd = [venv_command("lmp")] + list(args) + ["-log", "none", "-nocite"]
    if nproc > 1:
        cmd = [venv_command("mpirun"), "-np", str(nproc)] + cmd
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0 and "ERROR" not in out.stdout, out.stdout[-3000:] + out.stderr
    return out.stdout


def header(box, ntypes=1, boundary="f f f"):
    """units si, atom_style sphere, a box (xlo xhi ylo yhi zlo zhi)."""
    b = " ".join(repr(float(c)) for c in box)
    return "\n".join(["units si", "atom_style sphere", "atom_modify map array",
                      f"boundary {boundary}", "comm_modify vel yes",
                      f"region box block {b}", f"create_box {ntypes} box", ""])


def grain(k, x, v=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), a=A, rho=RHO, itype=1):
    """create_atoms + set lines for atom k (IDs assigned in creation order)."""
    x, v, w = ([repr(float(c)) for c in t] for t in (x, v, omega))
    return "\n".join([f"create_atoms {itype} single {' '.join(x)} units box",
                      f"set atom {k} diameter {2 * a!r}", f"set atom {k} density {rho!r}",
                      f"set atom {k} vx {v[0]} vy {v[1]} vz {v[2]}",
                      f"set atom {k} omega {' '.join(w)}", ""])


def record(path, *quantities, every=1):
    """fix print of step and the given equal-style expressions at full precision."""
    cols = " ".join(f"$({q}:%.17g)" for q in quantities)
    return f'fix rec all print {every} "$(step) {cols}" file {path} screen no\n'


def load(path):
    return np.loadtxt(path, comments="#", ndmin=2)


def dump_state(path, cols="id x y z vx vy vz omegax omegay omegaz"):
    return f"write_dump all custom {path} {cols} modify format float %.17g sort id\n"


def read_state(path):
    return np.loadtxt(path, skiprows=9, ndmin=2)


# the spin of a single grain as equal-style values c_spin[1..3]
SPIN = ("compute omega all property/atom omegax omegay omegaz\n"
        "compute spin all reduce sum c_omega[1] c_omega[2] c_omega[3]\n")


# ============================================== 1. plane wall = huge grain
def head_on_track(tmp_path, wall, big_radius=None, chi=0.34, dt=TC_KP / 2000, steps=12000):
    """A reference grain hits a plane wall (xplane 0) or a frozen grain of radius
    big_radius (pair_style gran/luding, fix freeze) head-on along -x at
    chi = 0.34 of the plane's v_p, damping and reversible adhesion on.
    Returns rows (step, x, vx, dmax)."""
    law = f"{LAW} damping 5e-3 adhesion reversible 5e-7 100"
    v = chi * v_p(2 * A)
    gap = 2e-7
    path = tmp_path / f"track_{wall}_{big_radius}.txt"
    if wall:
        text = header((-1e-3, 0.01, -5e-3, 5e-3, -5e-3, 5e-3))
        text += grain(1, (A + gap, 0, 0), (-v, 0, 0))
        text += f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} xplane 0 NULL contacts\n"
        text += "compute dmw all reduce max f_w[2]\nvariable dm equal c_dmw\n"
    else:
        R = big_radius
        text = header((-R - 1e-3, 0.01, -5e-3, 5e-3, -5e-3, 5e-3), ntypes=2)
        text += grain(1, (A + gap, 0, 0), (-v, 0, 0))
        text += grain(2, (-R, 0, 0), a=R, itype=2)
        # nsq: the box is far smaller than the 2R neighbour cutoff
        text += (f"pair_style gran/luding\npair_coeff * * {law}\nneighbor 1e-4 nsq\n"
                 "fix 1 all nve/sphere\ngroup big id 2\nfix hold big freeze\n"
                 "compute pl all pair/local p2\ncompute dmc all reduce max c_pl inputs local\n"
                 "variable dm equal (c_dmc>0)*c_dmc\n")    # reduce of no rows is -1e20
    text += f"timestep {dt!r}\n" + record(path, "x[1]", "vx[1]", "v_dm") + f"run {steps}\n"
    run_in_process(text)
    return load(path), v


def test_plane_wall_is_the_limit_of_a_huge_frozen_grain(tmp_path):
    """docs/model.md sec. 11: a plane is a grain of infinite mass and radius, so a
    head-on impact on ``xplane`` must be the R -> infinity limit of an impact on
    a frozen grain of radius R (a12 = 2 a R / (a + R), mr = m).  The loading
    branch (k1 delta + damping, eq. 6) does not depend on a12, so the peak
    overlap agrees to round-off; a12 enters through k2 and delta_p on
    unloading, so the velocities differ by O(a/R).

    Measured (dt = t_c(kp)/2000): R = 1e4 a: final speed differs by
    1.70 a/R (1.7e-4 relative), the velocity series by 0.48 a/R (of v_in);
    R = 1e5 a: ten times less each, so the wall is the limit (the ratio is
    10.0 to 1e-3).  Tolerances: 3 a/R for the final speed, 1 a/R for the
    series, the ratio 10 within 10 % (the O((a/R)^2) terms are 1e-4 of the
    leading one; the detachment step, where the viscous force switches off,
    shifts the final speed by at most gamma_n v_f dt / m = 4e-6 m/s = 1e-4 v_f
    at R = 1e4 a, and far less if the step does not change).  Peak dmax:
    1e-8 relative (positions of the big grain carry R eps = 2e-14 m of
    round-off against dmax = 4e-5 m)."""
    wall, v = head_on_track(tmp_path, True)
    diffs = {}
    for ratio in (1e4, 1e5):
        big, _ = head_on_track(tmp_path, False, big_radius=ratio * A)
        assert big.shape == wall.shape
        d_final = abs(big[-1, 2] - wall[-1, 2]) / abs(wall[-1, 2])
        d_series = np.abs(big[:, 2] - wall[:, 2]).max() / v
        d_peak = abs(big[:, 3].max() - wall[:, 3].max()) / wall[:, 3].max()
        diffs[ratio] = d_final
        print(f"\nR = {ratio:g} a: final speed {d_final:.3g} relative ({d_final * ratio:.3g} a/R), "
              f"velocity series {d_series:.3g} v_in ({d_series * ratio:.3g} a/R), "
              f"peak dmax {d_peak:.3g}")
        assert d_final <= 3.0 / ratio
        assert d_series <= 1.0 / ratio
        assert d_peak <= 1e-8
    # the grain really bounced (not stuck, chi = 0.34 < chi_c1 = 0.5, eq. 31) off
    # the wall, with e well below 1 (plasticity, damping)
    e = wall[-1, 2] / v
    assert 0.1 < e < 0.5 and wall[:, 3].max() > 0
    print(f"e = {e:.5f}; ratio of the differences {diffs[1e4] / diffs[1e5]:.4f}")
    assert diffs[1e4] / diffs[1e5] == pytest.approx(10.0, rel=0.1)


# ============================================== 2. zplane = region plane
def oblique_spin_track(tmp_path, wall):
    """A grain thrown obliquely with spin onto a floor at z = 0, friction, damping
    and jump-in adhesion on; rows (step, x y z vx vy vz wx wy wz)."""
    law = f"{LAW} damping 5e-3 adhesion jumpin 5e-6 100 tangential 80 0.3 1e-3"
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, A + 1e-6), (0.08, -0.03, -0.12), (40.0, 25.0, -15.0))
    walls = {"zplane": "zplane 0 NULL", "plane": "region r", "block": "region r"}
    if wall == "plane":
        text += "region r plane 0 0 0 0 0 1 side in\n"
    elif wall == "block":
        text += "region r block -0.02 0.02 -0.02 0.02 0 0.02 side in\n"
    text += f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} {walls[wall]}\n"
    text += f"timestep {TC_KP / 200!r}\n" + SPIN
    path = tmp_path / f"spin_{wall}.txt"
    text += record(path, "x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]",
                   "c_spin[1]", "c_spin[2]", "c_spin[3]") + "run 1500\n"
    run_in_process(text)
    return load(path)


def test_zplane_and_region_plane_give_the_same_trajectory(tmp_path):
    """The same floor as ``zplane 0 NULL``, as ``region plane 0 0 0 0 0 1`` and as
    the bottom face of ``region block``: the distance, normal and (zero) wall
    velocity are the same numbers, so the trajectory of an oblique, spinning
    impact with friction, damping and jump-in adhesion must agree to round-off
    (docs/model.md sec. 11: one law for every wall geometry).  Tolerance 1e-12 of
    the scale (a for positions, the impact speed for velocities, its spin for
    omega): a handful of ulps grown over 1500 steps; any difference in the
    contact (a history slot, a normal, a curvature) is a force error of
    order the force itself.  Measured: bitwise equal."""
    ref = oblique_spin_track(tmp_path, "zplane")
    scale = np.array([A] * 3 + [0.15] * 3 + [50.0] * 3)
    for wall in ("plane", "block"):
        other = oblique_spin_track(tmp_path, wall)
        assert other.shape == ref.shape
        diff = np.abs(other[:, 1:] - ref[:, 1:]) / scale
        print(f"\n{wall} vs zplane: max difference {diff.max():.3g} of the scale")
        assert diff.max() <= 1e-12
    # friction acted: spin and tangential velocity changed by a lot; it bounced
    assert np.abs(ref[-1, 7:9] - ref[0, 7:9]).max() > 5.0
    assert abs(ref[-1, 4] - ref[0, 4]) > 0.01
    assert ref[-1, 6] > 0.0


# ============================================== 3. sliding on a sheared wall
def test_sliding_on_a_sheared_wall_sits_on_the_adhesion_shifted_coulomb_limit(tmp_path):
    """A grain rests under gravity on ``zplane 0 NULL shear x V`` (V = 0.1 m/s),
    with reversible adhesion fa = 5e-5 N and friction mu = 0.4.  It starts at
    its static overlap on first loading, k1 delta - fa = m g, i.e.
    delta = (m g + fa) / k1 = 1.59e-6 m, at rest: the wall slides under it.

    docs/model.md sec. 10: while sliding, |f_t| = mu (f_hys + kc delta) with
    f_hys = k1 delta = m g + fa, i.e. f_t = mu (m g + fa)(1 + kc/k1) = 1.28e-4 N,
    twice the unshifted mu (m g + fa) and 2.9 times mu m g: the shift by fa
    and kc delta matters.  Checked each sliding step three ways:
    (1) |fx| of the grain (the only x force) against mu (f_n + fa + kc delta)
        with f_n = -f_w[3] (the fix's global vector: force on the wall) and
        delta = a - z from the geometry: 1e-12 relative (round-off of a
        handful of operations on forces of 1e-4 N);
    (2) against the closed form mu (m g + fa)(1 + kc/k1): 1e-9 relative (the
        grain is balanced to round-off: its z moves by < 1e-15 m);
    (3) f_w[1] = -fx (the force on the wall is the reaction), to round-off;
    and the kinematics: vx = f_t t / m (impulse) while sliding, and the slip
    v_x - a w_y - V, which grows at 3.5 f_t / m (solid sphere, I = 2/5 m a^2),
    ends at t_s = V m / (3.5 f_t) = 2.5 ms, after which |f_t| < limit (stick)."""
    fa, mu, V = 5e-5, 0.4, 0.1
    law = f"{LAW} adhesion reversible {fa!r} 100 tangential 100 {mu!r} 1e-3"
    delta0 = (M * G + fa) / K1
    dt = TC_KP / 100
    text = header((-0.05, 0.05, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, A - delta0))
    text += (f"fix 1 all nve/sphere\nfix g all gravity {G!r} vector 0 0 -1\n"
             f"fix w all wall/gran/luding {law} zplane 0 NULL shear x {V!r}\n"
             f"timestep {dt!r}\n" + SPIN)
    path = tmp_path / "slide.txt"
    text += record(path, "z[1]", "vx[1]", "fx[1]", "c_spin[2]", "f_w[1]", "f_w[3]", "f_w[7]",
                   "fz[1]") + "run 700\n"
    run_in_process(text)
    r = load(path)
    step, z, vx, fx, wy, fw1, fw3, ncont = r[:, :8].T
    t = step * dt
    f_closed = mu * (M * G + fa) * (1.0 + KC / K1)
    t_slide = V * M / (3.5 * f_closed)
    sliding = (step >= 5) & (t < 0.9 * t_slide)      # the spring first stretches (2 steps)
    assert sliding.sum() > 200
    delta = A - z
    limit = mu * (-fw3 + fa + KC * delta)
    d1 = np.abs(fx[sliding] - limit[sliding]).max() / f_closed
    d2 = np.abs(fx[sliding] - f_closed).max() / f_closed
    d3 = np.abs(fw1 + fx).max() / f_closed
    print(f"\nsliding: |fx - mu(f_n + fa + kc delta)| {d1:.3g}, |fx - closed form| {d2:.3g}, "
          f"|f_wall + fx| {d3:.3g} (relative to f_t = {f_closed:.4g} N); unshifted "
          f"mu f_n = {mu * M * G:.3g} N")
    assert np.all(fx[sliding] > 0.0)                   # dragged along +x, with the wall
    assert d1 <= 1e-12 and d2 <= 1e-9 and d3 <= 1e-12
    assert np.all(ncont == 1.0)
    assert abs(mu * -fw3[sliding].mean() - f_closed) > 0.5 * f_closed   # the shift matters
    # impulse: vx = f_t t / m (vx starts at 0; first steps below the limit: 2 dt slack)
    assert np.abs(vx[sliding] - f_closed * t[sliding] / M).max() <= f_closed * 2 * dt / M
    # the slip ends at t_s; afterwards the contact sticks below the limit
    slip = vx - A * wy - V
    stuck = np.flatnonzero(fx < (1.0 - 1e-6) * f_closed)
    t_stick = t[stuck[stuck > 5][0]]
    print(f"slip stops at {t_stick * 1e3:.4f} ms, closed form {t_slide * 1e3:.4f} ms")
    assert t_stick == pytest.approx(t_slide, rel=0.02)
    assert abs(slip[sliding][0] + V) < 0.05 * V


# ============================================== 4. ranks and newton
def write_data(path, x, v, radius, box, density=RHO):
    """A LAMMPS data file (atom_style sphere, one type) with exact numbers (repr)."""
    lines = ["mesocontact wall scene", "", f"{len(x)} atoms", "1 atom types", ""]
    lines += [f"{float(box[2 * k])!r} {float(box[2 * k + 1])!r} {a}lo {a}hi"
              for k, a in enumerate("xyz")]
    lines += ["", "Atoms # sphere", ""]
    lines += [f"{k + 1} 1 {float(2 * radius[k])!r} {density!r} "
              f"{float(x[k, 0])!r} {float(x[k, 1])!r} {float(x[k, 2])!r} 0 0 0"
              for k in range(len(x))]
    lines += ["", "Velocities", ""]
    lines += [f"{k + 1} {float(v[k, 0])!r} {float(v[k, 1])!r} {float(v[k, 2])!r} 0 0 0"
              for k in range(len(x))]
    path.write_text("\n".join(lines) + "\n")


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
    write_data(tmp_path / "data.box", x, v, radius, BOX_WALLS)
    ulp = v * (1.0 + 2.0**-52)
    write_data(tmp_path / "data.ulp", x, ulp, radius, BOX_WALLS)
    (tmp_path / "in.box").write_text(BOX_INPUT.format(law_floor=WALL_LAWS["floor"],
                                                      law_sides=WALL_LAWS["sides"]))
    return len(x)


def read_dump_frames(path):
    """{step: array} of a LAMMPS text dump."""
    frames = {}
    for blk in path.read_text().split("ITEM: TIMESTEP\n")[1:]:
        ls = blk.splitlines()
        n = int(ls[2])
        frames[int(ls[0])] = np.array([r.split() for r in ls[9:9 + n]], dtype=float)
    return frames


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
    variants = [("on", 1), ("off", 1), ("on", 2), ("off", 2)]
    t0 = time.perf_counter()
    for newt, nproc in variants + [("ulp", 1)]:
        data = "data.ulp" if newt == "ulp" else "data.box"
        extra = ["-var", "every", "20"] if (newt, nproc) == ("on", 2) else []
        out = run_lmp(["-in", "in.box", "-var", "newt", "on" if newt == "ulp" else newt,
                       "-var", "data", data, "-var", "nsteps", "4000",
                       "-var", "tag", f"{newt}.{nproc}"] + extra, tmp_path, nproc)
        if nproc == 2:
            assert "2 by 1 by 1 MPI processor grid" in out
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
    for newt, nproc in variants[1:]:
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


# ============================================== 5. restart
RESTART_LAW = f"{LAW} damping 2e-3 adhesion jumpin 2e-4 4 tangential 80 0.4 1e-3"
RESTART_FIXES = f"""\
comm_modify vel yes
neighbor 2e-4 bin
variable zlo equal 1e-6*sin(2*PI*step*dt/2e-3)
fix 1 all nve/sphere
fix g all gravity 9.81 vector 0 0 -1
fix {{p}}floor all wall/gran/luding {RESTART_LAW} zplane v_zlo NULL contacts
fix {{p}}sides all wall/gran/luding {RESTART_LAW} xplane -0.006 0.006 wiggle x 5e-6 2e-3 contacts
fix {{p}}ys all wall/gran/luding {RESTART_LAW} yplane -0.004 0.004 shear x 0.05 contacts
"""
CONTACTS = ("write_dump all custom {} id f_{p}floor[*] f_{p}sides[*] f_{p}ys[*] "
            "modify format float %.17g sort id\n")


def restart_scene():
    """14 grains that never touch each other (no pair style: the wall history
    alone is tested): 6 sliding and spinning on the oscillating floor, placed
    at their static overlap (m g + fa)/k1; 8 thrown at 0.3 m/s (chi = 0.73,
    inside the sticking window of eqs. 31/35) at the wiggling x walls and the
    shearing y walls, where they stick and slide down under gravity."""
    text = header((-0.006, 0.006, -0.004, 0.004, -0.001, 0.01))
    overlap = (M * G + 2e-4) / K1
    k = 0
    for i in range(6):
        k += 1
        text += grain(k, (-0.0045 + 1.8e-3 * i, -0.0015 + 6e-4 * (i % 3), A - overlap),
                      (0.03 * (-1) ** i, 0.02, 0.0), (20.0, -30.0 * (-1) ** i, 5.0))
    for i in range(8):
        k += 1
        sx, sy = (-1) ** i, (-1) ** (i // 2)
        x = sx * (0.006 - 1.1 * A) if i < 4 else sx * 0.003
        y = 0.0 if i < 4 else sy * (0.004 - 1.1 * A)
        v = (0.3 * sx, 0.0, 0.0) if i < 4 else (0.02 * sx, 0.3 * sy, 0.0)
        text += grain(k, (x, y, 3e-3 + 2.5e-3 * (i % 2)), v, (0.0, 0.0, 10.0 * sx))
    return text


@pytest.mark.slow
def test_restart_in_the_middle_of_wall_contacts_continues_exactly(tmp_path):
    """``run N; write_restart`` and a fresh ``lmp`` that reads it, redefines the
    fixes with the same IDs and runs M steps must continue exactly what one
    process does with ``run N; run M`` (each run's setup re-evaluates forces,
    so the split is the reference): the restart file holds, per grain and
    wall side, dmax, touched and xi (docs/model.md sec. 3), and the wiggle
    phase origin.  Walls: a floor whose height is a ``v_`` variable, x walls
    that wiggle along their normal, y walls that shear; friction, damping and
    jump-in adhesion, so every history slot is in use.  N = 600 (grains on the
    floor, in contact with the side walls), M = 600.

    Expected bitwise (tolerance 1e-15 of the scale); the per-grain contact
    arrays (delta dmax k2 branch fn of each fix) right after the restart
    equal those of the split run.  Control: the same restart with fixes of
    other IDs (history not restored) must differ by more than 1e-6 of the
    scale - the history matters."""
    scene = restart_scene()
    n, m = 600, 600
    dt = TC_KP / 100
    state = dump_state("{}")
    (tmp_path / "in.split").write_text(
        scene + RESTART_FIXES.format(p="") + f"timestep {dt!r}\nrun {n}\nrun 0\n"
        + CONTACTS.format("contacts.split", p="") + f"run {m}\n" + state.format("final.split"))
    (tmp_path / "in.write").write_text(
        scene + RESTART_FIXES.format(p="") + f"timestep {dt!r}\nrun {n}\n"
        "write_restart walls.restart\n")
    for p, tag in (("", "read"), ("x", "control")):
        (tmp_path / f"in.{tag}").write_text(
            "units si\natom_style sphere\nread_restart walls.restart\n"
            + RESTART_FIXES.format(p=p) + "run 0\n" + CONTACTS.format(f"contacts.{tag}", p=p)
            + f"run {m}\n" + state.format(f"final.{tag}"))
    for tag in ("split", "write", "read", "control"):
        run_lmp(["-in", f"in.{tag}"], tmp_path)

    split, read, control = (read_state(tmp_path / f"final.{t}") for t in ("split", "read",
                                                                           "control"))
    scale = np.array([1.0] + [A] * 3 + [0.1] * 3 + [30.0] * 3)
    d_read = np.abs((read - split) / scale).max()
    d_control = np.abs((control - split) / scale).max()
    c_split, c_read = (read_state(tmp_path / f"contacts.{t}") for t in ("split", "read"))
    branches = c_split[:, 4::5]
    print(f"\nrestart vs split run: {d_read:.3g} of the scale (control without history "
          f"{d_control:.3g}); wall contacts at the restart: branch codes "
          f"{sorted(set(branches[branches > 0].astype(int)))}, "
          f"{np.count_nonzero(branches > 0)} in range")
    # at the restart, grains touch the floor and the side walls
    assert np.count_nonzero(c_split[:, 4] > 0) >= 5            # floor
    assert np.count_nonzero(c_split[:, 9] > 0) >= 2            # x sides
    assert np.count_nonzero(c_split[:, 14] > 0) >= 2           # y sides
    assert np.array_equal(c_read, c_split)
    assert d_read <= 1e-15
    assert d_control > 1e-6



@pytest.mark.mpi
def test_restart_written_on_two_ranks_continues_on_one_and_back(tmp_path):
    """The per-grain wall history in a restart file does not depend on the
    ranks that wrote it: the scene of the previous test written by ``mpirun
    -np 2`` (``processors 2 1 1``: the grains at the two x walls live on
    different ranks) and continued on one rank, and written on one rank and
    continued on two, must equal the one-rank split run bitwise (no pair
    style: each grain's force depends on its own state only)."""
    scene = restart_scene()
    n, m = 600, 300
    dt = TC_KP / 100
    procs = "processors * 1 1\n"
    (tmp_path / "in.split").write_text(
        scene + RESTART_FIXES.format(p="") + f"timestep {dt!r}\nrun {n}\nrun {m}\n"
        + dump_state("final.split"))
    (tmp_path / "in.write").write_text(
        procs + scene + RESTART_FIXES.format(p="") + f"timestep {dt!r}\nrun {n}\n"
        "write_restart walls.${w}.restart\n")
    (tmp_path / "in.read").write_text(
        "units si\natom_style sphere\nread_restart walls.${w}.restart\n"
        + RESTART_FIXES.format(p="") + f"run {m}\n" + dump_state("final.${w}"))
    run_lmp(["-in", "in.split"], tmp_path)
    for writer, reader in ((2, 1), (1, 2)):
        tag = f"{writer}to{reader}"
        out = run_lmp(["-in", "in.write", "-var", "w", tag], tmp_path, writer)
        assert writer == 1 or "2 by 1 by 1 MPI processor grid" in out
        run_lmp(["-in", "in.read", "-var", "w", tag], tmp_path, reader)
    split = read_state(tmp_path / "final.split")
    for tag in ("2to1", "1to2"):
        other = read_state(tmp_path / f"final.{tag}")
        print(f"\nrestart {tag} ranks vs one-rank split run: max difference "
              f"{np.abs(other - split).max():.3g}")
        assert np.array_equal(other, split)

REGION_RESTART_FIXES = f"""\
comm_modify vel yes
variable rx equal 0.05*step*dt
variable rz equal 2e-6*sin(2*PI*step*dt/2e-3)
region floor plane 0 0 0 0 0 1 side in move v_rx NULL v_rz
fix 1 all nve/sphere
fix g all gravity 9.81 vector 0 0 -1
fix {{p}}w all wall/gran/luding {RESTART_LAW} region floor contacts
"""
CONTACTS_R = "write_dump all custom {} id f_{p}w[*] modify format float %.17g sort id\n"


def test_restart_on_a_moving_region_wall_continues_exactly(tmp_path):
    """As the previous test for a ``region plane`` that moves (``move v_rx NULL
    v_rz``: sliding along x at 0.05 m/s under the grains and oscillating
    along its normal), grains resting and spinning on it: the fix's restart
    holds the region's motion state, so the restarted run's setup sees the
    same region velocity (the region's finite difference over a step, which
    enters damping and friction) as the split run's.  Expected bitwise (1e-15
    of the scale), and the contact arrays after read_restart equal."""
    text = header((-0.006, 0.006, -0.004, 0.004, -0.001, 0.01))
    overlap = (M * G + 2e-4) / K1
    for k in range(1, 5):
        text += grain(k, (-0.004 + 2.5e-3 * k, 0.0, A - overlap), (0.0, 0.01 * k, 0.0),
                      (5.0 * k, 0.0, 0.0))
    n, m = 500, 300
    dt = TC_KP / 100
    state = dump_state("{}")
    (tmp_path / "in.split").write_text(
        text + REGION_RESTART_FIXES.format(p="") + f"timestep {dt!r}\nrun {n}\nrun 0\n"
        + CONTACTS_R.format("contacts.split", p="") + f"run {m}\n" + state.format("final.split"))
    (tmp_path / "in.write").write_text(
        text + REGION_RESTART_FIXES.format(p="") + f"timestep {dt!r}\nrun {n}\n"
        "write_restart walls.restart\n")
    (tmp_path / "in.read").write_text(
        "units si\natom_style sphere\nread_restart walls.restart\n"
        + REGION_RESTART_FIXES.format(p="") + "run 0\n" + CONTACTS_R.format("contacts.read", p="")
        + f"run {m}\n" + state.format("final.read"))
    for tag in ("split", "write", "read"):
        run_lmp(["-in", f"in.{tag}"], tmp_path)
    split, read = (read_state(tmp_path / f"final.{t}") for t in ("split", "read"))
    c_split, c_read = (read_state(tmp_path / f"contacts.{t}") for t in ("split", "read"))
    scale = np.array([1.0] + [A] * 3 + [0.1] * 3 + [30.0] * 3)
    d_read = np.abs((read - split) / scale).max()
    d_contacts = np.abs(c_read - c_split).max()
    print(f"\nmoving region: restart vs split run {d_read:.3g} of the scale; contact arrays "
          f"after read_restart differ by {d_contacts:.3g}")
    assert np.all(c_split[:, 4] > 0)            # every grain on the region wall at the restart
    assert np.array_equal(c_read, c_split)
    assert d_read <= 1e-15



# ============================================== 6. energy
def bounce_energy(tmp_path, law, dt, t_end, v0=0.2, tag=""):
    """A grain bouncing between zplane 0 and H (gap 0.5 mm) at v0 along z (and a
    little along x); rows (step, ke, pe) with the fix's energy in pe."""
    H = 2 * A + 5e-4
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, H + 1e-3))
    text += grain(1, (0.0, 0.0, H / 2), (0.01, 0.0, v0))
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 {H!r}\n"
             "fix_modify w energy yes\ncompute ke all ke\n"
             f"timestep {dt!r}\nthermo_modify norm no\n")
    path = tmp_path / f"energy{tag}_{dt:.6g}.txt"
    text += record(path, "c_ke", "pe", "f_w[7]") + f"run {int(round(t_end / dt))}\n"
    run_in_process(text)
    return load(path)


def test_elastic_wall_conserves_energy_to_second_order_in_dt(tmp_path):
    """docs/model.md sec. 7: with kp == k1, no damping, no adhesion, no friction
    the wall contact is a linear spring and ke + pe (``fix_modify energy
    yes`` puts 0.5 k1 delta^2 into pe) is conserved by velocity Verlet to
    O(dt^2): the largest relative deviation falls 4x when dt halves
    (accepted 3.5 to 4.5: the leading term is (omega dt)^2 / 8 at the
    deepest point; the phase of the first step in contact adds an
    O(dt^3) wobble).  Six bounces in 20 ms.  Measured: 2.5e-4 at t_c/100,
    ratio 4.07."""
    law = "100 100 0 0.05"
    tc = math.pi * math.sqrt(M / K1)
    dev = []
    for dt in (tc / 100, tc / 200):
        r = bounce_energy(tmp_path, law, dt, 0.02)
        e = r[:, 1] + r[:, 2]
        dev.append(np.abs(e - e[0]).max() / e[0])
        bounces = np.count_nonzero(np.diff((r[:, 3] > 0).astype(int)) == 1)
        assert bounces >= 6 and r[:, 2].max() > 0.3 * e[0]   # real contacts, deep ones
    print(f"\nelastic wall: max |dE|/E {dev[0]:.3g} (dt = t_c/100), {dev[1]:.3g} (t_c/200), "
          f"ratio {dev[0] / dev[1]:.3f}")
    assert dev[0] < 1e-3
    assert 3.5 < dev[0] / dev[1] < 4.5


def test_plastic_adhesive_wall_never_gains_energy_beyond_second_order(tmp_path):
    """docs/model.md sec. 7: with plasticity (kp = 5 k1), a tensile branch
    (kc = 20 N/m: beta = 0.2 < beta* = 1/3, so it never sticks, eq. 39) and
    reversible adhesion (fa = 2e-5 N over 5e-5 m) the recoverable energy in pe
    plus ke can only fall, up to the O(dt^2) Verlet fluctuation.  Impact at
    0.6 m/s (chi = 1.46: beyond the plastic limit, the kp branch is used).
    The largest rise above the running minimum must stay below the elastic
    fluctuation on the stiffest branch, 2 (omega_p dt)^2/8 E0 with
    omega_p = sqrt(kp/m) (the factor 2 over the leading (omega dt)^2/8 is
    what the elastic test above measures), and must fall ~4x (accepted > 3)
    when dt halves.  The grain dissipates (E falls below 0.8 E0) but keeps
    bouncing.  Measured: rise 1.3e-4 E0 (bound 2.5e-4 E0) at t_c(kp)/100,
    ratio 4.00; 4 bounces."""
    law = "100 500 20 0.05 adhesion reversible 2e-5 0.4"
    V0 = 0.6
    tc = math.pi * math.sqrt(M / KP)
    rises = []
    for dt in (tc / 100, tc / 200):
        r = bounce_energy(tmp_path, law, dt, 0.02, v0=V0, tag="plastic")
        e = r[:, 1] + r[:, 2]
        rise = (e - np.minimum.accumulate(e)).max()
        bound = 2.0 * (math.sqrt(KP / M) * dt) ** 2 / 8.0 * e[0]
        rises.append(rise)
        bounces = np.count_nonzero(np.diff((r[:, 3] > 0).astype(int)) == 1)
        print(f"\nplastic, adhesive wall, dt = t_c(kp)/{tc / dt:.0f}: largest rise "
              f"{rise / e[0]:.3g} E0, bound {bound / e[0]:.3g} E0; E_end {e[-1] / e[0]:.3f} E0; "
              f"{bounces} bounces")
        assert rise <= bound
        assert e[-1] < 0.8 * e[0] and bounces >= 3
    print(f"ratio of the rises {rises[0] / rises[1]:.3f}")
    assert rises[0] / rises[1] > 3.0


# ============================================== 7. outputs
def test_global_vector_is_minus_the_sum_of_wall_forces_on_the_grains(tmp_path):
    """The fix's global vector is the force the grains exert on the lo wall
    (1-3) and the hi wall (4-6), and the number of contacts (7).  Newton's
    third law: it must equal minus the sum of the wall forces on the grains
    touching each side, and the count must equal the grains with delta > 0 by
    geometry.  Six grains (no pair style, no gravity: the wall is the only
    force), three thrown obliquely with spin at each wall of ``zplane 0 H``,
    friction and jump-in adhesion on, so all three components are nonzero.
    Tolerance 1e-12 of the largest force: a sum of six terms in another order."""
    law = f"{LAW} damping 5e-3 adhesion jumpin 1e-5 1 tangential 80 0.4 0"
    H = 6e-3
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, H + 1e-3))
    for k in range(6):
        lo = k < 3
        z = (A + 2e-5 * (k + 1)) if lo else H - A - 2e-5 * (k - 2)
        vz = -0.1 * (1 + 0.3 * k) if lo else 0.1 * (1 + 0.2 * k)
        text += grain(k + 1, (-0.006 + 2.5e-3 * k, 0.001 * (k - 3), z),
                      (0.03 * (k - 2), -0.02 * k, vz), (30.0 * (k - 3), 10.0, -5.0 * k))
    mid = H / 2
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 {H!r}\n"
             f"timestep {TC_KP / 100!r}\n")
    for side, cond in (("lo", f"(z<{mid!r})"), ("hi", f"(z>{mid!r})")):
        for c in "xyz":
            text += f"variable f{c}{side} atom f{c}*{cond}\n"
    text += (f"variable touching atom (z<radius)+({H!r}-z<radius)\n"
             "compute s all reduce sum v_fxlo v_fylo v_fzlo v_fxhi v_fyhi v_fzhi v_touching\n")
    path = tmp_path / "tally.txt"
    text += record(path, *[f"f_w[{k}]" for k in range(1, 8)],
                   *[f"c_s[{k}]" for k in range(1, 8)]) + "run 800\n"
    run_in_process(text)
    r = load(path)
    fixv, sums = r[:, 1:8], r[:, 8:15]
    fmax = np.abs(sums[:, :6]).max()
    d = np.abs(fixv[:, :6] + sums[:, :6]).max() / fmax
    print(f"\nglobal vector + sum of wall forces: {d:.3g} of the largest force {fmax:.3g} N; "
          f"up to {int(fixv[:, 6].max())} contacts")
    assert d <= 1e-12
    assert np.array_equal(fixv[:, 6], sums[:, 6])
    # every component was exercised, on both walls, with several contacts at once
    assert np.all(np.abs(fixv[:, :6]).max(axis=0) > 1e-4 * fmax)
    assert fixv[:, 6].max() >= 3


@pytest.mark.parametrize("adhesion, order", [("reversible", [0, 4, 1, 2, 3, 4, 0]),
                                             ("jumpin", [0, 1, 2, 3, 4, 0])])
def test_per_atom_contacts_array_follows_the_branches_of_the_law(tmp_path, adhesion, order):
    """``contacts``: per grain delta dmax k2 branch fn of its wall contact.  A
    reference grain hits the floor at chi = 0.3 with reversible or jump-in
    adhesion (fa = 1e-5 N, kca = 1 N/m: range 1e-5 m), no damping.  Each step,
    against docs/model.md secs. 4-5 written out here (a12 = 2a,
    delta_p = kp/(kp-k1) phi_f a12):
      delta = a - z (geometry) within the range (beyond it the row is 0),
      and fn = fz (the only force on the grain);
      branch 0 beyond the range (fn = 0) and, with jump-in, in the range
      before the first contact (fn = 0: not yet touched, sec. 5), 4 in the
      range before (reversible) and after contact (fn = -fa - kca delta),
      1 on first loading (dmax = delta,
      fn = k1 delta - fa), 2 on unloading (dmax the peak overlap, k2 = k1 +
      (kp-k1) dmax/delta_p, fn = k2 (delta - delta0) - fa, delta0 =
      (1 - k1/k2) dmax), 3 on the tensile branch (fn = -kc delta - fa, dmax
      lowered to (delta + sqrt(delta^2 + 4 delta delta_p (k1+kc)/(kp-k1)))/2);
      visited in the order 0 4 1 2 3 4 0 (reversible), 0 1 2 3 4 0 (jump-in).
    Tolerance 1e-12 of the force scale k1 dmax (a few roundings), 1e-9 of
    dmax for the tensile dmax (a square root of nearly cancelling terms)."""
    fa, kca = 1e-5, 1.0
    law = f"{LAW} adhesion {adhesion} {fa!r} {kca!r}"
    a12 = 2 * A
    delta_p = KP / (KP - K1) * PHI_F * a12
    v = 0.3 * v_p(a12)
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, A + fa / kca + 3 * v * TC_KP / 400), (0.0, 0.0, -v))
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 NULL contacts\n"
             f"timestep {TC_KP / 400!r}\n"
             "compute c all reduce sum f_w[1] f_w[2] f_w[3] f_w[4] f_w[5]\n")
    path = tmp_path / "contacts.txt"
    text += record(path, "z[1]", "fz[1]", *[f"c_c[{k}]" for k in range(1, 6)]) + "run 2000\n"
    run_in_process(text)
    r = load(path)
    z, fz, delta, dmax, k2, branch, fn = r[:, 1:8].T
    scale = K1 * dmax.max()
    reach = (A - z) > -fa / kca          # beyond the range the row is all zeros
    assert np.all(r[~reach, 3:8] == 0.0)
    assert np.abs(delta[reach] - (A - z[reach])).max() <= 1e-12 * A
    assert np.abs(fn - fz).max() <= 1e-12 * scale
    visited = [int(branch[0])] + [int(b) for b0, b in zip(branch[:-1], branch[1:]) if b != b0]
    print(f"\nbranches visited: {visited}; peak overlap {dmax.max():.4g} m "
          f"(delta_p = {delta_p:.4g} m)")
    assert visited == order
    b0, b1, b2, b3, b4 = (branch == k for k in range(5))
    first_contact = np.flatnonzero(b1)[0]
    before = np.arange(len(z)) < first_contact
    assert np.all(fn[b0] == 0.0)
    if adhesion == "reversible":
        assert np.all((A - z)[b0] <= -fa / kca)
    else:   # untouched in the range: no force; afterwards branch 0 only beyond it
        assert np.count_nonzero(b0 & before & reach) >= 3
        assert np.all((A - z)[b0 & ~before] <= -fa / kca)
    assert np.all((delta[b4] > -fa / kca) & (delta[b4] <= 0.0))
    assert np.abs(fn[b4] - (-fa - kca * delta[b4])).max() <= 1e-12 * scale
    assert np.array_equal(dmax[b1], delta[b1])
    assert np.abs(fn[b1] - (K1 * delta[b1] - fa)).max() <= 1e-12 * scale
    assert np.abs(k2[b1] - (K1 + (KP - K1) * delta[b1] / delta_p)).max() <= 1e-12 * KP
    peak = delta.max()
    assert np.all(dmax[b2] == peak)
    k2_closed = K1 + (KP - K1) * min(peak, delta_p) / delta_p
    assert np.abs(k2[b2] - k2_closed).max() <= 1e-12 * KP
    delta0 = (1.0 - K1 / k2_closed) * peak
    assert np.abs(fn[b2] - (k2_closed * (delta[b2] - delta0) - fa)).max() <= 1e-12 * scale
    assert np.abs(fn[b3] - (-KC * delta[b3] - fa)).max() <= 1e-12 * scale
    d3 = delta[b3]
    dmax3 = (d3 + np.sqrt(d3**2 + 4 * d3 * delta_p * (K1 + KC) / (KP - K1))) / 2
    assert np.abs(dmax[b3] - dmax3).max() <= 1e-9 * peak
    assert b3.sum() >= 10 and b2.sum() >= 10


def test_wall_virial_adds_the_contact_virial_to_the_pressure():
    """``fix_modify w virial yes`` adds the wall contacts' virial to ``press``:
    for a contact it is f (x) d, d = dist n the vector from the contact point
    on the wall to the grain's centre (the pair virial with the wall's contact
    point as the partner).  Static configuration: grain 1 pressed onto the
    floor z = 0 and grain 2 onto the ceiling z = H by fix addforce F = 1 mN,
    each at its first-loading equilibrium overlap F/k1 (at rest, ``run 0``):
    W_zz = F z1 + F (H - z2), W_xx = W_yy = 0, so press = W_zz / (3 V),
    pzz = W_zz / V (SI: nktv2p = 1; the grains are at rest: no kinetic
    part).  The per-atom virial (``compute stress/atom``, the negative
    per-atom pressure times volume) sums to -W.  Without ``virial yes``:
    press = 0 and no per-atom stress.  Tolerance 1e-12 relative (the force
    is F to round-off)."""
    F, H = 1e-3, 5e-3
    box = (-0.01, 0.01, -0.01, 0.01, -1e-3, H + 1e-3)
    V = 0.02 * 0.02 * (H + 2e-3)
    z1, z2 = A - F / K1, H - A + F / K1
    text = header(box) + grain(1, (0.0, 0.0, z1)) + grain(2, (0.005, 0.0, z2))
    text += ("group g1 id 1\ngroup g2 id 2\n"
             f"fix p1 g1 addforce 0 0 {-F!r}\nfix p2 g2 addforce 0 0 {F!r}\n"
             f"fix 1 all nve/sphere\nfix w all wall/gran/luding {LAW} zplane 0 {H!r}\n"
             f"timestep {TC_KP / 100!r}\n"
             "compute sa all stress/atom NULL virial\n"
             "compute ssum all reduce sum c_sa[1] c_sa[2] c_sa[3]\n"
             "thermo_style custom step press pxx pyy pzz f_w[3] f_w[6] c_ssum[1] c_ssum[2] "
             "c_ssum[3]\n")
    values = {}
    for flag in ("no", "yes"):
        lmp = open_lammps()
        try:
            lmp.commands_string(text + f"fix_modify w virial {flag}\nrun 0\n")
            values[flag] = {k: lmp.get_thermo(k) for k in ("press", "pxx", "pyy", "pzz")}
            # the vector as computed for the thermo output of the setup
            stress = list(lmp.numpy.extract_compute("ssum", 0, 1))
            if flag == "no":
                assert stress == [0.0, 0.0, 0.0]
            fw = (lmp.numpy.extract_fix("w", 0, 1, 2), lmp.numpy.extract_fix("w", 0, 1, 5))
        finally:
            lmp.close()
    # the grains are balanced: the walls push with F
    assert fw[0] == pytest.approx(-F, rel=1e-12) and fw[1] == pytest.approx(F, rel=1e-12)
    w_zz = F * z1 + F * (H - z2)
    print(f"\nvirial yes: press {values['yes']['press']:.6g} Pa, expected {w_zz / (3 * V):.6g}; "
          f"virial no: press {values['no']['press']:.3g}")
    assert values["yes"]["pzz"] == pytest.approx(w_zz / V, rel=1e-12)
    assert values["yes"]["press"] == pytest.approx(w_zz / (3 * V), rel=1e-12)
    assert values["yes"]["pxx"] == 0.0 and values["yes"]["pyy"] == 0.0
    assert values["no"] == {"press": 0.0, "pxx": 0.0, "pyy": 0.0, "pzz": 0.0}
    assert stress[2] == pytest.approx(-w_zz, rel=1e-12) and stress[:2] == [0.0, 0.0]


# ============================================== 8. time step warning
DT_WARNING = re.compile(r"WARNING: fix wall/gran/luding: timestep (\S+) exceeds 1/20 of the "
                        r"shortest wall contact time (\S+) .*?recommended timestep <= (\S+)")


def timestep_screen(tmp_path, law, dt, radius2=A):
    """Screen output of a short lmp run with two grains on the floor, radii A, radius2."""
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (-0.003, 0.0, 0.99 * A)) + grain(2, (0.003, 0.0, 0.99 * radius2), a=radius2)
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 NULL\n"
             f"timestep {dt!r}\nrun 10\n")
    (tmp_path / "in.dt").write_text(text)
    out = run_lmp(["-in", "in.dt"], tmp_path)
    return [tuple(float(g) for g in m.groups()) for m in DT_WARNING.finditer(out)]


def test_unsafe_time_step_for_a_wall_contact_warns_naming_the_fix(tmp_path):
    """The shortest contact time of a wall contact (docs/model.md sec. 14.1) has
    mr = m_i (sec. 11) of the lightest grain: t_min = pi sqrt(m / kp) =
    4.69e-4 s for the reference law (twice the grains' mr, so sqrt 2 longer
    than between two grains), and with friction also pi sqrt(m / (3.5 kt))
    (tangential mass 2/7 m).  A step above t_min/20 warns once, naming ``fix
    wall/gran/luding`` and recommending t_min/50; below it is silent.  The
    printed numbers have 6 digits: rel 1e-5."""
    found = timestep_screen(tmp_path, LAW, 1.05 * TC_KP / 20)
    assert len(found) == 1, found
    dt_w, tmin, rec = found[0]
    assert dt_w == pytest.approx(1.05 * TC_KP / 20, rel=1e-5)
    assert tmin == pytest.approx(TC_KP, rel=1e-5)
    assert rec == pytest.approx(TC_KP / 50, rel=1e-5)
    assert timestep_screen(tmp_path, LAW, 0.95 * TC_KP / 20) == []
    # the lightest grain sets it: grain 2 twice as large (8x heavier) changes nothing
    found = timestep_screen(tmp_path, LAW, 1.05 * TC_KP / 20, radius2=2 * A)
    assert len(found) == 1 and found[0][1] == pytest.approx(TC_KP, rel=1e-5)
    # friction: kt = 400 N/m gives pi sqrt(m / 1400) = 2.80e-4 s < t_c(kp)
    t_fric = math.pi * math.sqrt(M / (3.5 * 400.0))
    found = timestep_screen(tmp_path, f"{LAW} tangential 400 0.5 0", TC_KP / 30)
    assert len(found) == 1 and found[0][1] == pytest.approx(t_fric, rel=1e-5)


# ============================================== 9. input errors
ERROR_BOX = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01)) + grain(1, (0.0, 0.0, 0.0))


def lammps_error(commands, preamble=ERROR_BOX):
    """The message of the LAMMPS error the commands raise (in process): its first
    line only (LAMMPS appends the offending input line, which names everything)."""
    lmp = open_lammps()
    try:
        lmp.commands_string(preamble)
        with pytest.raises(Exception) as err:
            lmp.commands_string(commands)
        message = str(err.value).split("\n")[0]
        assert message.startswith("ERROR"), message
        return message
    finally:
        lmp.close()


WALL = f"fix w all wall/gran/luding {LAW}"


STYLES = "xplane, yplane, zplane, zcylinder or region"
PLANE_R = "region r plane 0 0 0 0 0 1\n"
BAD_ARGUMENTS = [   # id, commands, pieces the first line of the error must hold
    # the wall style
    ("unknown style", f"{WALL} wplane 0 NULL", ["wplane", STYLES]),
    ("no style", f"{WALL}", ["no wall style", STYLES]),
    ("missing region", f"{WALL} region nothere", ["region 'nothere' does not exist"]),
    ("region without ID", f"{WALL} region", ["region needs a region ID"]),
    ("one position", f"{WALL} zplane 0", ["zplane needs two positions"]),
    ("bad position", f"{WALL} zplane abc NULL",
     ["zplane lo", "'abc'", "a number, NULL or v_name"]),
    ("lo > hi", f"{WALL} zplane 0.005 0.001", ["zplane lo (0.005) must be < hi (0.001)"]),
    ("lo == hi", f"{WALL} zplane 0.001 0.001", ["zplane lo (0.001) must be < hi (0.001)"]),
    ("both NULL", f"{WALL} yplane NULL NULL", ["yplane lo and hi are both NULL"]),
    ("negative radius", f"{WALL} zcylinder -0.01", ["zcylinder radius (-0.01) must be > 0"]),
    ("zero radius", f"{WALL} zcylinder 0", ["zcylinder radius (0) must be > 0"]),
    ("no radius", f"{WALL} zcylinder", ["zcylinder needs its radius"]),
    ("radius below grain", f"{WALL} zcylinder 0.001\nrun 0",
     ["zcylinder radius (0.001)", "exceed the largest grain radius (0.0011)"]),
    ("radius equal grain", f"{WALL} zcylinder 0.0011\nrun 0",
     ["zcylinder radius (0.0011)", "exceed the largest grain radius (0.0011)"]),
    # keywords after the wall
    ("unknown keyword", f"{WALL} zplane 0 NULL frobnicate", ["unknown keyword 'frobnicate'"]),
    ("wiggle and shear", f"{WALL} zplane 0 NULL wiggle z 1e-4 0.01 shear x 0.1",
     ["wiggle or shear, not both"]),
    ("shear along normal", f"{WALL} zplane 0 NULL shear z 0.1", ["shear", "z is its normal"]),
    ("bad wiggle dim", f"{WALL} zplane 0 NULL wiggle q 1e-4 0.01",
     ["wiggle direction must be x, y or z", "'q'"]),
    ("zero period", f"{WALL} zplane 0 NULL wiggle z 1e-4 0", ["wiggle period (0) must be > 0"]),
    ("short wiggle", f"{WALL} zplane 0 NULL wiggle z 1e-4", ["wiggle needs dim amplitude period"]),
    ("short shear", f"{WALL} zplane 0 NULL shear x", ["shear needs dim vshear"]),
    ("cylinder wiggle x", f"{WALL} zcylinder 0.005 wiggle x 1e-4 0.01",
     ["zcylinder", "only wiggle along z"]),
    ("region wiggle", PLANE_R + f"{WALL} region r wiggle z 1e-4 0.01",
     ["region wall moves with the region", "not with wiggle or shear"]),
    ("region shear", PLANE_R + f"{WALL} region r shear x 0.1",
     ["region wall moves with the region", "not with wiggle or shear"]),
    # variables: checked at init
    ("unknown variable", f"{WALL} zplane v_nothere NULL\nrun 0",
     ["variable 'nothere' does not exist"]),
    ("atom variable", f"variable s atom x\n{WALL} zplane v_s NULL\nrun 0",
     ["variable 's' must be equal-style"]),
    ("variable lo > hi",
     f"variable lo equal 0.005\nvariable hi equal 0.001\n{WALL} zplane v_lo v_hi\nrun 0",
     ["lo (0.005)", "hi (0.001)"]),
]


@pytest.mark.parametrize("commands, expected", [c[1:] for c in BAD_ARGUMENTS],
                         ids=[c[0] for c in BAD_ARGUMENTS])
def test_bad_fix_arguments_are_errors_naming_parameter_value_and_rule(commands, expected):
    """Every bad argument is a LAMMPS ERROR that starts with the command's name
    and names the parameter, the value and the rule (never a crash, a NaN or
    a silent clamp; docs/model.md sec. 2)."""
    message = lammps_error(commands)
    assert FIX in message, message
    for piece in expected:
        assert piece in message, (piece, message)


def test_plane_wall_in_a_periodic_dimension_is_an_error():
    preamble = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01), boundary="p p f")
    for style in ("xplane -0.005 0.005", "yplane NULL 0.005"):
        message = lammps_error(f"{WALL} {style}", preamble)
        assert FIX in message and "periodic" in message and style[0] in message, message
    message = lammps_error(f"{WALL} zcylinder 0.005", preamble)
    assert FIX in message and "periodic" in message
    # a zplane in the non-periodic z is fine
    lmp = open_lammps()
    try:
        lmp.commands_string(preamble + f"{WALL} zplane -0.005 0.005\nrun 0\n")
    finally:
        lmp.close()


def test_atom_style_without_radius_is_an_error():
    preamble = "\n".join(["units si", "atom_style atomic", "region box block 0 1 0 1 0 1",
                          "create_box 1 box", "create_atoms 1 single 0.5 0.5 0.5", "mass 1 1",
                          ""])
    message = lammps_error(f"{WALL} zplane 0 NULL", preamble)
    assert FIX in message and "radius" in message and "atom_style sphere" in message, message


@pytest.mark.parametrize("words, fragment", [
    ("100 50 100 0.05", "kp (50) must be >= k1 (100)"),
    ("0 500 100 0.05", "k1 (0) must be > 0"),
    ("100 500 -1 0.05", "kc (-1) must be >= 0"),
    ("100 500 100 0", "phi_f (0) must be in (0, 1]"),
    ("100 500 100 1.5", "phi_f (1.5) must be in (0, 1]"),
    ("100 500 100 0.05 frobnicate 1", "unknown keyword 'frobnicate'"),
    ("100 500 100 0.05 damping -0.1", "damping gamma_n (-0.1) must be >= 0"),
    ("100 500 100 0.05 adhesion jumpin 1e-6 0", "adhesion kca (0) must be > 0"),
    ("100 500 100 0.05 adhesion sticky 1 1", "unknown adhesion mode 'sticky'"),
    ("100 500 100 0.05 unloading cubic", "unknown unloading rule 'cubic'"),
    ("100 500 100 0.05 tangential 0 0.5 0", "tangential kt (0) must be > 0"),
    ("100 500 100 0.05 damping 1 damping 2", "'damping' given twice"),
    ("100 abc 100 0.05", "kp must be a number, got 'abc'"),
])
def test_bad_coefficients_give_the_pair_coeff_message_under_the_fix_name(words, fragment):
    """The fix reads its coefficient words with pair_coeff's parser and rules
    (docs/model.md sec. 2): the message is pair_coeff's, word for word, with
    'fix wall/gran/luding' in place of 'pair_coeff gran/luding'."""
    fix_msg = lammps_error(f"fix w all wall/gran/luding {words} zplane 0 NULL")
    pair_msg = lammps_error(f"pair_style gran/luding\npair_coeff * * {words}")
    assert fragment in fix_msg and fragment in pair_msg, (fix_msg, pair_msg)

    def core(msg, name):
        text = msg.split(name + ": ", 1)[1]
        return re.sub(r"\s*\(src/[^)]*\)\s*$", "", text.split("\n")[0])
    assert core(fix_msg, FIX) == core(pair_msg, "pair_coeff gran/luding")


# ============================================== 10. zcylinder
@pytest.mark.parametrize("chi", [0.3, 2.0])
def test_grain_inside_a_cylinder_rebounds_with_the_concave_reduced_radius(tmp_path, chi):
    """docs/model.md sec. 11: inside ``zcylinder R`` the wall is concave,
    R_w = -R, a12 = 2 a R / (R - a) = 2.5 a for R = 5 a, mr = m.  A grain at
    the axis moving radially hits the side head-on; its e must be the
    paper's eq. 27 (chi < 1) / eqs. 28-29 (chi >= 1) at chi = v / v_p with
    v_p = sqrt(k1/m) kp/(kp-k1) phi_f a12 (eqs. 11-13), no damping, no
    adhesion (eta = 4, beta = 1).  chi = 0.3: e = 0.5000; chi = 2: e = 0.8165.
    The same impact speed with the plane's a12 = 2a would be chi' = 1.25 chi
    with e = 0.378 / 0.887: the curvature matters by 0.12 / 0.07.
    Tolerance 5e-5: the time discretisation error at dt = t_c(kp)/400
    measures 1e-6 (chi 0.3) and 3e-6 (chi 2) for both the cylinder and a
    plane at their own chi, and falls with dt."""
    R = 5 * A
    a12 = 2 * A * R / (R - A)
    v = chi * v_p(a12)
    dt = TC_KP / 400
    text = header((-R, R, -R, R, -1e-3, 1e-3))
    text += grain(1, (R - A - 2 * v * dt, 0.0, 0.0), (v, 0.0, 0.0))
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {LAW} zcylinder {R!r}\n"
             f"timestep {dt!r}\n")
    path = tmp_path / "cyl.txt"
    n = int(3 * math.pi * math.sqrt(M / K1) / dt)
    text += record(path, "vx[1]", "vy[1]", "f_w[4]", every=n) + f"run {n}\n"
    run_in_process(text)
    r = load(path)
    e = -r[-1, 1] / v
    e_cyl = closed_form_en(ETA, BETA, chi)
    e_plane = closed_form_en(ETA, BETA, chi * a12 / (2 * A))
    print(f"\nchi = {chi}: e = {e:.6f}, eq. 27/28 with a12 = 2aR/(R-a): {e_cyl:.6f}, "
          f"with the plane's a12: {e_plane:.6f}")
    assert r[-1, 3] == 0 and r[-1, 2] == 0.0      # left the wall, no sideways push
    assert e == pytest.approx(e_cyl, abs=5e-5)
    assert abs(e_cyl - e_plane) > 100 * 5e-5


# ============================================== 11. moving regions
def approach_track(tmp_path, moving, V=0.12):
    """Head-on impact along z with damping and reversible adhesion: a grain at
    rest under a region plane moving up at V (``move NULL NULL v_zw``,
    moving = True), or under ``zplane v_zw NULL`` (moving = "zplane"), or a
    grain moving down at V onto a fixed ``region plane`` (moving = False).
    Rows (step, z, vz, dmax); the grain starts 3 steps of travel outside the
    adhesion range."""
    law = f"{LAW} damping 5e-3 adhesion reversible 5e-6 1"
    dt = TC_KP / 400
    z0 = A + 5e-6 + 3 * V * dt
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, z0), (0.0, 0.0, 0.0 if moving else -V))
    style = "region p"
    if moving == "zplane":
        text += f"variable zw equal {V!r}*time\n"
        style = "zplane v_zw NULL"
    elif moving:
        text += (f"variable zw equal {V!r}*time\n"
                 "region p plane 0 0 0 0 0 1 side in move NULL NULL v_zw\n")
    else:
        text += "region p plane 0 0 0 0 0 1 side in\n"
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} {style} contacts\n"
             f"timestep {dt!r}\ncompute dm all reduce max f_w[2]\n")
    path = tmp_path / f"approach_{moving}.txt"
    text += record(path, "z[1]", "vz[1]", "c_dm") + "run 3000\n"
    run_in_process(text)
    return load(path), V


def test_region_plane_moving_onto_a_resting_grain_is_a_fixed_wall_impact(tmp_path):
    """Galilean invariance with the region's velocity (docs/model.md sec. 11:
    the wall's velocity enters vn): a region plane moving at V onto a grain
    at rest is the impact of a grain at V on a fixed plane; so is a ``zplane``
    whose lo is the variable V t (its velocity: the backward difference of
    the variable over the last step).  Damping makes
    the wall velocity matter (f_visc = gamma_n vn; with vn from the grain's
    velocity alone the moving case would lose 5e-3 * 0.12 N of damping).
    e = (vz_end - V) / V (moving) and vz_end / V (fixed); the same peak dmax
    and the same dmax at every step.  Tolerance 1e-9: the region's velocity
    is the finite difference (dz(n) - dz(n-1)) / dt of V n dt, exact to
    n eps relative (1e-13 here), positions carry V t eps = 1e-20 m against
    dmax ~ 4e-5 m."""
    fixed, V = approach_track(tmp_path, False)
    e_fixed = fixed[-1, 2] / V
    assert fixed[:, 3].max() > 0 and 0.1 < e_fixed < 0.9
    for kind in (True, "zplane"):
        moving, _ = approach_track(tmp_path, kind)
        e_moving = (moving[-1, 2] - V) / V
        d_series = np.abs(moving[:, 3] - fixed[:, 3]).max() / fixed[:, 3].max()
        name = "moving region" if kind is True else "zplane v_zw"
        print(f"\ne fixed wall {e_fixed:.9f}, {name} {e_moving:.9f}; dmax series differ by "
              f"{d_series:.3g} of the peak")
        assert e_moving == pytest.approx(e_fixed, abs=1e-9)
        assert moving[:, 3].max() == pytest.approx(fixed[:, 3].max(), rel=1e-9)
        assert d_series <= 1e-9


def conveyor_track(tmp_path, wall, runs, gap):
    """A grain under gravity on a floor sliding along x at V = 0.1 m/s: ``zplane
    0 NULL shear x V`` or a ``region plane`` with ``move v_xw NULL NULL``
    (x_w = V t); friction, damping, jump-in adhesion.  The grain starts at its
    static overlap (gap None) or ``gap`` above the floor at rest.  The run is
    split into ``runs`` equal runs.  Rows (step, x, z, vx, vz, wy)."""
    law = f"{LAW} damping 2e-3 adhesion jumpin 2e-5 1 tangential 100 0.4 1e-3"
    V, dt = 0.1, TC_KP / 100
    z0 = A - (M * G + 2e-5) / K1 if gap is None else A + gap
    text = header((-0.05, 0.05, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, z0))
    if wall == "region":
        text += (f"variable xw equal {V!r}*time\n"
                 "region p plane 0 0 0 0 0 1 side in move v_xw NULL NULL\n")
        style = "region p"
    else:
        style = f"zplane 0 NULL shear x {V!r}"
    text += (f"fix 1 all nve/sphere\nfix g all gravity {G!r} vector 0 0 -1\n"
             f"fix w all wall/gran/luding {law} {style}\ntimestep {dt!r}\n" + SPIN)
    path = tmp_path / f"conveyor_{wall}_{runs}_{gap}.txt"
    text += record(path, "x[1]", "z[1]", "vx[1]", "vz[1]", "c_spin[2]")
    text += f"run {600 // runs}\n" * runs
    run_in_process(text)
    r = load(path)
    _, first = np.unique(r[:, 0], return_index=True)   # each run's setup prints its step again
    return r[first]


@pytest.mark.parametrize("runs, gap", [(1, 1e-9), (3, None)],
                         ids=["one run, contact after step 0", "three runs, in contact"])
def test_region_plane_sliding_in_its_plane_is_a_sheared_zplane(tmp_path, runs, gap):
    """A region plane translating along x at V (``move v_xw NULL NULL``) is the
    same wall as ``zplane 0 NULL shear x V``: the region's velocity at the
    contact point enters v_t (docs/model.md sec. 11), so friction drags the
    grain the same way.  The trajectory (x, z, vx, vz, w_y) must agree to
    1e-10 of the scale (a, V, V/a): the region's velocity is a finite
    difference of V n dt, exact to ~n eps = 1e-13 relative.  Once with the
    grain landing after step 0 in one run (it falls 1 nm, 3 steps); once
    resting on the wall (at its static overlap) from
    step 0 with the run split in three, so each run's setup evaluates the
    wall force with the region's velocity too (the zplane's shear velocity
    is V at every setup)."""
    shear = conveyor_track(tmp_path, "zplane", runs, gap)
    region = conveyor_track(tmp_path, "region", runs, gap)
    assert shear.shape == region.shape == (601, 6)
    scale = np.array([A, A, 0.1, 0.1, 0.1 / A])
    diff = np.abs(region[:, 1:] - shear[:, 1:]) / scale
    worst = np.unravel_index(np.argmax(diff), diff.shape)
    print(f"\n{runs} run(s): region vs shear max difference {diff.max():.3g} of the scale "
          f"(column {'x z vx vz wy'.split()[worst[1]]}, step {int(shear[worst[0], 0])})")
    assert shear[-1, 3] > 0.01          # the floor dragged the grain
    assert diff.max() <= 1e-10


# ============================================== curved regions
def obstacle_track(tmp_path, kind, R=5 * A):
    """A grain thrown obliquely with spin at a sphere of radius R at the origin:
    a ``region sphere ... side out`` wall, or a frozen grain of radius R
    (pair gran/luding, fix freeze).  Friction, damping, reversible adhesion.
    Rows (step, x y z vx vy vz wx wy wz)."""
    law = f"{LAW} damping 5e-3 adhesion reversible 5e-6 1 tangential 80 0.3 1e-3"
    dt = TC_KP / 200
    text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01), ntypes=2)
    x0 = (R + A + 1e-5) / math.sqrt(2.0)
    text += grain(1, (x0, 0.0, x0), (-0.1, 0.03, -0.07), (20.0, -40.0, 10.0))
    if kind == "region":
        text += (f"region ball sphere 0 0 0 {R!r} side out\nfix 1 all nve/sphere\n"
                 f"fix w all wall/gran/luding {law} region ball\n")
    else:
        text += grain(2, (0.0, 0.0, 0.0), a=R, itype=2)
        text += (f"pair_style gran/luding\npair_coeff * * {law}\nneighbor 1e-4 bin\n"
                 "fix 1 all nve/sphere\ngroup big id 2\nfix hold big freeze\n")
    text += f"timestep {dt!r}\n" + SPIN         # the frozen grain's spin stays 0
    path = tmp_path / f"obstacle_{kind}.txt"
    text += record(path, "x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]",
                   "c_spin[1]", "c_spin[2]", "c_spin[3]") + "run 1500\n"
    run_in_process(text)
    return load(path)


def test_convex_region_sphere_is_a_frozen_grain_of_its_radius(tmp_path):
    """docs/model.md sec. 11: a region wall takes the region's curvature radius:
    outside ``region sphere R`` (convex, R_w = R) a12 = 2 a R / (a + R), the
    reduced radius of a grain of radius a against a frozen grain of radius R,
    and mr = m, the frozen grain's limit.  An oblique, spinning impact with
    friction, damping and reversible adhesion on a sphere of R = 5 a must be
    the same with ``region sphere side out`` as with a frozen grain through
    pair_style gran/luding: to 1e-10 of the scale (a, the impact speed, its
    spin), the distance being computed in two ways (|x| - R against
    a_i + a_j - |x_i - x_j|) with ~1e-19 m of round-off against overlaps of
    1e-5 m.  The e for a12 = 2a (a plane) would differ by ~10 %."""
    region = obstacle_track(tmp_path, "region")
    grain_ = obstacle_track(tmp_path, "grain")
    scale = np.array([A] * 3 + [0.1] * 3 + [40.0] * 3)
    diff = np.abs(region[:, 1:] - grain_[:, 1:]) / scale
    print(f"\nregion sphere (side out) vs frozen grain, R = 5a: max difference {diff.max():.3g} "
          "of the scale")
    assert diff.max() <= 1e-10
    # it hit and left (moving away from the centre), with its spin changed by friction
    r_end = region[-1, 1:4]
    assert np.dot(r_end, region[-1, 4:7]) > 0
    assert np.abs(region[-1, 7:10] - region[0, 7:10]).max() > 5.0


@pytest.mark.parametrize("unloading, chi", [("linear", 0.3), ("sqrt", 0.1)])
@pytest.mark.parametrize("wall", ["xplane", "region sphere", "region cylinder"])
def test_head_on_restitution_on_a_plane_and_inside_curved_regions(tmp_path, wall, unloading, chi):
    """The paper's e (eq. 27; with sqrt unloading eta chi -> eta sqrt(chi)) at
    chi = 0.3 (linear: e = 0.5) and 0.1 (sqrt: e = 0.474; at 0.3 it would
    stick) of v_p(a12), mr = m, no damping or adhesion, for a plane
    (a12 = 2a), inside ``region sphere R side in`` and inside ``region
    cylinder z ... R side in`` hitting its side.  docs/model.md sec. 11: a
    region's R_w is the curvature the region reports: -R inside a sphere
    (a12 = 2 a R / (R - a) = 2.5 a at R = 5 a, as for ``zcylinder``), and
    -2R on a cylinder's side, LAMMPS's convention, taken as is
    (docs/fix_wall_gran_luding.md): a12 = 4 a R / (2R - a) = 2.22 a.
    Tolerance 5e-5 (time discretisation at t_c(kp)/400, measured below
    1e-5; see the zcylinder test)."""
    R = 5 * A
    r_w = {"xplane": math.inf, "region sphere": -R, "region cylinder": -2 * R}[wall]
    a12 = 2 * A if math.isinf(r_w) else 2 * A * r_w / (A + r_w)
    v = chi * v_p(a12)
    dt = TC_KP / 400
    text = header((-R, R, -R, R, -R, R))
    text += grain(1, (R - A - 2 * v * dt, 0.0, 0.0), (v, 0.0, 0.0))
    style = f"xplane NULL {R!r}" if wall == "xplane" else "region r"
    if wall == "region sphere":
        text += f"region r sphere 0 0 0 {R!r} side in\n"
    elif wall == "region cylinder":
        text += f"region r cylinder z 0 0 {R!r} {-R!r} {R!r} side in open 1 open 2\n"
    law = LAW + (" unloading sqrt" if unloading == "sqrt" else "")
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} {style}\n"
             f"timestep {dt!r}\n")
    path = tmp_path / "e.txt"
    n = int(3 * math.pi * math.sqrt(M / K1) / dt)
    text += record(path, "vx[1]", every=n) + f"run {n}\n"
    run_in_process(text)
    e = -load(path)[-1, 1] / v
    e_closed = closed_form_en(ETA, BETA, chi, unloading)
    print(f"\n{wall}, {unloading}: e = {e:.6f}, eq. 27: {e_closed:.6f}")
    assert e == pytest.approx(e_closed, abs=5e-5)


def turning_track(tmp_path, kind, runs=1):
    """A grain inside a cylinder of radius R = 4 a turning about z: ``zcylinder R
    shear x Vs`` or ``region cylinder ... side in rotate v_theta`` (theta =
    Omega t, Omega = -Vs/R: the zcylinder's shear x turns it clockwise).  The
    grain is pushed onto the side, sticks (jump-in adhesion, damping) and is
    dragged along (friction).  The normal law is elastic (kp = k1), where a12
    does not enter (delta_p is infinite), so the two walls' curvature
    conventions cannot differ: only their velocities are compared.  Rows
    (step, x y z vx vy vz wz)."""
    R, Vs = 4 * A, 0.05
    law = "100 100 100 0.05 damping 0.03 adhesion jumpin 2e-4 4 tangential 80 0.4 1e-3"
    dt = TC_KP / 200
    text = header((-R, R, -R, R, -1e-3, 1e-3))
    text += grain(1, (R - A - 2e-6, 0.0, 0.0), (0.01, 0.0, 0.0))
    if kind == "region":
        text += (f"variable theta equal {-Vs / R!r}*time\n"
                 f"region c cylinder z 0 0 {R!r} -1 1 side in open 1 open 2 "
                 "rotate v_theta 0 0 0 0 0 1\n")
        style = "region c"
    else:
        style = f"zcylinder {R!r} shear x {Vs!r}"
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} {style}\n"
             f"timestep {dt!r}\n" + SPIN)
    path = tmp_path / f"turn_{kind}_{runs}.txt"
    text += record(path, "x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]", "c_spin[3]")
    text += f"run {2400 // runs}\n" * runs
    run_in_process(text)
    r = load(path)
    _, first = np.unique(r[:, 0], return_index=True)
    return r[first], Vs


def test_rotating_region_cylinder_is_a_sheared_zcylinder(tmp_path):
    """docs/model.md sec. 11: the wall's velocity at the contact point enters
    vn and v_t.  A ``region cylinder`` rotating about its axis (``rotate``;
    the region reports omega x (contact point - axis)) and ``zcylinder R
    shear x Vs`` (surface speed Vs) are the same wall when Omega R = -Vs:
    a grain that sticks to the inside and is dragged around must follow the
    same path to 1e-9 of the scale (a, Vs, Vs/a): the region's angular
    velocity is a finite difference of Omega n dt (n eps relative), and its
    contact point is computed from the rotated frame (round-off of R).
    The grain starts 2 um off the wall, so no contact at step 0 (a region's
    velocity is zero at the setup of a run, see the conveyor test)."""
    zcyl, Vs = turning_track(tmp_path, "zcylinder")
    region, _ = turning_track(tmp_path, "region")
    scale = np.array([A] * 3 + [Vs] * 3 + [Vs / A])
    diff = np.abs(region[:, 1:] - zcyl[:, 1:]) / scale
    angle = math.atan2(zcyl[-1, 2], zcyl[-1, 1])
    print(f"\nrotating region cylinder vs zcylinder shear: max difference {diff.max():.3g} of "
          f"the scale; the grain was carried {math.degrees(angle):.1f} degrees around")
    assert angle < -0.02                 # clockwise, with the wall (Omega < 0)
    assert diff.max() <= 1e-9


def test_wiggle_is_the_variable_position_it_describes(tmp_path):
    """``wiggle z A T`` moves a zplane to lo + A (1 - cos(2 pi t / T)) with
    velocity A (2 pi/T) sin(2 pi t / T) (time from the fix's definition).  A
    grain glued to the floor (jump-in adhesion, at rest at its static
    overlap, damping) on a wiggling floor must follow the same path as on
    ``zplane v_z NULL`` with that variable: the positions are equal; the
    velocities differ by the variable's backward difference over a step,
    A w^2 dt / 2 = 2e-8 m/s here, which through the damping (gamma_n = 0.05
    kg/s) and the spring k1 moves the grain by ~1e-11 m.  Tolerance 1e-3 of
    A on z (A = 1 um, T = 20 ms, well below the contact's resonance
    sqrt(k1/m) = 3000 rad/s; 2 periods), and the grain does follow the
    floor: its z swings by 2 A to within 2 %."""
    amp, period = 1e-6, 2e-2
    fa = 2e-4
    law = f"{LAW} damping 0.05 adhesion jumpin {fa!r} 4"
    dt = TC_KP / 100
    z0 = A - (M * G + fa) / K1
    paths = {}
    for kind in ("wiggle", "variable"):
        text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01)) + grain(1, (0.0, 0.0, z0))
        if kind == "wiggle":
            style = f"zplane 0 NULL wiggle z {amp!r} {period!r}"
        else:
            text += f"variable z equal {amp!r}*(1-cos(2*PI*time/{period!r}))\n"
            style = "zplane v_z NULL"
        text += (f"fix 1 all nve/sphere\nfix g all gravity {G!r} vector 0 0 -1\n"
                 f"fix w all wall/gran/luding {law} {style}\ntimestep {dt!r}\n")
        paths[kind] = tmp_path / f"{kind}.txt"
        text += record(paths[kind], "z[1]", "vz[1]") + f"run {int(2 * period / dt)}\n"
        run_in_process(text)
    w, v = load(paths["wiggle"]), load(paths["variable"])
    dz = np.abs(w[:, 1] - v[:, 1]).max()
    swing = w[:, 1].max() - w[:, 1].min()
    print(f"\nwiggle vs variable floor: max |dz| {dz:.3g} m = {dz / amp:.3g} A; swing "
          f"{swing / amp:.4f} A")
    assert dz <= 1e-3 * amp
    assert swing == pytest.approx(2 * amp, rel=0.02)


# ============================================== more wall behaviour
def test_region_block_corner_is_two_plane_walls(tmp_path):
    """A grain thrown into the corner of ``region block`` (side in) touches two
    faces at once: the region reports both, and the fix keeps one history
    slot per face (matched by the face's ID).  The same corner made of
    ``xplane -L NULL`` and ``zplane 0 NULL`` (two fixes, one slot each) must
    give the same trajectory, with friction, damping and jump-in adhesion:
    to 1e-12 of the scale (the two wall forces are added in another order).
    The global vector of the region fix (one surface) is the sum of the two
    plane fixes' lo vectors."""
    law = f"{LAW} damping 5e-3 adhesion jumpin 1e-5 1 tangential 80 0.3 1e-3"
    L = 5e-3
    tracks = {}
    for kind in ("block", "planes"):
        text = header((-L - 1e-3, 0.01, -0.01, 0.01, -1e-3, 0.01))
        text += grain(1, (-L + A + 2e-6, 0.0, A + 5e-6), (-0.08, 0.02, -0.1), (10.0, 30.0, -20.0))
        if kind == "block":
            text += (f"region r block {-L!r} 0.01 -0.01 0.01 0 0.01 side in\n"
                     f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} region r\n")
            force = ["f_w[1]", "f_w[2]", "f_w[3]", "f_w[4]"]
        else:
            text += (f"fix 1 all nve/sphere\nfix wx all wall/gran/luding {law} xplane {-L!r} NULL\n"
                     f"fix wz all wall/gran/luding {law} zplane 0 NULL\n")
            force = [f"f_wx[{k}]+f_wz[{k}]" for k in (1, 2, 3, 7)]
        text += f"timestep {TC_KP / 200!r}\n" + SPIN
        tracks[kind] = tmp_path / f"{kind}.txt"
        text += record(tracks[kind], "x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]",
                       "c_spin[1]", "c_spin[2]", "c_spin[3]", *force) + "run 1500\n"
        run_in_process(text)
    b, p = load(tracks["block"]), load(tracks["planes"])
    scale = np.array([A] * 3 + [0.1] * 3 + [30.0] * 3)
    diff = np.abs(b[:, 1:10] - p[:, 1:10]) / scale
    fmax = np.abs(p[:, 10:13]).max()
    dforce = np.abs(b[:, 10:13] - p[:, 10:13]).max() / fmax
    print(f"\nblock corner vs two planes: max difference {diff.max():.3g} of the scale, wall "
          f"forces {dforce:.3g}; up to {int(b[:, 13].max())} contacts at once")
    assert b[:, 13].max() == 2                       # both faces at once
    assert np.array_equal(b[:, 13], p[:, 13])
    assert diff.max() <= 1e-12 and dforce <= 1e-12


def test_walls_act_on_their_group_only(tmp_path):
    """``fix ID group``: grains outside the group do not see the wall.  Grain 1
    (in the group) bounces off the floor with e of eq. 27 at chi = 0.3
    (0.5000, tolerance 5e-5 as above); grain 2 (not in the group) falls
    through it at constant speed, with zero force, to an "overlap" of 3e-4 m
    (7 times the peak overlap of grain 1)."""
    v = 0.3 * v_p(2 * A)
    dt = TC_KP / 400
    text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01))
    text += grain(1, (-0.003, 0.0, A + 2 * v * dt), (0.0, 0.0, -v))
    text += grain(2, (0.003, 0.0, A + 2 * v * dt), (0.0, 0.0, -v))
    text += ("group walled id 1\nfix 1 all nve/sphere\n"
             f"fix w walled wall/gran/luding {LAW} zplane 0 NULL\ntimestep {dt!r}\n")
    path = tmp_path / "group.txt"
    n = int(3 * math.pi * math.sqrt(M / K1) / dt)
    text += record(path, "vz[1]", "vz[2]", "fz[2]", "z[2]") + f"run {n}\n"
    run_in_process(text)
    r = load(path)
    assert r[-1, 1] / v == pytest.approx(closed_form_en(ETA, BETA, 0.3), abs=5e-5)
    assert np.all(r[:, 2] == -v) and np.all(r[:, 3] == 0.0) and A - r[-1, 4] > 3e-4


def test_too_fast_impact_warns_about_a_deep_wall_overlap(tmp_path):
    """An overlap beyond half the grain radius is outside the model's range
    (docs/model.md sec. 14.2): the fix warns once, naming itself.  At 6 m/s
    the reference grain reaches delta ~ v sqrt(m/kp) = 0.9 mm > a/2 (beyond
    the plastic limit the loading runs on kp, sec. 4); at 0.3 m/s
    (delta = 4e-5 m) it is silent."""
    def screen(v):
        dt = TC_KP / 200
        text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
        text += grain(1, (0.0, 0.0, A + 2 * v * dt), (0.0, 0.0, -v))
        text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {LAW} zplane 0 NULL\n"
                 f"timestep {dt!r}\nthermo 100\nrun 600\n")
        (tmp_path / "in.deep").write_text(text)
        return run_lmp(["-in", "in.deep"], tmp_path)
    warned = re.findall(r"WARNING: fix wall/gran/luding: a wall overlap exceeds half the grain "
                        r"radius", screen(6.0))
    assert len(warned) == 1
    assert "overlap exceeds" not in screen(0.3)


def test_restart_with_another_history_layout_warns_and_starts_fresh(tmp_path):
    """A restart written with friction (history dmax xi per side) read by a fix
    of the same ID without friction (dmax only) cannot reuse the history: the
    fix warns and resets it.  The continued run must then be exactly a run
    with a fresh fix (another ID), and differ from one that kept dmax (the
    grain is in a plastic contact at the restart, so dmax matters)."""
    law_fric = f"{LAW} tangential 80 0.4 0"
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, A + 1e-6), (0.02, 0.0, -0.3), (0.0, 50.0, 0.0))
    text += ("comm_modify vel yes\nfix 1 all nve/sphere\n"
             f"fix w all wall/gran/luding {law_fric} zplane 0 NULL contacts\n"
             f"timestep {TC_KP / 200!r}\nrun 300\nwrite_restart layout.restart\n")
    (tmp_path / "in.write").write_text(text)
    run_lmp(["-in", "in.write"], tmp_path)
    outs = {}
    for tag, fid, law in (("mismatch", "w", LAW), ("fresh", "other", LAW),
                          ("kept", "w", law_fric)):
        (tmp_path / f"in.{tag}").write_text(
            "units si\natom_style sphere\nread_restart layout.restart\ncomm_modify vel yes\n"
            f"fix 1 all nve/sphere\nfix {fid} all wall/gran/luding {law} zplane 0 NULL contacts\n"
            f"run 0\n" + f"write_dump all custom c.{tag} id f_{fid}[*] modify format float %.17g\n"
            "run 300\n" + dump_state(f"final.{tag}"))
        outs[tag] = run_lmp(["-in", f"in.{tag}"], tmp_path)
    c_kept = read_state(tmp_path / "c.kept")
    assert c_kept[0, 4] == 2 and c_kept[0, 2] > c_kept[0, 1] > 0   # unloading, dmax > delta
    assert "another wall history layout" in outs["mismatch"]
    assert "another wall history layout" not in outs["fresh"] + outs["kept"]
    mism, fresh, kept = (read_state(tmp_path / f"final.{t}") for t in ("mismatch", "fresh",
                                                                        "kept"))
    assert np.array_equal(mism, fresh)
    assert np.abs(kept[:, 1:4] - fresh[:, 1:4]).max() > 1e-3 * A



def test_restart_into_another_wall_style_does_not_reuse_the_history(tmp_path):
    """Same check when the wall style changes under the same fix ID: a restart
    written by a ``region cylinder`` wall (two slots, each a surface tag and
    dmax) read by ``zplane ... adhesion jumpin`` (two sides, each dmax and
    touched) must not read the surface tags as overlaps: the fix must warn
    and start fresh, i.e. continue exactly as a fix of another ID.  The grain
    sits on the cylinder's floor cap at the restart (overlap 5e-5 m), the
    same floor as the zplane's: with a fresh history the contact is loading
    (fn = k1 delta - fa > 0)."""
    text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01))
    text += grain(1, (0.002, 0.0, A - 5e-5))
    text += ("region c cylinder z 0 0 0.005 0 0.008 side in\nfix 1 all nve/sphere\n"
             f"fix w all wall/gran/luding {LAW} region c\ntimestep {TC_KP / 200!r}\nrun 5\n"
             "write_restart style.restart\n")
    (tmp_path / "in.write").write_text(text)
    run_lmp(["-in", "in.write"], tmp_path)
    outs = {}
    for tag, fid in (("same", "w"), ("fresh", "other")):
        (tmp_path / f"in.{tag}").write_text(
            "units si\natom_style sphere\nread_restart style.restart\nfix 1 all nve/sphere\n"
            f"fix {fid} all wall/gran/luding {LAW} adhesion jumpin 1e-5 1 zplane 0 NULL contacts\n"
            f"run 0\nwrite_dump all custom c.{tag} id f_{fid}[*] modify format float %.17g\n"
            "run 200\n" + dump_state(f"final.{tag}"))
        outs[tag] = run_lmp(["-in", f"in.{tag}"], tmp_path)
    same, fresh = (read_state(tmp_path / f"c.{t}") for t in ("same", "fresh"))
    print(f"\nafter read_restart: same ID delta dmax k2 branch fn = {same[0, 1:]}, "
          f"fresh fix {fresh[0, 1:]}")
    assert fresh[0, 4] == 1 and fresh[0, 5] > 0          # loading, repulsive
    assert "another wall history layout" in outs["same"]
    assert np.array_equal(same, fresh)
    assert np.array_equal(read_state(tmp_path / "final.same"), read_state(tmp_path / "final.fresh"))

def test_elastic_wall_with_a_sticking_tangential_spring_conserves_energy(tmp_path):
    """docs/model.md sec. 10: the tangential spring's 0.5 kt |xi|^2 is part of the
    recoverable energy (in pe with ``fix_modify energy yes``).  A grain held
    between zplane 0 and H = 2a - 40 um (overlap 20 um on each side, always
    in contact: the Coulomb limit mu k1 delta never vanishes), elastic normal
    law, mu = 100 (never slides), gamma_t = 0, no damping, set rocking with a
    tangential velocity, spin and a small vertical oscillation.  ke +
    rotational ke + pe is conserved to O(dt^2): the largest relative
    deviation (relative to E0 minus the static normal energy k1 d0^2 of the
    centred grain) falls ~4x (3.5 to 4.5) when dt halves.  The spring energy
    (pe minus 0.5 k1 (delta_lo^2 + delta_hi^2) from the geometry) reaches
    > 20 % of that energy, so leaving it out of pe would show as an O(1)
    deviation.  (A bouncing grain is no
    test: at separation the limit mu (f_hys + kc delta) goes to 0 and the
    spring's energy is dissipated by sliding, as the model says.)"""
    law = "100 100 0 0.05 tangential 60 100 0"
    d0 = 2e-5
    H = 2 * A - 2 * d0
    tc = math.pi * math.sqrt(M / (3.5 * 60))
    dev = []
    for dt in (tc / 100, tc / 200):
        text = header((-0.05, 0.05, -0.05, 0.05, -1e-3, H + 1e-3))
        text += grain(1, (0.0, 0.0, H / 2), (0.02, -0.01, 0.02), (5.0, 20.0, 3.0))
        text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 {H!r}\n"
                 "fix_modify w energy yes\ncompute ke all ke\ncompute rot all erotate/sphere\n"
                 f"timestep {dt!r}\nthermo_modify norm no\n")
        path = tmp_path / f"tang_{dt:.6g}.txt"
        text += (record(path, "c_ke", "c_rot", "pe", "f_w[7]", "z[1]")
                 + f"run {int(round(0.01 / dt))}\n")
        run_in_process(text)
        r = load(path)
        e = r[:, 1] + r[:, 2] + r[:, 3]
        dynamic = e[0] - K1 * d0**2
        dev.append(np.abs(e - e[0]).max() / dynamic)
        assert np.all(r[:, 4] == 2)                                  # both walls, always
        z = r[:, 5]
        spring = r[:, 3] - 0.5 * K1 * ((A - z) ** 2 + (A - (H - z)) ** 2)
        assert spring.min() >= -1e-12 * e[0] and spring.max() > 0.2 * dynamic
    print(f"\nheld grain with tangential springs: max |dE|/E {dev[0]:.3g}, {dev[1]:.3g}, ratio "
          f"{dev[0] / dev[1]:.3f}")
    assert dev[0] < 1e-3
    assert 3.5 < dev[0] / dev[1] < 4.5


CAROUSEL = """\
units si
atom_style sphere
atom_modify map array
boundary f f f
processors * 1 1
comm_modify vel yes
read_data data.carousel
variable zf equal 2e-6*sin(2*PI*time/3e-3)
region floor plane 0 0 0 0 0 1 side in move NULL NULL v_zf
region post sphere {post} 0.0008 side out
fix 1 all nve/sphere
fix g all gravity 9.81 vector 0 0 -1
fix cyl all wall/gran/luding {law} zcylinder 0.008 shear x -0.3 contacts
fix fl all wall/gran/luding {law} region floor contacts
fix po all wall/gran/luding {law} region post contacts
timestep 5e-6
dump d all custom 50 carousel.dump id x f_cyl[4] f_fl[4] f_po[4]
run 3000
write_dump all custom final.${{tag}} id x y z vx vy vz omegax omegay omegaz f_cyl[*] &
  modify format float %.17g sort id
"""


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
    rng = np.random.default_rng(7)
    n, R = 24, 0.008
    # near the rank boundary x = 0 (grains may overlap: there is no pair style)
    ang = np.pi / 2 + np.pi * (np.arange(n) % 2) - rng.uniform(0.0, 0.2, n)
    rad = R - A - 1e-5 - rng.uniform(0, 2e-4, n)
    x = np.stack([rad * np.cos(ang), rad * np.sin(ang), rng.uniform(1.3e-3, 4e-3, n)], 1)
    v = 0.4 * np.stack([np.cos(ang), np.sin(ang), np.zeros(n)], 1)
    write_data(tmp_path / "data.carousel", x, v, np.full(n, A), (-R, R, -R, R, -1e-3, 0.012))
    tp = np.pi / 2 + 0.3            # the post sits on the path past the boundary
    post = f"{float((R - A) * np.cos(tp))!r} {float((R - A) * np.sin(tp))!r} 0.0025"
    (tmp_path / "in.carousel").write_text(CAROUSEL.format(law=law, post=post))
    for nproc in (1, 2):
        out = run_lmp(["-in", "in.carousel", "-var", "tag", str(nproc)], tmp_path, nproc)
        if nproc == 2:
            assert "2 by 1 by 1 MPI processor grid" in out
        else:
            (tmp_path / "carousel.dump").rename(tmp_path / "carousel.1.dump")
    one, two = read_state(tmp_path / "final.1"), read_state(tmp_path / "final.2")
    frames = read_dump_frames(tmp_path / "carousel.1.dump")
    steps = sorted(frames)
    crossed = 0
    for s0, s1 in zip(steps[:-1], steps[1:]):
        f0, f1 = (frames[s][np.argsort(frames[s][:, 0])] for s in (s0, s1))
        crossed += np.count_nonzero((np.sign(f0[:, 1]) != np.sign(f1[:, 1]))
                                    & (f0[:, 2] > 0) & (f1[:, 2] > 0))
    diff = np.abs(one - two).max()
    on_floor = {int(i) for s in steps for i, b in zip(frames[s][:, 0], frames[s][:, 3]) if b > 0}
    on_post = {int(i) for s in steps for i, b in zip(frames[s][:, 0], frames[s][:, 4]) if b > 0}
    print(f"\nturning cylinder, 1 vs 2 ranks: max difference {diff:.3g}; crossings of x = 0 "
          f"on the cylinder wall: {crossed}; on the wall at the end: "
          f"{np.count_nonzero(one[:, 13] > 0)}; grains that touched the floor "
          f"{len(on_floor)}, the post {len(on_post)}")
    assert crossed >= 10 and len(on_floor) >= 3 and len(on_post) >= 2
    assert np.array_equal(one, two)


def test_grain_pinched_in_a_square_channel_region_is_four_plane_walls(tmp_path):
    """A grain squeezed in a square channel narrower than its diameter (``region
    block`` side in, 2a - 20 um wide in x and z, open along y) touches four
    faces at once; the same channel made of ``xplane lo hi`` and ``zplane lo
    hi`` must give the same motion (the grain rocks and spins inside, with
    friction and damping): to 1e-12 of the scale (four forces summed in
    another order).  A block has six faces; the grain needs four history
    slots here."""
    law = f"{LAW} damping 5e-3 tangential 80 0.3 1e-3"
    w = 2 * A - 2e-5
    tracks = {}
    for kind in ("planes", "block"):
        text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01))
        text += grain(1, (w / 2 + 1e-6, 0.0, w / 2 - 2e-6), (0.01, 0.05, -0.02), (10.0, 5.0, -8.0))
        if kind == "block":
            text += (f"region r block 0 {w!r} -0.02 0.02 0 {w!r} side in\n"
                     f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} region r\n")
        else:
            text += (f"fix 1 all nve/sphere\nfix wx all wall/gran/luding {law} xplane 0 {w!r}\n"
                     f"fix wz all wall/gran/luding {law} zplane 0 {w!r}\n")
        text += f"timestep {TC_KP / 200!r}\n" + SPIN
        tracks[kind] = tmp_path / f"{kind}.txt"
        text += record(tracks[kind], "x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]",
                       "c_spin[1]", "c_spin[2]", "c_spin[3]") + "run 800\n"
        run_in_process(text)
    b, p = load(tracks["block"]), load(tracks["planes"])
    scale = np.array([A] * 3 + [0.05] * 3 + [10.0] * 3)
    diff = np.abs(b[:, 1:] - p[:, 1:]) / scale
    print(f"\nsquare channel: block vs four planes {diff.max():.3g} of the scale")
    assert diff.max() <= 1e-12
