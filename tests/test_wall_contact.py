"""fix wall/gran/luding: a wall is a grain of infinite mass and signed curvature radius
R_w (docs/model.md sec. 11).

``a12 = 2 a R_w / (a + R_w)`` (2a for a plane, ``2 a R / (R - a)`` inside a
cylinder or sphere of radius R), ``mr = m_i``.  Proved here, each against the
paper's eqs. 27-29 (``conftest.closed_form_en``) or a second LAMMPS
configuration that must agree: a plane is the R -> infinity limit of a frozen
grain; ``zplane``, ``region plane`` and a ``region block`` face are one wall, a
block corner two plane fixes, a square channel four; a convex ``region sphere``
is a frozen grain of its radius; restitution inside ``zcylinder``, ``region
sphere`` and ``region cylinder`` with the concave a12; walls act on their group
only.  Scenes use the reference grain (a = 1.1 mm, 2000 kg/m^3) and law
(k1 = 100, kp = 500, kc = 100 N/m, phi_f = 0.05: eta = 4, beta = 1); against a
wall mr = m = 1.115e-5 kg, so v_p = 0.4118 m/s for a plane.
"""

import math

import numpy as np
import pytest

from conftest import closed_form_en, reduce_local
from lammps_helpers import (
    A, BETA, ETA, K1, LAW, M, SPIN, SPIN_STATE, TC_KP, grain, header, load, record, run_in_process,
    run_track, v_p)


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
                 "compute pl all pair/local p2\ncompute dmc all reduce max c_pl" + reduce_local() + "\n"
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
    return run_track(text, tmp_path / f"spin_{wall}.txt", SPIN_STATE, 1500)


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
        tracks[kind] = run_track(text, tmp_path / f"{kind}.txt", SPIN_STATE + tuple(force), 1500)
    b, p = tracks["block"], tracks["planes"]
    scale = np.array([A] * 3 + [0.1] * 3 + [30.0] * 3)
    diff = np.abs(b[:, 1:10] - p[:, 1:10]) / scale
    fmax = np.abs(p[:, 10:13]).max()
    dforce = np.abs(b[:, 10:13] - p[:, 10:13]).max() / fmax
    print(f"\nblock corner vs two planes: max difference {diff.max():.3g} of the scale, wall "
          f"forces {dforce:.3g}; up to {int(b[:, 13].max())} contacts at once")
    assert b[:, 13].max() == 2                       # both faces at once
    assert np.array_equal(b[:, 13], p[:, 13])
    assert diff.max() <= 1e-12 and dforce <= 1e-12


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
        tracks[kind] = run_track(text, tmp_path / f"{kind}.txt", SPIN_STATE, 800)
    b, p = tracks["block"], tracks["planes"]
    scale = np.array([A] * 3 + [0.05] * 3 + [10.0] * 3)
    diff = np.abs(b[:, 1:] - p[:, 1:]) / scale
    print(f"\nsquare channel: block vs four planes {diff.max():.3g} of the scale")
    assert diff.max() <= 1e-12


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
    return run_track(text, tmp_path / f"obstacle_{kind}.txt", SPIN_STATE, 1500)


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
