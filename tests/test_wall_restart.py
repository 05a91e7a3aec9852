"""fix wall/gran/luding restarts: the per-grain wall history (dmax, touched, xi per wall
side; docs/model.md sec. 3) and the walls' motion state continue exactly
through write_restart/read_restart, on any number of ranks; a restart of another
history layout or wall style is reset with a warning, never misread.
"""

import numpy as np
import pytest

from lammps_helpers import (
    A, G, K1, LAW, M, TC_KP, dump_state, grain, header, read_state, run_lammps)

#: part of the subset run on every supported LAMMPS (tools/check_wheels.py)
pytestmark = pytest.mark.compat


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


def split_and_write(tmp_path, scene, fixes, contacts, n, m, dt=TC_KP / 100):
    """Write in.split (run n, run 0, the contact arrays, run m, the final state)
    and in.write (run n, write_restart walls.restart) for ``scene`` with the
    fixes ``fixes`` (IDs without prefix); returns the state-dump template."""
    state = dump_state("{}")
    (tmp_path / "in.split").write_text(
        scene + fixes.format(p="") + f"timestep {dt!r}\nrun {n}\nrun 0\n"
        + contacts.format("contacts.split", p="") + f"run {m}\n" + state.format("final.split"))
    (tmp_path / "in.write").write_text(
        scene + fixes.format(p="") + f"timestep {dt!r}\nrun {n}\nwrite_restart walls.restart\n")
    return state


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
    state = split_and_write(tmp_path, scene, RESTART_FIXES, CONTACTS, n, m)
    for p, tag in (("", "read"), ("x", "control")):
        (tmp_path / f"in.{tag}").write_text(
            "units si\natom_style sphere\nread_restart walls.restart\n"
            + RESTART_FIXES.format(p=p) + "run 0\n" + CONTACTS.format(f"contacts.{tag}", p=p)
            + f"run {m}\n" + state.format(f"final.{tag}"))
    for tag in ("split", "write", "read", "control"):
        run_lammps(["-in", f"in.{tag}"], tmp_path)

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
    run_lammps(["-in", "in.split"], tmp_path)
    for writer, reader in ((2, 1), (1, 2)):
        tag = f"{writer}to{reader}"
        out = run_lammps(["-in", "in.write", "-var", "w", tag], tmp_path, writer)
        assert writer == 1 or "2 by 1 by 1 MPI processor grid" in out
        run_lammps(["-in", "in.read", "-var", "w", tag], tmp_path, reader)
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
    state = split_and_write(tmp_path, text, REGION_RESTART_FIXES, CONTACTS_R, n, m)
    (tmp_path / "in.read").write_text(
        "units si\natom_style sphere\nread_restart walls.restart\n"
        + REGION_RESTART_FIXES.format(p="") + "run 0\n" + CONTACTS_R.format("contacts.read", p="")
        + f"run {m}\n" + state.format("final.read"))
    for tag in ("split", "write", "read"):
        run_lammps(["-in", f"in.{tag}"], tmp_path)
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
    run_lammps(["-in", "in.write"], tmp_path)
    outs = {}
    for tag, fid, law in (("mismatch", "w", LAW), ("fresh", "other", LAW),
                          ("kept", "w", law_fric)):
        (tmp_path / f"in.{tag}").write_text(
            "units si\natom_style sphere\nread_restart layout.restart\ncomm_modify vel yes\n"
            f"fix 1 all nve/sphere\nfix {fid} all wall/gran/luding {law} zplane 0 NULL contacts\n"
            f"run 0\n" + f"write_dump all custom c.{tag} id f_{fid}[*] modify format float %.17g\n"
            "run 300\n" + dump_state(f"final.{tag}"))
        outs[tag] = run_lammps(["-in", f"in.{tag}"], tmp_path)
    c_kept = read_state(tmp_path / "c.kept")
    assert c_kept[0, 4] == 2 and c_kept[0, 2] > c_kept[0, 1] > 0   # unloading, dmax > delta
    assert "another wall history than this fix" in outs["mismatch"]
    assert "another wall history than this fix" not in outs["fresh"] + outs["kept"]
    mism, fresh, kept = (read_state(tmp_path / f"final.{t}") for t in ("mismatch", "fresh",
                                                                        "kept"))
    assert np.array_equal(mism, fresh)
    assert np.abs(kept[:, 1:4] - fresh[:, 1:4]).max() > 1e-3 * A


