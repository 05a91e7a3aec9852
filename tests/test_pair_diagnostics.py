"""What pair gran/luding reports: ``compute pair/local`` p1-p4 (delta dmax k2 branch), p5-p7
(tangential force) and p8-p10 (tangential spring), ``force`` and ``eng``, and
``thermo pe``, on running packings against the geometry and the NumPy law
(``mesocontact.law``, docs/model.md secs. 4, 7, 10).
"""

import numpy as np
import pytest
from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

from lammps_helpers import (
    EPS, atoms, flow_head, k2_rule, lammps_session, lmp_box, min_image, pair_rows, type_params)
from mesocontact import Params, law


def pair_geometry(a, keys, box):
    """Per listed pair (id_i < id_j): indices, min-image separation, r, delta, vn, a12."""
    index = {int(t): k for k, t in enumerate(a["id"])}
    i = np.array([index[k[0]] for k in keys])
    j = np.array([index[k[1]] for k in keys])
    d = min_image(a["x"][i] - a["x"][j], box)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    ri, rj = a["radius"][i], a["radius"][j]
    vn = -np.einsum("ij,ij->i", a["v"][i] - a["v"][j], d) / r
    return i, j, d, r, ri + rj - r, vn, 2 * ri * rj / (ri + rj)


def law_table(adhesion):
    """Params per type pair, 0: 1-1, 1: 2-2, 2: 1-2 (mixed by Params.mixed)."""
    tp = type_params(adhesion)
    return [tp[1], tp[2], tp[1].mixed(tp[2])]


def type_pair_index(ti, tj):
    return np.where(ti == tj, ti - 1, 2)


