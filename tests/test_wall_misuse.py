"""fix wall/gran/luding under misuse: a grain on the wrong side of a wall, a region
that does not report its curvature, a grain that leaves the fix group
(docs/model.md sec. 11, docs/fix_wall_gran_luding.md).

* A wall acts only on grains on its own side: a grain whose centre lies behind
  a plane, or outside a ``zcylinder``, feels no force and flies on at constant
  speed (LAMMPS's own ``fix wall/gran`` gives 0 as well); the fix warns once per
  run with the number of such grains.  The reference engine
  (:class:`mesocontact.engines.walls.PlaneWall`) does the same.
* ``region ellipsoid`` sets no curvature on its contacts: the fix takes them
  flat (a12 = 2 a) and warns once, so a grain on an ellipsoid moves exactly as
  on a plane wall at the same distance.
* A grain outside the group has no wall contact: history it kept from before
  it left the group is cleared, so coming back it starts on first loading
  (f = k1 delta, eq. 6) like a grain that left the wall's reach.

Scenes use the reference grain (a = 1.1 mm, 2000 kg/m^3) and law (k1 = 100,
kp = 500, kc = 100 N/m, phi_f = 0.05).
"""

import re
import warnings

import numpy as np
import pytest

from lammps_helpers import A, K1, KP, LAW, M, PHI_F, TC_KP, grain, header, k2_rule, load, record, \
    run_in_process, run_lammps
from mesocontact import Params
from mesocontact.engines.reference import ReferenceEngine
from mesocontact.engines.walls import PlaneWall, WallSideWarning

BOX = (-0.02, 0.02, -0.02, 0.02, -0.02, 0.02)
BEHIND = re.compile(r"WARNING: fix wall/gran/luding: (\d+) grains? of group '(\w+)' found "
                    r"(behind the plane|outside the zcylinder) by step (\d+)")
R_CYL = 0.0074


# ------------------------------------------------------------------ the wrong side
# (wall words, positions of two grains on its wrong side: 5 mm beyond the
# surface, and 0.5 mm, less than the radius, so that the grain overlaps it)
WRONG_SIDE = {
    "xplane lo": ("xplane 0 NULL", [(-5e-3, 0, 0), (-5e-4, 0.005, 0)]),
    "xplane hi": ("xplane NULL 0", [(5e-3, 0, 0), (5e-4, 0.005, 0)]),
    "zcylinder": (f"zcylinder {R_CYL}", [(R_CYL + 5e-3, 0, 0), (-R_CYL - 5e-4, 0, 0)]),
}


def wrong_side_run(tmp_path, key, fix="luding", steps=200, nproc=1):
    """The two grains of WRONG_SIDE[key] drifting at 0.1 m/s along y (parallel to
    the surface, so they stay behind it) for ``steps`` steps; returns the
    records (step, fx1, fy1, fz1, fx2, fy2, fz2, y1, y2) and LAMMPS's screen.
    ``fix="gran"``: LAMMPS's own ``fix wall/gran hooke/history`` (the same kp)
    and only the first grain (the second overlaps the wall from behind, where
    LAMMPS's wall acts from its back side).  ``nproc = 2``: split at x = 0."""
    words, where = WRONG_SIDE[key]
    text = ("processors 2 1 1\n" if nproc == 2 else "") + header(BOX)
    for k, x in enumerate(where if fix == "luding" else where[:1], start=1):
        text += grain(k, x, (0.0, 0.1, 0.0))
    if fix == "luding":
        text += f"fix w all wall/gran/luding {LAW} {words}\n"
        quantities = ("fx[1]", "fy[1]", "fz[1]", "fx[2]", "fy[2]", "fz[2]", "y[1]", "y[2]")
    else:
        text += f"fix w all wall/gran hooke/history {KP} NULL 0 NULL 0.5 0 {words}\n"
        quantities = ("fx[1]", "fy[1]", "fz[1]")
    path = tmp_path / f"side_{key.replace(' ', '_')}_{fix}.txt"
    text += ("fix 1 all nve/sphere\n" + f"timestep {TC_KP / 50!r}\n"
             + record(path, *quantities) + f"thermo 50\nrun {steps // 2}\nrun {steps // 2}\n")
    (tmp_path / "in.side").write_text(text)
    screen = run_lammps(["-in", "in.side"], tmp_path, nproc)
    return load(path), screen


