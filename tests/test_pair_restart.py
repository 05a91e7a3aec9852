"""pair gran/luding restarts: write_restart/read_restart continue a run exactly.

The restart file holds x, v, omega, the coefficients (set and mixed) and each
contact's history (dmax, touched, the tangential spring xi; docs/model.md
sec. 3), whatever the number of ranks that wrote or read it; the
``write_restart`` command between runs leaves the run itself unchanged; a
``pair_coeff`` after ``read_restart`` replaces the stored coefficients.  The
reference is the same run split at the same step without any restart (each
``run`` has its own setup, docs/model.md sec. 8), which the restarted run must
match bitwise (or to round-off where the ranks differ).
"""

import re
import time

import numpy as np
import pytest

from lammps_helpers import (
    ATOMS_DUMP, A_REF, LATTICE_STATE, LOCAL_DUMP, MR_REF, REFERENCE, TYPE_RADII, copy_scene,
    extract_pair, flow_head, k2_rule, lammps_session, lattice_input, load_record, local_dump,
    min_image, pair_rows, pairs_by_id, read_state, restart_commands, run_lammps,
    sticky_lattice, two_grain_input)
from mesocontact import Params, law

#: part of the subset run on every supported LAMMPS (tools/check_wheels.py)
pytestmark = pytest.mark.compat


def test_restart_continues_a_sticking_pair_exactly_on_the_tensile_and_k2_branches(tmp_path):
    """Two reference grains (eta = 4, beta = 1, no damping) hit at chi = 0.8, inside
    the sticking window [chi_c1, chi_c2] = [0.5, 1.1547] (eqs. 31, 35): they
    stick, unload onto the tensile branch -kc delta (dmax lowered every step,
    docs/model.md sec. 4 step 4), then oscillate on a k2 line that touches the
    tensile branch once per period.  write_restart at step 400 (mid tensile
    phase), read_restart in a new ``lmp`` process, run 600 more steps.

    Expected: bit-identical to the uninterrupted run split at step 400 (the
    restart holds x, v and the history exactly; tolerance 1e-10 relative,
    while the measured difference is 0), and, since there is
    no damping, within round-off of one single 1000-step run (the setup at the
    split re-evaluates the force from the same x and dmax: ~1 ulp).  The
    per-contact history read back by compute pair/local (delta, dmax, k2,
    branch) after read_restart equals the one before write_restart exactly."""
    p = REFERENCE
    tc = p.contact_time(MR_REF, "kp")
    dt = tc / 200
    v = 0.8 * p.v_p(MR_REF, A_REF)
    scene = two_grain_input(p, v, dt, 0.37 * v * dt, record="{}")
    (tmp_path / "in.single").write_text(scene.format("single.txt") + "\nrun 1000\n")
    (tmp_path / "in.write").write_text("\n".join([
        scene.format("split.txt"), "run 400", LOCAL_DUMP.format("before.dump"),
        "write_restart pair.restart", "run 600", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        restart_commands("pair.restart", record="restarted.txt"), "run 0",
        LOCAL_DUMP.format("after.dump"), "run 600", ""]))
    t0 = time.perf_counter()
    for name in ("single", "write", "read"):
        run_lammps(["-in", f"in.{name}"], tmp_path)
    elapsed = time.perf_counter() - t0

    single = load_record(tmp_path / "single.txt")
    split = load_record(tmp_path / "split.txt")
    restarted = np.vstack([split[:401], load_record(tmp_path / "restarted.txt")[1:]])
    assert split.shape == restarted.shape == single.shape == (1001, 8)
    scale = np.array([A_REF, A_REF, v, v])
    d_restart = np.abs((restarted - split)[:, 1:5] / scale).max()
    d_single = np.abs((single - split)[:, 1:5] / scale).max()

    # the continued part visits both branches: dmax falls on the tensile branch only
    dmax = restarted[:, 7]
    falls = np.flatnonzero(np.diff(dmax) < 0) + 1
    after_restart = falls[falls > 400]
    steady = np.count_nonzero(np.diff(dmax[400:]) == 0)
    before, after = local_dump(tmp_path / "before.dump"), local_dump(tmp_path / "after.dump")
    print(f"\nrestart vs split: {d_restart:.3g}; single run vs split: {d_single:.3g} "
          f"(relative to a, v); tensile steps after the restart: {after_restart.size} "
          f"(last at step {after_restart.max()}), k2 steps: {steady}; {elapsed:.1f} s\n"
          f"before write_restart: {before}\nafter read_restart:  {after}")
    # (later touches of the tensile line, once per period, are round-off events)
    assert after_restart.size >= 20 and steady >= 300
    assert d_restart <= 1e-10
    assert d_single <= 1e-10
    assert before.keys() == after.keys() == {(1, 2)}
    assert np.array_equal(before[(1, 2)], after[(1, 2)])
    assert before[(1, 2)][3] in (2, 3) and before[(1, 2)][1] < p.delta_p(A_REF)


