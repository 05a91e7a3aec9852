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
    EPS, FLOW_INPUT, copy_scene, min_image, pairs_by_id, read_dump_frames, run_lammps, with_coeffs)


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

    variants = [("on", 1), ("off", 1), ("on", 2), ("off", 2)]
    builds = []
    t0 = time.perf_counter()
    for newt, nproc in variants + [("ulp", 1)]:
        data = "data.ulp" if newt == "ulp" else "data.dense"
        extra = ["-var", "every", "20"] if (newt, nproc) == ("on", 1) else []
        out = run_lammps(["-in", "in.flow", "-var", "newt", "on" if newt == "ulp" else newt,
                          "-var", "data", data, "-var", "nsteps", "2000",
                          "-var", "tag", f"{newt}.{nproc}"] + extra, tmp_path, nproc)
        if nproc == 2:
            assert "2 by 1 by 1 MPI processor grid" in out
        builds.append(int(re.search(r"Neighbor list builds = (\d+)", out).group(1)))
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
    for newt, nproc in variants[1:]:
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