def test_pair_local_and_thermo_pe_report_the_running_contact_state(dense_scene):
    """A sheared dense packing of two grain types (reversible adhesion with a long
    range, damping, plasticity), checked at steps 400, 800 and 1200 (each time
    after a "run 0", which changes neither x, v nor the history):

    * p1 = delta = a_i + a_j - |r_i - r_j| from the positions (docs/model.md sec. 1),
      to 8 ulp of a_i + a_j; every pair within a_i + a_j + |delta_a| is listed
      with branch > 0 and every other listed pair has branch 0 (brute force);
    * branch codes (docs/model.md sec. 4.2): 1-3 only in contact, 4 only for
      delta_a < delta <= 0; 1 (loading) has dmax = delta, 2 has dmax > delta,
      3 (tensile) has delta_min(dmax) = (k2 - k1)/(k2 + kc) dmax = delta (eq. 9);
    * p3 = k2 = k1 + (kp - k1) min(dmax, delta_p)/delta_p (docs/model.md sec. 4,
      eq. 10; 0 out of contact), coefficients mixed per docs/model.md sec. 2.2;
    * the force and energy of each pair and its branch equal mesocontact.law
      evaluated on the same state (delta, vn from positions and velocities,
      dmax = p2), to 1e-12 of the largest value.  Branches: a pair whose dmax
      was lowered on the tensile branch sits on f_hys = -kc delta to round-off
      when re-evaluated; C++ then reports 3 (luding_contact.h: within 1e-12
      k2 delta of the line), the NumPy law 2 or 3 by the sign of the round-off
      (law.py: strictly below).  Allowed only there, within 1e-9 k2 delta;
    * thermo pe = sum over all pairs of the recoverable energy of docs/model.md
      sec. 7, computed in Python from LAMMPS's positions and dmax, to 1e-12."""
    table = law_table("reversible")
    counts = np.zeros(5, int)
    ambiguous = 0
    with lammps_session() as lmp:
        lmp.commands_string(flow_head("reversible", data=dense_scene("reversible")))
        lmp.commands_string("compute pe all pair/local eng force\n"
                            "thermo_style custom step pe\nthermo 400")
        for _ in range(3):
            # "run 0" refreshes the ghost atoms: between steps a ghost still holds the
            # half-step velocity of its owner (forward comm precedes final_integrate),
            # so the damping term of pair/local would differ for pairs with a ghost
            lmp.command("run 400")
            lmp.command("run 0 post no")
            a = atoms(lmp)
            lo, box = lmp_box(lmp)
            rows = pair_rows(lmp)
            en = pair_rows(lmp, values="pe")
            pe_lammps = lmp.get_thermo("pe")
            keys = sorted(rows)
            vals = np.array([rows[k] for k in keys])
            ef = np.array([en[k] for k in keys])
            i, j, d, r, delta, vn, a12 = pair_geometry(a, keys, box)
            tpi = type_pair_index(a["type"][i], a["type"][j])
            c = law.coeffs(table, tpi)
            da = -c.fa / c.kca
            p1, p2, p3, br = vals.T
            br = br.astype(int)
            counts += np.bincount(br, minlength=5)
            contact, beyond, off = br >= 1, br == 4, br == 0
            contact &= br <= 3
            assert np.all(delta[contact] > 0.0)
            assert np.all((delta[beyond] > da[beyond]) & (delta[beyond] <= 0.0))
            assert np.all(delta[off] <= da[off])
            assert np.all(np.abs(p1 - delta)[~off] <= 8 * EPS * (r + delta)[~off])
            assert np.all(p2[br >= 4] == 0.0) and np.all(p3[br >= 4] == 0.0)
            assert np.all(p2[off] == 0.0) and np.all(p3[off] == 0.0)
            # history overlap and k2 (docs/model.md sec. 4)
            load, k2b, tens = br == 1, br == 2, br == 3
            assert np.all(np.abs(p2 - p1)[load] <= EPS * p1[load])
            assert np.all(p2[k2b] > p1[k2b])
            k2 = k2_rule(c.k1, c.kp, c.phi_f, a12, p2)
            assert np.all(np.abs(p3 - k2)[contact] <= 1e-13 * k2[contact])
            dmin = (k2 - c.k1) / (k2 + c.kc) * p2
            assert np.all(np.abs(dmin - p1)[tens] <= 1e-12 * p1[tens])
            # the NumPy law on the same state; its delta is p1 (checked above to be the
            # geometric overlap within 8 ulp: a pair through a periodic image differs by
            # an ulp, enough to flip loading/unloading at delta = dmax, where f is continuous)
            res = law.contact_force(c, np.where(off, delta, p1), vn, p2, None, a12, update=True)
            fscale, escale = np.abs(ef[:, 1]).max(), np.abs(ef[:, 0]).max()
            assert np.all(np.abs(res.force - ef[:, 1]) <= 1e-12 * fscale)
            assert np.all(np.abs(res.energy - ef[:, 0]) <= 1e-12 * escale)
            # the C++ law reports a pair sitting on the tensile line to round-off
            # (f_hys + kc delta <= 1e-12 k2 delta, a contact whose dmax was just
            # lowered) as branch 3; mesocontact.law only if strictly below it
            fhys = np.where(contact, k2 * (p1 - (1 - c.k1 / k2) * p2), 0.0)
            on_line = np.abs(fhys + c.kc * p1) <= 1e-9 * k2 * np.abs(p1)
            differ = res.branch != br
            ambiguous += np.count_nonzero(differ)
            assert np.all(on_line[differ] & (br[differ] == 3) & (res.branch[differ] == 2))
            # thermo pe: brute force over all pairs within reach, dmax from p2
            n = len(a["id"])
            ii, jj = np.triu_indices(n, 1)
            dd = min_image(a["x"][ii] - a["x"][jj], box)
            rr = np.sqrt(np.einsum("ij,ij->i", dd, dd))
            tp_all = type_pair_index(a["type"][ii], a["type"][jj])
            c_all = law.coeffs(table, tp_all)
            dl = a["radius"][ii] + a["radius"][jj] - rr
            near = dl > -c_all.fa / c_all.kca
            near_keys = list(zip(a["id"][ii][near].tolist(), a["id"][jj][near].tolist()))
            assert set(near_keys) == {k for k, b in zip(keys, br) if b > 0}
            dmax_all = np.array([rows[k][1] if k in rows else 0.0 for k in near_keys])
            c_near = law.coeffs(table, tp_all[near])
            ri, rj = a["radius"][ii][near], a["radius"][jj][near]
            e = law.contact_force(c_near, dl[near], 0.0, dmax_all, None,
                                  2 * ri * rj / (ri + rj), update=True).energy
            pe_python = float(np.sum(e))
            print(f"\nstep {lmp.get_thermo('step'):.0f}: branches {np.bincount(br, minlength=5)}, "
                  f"thermo pe {pe_lammps:.12g} J, sec. 7 sum {pe_python:.12g} J "
                  f"(rel. diff {abs(pe_lammps - pe_python) / abs(pe_python):.2g})")
            assert abs(pe_lammps - pe_python) <= 1e-12 * np.sum(np.abs(e))
    print(f"branch counts over the three checks: {counts.tolist()}; "
          f"on the tensile line, C++ 3 / law 2: {ambiguous}")
    assert np.all(counts[1:] >= 5)


HELD_CHAIN = """\
units si
atom_style sphere
atom_modify map array
boundary f f f
comm_modify vel yes
region box block -0.01 0.02 -0.01 0.01 -0.01 0.01
create_box 1 box
pair_style gran/luding
pair_coeff * * 100 500 100 0.05 damping 2e-3 adhesion reversible 1e-5 10 tangential 100 0.3 1e-3
neighbor 1e-4 bin
timestep 1e-6
compute pl all pair/local p1 p2 p3 p4 p5 p6 p7 p8 p9 p10
compute pid all property/local patom1 patom2
"""


