"""pair gran/luding with grains that differ: the mixing rule of unset type pairs
(docs/model.md sec. 2.2), eqs. 27/28 for unequal radii and densities and for a
frozen substrate (mr = m1, docs/model.md sec. 1), complete contact lists under
``fix pour`` with polydisperse grains (sec. 3.4), and no interaction at all
between two types of frozen grains.
"""

import math
import re

import numpy as np
import pytest
from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

from conftest import closed_form_en, reduce_local
from lammps_helpers import (
    A_REF, REFERENCE, RHO_REF, atoms, extract_pair, frozen_floor, header, lammps_session,
    lmp_box, pair_rows)
from mesocontact import impact
from mesocontact.params import sphere_mass


THREE_TYPES = {
    1: dict(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, gamma_n=0.002, fa=1e-4, kca=2.0),
    2: dict(k1=150.0, kp=600.0, kc=80.0, phi_f=0.04, gamma_n=0.0, fa=4e-5, kca=3.0),
    3: dict(k1=80.0, kp=80.0, kc=0.0, phi_f=0.1, gamma_n=0.005, fa=9e-5, kca=1.5),
}


EXPLICIT_23 = dict(k1=130.0, kp=300.0, kc=40.0, phi_f=0.07, gamma_n=0.003, fa=6e-5, kca=2.2)


def coeff_args(c):
    args = f"{c['k1']!r} {c['kp']!r} {c['kc']!r} {c['phi_f']!r}"
    if c["gamma_n"] > 0:
        args += f" damping {c['gamma_n']!r}"
    return args + f" adhesion reversible {c['fa']!r} {c['kca']!r}"


def test_unset_type_pairs_follow_the_mixing_rule_of_sec_2_2():
    """docs/model.md sec. 2.2: unset I != J pairs are mixed from I I and J J: k1, kp, kc,
    kca and gamma_n by the harmonic mean 2ab/(a+b) (0 if one is 0: kc of an
    elastic type, gamma_n of an undamped one), phi_f by the arithmetic mean, fa
    by the geometric mean; an explicitly set pair (2 3) keeps its own numbers.
    Checked through extract_pair after init (mixing happens at init), for both
    index orders; the expected values are computed here.  Exact up to the
    rounding of one mean (1e-15 relative)."""
    with lammps_session() as lmp:
        lmp.commands_string("\n".join([
            "units si", "atom_style sphere", "atom_modify map array", "comm_modify vel yes",
            "region box block 0 0.01 0 0.01 0 0.01", "create_box 3 box",
            "create_atoms 1 single 0.002 0.005 0.005 units box",
            "create_atoms 2 single 0.005 0.005 0.005 units box",
            "create_atoms 3 single 0.008 0.005 0.005 units box",
            "set type * diameter 0.002", "set type * density 2000", "pair_style gran/luding"]
            + [f"pair_coeff {t} {t} {coeff_args(c)}" for t, c in THREE_TYPES.items()]
            + [f"pair_coeff 2 3 {coeff_args(EXPLICIT_23)}", "run 0"]))
        got = {name: extract_pair(lmp, name) for name in THREE_TYPES[1]}
    harmonic = lambda a, b: 0.0 if a == 0 or b == 0 else 2 * a * b / (a + b)  # noqa: E731
    rule = dict(k1=harmonic, kp=harmonic, kc=harmonic, kca=harmonic, gamma_n=harmonic,
                phi_f=lambda a, b: 0.5 * (a + b), fa=lambda a, b: math.sqrt(a * b))
    worst = 0.0
    for i in (1, 2, 3):
        for j in (1, 2, 3):
            for name, mix in rule.items():
                if i == j:
                    expected = THREE_TYPES[i][name]
                elif {i, j} == {2, 3}:
                    expected = EXPLICIT_23[name]
                else:
                    expected = mix(THREE_TYPES[i][name], THREE_TYPES[j][name])
                value = got[name][i][j]
                err = abs(value - expected) / max(abs(expected), 1e-300)
                worst = max(worst, err)
                assert err <= 1e-15, (name, i, j, value, expected)
    print(f"\nmixing: worst relative difference {worst:.3g}; kc(1,3) = {got['kc'][1][3]}, "
          f"gamma_n(1,2) = {got['gamma_n'][1][2]}, fa(1,2) = {got['fa'][1][2]:.6g}")
    assert got["kc"][1][3] == 0.0 and got["gamma_n"][1][2] == 0.0