@pytest.mark.parametrize("key", list(WRONG_SIDE))
def test_grain_behind_a_wall_feels_no_force_and_one_warning_counts_them(tmp_path, key):
    """docs/model.md sec. 11: a grain whose centre is behind a plane (or outside a
    zcylinder) feels nothing: every force record is exactly 0 (the landed plugin
    pushed both back through the wall, the grain 5 mm behind ``xplane 0 NULL``
    with kp (a + 5 mm - delta_p0) = 2.995 N), so each grain flies on at 0.1 m/s
    (y to 1e-13 of the distance flown: 200 steps of round-off, 200 eps = 4e-14).
    LAMMPS's own ``fix wall/gran`` gives 0 to the grain 5 mm away as well.  Each
    run warns once, counting the 2 grains."""
    rows, screen = wrong_side_run(tmp_path, key)
    assert np.all(rows[:, 1:7] == 0.0)
    t = rows[:, 0] * TC_KP / 50
    flown = 0.1 * t
    for col, y0 in ((7, WRONG_SIDE[key][1][0][1]), (8, WRONG_SIDE[key][1][1][1])):
        assert np.abs(rows[:, col] - y0 - flown).max() <= 1e-15 + 1e-13 * flown.max()
    found = BEHIND.findall(screen)
    where = "outside the zcylinder" if key == "zcylinder" else "behind the plane"
    assert found == [("2", "all", where, "100"), ("2", "all", where, "200")], found

    own, _ = wrong_side_run(tmp_path, key, fix="gran")
    assert np.all(own[:, 1:4] == 0.0)


@pytest.mark.mpi
def test_grains_behind_a_wall_are_counted_over_all_ranks(tmp_path):
    """The two grains outside the zcylinder sit on either side of x = 0, so on two
    ranks (2 by 1 by 1) each rank finds one: the warning counts both, once per
    run, and their forces are 0 as on one rank."""
    rows, screen = wrong_side_run(tmp_path, "zcylinder", nproc=2)
    assert "2 by 1 by 1 MPI processor grid" in screen
    assert np.all(rows[:, 1:7] == 0.0)
    assert BEHIND.findall(screen) == [("2", "all", "outside the zcylinder", "100"),
                                      ("2", "all", "outside the zcylinder", "200")]


def test_grain_that_tunnels_through_a_plane_is_counted_when_it_is_found(tmp_path):
    """A grain shot at 40 m/s onto ``zplane 0 NULL`` with a time step of t_c(kp)/5
    moves 3.8 mm (1.7 diameters) per step: from 1.9 mm above contact its centre
    lands 0.8 mm below the plane in one step, and it flies on (no force behind the wall: its speed stays
    40 m/s to round-off), and the run warns once that 1 grain of the group
    went behind the plane; a second, slow grain bounces off the same wall and
    is not counted."""
    v, dt = 40.0, TC_KP / 5
    text = header((-0.2, 0.2, -0.02, 0.02, -0.4, 0.05))
    text += grain(1, (0.0, 0.0, A + 0.5 * v * dt), (0.0, 0.0, -v))
    text += grain(2, (0.01, 0.0, A + 1e-5), (0.0, 0.0, -0.01))
    path = tmp_path / "tunnel.txt"
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {LAW} zplane 0 NULL\n"
             f"timestep {dt!r}\n" + record(path, "vz[1]", "z[1]", "vz[2]") + "run 60\n")
    (tmp_path / "in.tunnel").write_text(text)
    screen = run_lammps(["-in", "in.tunnel"], tmp_path)
    rows = load(path)
    assert rows[-1, 2] < -0.1 and rows[-1, 1] == pytest.approx(-v, rel=1e-12)
    assert rows[-1, 3] > 0.0           # the slow grain bounced
    found = BEHIND.findall(screen)
    assert len(found) == 1 and found[0][:3] == ("1", "all", "behind the plane"), found


def reference_behind(positions, walls):
    return ReferenceEngine(np.array(positions, float), np.zeros((len(positions), 3)),
                           np.full(len(positions), A), np.full(len(positions), M),
                           Params.reference(), TC_KP / 50, walls=walls)


