"""pair gran/luding and data files: write_data writes every pair_coeff line with all its
keywords (Pair Coeffs / PairIJ Coeffs), read_data gives the same coefficients
back, and write_data between runs leaves the run and its contact history
(friction's spring included) unchanged; a data file read back has no contact
history, pair or wall.
"""

import math
import re

import numpy as np
import pytest

from lammps_helpers import (
    A, K1, LATTICE_STATE, LAW, TYPE_RADII, atoms, coeffs_line, copy_scene, extract_pair, grain,
    header, k2_rule, lammps_session, lattice_input, lmp_box, load, min_image, pair_rows,
    read_state, record, run_in_process, run_lammps, sticky_lattice)


EXPLICIT_12 = "120 700 50 0.03 damping 0.004 unloading sqrt adhesion reversible 9e-5 2.5"


PAIR_NAMES = ("k1", "kp", "kc", "phi_f", "gamma_n", "fa", "kca")


def extract_all(lmp):
    return {name: np.array(extract_pair(lmp, name)) for name in PAIR_NAMES}


def test_write_data_and_read_data_keep_every_pair_coeff_and_keyword(tmp_path, dense_scene):
    """write_data writes the pair_coeff lines (Pair Coeffs: I I; with "pair ij":
    PairIJ Coeffs, every I J), with every keyword: damping, unloading,
    adhesion.  The scene sets 1 1 and 2 2 (linear unloading, reversible
    adhesion) and 1 2 explicitly with its own numbers and ``unloading sqrt``.

    Expected: a data file read back (pair_style before read_data) gives the same
    extract_pair values for all type pairs (exact: 17 significant digits);
    with "pair ij" the sqrt rule of 1 2 survives: after 200 steps in both the
    original and the re-read system the trajectories agree to 1e-12 relative,
    and unloading 1-2 contacts have k2 = k1 + (kp - k1) sqrt(dmax / delta_p)
    (eq. 42, docs/model.md sec. 4) with the explicit 1 2 numbers; with "pair ii"
    only I I is written and 1 2 is mixed again by the rule of docs/model.md sec. 2.2
    (LAMMPS write_data semantics)."""
    copy_scene(dense_scene, "reversible", tmp_path)
    settings = "\n".join(["comm_modify vel yes", "neighbor 1e-4 bin", "fix 1 all nve/sphere",
                          "timestep 2e-6", "compute pl all pair/local p1 p2 p3 p4",
                          "compute pid all property/local patom1 patom2"])
    base = "\n".join(["units si", "atom_style sphere", "atom_modify map array",
                      "boundary p p p"])
    with lammps_session() as lmp:
        lmp.commands_string("\n".join([
            base, f"read_data {tmp_path / 'data.dense'}",
            "pair_style gran/luding", f"pair_coeff 1 1 {coeffs_line(1, 'reversible')}",
            f"pair_coeff 2 2 {coeffs_line(2, 'reversible')}", f"pair_coeff 1 2 {EXPLICIT_12}",
            settings, "run 0",
            f"write_data {tmp_path / 'd.ij'} pair ij", f"write_data {tmp_path / 'd.ii'}"]))
        original = extract_all(lmp)
        lmp.command("run 200")
        a = atoms(lmp)
    text_ij = (tmp_path / "d.ij").read_text()
    text_ii = (tmp_path / "d.ii").read_text()
    line12 = re.search(r"^1 2 (.*)$", text_ij, re.M).group(1)
    print(f"\nPairIJ 1 2: {line12}")
    assert "PairIJ Coeffs # gran/luding" in text_ij and "Pair Coeffs # gran/luding" in text_ii
    assert "unloading sqrt" in line12 and "damping 0.004" in line12
    assert "adhesion reversible" in line12

    with lammps_session() as lmp:
        lmp.commands_string("\n".join([base, "pair_style gran/luding",
                                       f"read_data {tmp_path / 'd.ij'}", settings, "run 0"]))
        reread = extract_all(lmp)
        lmp.command("run 200")
        b = atoms(lmp)
        rows = pair_rows(lmp)
        box = lmp_box(lmp)[1]
    for name in PAIR_NAMES:
        assert np.array_equal(reread[name], original[name]), name
    dx = np.abs(min_image(a["x"] - b["x"], box)).max() / TYPE_RADII[0]
    dv = np.abs(a["v"] - b["v"]).max() / np.abs(a["v"]).max()
    # unloading 1-2 contacts follow the sqrt rule of the explicit 1 2 line
    tid = dict(zip(b["id"], b["type"]))
    rad = dict(zip(b["id"], b["radius"]))
    k2_12 = [(r[2], k2_rule(120.0, 700.0, 0.03, 2 * rad[i] * rad[j] / (rad[i] + rad[j]),
                            r[1], "sqrt"))
             for (i, j), r in rows.items() if r[3] == 2 and tid[i] != tid[j]]
    worst = max(abs(k - e) / e for k, e in k2_12)
    print(f"re-read vs original after 200 steps: dx/a {dx:.3g}, dv/v {dv:.3g}; "
          f"{len(k2_12)} unloading 1-2 contacts, worst k2 vs eq. 42 {worst:.3g}")
    assert dx <= 1e-12 and dv <= 1e-12
    assert len(k2_12) >= 5 and worst <= 1e-13

    with lammps_session() as lmp:
        lmp.commands_string("\n".join([base, "pair_style gran/luding",
                                       f"read_data {tmp_path / 'd.ii'}", settings, "run 0"]))
        ii = extract_all(lmp)
    for name in PAIR_NAMES:
        assert ii[name][1][1] == original[name][1][1] and ii[name][2][2] == original[name][2][2]
    h = lambda x, y: 2 * x * y / (x + y)  # noqa: E731
    assert ii["k1"][1][2] == pytest.approx(h(100.0, 150.0), rel=1e-15)
    assert ii["phi_f"][1][2] == pytest.approx(0.045, rel=1e-15)
    assert ii["fa"][1][2] == pytest.approx(math.sqrt(1e-4 * 8e-5), rel=1e-15)