@pytest.mark.parametrize("chi", [0.3, 0.8, 2.0])
def test_unequal_grains_rebound_by_eqs_27_28_with_their_own_a12_and_mr(chi):
    """Grain 1: a1 = 1.1 mm, 2000 kg/m^3; grain 2: a2 = 0.6 mm, 3500 kg/m^3.  The law
    uses the reduced radius a12 = 2 a1 a2 / (a1 + a2) in delta_p (eq. 11) and the
    collision the reduced mass mr = m1 m2 / (m1 + m2) (docs/model.md sec. 1), so
    chi = v / v_p with v_p = sqrt(k1/mr) kp/(kp - k1) phi_f a12 (eq. 13), and
    e follows eq. 27 / 28 (reference set eta = 4, beta = 1; chi = 0.8 is in the
    sticking window, e = 0).  dt = t_c(kp)/1000: the discretisation error of e
    is O(dt^2) ~ 1e-6 (measured 4e-7); tolerance 1e-5."""
    a1, a2, rho1, rho2 = 1.1e-3, 0.6e-3, 2000.0, 3500.0
    m1, m2 = 4 / 3 * math.pi * a1**3 * rho1, 4 / 3 * math.pi * a2**3 * rho2
    mr, a12 = m1 * m2 / (m1 + m2), 2 * a1 * a2 / (a1 + a2)
    p = REFERENCE
    v_p = math.sqrt(p.k1 / mr) * p.kp / (p.kp - p.k1) * p.phi_f * a12
    dt = math.pi * math.sqrt(mr / p.kp) / 1000
    r = impact(p, a1, rho1, chi * v_p, engine="lammps", dt=dt, radius2=a2, density2=rho2)
    expected = closed_form_en(4.0, 1.0, chi)
    print(f"\nchi {chi}: e = {r.e:.7f}, eq. 27/28: {expected:.7f}, a12 {a12:.4g}, mr {mr:.4g}")
    assert r.chi == pytest.approx(chi, rel=1e-12)
    assert abs(r.e - expected) <= 1e-5
    assert r.stuck == (expected == 0.0)


@pytest.mark.parametrize("chi", [0.3, 2.0])
def test_grain_on_a_large_frozen_substrate_grain_follows_eq27_with_mr_m1(chi):
    """A grain hits a 50x larger grain held by fix freeze: the substrate has infinite
    effective mass, so mr = m1 (docs/model.md sec. 1), and a12 = 2 a1 50 a1 / 51 a1.
    e = eq. 27 / 28 with chi = v / v_p(m1, a12); tolerance 1e-5 as above."""
    a1 = A_REF
    m1 = sphere_mass(a1, RHO_REF)
    a12 = 2 * a1 * 50 * a1 / (51 * a1)
    p = REFERENCE
    v_p = math.sqrt(p.k1 / m1) * p.kp / (p.kp - p.k1) * p.phi_f * a12
    dt = math.pi * math.sqrt(m1 / p.kp) / 1000
    r = impact(p, a1, RHO_REF, chi * v_p, engine="lammps", dt=dt, radius2=50 * a1, frozen=True)
    expected = closed_form_en(4.0, 1.0, chi)
    print(f"\nchi {chi}: e = {r.e:.7f}, eq. 27/28: {expected:.7f}")
    assert r.chi == pytest.approx(chi, rel=1e-12)
    assert abs(r.e - expected) <= 1e-5


POUR_INPUT = frozen_floor(0.01, 0.03, 0.00125, 0.001) + """\
pair_style gran/luding
pair_coeff 1 1 100 500 100 0.05 damping 0.003 adhesion reversible 1e-5 1
pair_coeff 2 2 200 500 100 0.05 damping 0.003 adhesion reversible 1e-5 1
neighbor 2e-4 bin
region ins block 0 0.01 0 0.01 0.012 0.028 units box
fix ins all pour 150 1 4767 region ins diam poly 3 0.0008 0.3 0.0014 0.4 0.002 0.3 &
    dens 2000 2500 vel 0 0 0 0 -0.5
fix g all gravity 30 vector 0 0 -1
fix 1 all nve/sphere
fix fr floor freeze
fix bottom all wall/reflect zlo EDGE
timestep 4e-6
compute pl all pair/local p1 p4
compute pid all property/local patom1 patom2
"""


