"""pair gran/luding against the NumPy reference engine, in the spirit of LAMMPS's
force-style yaml tests: per-atom forces, pair virial, energy and every
contact's history of a small mixed packing, at setups and after steps, newton
on and off, and after a restart.
"""

import time

import numpy as np
import pytest

from lammps_helpers import (
    lattice_packing, local_dump, masses, min_image, run_lammps, type_params, with_coeffs,
    write_data)
from mesocontact.engines.reference import ReferenceEngine


YAML_INPUT = """\
units si
atom_style sphere
atom_modify map array
boundary p p p
newton ${newt}
comm_modify vel yes
read_data data.yaml
pair_style gran/luding
pair_coeff 1 1 COEFF1
pair_coeff 2 2 COEFF2
neighbor 1e-4 bin
fix 1 all nve/sphere
timestep DT
"""


YAML_OUTPUT = """\
compute pl all pair/local p1 p2 p3 p4
compute pid all property/local patom1 patom2
compute pv all pressure NULL pair
thermo_style custom step pe c_pv[1] c_pv[2] c_pv[3] c_pv[4] c_pv[5] c_pv[6]
thermo 1000
"""


YAML_SNAPSHOT = """\
write_dump all custom atoms.TAG id x y z vx vy vz fx fy fz modify format float %.17g sort id
write_dump all local pairs.TAG c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] &
    modify format float %.17g
print "$(pe:%.17g) $(c_pv[1]:%.17g) $(c_pv[2]:%.17g) $(c_pv[3]:%.17g) &
    $(c_pv[4]:%.17g) $(c_pv[5]:%.17g) $(c_pv[6]:%.17g)" file thermo.TAG screen no
"""


def snapshot(tag):
    return YAML_SNAPSHOT.replace("TAG", tag)


def reference_virial(ev, x, box, volume):
    """Pair part of the pressure tensor (xx yy zz xy xz yz) = sum_pairs r_ij (x) F_ij / V."""
    i, j = ev.index[:, 0], ev.index[:, 1]
    d = min_image(x[i] - x[j], box)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    w = ev.f / r
    return np.array([np.sum(w * d[:, a] * d[:, b]) for a, b in
                     ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]) / volume