def write_then_read_back(tmp_path, grain_line, wall, read_setup, read_wall, steps):
    """Run a grain against ``fix w ... <wall>`` for 5 steps and write a restart;
    read it back twice, defining ``fix w`` (the same ID: the stored history is
    offered to it) and ``fix other`` with ``read_wall``, after ``read_setup``.
    Returns the screens and each read-back's ``contacts`` row (id delta dmax k2
    branch fn) at the setup; both end with a state dump final.same/.fresh
    after ``steps`` more steps."""
    text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01)) + grain_line
    text += (f"{wall[0]}\nfix 1 all nve/sphere\nfix w all wall/gran/luding {LAW} {wall[1]}\n"
             f"timestep {TC_KP / 200!r}\nrun 5\nwrite_restart w.restart\n")
    (tmp_path / "in.write").write_text(text)
    run_lammps(["-in", "in.write"], tmp_path)
    outs = {}
    for tag, fid in (("same", "w"), ("fresh", "other")):
        (tmp_path / f"in.{tag}").write_text(
            f"units si\natom_style sphere\nread_restart w.restart\n{read_setup}"
            f"fix 1 all nve/sphere\nfix {fid} all wall/gran/luding {read_wall} contacts\n"
            f"run 0\nwrite_dump all custom c.{tag} id f_{fid}[*] modify format float %.17g\n"
            f"run {steps}\n" + dump_state(f"final.{tag}"))
        outs[tag] = run_lammps(["-in", f"in.{tag}"], tmp_path)
    same, fresh = (read_state(tmp_path / f"c.{t}") for t in ("same", "fresh"))
    return outs, same, fresh


def test_restart_into_another_wall_style_does_not_reuse_the_history(tmp_path):
    """Same check when the wall style changes under the same fix ID: a restart
    written by a ``region cylinder`` wall (two slots, each a surface tag and
    dmax) read by ``zplane ... adhesion jumpin`` (two sides, each dmax and
    touched) must not read the surface tags as overlaps: the fix must warn
    and start fresh, i.e. continue exactly as a fix of another ID.  The grain
    sits on the cylinder's floor cap at the restart (overlap 5e-5 m), the
    same floor as the zplane's: with a fresh history the contact is loading
    (fn = k1 delta - fa > 0)."""
    outs, same, fresh = write_then_read_back(
        tmp_path, grain(1, (0.002, 0.0, A - 5e-5)),
        ("region c cylinder z 0 0 0.005 0 0.008 side in", "region c"), "",
        f"{LAW} adhesion jumpin 1e-5 1 zplane 0 NULL", 200)
    print(f"\nafter read_restart: same ID delta dmax k2 branch fn = {same[0, 1:]}, "
          f"fresh fix {fresh[0, 1:]}")
    assert fresh[0, 4] == 1 and fresh[0, 5] > 0          # loading, repulsive
    assert "another wall history than this fix" in outs["same"]
    assert np.array_equal(same, fresh)
    assert np.array_equal(read_state(tmp_path / "final.same"), read_state(tmp_path / "final.fresh"))


@pytest.mark.parametrize("redefined, reused", [
    ("region b prism -0.005 0.005 -0.005 0.005 0 0.008 0 0 0 side in", False),
    ("region b block -0.005 0.005 -0.005 0.005 0 0.008 side in move NULL NULL v_up", True),
])
def test_restart_of_a_region_wall_reuses_the_history_only_of_the_same_region(tmp_path,
                                                                              redefined, reused):
    """A region wall keeps its history per face.  Read back with a region of the
    same ID but another style and the same number of faces (a block's 6, a
    prism's 6) the faces are other surfaces: the fix must warn and start fresh,
    i.e. continue exactly as a fix of another ID.  The same block given a motion
    (still at rest: v_up = 0) is the same surfaces: the history is kept, so the
    grain, unloading on its floor at the restart (dmax > delta), continues on
    its un/reloading branch, not on first loading as a fresh fix would."""
    outs, same, fresh = write_then_read_back(
        tmp_path, grain(1, (0.0, 0.0, A - 4e-5), (0.0, 0.0, 0.02)),
        ("region b block -0.005 0.005 -0.005 0.005 0 0.008 side in", "region b"),
        f"variable up equal 0\n{redefined}\n", f"{LAW} region b", 100)
    print(f"\n{redefined.split()[2]}: same ID delta dmax k2 branch fn = {same[0, 1:]}, "
          f"fresh fix {fresh[0, 1:]}")
    assert fresh[0, 4] == 1                                  # a fresh fix: first loading
    if reused:
        assert same[0, 4] == 2 and same[0, 2] > same[0, 1]   # kept: unloading, dmax > delta
        assert "another wall history than this fix" not in outs["same"]
    else:
        assert "another wall history than this fix" in outs["same"]
        assert np.array_equal(same, fresh)
        assert np.array_equal(read_state(tmp_path / "final.same"),
                              read_state(tmp_path / "final.fresh"))