def brute_force_pairs(x, radius, reach_extra, box_xy):
    """All pairs (id_i < id_j, as atom indices) with |r_i - r_j| < a_i + a_j + extra,
    periodic in x and y (minimum image), by an O(N^2) search."""
    d = x[:, None, :] - x[None, :, :]
    d[..., :2] -= box_xy * np.rint(d[..., :2] / box_xy)
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    i, j = np.nonzero(np.triu(r < radius[:, None] + radius[None, :] + reach_extra, 1))
    return i, j


def test_fix_pour_polydisperse_grains_have_complete_contact_lists(tmp_path):
    """fix pour inserts grains of diameters 0.8, 1.4 and 2 mm (30/40/30 %) onto a
    frozen floor of 1 mm grains (on a reflecting wall).  No poured grain exists when the pair style is
    initialised: the cutoff must come from the largest radius pour announces
    (1 mm), as in gran/hooke/history, or contacts between big grains would be
    missing.  At four times during pouring and settling, the set of pairs that
    compute pair/local reports in contact (branches 1-3) or in the adhesion
    range (branch 4) must equal the set found by brute force from the
    positions: |r_i - r_j| < a_i + a_j, resp. < a_i + a_j + fa/kca (docs/model.md
    secs. 1, 5)."""
    log = tmp_path / "log.pour"
    reach = 1e-5 / 1.0
    checks = []
    with lammps_session(log=str(log)) as lmp:
        lmp.commands_string(POUR_INPUT)
        for _ in range(4):
            lmp.command("run 2500")
            a = atoms(lmp)
            lo, box = lmp_box(lmp)
            idx = {int(t): k for k, t in enumerate(a["id"])}
            listed = {k: r for k, r in pair_rows(lmp).items() if r[1] > 0}
            contact = {k for k, r in listed.items() if r[1] in (1, 2, 3)}
            i, j = brute_force_pairs(a["x"], a["radius"], 0.0, box[:2])
            brute = {(int(min(a["id"][p], a["id"][q])), int(max(a["id"][p], a["id"][q])))
                     for p, q in zip(i, j)}
            i, j = brute_force_pairs(a["x"], a["radius"], reach, box[:2])
            brute_range = {(int(min(a["id"][p], a["id"][q])), int(max(a["id"][p], a["id"][q])))
                           for p, q in zip(i, j)}
            big = sum(a["radius"][idx[m]] == 1e-3 and a["radius"][idx[n]] == 1e-3
                      for m, n in brute)
            checks.append((len(a["id"]), len(brute), len(brute_range), big,
                           contact == brute, set(listed) == brute_range))
    cutoff = float(re.findall(r"master list distance cutoff = (\S+)", log.read_text())[-1])
    print(f"\nmaster list cutoff {cutoff:.6g} m (2 a_max + |delta_a| + skin = "
          f"{2e-3 + reach + 2e-4:.6g}); (atoms, contacts, in range, big-big contacts, "
          f"contacts equal, in-range equal) per check: {checks}")
    assert cutoff >= 2e-3 + reach + 2e-4 - 1e-12
    assert all(c[4] and c[5] for c in checks)
    assert checks[-1][0] == 64 + 150 and checks[-1][3] >= 3


FROZEN_BED = """\
units si
atom_style sphere
atom_modify map array
boundary p p f
comm_modify vel yes
region box block 0 0.008 0 0.008 -0.002 0.01
create_box 2 box
lattice sc 0.0012
region bed block 0 0.008 0 0.008 -0.0005 0.0005 units box
create_atoms 2 region bed
set type 2 diameter 0.002
set type 2 density 2000
group bed type 2
create_atoms 1 single 0 0 {z1!r} units box
set type 1 diameter 0.002
set type 1 density 2000
pair_style gran/luding
pair_coeff * * 100 500 100 0.05 adhesion reversible 1e-5 1
neighbor 1e-4 bin
fix hold bed freeze
fix 1 all nve/sphere
timestep 1e-5
compute pl all pair/local p1 p4 force
compute pid all property/local patom1 patom2 ptype1 ptype2
thermo_style custom step pe
run 0
"""


