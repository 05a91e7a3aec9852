"""Every example runs: ``lmp -in examples/in.X -var quick 1`` (the venv's lmp, no
``plugin load`` line) and ``python examples/X.py``, and what they print agrees with
the closed forms (eqs. 27, 28), the exact solver or a conservation law (the wall
forces of in.die and in.pour_box against the weight)."""

import glob
import math
import os
import re
import subprocess
import sys

import pytest

from conftest import last_crossing, venv_command

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir))
EXAMPLES = os.path.join(ROOT, "examples")
LAMMPS_INPUTS = sorted(glob.glob(os.path.join(EXAMPLES, "in.*")))
PY_SCRIPTS = sorted(glob.glob(os.path.join(EXAMPLES, "*.py")))


def _env():
    """The test environment for the examples, which use the installed package: a
    PYTHONPATH to the source tree would make ``lmp`` look for the plugin there
    (it is built into the installed package only), and the examples passed
    only when an earlier in-process test had set LAMMPS_PLUGIN_PATH."""
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    return env


def run_lammps(path, cwd, **variables):
    """``lmp -in path -var quick 1`` (and ``-var NAME VALUE`` for each of ``variables``)."""
    extra = [w for name, value in variables.items() for w in ("-var", name, str(value))]
    out = subprocess.run([venv_command("lmp"), "-in", path, "-var", "quick", "1", *extra],
                         cwd=cwd, env=_env(), capture_output=True, text=True, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-3000:]
    assert "ERROR" not in text, text[-3000:]
    return out.stdout


@pytest.fixture(scope="module")
def quick_output(tmp_path_factory):
    """stdout of ``lmp -in examples/NAME -var quick 1``, each input run once."""
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = run_lammps(os.path.join(EXAMPLES, name),
                                     tmp_path_factory.mktemp(name.replace(".", "_")))
        return cache[name]
    return get


def test_there_are_examples():
    names = [os.path.basename(p) for p in LAMMPS_INPUTS + PY_SCRIPTS]
    for name in ("in.impact", "in.substrate", "in.substrate_wall", "in.die", "in.pour_box",
                 "in.hopper", "impact_api.py", "sweep_api.py"):
        assert name in names


@pytest.mark.compat
@pytest.mark.parametrize("path", LAMMPS_INPUTS, ids=os.path.basename)
def test_lammps_example_runs_quick(path, quick_output):
    quick_output(os.path.basename(path))


@pytest.mark.compat
def test_in_die_peak_balances_floor_piston_and_weight(quick_output):
    """At the quasi-static peak F_floor + F_piston + F_side + M g = -M dv_cm/dt ~ 0
    (momentum of the grains; docs in in.die). Measured in quick mode: 0.7 % of the
    load F_piston + M g; required: 2 %, while the weight alone is 5 % of the load, so
    a missing weight or wall force fails. Frictionless walls: F_side = 0 exactly. The
    piston stress passes the 3 kPa target and the unloaded bed keeps a strain
    between 0 and the peak strain (plastic contacts, eqs. 8-10)."""
    out = quick_output("in.die")
    m = re.search(r"DIE peak strain (\S+) stress (\S+) floor (\S+) piston (\S+) side (\S+) "
                  r"weight (\S+) balance (\S+)", out)
    strain, stress, floor, piston, side, weight, balance = (float(g) for g in m.groups())
    assert stress >= 3000.0
    assert side == 0.0
    assert weight > 0.04 * (piston + weight)
    assert balance == pytest.approx(floor + piston + side + weight, abs=1e-5)  # printed sum
    assert abs(balance) < 0.02 * (piston + weight), (balance, piston, weight)
    irreversible = float(re.search(r"DIE irreversible strain (\S+)", out).group(1))
    assert 0.05 < irreversible < strain
    unload = [float(s) for s in re.findall(r"DIE unload \S+ (\S+)", out)]
    assert unload[-1] < 0.01 * stress   # the piston left the bed