def test_reference_engine_gives_no_force_behind_a_plane_and_warns_once_per_run():
    """The reference engine's PlaneWall obeys the same rule as the fix: grains 5 mm
    and 0.5 mm behind a ``lo`` wall and one behind a ``hi`` wall feel no force
    (exactly 0; the landed engine pushed them back through the plane), a grain
    in front at overlap 1e-5 m feels k1 delta (eq. 6, first loading: 1e-3 N to
    round-off), and each run warns once, counting the 3 grains behind."""
    p = Params.reference()
    walls = [PlaneWall(p, 0, 0.0, "lo"), PlaneWall(p, 0, 0.02, "hi")]
    eng = reference_behind([(-5e-3, 0, 0), (-5e-4, 0.005, 0), (0.025, 0, 0),
                            (A - 1e-5, -0.005, 0)], walls)
    for _ in range(2):
        with pytest.warns(WallSideWarning, match=r"3 grains found behind a plane wall") as rec:
            eng.run(5)
        assert len([w for w in rec if issubclass(w.category, WallSideWarning)]) == 1
        assert np.all(eng.f[:3] == 0.0) and np.all(eng.x[:3, 0] == [-5e-3, -5e-4, 0.025])
    # the grain in front: k1 delta on first loading, then it moves away
    fresh = reference_behind([(A - 1e-5, 0, 0)], walls[:1])
    with warnings.catch_warnings():
        warnings.simplefilter("error", WallSideWarning)
        fresh.setup()
    assert fresh.f[0, 0] == pytest.approx(K1 * 1e-5, rel=1e-12)


# ---------------------------------------------------------- a region without curvature
def curved_region_track(tmp_path, region, steps=5000):
    """A grain falling head-on (along -z) at 0.1 m/s onto the top (z = 0) of
    ``region``, with damping and reversible adhesion; rows of step, x, y, z,
    vx, vy, vz and LAMMPS's screen."""
    law = f"{LAW} damping 5e-3 adhesion reversible 5e-7 100"
    text = header(BOX)
    text += grain(1, (0.0, 0.0, A + 2e-6), (0.0, 0.0, -0.1))
    text += (f"{region}\nfix 1 all nve/sphere\nfix w all wall/gran/luding {law} region wall\n"
             f"timestep {TC_KP / 1000!r}\n")
    path = tmp_path / f"curved_{region.split()[2]}.txt"
    text += record(path, "x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]") + f"run {steps}\n"
    (tmp_path / "in.curved").write_text(text)
    screen = run_lammps(["-in", "in.curved"], tmp_path)
    return load(path), screen


CURVATURE = re.compile(r"WARNING: fix wall/gran/luding: region style '(\w+)' \(in region "
                       r"'(\w+)'\) does not report the curvature")


def test_region_ellipsoid_contacts_are_flat_with_one_warning(tmp_path):
    """``region ellipsoid`` (every version checked, docs/fix_wall_gran_luding.md)
    never sets the curvature of its contacts; the landed plugin read the unset
    value, whatever the memory held (0, flat, in a fresh process; a tiny
    number gave k2 = kp from the first contact, a12 ~ 0).  Taken flat, a grain
    falling onto the top of an ellipsoid of half-axes 5 mm, 6 mm, 7 mm (the
    top 7 mm above its centre) moves as on ``region plane`` at its top: to
    1e-12 of the scale (a, 0.1 m/s; the two regions compute the same distance
    in different ways), an impact whose rebound speed the curvature of
    ``region sphere`` of the same height (a12 = 0.86 of 2a, so chi = 0.28
    instead of 0.24) changes by 13 % (asserted: > 5 %).  One warning, naming
    the style and the region."""
    ell, screen = curved_region_track(
        tmp_path, "region wall ellipsoid 0 0 -0.007 0.005 0.006 0.007 side out")
    flat, flat_screen = curved_region_track(tmp_path, "region wall plane 0 0 0 0 0 1")
    sphere, _ = curved_region_track(tmp_path, "region wall sphere 0 0 -0.007 0.007 side out")
    scale = np.array([A] * 3 + [0.1] * 3)
    assert (np.abs(ell[:, 1:] - flat[:, 1:]) / scale).max() <= 1e-12
    assert abs(sphere[-1, 6] - flat[-1, 6]) > 0.05 * abs(flat[-1, 6])
    assert CURVATURE.findall(screen) == [("ellipsoid", "wall")]
    assert not CURVATURE.findall(flat_screen)