def test_two_types_of_frozen_grains_never_interact(tmp_path):
    """A bed of frozen grains (type 2, fix freeze) overlapping each other by 40 %
    of a diameter (2 mm grains on a 1.2 mm lattice), and one mobile grain (type
    1) resting on the bed grain at the origin with an overlap of 2e-5 m.  Two
    frozen grains have no contact law to follow (their forces are discarded
    and nothing they do can change), so, as in gran/hooke/history, the 2-2
    type pair gets no cutoff: compute pair/local lists no 2-2 pair, thermo pe
    holds no 2-2 energy (each of those overlaps would hold 0.5 k2 delta^2 plus
    adhesion, ~1e-6 J) and no deep-overlap warning is raised for them.  The
    1-2 contact is computed: exactly one pair, on first loading (branch 1),
    its force k1 delta - fa (eqs. 6, sec. 5) and pe its recoverable energy
    0.5 (k1 delta)^2 / k2 + U(0) - fa delta with k2 = k1 + (kp - k1)
    delta/delta_p (eq. 10, docs/model.md sec. 7), to 1e-12."""
    delta = 2e-5
    z1 = 0.002 - delta                 # above the bed grain at the origin; radii 1 mm
    log = tmp_path / "log.bed"
    with lammps_session(log=str(log)) as lmp:
        lmp.commands_string(FROZEN_BED.format(z1=z1))
        rows = lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        ids = lmp.numpy.extract_compute("pid", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        rows = np.zeros((0, 3)) if rows is None else np.atleast_2d(rows).copy()
        ids = np.zeros((0, 4)) if ids is None else np.atleast_2d(ids).copy()
        pe = lmp.get_thermo("pe")
        nbed = lmp.get_natoms() - 1
    fa, kca, k1 = 1e-5, 1.0, 100.0
    in_range = rows[:, 1] > 0
    types = {tuple(sorted(t)) for t in ids[in_range, 2:4].astype(int)}
    k2 = k1 + (500.0 - k1) * delta / (500.0 / 400.0 * 0.05 * 1e-3)    # a12 = 1 mm
    energy = 0.5 * (k1 * delta) ** 2 / k2 - 0.5 * fa**2 / kca - fa * delta
    print(f"\n{nbed} frozen bed grains; listed pairs in range: {int(in_range.sum())} of type "
          f"pairs {types}; pair/local row {rows[in_range]}; pe {pe:.6g} J, expected {energy:.6g}")
    assert nbed >= 40
    assert "overlap exceeds" not in log.read_text()
    assert types == {(1, 2)} and in_range.sum() == 1
    d, branch, force = rows[in_range][0]
    assert branch == 1 and d == pytest.approx(delta, rel=1e-9)
    assert force == pytest.approx(k1 * d - fa, rel=1e-12)
    k2 = k1 + (500.0 - k1) * d / (500.0 / 400.0 * 0.05 * 1e-3)
    assert pe == pytest.approx(0.5 * (k1 * d) ** 2 / k2 - 0.5 * fa**2 / kca - fa * d, rel=1e-12)


HYBRID = header((-0.02, 0.02, -0.02, 0.02, -0.01, 0.01), ntypes=3) + """{grains}
set type * diameter 0.002
set type * density 2000
pair_style hybrid gran/luding gran/hooke {kn!r} NULL 0 NULL 0 0
pair_coeff 1 * gran/hooke
pair_coeff 2 2 gran/luding 100 500 100 0.05 adhesion reversible 1e-5 1
pair_coeff 3 3 gran/luding 150 600 80 0.04 adhesion reversible 4e-5 2
fix 1 all nve/sphere
timestep 1e-6
run 0
"""


def test_under_pair_style_hybrid_gran_luding_computes_only_its_type_pairs():
    """pair_style hybrid with LAMMPS's gran/hooke for every pair with type 1 and
    gran/luding with reversible adhesion for types 2 and 3 (2 3 mixed, docs/model.md
    sec. 2.2): four contacts at rest, each at overlap delta = 2e-5 m on first
    loading (delta < delta_p).  Each force is its own style's closed form: k1
    delta - fa for 2 2 and for the mixed 2 3 (harmonic mean of k1, geometric
    mean of fa), kn delta (gran/hooke, no damping at rest) for 1 2 and 1 1.
    gran/luding must not mix the type pairs it does not own (type 1 has no
    adhesion mode here: mixing it with type 2 would be refused).  To 1e-12
    relative."""
    delta, kn = 2e-5, 2000.0
    pairs = [(2, 2), (2, 3), (1, 2), (1, 1)]
    lines = []
    for k, (ti, tj) in enumerate(pairs):
        y = -0.015 + 0.01 * k
        lines += [f"create_atoms {ti} single 0 {y!r} 0 units box",
                  f"create_atoms {tj} single {0.002 - delta!r} {y!r} 0 units box"]
    with lammps_session() as lmp:
        lmp.commands_string(HYBRID.format(grains="\n".join(lines), kn=kn))
        a = atoms(lmp)
    expected = [100.0 * delta - 1e-5, 2 * 100.0 * 150.0 / 250.0 * delta - math.sqrt(4e-10),
                kn * delta, kn * delta]
    got = a["f"][1::2, 0]                          # the second grain of each pair, pushed +x
    print(f"\nforces {got}, expected {expected}")
    assert got == pytest.approx(expected, rel=1e-12)
    assert np.array_equal(a["f"][0::2], -a["f"][1::2])


BONDED = """units si
atom_style hybrid sphere bond
atom_modify map array
comm_modify vel yes
region box block -0.01 0.01 -0.01 0.01 -0.01 0.01
create_box 1 box bond/types 1 extra/bond/per/atom 1 extra/special/per/atom 1
create_atoms 1 single 0 0 0 units box
create_atoms 1 single {x2!r} 0 0 units box
create_atoms 1 single 0 0.005 0 units box
create_atoms 1 single {x2!r} 0.005 0 units box
set group all diameter 0.002 density 2000
bond_style zero
bond_coeff 1
create_bonds single/bond 1 1 2
special_bonds lj {lj} 1 1 coul 1 1 1
pair_style gran/luding
pair_coeff * * 100 500 100 0.05
compute pl all pair/local p1 force
compute n all reduce sum c_pl[1]{reduce_local}
thermo_style custom step c_n
fix 1 all nve/sphere
timestep 1e-6
run 0
"""


@pytest.mark.parametrize("lj", ["0", "1"])
def test_bonded_grains_touch_only_with_special_bonds_lj_1(lj):
    """Two overlapping pairs (delta = 2e-5 m, first loading), one of them bonded
    (``create_bonds``): with ``special_bonds lj 0`` the bonded pair has no contact
    force, as in LAMMPS's granular styles (bonded
    agglomerates: the bond carries the load); with ``lj 1`` it touches like the
    unbonded pair.  The unbonded pair has k1 delta (eq. 6) either way, to 1e-12;
    compute pair/local's row of a bonded pair that does not touch is 0."""
    delta = 2e-5
    with lammps_session() as lmp:
        lmp.commands_string(BONDED.format(x2=0.002 - delta, lj=lj, reduce_local=reduce_local()))
        a = atoms(lmp)
        rows = np.atleast_2d(lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL,
                                                       LMP_TYPE_ARRAY)).copy()   # LAMMPS's memory
    bonded, free = a["f"][1, 0], a["f"][3, 0]
    print(f"\nspecial_bonds lj {lj}: bonded pair {bonded:.6g} N, free pair {free:.6g} N, "
          f"pair/local rows {len(rows)}")
    assert free == pytest.approx(100.0 * delta, rel=1e-12)
    assert bonded == (0.0 if lj == "0" else pytest.approx(100.0 * delta, rel=1e-12))
    # pair/local lists both pairs; a bonded pair that does not touch reports nothing
    forces = np.sort(rows[:, 1])
    assert len(rows) == 2 and forces[1] == pytest.approx(100.0 * delta, rel=1e-12)
    assert forces[0] == (0.0 if lj == "0" else pytest.approx(100.0 * delta, rel=1e-12))