@pytest.mark.compat
def test_in_pour_box_floor_carries_the_weight(quick_output):
    """Frictionless side walls push horizontally only: at rest the floor carries the
    whole weight. Averaged over the window T, momentum leaves F_floor + M g =
    -M (v_cm(end) - v_cm(start))/T, and |v_cm| <= sqrt(2 KE/M) (Cauchy-Schwarz) with
    the translational KE printed at both ends of the window, so
    |F_floor/(M g) - 1| <= (sqrt(2 KE_start/M) + sqrt(2 KE_end/M))/(g T), plus 1/N for
    the half-steps of velocity Verlet. Measured 1e-4; the bound (~2 % in quick mode)
    still fails a floor that missed the weight or many grains."""
    out = quick_output("in.pour_box")
    m = re.search(r"BOX floor force / weight = (\S+) \(floor (\S+) N, weight (\S+) N, "
                  r"side walls (\S+) N\)", out)
    ratio, floor, weight, side = (float(g) for g in m.groups())
    ke0 = float(re.search(r"BOX window starts: KE per grain (\S+)", out).group(1))
    T, ke1 = (float(g) for g in re.search(r"BOX window ends after (\S+) s: KE per grain (\S+)",
                                          out).groups())
    a, rho, g, n = 1.1e-3, 2000.0, 9.81, 250           # the quick mode's grains
    m0 = 4.0 / 3.0 * math.pi * a ** 3 * rho
    dt = math.pi * math.sqrt(0.5 * m0 * 0.9 ** 3 / 500.0) / 50   # in.pour_box's dt
    unit = n * m0 * g * 2 * a                          # KE per grain is in m0 g d
    mass = weight / g
    bound = (math.sqrt(2 * ke0 * unit / mass) + math.sqrt(2 * ke1 * unit / mass)) / (g * T) \
        + dt / T
    assert bound < 0.05, bound
    assert ratio == pytest.approx(floor / weight, rel=1e-5)
    assert abs(ratio - 1.0) <= bound, (ratio, bound)
    assert side == 0.0
    phi = float(re.search(r"BOX Bo = 0: packing fraction (\S+)", out).group(1))
    assert 0.45 < phi < 0.64   # below random close packing; the wall layers are looser


@pytest.mark.compat
def test_in_hopper_discharge_balances_and_stays_inside_the_cone(quick_output):
    """in.hopper quick: 200 grains poured into a conical hopper, the plug under the
    orifice removed, 0.1 s of discharge.  Count balance, exact: every grain is
    either deleted below the orifice (fix evaporate's running count), falling
    between the orifice and the deletion plane, or inside the closed cone (both
    counted by position, each from its own region), and they add up to the grains
    poured and to the atoms left; the periodic rows add up too and the discharge
    count never decreases.  The hopper discharges (a free sphere rolls down the
    60 deg wall at any mu): > 0 and the steady rate within a factor 2 of
    Beverloo's W = 0.58 rho_b sqrt(g) (D - 1.5 d)^2.5 (printed; recomputed here;
    measured 2156 against 1907 grains/s).  Geometry, from the positions: every
    centre above the orifice lies inside the cone (radial excess r - R(z) < 0;
    measured -0.95 a, a grain's radius in from the wall) and no grain overlaps
    the cone's face by more than 0.1 a (sampled every 1 ms; measured 0.033 a; the
    bed's weight on k1 = 100 N/m gives ~0.01 a, a wall the grains passed through
    would give ~a)."""
    out = quick_output("in.hopper")
    n, d, flight, inside, total, left = (int(g) for g in re.search(
        r"HOPPER mass balance: poured (\d+) = discharged (\d+) \+ in flight (\d+) \+ in "
        r"hopper (\d+) = (\d+) \(atoms (\d+)\)", out).groups())
    assert n == 200 and total == n and d + flight + inside == n and flight + inside == left
    assert re.search(rf"HOPPER discharged {d} of {n} in 0.100 s", out)
    rows = [tuple(int(v) for v in r) for r in re.findall(r"^HOPPER \S+ (\d+) (\d+) (\d+)$", out,
                                                         re.M)]
    assert len(rows) == 10 and all(sum(r) == n for r in rows)
    assert all(b[0] >= a[0] for a, b in zip(rows, rows[1:]))
    assert d > 0 and rows[-1][0] == d
    steady, bev = (float(g) for g in re.search(
        r"HOPPER steady rate (\S+) grains/s .*; Beverloo (\S+) grains/s", out).groups())
    a, rho, g = 1.1e-3, 2000.0, 9.81
    m0 = 4.0 / 3.0 * math.pi * a ** 3 * rho
    beverloo = 0.58 * 0.6 * rho * math.sqrt(g) * (12 * a - 3 * a) ** 2.5 / m0   # D = 6 d
    assert bev == pytest.approx(beverloo, abs=0.06)
    assert 0.5 * beverloo < steady < 2.0 * beverloo
    overlap, excess = (float(v) for v in re.search(
        r"HOPPER max wall overlap (\S+) a, max radial excess (\S+) a", out).groups())
    assert 0.0 < overlap < 0.1 and excess < 0.0


