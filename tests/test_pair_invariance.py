"""pair gran/luding gives the same numbers however the work is split: newton on or off, 1,
2 or 4 MPI ranks, OpenMP-suffixed styles around it.

Each variant is the same sums in another order, so the runs agree to round-off;
the tolerance is calibrated by a run whose initial velocities differ by one ulp
(the divergence a packing's chaotic dynamics gives round-off).  The scenes carry
contacts (with their history, docs/model.md sec. 3.2) across processor
boundaries.
"""

import re
import time

import numpy as np
import pytest

from lammps_helpers import (
    EPS, FLOW_INPUT, LATTICE_STATE, NEWTON_RANKS, copy_scene, lattice_input, min_image,
    pairs_by_id, read_dump_frames, read_state, run_lammps, run_newton_rank_variants,
    sticky_lattice, with_coeffs)


def migration_statistics(tmp_path):
    """Contacts whose grains changed side of the processor boundary (x_s = 0.5 or the
    periodic edge, ``processors 2 1 1``) between dump frames while the contact
    persisted, counted for all contacts and for beyond-contact (branch 4) ones."""
    pairs = read_dump_frames(tmp_path / "pairs.dump")
    grains = read_dump_frames(tmp_path / "atoms.dump")
    steps = sorted(pairs)
    moved = moved4 = kept4 = 0
    for s0, s1 in zip(steps[:-1], steps[1:]):
        side = [dict(zip(grains[s][:, 0].astype(int), np.mod(grains[s][:, 1], 1.0) >= 0.5))
                for s in (s0, s1)]
        p0, p1 = ({k: r[2] for k, r in pairs_by_id(pairs[s]).items() if r[2] > 0}
                  for s in (s0, s1))
        for key in p0.keys() & p1.keys():
            crossed = any(side[0][a] != side[1][a] for a in key)
            moved += crossed
            if p0[key] == 4 and p1[key] == 4:
                kept4 += 1
                moved4 += crossed
    return moved, moved4, kept4