def test_a_fraction_of_a_contact_for_bonded_grains_is_an_error():
    with lammps_session() as lmp:
        with pytest.raises(Exception) as err:
            lmp.commands_string(BONDED.format(x2=0.002 - 2e-5, lj="0.5", reduce_local=reduce_local()))
    message = str(err.value)
    assert "special_bonds lj factor 1 (0.5) must be 0" in message, message


HYBRID_OWNED = header((-0.02, 0.02, -0.02, 0.02, -0.01, 0.01), ntypes=3) + """{grains}
set type * diameter 0.002
set type * density 2000
set type 3 diameter 0
pair_style hybrid gran/luding gran/hooke {kn!r} NULL 0 NULL 0 0 zero 0.004
pair_coeff 1 1 gran/luding 100 500 100 0.05
pair_coeff 2 2 gran/luding 150 600 80 0.04 unloading sqrt
pair_coeff 1 2 gran/hooke
pair_coeff * 3 zero
run 0
"""


def test_under_hybrid_pairs_owned_by_other_styles_are_not_mixed_or_checked():
    """Types 1 (linear unloading) and 2 (sqrt) in gran/luding cannot be mixed,
    but 1 2 belongs to gran/hooke here, and type 3 (point particles, radius 0)
    only to ``zero``: gran/luding must neither refuse the unmixable pair nor the
    radius it never sees.  Forces at rest, delta = 2e-5 m: k1 delta for 1 1 and
    2 2 (first loading, either unloading rule), kn delta for the gran/hooke
    pair 1 2.  To 1e-12 relative."""
    delta, kn = 2e-5, 2000.0
    lines = []
    for k, (ti, tj) in enumerate([(1, 1), (2, 2), (1, 2)]):
        y = -0.015 + 0.01 * k
        lines += [f"create_atoms {ti} single 0 {y!r} 0 units box",
                  f"create_atoms {tj} single {0.002 - delta!r} {y!r} 0 units box"]
    lines.append("create_atoms 3 single 0.015 0.015 0 units box")
    with lammps_session() as lmp:
        lmp.commands_string(HYBRID_OWNED.format(grains="\n".join(lines), kn=kn))
        a = atoms(lmp)
    got = a["f"][1:6:2, 0]
    assert got == pytest.approx([100.0 * delta, 150.0 * delta, kn * delta], rel=1e-12)