def test_union_reports_curvature_only_when_each_part_does(tmp_path):
    """A union copies its parts' curvature: the union of the outside of a sphere
    and a far block is, near the sphere, that sphere (the same track through
    the impact to 1e-15, no warning); a union holding an ellipsoid is taken
    flat with the warning naming ``ellipsoid``."""
    sphere, _ = curved_region_track(tmp_path, "region wall sphere 0 0 -0.007 0.007 side out")
    both, screen = curved_region_track(
        tmp_path, "region s sphere 0 0 -0.007 0.007 side out\n"
                  "region b block 0.015 0.018 0.015 0.018 0.015 0.018\n"
                  "region wall union 2 s b", steps=3000)
    assert np.abs(both[:, 1:] - sphere[:3001, 1:]).max() <= 1e-15
    assert not CURVATURE.findall(screen)
    _, screen = curved_region_track(
        tmp_path, "region e ellipsoid 0 0 -0.007 0.005 0.006 0.007 side out\n"
                  "region b block 0.015 0.018 0.015 0.018 0.015 0.018\n"
                  "region wall union 2 e b", steps=10)
    assert CURVATURE.findall(screen) == [("ellipsoid", "wall")]


# ------------------------------------------------------------ leaving the fix group
D1, D2 = 4e-5, 1e-5       # m: the overlap first pressed in, and the one on return


@pytest.mark.parametrize("leave", ["dynamic group", "group redefined", "out of reach"])
def test_grain_back_in_the_group_starts_on_first_loading(tmp_path, leave):
    """A grain held (no integrator) at overlap D1 = 4e-5 m with ``xplane 0 NULL``
    for 5 steps has dmax = D1.  Then it leaves: out of a dynamic group (``group
    dynamic ... var``), out of a static group cleared between runs, or out of
    the wall's reach; after 5 steps it comes back in at D2 = 1e-5 m < D1.  A
    grain outside the group has no contact, so in each case the contact starts
    fresh: branch 1, dmax = D2, f = k1 D2 = 1e-3 N (eq. 6) and k2 of dmax = D2
    (sec. 4: 129.1 N/m), to round-off (1e-9: delta = a - x carries 2e-19 m);
    the
    landed plugin kept the old history for the first two (branch 2, 4.4e-7 N)."""
    text = header(BOX) + grain(1, (A - D1, 0.0, 0.0))
    if leave == "dynamic group":
        text += ("variable on equal 1\nvariable member atom v_on\n"
                 "group g dynamic all var member every 1\n")
    else:
        text += "group g id 1\n"
    cols = "c_c[1] c_c[2] c_c[3] c_c[4] c_c[5]"
    text += (f"fix w g wall/gran/luding {LAW} xplane 0 NULL contacts\n"
             "compute c all reduce sum f_w[1] f_w[2] f_w[3] f_w[4] f_w[5]\n"
             f"thermo_style custom step {cols}\nthermo_modify format float %.17g\n"
             f"timestep {TC_KP / 50!r}\nrun 5\n")
    text += {"dynamic group": "variable on equal 0\n", "group redefined": "group g clear\n",
             "out of reach": "set atom 1 x 0.005\n"}[leave]
    text += "run 5\n"
    text += {"dynamic group": "variable on equal 1\n", "group redefined": "group g id 1\n",
             "out of reach": ""}[leave]
    path = tmp_path / "back.txt"
    text += (f"set atom 1 x {A - D2!r}\n"
             f'fix rec all print 1 "$(step) $(c_c[1]:%.17g) $(c_c[2]:%.17g) $(c_c[3]:%.17g) '
             f'$(c_c[4]:%.17g) $(c_c[5]:%.17g)" file {path} screen no\nrun 1\n')
    run_in_process(text)
    delta, dmax, k2, branch, fn = load(path)[-1, 1:]
    assert branch == 1 and k2 == pytest.approx(k2_rule(K1, KP, PHI_F, 2 * A, D2), rel=1e-9)
    assert delta == pytest.approx(D2, rel=1e-9) and dmax == delta
    assert fn == pytest.approx(K1 * D2, rel=1e-9)