def test_restart_read_by_a_second_lammps_instance_keeps_the_contact_history(tmp_path):
    """The history survives write_restart / read_restart (the history fix has a
    stable ID, docs/model.md sec. 3.1).  A Python workflow writes the restart in one lammps() instance and reads
    it in the next one, in the same process; the history overlap of the stuck
    pair (docs/model.md sec. 3) must come back (compute pair/local p2 after
    read_restart equals p2 before write_restart, exactly)."""
    p = REFERENCE
    dt = p.contact_time(MR_REF, "kp") / 200
    v = 0.8 * p.v_p(MR_REF, A_REF)
    with lammps_session() as lmp:
        lmp.commands_string(two_grain_input(p, v, dt, 0.37 * v * dt))
        lmp.command("run 400")
        before = pair_rows(lmp)
        lmp.command(f"write_restart {tmp_path / 'pair.restart'}")
    with lammps_session() as lmp:
        lmp.commands_string(restart_commands(tmp_path / "pair.restart"))
        lmp.command("run 0")
        after = pair_rows(lmp)
    print(f"\nbefore {before}\nafter  {after}")
    assert before[(1, 2)][1] > before[(1, 2)][0]          # unloaded: dmax > delta
    assert np.array_equal(before[(1, 2)], after[(1, 2)])


def cutoff_lines(stdout):
    return re.findall(r"(?:master list distance|ghost atom) cutoff = \S+", stdout)


def compare_atoms(path_a, path_b, box=0.016):
    """Largest |dx| / a and |dv| / v_max between two sorted atom dumps."""
    a = np.loadtxt(path_a, skiprows=9)
    b = np.loadtxt(path_b, skiprows=9)
    assert np.array_equal(a[:, 0], b[:, 0])
    dx = np.abs(min_image(a[:, 1:4] - b[:, 1:4], box)).max() / TYPE_RADII[0]
    dv = np.abs(a[:, 4:7] - b[:, 4:7]).max() / np.abs(a[:, 4:7]).max()
    return dx, dv


def history_differences(before, after):
    """Pairs whose (delta, dmax, k2, branch) differ beyond round-off (delta of a pair
    through a periodic image changes by ~1 ulp when write_restart re-wraps x)."""
    assert before.keys() == after.keys()
    scale = np.array([1e-3, 1e-3, 1e3, 1.0])
    return [k for k in before if np.any(np.abs(before[k] - after[k]) > 1e-12 * scale)]


def restart_differences(tmp_path, reference, continued):
    """Pairs whose history differs between before.dump and after.dump, and the
    largest dx/a and dv/v between the atom dumps ``reference`` and ``continued``."""
    bad = history_differences(local_dump(tmp_path / "before.dump"),
                              local_dump(tmp_path / "after.dump"))
    return (bad,) + compare_atoms(tmp_path / reference, tmp_path / continued)


RESTART_SETTINGS = "neighbor 1e-4 bin"     # not stored in a restart file (LAMMPS)

# The local computes made anew after write_restart: up to LAMMPS 2 Aug 2023 their
# occasional neighbour lists, built earlier in the same step, are not rebuilt
# after write_restart has re-sorted the atoms, so they report a stale subset of
# the pairs (634 of them before, 103 after in the sheared packing; the run itself
# is bit-identical).  New computes build new lists.
FRESH_LOCAL_COMPUTES = ["uncompute pl", "uncompute pid",
                        "compute pl all pair/local p1 p2 p3 p4",
                        "compute pid all property/local patom1 patom2"]