@pytest.mark.parametrize("own, refused", [("0 1 1", False), ("0.5 1 1", True)])
def test_under_hybrid_the_sub_style_s_own_special_factors_count(own, refused):
    """``pair_modify pair gran/luding special lj ...`` under ``pair_style hybrid
    gran/luding`` gives the sub-style its own
    factors (hybrid puts them in place during its compute): with its own
    ``lj 0`` the bonded pair does not touch although the global factor is 0.5;
    its own 0.5 is refused."""
    delta = 2e-5
    text = BONDED.format(x2=0.002 - delta, lj="0.5", reduce_local=reduce_local()).replace(
        "pair_style gran/luding\npair_coeff * * 100 500 100 0.05",
        "pair_style hybrid gran/luding\npair_coeff * * gran/luding 100 500 100 0.05\n"
        f"pair_modify pair gran/luding special lj {own}")
    # (hybrid's single() refuses per-style factors: no pair/local here)
    text = text.replace("compute pl all pair/local p1 force\n", "").replace(
        "compute n all reduce sum c_pl[1]" + reduce_local() + "\nthermo_style custom step c_n\n", "")
    with lammps_session() as lmp:
        if refused:
            with pytest.raises(Exception, match=r"special_bonds lj factor 1 \(0.5\) must be 0"):
                lmp.commands_string(text)
            return
        lmp.commands_string(text)
        f = atoms(lmp)["f"]
    assert f[1, 0] == 0.0 and f[3, 0] == pytest.approx(100.0 * delta, rel=1e-12)