@pytest.mark.compat
def test_in_substrate_outcomes(tmp_path):
    """Deposited (v < v_f^a, eq. 20), rebound, deposited (chi_c1 < chi < chi_c2, eqs. 31,
    35), rebound; the fast rebound is eq. 28 at chi = 2.477 (1 - A = eta (1+beta)/(1+beta+eta)
    = 4/3), the slow one the exact solver (fa acts inside the contact). Quick mode uses
    dt = t_c(kp)/50: the jump-in makes the error O(dt), measured ~1e-4, budget 1e-3."""
    out = run_lammps(os.path.join(EXAMPLES, "in.substrate"), tmp_path)
    lines = re.findall(r"OUTCOME v = (\S+) m/s \(chi = (\S+)\): (deposited|rebound)(?:, e = (\S+))?",
                       out)
    assert [(v, kind) for v, _, kind, _ in lines] == [
        ("1e-5", "deposited"), ("0.01", "rebound"), ("0.3", "deposited"), ("1.0", "rebound")]
    chi_fast = float(lines[3][1])
    e_fast = math.sqrt(1.0 - (4.0 / 3.0) / chi_fast**2)
    assert float(lines[3][3]) == pytest.approx(e_fast, abs=1e-3)

    from mesocontact import Params, impact

    p = Params.reference(adhesion="jumpin", fa=5e-7)
    slow = impact(p, 1.1e-3, 2000.0, 0.01, engine="exact", radius2=50 * 1.1e-3, frozen=True)
    assert float(lines[1][3]) == pytest.approx(slow.e, abs=1e-3)


@pytest.mark.compat
def test_in_substrate_wall_outcomes(quick_output):
    """The same four speeds on a plane wall (docs/model.md sec. 11: mr = m, a12 = 2a,
    so v_p = sqrt(k1/m) kp/(kp-k1) phi_f 2a = 0.4118 m/s, eq. 13): deposited below
    v_f^a = fa/sqrt(m kca) = 1.50e-5 m/s (eq. 20), rebound, deposited inside
    [chi_c1, chi_c2] v_p = [0.206, 0.476] m/s (eqs. 31, 35), rebound; the fast rebound
    is eq. 28 at chi = 2.429, the slow one the exact solver on a wall. Quick mode:
    dt = t_c(kp)/50, jump-in error O(dt) measured ~1e-4, budget 1e-3."""
    from mesocontact import Params, impact, theory

    out = quick_output("in.substrate_wall")
    lines = re.findall(r"OUTCOME v = (\S+) m/s \(chi = (\S+)\): (deposited|rebound)(?:, e = (\S+))?",
                       out)
    assert [(v, kind) for v, _, kind, _ in lines] == [
        ("1e-5", "deposited"), ("0.01", "rebound"), ("0.3", "deposited"), ("1.0", "rebound")]
    p = Params.reference(adhesion="jumpin", fa=5e-7)
    a, rho = 1.1e-3, 2000.0
    m = 4.0 / 3.0 * math.pi * a ** 3 * rho
    vp = p.v_p(m, 2 * a)
    assert p.v_f_a(m) == pytest.approx(1.497e-5, rel=1e-3)
    assert 1e-5 < p.v_f_a(m) < 0.01
    c1, c2 = theory.chi_c1(p.eta, p.beta), theory.chi_c2(p.eta, p.beta)
    assert c1 * vp < 0.3 < c2 * vp and 1.0 > c2 * vp
    for v, chi, _, _ in lines:
        assert float(chi) == pytest.approx(float(v) / vp, rel=1e-3)
    e_fast = math.sqrt(1.0 - (4.0 / 3.0) / (1.0 / vp) ** 2)
    assert float(lines[3][3]) == pytest.approx(e_fast, abs=1e-3)
    slow = impact(p, a, rho, 0.01, engine="exact", wall=True)
    assert float(lines[1][3]) == pytest.approx(slow.e, abs=1e-3)