def test_restart_of_a_sticky_sheared_packing_keeps_coefficients_cutoff_and_every_history(
        tmp_path, dense_scene):
    """300 grains of two types (type pair 1-2 mixed, docs/model.md sec. 2.2),
    jump-in adhesion holding pairs beyond contact (history: dmax and touched),
    damping, plasticity, in shear flow, many contacts through periodic images.
    A restart at step 500 of 1000, written two ways: the write_restart command
    (after "run 0 post no") and "restart 500" during
    the run; each read by a new lmp process and continued for 500 steps.

    Expected: every pair compute pair/local lists has the same delta, dmax, k2
    and branch after read_restart as before write_restart (1e-12 relative:
    delta of a pair through a periodic image changes by an ulp when x is
    re-wrapped); branch-4 pairs stay on branch 4 (jump-in: touched survived);
    write_coeff prints the same coefficients for 1 1, 2 2 and the mixed 1 2;
    the pair cutoff (master list cutoff, same skin) is the same; and both
    restarts continue bit-identically to the uninterrupted run split at step
    500 with no restart at all (damping: each run's setup sees full-step
    velocities, docs/model.md sec. 8, so the split run is the reference).
    Tolerance 1e-10 relative (measured: 0)."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    head = flow_head()
    (tmp_path / "in.split").write_text("\n".join([
        head, "restart 500 during.*.restart", "run 500", "run 500",
        ATOMS_DUMP.format("atoms.split"), ""]))
    (tmp_path / "in.write").write_text("\n".join([
        head, "run 500", LOCAL_DUMP.format("before.dump"), "write_coeff coeff.before",
        "run 0 post no", "write_restart command.restart", ""]))
    read = "\n".join([
        restart_commands("{}"), RESTART_SETTINGS, "run 0", LOCAL_DUMP.format("after.{}"),
        "write_coeff coeff.{}", "run 500", ATOMS_DUMP.format("atoms.{}"), ""])
    (tmp_path / "in.read").write_text(read.replace("{}", "${file}"))
    t0 = time.perf_counter()
    out_split = run_lammps(["-in", "in.split"], tmp_path)
    run_lammps(["-in", "in.write"], tmp_path)
    outs = {f: run_lammps(["-in", "in.read", "-var", "file", f], tmp_path)
            for f in ("command.restart", "during.500.restart")}
    elapsed = time.perf_counter() - t0

    before = local_dump(tmp_path / "before.dump")
    branches = np.bincount([int(r[3]) for r in before.values()], minlength=5)
    coeff_b = (tmp_path / "coeff.before").read_text().splitlines()[1:]
    cut = cutoff_lines(out_split)[-2:]
    print(f"\n{len(before)} listed pairs, branches 0-4: {branches.tolist()}; {cut}; "
          f"{elapsed:.1f} s")
    assert branches[1] > 10 and branches[2] > 10 and branches[4] > 10
    assert any(line.startswith("pair_coeff 1 2 ") for line in coeff_b)
    for f, out in outs.items():
        after = local_dump(tmp_path / f"after.{f}")
        bad = history_differences(before, after)
        dx, dv = compare_atoms(tmp_path / "atoms.split", tmp_path / f"atoms.{f}")
        print(f"{f}: {len(bad)} pairs with a different history; continuation vs split "
              f"run: dx/a {dx:.3g}, dv/v {dv:.3g}")
        assert bad == []
        assert (tmp_path / f"coeff.{f}").read_text().splitlines()[1:] == coeff_b
        assert cutoff_lines(out)[-2:] == cut != []
        assert dx <= 1e-10 and dv <= 1e-10


@pytest.mark.mpi
def test_restart_written_on_two_ranks_continues_on_one(tmp_path, dense_scene):
    """The restart file holds each contact's history with its atoms, whatever the
    decomposition: written by ``mpirun -np 2`` at step 500 (contacts split
    across the rank boundary) and read by one rank, the run continues like the
    one-rank run split at step 500 without any restart, up to the round-off
    of summing forces in another order (tolerance 1e-10 relative, as for
    restarts; test_pair_invariance.py measures such differences at ~1e-13
    after 2000 steps),
    and pair/local shows the same history for every pair as before writing."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    head = flow_head()
    (tmp_path / "in.split").write_text("\n".join([
        head, "run 500", "run 500", ATOMS_DUMP.format("atoms.split"), ""]))
    (tmp_path / "in.write").write_text("\n".join([
        head, "run 500", "run 0 post no", LOCAL_DUMP.format("before.dump"),
        "write_restart two.restart", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        restart_commands("two.restart"), RESTART_SETTINGS, "run 0",
        LOCAL_DUMP.format("after.dump"), "run 500", ATOMS_DUMP.format("atoms.read"), ""]))
    run_lammps(["-in", "in.split"], tmp_path)
    out = run_lammps(["-in", "in.write"], tmp_path, nproc=2)
    assert "2 by 1 by 1 MPI processor grid" in out
    run_lammps(["-in", "in.read"], tmp_path)
    bad, dx, dv = restart_differences(tmp_path, "atoms.split", "atoms.read")
    print(f"\n2-rank restart read on 1 rank: {len(bad)} pairs with another history; "
          f"500 steps later vs the 1-rank split run: dx/a {dx:.3g}, dv/v {dv:.3g}")
    assert bad == []
    assert dx <= 1e-10 and dv <= 1e-10