@pytest.mark.mpi
def test_write_data_between_runs_keeps_the_run_and_friction_coefficients(tmp_path):
    """write_data migrates atoms and rebuilds the ghosts between runs, like
    write_restart: ``run 300; write_data; run 300`` on two ranks must be the
    same run as ``run 300; run 300`` (bitwise: same ranks, same operations;
    every contact's spring xi and dmax continue, docs/model.md sec. 3), on
    the 1000-grain sticky, frictional lattice packing whose grains cross
    the periodic and processor boundaries.  The file's Pair Coeffs line holds
    the tangential words, and a data file read back gives the same kt, mu
    and gamma_t (extract_pair, exact) as the input's pair_coeff."""
    sticky_lattice(tmp_path / "data.lattice")
    head = lattice_input()
    (tmp_path / "in.plain").write_text("\n".join([
        head, "run 300", "run 300", LATTICE_STATE.format("final.plain"), ""]))
    (tmp_path / "in.written").write_text("\n".join([
        head, "run 300", "write_data written.data", "run 300",
        LATTICE_STATE.format("final.written"), ""]))
    for name in ("plain", "written"):
        out = run_lammps(["-in", f"in.{name}", "-var", "data", "data.lattice"], tmp_path,
                         nproc=2)
        assert "2 by 1 by 1 MPI processor grid" in out
    plain, written = (read_state(tmp_path / f"final.{t}") for t in ("plain", "written"))
    text = (tmp_path / "written.data").read_text()
    line = re.search(r"Pair Coeffs # gran/luding\n\n(1 .*)\n", text).group(1)
    print(f"\nwrite_data run vs plain: {np.abs(written - plain).max():.3g}; Pair Coeffs: {line}")
    assert np.array_equal(written, plain)
    assert line.endswith("tangential 28 0.5 0")
    with lammps_session() as lmp:
        lmp.commands_string("\n".join([
            "units si", "atom_style sphere", "atom_modify map array", "boundary p p p",
            "comm_modify vel yes", "pair_style gran/luding",
            f"read_data {tmp_path / 'written.data'}", "run 0"]))
        got = {name: extract_pair(lmp, name)[1][1] for name in ("kt", "mu", "gamma_t")}
    assert got == {"kt": 28.0, "mu": 0.5, "gamma_t": 0.0}


def test_read_data_starts_every_pair_and_wall_contact_afresh(tmp_path):
    """docs/model.md sec. 3.1: a data file keeps the coefficients, not the contact
    history.  Two reference grains and a grain on ``xplane`` (no integrator:
    positions set by hand) are pressed to the overlap D1 = 4e-5 m, then eased
    to D2 = 3.5e-5 m: both contacts un/reload on k2 of dmax = D1 (branch 2,
    f = k2 (D2 - delta0): 2.3e-3 N between the grains, 2.9e-3 N on the wall).
    After write_data and read_data both are on first loading (branch 1,
    f = k1 D2 = 3.5e-3 N, to round-off), as the docs say; a restart file
    would keep dmax."""
    d1, d2 = 4e-5, 3.5e-5
    moves = "\n".join(f"set atom {k} x {x!r}" for k, x in
                      ((1, -A + d1 / 2), (2, A - d1 / 2), (3, 0.005 + A - d1))) + "\nrun 2\n"
    eased = "\n".join(f"set atom {k} x {x!r}" for k, x in
                      ((1, -A + d2 / 2), (2, A - d2 / 2), (3, 0.005 + A - d2))) + "\n"
    out = tmp_path / "state.txt"
    styles = (f"pair_style gran/luding\npair_coeff * * {LAW}\n"
              f"group walled id 3\nfix w walled wall/gran/luding {LAW} xplane 0.005 NULL "
              "contacts\ncompute pl all pair/local p1 p2 p3 p4\n"
              "compute br all reduce max c_pl[4] inputs local\n"
              "compute ww all reduce sum f_w[4]\ntimestep 1e-6\n")
    # the branches, the pair force on grain 2 and the wall force on grain 3
    probe = record(out, "c_br", "fx[2]", "c_ww", "fx[3]")
    text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01))
    text += grain(1, (0.0, 0.0, 0.0)) + grain(2, (0.0, 0.0, 0.0)) + grain(3, (0.007, 0.0, 0.0))
    text += "neighbor 1e-4 bin\n" + styles + moves + eased + probe + "run 1\n"
    text += f"write_data {tmp_path / 'eased.data'}\n"
    run_in_process(text)
    before = load(out)[-1, 1:]
    out.unlink()
    run_in_process("\n".join(["units si", "atom_style sphere", "atom_modify map array",
                              "boundary f f f", "comm_modify vel yes", "pair_style gran/luding",
                              f"read_data {tmp_path / 'eased.data'}", "neighbor 1e-4 bin", ""])
                   + styles + probe + "run 1\n")
    after = load(out)[-1, 1:]
    print(f"\nbefore write_data: branches {before[0]:g} (pair), {before[2]:g} (wall), pair force "
          f"{before[1]:.3g} N; after read_data: {after[0]:g}, {after[2]:g}, {after[1]:.3g} N")
    assert before[0] == 2 and before[2] == 2 and before[1] < 0.7 * K1 * d2
    assert after[0] == 1 and after[2] == 1
    assert after[1] == pytest.approx(K1 * d2, rel=1e-9)
    assert after[3] == pytest.approx(K1 * d2, rel=1e-9)