@pytest.mark.compat
def test_in_impact_prints_eq27(tmp_path):
    out = run_lammps(os.path.join(EXAMPLES, "in.impact"), tmp_path)
    e = float(re.search(r"chi = 0.34\s+e = (\S+)", out).group(1))
    assert e == pytest.approx(0.436436, abs=2e-3)   # eq. 27 at chi = 0.34, eta = 4, beta = 1


@pytest.mark.parametrize("path", PY_SCRIPTS, ids=os.path.basename)
def test_python_example_runs(path, tmp_path):
    out = subprocess.run([sys.executable, path], cwd=tmp_path, env=_env(), capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]
    assert "Traceback" not in out.stderr


def test_impact_api_engines_agree_with_eq27(tmp_path):
    out = subprocess.run([sys.executable, os.path.join(EXAMPLES, "impact_api.py")], cwd=tmp_path,
                         env=_env(), capture_output=True, text=True, timeout=120).stdout
    values = dict(re.findall(r"^\s*(lammps|reference|exact): e = (\S+)", out, re.M))
    assert set(values) == {"lammps", "reference", "exact"}
    assert float(values["exact"]) == pytest.approx(0.436436, abs=1e-6)   # eq. 27
    for engine in ("lammps", "reference"):
        assert float(values[engine]) == pytest.approx(0.436436, abs=2e-3)
    assert values["lammps"] == values["reference"]  # the reference replicates LAMMPS


def run_example_then(name, tail, cwd):
    """Run examples/<name> in quick mode followed by the commands ``tail`` (an input
    that includes the example, so its variables are still defined)."""
    wrapper = cwd / f"with.{name}"
    wrapper.write_text(f"include {os.path.join(EXAMPLES, name)}\n" + tail)
    return run_lammps(str(wrapper), cwd)


def read_atoms(path):
    """Columns of a write_dump custom file, rows sorted by atom ID."""
    import numpy as np

    rows = np.loadtxt(path, skiprows=9, ndmin=2)
    return rows[np.argsort(rows[:, 0])]


def contact_pairs(x, radius, box, periodic):
    """Index pairs i < j with |r_i - r_j| < a_i + a_j (minimum image along the
    periodic axes), by brute force."""
    import numpy as np

    d = x[:, None, :] - x[None, :, :]
    for k in np.flatnonzero(periodic):
        d[..., k] -= box[k] * np.rint(d[..., k] / box[k])
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    return np.nonzero(np.triu(r < radius[:, None] + radius[None, :], 1)), r


def test_in_pour_packing_fraction_and_coordination_recounted_from_the_grains(tmp_path):
    """in.pour prints the packing fraction of the slab it chose and the contacts
    per grain there (``compute contact/atom``, rattlers included).  Both are
    recounted here from the final positions and radii: the exact volume of
    each grain's part between the slab planes (a spherical segment) over the
    slab volume, and the pairs with |r_ij| < a_i + a_j (periodic in x and y,
    floor grains included as partners) of the grains whose centres lie in the
    slab.  Printed with 4 and 3 decimals: tolerances 6e-5 and 6e-4.  And the
    number itself is a random packing of frictional spheres: between random
    loose packing (~0.55) and random close packing (0.64), with at least 4
    contacts per grain (the isostatic number for frictional spheres is 4;
    measured 0.589 and 4.96)."""
    import numpy as np

    out = run_example_then("in.pour", (
        'print "SLAB $(v_s1:%.17g) $(v_s2:%.17g) $(v_W:%.17g)"\n'
        "write_dump all custom pour.dump id type x y z radius modify format float %.17g\n"),
        tmp_path)
    phi_printed, z_printed = (float(g) for g in re.search(
        r"POUR Bo = 0 mu = 0.5: packing fraction (\S+) coordination (\S+)", out).groups())
    s1, s2, width = (float(g) for g in re.search(r"SLAB (\S+) (\S+) (\S+)", out).groups())
    atoms = read_atoms(tmp_path / "pour.dump")
    grain = atoms[:, 1] == 1
    z, a = atoms[:, 4], atoms[:, 5]
    lo, hi = np.clip(s1, z - a, z + a), np.clip(s2, z - a, z + a)
    # segment volume between the planes: pi (a^2 (z2 - z1) - ((z2 - z)^3 - (z1 - z)^3) / 3)
    seg = np.pi * (a**2 * (hi - lo) - ((hi - z) ** 3 - (lo - z) ** 3) / 3.0)
    phi = seg[grain].sum() / (width**2 * (s2 - s1))
    (i, j), _ = contact_pairs(atoms[:, 2:5], a, np.array([width, width, 0.0]),
                              np.array([True, True, False]))
    inslab = grain & (z > s1) & (z < s2)
    contacts = np.bincount(i, minlength=len(a)) + np.bincount(j, minlength=len(a))
    coordination = contacts[inslab].sum() / inslab.sum()
    print(f"\nprinted phi {phi_printed}, Z {z_printed}; recounted phi {phi:.6f}, Z "
          f"{coordination:.4f} over {inslab.sum()} grains in the slab")
    assert abs(phi - phi_printed) <= 6e-5
    assert abs(coordination - z_printed) <= 6e-4
    assert 0.55 <= phi <= 0.64 and coordination >= 4.0 and inslab.sum() >= 30