@pytest.mark.mpi
def test_newton_and_mpi_ranks_agree_to_roundoff_while_contacts_migrate(tmp_path, dense_scene):
    """Newton's third law applied on one side (newton on) or on both (newton off),
    and one or two MPI ranks, are the same sums in a different order: the runs
    must agree to round-off (docs/model.md sec. 3: dmax and touched are handed over
    unchanged when a contact moves between ranks or is re-neighboured).

    Scene: 300 grains of two types, jump-in adhesion with a long range (pairs
    held beyond contact only by their ``touched`` history), damping, plasticity,
    compressed beforehand (serial run, write_data) to a volume fraction of 0.57
    and sheared, with a drift that carries every grain through the processor
    boundaries (``processors * 1 1``).  2000 steps.

    Tolerance: the differences are seeded by round-off (~1 ulp of a force per
    step) and grow by the chaotic dynamics of a granular packing.  The test
    calibrates that growth with a fifth run whose initial velocities differ by
    one ulp (factor 1 + 2^-52), and allows 100 times its divergence.  A wrong
    hand-over of one contact's history (say touched lost for one step) changes
    a velocity by ~fa dt / m = 1e-4 N * 2e-6 s / 8e-6 kg = 2.5e-5 m/s, six
    orders of magnitude above what this allows (~3e-11 m/s)."""
    copy_scene(dense_scene, "jumpin", tmp_path)
    # the one-ulp calibration run starts from velocities scaled by 1 + 2^-52
    text = (tmp_path / "data.dense").read_text()
    head, vel = text.split("\nVelocities\n\n")
    rows = []
    for line in vel.strip().splitlines():
        p = line.split()
        rows.append(" ".join([p[0]] + [repr(float(t) * (1.0 + 2.0**-52)) for t in p[1:4]]
                             + p[4:]))
    (tmp_path / "data.ulp").write_text(head + "\nVelocities\n\n" + "\n".join(rows) + "\n")
    (tmp_path / "in.flow").write_text(with_coeffs(FLOW_INPUT, "jumpin"))

    t0 = time.perf_counter()
    outs = run_newton_rank_variants(tmp_path, "in.flow", "data.dense", 2000, dumping=("on", 1))
    builds = [int(re.search(r"Neighbor list builds = (\d+)", out).group(1))
              for out in outs.values()]
    elapsed = time.perf_counter() - t0

    def state(tag):
        a = np.loadtxt(tmp_path / f"atoms.{tag}", skiprows=9)
        final = read_dump_frames(tmp_path / f"final.{tag}")
        return a, pairs_by_id(final[max(final)])

    box = 0.016
    ref_atoms, ref_pairs = state("on.1")
    ulp_atoms, _ = state("ulp.1")
    vmax = np.abs(ref_atoms[:, 4:7]).max()
    dx_ulp = np.abs(min_image(ulp_atoms[:, 1:4] - ref_atoms[:, 1:4], box)).max()
    dv_ulp = np.abs(ulp_atoms[:, 4:7] - ref_atoms[:, 4:7]).max()
    tol_x = 100.0 * max(dx_ulp, EPS * box)
    tol_v = 100.0 * max(dv_ulp, EPS * vmax)
    print(f"\n1-ulp calibration: dx {dx_ulp:.3g} m, dv {dv_ulp:.3g} m/s (v max {vmax:.3g});"
          f" 5 runs in {elapsed:.1f} s")
    in_range = {k: r for k, r in ref_pairs.items() if r[3] > 0}
    for newt, nproc in NEWTON_RANKS[1:]:
        a, pairs = state(f"{newt}.{nproc}")
        assert np.array_equal(a[:, 0], ref_atoms[:, 0])
        dx = np.abs(min_image(a[:, 1:4] - ref_atoms[:, 1:4], box)).max()
        dv = np.abs(a[:, 4:7] - ref_atoms[:, 4:7]).max()
        # the same contacts, with the same history overlap (dmax) and branch
        other = {k: r for k, r in pairs.items() if r[3] > 0}
        assert other.keys() == in_range.keys()
        ddmax = max(abs(other[k][1] - r[1]) for k, r in in_range.items())
        branches_differ = sum(other[k][3] != r[3] and {other[k][3], r[3]} != {2, 3}
                              for k, r in in_range.items())
        print(f"newton {newt}, {nproc} rank(s) vs newton on, 1 rank: dx {dx:.3g} m, "
              f"dv {dv:.3g} m/s, d(dmax) {ddmax:.3g} m over {len(in_range)} contacts")
        assert dx <= tol_x and dv <= tol_v, (dx, tol_x, dv, tol_v)
        assert ddmax <= tol_x
        assert branches_differ == 0

    # the scene does what the test claims: contacts cross the processor boundary,
    # among them pairs held beyond contact by jump-in adhesion alone
    moved, moved4, kept4 = migration_statistics(tmp_path)
    n4 = sum(r[3] == 4 for r in in_range.values())
    print(f"contacts carried across the processor boundary: {moved}; of them beyond "
          f"contact (branch 4): {moved4}; branch-4 pairs kept between frames: {kept4}; "
          f"branch 4 at the end: {n4}; neighbour list builds per run: {builds}")
    assert moved >= 100 and moved4 >= 5 and kept4 >= 500 and min(builds) >= 100


def lattice_runs(tmp_path, variants, steps, drift, every=0):
    """Run the sticky lattice packing (lammps_helpers.sticky_lattice) once per
    variant (tag, nproc, processors, extra lmp arguments); returns {tag:
    (final state, stdout)}.  ``every`` > 0 also dumps id x y every that many
    steps (atoms.<tag>.dump)."""
    sticky_lattice(tmp_path / "data.lattice", drift=drift)
    sticky_lattice(tmp_path / "data.ulp", drift=drift, scale=1.0 + 2.0**-52)
    dump = f"dump d all custom {every} atoms.${{tag}}.dump id x y" if every else ""
    (tmp_path / "in.lattice").write_text("\n".join([
        lattice_input(), dump, f"run {steps}", LATTICE_STATE.format("final.${tag}"), ""]))
    out = {}
    for tag, nproc, procs, extra in variants:
        data = "data.ulp" if tag == "ulp" else "data.lattice"
        text = run_lammps(["-in", "in.lattice", "-var", "data", data, "-var", "procs", procs,
                           "-var", "tag", tag] + extra, tmp_path, nproc)
        out[tag] = (read_state(tmp_path / f"final.{tag}"), text)
    return out


def state_differences(a, b, box):
    """Largest |dx| (minimum image), |dv| and |d omega| between two sorted states."""
    assert np.array_equal(a[:, 0], b[:, 0])
    dx = np.abs(min_image(a[:, 1:4] - b[:, 1:4], box)).max()
    return dx, np.abs(a[:, 4:7] - b[:, 4:7]).max(), np.abs(a[:, 7:10] - b[:, 7:10]).max()