def test_pair_local_p5_p10_are_the_tangential_force_and_spring_of_the_law():
    """compute pair/local p5-p7 (the tangential force on the pair's first atom)
    and p8-p10 (the spring xi seen from it) against mesocontact.law.
    Seven grains of different radii in a chain along x, each overlapping the
    next by 1.5e-5 to 3e-5 m, with random velocities and spins and no
    integrator: positions, velocities and spins stay fixed, so each contact's
    slip velocity v_t = v_r - (v_r . n) n + n x (a_i w_i + a_j w_j) (docs/model.md
    sec. 10) is the same every step.  After 40 steps the stored spring is
    what law.tangential_force gives when applied 40 times from xi = 0 (a
    real step each: xi += v_t dt, projection, trial force -(kt xi + gamma_t
    v_t), Coulomb limit mu (f_hys + kc delta) from law.contact_force, sliding
    onto it), and pair/local reports one more evaluation without the
    increment (update=False, docs/model.md sec. 3.3).  Three of the six
    contacts stick, three slide.  Tolerance 1e-12 of the largest force
    (spring): the same formulas, summed in another order (measured 4e-16)."""
    rng = np.random.default_rng(7)
    n = 7
    radius = 1e-3 * rng.uniform(0.8, 1.2, n)
    overlap = rng.uniform(1.5e-5, 3e-5, n - 1)
    x = np.zeros((n, 3))
    for k in range(1, n):
        x[k, 0] = x[k - 1, 0] + radius[k - 1] + radius[k] - overlap[k - 1]
    x[:, 1:] = rng.uniform(-2e-6, 2e-6, (n, 2))        # contact normals off the x axis
    v = rng.uniform(-0.2, 0.2, (n, 3))
    w = rng.uniform(-100.0, 100.0, (n, 3))
    lines = [HELD_CHAIN]
    for k in range(n):
        xk, wk = (" ".join(repr(float(c)) for c in a[k]) for a in (x, w))
        vk = " ".join(f"{name} {float(c)!r}" for name, c in zip(("vx", "vy", "vz"), v[k]))
        lines += [f"create_atoms 1 single {xk} units box",
                  f"set atom {k + 1} diameter {float(2 * radius[k])!r}",
                  f"set atom {k + 1} density 2000",
                  f"set atom {k + 1} {vk}",
                  f"set atom {k + 1} omega {wk}"]
    steps, dt = 40, 1e-6
    with lammps_session() as lmp:
        lmp.commands_string("\n".join(lines + [f"run {steps}"]))
        rows = pair_rows(lmp)
        ids_lmp = lmp.numpy.extract_compute("pid", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY).copy()
    first = {(int(min(a, b)), int(max(a, b))): int(a) for a, b in ids_lmp}
    assert sorted(rows) == [(k, k + 1) for k in range(1, n)]
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=2e-3, adhesion="reversible",
               fa=1e-5, kca=10.0, kt=100.0, mu=0.3, gamma_t=1e-3)
    c, t = law.coeffs(p), law.tangential_coeffs(p)
    worst_f = worst_xi = 0.0
    slid = 0
    fscale = xscale = 0.0
    for key, row in rows.items():
        i = first[key] - 1
        j = (key[0] if first[key] == key[1] else key[1]) - 1
        d = x[i] - x[j]
        r = np.linalg.norm(d)
        nvec = (d / r)[None, :]
        vr = v[i] - v[j]
        vn = -vr @ nvec[0]
        vt = (vr - (vr @ nvec[0]) * nvec[0] + np.cross(nvec[0], radius[i] * w[i]
                                                      + radius[j] * w[j]))[None, :]
        delta = radius[i] + radius[j] - r
        a12 = 2 * radius[i] * radius[j] / (radius[i] + radius[j])
        load = law.contact_force(c, delta, vn, delta, None, a12, want_load=True).load
        xi = np.zeros((1, 3))
        for _ in range(steps):
            xi = law.tangential_force(t, nvec, vt, xi, load, dt, update=True).xi
        res = law.tangential_force(t, nvec, vt, xi, load, dt, update=False)
        slid += int(res.slip[0])
        fscale, xscale = max(fscale, np.abs(res.force).max()), max(xscale, np.abs(res.xi).max())
        worst_f = max(worst_f, np.abs(row[4:7] - res.force[0]).max())
        worst_xi = max(worst_xi, np.abs(row[7:10] - res.xi[0]).max())
        assert row[0] == pytest.approx(delta, rel=1e-9) and row[3] == law.LOADING
    print(f"\n{len(rows)} contacts, {slid} sliding; p5-p7 vs law {worst_f / fscale:.3g} of "
          f"{fscale:.3g} N, p8-p10 vs law {worst_xi / xscale:.3g} of {xscale:.3g} m")
    assert 2 <= slid <= len(rows) - 2
    assert worst_f <= 1e-12 * fscale and worst_xi <= 1e-12 * xscale