def test_in_pour_rolling_resistance_loosens_the_sticky_bed(tmp_path):
    """``lmp -in in.pour -var quick 1 -var bond 10 -var rolling 0.3`` against the same
    pour without rolling resistance (same seed): the rolling limit (docs/model.md
    sec. 12) keeps sticky grains from rolling into pockets, so the bed is looser.
    Measured in quick mode (seeds 1-6): phi = 0.461-0.478 without (seed-to-seed
    standard deviation 0.007), 0.354-0.409 with (0.020); the drop with the same seed
    0.056-0.120. Required: a drop larger than the larger standard deviation, 0.02,
    and fewer contacts per grain (measured 4.75-5.02 without, 3.33-3.75 with)."""
    values = {}
    for mu_r in (0, 0.3):
        out = run_lammps(os.path.join(EXAMPLES, "in.pour"), tmp_path, bond=10, rolling=mu_r)
        values[mu_r] = [float(g) for g in re.search(
            rf"POUR Bo = 10 mu = 0.5: packing fraction (\S+) coordination (\S+) rolling "
            rf"mu_r = {mu_r}\n", out).groups()]
    (phi0, z0), (phi, z) = values[0], values[0.3]
    assert phi < phi0 - 0.02, (phi0, phi)
    assert z < z0, (z0, z)