def test_write_restart_command_between_runs_keeps_histories_through_periodic_images(
        tmp_path, dense_scene):
    """The history survives the write_restart command.  The plain sequence
    "run 500; write_restart; run 500" must continue exactly like "run 500; run
    500" (same setups, docs/model.md sec. 8), and compute pair/local must report the
    same history right after write_restart as right before it."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    head = flow_head()
    (tmp_path / "in.plain").write_text("\n".join([
        head, "run 500", "run 500", ATOMS_DUMP.format("atoms.plain"), ""]))
    (tmp_path / "in.written").write_text("\n".join([
        head, "run 500", LOCAL_DUMP.format("before.dump"), "write_restart plain.restart",
        *FRESH_LOCAL_COMPUTES, "run 0 post no", LOCAL_DUMP.format("after.dump"), "run 500",
        ATOMS_DUMP.format("atoms.written"), ""]))
    for name in ("plain", "written"):
        run_lammps(["-in", f"in.{name}"], tmp_path)
    bad, dx, dv = restart_differences(tmp_path, "atoms.plain", "atoms.written")
    print(f"\nafter write_restart {len(bad)} contacts lost their history; 500 steps "
          f"later dx/a {dx:.3g}, dv/v {dv:.3g}")
    assert bad == []
    assert dx <= 1e-10 and dv <= 1e-10


def test_pair_coeff_after_read_restart_replaces_the_stored_coefficients(tmp_path):
    """A restart stores the coefficients, but a pair_coeff command after read_restart
    wins (LAMMPS convention; docs/pair_gran_luding.md).  Two stuck reference grains are
    restarted at step 330 on their k2 branch with kp 500 -> 600 and kc 100 -> 60:

    * ``extract_pair`` shows the new kp, kc (and the old k1, phi_f);
    * compute pair/local shows the stored dmax unchanged, the branch and k2 of
      the new coefficients, k2 = k1 + (kp' - k1) dmax / delta_p' (docs/model.md
      sec. 4, eq. 11 with kp');
    * the force on grain 1 (setup of run 0) is f = k2' (delta - delta0') of
      mesocontact.law with the new coefficients and the stored dmax, to 1e-12
      relative (one evaluation of the same formula), and differs from the force
      of the old coefficients by far more than that."""
    p = REFERENCE
    new = Params(k1=100.0, kp=600.0, kc=60.0, phi_f=0.05)
    dt = p.contact_time(MR_REF, "kp") / 200
    v = 0.8 * p.v_p(MR_REF, A_REF)
    (tmp_path / "in.write").write_text("\n".join([
        two_grain_input(p, v, dt, 0.37 * v * dt), "run 330", LOCAL_DUMP.format("before.dump"),
        "write_restart pair.restart", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        restart_commands("pair.restart", p=new), "run 0", LOCAL_DUMP.format("after.dump"),
        "write_dump all custom forces.dump id x vx fx modify format float %.17g sort id", ""]))
    run_lammps(["-in", "in.write"], tmp_path)
    run_lammps(["-in", "in.read"], tmp_path)
    delta, dmax, k2_old, branch = local_dump(tmp_path / "before.dump")[(1, 2)]
    after = local_dump(tmp_path / "after.dump")[(1, 2)]
    f1 = np.loadtxt(tmp_path / "forces.dump", skiprows=9)[0, 3]

    law_new = law.contact_force(law.coeffs(new), delta, 0.0, dmax, None, A_REF, update=True)
    law_old = law.contact_force(law.coeffs(p), delta, 0.0, dmax, None, A_REF, update=True)
    f_new, f_old = float(law_new.force[0]), float(law_old.force[0])
    print(f"\nstored dmax {dmax:.6g} (delta {delta:.6g}, branch {branch:g}); k2 {k2_old:.6g} -> "
          f"{after[2]:.6g}; force on grain 1 {f1:.6g} N, law new {-f_new:.6g}, old {-f_old:.6g}")
    assert branch == 2 and int(law_new.branch[0]) == after[3] == 2
    assert after[1] == dmax and after[0] == delta
    assert after[2] == pytest.approx(k2_rule(100.0, 600.0, 0.05, A_REF, dmax), rel=1e-13)
    assert after[2] == pytest.approx(float(law_new.k2[0]), rel=1e-13)
    assert -f1 == pytest.approx(f_new, rel=1e-12)      # n points from 2 to 1: F1x = -f
    assert abs(f_new - f_old) > 1e-3 * abs(f_old)

    with lammps_session() as lmp:
        lmp.commands_string(restart_commands(tmp_path / "pair.restart", p=new))
        lmp.command("run 0")
        values = {name: extract_pair(lmp, name)[1][1] for name in ("k1", "kp", "kc", "phi_f")}
    assert values == {"k1": 100.0, "kp": 600.0, "kc": 60.0, "phi_f": 0.05}


@pytest.mark.mpi
def test_write_restart_between_runs_on_two_ranks_changes_nothing_and_reads_back_exactly(
        tmp_path):
    """``run 300; write_restart; run 300`` on two MPI ranks must be the same run as
    ``run 300; run 300`` on two ranks (write_restart migrates atoms and rebuilds
    the ghosts between runs; the history it writes, and keeps, must still
    belong to the right partners, docs/model.md sec. 3), and the file, read by
    a new ``mpirun -np 2`` process and run 300 steps, must continue it.

    Scene: the 1000-grain sticky, frictional lattice packing (reversible
    adhesion, tangential springs) whose lattice planes lie on the periodic and
    the processor boundary, so that grains have crossed them since the last
    neighbour list build when write_restart comes.
    Expected bitwise: the same ranks do the same operations in the same
    order (measured 0; with the history fix rebuilding its list on rank 0
    only, 418 of the 3000 contacts lost their spring and the run ended 1e-5 m
    and 4e-2 m/s away).  The history of every contact (dmax and the spring
    xi, pair/local p2 and p8-p10) right after read_restart equals what the
    writing run reports right after write_restart, exactly."""
    sticky_lattice(tmp_path / "data.lattice")
    head = lattice_input()
    pairs = ("write_dump all local {} c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[8] c_pl[9] "
             "c_pl[10] modify format float %.17g")
    (tmp_path / "in.plain").write_text("\n".join([
        head, "run 300", "run 300", LATTICE_STATE.format("final.plain"), ""]))
    (tmp_path / "in.written").write_text("\n".join([
        head, "run 300", "write_restart lattice.restart", pairs.format("pairs.written"),
        "run 300", LATTICE_STATE.format("final.written"), ""]))
    (tmp_path / "in.read").write_text("\n".join([
        "processors * 1 1", "read_restart lattice.restart", "comm_modify vel yes",
        "neighbor 1e-4 bin",
        "fix 1 all nve/sphere", "compute pl all pair/local p1 p2 p3 p4 p5 p6 p7 p8 p9 p10",
        "compute pid all property/local patom1 patom2", "run 0 post no",
        pairs.format("pairs.read"), "run 300", LATTICE_STATE.format("final.read"), ""]))
    for name in ("plain", "written", "read"):
        out = run_lammps(["-in", f"in.{name}", "-var", "data", "data.lattice"], tmp_path,
                         nproc=2)
        assert "2 by 1 by 1 MPI processor grid" in out
    plain = read_state(tmp_path / "final.plain")
    written = read_state(tmp_path / "final.written")
    read = read_state(tmp_path / "final.read")
    before, after = (pairs_by_id(read_state(tmp_path / f"pairs.{t}"))
                     for t in ("written", "read"))
    springs = np.array([np.linalg.norm(r[2:5]) for r in before.values()])
    print(f"\n{len(before)} contacts, |xi| up to {springs.max():.3g} m; write_restart run vs "
          f"plain: {np.abs(written - plain).max():.3g}, read back vs plain: "
          f"{np.abs(read - plain).max():.3g}")
    assert len(before) >= 2900 and np.count_nonzero(springs > 0) >= 2900
    assert before.keys() == after.keys()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    assert np.array_equal(written, plain)
    assert np.array_equal(read, plain)