@pytest.mark.parametrize("newton", ["on", "off"])
def test_mixed_packing_forces_virial_energy_match_the_reference_engine(tmp_path, newton):
    """In the spirit of LAMMPS's force-style yaml tests: 64 grains of two types
    (a = 1.0 and 1.1 mm +-3 %, 2000 and 2500 kg/m^3) on a jittered lattice of
    spacing 2.12 mm, so 2-2 pairs start overlapping, 1-2 pairs straddle contact
    and the adhesion range, 1-1 pairs are apart; reversible adhesion, damping,
    plasticity, type pair 1-2 mixed; random velocities.  LAMMPS (newton on or
    off) against mesocontact.engines.reference.ReferenceEngine (independent NumPy code
    with its own neighbour search, mixing via Params.mixed and integrator):

    * setup at step 0 (run 0; no history): per-atom forces, pair virial
      (compute pressure NULL pair, 6 components) and pe;
    * step 40 (run 40): positions, velocities, the forces of that step, its
      virial (reference: the step's evaluation at x_40, v_39.5 and the history
      before the step) and pe, every contact's dmax and branch;
    * setup at step 40 (run 0 post no), then write_restart; a new lmp process
      reads it: its setup, then run 40 to step 80, the same again.

    Tolerances: setups 1e-12 of the largest value (one evaluation of the same
    formulas in a different order); after 40 and 80 steps 1e-9 (round-off
    grows, measured ~1e-13).  At the setups every pair in range has the same
    branch as in the reference, except pairs on the tensile line after a
    reset (C++ reports 3, the NumPy law 2 or 3, see the diagnostics test)."""
    x, radius, types, box = lattice_packing(4, 2.12e-3, seed=7, radii=(1.0e-3, 1.1e-3))
    v = np.random.default_rng(8).normal(0.0, 0.05, x.shape)
    write_data(tmp_path / "data.yaml", x, v, radius, types, box)
    dt = 4e-6
    head = with_coeffs(YAML_INPUT, "reversible").replace("DT", repr(dt)).replace(
        "${newt}", newton)
    (tmp_path / "in.write").write_text("\n".join([
        head, YAML_OUTPUT, "run 0", snapshot("s0"), "run 40", snapshot("r40"),
        "run 0 post no", snapshot("s40"), "write_restart yaml.restart", ""]))
    (tmp_path / "in.read").write_text("\n".join([
        "read_restart yaml.restart", "comm_modify vel yes", "neighbor 1e-4 bin",
        "fix 1 all nve/sphere", YAML_OUTPUT, "run 0", snapshot("t40"), "run 40",
        snapshot("r80"), ""]))
    t0 = time.perf_counter()
    run_lammps(["-in", "in.write"], tmp_path)
    run_lammps(["-in", "in.read"], tmp_path)
    t_lammps = time.perf_counter() - t0

    tp = type_params("reversible")
    engine = ReferenceEngine(x, v, radius, masses(radius, types), {(1, 1): tp[1], (2, 2): tp[2]},
                             dt, types=types, box=(box, box, box), skin=1e-4)
    volume = box**3

    def expected_setup():
        ev = engine.evaluate(engine.x, engine.v, engine.history, update=False)
        branches = {(int(a), int(b)): int(br) for (a, b), br in zip(ev.pairs, ev.branch)}
        return (ev.forces, reference_virial(ev, engine.x, box, volume), ev.pe, engine.history,
                engine.x.copy(), engine.v.copy(), branches)

    def expected_steps(n):
        engine.setup()
        for _ in range(n - 1):
            engine.step()
        before = engine.history
        engine.step()
        v_half = engine.v - 0.5 * dt * engine.f / engine.mass[:, None]
        ev = engine.evaluate(engine.x, v_half, before, update=True)
        assert np.allclose(ev.forces, engine.f, rtol=0, atol=1e-14 * np.abs(engine.f).max())
        return (engine.f.copy(), reference_virial(ev, engine.x, box, volume), engine.pe,
                engine.history, engine.x.copy(), engine.v.copy(), None)

    t0 = time.perf_counter()
    checks = [("s0", expected_setup(), 1e-12)]
    checks.append(("r40", expected_steps(40), 1e-9))
    checks.append(("s40", expected_setup(), 1e-9))
    checks.append(("t40", checks[-1][1], 1e-9))
    checks.append(("r80", expected_steps(40), 1e-9))
    t_ref = time.perf_counter() - t0

    report = []
    seen = np.zeros(5, int)
    flips = 0
    for tag, (forces, virial, pe, history, xe, ve, branches), tol in checks:
        a = np.loadtxt(tmp_path / f"atoms.{tag}", skiprows=9)
        thermo = np.array((tmp_path / f"thermo.{tag}").read_text().split(), dtype=float)
        pairs = local_dump(tmp_path / f"pairs.{tag}")
        df = np.abs(a[:, 7:10] - forces).max() / np.abs(forces).max()
        dx = np.abs(min_image(a[:, 1:4] - xe, box)).max()
        dv = np.abs(a[:, 4:7] - ve).max() / np.abs(ve).max()
        dw = np.abs(thermo[1:] - virial).max() / np.abs(virial).max()
        dpe = abs(thermo[0] - pe) / abs(pe)
        # p2 is the history after loading, max(stored dmax, delta), on branches 1-2
        # (at step 0 nothing is stored yet); on branch 3 it is lowered below it
        contacts = {k: r for k, r in pairs.items() if 1 <= r[3] <= 3}
        stored = {k: history.get(k, (0.0, 0))[0] for k in contacts}
        ddmax = max(abs(r[1] - max(stored[k], r[0])) for k, r in contacts.items() if r[3] < 3)
        seen += np.bincount([int(r[3]) for r in pairs.values()], minlength=5)
        report.append(f"{tag}: F {df:.2g}, virial {dw:.2g}, pe {dpe:.2g}, dmax {ddmax:.2g} m, "
                      f"x {dx:.2g} m, v {dv:.2g}")
        assert set(history) <= set(contacts)
        assert all(r[1] <= stored[k] * (1 + 1e-12) for k, r in contacts.items() if r[3] == 3)
        if branches is not None:
            # setups: same branch as the reference evaluation of the same state, but
            # for pairs on the tensile line (C++ reports 3, the NumPy law 2 or 3)
            lammps_b = {k: int(r[3]) for k, r in pairs.items() if r[3] > 0}
            assert lammps_b.keys() == branches.keys()
            diff = [(lammps_b[k], branches[k]) for k in branches if lammps_b[k] != branches[k]]
            assert set(diff) <= {(3, 2)}, diff
            flips += len(diff)
        assert df <= tol and dw <= tol and dpe <= tol, (tag, df, dw, dpe)
        assert ddmax <= tol * 1e-4             # dmax ~ 1e-4 m
        if tag != "s0":
            assert dx <= tol * box and dv <= tol, (tag, dx, dv)
    print(f"\nnewton {newton}: " + "; ".join(report)
          + f"\nbranches seen: {seen.tolist()} (tensile-line 3/2 reports: {flips}); "
          f"LAMMPS {t_lammps:.1f} s, reference {t_ref:.1f} s")
    assert np.all(seen[1:] > 0)