def test_in_compact_is_irreversible_and_its_last_state_recounts(tmp_path):
    """in.compact prints, per volume step, phi, the virial pressure, the contacts
    per grain and the fraction of contacts on the limit branch.  Checked:
    phi follows its schedule (0.5 + k dphi up to 0.8 and back; printed to 4
    decimals: 6e-5); the compaction is irreversible (docs/model.md sec. 4:
    plastic contacts keep their deformation): the unloading pressure falls
    through 1 % of the peak at a higher phi than where the loading pressure
    rose through it, and lies below the loading pressure in between; the
    limit fraction rises from < 0.05 to > 0.9 on loading.  The last state is
    recounted from the positions and each contact's dmax (pair/local p2): Z
    = 2 (pairs with |r_ij| < a_i + a_j, periodic) / N, and the limit fraction
    = contacts with dmax >= delta_p = kp/(kp - k1) phi_f a12 (eq. 11) over
    all contacts, to the printed digits."""
    import numpy as np

    out = run_example_then("in.compact", (
        "compute pid all property/local patom1 patom2 cutoff radius\n"
        "compute pl all pair/local p1 p2 cutoff radius\nrun 0 post no\n"
        "write_dump all custom compact.dump id x y z radius modify format float %.17g\n"
        "write_dump all local pairs.dump c_pid[1] c_pid[2] c_pl[1] c_pl[2] "
        "modify format float %.17g\n"
        'print "BOX $(lx:%.17g)"\n'), tmp_path)
    rows = re.findall(r"COMPACT (load|unload) (\S+) (\S+) (\S+) (\S+)", out)
    load = np.array([[float(v) for v in r[1:]] for r in rows if r[0] == "load"])
    unload = np.array([[float(v) for v in r[1:]] for r in rows if r[0] == "unload"])
    assert np.allclose(load[:, 0], 0.55 + 0.05 * np.arange(len(load)), atol=6e-5)
    assert np.allclose(unload[:, 0], 0.75 - 0.05 * np.arange(len(unload)), atol=6e-5)
    level = 0.01 * load[:, 1].max()
    onset = last_crossing(load[:, 0], load[:, 1], level)
    residual = last_crossing(unload[::-1, 0], unload[::-1, 1], level)
    print(f"\npressure through 1 % of the peak ({level:.4g} Pa): loading at phi {onset:.4f}, "
          f"unloading at {residual:.4f}; limit fraction {load[0, 3]} -> {load[-1, 3]}")
    assert residual > onset + 0.01
    for f, p in unload[:, :2]:
        if onset < f < 0.8:
            assert p < dict(zip(np.round(load[:, 0], 4), load[:, 1]))[round(f, 4)]
    assert load[0, 3] < 0.05 and load[-1, 3] > 0.9
    # the last state, recounted
    length = float(re.search(r"BOX (\S+)", out).group(1))
    atoms = read_atoms(tmp_path / "compact.dump")
    x, a = atoms[:, 1:4], atoms[:, 4]
    (i, j), _ = contact_pairs(x, a, np.full(3, length), np.ones(3, bool))
    frames = open(tmp_path / "pairs.dump").read().split("ITEM: ENTRIES")[1].splitlines()[1:]
    dmax = {(int(min(r[0], r[1])), int(max(r[0], r[1]))): r[3]
            for r in (np.array(line.split(), float) for line in frames if line.strip())}
    ids = atoms[:, 0].astype(int)
    a12 = 2 * a[i] * a[j] / (a[i] + a[j])
    dm = np.array([dmax[(min(ids[p], ids[q]), max(ids[p], ids[q]))] for p, q in zip(i, j)])
    limit = np.count_nonzero(dm >= 500.0 / 400.0 * 0.05 * a12) / len(i)
    z_last, lim_last = unload[-1, 2], unload[-1, 3]
    print(f"last state: Z {2 * len(i) / len(a):.4f} (printed {z_last}), limit fraction "
          f"{limit:.5f} (printed {lim_last})")
    assert abs(2 * len(i) / len(a) - z_last) <= 6e-4
    assert abs(limit - lim_last) <= 6e-5


def test_sweep_api_prints_eq27_28(tmp_path):
    """sweep_api.py prints, per chi, e_n from LAMMPS impacts and the eq. 27/28
    column: the theory column is the paper's closed form (computed here by
    conftest.closed_form_en, to the printed digits of chi and e), the LAMMPS column
    agrees with it to 2e-3 (dt = t_c(kp)/100: the O(dt^2) error of e, measured
    < 1e-4), exactly 0 inside the sticking window [0.5, 1.1547] (eqs. 31, 35),
    and the printed maximum difference is the largest of the rows."""
    from conftest import closed_form_en

    out = subprocess.run([sys.executable, os.path.join(EXAMPLES, "sweep_api.py")], cwd=tmp_path,
                         env=_env(), capture_output=True, text=True, timeout=120).stdout
    rows = [tuple(float(v) for v in m) for m in
            re.findall(r"^\s*(\d+\.\d+)\s+(\d+\.\d+)\s+(\d+\.\d+)\s*$", out, re.M)]
    worst = float(re.search(r"max \|e_n - theory\| = (\S+)", out).group(1))
    assert len(rows) == 12 and (tmp_path / "sweep_api.png").exists()
    for chi, e_lammps, e_theory in rows:
        # chi is printed to 4 decimals: the theory at chi +- 5e-5, printed to 6
        bracket = [closed_form_en(4.0, 1.0, chi + h) for h in (-5e-5, 0.0, 5e-5)]
        assert min(bracket) - 6e-7 <= e_theory <= max(bracket) + 6e-7, chi
        assert abs(e_lammps - e_theory) <= 2e-3
        if 0.5 < chi < 1.1547:
            assert e_lammps == 0.0
    assert sum(0.5 < r[0] < 1.1547 for r in rows) >= 3
    assert worst == pytest.approx(max(abs(r[1] - r[2]) for r in rows), abs=2e-6)
