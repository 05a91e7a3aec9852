"""pair gran/luding and data files: write_data writes every pair_coeff line with all its
keywords (Pair Coeffs / PairIJ Coeffs), read_data gives the same coefficients
back, and write_data between runs leaves the run and its contact history
(friction's spring included) unchanged.
"""

import math
import re

import numpy as np
import pytest

from lammps_helpers import (TYPE_RADII, atoms, coeffs_line, copy_scene, k2_rule, lammps_session,
    lmp_box, min_image, pair_rows)


EXPLICIT_12 = "120 700 50 0.03 damping 0.004 unloading sqrt adhesion reversible 9e-5 2.5"


PAIR_NAMES = ("k1", "kp", "kc", "phi_f", "gamma_n", "fa", "kca")


def extract_all(lmp):
    return {name: np.array(lmp.extract_pair(name)) for name in PAIR_NAMES}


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