@pytest.mark.mpi
@pytest.mark.slow
def test_four_ranks_on_a_2x2x1_grid_agree_with_one_while_contacts_migrate(tmp_path):
    """``mpirun -np 4`` with ``processors 2 2 1`` against one rank: the same sums in
    another order, so the runs agree to round-off while every grain carries
    its contacts (dmax, the spring xi) through the processor boundaries in x
    and y (fix neigh/history hands them over, docs/model.md sec. 3.2).

    Scene: the 1000-grain sticky, frictional lattice packing (each grain in
    contact with its six neighbours for the whole run) drifting at (6, -1, 0)
    m/s: in 150 steps each grain moves 1.3 lattice spacings along x, and the
    lattice planes that start on the y boundaries cross them at once; the
    neighbour lists are rebuilt every few steps.

    Tolerance: 100 times the divergence of a one-rank run whose velocities
    differ by one ulp (1 + 2^-52), floored at 100 eps of the scale.  Measured:
    4 ranks vs 1, |dx| 4e-19 m, |dv| 9e-16 m/s, |d omega| 2.5e-13 rad/s; the
    one-ulp run 9e-18 m, 5e-14 m/s, 8e-12 rad/s; 200 subdomain changes along
    x and 200 along y, 50 neighbour list builds.
    One contact handed over with a wrong spring or dmax changes a force by
    ~kt |xi| or k1 dmax (> 1e-6 N), a velocity by > 1e-6 N 3e-6 s / 1.1e-5 kg
    = 3e-7 m/s in one step, six orders of magnitude above the tolerance."""
    box = 0.0215
    runs = lattice_runs(tmp_path, [("one", 1, "* 1 1", []), ("ulp", 1, "* 1 1", []),
                                   ("four", 4, "2 2 1", [])],
                        steps=150, drift=(6.0, -1.0, 0.0), every=10)
    one, four, ulp = (runs[t][0] for t in ("one", "four", "ulp"))
    assert "2 by 2 by 1 MPI processor grid" in runs["four"][1]
    builds = int(re.search(r"Neighbor list builds = (\d+)", runs["four"][1]).group(1))
    d_four = state_differences(four, one, box)
    d_ulp = state_differences(ulp, one, box)
    scale = (box, np.abs(one[:, 4:7]).max(), np.abs(one[:, 7:10]).max())
    tol = [100.0 * max(d, 100 * EPS * s) for d, s in zip(d_ulp, scale)]
    # grains that changed subdomain (x and y halves of the periodic box) between dumps
    frames = read_dump_frames(tmp_path / "atoms.four.dump")
    steps = sorted(frames)
    crossed = {"x": 0, "y": 0}
    for s0, s1 in zip(steps[:-1], steps[1:]):
        f0, f1 = (frames[s][np.argsort(frames[s][:, 0])] for s in (s0, s1))
        for k, axis in ((1, "x"), (2, "y")):
            half = [np.mod(f[:, k], box) >= box / 2 for f in (f0, f1)]
            crossed[axis] += int(np.count_nonzero(half[0] != half[1]))
    print(f"\n4 ranks vs 1: |dx| {d_four[0]:.3g} m, |dv| {d_four[1]:.3g} m/s, |dw| "
          f"{d_four[2]:.3g} rad/s; 1-ulp run: {d_ulp[0]:.3g}, {d_ulp[1]:.3g}, {d_ulp[2]:.3g}; "
          f"grains changing subdomain: {crossed}; neighbour list builds: {builds}")
    assert all(d <= t for d, t in zip(d_four, tol)), (d_four, tol)
    assert crossed["x"] >= 150 and crossed["y"] >= 150 and builds >= 30


def test_omp_suffix_gives_the_same_trajectory(tmp_path):
    """``lmp -sf omp`` turns every style that has an OpenMP variant into it (here
    fix nve/sphere/omp and the omp neighbour list builds); gran/luding has
    none and must run unchanged beside them, with its history fix made without
    the suffix (NEIGH_HISTORY/omp handles history differently).  The sticky,
    frictional lattice packing, 300 steps with neighbour rebuilds: bitwise
    the same trajectory as without the suffix (measured: identical; the omp
    integrator and list builds do the same arithmetic on one thread)."""
    box = 0.0215
    runs = lattice_runs(tmp_path, [("plain", 1, "* 1 1", []),
                                   ("omp", 1, "* 1 1", ["-sf", "omp"])],
                        steps=300, drift=(1.0, 0.6, 0.0))
    plain, omp = runs["plain"][0], runs["omp"][0]
    out = runs["omp"][1]
    print(f"\n-sf omp vs plain: {state_differences(omp, plain, box)}")
    assert re.search(r"pair build: \S+/omp", out) and "/omp" not in runs["plain"][1]
    assert np.array_equal(omp, plain)
